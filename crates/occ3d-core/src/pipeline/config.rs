//! `PipelineConfig`: every knob of the label generation pipeline in one serde struct, read from
//! JSON or TOML. Unknown keys are errors. Where the paper gives a value (`EPS`, `DEPTH_MAX`, the
//! 0.4 m Occ3D-nuScenes grid) it is the default; every other default is ours and documented here
//! and in `docs/PIPELINE.md`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::grid::GridSpec;
use crate::label::Flavour;

/// The whole pipeline's configuration. Each stage has an `enabled` switch for ablation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PipelineConfig {
    /// Target grid (stage 5).
    pub grid: GridConfig,
    /// Stage 1: dynamic/static split.
    pub split: SplitConfig,
    /// Stage 2: multi-frame aggregation.
    pub aggregation: AggregationConfig,
    /// Stage 2a: registration of each sweep to its keyframe before aggregation.
    pub register: RegisterConfig,
    /// Stage 3: KNN label assignment (also labels the mesh samples of stage 4).
    pub knn: KnnConfig,
    /// Stage 3b: what becomes of static points KNN could not label.
    pub unlabelled: UnlabelledConfig,
    /// Stage 4: TSDF mesh of non-ground classes.
    pub mesh: MeshConfig,
    /// Stage 4: local surfaces of the ground classes.
    pub ground: GroundConfig,
    /// Stage 5: voxelisation of the points and samples.
    pub voxelize: VoxelizeConfig,
    /// Stages 6 and 8: LiDAR and camera visibility masks.
    pub visibility: VisibilityConfig,
    /// Stage 7: image-guided refinement.
    pub refine: RefineConfig,
    /// Stage 7b: one-voxel gaps closed.
    pub gaps: GapsConfig,
    /// Stage 9: general-object instances.
    pub general_objects: GeneralObjectsConfig,
    /// Stage 10: flow labels of the annotated objects (off unless asked for).
    pub flow: FlowConfig,
}

/// The target grid: metric range `[xmin, ymin, zmin, xmax, ymax, zmax]` and voxel size.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridConfig {
    /// Metres, ego frame.
    pub range: [f64; 6],
    /// Metres.
    pub voxel_size: [f64; 3],
}

impl Default for GridConfig {
    /// The Occ3D-nuScenes grid: [-40, 40] x [-40, 40] x [-1, 5.4] m at 0.4 m.
    fn default() -> Self {
        let g = GridSpec::OCC3D_NUSCENES;
        GridConfig {
            range: g.range(),
            voxel_size: g.voxel_size,
        }
    }
}

impl GridConfig {
    /// As a [`GridSpec`].
    pub fn spec(&self) -> Result<GridSpec> {
        GridSpec::from_range(self.range, self.voxel_size)
            .map_err(|e| Error::Invalid(format!("config grid: {e}")))
    }
}

/// Stage 1 parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SplitConfig {
    /// Boxes are grown by this many metres on every side before testing points (annotated boxes
    /// are tight; points on the surface and LiDAR range noise fall just outside).
    pub box_margin: f64,
    /// A sweep outside an instance's annotated time span still uses its nearest box when it is
    /// at most this many seconds away (tracks start and end between keyframes).
    pub box_extrapolation_s: f64,
    /// Once stage 2a has corrected a sweep's pose (`register.anchor_instances`), a point stays
    /// an instance's only inside its box grown by this many metres, and the others become
    /// static: `box_margin` also covers the recorded poses' errors, which put the box off its
    /// points.
    pub anchored_box_margin: f64,
    /// Points inside this ego-frame box are the ego vehicle's own and are removed (metres,
    /// `[xmin, ymin, zmin]`); covers the nuScenes Renault Zoe with the rear axle at the origin.
    pub ego_box_min: [f64; 3],
    /// Upper corner of the ego box.
    pub ego_box_max: [f64; 3],
    /// Use the points of a sweep's other LiDARs too (a Waymo frame's four short-range ones);
    /// off keeps the sweep's own LiDAR's returns, both of them, only.
    pub other_lidars: bool,
}

