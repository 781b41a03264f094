//! Stage 2a over the whole sequence, before any keyframe is aggregated: every keyframe's window
//! is registered to it ([`super::register`]), the keyframe's recorded pose is anchored to the
//! window, and the instances' box-frame points are re-expressed with the corrected poses of the
//! sweeps that measured them.
//!
//! Anchoring (`register.anchor_boxes`): a sweep's correction is the keyframe's pose error
//! composed with the sweep's own. Recorded poses err independently from sweep to sweep, so over
//! the window the sweeps' own errors average out and the mean correction `A` estimates the
//! keyframe's. The keyframe's boxes are placed with the recorded pose corrected by it; otherwise
//! every box sits off the registered static world by the keyframe's pose error.
//!
//! Instances (`register.anchor_instances`): sweep `s` registered by keyframe `k` (the nearest
//! keyframe that registered it) has the corrected pose `T_k A⁻¹ C_s T_k⁻¹ T_s`; its points in
//! an instance's box frame move by that correction, so that an object's points from different
//! sweeps no longer smear by their sweeps' pose errors. With the pose corrected, the box need
//! not cover its error: a point outside the box grown by `split.anchored_box_margin` (less
//! than `split.box_margin`) is static after all.

use rayon::prelude::*;
use rustc_hash::FxHashMap;

use super::config::PipelineConfig;
use super::register::PlanarCorrection;
use super::split::{DynamicPoint, PlacedBox, SplitScene, SplitSweep};
use super::window::Window;
use crate::geometry::Pose;
use crate::scene::Sequence;

/// Stage 2a's result for one keyframe.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KeyframeRegistration {
    /// `(sweep, correction)` for the readable sweeps of the window, in sweep order (`None`:
    /// recorded pose kept); empty when the keyframe's own sweep could not be read or
    /// registration is off (every sweep keeps its recorded pose).
    sweeps: Vec<(usize, Option<PlanarCorrection>)>,
    /// The mean correction, with anchoring on and some sweep registered.
    anchor: Option<PlanarCorrection>,
}

impl KeyframeRegistration {
    /// The corrections of `sweeps` (a window of the same keyframe).
    pub fn corrections_of(&self, sweeps: &[(usize, &SplitSweep)]) -> Vec<Option<PlanarCorrection>> {
        sweeps
            .iter()
            .map(|(s, _)| self.correction(*s).flatten())
            .collect()
    }

    /// The keyframe's anchored ego -> global pose (the one that places its boxes), from its
    /// recorded one.
    pub fn ego_to_global(&self, recorded: &Pose) -> Pose {
        self.anchor
            .map_or(*recorded, |a| recorded.compose(&a.pose().inverse()))
    }

    /// Sweep `s`'s entry: `None` outside the window, `Some(None)` registration kept its pose.
    fn correction(&self, s: usize) -> Option<Option<PlanarCorrection>> {
        let i = self.sweeps.binary_search_by_key(&s, |(w, _)| *w).ok()?;
        Some(self.sweeps[i].1)
    }
}

/// Registers every keyframe's window (in parallel; each result is independent of the thread
/// count). With registration off no window is built: every pose is the recorded one.
pub fn register_sequence(
    seq: &Sequence,
    scene: &SplitScene,
    config: &PipelineConfig,
) -> Vec<KeyframeRegistration> {
    if !config.register.enabled {
        return vec![KeyframeRegistration::default(); seq.keyframes.len()];
    }
    (0..seq.keyframes.len())
        .into_par_iter()
        .map(|kf| {
            let Ok(window) = Window::of(seq, scene, kf, &config.aggregation) else {
                return KeyframeRegistration::default();
            };
            let corrections = window.register(&config.register);
            let anchor = config
                .register
                .anchor_boxes
                .then(|| PlanarCorrection::mean(corrections.iter().flatten()))
                .flatten();
            KeyframeRegistration {
                sweeps: window
                    .sweeps
                    .iter()
                    .map(|(s, _)| *s)
                    .zip(corrections)
                    .collect(),
                anchor,
            }
        })
        .collect()
}

/// Moves each instance's box-frame points by the corrected pose of the sweep that measured them,
/// and makes static those that then lie outside their box grown by `split.anchored_box_margin`
/// (nothing with `register.anchor_instances` off).
pub fn anchor_instances(
    seq: &Sequence,
    scene: &mut SplitScene,
    registrations: &[KeyframeRegistration],
    config: &PipelineConfig,
) {
    if !config.register.anchor_instances {
        return;
    }
    let extrapolation_us = (config.split.box_extrapolation_s * 1e6) as u64;
    let margin = config.split.anchored_box_margin;
    let (instances, origin) = (&scene.instances, scene.origin);
    scene
        .sweeps
        .par_iter_mut()
        .enumerate()
        .for_each(|(s, sweep)| {
            let Ok(sweep) = sweep else { return };
            let Some(fix) = sweep_correction(seq, registrations, s) else {
                return;
            };
            let timestamp = seq.sweeps[s].timestamp;
            // Each instance's box at this sweep and its corrected global -> box transform, once.
            let mut boxes: FxHashMap<u32, Option<(PlacedBox, Pose)>> = FxHashMap::default();
            for d in std::mem::take(&mut sweep.dynamic) {
                let placed = boxes.entry(d.instance).or_insert_with(|| {
                    let b = instances[d.instance as usize].box_at(timestamp, extrapolation_us)?;
                    Some((b, b.pose.inverse().compose(&fix)))
                });
                let Some((b, to_local)) = placed else {
                    sweep.dynamic.push(d);
                    continue;
                };
                let recorded = b.pose.transform_point(d.local.as_dvec3());
                let local = to_local.transform_point(recorded);
                if b.contains_local(local, margin) {
                    let o = b.pose.transform_point(d.origin_local.as_dvec3());
                    sweep.dynamic.push(DynamicPoint {
                        local: local.as_vec3(),
                        origin_local: to_local.transform_point(o).as_vec3(),
                        ..d
                    });
                } else {
                    sweep.push_static((recorded - origin).as_vec3(), d.label, d.sensor);
                }
            }
        });
}

