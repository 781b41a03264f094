//! Class mapping between formats, through Occ3D-nuScenes' classes where the sources state one:
//! - OpenOcc v2's ids are a permutation of Occ3D's without `others`;
//! - SurroundOcc's ids 1-16 are Occ3D's, its 0 is noise (ignored by its loader), and Occ3D's
//!   `others` is written as SurroundOcc noise: an occupied voxel its metric ignores;
//! - Occ3D-Waymo and SemanticKITTI state no mapping to nuScenes classes, so none is guessed:
//!   they convert only to themselves.

use super::Format;

/// Where a class lands in the other taxonomy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mapped {
    /// That class id.
    Class(u8),
    /// A voxel the source's benchmark ignores (SurroundOcc noise): free and unobserved.
    Ignored,
    /// No class of the other taxonomy corresponds (Occ3D `others` in OpenOcc v2): free.
    Unmapped,
}

/// OpenOcc v2 id -> Occ3D-nuScenes id.
const OPENOCC_V2_TO_OCC3D: [u8; 17] = [4, 10, 9, 3, 5, 2, 6, 7, 8, 1, 11, 12, 13, 14, 15, 16, 17];

/// Whether `format`'s classes map to Occ3D-nuScenes'.
pub fn maps_to_occ3d(format: Format) -> bool {
    matches!(
        format,
        Format::Occ3d | Format::OpenOccV2 | Format::SurroundOcc
    )
}

/// Class `id` of `format` in Occ3D-nuScenes ids; `format` must map ([`maps_to_occ3d`]).
pub fn to_occ3d(format: Format, id: u8) -> Mapped {
    match format {
        Format::OpenOccV2 => Mapped::Class(OPENOCC_V2_TO_OCC3D[id as usize]),
        Format::SurroundOcc if id == 0 => Mapped::Ignored,
        _ => Mapped::Class(id),
    }
}

/// Occ3D-nuScenes class `id` in `format`'s ids; `format` must map ([`maps_to_occ3d`]).
pub fn from_occ3d(format: Format, id: u8) -> Mapped {
    match format {
        Format::OpenOccV2 => OPENOCC_V2_TO_OCC3D
            .iter()
            .position(|&o| o == id)
            .map_or(Mapped::Unmapped, |p| Mapped::Class(p as u8)),
        _ => Mapped::Class(id),
    }
}

/// The id of every class of `from` in `to`, for a conversion; `None` when no mapping joins the
/// two (different formats, one of which does not map to Occ3D-nuScenes).
pub fn class_table(from: Format, to: Format) -> Option<Vec<Mapped>> {
    let n = from.taxonomy().num_classes() as u8;
    if from == to {
        return Some((0..n).map(Mapped::Class).collect());
    }
    if !maps_to_occ3d(from) || !maps_to_occ3d(to) {
        return None;
    }
    Some(
        (0..n)
            .map(|id| match to_occ3d(from, id) {
                Mapped::Class(hub) => from_occ3d(to, hub),
                other => other,
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn openocc_v2_classes_map_by_name_to_occ3d() {
        let (openocc, occ3d) = (Format::OpenOccV2.taxonomy(), Format::Occ3d.taxonomy());
        for class in openocc.classes {
            let Mapped::Class(hub) = to_occ3d(Format::OpenOccV2, class.id) else {
                panic!("{} does not map", class.name)
            };
            assert_eq!(occ3d.name(hub), class.name);
            assert_eq!(from_occ3d(Format::OpenOccV2, hub), Mapped::Class(class.id));
        }
        assert_eq!(from_occ3d(Format::OpenOccV2, 0), Mapped::Unmapped, "others");
    }

    #[test]
    fn surroundocc_shares_occ3d_ids_and_ignores_noise() {
        let (surround, occ3d) = (Format::SurroundOcc.taxonomy(), Format::Occ3d.taxonomy());
        for id in 1..18u8 {
            assert_eq!(surround.name(id), occ3d.name(id));
            assert_eq!(to_occ3d(Format::SurroundOcc, id), Mapped::Class(id));
        }
        assert_eq!(to_occ3d(Format::SurroundOcc, 0), Mapped::Ignored);
        for format in [Format::Occ3d, Format::OpenOccV2, Format::SurroundOcc] {
            let free = format.taxonomy().free_id();
            assert_eq!(to_occ3d(format, free), Mapped::Class(17), "{format}");
        }
    }

    #[test]
    fn no_mapping_is_guessed_for_kitti_or_waymo() {
        assert!(class_table(Format::SemanticKitti, Format::Occ3d).is_none());
        assert!(class_table(Format::Occ3d, Format::Occ3dWaymo).is_none());
        assert!(class_table(Format::SemanticKitti, Format::SemanticKitti).is_some());
    }
}