impl Default for SplitConfig {
    fn default() -> Self {
        SplitConfig {
            box_margin: 0.2,
            anchored_box_margin: 0.1,
            box_extrapolation_s: 0.25,
            ego_box_min: [-1.1, -1.05, -0.5],
            ego_box_max: [3.9, 1.05, 2.0],
            other_lidars: true,
        }
    }
}

/// Stage 2 parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AggregationConfig {
    /// Off: a keyframe uses its own sweep only (single-frame points).
    pub enabled: bool,
    /// Static points come from this many sweeps before and after the keyframe's own.
    pub static_window_sweeps: usize,
    /// Leave the keyframe's own sweep out of its label, so that `check` can cast it through the
    /// label as held-out LiDAR returns (an evaluation setting: the default labels use it).
    pub hold_out_keyframe: bool,
    /// Stage 2b (`trails.rs`): static points of the other sweeps that KNN labels with a class
    /// that moves (a box-annotated class found outside every box) are dropped where the
    /// keyframe's own sweep saw through their voxel or hit none of the 26 around it: the trail
    /// of an object no box follows.
    pub drop_trails: bool,
    /// Stage 2c (`mirror.rs`): the points of a rigid symmetric object (barriers, motorcycles,
    /// cones) also count mirrored across its box's planes of symmetry, filling the side no
    /// sensor saw.
    pub mirror_symmetric: bool,
}

impl Default for AggregationConfig {
    fn default() -> Self {
        AggregationConfig {
            enabled: true,
            static_window_sweeps: 20,
            hold_out_keyframe: false,
            drop_trails: true,
            mirror_symmetric: true,
        }
    }
}

/// Stage 2a parameters (see `pipeline/register.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegisterConfig {
    /// Off: sweeps are aggregated with their recorded poses.
    pub enabled: bool,
    /// Metres: the neighbourhood that decides whether a keyframe point is on vertical structure.
    pub neighbour_radius: f64,
    /// Metres: the least z extent of that neighbourhood.
    pub min_height_span: f64,
    /// Metres: both clouds keep one point per cube of this size.
    pub voxel_size: f64,
    /// ICP iterations at most.
    pub iterations: usize,
    /// Metres: the first iteration's correspondence distance (the last uses a third of it).
    pub max_correspondence: f64,
    /// Fewer pairs than this: the sweep keeps its recorded pose.
    pub min_pairs: usize,
    /// Metres: a larger correction is rejected.
    pub max_translation: f64,
    /// Degrees: a larger yaw correction is rejected.
    pub max_yaw_deg: f64,
    /// Place the keyframe's boxes with its recorded pose corrected by the mean of the window's
    /// corrections: each sweep's correction is the keyframe's pose error plus its own, so over
    /// the window the sweeps' own errors average out and the keyframe's remains. Off: boxes go
    /// where the recorded pose puts them, off the registered static world by its error.
    pub anchor_boxes: bool,
    /// Re-express the instances' box-frame points with the corrected pose of the sweep that
    /// measured them (`pipeline/anchor.rs`). Off: with their recorded poses, so an object's
    /// points from different sweeps smear by those poses' errors.
    pub anchor_instances: bool,
}

impl Default for RegisterConfig {
    fn default() -> Self {
        RegisterConfig {
            enabled: true,
            neighbour_radius: 0.5,
            min_height_span: 0.3,
            voxel_size: 0.2,
            iterations: 8,
            max_correspondence: 0.6,
            min_pairs: 200,
            max_translation: 0.5,
            max_yaw_deg: 1.5,
            anchor_boxes: true,
            anchor_instances: true,
        }
    }
}

/// Stage 3 parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KnnConfig {
    /// Neighbours that vote.
    pub k: usize,
    /// Neighbours farther than this (metres) do not vote; a point with no voter stays
    /// unlabelled for stage 3b (`unlabelled`).
    pub max_distance: f64,
}

impl Default for KnnConfig {
    fn default() -> Self {
        KnnConfig {
            k: 5,
            max_distance: 2.0,
        }
    }
}

