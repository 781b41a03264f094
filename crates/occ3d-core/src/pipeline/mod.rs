//! The label generation pipeline of the paper (Section 3.3 and the Appendix), one module per
//! stage, all configured by one [`PipelineConfig`]. The stages are numbered in the order they
//! run; `docs/PIPELINE.md`, the config's fields and `--timings` use the same numbers:
//!
//! 1. [`split`]: dynamic/static split by (interpolated, enlarged) boxes, ego points removed;
//! 2. [`aggregate`]: multi-frame aggregation into one cloud per keyframe, each sweep first
//!    aligned to the keyframe by [`register`] (2a, ICP in the ground plane, run for every
//!    keyframe before any is aggregated by [`anchor`], which also corrects the keyframe's pose
//!    that places its boxes and the poses that put the instances' points in their box frames),
//!    then [`trails`] (2b, after stage 3's labels): the points unboxed movers left behind,
//!    and [`mirror`] (2c): symmetric rigid objects' points mirrored about their boxes;
//! 3. [`knn`]: KNN label assignment of unlabelled points, then [`unlabelled`] (3b): for the
//!    static points no labelled neighbour reaches (no lidarseg, far sweeps), the 2D masks'
//!    classes where a camera sees them ([`paint`]) and a height rule;
//! 4. [`tsdf`] + [`surface`] (non-ground mesh) and [`ground`] (fitted ground), sampled densely
//!    and labelled by KNN;
//! 5. [`voxelize`]: onto the target grid, leaving free the voxels only a surface's [`spill`]
//!    reaches (5a),
//! 6. with the LiDAR visibility (Algorithm 1) of the same rays;
//! 7. [`refine`]: image-guided refinement with the 2D semantic masks, weighed by the points'
//!    [`evidence`], then [`gaps`] (7b): one-voxel gaps between two voxels of a class closed;
//! 8. camera visibility (Algorithm 3) of the refined occupancy;
//! 9. [`general_objects`]: connected components of `others`;
//! 10. [`flow`] (off unless `flow.enabled`, `generate --flow`): each annotated object's voxels
//!     get its box's velocity.
//!
//! Refinement runs before camera visibility so that `mask_camera` sees the refined geometry
//! (rays pass where voxels were freed); the paper lists the two the other way round. Stage 3
//! runs inside stage 2's aggregation and stage 6 inside stage 5's voxelisation, so their times
//! are counted there (`--timings`: "2-3 aggregate and KNN labels", "5-6 voxelize and LiDAR
//! visibility").

pub mod aggregate;
pub mod anchor;
pub mod config;
pub mod evidence;
pub mod flow;
pub mod gaps;
pub mod general_objects;
pub mod ground;
pub mod knn;
pub mod mirror;
pub mod output;
pub mod paint;
pub mod refine;
pub mod register;
pub mod spill;
pub mod split;
pub mod surface;
pub mod timings;
pub mod trails;
pub mod tsdf;
pub mod unlabelled;
pub mod voxelize;
pub mod window;

use std::path::Path;

use glam::Vec3;

pub use config::PipelineConfig;
pub use timings::Timings;

use crate::error::{Error, Result};
use crate::geometry::PinholeCamera;
use crate::grid::GridSpec;
use crate::label::{Flavour, OccLabel};
use crate::scene::Sequence;
use crate::visibility::{CameraCaster, CameraVisibilityOptions, camera_mask, field_of_view};
use aggregate::{Cloud, InstanceClouds, Source};
use anchor::KeyframeRegistration;
use config::UnlabelledRule;
use evidence::{EvidencePoint, VoxelEvidence};
use knn::LabelIndex;
use refine::MaskedCamera;
use split::{SplitScene, UNLABELLED};
use tsdf::{Tsdf, TsdfRay};

/// A sequence after the per-sequence stages.
pub struct PreparedSequence<'a> {
    /// The sequence.
    pub seq: &'a Sequence,
    /// What they made of it.
    pub stages: SequenceStages,
}

/// What the per-sequence stages (split, registration, dynamic aggregation) made of a sequence.
pub struct SequenceStages {
    /// Stage 1 output.
    pub split: SplitScene,
    /// Stage 2 per-instance clouds.
    pub instances: InstanceClouds,
    /// Stage 2a per keyframe.
    pub registrations: Vec<KeyframeRegistration>,
}

