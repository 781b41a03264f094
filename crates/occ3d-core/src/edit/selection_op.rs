//! What can be done to a selection, as edit commands on the label it was evaluated on: relabel
//! its occupied voxels, erase them, fill its free voxels with a class, or make its occupied
//! voxels one general object. (Refining inside a selection is the region tool's:
//! [`refine_selection`](super::region::refine_selection).)

use super::command::EditCommand;
use crate::error::{Error, Result};
use crate::label::OccLabel;

/// An operation on the selected voxels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SelectionOp {
    /// The occupied voxels take this class.
    Relabel(u8),
    /// The occupied voxels become free.
    Erase,
    /// The free voxels take this class.
    FillFree(u8),
    /// The occupied voxels become one new general object.
    MakeGeneralObject,
}

impl SelectionOp {
    /// The tool's name in the journal.
    pub fn tool(self) -> &'static str {
        match self {
            SelectionOp::Relabel(_) => "select-relabel",
            SelectionOp::Erase => "select-erase",
            SelectionOp::FillFree(_) => "select-fill",
            SelectionOp::MakeGeneralObject => "select-make-go",
        }
    }

    /// The command that does it to `voxels` (flat, ascending) of `label`; an error for a class
    /// the label's taxonomy does not have (the free class is no class to relabel or fill with).
    pub fn command(self, label: &OccLabel, voxels: &[u32]) -> Result<EditCommand> {
        let tax = label.taxonomy();
        let free = tax.free_id();
        let sem = label.semantics.as_slice();
        let occupied = |want: bool| {
            voxels
                .iter()
                .copied()
                .filter(|&v| (sem[v as usize] != free) == want)
                .collect::<Vec<u32>>()
        };
        let check = |class: u8| {
            if class < free {
                Ok(class)
            } else {
                Err(Error::Invalid(format!(
                    "{}: class id {class} is not a {} class to give voxels",
                    self.tool(),
                    tax.name
                )))
            }
        };
        Ok(match self {
            SelectionOp::Relabel(class) => EditCommand::SetClass {
                voxels: occupied(true),
                class: check(class)?,
            },
            SelectionOp::Erase => EditCommand::SetClass {
                voxels: occupied(true),
                class: free,
            },
            SelectionOp::FillFree(class) => EditCommand::SetClass {
                voxels: occupied(false),
                class: check(class)?,
            },
            SelectionOp::MakeGeneralObject => EditCommand::MakeGeneralObject {
                voxels: occupied(true),
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Dense3, GridSpec};
    use crate::label::Flavour;

    /// Six voxels in a row: car, free, manmade, general object 3, general object 5, free.
    fn label() -> OccLabel {
        let grid = GridSpec {
            min: [0.0; 3],
            voxel_size: [1.0; 3],
            dims: [1, 1, 6],
        };
        let mut l = OccLabel::empty(grid, Flavour::Nuscenes);
        l.semantics = Dense3::from_vec(grid.dims, vec![4, 17, 15, 0, 0, 17]).unwrap();
        l.go_instances = Some(Dense3::from_vec(grid.dims, vec![0, 0, 0, 3, 5, 0]).unwrap());
        l
    }

    fn run(op: SelectionOp, voxels: &[u32]) -> OccLabel {
        let mut l = label();
        op.command(&l, voxels).unwrap().apply(&mut l).unwrap();
        l
    }

    #[test]
    fn relabel_and_erase_touch_occupied_voxels_and_fill_touches_free_ones() {
        let all: Vec<u32> = (0..6).collect();
        let sem = |l: OccLabel| l.semantics.as_slice().to_vec();
        assert_eq!(
            sem(run(SelectionOp::Relabel(16), &all)),
            [16, 17, 16, 16, 16, 17]
        );
        assert_eq!(
            sem(run(SelectionOp::Erase, &[0, 1, 2])),
            [17, 17, 17, 0, 0, 17]
        );
        assert_eq!(
            sem(run(SelectionOp::FillFree(11), &all)),
            [4, 11, 15, 0, 0, 11]
        );
        let relabelled = run(SelectionOp::Relabel(16), &[3]);
        assert_eq!(
            relabelled.go_instances.unwrap().as_slice(),
            [0, 0, 0, 0, 5, 0],
            "a voxel that stops being a general object leaves its instance"
        );
        assert!(SelectionOp::Relabel(17).command(&label(), &all).is_err());
        assert!(SelectionOp::FillFree(200).command(&label(), &all).is_err());
    }

    #[test]
    fn making_a_general_object_merges_what_it_covers_into_one_new_instance() {
        let mut l = label();
        let command = SelectionOp::MakeGeneralObject
            .command(&l, &[1, 2, 3, 4])
            .unwrap();
        let delta = command.apply(&mut l).unwrap();
        assert_eq!(l.semantics.as_slice(), [4, 17, 0, 0, 0, 17]);
        assert_eq!(
            l.go_instances.as_ref().unwrap().as_slice(),
            [0, 0, 6, 6, 6, 0]
        );
        delta.undo(&mut l);
        assert_eq!(l, label(), "undo restores the label");
        let line = serde_json::to_string(&command).unwrap();
        assert!(
            line.contains("\"command\":\"make_general_object\""),
            "{line}"
        );
        assert_eq!(serde_json::from_str::<EditCommand>(&line).unwrap(), command);
    }
}