/// What stage 3b does with static points no labelled neighbour reaches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UnlabelledRule {
    /// `paint` for a scene with 2D masks and no lidarseg, else `height_split`.
    Auto,
    /// Label them by their height above the local ground.
    HeightSplit,
    /// The class of the 2D mask pixel they project to in the keyframe camera that sees them
    /// from nearest (`pipeline/paint.rs`); the height rule where no camera does.
    Paint,
    /// Drop them (their count is still reported).
    Drop,
}

impl UnlabelledRule {
    /// The rule a scene gets: `auto` paints when some keyframe camera has a 2D mask and no
    /// sweep has lidarseg labels, and goes by height otherwise.
    pub fn for_scene(self, has_masks: bool, has_lidarseg: bool) -> UnlabelledRule {
        match self {
            UnlabelledRule::Auto if has_masks && !has_lidarseg => UnlabelledRule::Paint,
            UnlabelledRule::Auto => UnlabelledRule::HeightSplit,
            other => other,
        }
    }
}

/// Stage 3b parameters (see `pipeline/unlabelled.rs`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UnlabelledConfig {
    /// The rule.
    pub rule: UnlabelledRule,
    /// Class of points near the ground.
    pub ground_class: String,
    /// Class of the other points.
    pub other_class: String,
    /// Side of the square ground cells, metres.
    pub cell_size: f64,
    /// The quantile of a cell's point heights taken as its ground.
    pub ground_quantile: f64,
    /// Points at most this far above their cell's ground are ground, metres.
    pub ground_height: f64,
}

impl Default for UnlabelledConfig {
    fn default() -> Self {
        UnlabelledConfig {
            rule: UnlabelledRule::Auto,
            ground_class: "driveable_surface".into(),
            other_class: "manmade".into(),
            cell_size: 2.0,
            ground_quantile: 0.05,
            ground_height: 0.3,
        }
    }
}

/// Stage 4 TSDF parameters (VDBFusion's names).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MeshConfig {
    /// Off: no mesh samples are added.
    pub enabled: bool,
    /// TSDF voxel edge, metres.
    pub voxel_size: f64,
    /// Truncation distance `sdf_trunc`, metres.
    pub truncation: f64,
    /// Surface cells need every corner integrated at least this many times.
    pub min_weight: u32,
    /// Also integrate the free part of each ray (origin to surface - truncation). Slow: every
    /// voxel along every ray; VDBFusion's default is off too.
    pub space_carving: bool,
    /// Mesh samples are spaced at most this far apart (metres).
    pub sample_spacing: f64,
    /// A mesh sample takes the KNN label of labelled points within this distance, else it is
    /// dropped.
    pub label_max_distance: f64,
}

impl Default for MeshConfig {
    fn default() -> Self {
        MeshConfig {
            enabled: false,
            voxel_size: 0.2,
            truncation: 0.5,
            min_weight: 1,
            space_carving: false,
            sample_spacing: 0.1,
            label_max_distance: 0.6,
        }
    }
}

/// Stage 4 ground parameters: planes fitted on a uniform virtual xy grid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GroundConfig {
    /// Off: no ground samples are added.
    pub enabled: bool,
    /// Virtual grid spacing (metres); one plane per cell.
    pub cell_size: f64,
    /// Ground points within this xy distance of the cell centre take part in its fit.
    pub radius: f64,
    /// A cell with fewer than `min_points` within `radius` (the sparse far field, between
    /// LiDAR rings) tries twice the radius, then twice that, up to this (metres; equal to
    /// `radius`: never).
    pub max_radius: f64,
    /// Cells with fewer points are left as they are.
    pub min_points: usize,
    /// Fits whose RMS residual exceeds this (metres) are rejected (curbs, clutter).
    pub max_rms: f64,
}

impl Default for GroundConfig {
    fn default() -> Self {
        GroundConfig {
            enabled: true,
            cell_size: 0.4,
            radius: 0.8,
            max_radius: 6.4,
            min_points: 6,
            max_rms: 0.08,
        }
    }
}

/// Stage 5 parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VoxelizeConfig {
    /// A voxel whose measured points all lie within this distance (metres) of a face shared
    /// with a voxel of the same class that holds more points is left free, as the spill of that
    /// voxel's surface (stage 5a, `spill.rs`); 0 turns it off.
    pub spill_tolerance: f64,
    /// A voxel holding returns with a measured (lidarseg) label takes their majority class, not
    /// that of all its returns, KNN-labelled ones included.
    pub measured_labels_first: bool,
}

