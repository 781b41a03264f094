//! What each voxel looks like: the layer options (semantics, LiDAR mask, camera mask, flow,
//! class filter, z-slice, highlight set, diff between two grids) turn a label into one display
//! code per voxel, and a palette gives each code its colour. Code 0 is empty (not drawn).

use rayon::prelude::*;

use occ3d_core::edit::diff::{VoxelChange, classify};
use occ3d_core::grid::Dense3;
use occ3d_core::label::OccLabel;
use occ3d_core::taxonomy::STATIC_CLASSES;

/// Which of the official panels to draw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Layer {
    /// Class colours, free space hidden.
    #[default]
    Semantics,
    /// As the official middle panel: LiDAR-unobserved voxels (free or not) drawn grey.
    LidarMask,
    /// As the official right panel: unobserved grey, occupied voxels seen by the LiDAR but not by
    /// the cameras white.
    CameraMask,
    /// Occupied voxels coloured by their flow: hue by direction in the label's x-y plane, darker
    /// to brighter by speed ([`flow_code`]); still voxels (and every voxel of a label without
    /// flow) grey.
    Flow,
}

/// Display codes. Class `c` is drawn with code `c + 1`; codes at and above [`HIGHLIGHT`] are the
/// highlighted version of `code - HIGHLIGHT`.
pub mod code {
    /// Not drawn.
    pub const EMPTY: u8 = 0;
    /// Unobserved by the LiDAR.
    pub const UNOBSERVED: u8 = 40;
    /// Observed by the LiDAR, not by the cameras.
    pub const LIDAR_ONLY: u8 = 41;
    /// Diff: occupied here, free in the other grid.
    pub const ADDED: u8 = 42;
    /// Diff: free here, occupied in the other grid.
    pub const REMOVED: u8 = 43;
    /// Diff: occupied in both with different classes.
    pub const RELABELLED: u8 = 44;
    /// Flow: occupied and slower than [`super::FLOW_STILL_BELOW`].
    pub const STILL: u8 = 45;
    /// Flow: the first of [`super::FLOW_SECTORS`] x [`super::FLOW_SPEEDS`] codes, direction
    /// sector major.
    pub const FLOW_FIRST: u8 = 48;
    /// Offset of highlighted codes.
    pub const HIGHLIGHT: u8 = 128;
}

/// Flow below this speed (m/s) is drawn as still.
pub const FLOW_STILL_BELOW: f32 = 0.2;
/// Direction sectors of the flow layer, the first centred on +x, counter-clockwise.
pub const FLOW_SECTORS: u8 = 16;
/// Upper bounds (m/s) of the flow layer's speed bins but the last, which is open.
pub const FLOW_SPEED_BOUNDS: [f32; 3] = [1.0, 3.0, 8.0];
/// Speed bins of the flow layer.
pub const FLOW_SPEEDS: u8 = FLOW_SPEED_BOUNDS.len() as u8 + 1;

// The flow codes stay below the highlighted ones.
const _: () = assert!(
    code::FLOW_FIRST as usize + (FLOW_SECTORS * FLOW_SPEEDS) as usize <= code::HIGHLIGHT as usize
);

/// The display code of flow `[vx, vy]` (m/s) on an occupied voxel.
pub fn flow_code([vx, vy]: [f32; 2]) -> u8 {
    let speed = vx.hypot(vy);
    if speed.is_nan() || speed < FLOW_STILL_BELOW {
        return code::STILL;
    }
    let turn = vy.atan2(vx) / std::f32::consts::TAU + 0.5 / FLOW_SECTORS as f32;
    let sector = (turn.rem_euclid(1.0) * FLOW_SECTORS as f32) as u8 % FLOW_SECTORS;
    let bin = FLOW_SPEED_BOUNDS.iter().filter(|&&b| speed >= b).count() as u8;
    code::FLOW_FIRST + sector * FLOW_SPEEDS + bin
}

