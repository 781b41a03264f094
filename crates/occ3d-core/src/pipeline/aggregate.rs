//! Stage 2, multi-frame aggregation: one dense cloud per keyframe in its ego frame. Static points
//! of the sweeps within `aggregation.static_window_sweeps` of the keyframe are accumulated in the
//! global frame and brought into the keyframe's ego frame; every instance annotated in the
//! keyframe contributes all its box-frame points of the whole sequence, placed with the
//! keyframe's box. Unlabelled points get their labels here (stage 3): static ones by KNN over the
//! window's keyframe points, dynamic ones by KNN over their instance's labelled box-frame points,
//! falling back to the instance's category. Symmetric rigid objects also count their points
//! mirrored about their box (stage 2c, `mirror.rs`).

use glam::Vec3;

use super::anchor::KeyframeRegistration;
use super::config::{KnnConfig, PipelineConfig};
use super::knn::assign_labels;
use super::mirror::Symmetry;
use super::paint::paint_unlabelled;
use super::refine::MaskedCamera;
use super::split::{SplitScene, UNLABELLED};
use super::trails::{StaticPoints, trail_points};
use super::unlabelled::{HeightClasses, label_unlabelled};
use super::window::Window;
use crate::error::Result;
use crate::geometry::Pose;
use crate::grid::GridSpec;
use crate::scene::Sequence;
use crate::taxonomy::Taxonomy;

/// Where a point of a keyframe cloud comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// Static scene, measured in another sweep of the window.
    Static,
    /// Static scene, measured in the keyframe's own sweep: exact in the keyframe's frame,
    /// whatever the error of the other sweeps' poses.
    StaticCurrent,
    /// A dynamic instance, measured in the keyframe's own sweep: its ray is real.
    DynamicCurrent,
    /// A dynamic instance measured in another sweep and moved with its box: its ray is only
    /// meaningful near the object.
    DynamicMoved,
}

/// A labelled point cloud in a keyframe's ego frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cloud {
    /// Positions.
    pub points: Vec<Vec3>,
    /// Sensor origin of each point.
    pub origins: Vec<Vec3>,
    /// Occ3D class of each point (never [`UNLABELLED`] after [`aggregate_keyframe`]).
    pub labels: Vec<u8>,
    /// Where each point comes from.
    pub sources: Vec<Source>,
    /// Sweep each point was measured in.
    pub sweeps: Vec<u32>,
    /// Whether each label is measured (lidarseg), not given by KNN, the box category or a rule:
    /// a voxel holding measured labels takes their majority (`voxelize.rs`).
    pub measured_label: Vec<bool>,
}

impl Source {
    /// Measured in the keyframe's own sweep.
    pub fn is_current(self) -> bool {
        matches!(self, Source::StaticCurrent | Source::DynamicCurrent)
    }
}

impl Cloud {
    fn push(
        &mut self,
        p: Vec3,
        origin: Vec3,
        (label, measured): (u8, bool),
        (source, sweep): (Source, usize),
    ) {
        self.points.push(p);
        self.origins.push(origin);
        self.labels.push(label);
        self.measured_label.push(measured);
        self.sources.push(source);
        self.sweeps.push(sweep as u32);
    }

    /// Keeps the points `keep` says yes to.
    pub fn retain(&mut self, keep: impl Fn(usize) -> bool) {
        let idx: Vec<usize> = (0..self.points.len()).filter(|&i| keep(i)).collect();
        self.points = idx.iter().map(|&i| self.points[i]).collect();
        self.origins = idx.iter().map(|&i| self.origins[i]).collect();
        self.labels = idx.iter().map(|&i| self.labels[i]).collect();
        self.sources = idx.iter().map(|&i| self.sources[i]).collect();
        self.sweeps = idx.iter().map(|&i| self.sweeps[i]).collect();
        self.measured_label = idx.iter().map(|&i| self.measured_label[i]).collect();
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// One instance's points over the whole sequence, in its box frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InstanceCloud {
    /// Box-frame positions.
    pub points: Vec<Vec3>,
    /// Box-frame sensor origins.
    pub origins: Vec<Vec3>,
    /// Classes (labelled once per sequence).
    pub labels: Vec<u8>,
    /// Whether each label is measured (lidarseg), not given by KNN or the box category.
    pub measured_label: Vec<bool>,
    /// Sweep each point was measured in.
    pub sweeps: Vec<usize>,
}

/// Dynamic points of every instance over the whole sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceClouds {
    /// In instance order.
    pub per_instance: Vec<InstanceCloud>,
}