impl Default for VoxelizeConfig {
    fn default() -> Self {
        VoxelizeConfig {
            spill_tolerance: 0.04,
            measured_labels_first: true,
        }
    }
}

/// Stage 6 and 8 parameters (LiDAR and camera visibility).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VisibilityConfig {
    /// One camera-visibility ray every this many pixels in each direction.
    pub camera_pixel_stride: u32,
}

impl Default for VisibilityConfig {
    fn default() -> Self {
        VisibilityConfig {
            camera_pixel_stride: 1,
        }
    }
}

/// What image-guided refinement does with a pixel ray that never meets a voxel of its label.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UnmatchedRays {
    /// Change nothing along it: the label may be missing from the grid (beyond the range) or the
    /// 2D mask may be wrong. Sky pixels (no label) are always unmatched.
    #[default]
    Keep,
    /// Free every occupied voxel it traverses before leaving the grid.
    FreeTraversed,
}

/// Stage 7b parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GapsConfig {
    /// Off: free voxels between two of one class stay free.
    pub enabled: bool,
}

impl Default for GapsConfig {
    fn default() -> Self {
        GapsConfig { enabled: true }
    }
}

/// Stage 7 parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RefineConfig {
    /// Off: no voxel is freed by the images.
    pub enabled: bool,
    /// One ray every this many pixels in each direction.
    pub pixel_stride: u32,
    /// Rays that never meet their label.
    pub unmatched: UnmatchedRays,
    /// Class names that refinement never frees.
    pub protect: Vec<String>,
    /// A voxel is freed when at least this share of the rays reaching it pass through it to
    /// their label (0: any one ray frees it, the paper's rule).
    pub min_free_fraction: f64,
    /// Never free a voxel holding a LiDAR return of the keyframe's own sweep.
    pub keep_measured: bool,
    /// Never free a voxel holding points of at least this many sweeps (0: off).
    pub keep_min_sweeps: u32,
    /// A ray votes to free a voxel only when it passes through the box of the voxel's points.
    pub ray_must_meet_points: bool,
    /// Metres by which each voxel's box of points is grown.
    pub point_margin: f64,
    /// A ground voxel that most of its freeing rays pass on their way to ground of another
    /// class takes the class they show most instead of being freed.
    pub relabel_ground: bool,
}

impl Default for RefineConfig {
    fn default() -> Self {
        RefineConfig {
            enabled: true,
            pixel_stride: 1,
            unmatched: UnmatchedRays::Keep,
            protect: Vec::new(),
            min_free_fraction: 0.5,
            keep_measured: true,
            keep_min_sweeps: 1,
            ray_must_meet_points: true,
            point_margin: 0.05,
            relabel_ground: true,
        }
    }
}

/// Stage 9 parameters. Instances are 26-connected components (faces, edges and corners touch).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeneralObjectsConfig {
    /// Off: no `go_instances` array is written.
    pub enabled: bool,
    /// The class whose voxels are grouped.
    pub class: String,
    /// Components smaller than this get no instance id.
    pub min_voxels: usize,
}

impl Default for GeneralObjectsConfig {
    fn default() -> Self {
        GeneralObjectsConfig {
            enabled: true,
            class: "others".into(),
            min_voxels: 1,
        }
    }
}

/// Stage 10 parameters: each voxel of an annotated object gets its box's rigid-body velocity
/// (`pipeline/flow.rs`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlowConfig {
    /// Off: no `flow` array is written.
    pub enabled: bool,
    /// Seconds between an instance's neighbouring annotations beyond which no velocity is taken
    /// from them, doubled for a central difference, as the nuScenes devkit's `box_velocity`
    /// (1.5 s); such an object's voxels get zero.
    pub max_time_diff_s: f64,
}

impl Default for FlowConfig {
    fn default() -> Self {
        FlowConfig {
            enabled: false,
            max_time_diff_s: 1.5,
        }
    }
}

