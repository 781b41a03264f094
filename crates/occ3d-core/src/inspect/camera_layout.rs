//! Where each camera of a frame goes in the inspector's camera strip: the rig's physical layout
//! where the rig is known (nuScenes: front row left, front, right over the back row left, back,
//! right, as seen from above and behind the car; Waymo: one row from the left side to the right
//! side), rows of three in the given order otherwise.

/// The nuScenes rig, row by row.
const NUSCENES: [[&str; 3]; 2] = [
    ["CAM_FRONT_LEFT", "CAM_FRONT", "CAM_FRONT_RIGHT"],
    ["CAM_BACK_LEFT", "CAM_BACK", "CAM_BACK_RIGHT"],
];

/// The Waymo rig, left to right.
const WAYMO: [&str; 5] = [
    "SIDE_LEFT",
    "FRONT_LEFT",
    "FRONT",
    "FRONT_RIGHT",
    "SIDE_RIGHT",
];

/// Rows of indices into `names`; every index appears once.
pub fn strip_rows(names: &[&str]) -> Vec<Vec<usize>> {
    let find = |n: &str| names.iter().position(|m| *m == n);
    let rig = |rows: &[&[&str]]| -> Option<Vec<Vec<usize>>> {
        let placed: Option<Vec<Vec<usize>>> = rows
            .iter()
            .map(|row| row.iter().map(|n| find(n)).collect())
            .collect();
        placed.filter(|p| p.iter().map(Vec::len).sum::<usize>() == names.len())
    };
    let nuscenes: Vec<&[&str]> = NUSCENES.iter().map(|r| &r[..]).collect();
    rig(&nuscenes)
        .or_else(|| rig(&[&WAYMO[..]]))
        .unwrap_or_else(|| {
            (0..names.len())
                .collect::<Vec<_>>()
                .chunks(3)
                .map(<[usize]>::to_vec)
                .collect()
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nuscenes_cameras_sit_as_on_the_car() {
        // The order nuScenes lists its sensors in.
        let names = crate::datasets::nuscenes::CAMERA_CHANNELS;
        assert_eq!(strip_rows(&names), vec![vec![5, 0, 1], vec![4, 3, 2]]);
    }

    #[test]
    fn waymo_cameras_make_one_row_and_unknown_rigs_rows_of_three() {
        let waymo = [
            "FRONT",
            "FRONT_LEFT",
            "FRONT_RIGHT",
            "SIDE_LEFT",
            "SIDE_RIGHT",
        ];
        assert_eq!(strip_rows(&waymo), vec![vec![3, 1, 0, 2, 4]]);
        // Five of the six nuScenes cameras: not the rig, so in order.
        let partial = ["CAM_FRONT", "CAM_BACK", "a", "b", "c"];
        assert_eq!(strip_rows(&partial), vec![vec![0, 1, 2], vec![3, 4]]);
        assert!(strip_rows(&[]).is_empty());
    }
}
