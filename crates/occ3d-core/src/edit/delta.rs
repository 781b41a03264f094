//! Sparse deltas: the before and after value of every voxel a command changed, per layer. Undo
//! applies the befores, redo the afters; memory follows the edit, not the grid.

use crate::label::OccLabel;

/// Which array of a label a change touches.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Field {
    /// `semantics`.
    Semantics,
    /// `mask_lidar`.
    MaskLidar,
    /// `mask_camera`.
    MaskCamera,
    /// `go_instances`.
    GoInstances,
}

/// One changed voxel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Change {
    /// The array.
    pub field: Field,
    /// Flat voxel index.
    pub voxel: u32,
    /// Value before.
    pub before: u16,
    /// Value after.
    pub after: u16,
}

/// The changes of one command, in the order they were made (each voxel and field at most once).
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Delta {
    /// Changed voxels.
    pub changes: Vec<Change>,
}

fn read(label: &OccLabel, field: Field, voxel: usize) -> u16 {
    match field {
        Field::Semantics => label.semantics.as_slice()[voxel] as u16,
        Field::MaskLidar => label.mask_lidar.as_slice()[voxel] as u16,
        Field::MaskCamera => label.mask_camera.as_slice()[voxel] as u16,
        Field::GoInstances => label
            .go_instances
            .as_ref()
            .map_or(0, |g| g.as_slice()[voxel]),
    }
}

fn write(label: &mut OccLabel, field: Field, voxel: usize, value: u16) {
    match field {
        Field::Semantics => label.semantics.as_mut_slice()[voxel] = value as u8,
        Field::MaskLidar => label.mask_lidar.as_mut_slice()[voxel] = value as u8,
        Field::MaskCamera => label.mask_camera.as_mut_slice()[voxel] = value as u8,
        Field::GoInstances => {
            let dims = label.grid.dims;
            label
                .go_instances
                .get_or_insert_with(|| crate::grid::Dense3::filled(dims, 0))
                .as_mut_slice()[voxel] = value
        }
    }
}

impl Delta {
    /// Sets `field` of `voxel` to `value` in `label`, recording the change if it is one.
    pub fn set(&mut self, label: &mut OccLabel, field: Field, voxel: usize, value: u16) {
        let before = read(label, field, voxel);
        if before != value {
            write(label, field, voxel, value);
            self.changes.push(Change {
                field,
                voxel: voxel as u32,
                before,
                after: value,
            });
        }
    }

    /// Restores the befores (in reverse order).
    pub fn undo(&self, label: &mut OccLabel) {
        for c in self.changes.iter().rev() {
            write(label, c.field, c.voxel as usize, c.before);
        }
    }

    /// Applies the afters again.
    pub fn redo(&self, label: &mut OccLabel) {
        for c in &self.changes {
            write(label, c.field, c.voxel as usize, c.after);
        }
    }

    /// Distinct voxels touched.
    pub fn voxels(&self) -> usize {
        let mut v: Vec<u32> = self.changes.iter().map(|c| c.voxel).collect();
        v.sort_unstable();
        v.dedup();
        v.len()
    }

    /// Bytes held (for the history's memory figure).
    pub fn bytes(&self) -> usize {
        self.changes.len() * std::mem::size_of::<Change>()
    }
}