/// The colour of flow direction `sector` at speed bin `bin`: the hue turns with the direction
/// (red along +x, then yellow, green, cyan, blue, magenta), and faster is brighter.
pub fn flow_colour(sector: u8, bin: u8) -> [u8; 3] {
    let hue = sector as f32 / FLOW_SECTORS as f32 * 6.0;
    let value = 0.45 + 0.55 * bin as f32 / (FLOW_SPEEDS - 1) as f32;
    let x = 1.0 - ((hue % 2.0) - 1.0).abs();
    let (r, g, b) = match hue as u8 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    [r, g, b].map(|c: f32| (c * value * 255.0).round() as u8)
}

/// Everything that decides which voxels are drawn and how. The grids it refers to (a
/// highlight, the semantics of a diff) are borrowed, never copied.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LayerOptions<'a> {
    /// The panel.
    pub layer: Layer,
    /// Classes not drawn (by id).
    pub hidden_classes: Vec<u8>,
    /// Only z indices in this inclusive range are drawn.
    pub z_range: Option<(usize, usize)>,
    /// Voxels drawn highlighted (1 = highlighted), e.g. a selection or a GO instance.
    pub highlight: Option<&'a Dense3<u8>>,
    /// Draw the difference against these semantics instead of the layer: added, removed and
    /// relabelled voxels in three colours, unchanged voxels hidden.
    pub diff_against: Option<&'a Dense3<u8>>,
    /// The flow layer's velocity per voxel (C order, m/s), when the label has flow.
    pub flow: Option<&'a [[f32; 2]]>,
    /// Mask panels: free unobserved voxels are drawn grey only in this many bottom layers of the
    /// grid, so that the unobserved air does not cover the scene; occupied unobserved voxels are
    /// always grey. `None` draws every unobserved voxel.
    pub unobserved_free_layers: Option<usize>,
}

/// The official panels' look: free unobserved space shown as the floor of the grid (the real
/// Occ3D-nuScenes frames have their road in the bottom layer).
pub const OFFICIAL_UNOBSERVED_FLOOR: usize = 1;

/// The display code of one voxel of a label under some options.
struct Coder<'a> {
    options: &'a LayerOptions<'a>,
    free: u8,
    sem: &'a [u8],
    lidar: &'a [u8],
    camera: &'a [u8],
    hidden: [bool; 256],
    nz: usize,
    free_grey_k: usize,
    diff: Option<&'a [u8]>,
    highlight: Option<&'a [u8]>,
    flow: Option<&'a [[f32; 2]]>,
}