impl PipelineConfig {
    /// The defaults for labels of `flavour`: the same parameters, with the class names of its
    /// taxonomy (Occ3D-Waymo: unlabelled points become `road` or `building`, general objects are
    /// `general_object`). The grid is the 0.4 m grid of both; Occ3D-Waymo's 0.1 m grid is
    /// `grid.voxel_size = [0.1, 0.1, 0.2]` over `[-80, -80, -5, 80, 80, 7.8]`.
    pub fn for_flavour(flavour: Flavour) -> PipelineConfig {
        let mut config = PipelineConfig::default();
        if flavour == Flavour::Waymo {
            config.unlabelled.ground_class = "road".into();
            config.unlabelled.other_class = "building".into();
            config.general_objects.class = "general_object".into();
        }
        config
    }

    /// Reads a `.json` or `.toml` file; unknown keys and bad values name the file. Keys the file
    /// leaves out take the Occ3D-nuScenes defaults.
    pub fn load(path: &Path) -> Result<PipelineConfig> {
        PipelineConfig::load_for(path, Flavour::Nuscenes)
    }

    /// As [`PipelineConfig::load`], with the defaults of labels of `flavour` for the keys the
    /// file leaves out (see [`PipelineConfig::for_flavour`]).
    pub fn load_for(path: &Path, flavour: Flavour) -> Result<PipelineConfig> {
        let (path, text) = PipelineConfig::read_text(path)?;
        PipelineConfig::parse_for(&path, &text, flavour)
    }

    /// A configuration file's path and text, for parsing later with the defaults of the
    /// dataset it is used on (`generate`, the quality suite).
    pub fn read_text(path: &Path) -> Result<(PathBuf, String)> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Ok((path.to_path_buf(), text))
    }

    /// Parses configuration text, TOML when `path` ends in `.toml`, JSON otherwise (`path`
    /// names it in messages).
    pub fn parse(path: &Path, text: &str) -> Result<PipelineConfig> {
        PipelineConfig::parse_for(path, text, Flavour::Nuscenes)
    }

    /// As [`PipelineConfig::parse`], with the defaults of `flavour`. The text is first read onto
    /// the common defaults (so that errors point into it), then its keys are laid over the
    /// flavour's defaults.
    pub fn parse_for(path: &Path, text: &str, flavour: Flavour) -> Result<PipelineConfig> {
        let is_toml = path.extension().is_some_and(|e| e == "toml");
        let bad = |e: String| Error::bad_file(path, e);
        let (config, given): (PipelineConfig, serde_json::Value) = if is_toml {
            let c = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
            let v: toml::Value = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
            (c, serde_json::to_value(v).map_err(|e| bad(e.to_string()))?)
        } else {
            let c = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
            (
                c,
                serde_json::from_str(text).map_err(|e| bad(e.to_string()))?,
            )
        };
        let config = if flavour == Flavour::Nuscenes {
            config
        } else {
            let mut merged =
                serde_json::to_value(PipelineConfig::for_flavour(flavour)).expect("serialisable");
            overlay(&mut merged, given);
            serde_json::from_value(merged).map_err(|e| bad(e.to_string()))?
        };
        config.validate().map_err(|e| bad(e.to_string()))?;
        Ok(config)
    }

    /// Checks value ranges.
    pub fn validate(&self) -> Result<()> {
        self.grid.spec()?;
        let positive = [
            ("mesh.voxel_size", self.mesh.voxel_size),
            ("mesh.truncation", self.mesh.truncation),
            ("mesh.sample_spacing", self.mesh.sample_spacing),
            ("ground.cell_size", self.ground.cell_size),
            ("ground.radius", self.ground.radius),
            ("knn.max_distance", self.knn.max_distance),
            ("unlabelled.cell_size", self.unlabelled.cell_size),
            ("register.neighbour_radius", self.register.neighbour_radius),
            (
                "register.max_correspondence",
                self.register.max_correspondence,
            ),
            ("register.voxel_size", self.register.voxel_size),
            ("flow.max_time_diff_s", self.flow.max_time_diff_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Invalid(format!("{name} must be > 0, got {v}")));
            }
        }
        let strides = [
            ("knn.k", self.knn.k as u64),
            (
                "visibility.camera_pixel_stride",
                self.visibility.camera_pixel_stride as u64,
            ),
            ("refine.pixel_stride", self.refine.pixel_stride as u64),
        ];
        for (name, v) in strides {
            if v == 0 {
                return Err(Error::Invalid(format!("{name} must be at least 1")));
            }
        }
        let spill = self.voxelize.spill_tolerance;
        let half_voxel = self
            .grid
            .voxel_size
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            / 2.0;
        if !(0.0..half_voxel).contains(&spill) {
            return Err(Error::Invalid(format!(
                "voxelize.spill_tolerance must be >= 0 and below half the smallest voxel edge ({half_voxel}), got {spill}"
            )));
        }
        let g = &self.ground;
        if !(g.max_radius >= g.radius && g.max_radius <= 64.0 * g.radius) {
            return Err(Error::Invalid(format!(
                "ground.max_radius must be at least ground.radius ({}) and at most 64 times it, got {}",
                g.radius, g.max_radius
            )));
        }
        let u = &self.unlabelled;
        if !((0.0..=1.0).contains(&u.ground_quantile) && u.ground_height >= 0.0) {
            return Err(Error::Invalid(
                "unlabelled.ground_quantile must be in [0, 1] and unlabelled.ground_height >= 0"
                    .into(),
            ));
        }
        let split = &self.split;
        if !(split.box_margin >= 0.0
            && split.anchored_box_margin >= 0.0
            && split.box_extrapolation_s >= 0.0)
        {
            return Err(Error::Invalid(
                "split.box_margin, split.anchored_box_margin and split.box_extrapolation_s must be >= 0".into(),
            ));
        }
        let non_negative = [
            ("refine.point_margin", self.refine.point_margin),
            ("register.min_height_span", self.register.min_height_span),
            ("register.max_translation", self.register.max_translation),
            ("register.max_yaw_deg", self.register.max_yaw_deg),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Invalid(format!("{name} must be >= 0, got {v}")));
            }
        }
        let a = &self.aggregation;
        if a.hold_out_keyframe && !(a.enabled && a.static_window_sweeps > 0) {
            return Err(Error::Invalid(
                "aggregation.hold_out_keyframe needs aggregation.enabled and \
                 aggregation.static_window_sweeps >= 1 (the label would have no points)"
                    .into(),
            ));
        }
        Ok(())
    }
}

