//! Optional realism for synthetic scenes, the failure modes users meet on real data, each off by
//! default (so default scenes keep their bytes):
//!
//! - dark or glassy surfaces: a third of the vehicles and a quarter of the manmade objects
//!   (buildings, walls, fences, poles), picked per object from the seed; LiDAR returns on them are lost with probability
//!   `dark_dropout` and get `dark_range_noise` more range noise;
//! - moving objects without a box: pedestrians on the sidewalks and cars in the far lanes that
//!   nobody annotated, so that aggregation smears them into trails;
//! - a camera lag: every image is taken `camera_lag_ms` after the time its record says;
//! - thin structures: bollards, thin sign posts and railings along both sidewalks.
//!
//! Everything here draws from its own random streams, never from the street's.

use glam::DVec3;

use super::world::{Object, ROAD_HALF, SIDEWALK, World, bx, car, class, cyclist, cyl, pedestrian};
use occ3d_core::geometry::Pose;
use occ3d_core::rng::Rng;

/// The realism knobs of [`super::SynthConfig`].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Realism {
    /// Probability that a return on a dark or glassy surface is lost (0: no dark surfaces).
    pub dark_dropout: f64,
    /// Extra range noise on dark or glassy surfaces, standard deviation in metres.
    pub dark_range_noise: f64,
    /// Moving objects with no annotation box.
    pub unboxed_movers: usize,
    /// How long after its recorded timestamp each camera image is taken, milliseconds.
    pub camera_lag_ms: f64,
    /// Add bollards, thin sign posts and railings.
    pub thin_structures: bool,
}

impl Realism {
    /// All off.
    pub fn is_off(&self) -> bool {
        *self == Realism::default()
    }

    /// Whether some surfaces are dark.
    pub fn has_dark_surfaces(&self) -> bool {
        self.dark_dropout > 0.0 || self.dark_range_noise > 0.0
    }

    /// The knobs that must be finite and non-negative.
    pub fn knobs(&self) -> [f64; 3] {
        [self.dark_dropout, self.dark_range_noise, self.camera_lag_ms]
    }

    /// Applies the knobs that change the world to `world`, laid out from `seed` for `seconds`.
    pub fn apply(&self, world: &mut World, seed: u64, seconds: f64) {
        let mut r = Rng::new(seed ^ 0x7ea1_15e0);
        if self.thin_structures {
            thin_structures(world, &mut r);
        }
        unboxed_movers(world, &mut r, self.unboxed_movers, seconds);
        if self.has_dark_surfaces() {
            for (i, o) in world.objects.iter_mut().enumerate() {
                let mut pick = Rng::new(seed ^ 0xda7c ^ (i as u64).wrapping_mul(0x9e37_79b9));
                o.dark = match o.parts.first().map(|p| p.class) {
                    Some(c) if is_vehicle(c) => pick.below(3) == 0,
                    Some(class::MANMADE) => pick.below(4) == 0,
                    _ => false,
                };
            }
        }
    }
}

fn is_vehicle(c: u8) -> bool {
    use class::*;
    matches!(
        c,
        CAR | TRUCK | BUS | TRAILER | CONSTRUCTION | MOTORCYCLE | BICYCLE
    )
}

fn still(parts: Vec<super::world::LocalPart>) -> Object {
    Object {
        parts,
        start: Pose::IDENTITY,
        velocity: DVec3::ZERO,
        annotation: None,
        dark: false,
    }
}

/// Bollards at the curb, thin sign posts and a railing (posts and two rails) on each side.
fn thin_structures(world: &mut World, r: &mut Rng) {
    let (x_min, x_max) = world.x_range;
    for side in [1.0, -1.0] {
        // Bollards: 8 cm wide, 1 m tall, in rows of six, 1.5 m apart.
        let mut x = x_min + r.range(5.0, 20.0);
        while x < x_max {
            for k in 0..6 {
                let at = [x + 1.5 * k as f64, side * (ROAD_HALF + 0.35)];
                world
                    .objects
                    .push(still(vec![cyl(at, 0.15, 0.04, 0.04, 1.0, class::MANMADE)]));
            }
            x += r.range(30.0, 60.0);
        }
        // Sign posts: a 5 cm post with a 60 cm plate.
        let mut x = x_min + r.range(0.0, 10.0);
        while x < x_max {
            let y = side * (ROAD_HALF + SIDEWALK - 0.8);
            world.objects.push(still(vec![
                cyl([x, y], 0.15, 0.025, 0.025, 2.2, class::MANMADE),
                bx([x, y, 2.55], [0.05, 0.6, 0.6], class::MANMADE),
            ]));
            x += r.range(12.0, 25.0);
        }
        // A railing along the back of the sidewalk: 4 cm posts every 2 m and two 4 cm rails.
        let (a, len) = (r.range(x_min + 10.0, x_max - 40.0), r.range(15.0, 30.0));
        let y = side * (ROAD_HALF + SIDEWALK - 0.1);
        let mut parts = vec![
            bx([a + len / 2.0, y, 0.6], [len, 0.04, 0.04], class::MANMADE),
            bx([a + len / 2.0, y, 1.1], [len, 0.04, 0.04], class::MANMADE),
        ];
        let mut p = a;
        while p <= a + len {
            parts.push(bx([p, y, 0.7], [0.04, 0.04, 0.8], class::MANMADE));
            p += 2.0;
        }
        world.objects.push(still(parts));
    }
}