/// Sweep `s`'s correction in the global frame (applied after its recorded pose), through the
/// nearest keyframe that registered it (the earlier of two as near); `None` when none did.
fn sweep_correction(
    seq: &Sequence,
    registrations: &[KeyframeRegistration],
    s: usize,
) -> Option<Pose> {
    let (own, registration, correction) = seq
        .keyframes
        .iter()
        .zip(registrations)
        .filter_map(|(k, r)| {
            let c = if k.lidar == s {
                Some(PlanarCorrection::default())
            } else {
                r.correction(s).flatten()
            };
            c.map(|c| (k.lidar, r, c))
        })
        .min_by_key(|(own, _, _)| own.abs_diff(s))?;
    Some(global_correction(
        &seq.sweeps[own].ego_to_global,
        registration.anchor,
        &correction,
    ))
}

/// `T_k A⁻¹ C T_k⁻¹`: the global correction of a sweep that a keyframe with recorded pose
/// `keyframe` and mean correction `anchor` registered with `correction`.
fn global_correction(
    keyframe: &Pose,
    anchor: Option<PlanarCorrection>,
    correction: &PlanarCorrection,
) -> Pose {
    let anchored = anchor.map_or(Pose::IDENTITY, |a| a.pose().inverse());
    keyframe
        .compose(&anchored)
        .compose(&correction.pose())
        .compose(&keyframe.inverse())
}

#[cfg(test)]
mod tests {
    use glam::{DQuat, DVec2, DVec3};

    use super::*;

    fn planar(x: f64, y: f64, yaw_deg: f64) -> Pose {
        Pose {
            rotation: DQuat::from_rotation_z(yaw_deg.to_radians()),
            translation: DVec3::new(x, y, 0.0),
        }
    }

    fn as_correction(p: &Pose) -> PlanarCorrection {
        PlanarCorrection {
            yaw: p.rotation.to_euler(glam::EulerRot::ZYX).0,
            translation: DVec2::new(p.translation.x, p.translation.y),
        }
    }

    fn assert_same(a: &Pose, b: &Pose) {
        let d = a.inverse().compose(b);
        assert!(
            d.translation.length() < 1e-9 && d.rotation.angle_between(DQuat::IDENTITY) < 1e-9,
            "{a:?} != {b:?}"
        );
    }

    /// Recorded poses `T_rec = T_true N` with errors `N`; registration's exact corrections are
    /// `C_s = M N_s⁻¹ M⁻¹ N_k` (`M = T_k⁻¹ T_s`, true poses): a correction maps a sweep's points,
    /// placed with the recorded poses, onto the keyframe's. With the anchor equal to the
    /// keyframe's error, the anchored frame and every corrected sweep pose are the true ones.
    #[test]
    fn the_anchor_and_the_corrections_give_back_the_true_poses() {
        let (kf_true, kf_error) = (planar(100.0, 20.0, 30.0), planar(0.12, -0.08, 0.3));
        let kf_recorded = kf_true.compose(&kf_error);
        let registration = KeyframeRegistration {
            sweeps: Vec::new(),
            anchor: Some(as_correction(&kf_error)),
        };
        assert_same(&registration.ego_to_global(&kf_recorded), &kf_true);
        for (s, (x, yaw, e)) in [(-7.0, -2.0, -0.2), (4.0, 1.5, 0.25), (9.0, 3.0, 0.0)]
            .into_iter()
            .enumerate()
        {
            let sweep_true = kf_true.compose(&planar(x, 0.3 * x, yaw));
            let sweep_error = planar(0.05 * e, 0.1 * s as f64 - 0.1, e);
            let sweep_recorded = sweep_true.compose(&sweep_error);
            let m = kf_true.inverse().compose(&sweep_true);
            let c = m
                .compose(&sweep_error.inverse())
                .compose(&m.inverse())
                .compose(&kf_error);
            // The correction maps the sweep's points, placed with the recorded poses, onto
            // their true place in the keyframe's frame.
            let p = DVec3::new(3.0, -4.0, 1.0);
            let placed = kf_recorded
                .inverse()
                .compose(&sweep_recorded)
                .transform_point(p);
            let truth = m.transform_point(p);
            assert!((c.transform_point(placed) - truth).length() < 1e-9);
            let fix = global_correction(&kf_recorded, registration.anchor, &as_correction(&c));
            assert_same(&fix.compose(&sweep_recorded), &sweep_true);
        }
        // Without an anchor the sweeps land where the keyframe's recorded pose says.
        let kept = global_correction(&kf_recorded, None, &PlanarCorrection::default());
        assert_same(&kept, &Pose::IDENTITY);
    }

    #[test]
    fn the_mean_correction_averages_yaw_and_translation() {
        let c = |yaw, x, y| PlanarCorrection {
            yaw,
            translation: DVec2::new(x, y),
        };
        let mean = PlanarCorrection::mean(&[c(0.01, 0.2, -0.1), c(0.03, 0.0, 0.3)]).unwrap();
        assert!((mean.yaw - 0.02).abs() < 1e-12);
        assert!((mean.translation - DVec2::new(0.1, 0.1)).length() < 1e-12);
        assert_eq!(PlanarCorrection::mean(&[]), None);
    }
}
