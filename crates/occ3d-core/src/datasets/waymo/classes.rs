//! Waymo's class sets and how they map onto Occ3D-Waymo: the 23 types of the 3D segmentation
//! labels (`segmentation.proto`, `Segmentation.Type`), the 4 box types (`Label.Type`), and the
//! mapping of both onto the 15 Occ3D-Waymo classes. Occ3D never published its mapping; this one
//! merges the vehicle types into `vehicle`, riders into `cyclist`, road, lane markers and other
//! ground into `road`, and walkable ground, sidewalks and curbs into `walkable`.

/// The names of `Segmentation.Type`, by value.
pub const SEGMENTATION_TYPES: [&str; 23] = [
    "UNDEFINED",
    "CAR",
    "TRUCK",
    "BUS",
    "OTHER_VEHICLE",
    "MOTORCYCLIST",
    "BICYCLIST",
    "PEDESTRIAN",
    "SIGN",
    "TRAFFIC_LIGHT",
    "POLE",
    "CONSTRUCTION_CONE",
    "BICYCLE",
    "MOTORCYCLE",
    "BUILDING",
    "VEGETATION",
    "TREE_TRUNK",
    "CURB",
    "ROAD",
    "LANE_MARKER",
    "OTHER_GROUND",
    "WALKABLE",
    "SIDEWALK",
];

/// `Segmentation.Type` values used by name.
pub mod seg {
    pub const UNDEFINED: u8 = 0;
    pub const CAR: u8 = 1;
    pub const TRUCK: u8 = 2;
    pub const BUS: u8 = 3;
    pub const OTHER_VEHICLE: u8 = 4;
    pub const MOTORCYCLIST: u8 = 5;
    pub const BICYCLIST: u8 = 6;
    pub const PEDESTRIAN: u8 = 7;
    pub const SIGN: u8 = 8;
    pub const TRAFFIC_LIGHT: u8 = 9;
    pub const POLE: u8 = 10;
    pub const CONSTRUCTION_CONE: u8 = 11;
    pub const BICYCLE: u8 = 12;
    pub const MOTORCYCLE: u8 = 13;
    pub const BUILDING: u8 = 14;
    pub const VEGETATION: u8 = 15;
    pub const TREE_TRUNK: u8 = 16;
    pub const CURB: u8 = 17;
    pub const ROAD: u8 = 18;
    pub const LANE_MARKER: u8 = 19;
    pub const OTHER_GROUND: u8 = 20;
    pub const WALKABLE: u8 = 21;
    pub const SIDEWALK: u8 = 22;
}

/// `Label.Type` values.
pub mod box_type {
    pub const UNKNOWN: i32 = 0;
    pub const VEHICLE: i32 = 1;
    pub const PEDESTRIAN: i32 = 2;
    pub const SIGN: i32 = 3;
    pub const CYCLIST: i32 = 4;
}

/// The Occ3D-Waymo id of a segmentation type; `None` for a value outside the 23 types.
pub fn segmentation_to_occ3d(value: i32) -> Option<u8> {
    use seg::*;
    let v = u8::try_from(value).ok()?;
    Some(match v {
        UNDEFINED => 0,
        CAR | TRUCK | BUS | OTHER_VEHICLE => 1,
        PEDESTRIAN => 2,
        SIGN => 3,
        MOTORCYCLIST | BICYCLIST => 4,
        TRAFFIC_LIGHT => 5,
        POLE => 6,
        CONSTRUCTION_CONE => 7,
        BICYCLE => 8,
        MOTORCYCLE => 9,
        BUILDING => 10,
        VEGETATION => 11,
        TREE_TRUNK => 12,
        ROAD | LANE_MARKER | OTHER_GROUND => 13,
        CURB | WALKABLE | SIDEWALK => 14,
        _ => return None,
    })
}

/// The category name the project gives a box of `Label.Type` `value` (the names of
/// `describe::LABEL_TYPES` with a `waymo.` prefix, so they never collide with nuScenes'); `None`
/// for an unknown value.
pub fn box_category(value: i32) -> Option<&'static str> {
    Some(match value {
        box_type::UNKNOWN => "waymo.UNKNOWN",
        box_type::VEHICLE => "waymo.VEHICLE",
        box_type::PEDESTRIAN => "waymo.PEDESTRIAN",
        box_type::SIGN => "waymo.SIGN",
        box_type::CYCLIST => "waymo.CYCLIST",
        _ => return None,
    })
}

/// The Occ3D-Waymo id of a box category of [`box_category`]; `None` for another name.
pub fn box_category_to_occ3d(category: &str) -> Option<u8> {
    Some(match category {
        "waymo.UNKNOWN" => 0,
        "waymo.VEHICLE" => 1,
        "waymo.PEDESTRIAN" => 2,
        "waymo.SIGN" => 3,
        "waymo.CYCLIST" => 4,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::taxonomy::OCC3D_WAYMO;

    #[test]
    fn every_type_maps_to_a_class_of_its_name_and_every_class_is_reached() {
        let mut reached = [false; 15];
        for (v, name) in SEGMENTATION_TYPES.iter().enumerate() {
            let id = segmentation_to_occ3d(v as i32).unwrap();
            reached[id as usize] = true;
            let class = OCC3D_WAYMO.name(id);
            let expected = match *name {
                "CAR" | "TRUCK" | "BUS" | "OTHER_VEHICLE" => "vehicle".to_string(),
                "MOTORCYCLIST" | "BICYCLIST" => "cyclist".to_string(),
                "UNDEFINED" => "general_object".to_string(),
                "LANE_MARKER" | "OTHER_GROUND" => "road".to_string(),
                "CURB" | "SIDEWALK" => "walkable".to_string(),
                n => n.to_lowercase(),
            };
            assert_eq!(class, expected, "{name}");
        }
        assert!(reached.iter().all(|&r| r));
        assert_eq!(segmentation_to_occ3d(23), None);
        assert_eq!(segmentation_to_occ3d(-1), None);
    }

    #[test]
    fn box_types_round_trip_through_their_category_names() {
        for t in 0..5 {
            let name = box_category(t).unwrap();
            assert_eq!(box_category_to_occ3d(name), Some(t as u8));
        }
        assert_eq!(box_category(5), None);
        assert_eq!(box_category_to_occ3d("vehicle.car"), None);
    }
}