/// What one keyframe produced, with its intermediate cloud (the ablation scores it).
pub struct KeyframeResult {
    /// The label.
    pub label: OccLabel,
    /// The aggregated, labelled cloud (before mesh samples).
    pub cloud: Cloud,
    /// Counts of what each stage did.
    pub stats: KeyframeStats,
}

/// Counts of one keyframe's stages.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KeyframeStats {
    /// Points in the aggregated cloud.
    pub points: usize,
    /// Static points KNN could not label.
    pub unlabelled: usize,
    /// Of those, labelled by the `unlabelled` rule, painted or by height (the others were
    /// dropped).
    pub labelled_by_rule: usize,
    /// Of those, painted from a 2D mask (`unlabelled.rule` `paint`, or `auto` on a scene with
    /// masks and no lidarseg).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub painted: usize,
    /// Sweeps whose pose stage 2a corrected.
    #[serde(default)]
    pub registered_sweeps: usize,
    /// Sweeps of the aggregation window left out because they could not be read.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub skipped_sweeps: usize,
    /// Static points dropped as the trails of unboxed movers (stage 2b).
    #[serde(default)]
    pub trail_points: usize,
    /// TSDF bricks allocated.
    pub tsdf_bricks: usize,
    /// Mesh quads.
    pub mesh_quads: usize,
    /// Labelled mesh samples.
    pub mesh_samples: usize,
    /// Labelled ground samples.
    pub ground_samples: usize,
    /// Voxels freed by refinement.
    pub refined_voxels: usize,
    /// Ground voxels refinement gave another ground class (`refine.relabel_ground`).
    #[serde(default)]
    pub relabelled_ground: usize,
    /// Free voxels given the class of the two on either side (stage 7b).
    #[serde(default)]
    pub gaps_filled: usize,
    /// Cameras with a 2D mask.
    pub masked_cameras: usize,
    /// General-object instances.
    pub general_objects: usize,
}

impl KeyframeStats {
    /// Adds another keyframe's counts (a run's totals).
    pub fn add(&mut self, s: &KeyframeStats) {
        self.points += s.points;
        self.unlabelled += s.unlabelled;
        self.labelled_by_rule += s.labelled_by_rule;
        self.painted += s.painted;
        self.registered_sweeps += s.registered_sweeps;
        self.skipped_sweeps += s.skipped_sweeps;
        self.trail_points += s.trail_points;
        self.tsdf_bricks += s.tsdf_bricks;
        self.mesh_quads += s.mesh_quads;
        self.mesh_samples += s.mesh_samples;
        self.ground_samples += s.ground_samples;
        self.refined_voxels += s.refined_voxels;
        self.relabelled_ground += s.relabelled_ground;
        self.gaps_filled += s.gaps_filled;
        self.masked_cameras += s.masked_cameras;
        self.general_objects += s.general_objects;
    }
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Runs the per-sequence stages.
pub fn prepare<'a>(
    seq: &'a Sequence,
    config: &PipelineConfig,
    timings: &Timings,
) -> Result<PreparedSequence<'a>> {
    let mut split = timings.time("1 split", || split::split_sequence(seq, &config.split))?;
    let registrations = timings.time("2-3 aggregate and KNN labels", || {
        let registrations = anchor::register_sequence(seq, &split, config);
        anchor::anchor_instances(seq, &mut split, &registrations, config);
        registrations
    });
    let instances = timings.time("2-3 aggregate and KNN labels", || {
        aggregate::instance_clouds(&split, &config.knn)
    });
    Ok(PreparedSequence {
        seq,
        stages: SequenceStages {
            split,
            instances,
            registrations,
        },
    })
}

/// What keyframe `kf`'s voxels and LiDAR mask are made from: its aggregated, labelled cloud and
/// the labelled mesh and ground samples (stages 2 to 4).
pub struct KeyframeCloud {
    /// The aggregated cloud.
    pub cloud: Cloud,
    /// Mesh and ground samples.
    pub samples: Vec<Vec3>,
    /// Their classes.
    pub sample_labels: Vec<u8>,
    /// What the stages did so far.
    pub stats: KeyframeStats,
    /// The keyframe's masked cameras, when stage 3b read them to paint (refinement takes them
    /// instead of reading the masks again).
    pub masked_cameras: Option<Vec<MaskedCamera>>,
}

