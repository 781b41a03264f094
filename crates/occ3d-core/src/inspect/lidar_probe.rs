//! The LiDAR side of a voxel's explanation, for the keyframes of a generated root. The rays its
//! `mask_lidar` was cast from are rebuilt by the pipeline itself: the keyframe's aggregated cloud
//! with each point's ray origin, and the mesh and ground samples (zero-length rays), from the
//! source scene with the recorded configuration (generation is deterministic, so these are the
//! very rays). For a voxel: how many returns end in it, how many rays cross it, how many samples
//! fill it, and a few of the rays, to draw. The per-sequence stages, most of the cost, are kept
//! for the scene ([`SceneStages`]), so the scene's other keyframes only rerun their own.

use glam::{DVec3, Vec3};

use super::Source;
use crate::error::{Error, Result};
use crate::grid::GridSpec;
use crate::pipeline::timings::Timings;
use crate::pipeline::voxelize::{OPTIONS, ray_origins};
use crate::pipeline::{PreparedSequence, SequenceStages, keyframe_cloud, prepare};
use crate::visibility::LidarRays;
use crate::visibility::explain::explain_lidar;

/// The LiDAR rays of one generated keyframe.
pub struct KeyframeLidar {
    grid: GridSpec,
    points: Vec<Vec3>,
    origins: Vec<Vec3>,
    labels: Vec<u8>,
    samples: Vec<Vec3>,
}

/// What the LiDAR makes of one voxel.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LidarReport {
    /// The flat index of the voxel.
    pub flat: usize,
    /// Returns that end in it.
    pub hits: usize,
    /// Rays that cross it and end beyond.
    pub passes: usize,
    /// When no ray reaches it: rays it lies behind the return of.
    pub beyond: usize,
    /// Mesh or ground samples in it (they occupy a voxel no return fell in).
    pub samples: usize,
    /// Some of the rays that end in or cross it, `(origin, point)` in the label's frame.
    pub rays: Vec<(DVec3, DVec3)>,
}

impl LidarReport {
    /// Whether the LiDAR observed the voxel, as `mask_lidar` has it.
    pub fn observed(&self) -> bool {
        self.hits + self.passes + self.samples > 0
    }

    /// The probe's line.
    pub fn line(&self) -> String {
        let plural = |n: usize, one: &str, many: &str| match n {
            1 => format!("1 {one}"),
            n => format!("{n} {many}"),
        };
        let samples = match self.samples {
            0 => String::new(),
            s => format!(
                ", {}",
                plural(s, "mesh/ground sample", "mesh/ground samples")
            ),
        };
        match (self.hits, self.passes) {
            (0, 0) if self.samples > 0 => format!("LiDAR: no ray reaches it{samples}"),
            (0, 0) if self.beyond > 0 => format!(
                "LiDAR: no ray reaches it: it lies beyond the returns of {}",
                plural(self.beyond, "ray", "rays")
            ),
            (0, 0) => "LiDAR: no ray's line passes through it".into(),
            (h, p) => format!(
                "LiDAR: {} here, {}{samples}",
                plural(h, "return ends", "returns end"),
                plural(p, "ray crosses", "rays cross")
            ),
        }
    }
}

/// The per-sequence stages (split, registration, instance clouds) of one scene of a generated
/// root, kept to rebuild the rays of its keyframes.
#[derive(Default)]
pub struct SceneStages {
    kept: Option<(String, SequenceStages)>,
}

impl KeyframeLidar {
    /// The rays of frame `frame` of `source`, rebuilt from its source scene; `None` when the
    /// source is not a generated root beside its scene.
    pub fn of_frame(source: &Source, frame: usize) -> Result<Option<KeyframeLidar>> {
        KeyframeLidar::of_frame_with(source, frame, &mut SceneStages::default())
    }

    /// As [`KeyframeLidar::of_frame`], reusing the scene's stages in `stages` when they are of
    /// this frame's scene (and keeping them there for the next keyframe). `source` must be the
    /// source the stages were made from.
    pub fn of_frame_with(
        source: &Source,
        frame: usize,
        stages: &mut SceneStages,
    ) -> Result<Option<KeyframeLidar>> {
        let (Some(generation), Some(f)) = (&source.generation, source.frames.get(frame)) else {
            return Ok(None);
        };
        let Some((seq, kf)) = source.keyframe(f) else {
            return Ok(None);
        };
        let config = &generation.config;
        let timings = Timings::default();
        let prep = match stages.kept.take() {
            Some((scene, stages)) if scene == f.scene => PreparedSequence { seq, stages },
            _ => prepare(seq, config, &timings)?,
        };
        let made = keyframe_cloud(&prep, kf, config, &timings);
        stages.kept = Some((f.scene.clone(), prep.stages));
        let made = made?;
        Ok(Some(KeyframeLidar {
            grid: config.grid.spec()?,
            origins: ray_origins(&made.cloud),
            points: made.cloud.points,
            labels: made.cloud.labels,
            samples: made.samples,
        }))
    }

    /// The grid the rays were cast into.
    pub fn grid(&self) -> &GridSpec {
        &self.grid
    }

    /// The cloud's rays: each point with its ray's origin (the point itself for a zero-length
    /// ray) and class.
    pub fn rays(&self) -> LidarRays<'_> {
        LidarRays {
            points: &self.points,
            origins: &self.origins,
            labels: &self.labels,
        }
    }

    /// The mesh and ground samples.
    pub fn samples(&self) -> &[Vec3] {
        &self.samples
    }

    /// What the rays make of voxel `flat`, cast as the LiDAR pass casts them.
    pub fn report(&self, flat: usize) -> Result<LidarReport> {
        if flat >= self.grid.len() {
            return Err(Error::Invalid(format!(
                "voxel {flat} is outside the grid of {} voxels",
                self.grid.len()
            )));
        }
        let e = explain_lidar(
            &self.grid,
            self.rays(),
            OPTIONS.rays_of_points_outside_grid,
            flat,
        );
        let samples = self
            .samples
            .iter()
            .filter(|p| {
                self.grid
                    .voxel_of(p.as_dvec3())
                    .is_some_and(|ijk| self.grid.flat(ijk) == flat)
            })
            .count();
        Ok(LidarReport {
            flat,
            hits: e.hits,
            passes: e.passes,
            beyond: e.beyond,
            samples,
            rays: e
                .examples
                .iter()
                .map(|&i| (self.origins[i].as_dvec3(), self.points[i].as_dvec3()))
                .collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_says_how_the_lidar_observed_the_voxel_or_why_not() {
        let r = |hits, passes, samples, beyond| LidarReport {
            hits,
            passes,
            samples,
            beyond,
            ..LidarReport::default()
        };
        assert_eq!(
            r(1, 11, 0, 0).line(),
            "LiDAR: 1 return ends here, 11 rays cross"
        );
        assert_eq!(
            r(0, 15, 3, 0).line(),
            "LiDAR: 0 returns end here, 15 rays cross, 3 mesh/ground samples"
        );
        assert_eq!(
            r(0, 0, 1, 0).line(),
            "LiDAR: no ray reaches it, 1 mesh/ground sample"
        );
        assert_eq!(
            r(0, 0, 0, 7).line(),
            "LiDAR: no ray reaches it: it lies beyond the returns of 7 rays"
        );
        assert_eq!(
            r(0, 0, 0, 0).line(),
            "LiDAR: no ray's line passes through it"
        );
        assert!(r(0, 0, 1, 0).observed() && !r(0, 0, 0, 7).observed());
    }
}