/// Collects and labels the dynamic points of every instance.
pub fn instance_clouds(scene: &SplitScene, knn: &KnnConfig) -> InstanceClouds {
    let mut per_instance = vec![InstanceCloud::default(); scene.instances.len()];
    for (s, sweep) in scene.sweeps.iter().enumerate() {
        let Ok(sweep) = sweep else { continue };
        for d in &sweep.dynamic {
            let entry = &mut per_instance[d.instance as usize];
            entry.points.push(d.local);
            entry.origins.push(d.origin_local);
            entry.labels.push(d.label);
            entry.measured_label.push(d.label != UNLABELLED);
            entry.sweeps.push(s);
        }
    }
    for (inst, cloud) in scene.instances.iter().zip(per_instance.iter_mut()) {
        assign_labels(&cloud.points, &mut cloud.labels, knn.k, knn.max_distance);
        for l in cloud.labels.iter_mut().filter(|l| **l == UNLABELLED) {
            *l = inst.class;
        }
    }
    InstanceClouds { per_instance }
}

/// What aggregating one keyframe did besides the cloud: the static points KNN could not label
/// and what stage 3b made of them, and the sweeps stage 2a registered.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AggregationReport {
    /// Static points with no labelled neighbour within `knn.max_distance`.
    pub knn_missed: usize,
    /// Of those, labelled by the `unlabelled` rule (the rest were dropped).
    pub by_rule: usize,
    /// Of those, painted from a 2D mask.
    pub painted: usize,
    /// Sweeps of the window (the keyframe's own excluded) whose pose registration corrected.
    pub registered_sweeps: usize,
    /// Sweeps of the window left out because they could not be read (each fails its own
    /// keyframe, which names the file and the problem).
    pub skipped_sweeps: usize,
    /// Static points dropped as the trails of unboxed movers (stage 2b).
    pub trail_points: usize,
}

/// Drops the trail points of the static `cloud` (stage 2b); returns how many.
fn drop_trails(cloud: &mut Cloud, grid: &GridSpec, taxonomy: &Taxonomy) -> Result<usize> {
    let own: Vec<usize> = (0..cloud.len())
        .filter(|&i| cloud.sources[i] == Source::StaticCurrent)
        .collect();
    let own_points: Vec<Vec3> = own.iter().map(|&i| cloud.points[i]).collect();
    let own_origins: Vec<Vec3> = own.iter().map(|&i| cloud.origins[i]).collect();
    let other_sweep: Vec<bool> = cloud.sources.iter().map(|&s| s == Source::Static).collect();
    let statics = StaticPoints {
        points: &cloud.points,
        labels: &cloud.labels,
        other_sweep: &other_sweep,
        own: (&own_points, &own_origins),
    };
    let trail = trail_points(&statics, grid, taxonomy)?;
    cloud.retain(|i| !trail[i]);
    Ok(trail.iter().filter(|&&t| t).count())
}