/// Runs stages 2 to 4 for keyframe `kf`: aggregation, KNN labels, mesh and ground samples.
pub fn keyframe_cloud(
    prep: &PreparedSequence<'_>,
    kf: usize,
    config: &PipelineConfig,
    timings: &Timings,
) -> Result<KeyframeCloud> {
    let grid = config.grid.spec()?;
    let seq = prep.seq;
    let taxonomy = seq.flavour.taxonomy();
    let ground = ground::GroundClasses::of(taxonomy);
    let height_classes = unlabelled::HeightClasses::of(&config.unlabelled, taxonomy)?;
    let painters = match unlabelled_rule(seq, config) {
        UnlabelledRule::Paint => Some(timings.time("2-3 aggregate and KNN labels", || {
            masked_cameras(seq, kf, &keyframe_cameras(seq, kf))
        })?),
        _ => None,
    };
    let (cloud, report) = timings.time("2-3 aggregate and KNN labels", || {
        aggregate::aggregate_keyframe(
            seq,
            (&prep.stages.split, &prep.stages.instances),
            (kf, &prep.stages.registrations[kf]),
            config,
            (height_classes, painters.as_deref().unwrap_or_default()),
        )
    })?;
    if cloud.is_empty() {
        return Err(Error::Invalid(format!(
            "keyframe {}: no labelled LiDAR points (empty frame)",
            seq.keyframes[kf].token
        )));
    }
    let mut stats = KeyframeStats {
        points: cloud.len(),
        unlabelled: report.knn_missed,
        labelled_by_rule: report.by_rule,
        painted: report.painted,
        registered_sweeps: report.registered_sweeps,
        skipped_sweeps: report.skipped_sweeps,
        trail_points: report.trail_points,
        ..KeyframeStats::default()
    };
    let (mut samples, mut sample_labels) = (Vec::new(), Vec::new());
    if config.mesh.enabled {
        let (s, l) = timings.time("4 mesh", || {
            mesh_samples(&grid, &cloud, config, ground, &mut stats)
        });
        stats.mesh_samples = s.len();
        samples.extend(s);
        sample_labels.extend(l);
    }
    if config.ground.enabled {
        let (s, l) = timings.time("4 ground", || ground_samples(&grid, &cloud, config, ground));
        stats.ground_samples = s.len();
        samples.extend(s);
        sample_labels.extend(l);
    }
    Ok(KeyframeCloud {
        cloud,
        samples,
        sample_labels,
        stats,
        masked_cameras: painters,
    })
}

