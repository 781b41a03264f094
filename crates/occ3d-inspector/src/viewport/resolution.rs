//! Adaptive resolution of the 3D viewport while the view moves. When moving frames take longer
//! than the interactive budget, the next ones are drawn with fewer pixels (the blit stretches
//! them over the viewport), and the first frame after the view stops is drawn at full resolution
//! again. On a GPU the divisor stays 1; on a CPU rasteriser a large grid stays interactive.

use occ3d_render::View;

/// Frame time aimed at while the view moves, milliseconds.
const BUDGET_MS: f32 = 60.0;
/// Largest divisor of each image side.
pub const MAX_DIVISOR: u32 = 8;

/// The divisor learned while moving, kept between drags.
#[derive(Debug)]
pub struct AdaptiveResolution {
    moving: u32,
    /// The view of the previous frame, and whether it was a moving one.
    last: Option<(View, bool)>,
}

impl Default for AdaptiveResolution {
    fn default() -> Self {
        AdaptiveResolution {
            moving: 1,
            last: None,
        }
    }
}

impl AdaptiveResolution {
    /// Whether the last frame's view moved.
    pub fn moving(&self) -> bool {
        self.last.as_ref().is_some_and(|(_, moving)| *moving)
    }

    /// The divisor of each image side for a frame of `view`, when the last frame drawn took
    /// `last_ms`: 1 while the view stays; while it moves, the learned divisor, corrected by how
    /// long the previous moving frame took to draw (time scales with the pixel count, so with
    /// the divisor's square).
    pub fn divisor(&mut self, view: &View, last_ms: f32) -> u32 {
        let (moving, measured) = match &self.last {
            Some((last, was_moving)) => (last != view, *was_moving),
            None => (false, false),
        };
        self.last = Some((view.clone(), moving));
        if !moving {
            return 1;
        }
        if measured {
            let ratio = last_ms / BUDGET_MS;
            if !(0.4..=1.25).contains(&ratio) {
                let ideal = self.moving as f32 * ratio.sqrt();
                self.moving = (ideal.ceil() as u32).clamp(1, MAX_DIVISOR);
            }
        }
        self.moving
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn orbit(yaw_deg: f64) -> View {
        View::Orbit {
            target: DVec3::ZERO,
            yaw_deg,
            pitch_deg: 35.0,
            distance: 60.0,
            fov_y_deg: 60.0,
        }
    }

    #[test]
    fn slow_moving_frames_shrink_and_a_still_frame_is_full_size() {
        let mut r = AdaptiveResolution::default();
        assert_eq!(r.divisor(&orbit(0.0), 5.0), 1, "first frame");
        // The first moving frame has no moving measurement yet.
        assert_eq!(r.divisor(&orbit(1.0), 2000.0), 1);
        // 1.8 s per frame at full size: sqrt(1800 / 60) = 5.5, so a sixth of each side.
        assert_eq!(r.divisor(&orbit(2.0), 1800.0), 6);
        // 30 ms at 1/6: within the band, kept.
        assert_eq!(r.divisor(&orbit(3.0), 30.0), 6);
        // The view stops: full size, and the divisor is remembered for the next drag (whose
        // first interval, from a still frame, measures nothing).
        assert_eq!(r.divisor(&orbit(3.0), 30.0), 1);
        assert_eq!(r.divisor(&orbit(4.0), 500.0), 6);
        // Fast moving frames grow the image back: 6 * sqrt(4 / 60) = 1.5 -> 2, then 1.
        assert_eq!(r.divisor(&orbit(5.0), 4.0), 2);
        assert_eq!(r.divisor(&orbit(6.0), 10.0), 1);
        // Never beyond the cap.
        assert_eq!(r.divisor(&orbit(7.0), 60_000.0), MAX_DIVISOR);
    }

    #[test]
    fn frames_within_the_budget_stay_full_size() {
        let mut r = AdaptiveResolution::default();
        for i in 0..10 {
            assert_eq!(r.divisor(&orbit(i as f64), 16.0), 1);
        }
    }
}
