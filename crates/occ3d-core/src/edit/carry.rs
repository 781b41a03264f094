//! A static edit carried from the keyframe it was made in to another keyframe of the same scene.
//! The edit's semantic changes (voxel -> new class) are moved through the two keyframes' ego poses
//! by nearest-voxel mapping: each voxel of the other keyframe's grid takes the change of the voxel
//! its centre falls in, in the edited keyframe's grid, so the carried edit has no holes however
//! the poses are turned. Only classes that do not move without a box
//! ([`Taxonomy::is_unboxed_static`](crate::taxonomy::Taxonomy::is_unboxed_static)) are carried or
//! overwritten: a keyframe's boxed objects are its own. A change of an occupied voxel (relabel,
//! erase) is carried onto occupied voxels only, a change of a free one (paint) onto any: a
//! relabelled wall does not grow into the free space beside the other keyframe's wall.

use super::command::EditCommand;
use super::delta::{Delta, Field};
use crate::geometry::Pose;
use crate::grid::GridSpec;
use crate::label::OccLabel;

/// The static semantic changes of one keyframe's edit, in the global frame's terms.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticChanges {
    /// The edited keyframe's grid.
    pub grid: GridSpec,
    /// Its ego -> global pose.
    pub ego_to_global: Pose,
    /// `(flat voxel, new class, whether it was free)`, sorted by voxel.
    pub changes: Vec<(u32, u8, bool)>,
}

impl StaticChanges {
    /// The changes of `delta`, made on `label` (the keyframe as it was before the edit) whose
    /// ego pose is `ego_to_global`, whose class before and after are both unboxed static.
    pub fn of(label: &OccLabel, ego_to_global: Pose, delta: &Delta) -> StaticChanges {
        let taxonomy = label.taxonomy();
        let is_static = |c: u16| u8::try_from(c).is_ok_and(|c| taxonomy.is_unboxed_static(c));
        let free = u16::from(taxonomy.free_id());
        let mut changes: Vec<(u32, u8, bool)> = delta
            .changes
            .iter()
            .filter(|c| c.field == Field::Semantics && is_static(c.before) && is_static(c.after))
            .map(|c| (c.voxel, c.after as u8, c.before == free))
            .collect();
        changes.sort_unstable();
        StaticChanges {
            grid: label.grid,
            ego_to_global,
            changes,
        }
    }

    /// Whether no change is left to carry.
    pub fn is_empty(&self) -> bool {
        self.changes.is_empty()
    }

    fn change_at(&self, flat: u32) -> Option<(u8, bool)> {
        self.changes
            .binary_search_by_key(&flat, |c| c.0)
            .ok()
            .map(|i| (self.changes[i].1, self.changes[i].2))
    }