/// Runs the per-keyframe stages for keyframe `kf`.
pub fn generate_keyframe(
    prep: &PreparedSequence<'_>,
    kf: usize,
    config: &PipelineConfig,
    timings: &Timings,
    cameras_cast_by: &dyn CameraCaster,
) -> Result<KeyframeResult> {
    let grid = config.grid.spec()?;
    let seq = prep.seq;
    let taxonomy = seq.flavour.taxonomy();
    let KeyframeCloud {
        cloud,
        samples,
        sample_labels,
        mut stats,
        masked_cameras: painted_with,
    } = keyframe_cloud(prep, kf, config, timings)?;
    let vis = timings.time("5-6 voxelize and LiDAR visibility", || {
        voxelize::voxelize(
            &grid,
            taxonomy,
            &cloud,
            (&samples, &sample_labels),
            &config.voxelize,
        )
    })?;
    let mask_lidar = vis.mask();
    let mut semantics = vis.label;
    let cameras = keyframe_cameras(seq, kf);
    if config.refine.enabled {
        let masked = match painted_with {
            Some(masked) => masked,
            None => timings.time("7 refine", || masked_cameras(seq, kf, &cameras))?,
        };
        stats.masked_cameras = masked.len();
        let r = &config.refine;
        // Without a 2D mask nothing is freed, so the points' evidence is not needed.
        let wants_evidence = r.keep_measured || r.keep_min_sweeps > 0 || r.ray_must_meet_points;
        let evidence = (wants_evidence && !masked.is_empty()).then(|| {
            timings.time("7 refine", || {
                voxel_evidence(&grid, &cloud, &samples, r.point_margin)
            })
        });
        let refined = timings.time("7 refine", || {
            refine::refine(
                &grid,
                taxonomy,
                &mut semantics,
                &masked,
                &config.refine,
                evidence.as_ref(),
            )
        })?;
        stats.refined_voxels = refined.freed;
        stats.relabelled_ground = refined.relabelled;
    }
    let free = taxonomy.free_id();
    if config.gaps.enabled {
        let ground = ground::GroundClasses::of(taxonomy);
        stats.gaps_filled =
            timings.time("7b gaps", || gaps::fill_gaps(&mut semantics, free, ground));
    }
    let mask_camera = timings.time("8 camera visibility", || {
        let occupied = semantics.map(|s| u8::from(s != free));
        let options = CameraVisibilityOptions {
            pixel_stride: config.visibility.camera_pixel_stride,
        };
        cameras_cast_by
            .observed(&grid, &occupied, &cameras, options)
            .and_then(|o| camera_mask(&o, &mask_lidar))
    })?;
    let go_instances = if config.general_objects.enabled {
        let class = taxonomy
            .id_of(&config.general_objects.class)
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "general_objects.class: {} is not a {} class",
                    config.general_objects.class, taxonomy.name
                ))
            })?;
        let ids = timings.time("9 general objects", || {
            general_objects::general_objects(&semantics, class, config.general_objects.min_voxels)
        })?;
        stats.general_objects = ids.as_slice().iter().copied().max().unwrap_or(0) as usize;
        Some(ids)
    } else {
        None
    };
    let flow = config.flow.enabled.then(|| {
        let keyframe = &seq.keyframes[kf];
        // The anchored pose that placed the boxes (stage 2a).
        let ego_to_global =
            &prep.stages.registrations[kf].ego_to_global(&seq.sweeps[keyframe.lidar].ego_to_global);
        timings.time("10 flow", || {
            flow::box_flow(
                &grid,
                taxonomy,
                &semantics,
                &prep.stages.split.instances,
                (keyframe.timestamp, ego_to_global),
                &config.flow,
            )
        })
    });
    let waymo = seq.flavour == Flavour::Waymo;
    let infov = match waymo {
        true => Some(timings.time("8 camera visibility", || field_of_view(&grid, &cameras))?),
        false => None,
    };
    let label = OccLabel {
        grid,
        flavour: seq.flavour,
        taxonomy: seq.flavour.taxonomy(),
        semantics,
        mask_lidar,
        mask_camera,
        infov,
        ego2global: waymo.then(|| {
            seq.sweeps[seq.keyframes[kf].lidar]
                .ego_to_global
                .to_matrix()
        }),
        go_instances,
        flow,
    };
    Ok(KeyframeResult {
        label,
        cloud,
        stats,
    })
}

/// Stage 4 for the non-ground classes: TSDF, surface nets, samples labelled by KNN.
/// The evidence of the cloud's points and the mesh and ground samples, voxel by voxel.
fn voxel_evidence(grid: &GridSpec, cloud: &Cloud, samples: &[Vec3], margin: f64) -> VoxelEvidence {
    let points = (0..cloud.len()).map(|i| EvidencePoint {
        position: cloud.points[i],
        sweep: Some(cloud.sweeps[i]),
        current: cloud.sources[i].is_current(),
    });
    let samples = samples.iter().map(|&position| EvidencePoint {
        position,
        sweep: None,
        current: false,
    });
    VoxelEvidence::new(grid, points.chain(samples), margin as f32)
}

fn mesh_samples(
    grid: &GridSpec,
    cloud: &Cloud,
    config: &PipelineConfig,
    ground: ground::GroundClasses,
    stats: &mut KeyframeStats,
) -> (Vec<Vec3>, Vec<u8>) {
    let m = &config.mesh;
    let pad = m.truncation + m.voxel_size;
    let r = grid.range();
    let lattice = GridSpec::from_range(
        [
            r[0] - pad,
            r[1] - pad,
            r[2] - pad,
            r[3] + pad,
            r[4] + pad,
            r[5] + pad,
        ],
        [m.voxel_size; 3],
    )
    .expect("validated sizes");
    let non_ground: Vec<usize> = (0..cloud.len())
        .filter(|&i| !ground.contains(cloud.labels[i]))
        .collect();
    let rays: Vec<TsdfRay> = non_ground
        .iter()
        .map(|&i| TsdfRay {
            origin: cloud.origins[i],
            point: cloud.points[i],
            carve: m.space_carving
                && matches!(cloud.sources[i], Source::Static | Source::StaticCurrent),
        })
        .collect();
    let tsdf = Tsdf::integrate(lattice, m.truncation, &rays);
    let mesh = surface::surface_nets(&tsdf, m.min_weight);
    stats.tsdf_bricks = tsdf.num_bricks();
    stats.mesh_quads = mesh.quads.len();
    let samples = surface::sample_quads(&mesh, m.sample_spacing);
    let ref_points: Vec<Vec3> = non_ground.iter().map(|&i| cloud.points[i]).collect();
    let ref_labels: Vec<u8> = non_ground.iter().map(|&i| cloud.labels[i]).collect();
    let index = LabelIndex::new(&ref_points, &ref_labels, m.label_max_distance);
    keep_labelled(samples, &index, config.knn.k)
}

