//! Stage 2c, mirrored instances: a rigid object whose shape is symmetric about its box's planes
//! also counts its points mirrored across them, so the voxels of the side no sensor saw are
//! occupied. A cone or barrier at the road edge is seen from one side only; the truth occupies the
//! voxels its far half enters, which no return reaches.
//!
//! Barriers and motorcycles are symmetric about their length-wise plane; cones are round, so
//! about both vertical planes. Cars, trucks, buses, bicycles with riders and pedestrians are left
//! alone: mirrored, their IoU fell on the tune scenes (swinging arms, riders, cabins off the box's
//! centre), as did the cones' when mirrored across one plane only (`docs/PIPELINE.md`).

use glam::Vec3;

use crate::taxonomy::Taxonomy;

/// Box-frame scalings (x along the box's length, y across it) that map a left-right symmetric
/// shape onto itself, the identity left out.
const LEFT_RIGHT: &[Vec3] = &[Vec3::new(1.0, -1.0, 1.0)];

/// The same for a shape symmetric about both vertical planes of its box.
const ROUND: &[Vec3] = &[
    Vec3::new(1.0, -1.0, 1.0),
    Vec3::new(-1.0, 1.0, 1.0),
    Vec3::new(-1.0, -1.0, 1.0),
];

/// The symmetric rigid classes of both taxonomies and their symmetries; a taxonomy skips the
/// names it does not have.
const SYMMETRIC_CLASSES: [(&str, &[Vec3]); 4] = [
    ("barrier", LEFT_RIGHT),
    ("motorcycle", LEFT_RIGHT),
    ("traffic_cone", ROUND),
    ("construction_cone", ROUND),
];

/// The mirrors of class `id`'s box frame (none for a class not known to be symmetric).
fn mirrors(taxonomy: &Taxonomy, id: u8) -> &'static [Vec3] {
    SYMMETRIC_CLASSES
        .iter()
        .find(|(name, _)| *name == taxonomy.name(id))
        .map_or(&[], |(_, m)| m)
}

/// One annotated object's symmetry: its class, its box's size and the mirrors of its box frame.
#[derive(Clone, Copy, Debug)]
pub struct Symmetry {
    class: u8,
    /// Width, length, height.
    size: [f64; 3],
    mirrors: &'static [Vec3],
}

impl Symmetry {
    /// The symmetry of an object of `class` in a box of `size` (none for a class not known to be
    /// symmetric).
    pub fn of(taxonomy: &Taxonomy, class: u8, size: [f64; 3]) -> Symmetry {
        Symmetry {
            class,
            size,
            mirrors: mirrors(taxonomy, class),
        }
    }

    /// No mirrors at all (stage 2c off).
    pub fn none(class: u8, size: [f64; 3]) -> Symmetry {
        Symmetry {
            class,
            size,
            mirrors: &[],
        }
    }

    /// The mirror images of box-frame point `local` labelled `label`. Only the object's own
    /// points within its box's footprint mirror: the ground and the neighbours its enlarged box
    /// took in are no part of its shape.
    pub fn images(&self, local: Vec3, label: u8) -> impl Iterator<Item = Vec3> + use<> {
        let inside = (local.x.abs() as f64) <= self.size[1] / 2.0
            && (local.y.abs() as f64) <= self.size[0] / 2.0;
        let mirrors = if label == self.class && inside {
            self.mirrors
        } else {
            &[]
        };
        mirrors.iter().map(move |&m| local * m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::taxonomy::{OCC3D_NUSCENES, OCC3D_WAYMO};

    fn images(taxonomy: &Taxonomy, name: &str, local: Vec3) -> Vec<Vec3> {
        let id = taxonomy.id_of(name).unwrap();
        Symmetry::of(taxonomy, id, [0.5, 2.0, 1.0])
            .images(local, id)
            .collect()
    }

    #[test]
    fn cones_mirror_about_both_planes_barriers_across_and_cars_not_at_all() {
        let nus = &OCC3D_NUSCENES;
        let p = Vec3::new(0.1, 0.15, 0.3);
        assert_eq!(
            images(nus, "traffic_cone", p),
            vec![
                Vec3::new(0.1, -0.15, 0.3),
                Vec3::new(-0.1, 0.15, 0.3),
                Vec3::new(-0.1, -0.15, 0.3)
            ]
        );
        for name in ["barrier", "motorcycle"] {
            assert_eq!(
                images(nus, name, p),
                vec![Vec3::new(0.1, -0.15, 0.3)],
                "{name}"
            );
        }
        for name in ["car", "pedestrian", "bicycle", "truck", "bus"] {
            assert!(images(nus, name, p).is_empty(), "{name}");
        }
        let waymo = &OCC3D_WAYMO;
        assert_eq!(images(waymo, "construction_cone", p).len(), 3);
        assert!(images(waymo, "vehicle", p).is_empty());
    }

    #[test]
    fn only_the_objects_own_points_inside_its_footprint_mirror() {
        let nus = &OCC3D_NUSCENES;
        let cone = nus.id_of("traffic_cone").unwrap();
        let sidewalk = nus.id_of("sidewalk").unwrap();
        let symmetry = Symmetry::of(nus, cone, [0.36, 0.36, 0.7]);
        let inside = Vec3::new(0.05, 0.17, 0.2);
        assert_eq!(symmetry.images(inside, cone).count(), 3);
        // The enlarged box's ground, and the object's own label beyond the box's side.
        assert_eq!(symmetry.images(inside, sidewalk).count(), 0);
        assert_eq!(symmetry.images(Vec3::new(0.05, 0.19, 0.2), cone).count(), 0);
        assert_eq!(symmetry.images(Vec3::new(-0.19, 0.0, 0.2), cone).count(), 0);
        assert_eq!(
            Symmetry::none(cone, [0.36, 0.36, 0.7])
                .images(inside, cone)
                .count(),
            0
        );
    }
}
