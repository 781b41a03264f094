//! Edit commands: plain data (serde) that say what to change, so that they can be journaled and
//! replayed. Applying one to a label records a sparse [`Delta`].

use super::delta::{Delta, Field};
use super::voxel_box::VoxelBox;
use crate::error::{Error, Result};
use crate::label::OccLabel;

/// Which visibility mask a command sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mask {
    /// `mask_lidar`.
    Lidar,
    /// `mask_camera`.
    Camera,
}

/// An edit of one label.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "command", rename_all = "snake_case")]
pub enum EditCommand {
    /// Set the class of these voxels (flat indices); the free id frees them.
    SetClass {
        /// Flat voxel indices.
        voxels: Vec<u32>,
        /// Class id.
        class: u8,
    },
    /// Set each of these voxels to its own class (a scene edit carried into another keyframe,
    /// where one edit may give different voxels different classes).
    SetClasses {
        /// Flat voxel indices.
        voxels: Vec<u32>,
        /// The class of each voxel, in the same order.
        classes: Vec<u8>,
    },
    /// Set a mask bit of these voxels.
    SetMask {
        /// Flat voxel indices.
        voxels: Vec<u32>,
        /// Which mask.
        mask: Mask,
        /// Observed or not.
        value: bool,
    },
    /// Replace the box `min..=max` (voxel indices) with a pipeline result: the arrays hold the
    /// box's voxels in C order.
    ReplaceRegion {
        /// Lower corner (inclusive).
        min: [usize; 3],
        /// Upper corner (inclusive).
        max: [usize; 3],
        /// New semantics of the box.
        semantics: Vec<u8>,
        /// New LiDAR mask of the box.
        mask_lidar: Vec<u8>,
        /// New camera mask of the box.
        mask_camera: Vec<u8>,
    },
    /// Give every voxel of general-object instance `instance` the class `class` (the voxels
    /// leave the instance set when the class is not the general-object class).
    RelabelInstance {
        /// Instance id.
        instance: u16,
        /// New class.
        class: u8,
    },
    /// Merge instance `merge` into `keep`.
    MergeInstances {
        /// Surviving id.
        keep: u16,
        /// Id that disappears.
        merge: u16,
    },
    /// Move these voxels of `instance` to a new instance (the next free id).
    SplitInstance {
        /// Instance id.
        instance: u16,
        /// Flat indices of the voxels that form the new instance.
        voxels: Vec<u32>,
    },
    /// Make the occupied ones of these voxels one new general object: they take the
    /// general-object class and the next free instance id, leaving any instance they were in (a
    /// selection over several objects merges them into one).
    MakeGeneralObject {
        /// Flat voxel indices.
        voxels: Vec<u32>,
    },
    /// Mark instance `instance` as reviewed (or not); changes no voxel, lives in the journal.
    MarkReviewed {
        /// Instance id.
        instance: u16,
        /// Reviewed or not.
        reviewed: bool,
    },
}

impl EditCommand {
    /// A short name for the history list.
    pub fn name(&self) -> String {
        match self {
            EditCommand::SetClass { voxels, class } => {
                format!("set class {class} on {} voxels", voxels.len())
            }
            EditCommand::SetClasses { voxels, .. } => {
                format!("set the classes of {} voxels", voxels.len())
            }
            EditCommand::SetMask {
                voxels,
                mask,
                value,
            } => format!(
                "set {mask:?} mask {} on {} voxels",
                u8::from(*value),
                voxels.len()
            ),
            EditCommand::ReplaceRegion { min, max, .. } => {
                format!("replace region {min:?}..{max:?}")
            }
            EditCommand::RelabelInstance { instance, class } => {
                format!("relabel GO {instance} as {class}")
            }
            EditCommand::MergeInstances { keep, merge } => format!("merge GO {merge} into {keep}"),
            EditCommand::SplitInstance { instance, voxels } => {
                format!("split {} voxels off GO {instance}", voxels.len())
            }
            EditCommand::MakeGeneralObject { voxels } => {
                format!("make {} voxels a general object", voxels.len())
            }
            EditCommand::MarkReviewed { instance, reviewed } => {
                format!(
                    "mark GO {instance} {}",
                    if *reviewed {
                        "reviewed"
                    } else {
                        "not reviewed"
                    }
                )
            }
        }
    }