impl<'a> Coder<'a> {
    fn new(label: &'a OccLabel, options: &'a LayerOptions<'a>) -> Coder<'a> {
        let mut hidden = [false; 256];
        for &c in &options.hidden_classes {
            hidden[c as usize] = true;
        }
        let nz = label.grid.dims[2];
        Coder {
            options,
            free: label.taxonomy().free_id(),
            sem: label.semantics.as_slice(),
            lidar: label.mask_lidar.as_slice(),
            camera: label.mask_camera.as_slice(),
            hidden,
            nz,
            free_grey_k: options.unobserved_free_layers.unwrap_or(nz),
            diff: options.diff_against.as_ref().map(|d| d.as_slice()),
            highlight: options.highlight.as_ref().map(|h| h.as_slice()),
            flow: options.flow,
        }
    }

    /// The code of voxel `i`, at height `k` (`i % nz`, which callers know without a division).
    fn code(&self, i: usize, k: usize) -> u8 {
        let free = self.free;
        if self
            .options
            .z_range
            .is_some_and(|(lo, hi)| k < lo || k > hi)
        {
            return code::EMPTY;
        }
        let s = self.sem[i];
        let c = if let Some(other) = self.diff {
            match classify(s, other[i], free) {
                Some(VoxelChange::Added) => code::ADDED,
                Some(VoxelChange::Removed) => code::REMOVED,
                Some(VoxelChange::Relabelled) => code::RELABELLED,
                None => code::EMPTY,
            }
        } else if self.hidden[s as usize] {
            code::EMPTY
        } else {
            match self.options.layer {
                Layer::Semantics if s == free => code::EMPTY,
                Layer::Semantics => s + 1,
                Layer::Flow if s == free => code::EMPTY,
                Layer::Flow => self.flow.map_or(code::STILL, |f| flow_code(f[i])),
                _ if self.lidar[i] == 0 && (s != free || k < self.free_grey_k) => code::UNOBSERVED,
                _ if self.lidar[i] == 0 => code::EMPTY,
                _ if s == free => code::EMPTY,
                Layer::CameraMask if self.camera[i] == 0 => code::LIDAR_ONLY,
                _ => s + 1,
            }
        };
        if c != code::EMPTY && self.highlight.is_some_and(|h| h[i] != 0) {
            c + code::HIGHLIGHT
        } else {
            c
        }
    }
}

/// One display code per voxel for `label` under `options`.
pub fn display_codes(label: &OccLabel, options: &LayerOptions) -> Dense3<u8> {
    let coder = Coder::new(label, options);
    let nz = coder.nz;
    let mut data = vec![code::EMPTY; label.grid.len()];
    // 256 columns at a time; within a column the height is the position.
    let per_chunk = nz.max(1) * 256;
    data.par_chunks_mut(per_chunk)
        .enumerate()
        .for_each(|(c, chunk)| {
            for (col, column) in chunk.chunks_mut(nz.max(1)).enumerate() {
                let first = c * per_chunk + col * nz;
                for (k, out) in column.iter_mut().enumerate() {
                    *out = coder.code(first + k, k);
                }
            }
        });
    Dense3::from_vec(label.grid.dims, data).expect("grid-sized")
}

/// Brings `codes` (the display codes of `label` under `options` before some of its voxels
/// changed) up to date at the flat indices `voxels`, the only ones that changed.
pub fn update_display_codes(
    codes: &mut Dense3<u8>,
    label: &OccLabel,
    options: &LayerOptions,
    voxels: &[u32],
) {
    let coder = Coder::new(label, options);
    let out = codes.as_mut_slice();
    for &v in voxels {
        let i = v as usize;
        out[i] = coder.code(i, i % coder.nz);
    }
}

/// RGBA colour of every display code for a label's taxonomy.
pub fn palette(label: &OccLabel) -> [[u8; 4]; 256] {
    let mut p = [[0u8, 0, 0, 255]; 256];
    for c in label.taxonomy().classes {
        let [r, g, b] = c.color;
        p[c.id as usize + 1] = [r, g, b, 255];
    }
    p[code::UNOBSERVED as usize] = [128, 128, 128, 255];
    p[code::LIDAR_ONLY as usize] = [255, 255, 255, 255];
    p[code::ADDED as usize] = [40, 200, 60, 255];
    p[code::REMOVED as usize] = [220, 40, 40, 255];
    p[code::RELABELLED as usize] = [250, 200, 20, 255];
    p[code::STILL as usize] = [150, 150, 160, 255];
    for sector in 0..FLOW_SECTORS {
        for bin in 0..FLOW_SPEEDS {
            let [r, g, b] = flow_colour(sector, bin);
            p[(code::FLOW_FIRST + sector * FLOW_SPEEDS + bin) as usize] = [r, g, b, 255];
        }
    }
    for i in 0..code::HIGHLIGHT as usize {
        let [r, g, b, a] = p[i];
        let mix = |v: u8, t: u8| ((v as u16 + t as u16) / 2) as u8;
        p[i + code::HIGHLIGHT as usize] = [mix(r, 255), mix(g, 235), mix(b, 0), a];
    }
    p
}

/// [`palette`] with the background classes faded towards grey, so that objects stand out.
pub fn muted_palette(label: &OccLabel) -> [[u8; 4]; 256] {
    let mut p = palette(label);
    for c in label.taxonomy().classes {
        if STATIC_CLASSES.contains(&c.name) {
            for code in [
                c.id as usize + 1,
                c.id as usize + 1 + code::HIGHLIGHT as usize,
            ] {
                let [r, g, b, a] = p[code];
                let grey = ((r as u16 + g as u16 + b as u16) / 3) as u8;
                let fade = |v: u8| ((v as u16 + 3 * grey as u16 + 160) / 5) as u8;
                p[code] = [fade(r), fade(g), fade(b), a];
            }
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use occ3d_core::grid::GridSpec;
    use occ3d_core::label::Flavour;

    fn label() -> OccLabel {
        let g = GridSpec {
            min: [0.0; 3],
            voxel_size: [1.0; 3],
            dims: [1, 1, 5],
        };
        let mut l = OccLabel::empty(g, Flavour::Nuscenes);
        // k: 0 car seen by both, 1 car LiDAR only, 2 free observed, 3 free unobserved, 4 road unobserved
        l.semantics = Dense3::from_vec([1, 1, 5], vec![4, 4, 17, 17, 11]).unwrap();
        l.mask_lidar = Dense3::from_vec([1, 1, 5], vec![1, 1, 1, 0, 0]).unwrap();
        l.mask_camera = Dense3::from_vec([1, 1, 5], vec![1, 0, 0, 0, 0]).unwrap();
        l
    }

    #[test]
    fn panels_follow_the_official_figure() {
        let l = label();
        let codes = |layer| {
            display_codes(
                &l,
                &LayerOptions {
                    layer,
                    ..Default::default()
                },
            )
            .into_vec()
        };
        assert_eq!(codes(Layer::Semantics), vec![5, 5, 0, 0, 12]);
        assert_eq!(
            codes(Layer::LidarMask),
            vec![5, 5, 0, code::UNOBSERVED, code::UNOBSERVED]
        );
        assert_eq!(
            codes(Layer::CameraMask),
            vec![5, code::LIDAR_ONLY, 0, code::UNOBSERVED, code::UNOBSERVED]
        );
        // With the official floor only the unobserved free voxel of layer 0 would stay grey;
        // here layer 3 is free and unobserved and so is hidden, the road at 4 stays grey.
        let floor = LayerOptions {
            layer: Layer::LidarMask,
            unobserved_free_layers: Some(1),
            ..Default::default()
        };
        assert_eq!(
            display_codes(&l, &floor).into_vec(),
            vec![5, 5, 0, 0, code::UNOBSERVED]
        );
    }

    #[test]
    fn updating_the_changed_voxels_equals_recomputing_every_code() {
        use occ3d_core::rng::Rng;
        let mut r = Rng::new(3);
        let grid = occ3d_core::grid::GridSpec::from_range([0.0, 0.0, 0.0, 8.0, 8.0, 4.0], [0.4; 3])
            .unwrap();
        let mut l = OccLabel::empty(grid, occ3d_core::label::Flavour::Nuscenes);
        let random = |r: &mut Rng, l: &mut OccLabel| {
            let f = r.below(grid.len() as u64) as usize;
            l.semantics.as_mut_slice()[f] = r.below(18) as u8;
            l.mask_lidar.as_mut_slice()[f] = r.below(2) as u8;
            l.mask_camera.as_mut_slice()[f] = r.below(2) as u8;
            f as u32
        };
        for _ in 0..2000 {
            random(&mut r, &mut l);
        }
        for layer in [Layer::Semantics, Layer::LidarMask, Layer::CameraMask] {
            let o = LayerOptions {
                layer,
                hidden_classes: vec![4],
                unobserved_free_layers: Some(2),
                ..Default::default()
            };
            let mut codes = display_codes(&l, &o);
            let mut edited = l.clone();
            let changed: Vec<u32> = (0..300).map(|_| random(&mut r, &mut edited)).collect();
            update_display_codes(&mut codes, &edited, &o, &changed);
            assert_eq!(codes, display_codes(&edited, &o), "{layer:?}");
        }
    }

    #[test]
    fn flow_codes_follow_direction_and_speed() {
        // Hand-placed: +x slow, +y fast, -x just past a speed bound, a sector boundary.
        let code = |sector: u8, bin: u8| code::FLOW_FIRST + sector * FLOW_SPEEDS + bin;
        assert_eq!(flow_code([0.1, 0.1]), code::STILL);
        assert_eq!(flow_code([0.5, 0.0]), code(0, 0));
        assert_eq!(flow_code([0.0, 10.0]), code(4, 3));
        assert_eq!(flow_code([-3.0, 0.0]), code(8, 2));
        assert_eq!(flow_code([0.0, -2.0]), code(12, 1));
        // 11.25 degrees is the edge between sectors 0 and 1; just under stays in 0.
        let a = 11.0f32.to_radians();
        assert_eq!(flow_code([a.cos() * 2.0, a.sin() * 2.0]), code(0, 1));
        let a = 11.5f32.to_radians();
        assert_eq!(flow_code([a.cos() * 2.0, a.sin() * 2.0]), code(1, 1));
        assert_eq!(
            flow_code([0.5, -0.01]),
            code(0, 0),
            "just below +x is still sector 0"
        );
        assert_eq!(
            code(FLOW_SECTORS - 1, FLOW_SPEEDS - 1),
            code::FLOW_FIRST + 63
        );
        assert_eq!(flow_colour(0, FLOW_SPEEDS - 1), [255, 0, 0]);
        assert_eq!(flow_colour(8, FLOW_SPEEDS - 1), [0, 255, 255]);

        let mut l = label();
        l.semantics = Dense3::from_vec([1, 1, 5], vec![4, 4, 17, 17, 11]).unwrap();
        let flow = [[5.0, 0.0], [0.0, 0.0], [9.0, 9.0], [0.0, 0.0], [0.0, 0.0]];
        let o = LayerOptions {
            layer: Layer::Flow,
            flow: Some(&flow),
            ..Default::default()
        };
        // Free voxels stay empty whatever their flow.
        assert_eq!(
            display_codes(&l, &o).into_vec(),
            vec![code(0, 2), code::STILL, 0, 0, code::STILL]
        );
        let no_flow = LayerOptions {
            layer: Layer::Flow,
            ..Default::default()
        };
        assert_eq!(
            display_codes(&l, &no_flow).into_vec(),
            vec![code::STILL, code::STILL, 0, 0, code::STILL]
        );
    }

    #[test]
    fn filters_slices_highlights_and_diffs() {
        let l = label();
        let highlight = Dense3::from_vec([1, 1, 5], vec![0, 1, 0, 0, 0]).unwrap();
        let o = LayerOptions {
            hidden_classes: vec![11],
            z_range: Some((1, 4)),
            highlight: Some(&highlight),
            ..Default::default()
        };
        assert_eq!(
            display_codes(&l, &o).into_vec(),
            vec![0, 5 + code::HIGHLIGHT, 0, 0, 0]
        );
        let other = Dense3::from_vec([1, 1, 5], vec![4, 7, 11, 17, 17]).unwrap();
        let d = LayerOptions {
            diff_against: Some(&other),
            ..Default::default()
        };
        assert_eq!(
            display_codes(&l, &d).into_vec(),
            vec![0, code::RELABELLED, code::REMOVED, 0, code::ADDED]
        );
        let p = palette(&l);
        assert_eq!(p[5], [255, 158, 0, 255], "car colour");
        assert_ne!(p[code::ADDED as usize], p[code::REMOVED as usize]);
    }
}