/// The aggregated cloud of keyframe `kf` in its ego frame, every point labelled: static points
/// KNN could not label go through stage 3b (`unlabelled`), which labels them or drops them.
/// `registration` is the keyframe's stage 2a result ([`super::anchor::register_sequence`]).
/// Fails when a sweep of its window could not be read.
pub fn aggregate_keyframe(
    seq: &Sequence,
    (scene, instances): (&SplitScene, &InstanceClouds),
    (kf, registration): (usize, &KeyframeRegistration),
    pipeline: &PipelineConfig,
    (height_classes, painters): (HeightClasses, &[MaskedCamera]),
) -> Result<(Cloud, AggregationReport)> {
    let (config, knn) = (&pipeline.aggregation, &pipeline.knn);
    let keyframe = &seq.keyframes[kf];
    let own = keyframe.lidar;
    let Window {
        sweeps,
        in_ego,
        skipped: skipped_sweeps,
        ..
    } = Window::of(seq, scene, kf, config)?;
    let hold_out = config.enabled && config.hold_out_keyframe;
    let corrections = registration.corrections_of(&sweeps);
    let mut cloud = Cloud::default();
    for (((s, sweep), (origins, points)), correction) in
        sweeps.iter().zip(&in_ego).zip(&corrections)
    {
        if hold_out && *s == own {
            continue;
        }
        let source = if *s == own {
            Source::StaticCurrent
        } else {
            Source::Static
        };
        let fix = correction.map(|c| c.transform());
        let fix = |p: Vec3| fix.as_ref().map_or(p, |f| f(p));
        let origins: Vec<Vec3> = origins.iter().map(|&o| fix(o)).collect();
        for (i, (&p, &l)) in points.iter().zip(&sweep.static_labels).enumerate() {
            let label = (l, l != UNLABELLED);
            cloud.push(fix(p), origins[sweep.static_sensor(i)], label, (source, *s));
        }
    }
    let registered = corrections.iter().filter(|c| c.is_some()).count();
    let knn_missed = assign_labels(&cloud.points, &mut cloud.labels, knn.k, knn.max_distance);
    let trail_points = match config.drop_trails {
        true => drop_trails(&mut cloud, &pipeline.grid.spec()?, seq.flavour.taxonomy())?,
        false => 0,
    };
    let statics = cloud.len();
    let ego_inv = registration
        .ego_to_global(&seq.sweeps[own].ego_to_global)
        .inverse();
    for b in &keyframe.boxes {
        let Some(i) = scene
            .instances
            .iter()
            .position(|x| x.token == b.instance_token)
        else {
            continue;
        };
        let box_to_ego: Pose = ego_inv.compose(&b.pose());
        let inst = &instances.per_instance[i];
        let class = scene.instances[i].class;
        let symmetry = match config.mirror_symmetric {
            true => Symmetry::of(seq.flavour.taxonomy(), class, b.size),
            false => Symmetry::none(class, b.size),
        };
        for j in 0..inst.points.len() {
            let current = inst.sweeps[j] == own;
            if (!config.enabled && !current) || (hold_out && current) {
                continue;
            }
            let source = if current {
                Source::DynamicCurrent
            } else {
                Source::DynamicMoved
            };
            cloud.push(
                box_to_ego
                    .transform_point(inst.points[j].as_dvec3())
                    .as_vec3(),
                box_to_ego
                    .transform_point(inst.origins[j].as_dvec3())
                    .as_vec3(),
                (inst.labels[j], inst.measured_label[j]),
                (source, inst.sweeps[j]),
            );
            // Mirrored points were never measured where they land: no ray, no lidarseg label.
            for m in symmetry.images(inst.points[j], inst.labels[j]) {
                let m = box_to_ego.transform_point(m.as_dvec3()).as_vec3();
                let source = (Source::DynamicMoved, inst.sweeps[j]);
                cloud.push(m, m, (inst.labels[j], false), source);
            }
        }
    }
    // Painted where a camera sees them past every point of the keyframe, movers included; the
    // height rule's ground comes from the static points alone.
    let painted = paint_unlabelled(
        &cloud.points,
        &mut cloud.labels[..statics],
        painters,
        seq.flavour.taxonomy(),
    );
    let by_rule = painted
        + label_unlabelled(
            &cloud.points[..statics],
            &mut cloud.labels[..statics],
            &pipeline.unlabelled,
            height_classes,
        );
    if by_rule < knn_missed {
        let labels = cloud.labels.clone();
        cloud.retain(|i| labels[i] != UNLABELLED);
    }
    Ok((
        cloud,
        AggregationReport {
            knn_missed,
            by_rule,
            painted,
            registered_sweeps: registered,
            skipped_sweeps,
            trail_points,
        },
    ))
}