    /// Applies the command to `label`, returning what changed. Fails, changing nothing, on
    /// out-of-range voxels, unknown classes or missing instances.
    pub fn apply(&self, label: &mut OccLabel) -> Result<Delta> {
        self.validate(label)?;
        let mut d = Delta::default();
        match self {
            EditCommand::SetClass { voxels, class } => {
                for &v in voxels {
                    d.set(label, Field::Semantics, v as usize, *class as u16);
                }
                sync_instances(label, &mut d, voxels.iter().map(|&v| v as usize));
            }
            EditCommand::SetClasses { voxels, classes } => {
                for (&v, &class) in voxels.iter().zip(classes) {
                    d.set(label, Field::Semantics, v as usize, class as u16);
                }
                sync_instances(label, &mut d, voxels.iter().map(|&v| v as usize));
            }
            EditCommand::SetMask {
                voxels,
                mask,
                value,
            } => {
                let field = match mask {
                    Mask::Lidar => Field::MaskLidar,
                    Mask::Camera => Field::MaskCamera,
                };
                for &v in voxels {
                    d.set(label, field, v as usize, u16::from(*value));
                }
            }
            EditCommand::ReplaceRegion {
                min,
                max,
                semantics,
                mask_lidar,
                mask_camera,
            } => {
                let flats = VoxelBox {
                    min: *min,
                    max: *max,
                }
                .flats(&label.grid);
                for (n, &f) in flats.iter().enumerate() {
                    d.set(label, Field::Semantics, f, semantics[n] as u16);
                    d.set(label, Field::MaskLidar, f, mask_lidar[n] as u16);
                    d.set(label, Field::MaskCamera, f, mask_camera[n] as u16);
                }
                sync_instances(label, &mut d, flats.into_iter());
            }
            EditCommand::RelabelInstance { instance, class } => {
                let members = instance_voxels(label, *instance);
                for &f in &members {
                    d.set(label, Field::Semantics, f, *class as u16);
                }
                sync_instances(label, &mut d, members.into_iter());
            }
            EditCommand::MergeInstances { keep, merge } => {
                for f in instance_voxels(label, *merge) {
                    d.set(label, Field::GoInstances, f, *keep);
                }
            }
            EditCommand::SplitInstance { instance, voxels } => {
                let next = next_instance(label)?;
                for &v in voxels {
                    if instance_of(label, v as usize) == *instance {
                        d.set(label, Field::GoInstances, v as usize, next);
                    }
                }
            }
            EditCommand::MakeGeneralObject { voxels } => {
                let (next, free) = (next_instance(label)?, label.taxonomy().free_id());
                let general = label.taxonomy().general_object;
                for &v in voxels {
                    let f = v as usize;
                    if label.semantics.as_slice()[f] != free {
                        d.set(label, Field::Semantics, f, general as u16);
                        d.set(label, Field::GoInstances, f, next);
                    }
                }
            }
            EditCommand::MarkReviewed { .. } => {}
        }
        Ok(d)
    }

