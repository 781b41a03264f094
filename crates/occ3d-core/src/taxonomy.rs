//! Class taxonomies with ids, names and palettes: Occ3D-nuScenes (17 classes + free), Occ3D-Waymo
//! (15 classes + free, free stored as 23 in the files) and the nuScenes-lidarseg 32 -> 16 mapping
//! of the official devkit's `LidarsegClassMapper`.

/// The classes of the static background of a driving scene (ground, buildings, vegetation) in
/// both taxonomies; a taxonomy skips the names it does not have.
pub const STATIC_CLASSES: [&str; 10] = [
    "driveable_surface",
    "other_flat",
    "sidewalk",
    "terrain",
    "manmade",
    "vegetation",
    "road",
    "building",
    "walkable",
    "tree_trunk",
];

/// The flat ground classes of both taxonomies (a subset of [`STATIC_CLASSES`]).
pub const FLAT_CLASSES: [&str; 6] = [
    "driveable_surface",
    "other_flat",
    "sidewalk",
    "terrain",
    "road",
    "walkable",
];

/// One semantic class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClassInfo {
    /// Class id as stored after loading.
    pub id: u8,
    /// Short name (`driveable_surface`).
    pub name: &'static str,
    /// Display colour (sRGB).
    pub color: [u8; 3],
}

/// A label set: classes `0..num_classes()`, the last of which is `free`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Taxonomy {
    /// Name of the dataset flavour.
    pub name: &'static str,
    /// All classes, indexed by id; the last one is `free`.
    pub classes: &'static [ClassInfo],
    /// The general-object class (`others` in nuScenes, `general_object` in Waymo), whose
    /// connected components are the GO instances.
    pub general_object: u8,
}

impl Taxonomy {
    /// Number of ids including free.
    pub fn num_classes(&self) -> usize {
        self.classes.len()
    }

    /// The id of `free` (the last class).
    pub fn free_id(&self) -> u8 {
        (self.classes.len() - 1) as u8
    }

    /// Class by id, `None` when the id is out of range.
    pub fn class(&self, id: u8) -> Option<&'static ClassInfo> {
        self.classes.get(id as usize)
    }

    /// Name of `id`, or `"unknown"`.
    pub fn name(&self, id: u8) -> &'static str {
        self.class(id).map_or("unknown", |c| c.name)
    }

    /// Class id by name.
    pub fn id_of(&self, name: &str) -> Option<u8> {
        self.classes.iter().find(|c| c.name == name).map(|c| c.id)
    }

    /// Whether `id` stays where it is from one keyframe to the next without a box saying so: free
    /// space, the general-object class and the static background ([`STATIC_CLASSES`]). The other
    /// classes are the box-annotated objects, which may move between keyframes.
    pub fn is_unboxed_static(&self, id: u8) -> bool {
        id == self.free_id() || id == self.general_object || STATIC_CLASSES.contains(&self.name(id))
    }

    /// [`Taxonomy::is_unboxed_static`] of every id, for loops over voxels (the test compares
    /// names).
    pub fn unboxed_static_table(&self) -> [bool; 256] {
        std::array::from_fn(|id| self.is_unboxed_static(id as u8))
    }

    /// Number of classes that count in the mIoU mean (all but free).
    pub fn num_scored(&self) -> usize {
        self.classes.len() - 1
    }
}

/// A class entry of a taxonomy table.
pub(crate) const fn class(id: u8, name: &'static str, color: [u8; 3]) -> ClassInfo {
    ClassInfo { id, name, color }
}

/// Colour used for free space where it is drawn at all.
const FREE_COLOR: [u8; 3] = [255, 255, 255];

/// Occ3D-nuScenes: ids 0..16 as the nuScenes-lidarseg 16-class set plus `others`, 17 = free. The
/// palette is the common one of the public visualisers.
pub const OCC3D_NUSCENES: Taxonomy = Taxonomy {
    name: "Occ3D-nuScenes",
    general_object: 0,
    classes: &[
        class(0, "others", [0, 0, 0]),
        class(1, "barrier", [112, 128, 144]),
        class(2, "bicycle", [220, 20, 60]),
        class(3, "bus", [255, 127, 80]),
        class(4, "car", [255, 158, 0]),
        class(5, "construction_vehicle", [233, 150, 70]),
        class(6, "motorcycle", [255, 61, 99]),
        class(7, "pedestrian", [0, 0, 230]),
        class(8, "traffic_cone", [47, 79, 79]),
        class(9, "trailer", [255, 140, 0]),
        class(10, "truck", [255, 99, 71]),
        class(11, "driveable_surface", [0, 207, 191]),
        class(12, "other_flat", [175, 0, 75]),
        class(13, "sidewalk", [75, 0, 75]),
        class(14, "terrain", [112, 180, 60]),
        class(15, "manmade", [222, 184, 135]),
        class(16, "vegetation", [0, 175, 0]),
        class(17, "free", FREE_COLOR),
    ],
};

/// Occ3D-Waymo after loading: ids 0..14, 15 = free (stored as [`WAYMO_FREE_STORED`]).
pub const OCC3D_WAYMO: Taxonomy = Taxonomy {
    name: "Occ3D-Waymo",
    general_object: 0,
    classes: &[
        class(0, "general_object", [0, 0, 0]),
        class(1, "vehicle", [255, 158, 0]),
        class(2, "pedestrian", [0, 0, 230]),
        class(3, "sign", [255, 255, 0]),
        class(4, "cyclist", [220, 20, 60]),
        class(5, "traffic_light", [255, 0, 255]),
        class(6, "pole", [160, 160, 160]),
        class(7, "construction_cone", [47, 79, 79]),
        class(8, "bicycle", [255, 61, 99]),
        class(9, "motorcycle", [255, 99, 71]),
        class(10, "building", [222, 184, 135]),
        class(11, "vegetation", [0, 175, 0]),
        class(12, "tree_trunk", [135, 60, 0]),
        class(13, "road", [0, 207, 191]),
        class(14, "walkable", [75, 0, 75]),
        class(15, "free", FREE_COLOR),
    ],
};