/// `n` unannotated movers: in turn a pedestrian on a sidewalk, a car in the far lane, a cyclist
/// at the road edge, placed along the stretch the ego drives through.
fn unboxed_movers(world: &mut World, r: &mut Rng, n: usize, seconds: f64) {
    let ego = world.ego;
    let (from, to) = (ego.x0 - 20.0, ego.x0 + ego.speed * seconds + 40.0);
    for k in 0..n {
        let x = r.range(from, to);
        let forward = r.below(2) == 0;
        let (yaw, sign) = if forward {
            (0.0, 1.0)
        } else {
            (std::f64::consts::PI, -1.0)
        };
        let side = if r.below(2) == 0 { 1.0 } else { -1.0 };
        let (parts, y, speed) = match k % 3 {
            0 => (
                pedestrian(),
                side * (ROAD_HALF + r.range(1.1, 2.0)),
                r.range(1.0, 1.6),
            ),
            1 => (car(4.5, 1.85), 5.25 * side, r.range(5.0, 10.0)),
            _ => (cyclist(), side * 6.6, r.range(3.0, 5.0)),
        };
        world.objects.push(Object {
            parts,
            start: Pose {
                rotation: glam::DQuat::from_rotation_z(yaw),
                translation: DVec3::new(x, y, 0.0),
            },
            velocity: DVec3::new(sign * speed, 0.0, 0.0),
            annotation: None,
            dark: false,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::{Bvh, Part};
    use crate::lidar::{DarkNoise, Hdl32, Noise, scan};
    use crate::solid::Shape;

    fn street() -> World {
        World::generate(5, 2.0, 25.0)
    }

    #[test]
    fn all_off_changes_nothing() {
        let mut w = street();
        Realism::default().apply(&mut w, 5, 2.0);
        assert_eq!(w, street());
    }

    #[test]
    fn unboxed_movers_are_added_moving_and_without_boxes() {
        let mut w = street();
        let before = w.objects.len();
        let knobs = Realism {
            unboxed_movers: 4,
            ..Realism::default()
        };
        knobs.apply(&mut w, 5, 2.0);
        assert_eq!(w.objects[..before], street().objects[..]);
        let added = &w.objects[before..];
        assert_eq!(added.len(), 4);
        for o in added {
            assert!(o.annotation.is_none() && o.velocity.length() >= 1.0);
        }
    }

    #[test]
    fn thin_structures_are_at_most_eight_centimetres_across() {
        let mut w = street();
        let before = w.objects.len();
        let knobs = Realism {
            thin_structures: true,
            ..Realism::default()
        };
        knobs.apply(&mut w, 5, 2.0);
        let thin = w.objects[before..]
            .iter()
            .flat_map(|o| &o.parts)
            .filter(|p| match p.shape {
                Shape::Frustum { r0, .. } => 2.0 * r0 <= 0.08,
                Shape::Box { half, .. } => half.x.min(half.y) * 2.0 <= 0.05,
                _ => false,
            })
            .count();
        assert!(thin > 20, "{thin} thin parts");
    }

    fn wall(x: f64, object: u32, dark: bool) -> Part {
        Part {
            shape: Shape::Box {
                center: DVec3::new(x, 0.0, 0.0),
                half: DVec3::new(0.1, 30.0, 10.0),
                rotation: glam::DQuat::IDENTITY,
            },
            class: class::MANMADE,
            object,
            dark,
        }
    }

    #[test]
    fn returns_on_dark_surfaces_are_lost_or_noisier_and_the_others_are_not() {
        let world = Bvh::new(vec![wall(10.0, 0, true), wall(-10.0, 1, false)]);
        let at = |_: f64| Pose::IDENTITY;
        let noise = |dropout, range_sigma| Noise {
            range_sigma: 0.0,
            dropout: 0.0,
            dark: Some(DarkNoise {
                range_sigma,
                dropout,
            }),
        };
        let lost = scan(
            &world,
            &Hdl32,
            &at,
            Some((noise(1.0, 0.0), &mut Rng::new(1))),
        );
        assert!(!lost.is_empty() && lost.iter().all(|r| r.object == 1));
        let noisy = scan(
            &world,
            &Hdl32,
            &at,
            Some((noise(0.0, 0.5), &mut Rng::new(1))),
        );
        let ideal = scan(&world, &Hdl32, &at, None);
        assert_eq!(noisy.len(), ideal.len());
        let moved = |object: u32| {
            noisy
                .iter()
                .zip(&ideal)
                .filter(|(n, i)| n.object == object && n.point.xyz != i.point.xyz)
                .count()
        };
        assert!(moved(0) > 1000, "dark returns get the extra noise");
        assert_eq!(moved(1), 0, "the others keep their exact range");
    }
}