    fn validate(&self, label: &OccLabel) -> Result<()> {
        let n = label.grid.len();
        let classes = label.taxonomy().num_classes();
        let bad_voxel = |voxels: &[u32]| voxels.iter().find(|&&v| v as usize >= n).copied();
        let check_voxels = |voxels: &[u32]| match bad_voxel(voxels) {
            Some(v) => Err(Error::Invalid(format!(
                "{}: voxel {v} is outside the grid of {n} voxels",
                self.name()
            ))),
            None => Ok(()),
        };
        let check_class = |c: u8| {
            if (c as usize) < classes {
                Ok(())
            } else {
                Err(Error::Invalid(format!(
                    "{}: class id {c} is not a {} class",
                    self.name(),
                    label.taxonomy().name
                )))
            }
        };
        let check_instance = |id: u16| {
            let present = id != 0
                && label
                    .go_instances
                    .as_ref()
                    .is_some_and(|g| g.as_slice().contains(&id));
            if present {
                Ok(())
            } else {
                Err(Error::Invalid(format!(
                    "{}: no general-object instance {id}",
                    self.name()
                )))
            }
        };
        match self {
            EditCommand::SetClass { voxels, class } => {
                check_voxels(voxels)?;
                check_class(*class)
            }
            EditCommand::SetClasses { voxels, classes } => {
                check_voxels(voxels)?;
                if voxels.len() != classes.len() {
                    return Err(Error::Invalid(format!(
                        "{}: {} classes for {} voxels",
                        self.name(),
                        classes.len(),
                        voxels.len()
                    )));
                }
                classes.iter().try_for_each(|&c| check_class(c))
            }
            EditCommand::SetMask { voxels, .. } | EditCommand::MakeGeneralObject { voxels } => {
                check_voxels(voxels)
            }
            EditCommand::ReplaceRegion {
                min,
                max,
                semantics,
                mask_lidar,
                mask_camera,
            } => {
                let dims = label.grid.dims;
                let region = VoxelBox {
                    min: *min,
                    max: *max,
                };
                if !region.fits(dims) {
                    return Err(Error::Invalid(format!(
                        "{}: the box is not inside the grid {dims:?}",
                        self.name()
                    )));
                }
                let len = region.len();
                if [semantics.len(), mask_lidar.len(), mask_camera.len()] != [len; 3] {
                    return Err(Error::Invalid(format!(
                        "{}: arrays must hold the box's {len} voxels",
                        self.name()
                    )));
                }
                if let Some(&c) = semantics.iter().find(|&&c| c as usize >= classes) {
                    check_class(c)?;
                }
                Ok(())
            }
            EditCommand::RelabelInstance { instance, class } => {
                check_instance(*instance)?;
                check_class(*class)
            }
            EditCommand::MergeInstances { keep, merge } => {
                check_instance(*keep)?;
                check_instance(*merge)
            }
            EditCommand::SplitInstance { instance, voxels } => {
                check_voxels(voxels)?;
                check_instance(*instance)
            }
            EditCommand::MarkReviewed { instance, .. } => check_instance(*instance),
        }
    }
}

fn instance_of(label: &OccLabel, voxel: usize) -> u16 {
    label
        .go_instances
        .as_ref()
        .map_or(0, |g| g.as_slice()[voxel])
}

/// The command that splits off the part of instance `id` inside `region` as a new instance.
pub fn split_by_box(label: &OccLabel, id: u16, region: &VoxelBox) -> EditCommand {
    let voxels = instance_voxels(label, id)
        .into_iter()
        .filter(|&f| region.contains(label.grid.unflat(f)))
        .map(|f| f as u32)
        .collect();
    EditCommand::SplitInstance {
        instance: id,
        voxels,
    }
}

/// Flat indices of the voxels of instance `id`.
pub fn instance_voxels(label: &OccLabel, id: u16) -> Vec<usize> {
    label.go_instances.as_ref().map_or_else(Vec::new, |g| {
        g.as_slice()
            .iter()
            .enumerate()
            .filter(|(_, v)| **v == id)
            .map(|(i, _)| i)
            .collect()
    })
}

fn next_instance(label: &OccLabel) -> Result<u16> {
    let max = label
        .go_instances
        .as_ref()
        .and_then(|g| g.as_slice().iter().copied().max())
        .unwrap_or(0);
    max.checked_add(1)
        .ok_or_else(|| Error::Invalid("all 65535 instance ids are in use".into()))
}

/// Keeps `go_instances` consistent after class changes: a voxel that is no longer of the general
/// class leaves its instance. (Voxels that become general objects are not given an instance: the
/// annotator assigns them with split or merge.)
fn sync_instances(label: &mut OccLabel, d: &mut Delta, voxels: impl Iterator<Item = usize>) {
    if label.go_instances.is_none() {
        return;
    }
    let general = label.taxonomy().general_object;
    for f in voxels {
        if label.semantics.as_slice()[f] != general && instance_of(label, f) != 0 {
            d.set(label, Field::GoInstances, f, 0);
        }
    }
}
