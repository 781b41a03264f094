//! Class mapping between formats, through Occ3D-nuScenes' classes where the sources state one:
//! - OpenOcc's ids (v1 and v2) are a permutation of Occ3D's without `others`;
//! - SurroundOcc's and OpenOccupancy's ids 1-16 are Occ3D's, their 0 is noise (ignored by their
//!   loaders), and Occ3D's `others` is written as noise: an occupied voxel their metric ignores;
//! - Occ3D-Waymo, SemanticKITTI and UniOcc state no mapping to nuScenes classes, so none is
//!   guessed: they convert only to themselves.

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
        Format::Occ3d
            | Format::OpenOccV1
            | Format::OpenOccV2
            | Format::SurroundOcc
            | Format::OpenOccupancy
    )
}

/// Class `id` of `format` in Occ3D-nuScenes ids; `format` must map ([`maps_to_occ3d`]).
pub fn to_occ3d(format: Format, id: u8) -> Mapped {
    match format {
        Format::OpenOccV1 | Format::OpenOccV2 => Mapped::Class(OPENOCC_V2_TO_OCC3D[id as usize]),
        Format::SurroundOcc | Format::OpenOccupancy if id == 0 => Mapped::Ignored,
        _ => Mapped::Class(id),
    }
}

/// Occ3D-nuScenes class `id` in `format`'s ids; `format` must map ([`maps_to_occ3d`]).
pub fn from_occ3d(format: Format, id: u8) -> Mapped {
    match format {
        Format::OpenOccV1 | Format::OpenOccV2 => OPENOCC_V2_TO_OCC3D
            .iter()
            .position(|&o| o == id)
            .map_or(Mapped::Unmapped, |p| Mapped::Class(p as u8)),
        _ => Mapped::Class(id),
    }
}

/// The id of every class of `from` in `to`, for a conversion: itself between formats of the
/// same classes; `None` when no mapping joins the two (different classes, one of which does not
/// map to Occ3D-nuScenes).
pub fn class_table(from: Format, to: Format) -> Option<Vec<Mapped>> {
    let n = from.taxonomy().num_classes() as u8;
    // The same classes under another layout (SurroundOcc and OpenOccupancy, OpenOcc v1 and v2).
    let same_classes = from.taxonomy().classes == to.taxonomy().classes;
    if from == to || same_classes {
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
        for format in Format::ALL.into_iter().filter(|&f| maps_to_occ3d(f)) {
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