/// Lays the keys of `top` over `base`, object by object; other values replace.
fn overlay(base: &mut serde_json::Value, top: serde_json::Value) {
    match (base, top) {
        (serde_json::Value::Object(b), serde_json::Value::Object(t)) => {
            for (k, v) in t {
                match b.get_mut(&k) {
                    Some(slot) => overlay(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_a_file_leaves_out_take_the_defaults_of_the_labels_flavour() {
        let text = "[grid]\nvoxel_size = [0.1, 0.1, 0.2]\nrange = [-80.0, -80.0, -5.0, 80.0, 80.0, 7.8]\n\n[unlabelled]\nother_class = \"vegetation\"\n";
        let path = Path::new("fine.toml");
        let waymo = PipelineConfig::parse_for(path, text, Flavour::Waymo).unwrap();
        assert_eq!(waymo.grid.spec().unwrap(), GridSpec::OCC3D_WAYMO_FINE);
        assert_eq!(waymo.unlabelled.ground_class, "road");
        assert_eq!(waymo.unlabelled.other_class, "vegetation");
        assert_eq!(waymo.general_objects.class, "general_object");
        assert_eq!(waymo.knn, KnnConfig::default());
        let nuscenes = PipelineConfig::parse(path, text).unwrap();
        assert_eq!(nuscenes.unlabelled.ground_class, "driveable_surface");
        assert_eq!(nuscenes.general_objects.class, "others");
        // Errors still point into the file.
        let e = PipelineConfig::parse_for(path, "[knn]\nk = \"many\"\n", Flavour::Waymo)
            .unwrap_err()
            .to_string();
        assert!(e.contains("fine.toml") && e.contains("line 2"), "{e}");
    }
}
