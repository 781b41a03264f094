//! A keyframe's aggregation window (stage 2): the sweeps within
//! `aggregation.static_window_sweeps` of it, their static points in its recorded ego frame, and
//! their registration to it (stage 2a, [`super::register`]). Registration runs over every
//! keyframe's window before any is aggregated ([`super::anchor`]); aggregation rebuilds the
//! window (a transform of the points, cheap beside registration) and applies the corrections,
//! rather than every keyframe's window points being held at once.

use glam::Vec3;
use rayon::prelude::*;

use super::config::{AggregationConfig, RegisterConfig};
use super::register::{PlanarCorrection, RegistrationTarget};
use super::split::{SplitScene, SplitSweep};
use crate::error::{Error, Result};
use crate::scene::Sequence;

/// A keyframe's aggregation window: the sweeps that could be read, their sensor origins and
/// static points in the keyframe's recorded ego frame, and the sweep the others register to.
pub(super) struct Window<'a> {
    /// `(sweep index, sweep)` in sequence order.
    pub sweeps: Vec<(usize, &'a SplitSweep)>,
    /// Each sweep's `(origins, static points)` in the keyframe's ego frame.
    pub in_ego: Vec<(Vec<Vec3>, Vec<Vec3>)>,
    /// Sweeps of the window that could not be read.
    pub skipped: usize,
    /// The sweep registration aligns the others to: the keyframe's own, or with the keyframe
    /// held out the nearest other one.
    pub anchor: usize,
}

impl<'a> Window<'a> {
    /// Keyframe `kf`'s window; fails when the keyframe's own sweep could not be read.
    pub fn of(
        seq: &Sequence,
        scene: &'a SplitScene,
        kf: usize,
        config: &AggregationConfig,
    ) -> Result<Window<'a>> {
        let own = seq.keyframes[kf].lidar;
        let to_ego = seq.sweeps[own]
            .ego_to_global
            .inverse()
            .compose(&scene.scene_to_global());
        let range = if config.enabled {
            own.saturating_sub(config.static_window_sweeps)
                ..(own + config.static_window_sweeps + 1).min(scene.sweeps.len())
        } else {
            own..own + 1
        };
        if let Err(e) = &scene.sweeps[own] {
            return Err(Error::Invalid(e.clone()));
        }
        let window_len = range.len();
        let sweeps: Vec<(usize, &SplitSweep)> = range
            .filter_map(|s| scene.sweeps[s].as_ref().ok().map(|w| (s, w)))
            .collect();
        let in_ego = sweeps
            .par_iter()
            .map(|(_, sweep)| {
                let at = |p: Vec3| to_ego.transform_point(p.as_dvec3()).as_vec3();
                (
                    sweep.origins.iter().map(|&o| at(o)).collect(),
                    sweep.static_points.iter().map(|&p| at(p)).collect(),
                )
            })
            .collect();
        let anchor = if config.enabled && config.hold_out_keyframe {
            (1..=config.static_window_sweeps)
                .flat_map(|d| [own.checked_sub(d), Some(own + d)])
                .flatten()
                .find(|s| sweeps.iter().any(|(w, _)| w == s))
                .unwrap_or(own)
        } else {
            own
        };
        Ok(Window {
            skipped: window_len - sweeps.len(),
            sweeps,
            in_ego,
            anchor,
        })
    }

    /// Stage 2a: the correction of every sweep (`None`: recorded pose kept, always for the
    /// anchor sweep). The caller decides whether registration runs (`register.enabled`).
    pub fn register(&self, config: &RegisterConfig) -> Vec<Option<PlanarCorrection>> {
        let anchor_points = self.sweeps.iter().position(|(s, _)| *s == self.anchor);
        let target = match anchor_points {
            Some(i) if self.sweeps.len() > 1 => RegistrationTarget::new(&self.in_ego[i].1, config),
            _ => return vec![None; self.sweeps.len()],
        };
        self.sweeps
            .par_iter()
            .zip(&self.in_ego)
            .map(|((s, _), (_, points))| {
                if *s == self.anchor {
                    None
                } else {
                    target.align(points, config)
                }
            })
            .collect()
    }
}
