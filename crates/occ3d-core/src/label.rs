//! `OccLabel`: one frame of occupancy ground truth (semantics, LiDAR and camera visibility masks,
//! optional Waymo field-of-view mask, ego pose and general-object instances) on its grid.

use crate::grid::{Dense3, GridSpec, unflat};
use crate::taxonomy::{OCC3D_NUSCENES, OCC3D_WAYMO, Taxonomy};

/// Which release a label follows; decides key names and class ids in files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flavour {
    /// Occ3D-nuScenes (`semantics`, `mask_lidar`, `mask_camera`).
    Nuscenes,
    /// Occ3D-Waymo (`voxel_label`, `origin_voxel_state`, `final_voxel_state`, `infov`).
    Waymo,
}

impl Flavour {
    /// The class set of this flavour.
    pub fn taxonomy(self) -> &'static Taxonomy {
        match self {
            Flavour::Nuscenes => &OCC3D_NUSCENES,
            Flavour::Waymo => &OCC3D_WAYMO,
        }
    }
}

/// Semantic occupancy of one frame. Masks hold 0 (unobserved) or 1 (observed).
#[derive(Clone, Debug, PartialEq)]
pub struct OccLabel {
    /// Metric grid the arrays live on.
    pub grid: GridSpec,
    /// Release flavour (file keys, and the classes when the label was read from Occ3D).
    pub flavour: Flavour,
    /// The classes `semantics` holds: the flavour's, or those of the format the label was read
    /// from (`formats::FormatLabel::to_occ_label`), which the inspector shows but Occ3D files
    /// cannot hold.
    pub taxonomy: &'static Taxonomy,
    /// Class id per voxel; `taxonomy().free_id()` marks free space.
    pub semantics: Dense3<u8>,
    /// 1 where the aggregated LiDAR observed the voxel (hit or traversed).
    pub mask_lidar: Dense3<u8>,
    /// 1 where the current cameras observe the voxel (a subset of `mask_lidar`).
    pub mask_camera: Dense3<u8>,
    /// Waymo only: 1 inside the field of view of the cameras.
    pub infov: Option<Dense3<u8>>,
    /// Waymo only: the ego -> global pose, row-major 4x4.
    pub ego2global: Option<[[f64; 4]; 4]>,
    /// General-object instance id per voxel (0 = none), when computed.
    pub go_instances: Option<Dense3<u16>>,
    /// Per-voxel flow `[vx, vy]` (m/s, the label's frame, C order), when the label has flow
    /// (`generate --flow`, OpenOcc v2); written as `flow` (`io::flow`).
    pub flow: Option<Vec<[f32; 2]>>,
}

impl OccLabel {
    /// A nuScenes label of `semantics` on `grid`, every voxel observed by LiDAR and cameras
    /// (hand-made cases in tests).
    #[cfg(test)]
    pub(crate) fn observed(grid: GridSpec, semantics: Vec<u8>) -> OccLabel {
        let n = grid.len();
        OccLabel {
            semantics: Dense3::from_vec(grid.dims, semantics).expect("grid-sized"),
            mask_lidar: Dense3::from_vec(grid.dims, vec![1; n]).expect("grid-sized"),
            mask_camera: Dense3::from_vec(grid.dims, vec![1; n]).expect("grid-sized"),
            ..OccLabel::empty(grid, Flavour::Nuscenes)
        }
    }

    /// An all-free, all-unobserved label on `grid`.
    pub fn empty(grid: GridSpec, flavour: Flavour) -> OccLabel {
        let free = flavour.taxonomy().free_id();
        OccLabel {
            grid,
            flavour,
            taxonomy: flavour.taxonomy(),
            semantics: Dense3::filled(grid.dims, free),
            mask_lidar: Dense3::filled(grid.dims, 0),
            mask_camera: Dense3::filled(grid.dims, 0),
            infov: None,
            ego2global: None,
            go_instances: None,
            flow: None,
        }
    }