/// The value that Occ3D-Waymo files store for free voxels.
pub const WAYMO_FREE_STORED: u8 = 23;

/// The 32 nuScenes-lidarseg classes by their `category.json` index.
pub const LIDARSEG_CLASSES: [&str; 32] = [
    "noise",
    "animal",
    "human.pedestrian.adult",
    "human.pedestrian.child",
    "human.pedestrian.construction_worker",
    "human.pedestrian.personal_mobility",
    "human.pedestrian.police_officer",
    "human.pedestrian.stroller",
    "human.pedestrian.wheelchair",
    "movable_object.barrier",
    "movable_object.debris",
    "movable_object.pushable_pullable",
    "movable_object.trafficcone",
    "static_object.bicycle_rack",
    "vehicle.bicycle",
    "vehicle.bus.bendy",
    "vehicle.bus.rigid",
    "vehicle.car",
    "vehicle.construction",
    "vehicle.emergency.ambulance",
    "vehicle.emergency.police",
    "vehicle.motorcycle",
    "vehicle.trailer",
    "vehicle.truck",
    "flat.driveable_surface",
    "flat.other",
    "flat.sidewalk",
    "flat.terrain",
    "static.manmade",
    "static.other",
    "static.vegetation",
    "vehicle.ego",
];

/// Occ3D-nuScenes id of a lidarseg category name, as the devkit's `LidarsegClassMapper` maps it
/// (everything the devkit ignores becomes 0, `others`). `None` for a name that is not one of the
/// 32 lidarseg categories.
pub fn lidarseg_name_to_occ3d(name: &str) -> Option<u8> {
    let id = match name {
        "human.pedestrian.adult"
        | "human.pedestrian.child"
        | "human.pedestrian.police_officer"
        | "human.pedestrian.construction_worker" => 7,
        "vehicle.car" => 4,
        "vehicle.motorcycle" => 6,
        "vehicle.bicycle" => 2,
        "vehicle.bus.bendy" | "vehicle.bus.rigid" => 3,
        "vehicle.truck" => 10,
        "vehicle.construction" => 5,
        "vehicle.trailer" => 9,
        "movable_object.barrier" => 1,
        "movable_object.trafficcone" => 8,
        "flat.driveable_surface" => 11,
        "flat.sidewalk" => 13,
        "flat.terrain" => 14,
        "flat.other" => 12,
        "static.manmade" => 15,
        "static.vegetation" => 16,
        n if LIDARSEG_CLASSES.contains(&n) => 0,
        _ => return None,
    };
    Some(id)
}

/// Occ3D-nuScenes id of a lidarseg index (0..31); `None` for an index out of range.
pub fn lidarseg_index_to_occ3d(index: u8) -> Option<u8> {
    LIDARSEG_CLASSES
        .get(index as usize)
        .and_then(|n| lidarseg_name_to_occ3d(n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nuscenes_ids_are_dense_and_free_is_17() {
        assert_eq!(OCC3D_NUSCENES.num_classes(), 18);
        assert_eq!(OCC3D_NUSCENES.free_id(), 17);
        for (i, c) in OCC3D_NUSCENES.classes.iter().enumerate() {
            assert_eq!(c.id as usize, i);
        }
        assert_eq!(OCC3D_NUSCENES.id_of("driveable_surface"), Some(11));
        assert_eq!(OCC3D_WAYMO.free_id(), 15);
        for (i, c) in OCC3D_WAYMO.classes.iter().enumerate() {
            assert_eq!(c.id as usize, i);
        }
    }

    #[test]
    fn unboxed_static_classes_are_free_general_objects_and_the_background() {
        let unboxed: Vec<u8> = (0..18)
            .filter(|&c| OCC3D_NUSCENES.is_unboxed_static(c))
            .collect();
        // others, driveable_surface .. vegetation, free.
        assert_eq!(unboxed, vec![0, 11, 12, 13, 14, 15, 16, 17]);
        let waymo: Vec<&str> = (0..16)
            .filter(|&c| OCC3D_WAYMO.is_unboxed_static(c))
            .map(|c| OCC3D_WAYMO.name(c))
            .collect();
        assert!(waymo.contains(&"general_object") && waymo.contains(&"building"));
        assert!(!waymo.contains(&"vehicle") && !waymo.contains(&"pedestrian"));
    }

    #[test]
    fn lidarseg_mapping_matches_devkit() {
        // Every one of the 16 target classes is reached, by the devkit's names.
        let expected: [(u8, u8); 32] = [
            (0, 0),
            (1, 0),
            (2, 7),
            (3, 7),
            (4, 7),
            (5, 0),
            (6, 7),
            (7, 0),
            (8, 0),
            (9, 1),
            (10, 0),
            (11, 0),
            (12, 8),
            (13, 0),
            (14, 2),
            (15, 3),
            (16, 3),
            (17, 4),
            (18, 5),
            (19, 0),
            (20, 0),
            (21, 6),
            (22, 9),
            (23, 10),
            (24, 11),
            (25, 12),
            (26, 13),
            (27, 14),
            (28, 15),
            (29, 0),
            (30, 16),
            (31, 0),
        ];
        for (fine, coarse) in expected {
            assert_eq!(lidarseg_index_to_occ3d(fine), Some(coarse), "index {fine}");
        }
        assert_eq!(lidarseg_index_to_occ3d(32), None);
        assert_eq!(lidarseg_name_to_occ3d("vehicle.spaceship"), None);
    }
}