    /// The command that carries these changes into `label`, whose ego pose is `ego_to_global`:
    /// every voxel whose centre falls in a changed voxel, whose class is unboxed static and
    /// differs from the new one, and is occupied unless the changed voxel was free; in C order.
    pub fn carried_into(&self, label: &OccLabel, ego_to_global: &Pose) -> EditCommand {
        let to_here = ego_to_global.inverse().compose(&self.ego_to_global);
        let to_source = to_here.inverse();
        let grid = &label.grid;
        let taxonomy = label.taxonomy();
        let free = taxonomy.free_id();
        let semantics = label.semantics.as_slice();
        let (mut voxels, mut classes) = (Vec::new(), Vec::new());
        let Some((lo, hi)) = self.bounds_in(grid, &to_here) else {
            return EditCommand::SetClasses { voxels, classes };
        };
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                for k in lo[2]..=hi[2] {
                    let at = to_source.transform_point(grid.voxel_center([i, j, k]));
                    let Some(from) = self.grid.voxel_of(at) else {
                        continue;
                    };
                    let Some((class, was_free)) = self.change_at(self.grid.flat(from) as u32)
                    else {
                        continue;
                    };
                    let flat = grid.flat([i, j, k]);
                    let now = semantics[flat];
                    let reaches = was_free || now != free;
                    if now != class && taxonomy.is_unboxed_static(now) && reaches {
                        voxels.push(flat as u32);
                        classes.push(class);
                    }
                }
            }
        }
        EditCommand::SetClasses { voxels, classes }
    }

    /// The box of `grid`'s voxels whose centres can fall in a changed voxel, clipped to the
    /// grid; `None` when it misses the grid. Such a centre lies within half a changed voxel's
    /// diagonal of that voxel's carried centre, so the box of the carried centres is grown by
    /// that distance in voxels of `grid`.
    fn bounds_in(&self, grid: &GridSpec, to_here: &Pose) -> Option<([usize; 3], [usize; 3])> {
        let reach = 0.5 * glam::DVec3::from_array(self.grid.voxel_size).length();
        let margin: [i64; 3] = std::array::from_fn(|a| (reach / grid.voxel_size[a]).ceil() as i64);
        let mut lo = [i64::MAX; 3];
        let mut hi = [i64::MIN; 3];
        for &(flat, ..) in &self.changes {
            let centre = self.grid.voxel_center(self.grid.unflat(flat as usize));
            let Some(c) = grid.voxel_coords(to_here.transform_point(centre)) else {
                continue;
            };
            for a in 0..3 {
                lo[a] = lo[a].min(c[a] - margin[a]);
                hi[a] = hi[a].max(c[a] + margin[a]);
            }
        }
        let mut out = ([0usize; 3], [0usize; 3]);
        for a in 0..3 {
            let top = grid.dims[a] as i64 - 1;
            if lo[a] > top || hi[a] < 0 {
                return None;
            }
            out.0[a] = lo[a].max(0) as usize;
            out.1[a] = hi[a].min(top) as usize;
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, DVec3};

    /// A 10x10x4 grid of 1 m voxels centred on the ego, all free but one manmade column and one
    /// car voxel.
    fn label() -> OccLabel {
        let grid = GridSpec::from_range([-5.0, -5.0, -1.0, 5.0, 5.0, 3.0], [1.0; 3]).unwrap();
        let mut l = OccLabel::empty(grid, crate::label::Flavour::Nuscenes);
        for k in 0..4 {
            l.semantics.as_mut_slice()[grid.flat([7, 5, k])] = 15;
        }
        l.semantics.as_mut_slice()[grid.flat([2, 2, 0])] = 4;
        l
    }

    fn changes_to(label: &OccLabel, voxels: &[[usize; 3]], class: u8, pose: Pose) -> StaticChanges {
        let voxels = voxels.iter().map(|&v| label.grid.flat(v) as u32).collect();
        let delta = EditCommand::SetClass { voxels, class }
            .apply(&mut label.clone())
            .unwrap();
        StaticChanges::of(label, pose, &delta)
    }

    fn flats(command: &EditCommand) -> Vec<(u32, u8)> {
        let EditCommand::SetClasses { voxels, classes } = command else {
            panic!("not carried: {command:?}")
        };
        voxels
            .iter()
            .copied()
            .zip(classes.iter().copied())
            .collect()
    }

    fn moved(changes: &StaticChanges) -> Vec<(u32, u8)> {
        changes.changes.iter().map(|c| (c.0, c.1)).collect()
    }

    #[test]
    fn carried_into_its_own_keyframe_an_edit_is_itself() {
        let l = label();
        let pose = Pose {
            rotation: DQuat::from_rotation_z(0.3),
            translation: DVec3::new(100.0, -20.0, 0.5),
        };
        let c = changes_to(&l, &[[7, 5, 1], [7, 5, 2], [3, 3, 0]], 16, pose);
        let carried = flats(&c.carried_into(&l, &pose));
        assert_eq!(carried, moved(&c));
    }

    #[test]
    fn a_keyframe_two_metres_on_finds_the_edit_two_voxels_back() {
        let l = label();
        let first = Pose::IDENTITY;
        // The ego drove 2 m along x and turned by a quarter turn: a global point p is at
        // R^-1 (p - t) in the second keyframe's frame.
        let second = Pose {
            rotation: DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2),
            translation: DVec3::new(2.0, 0.0, 0.0),
        };
        // The manmade column at x = 2.5 m (voxel 7) becomes vegetation in the first keyframe.
        let c = changes_to(&l, &[[7, 5, 1]], 16, first);
        // In the second, that point is at (0.5, ...) turned: x' = y, y' = -(x - 2) = -0.5.
        let mut other = label();
        let here = other.grid.voxel_of(DVec3::new(0.5, -0.5, 0.5)).unwrap();
        other.semantics.as_mut_slice()[other.grid.flat(here)] = 15;
        let carried = flats(&c.carried_into(&other, &second));
        assert_eq!(carried, vec![(other.grid.flat(here) as u32, 16)]);
    }

    #[test]
    fn boxed_classes_are_neither_carried_nor_overwritten() {
        let l = label();
        let pose = Pose::IDENTITY;
        // Painting the car voxel and a free one as vegetation: the car voxel is not carried.
        let c = changes_to(&l, &[[2, 2, 0], [2, 3, 0]], 16, pose);
        assert_eq!(moved(&c), vec![(l.grid.flat([2, 3, 0]) as u32, 16)]);
        // Painting as car carries nothing.
        assert!(changes_to(&l, &[[2, 3, 0]], 4, pose).is_empty());
        // Where the other keyframe has a car, the carried class does not overwrite it.
        let mut other = label();
        other.semantics.as_mut_slice()[other.grid.flat([2, 3, 0])] = 4;
        assert!(flats(&c.carried_into(&other, &pose)).is_empty());
    }

    #[test]
    fn a_relabel_stays_on_occupied_voxels_a_paint_reaches_free_ones() {
        let l = label();
        let pose = Pose::IDENTITY;
        let mut other = label();
        // The other keyframe's column stands one voxel further in x.
        for k in 0..4 {
            other.semantics.as_mut_slice()[other.grid.flat([7, 5, k])] = 17;
            other.semantics.as_mut_slice()[other.grid.flat([8, 5, k])] = 15;
        }
        // Relabelling the column [7, 5, *] as vegetation: the free voxels of the other
        // keyframe there stay free.
        let column: Vec<[usize; 3]> = (0..4).map(|k| [7, 5, k]).collect();
        let relabel = changes_to(&l, &column, 16, pose);
        assert!(flats(&relabel.carried_into(&other, &pose)).is_empty());
        // Painting the free voxels [8, 5, *] of the first keyframe: the other keyframe's
        // occupied ones there are painted.
        let beside: Vec<[usize; 3]> = (0..4).map(|k| [8, 5, k]).collect();
        let paint = changes_to(&l, &beside, 16, pose);
        assert_eq!(flats(&paint.carried_into(&other, &pose)).len(), 4);
    }

    #[test]
    fn an_edit_outside_the_other_grid_carries_nothing() {
        let l = label();
        let c = changes_to(&l, &[[7, 5, 1]], 16, Pose::IDENTITY);
        let far = Pose {
            rotation: DQuat::IDENTITY,
            translation: DVec3::new(50.0, 0.0, 0.0),
        };
        assert!(flats(&c.carried_into(&l, &far)).is_empty());
    }
}