    /// The class set.
    pub fn taxonomy(&self) -> &'static Taxonomy {
        self.taxonomy
    }

    /// Whether the classes are the flavour's own, so that an Occ3D file can hold the label.
    pub fn has_release_classes(&self) -> bool {
        self.taxonomy == self.flavour.taxonomy()
    }

    /// Voxel count per class id.
    pub fn class_histogram(&self) -> Vec<u64> {
        histogram(self.semantics.as_slice(), self.taxonomy().num_classes())
    }

    /// Voxel count per class id among voxels where `mask` is set.
    pub fn masked_histogram(&self, mask: &Dense3<u8>) -> Vec<u64> {
        let mut h = vec![0u64; self.taxonomy().num_classes()];
        for (&s, &m) in self.semantics.as_slice().iter().zip(mask.as_slice()) {
            if m != 0 {
                h[s as usize] += 1;
            }
        }
        h
    }

    /// Occupancy (1 where the voxel is not free).
    pub fn occupancy(&self) -> Dense3<u8> {
        let free = self.taxonomy().free_id();
        self.semantics.map(|s| u8::from(s != free))
    }

    /// Checks the invariants: array shapes equal the grid, class ids in range, masks 0/1.
    /// Returns a description of the first violation.
    pub fn validate(&self) -> Result<(), String> {
        let dims = self.grid.dims;
        let named: [(&str, [usize; 3]); 3] = [
            ("semantics", self.semantics.dims()),
            ("mask_lidar", self.mask_lidar.dims()),
            ("mask_camera", self.mask_camera.dims()),
        ];
        for (name, d) in named {
            if d != dims {
                return Err(format!("{name} has shape {d:?}, the grid is {dims:?}"));
            }
        }
        check_class_ids(
            self.semantics.as_slice(),
            dims,
            self.taxonomy(),
            "semantics",
        )?;
        for (name, m) in [
            ("mask_lidar", &self.mask_lidar),
            ("mask_camera", &self.mask_camera),
        ] {
            check_binary(m.as_slice(), dims, name)?;
        }
        if let Some(infov) = &self.infov {
            if infov.dims() != dims {
                return Err(format!(
                    "infov has shape {:?}, the grid is {dims:?}",
                    infov.dims()
                ));
            }
            check_binary(infov.as_slice(), dims, "infov")?;
        }
        if let Some(go) = &self.go_instances
            && go.dims() != dims
        {
            return Err(format!(
                "go_instances has shape {:?}, the grid is {dims:?}",
                go.dims()
            ));
        }
        if let Some(flow) = &self.flow {
            check_flow(flow, dims)?;
        }
        Ok(())
    }
}

/// Fails when `flow` is not one finite `[vx, vy]` per voxel of a grid of `dims`, naming the
/// first voxel that is not finite.
pub fn check_flow(flow: &[[f32; 2]], dims: [usize; 3]) -> Result<(), String> {
    let n: usize = dims.iter().product();
    if flow.len() != n {
        return Err(format!("flow holds {} voxels, the grid {n}", flow.len()));
    }
    match flow
        .iter()
        .position(|v| !v[0].is_finite() || !v[1].is_finite())
    {
        Some(pos) => Err(format!(
            "flow is not finite at voxel {:?}",
            unflat(dims, pos)
        )),
        None => Ok(()),
    }
}

/// Counts of each value `0..n` in `values` (values >= n are ignored).
pub fn histogram(values: &[u8], n: usize) -> Vec<u64> {
    let mut full = [0u64; 256];
    for &v in values {
        full[v as usize] += 1;
    }
    full[..n].to_vec()
}

/// Fails naming the first voxel (of C-order `values` shaped `dims`) whose class id is outside
/// the taxonomy.
pub fn check_class_ids(
    values: &[u8],
    dims: [usize; 3],
    taxonomy: &Taxonomy,
    what: &str,
) -> Result<(), String> {
    let n = taxonomy.num_classes() as u8;
    // A vectorised max first; the position is only searched for when something is wrong.
    if values.iter().copied().max().unwrap_or(0) < n {
        return Ok(());
    }
    if let Some(pos) = values.iter().position(|&v| v >= n) {
        let bad = values.iter().filter(|&&v| v >= n).count();
        let ijk = unflat(dims, pos);
        return Err(format!(
            "{what} has class id {} at voxel {ijk:?} ({bad} voxels out of range); {} ids are 0..{}",
            values[pos],
            taxonomy.name,
            n - 1
        ));
    }
    Ok(())
}

/// Fails naming the first element (of C-order `values` shaped `dims`) that is neither 0 nor 1.
pub fn check_binary(values: &[u8], dims: [usize; 3], what: &str) -> Result<(), String> {
    if values.iter().copied().max().unwrap_or(0) <= 1 {
        return Ok(());
    }
    if let Some(pos) = values.iter().position(|&v| v > 1) {
        return Err(format!(
            "{what} holds {} at voxel {:?}; masks must be 0 or 1",
            values[pos],
            unflat(dims, pos)
        ));
    }
    Ok(())
}