/// Stage 4 for the ground classes: fitted planes, samples labelled by KNN.
fn ground_samples(
    grid: &GridSpec,
    cloud: &Cloud,
    config: &PipelineConfig,
    ground: ground::GroundClasses,
) -> (Vec<Vec3>, Vec<u8>) {
    let g = &config.ground;
    let idx: Vec<usize> = (0..cloud.len())
        .filter(|&i| ground.contains(cloud.labels[i]))
        .collect();
    let points: Vec<Vec3> = idx.iter().map(|&i| cloud.points[i]).collect();
    let labels: Vec<u8> = idx.iter().map(|&i| cloud.labels[i]).collect();
    let r = grid.range();
    let samples = ground::fit_ground(
        &points,
        &labels,
        [r[0], r[1], r[3], r[4]],
        g,
        config.mesh.sample_spacing,
        config.knn.k,
    );
    let (near, grown): (Vec<_>, Vec<_>) = samples.into_iter().partition(|s| s.label.is_none());
    let index = LabelIndex::new(&points, &labels, g.radius);
    let near: Vec<Vec3> = near.into_iter().map(|s| s.position).collect();
    let (mut positions, mut classes) = keep_labelled(near, &index, config.knn.k);
    for s in grown {
        positions.push(s.position);
        classes.push(s.label.expect("partitioned"));
    }
    (positions, classes)
}

/// Labels `samples` by KNN over `index`, dropping those with no labelled neighbour.
fn keep_labelled(samples: Vec<Vec3>, index: &LabelIndex<'_>, k: usize) -> (Vec<Vec3>, Vec<u8>) {
    let labels = index.vote_all(&samples, k);
    samples
        .into_iter()
        .zip(labels)
        .filter(|(_, l)| *l != UNLABELLED)
        .unzip()
}

/// The keyframe's cameras that have a 2D semantic mask, with the mask.
pub fn masked_cameras(
    seq: &Sequence,
    kf: usize,
    cameras: &[PinholeCamera],
) -> Result<Vec<MaskedCamera>> {
    let mut out = Vec::new();
    for (frame, camera) in seq.keyframes[kf].cameras.iter().zip(cameras) {
        let Some(path) = &frame.semantic_path else {
            continue;
        };
        out.push(MaskedCamera {
            camera: camera.clone(),
            mask: load_mask(path, camera)?,
        });
    }
    Ok(out)
}

/// Keyframe `kf`'s cameras in its ego frame.
fn keyframe_cameras(seq: &Sequence, kf: usize) -> Vec<PinholeCamera> {
    let keyframe = &seq.keyframes[kf];
    keyframe
        .cameras
        .iter()
        .map(|c| seq.camera_in_keyframe(keyframe, c))
        .collect()
}

/// The `unlabelled` rule `seq` gets under `config` (`auto` resolved).
pub fn unlabelled_rule(seq: &Sequence, config: &PipelineConfig) -> UnlabelledRule {
    let has_masks = seq
        .keyframes
        .iter()
        .any(|k| k.cameras.iter().any(|c| c.semantic_path.is_some()));
    let has_lidarseg = seq.sweeps.iter().any(|s| s.lidarseg_path.is_some());
    config.unlabelled.rule.for_scene(has_masks, has_lidarseg)
}

/// Reads a 2D semantic mask PNG (8-bit grey, Occ3D ids, 255 = no label) of `camera`'s size.
pub fn load_mask(path: &Path, camera: &PinholeCamera) -> Result<Vec<u8>> {
    let img = crate::io::image::decode_image(path, "2D mask image")?;
    if (img.width(), img.height()) != (camera.width, camera.height) {
        return Err(Error::bad_file(
            path,
            format!(
                "2D mask is {}x{}, camera {} is {}x{}",
                img.width(),
                img.height(),
                camera.name,
                camera.width,
                camera.height
            ),
        ));
    }
    match img {
        image::DynamicImage::ImageLuma8(g) => Ok(g.into_raw()),
        other => Err(Error::bad_file(
            path,
            format!("2D mask must be 8-bit greyscale, found {:?}", other.color()),
        )),
    }
}
