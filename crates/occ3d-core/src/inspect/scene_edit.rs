//! Scene edits as the inspector plans them: an edit made in the shown keyframe becomes one part
//! per keyframe of its scene that it changes, each with its voxel count, for the preview and for
//! [`SceneHistory`](crate::edit::scene_history::SceneHistory) to apply.
//!
//! - Voxel edits (paint, erase, component relabel, region refinement) apply as made in the shown
//!   keyframe; their static semantic changes are carried to the others through the ego poses
//!   ([`StaticChanges`]).
//! - General-object edits (relabel, merge, mark reviewed) apply to the object's instance in
//!   each keyframe of its track ([`SceneObjects`]).
//! - Operations on a drawn selection are made in each keyframe on the selection evaluated there:
//!   its shapes are anchored to the global frame.
//! - Mask edits and splits belong to one keyframe and are refused.

use super::Source;
use super::source::SceneKeyframe;
use super::tracks::SceneObjects;
use crate::edit::carry::StaticChanges;
use crate::edit::command::EditCommand;
use crate::edit::scene_history::{SceneEdit, ScenePart};
use crate::edit::selection::Selection;
use crate::edit::selection_op::SelectionOp;
use crate::error::{Error, Result};
use crate::io::load_label;
use crate::label::OccLabel;

/// What a scene edit starts from: the shown keyframe and its label as saved (no unsaved edits),
/// and the scene's tracked objects once known.
pub struct EditedKeyframe<'a> {
    /// The source.
    pub source: &'a Source,
    /// Index of the shown frame in `source.frames`.
    pub frame: usize,
    /// Its label.
    pub label: &'a OccLabel,
    /// The scene's general objects tracked over its saved labels.
    pub objects: Option<&'a SceneObjects>,
}

impl EditedKeyframe<'_> {
    /// The scene edit that makes `command` of `tool` in this keyframe and carries it to the
    /// scene's other keyframes: the parts that change something, in keyframe order.
    pub fn plan(&self, tool: &str, command: &EditCommand) -> Result<SceneEdit> {
        let (scene, keyframes) = self.scene_keyframes()?;
        let tool = format!("scene:{tool}");
        let parts = match command {
            EditCommand::SetClass { .. }
            | EditCommand::SetClasses { .. }
            | EditCommand::ReplaceRegion { .. } => self.carry(&keyframes, &tool, command)?,
            EditCommand::RelabelInstance { .. }
            | EditCommand::MergeInstances { .. }
            | EditCommand::MarkReviewed { .. } => self.per_track(&keyframes, &tool, command)?,
            EditCommand::SetMask { .. }
            | EditCommand::SplitInstance { .. }
            | EditCommand::MakeGeneralObject { .. } => {
                return Err(Error::Invalid(format!(
                    "{} is an edit of one keyframe: masks, splits and voxel lists made a general \
                     object are not carried to the scene (select the object's voxels with a \
                     shape instead)",
                    command.name()
                )));
            }
        };
        Ok(SceneEdit {
            name: format!(
                "{}{} in {} keyframes of {scene}",
                command.name(),
                self.class_named(command),
                parts.len()
            ),
            parts,
        })
    }

    /// The scene edit that does `op` to `selection` in every keyframe of the scene: the selection
    /// is evaluated in each keyframe through its ego pose, so a shape drawn around an object
    /// takes the object's voxels wherever the keyframe sees them. The parts that change
    /// something, in keyframe order.
    pub fn plan_selection(&self, op: SelectionOp, selection: &Selection) -> Result<SceneEdit> {
        let (scene, keyframes) = self.scene_keyframes()?;
        let tool = format!("scene:{}", op.tool());
        let mut parts = Vec::new();
        let mut name = None;
        for k in &keyframes {
            let mut label = if k.frame == self.frame {
                self.label.clone()
            } else {
                load_label(&k.label)?
            };
            let voxels = selection.voxels(&label, &k.ego_to_global);
            let command = op.command(&label, &voxels)?;
            if k.frame == self.frame {
                name = Some(command.name());
            }
            let changes = command.apply(&mut label)?.voxels();
            if changes > 0 {
                parts.push(part(k, &tool, command, changes));
            }
        }
        let what = match op {
            SelectionOp::Relabel(c) | SelectionOp::FillFree(c) => {
                format!(" ({})", self.label.taxonomy().name(c))
            }
            _ => String::new(),
        };
        Ok(SceneEdit {
            name: format!(
                "{}{what} on the selection in {} keyframes of {scene}",
                name.unwrap_or_else(|| op.tool().to_string()),
                parts.len()
            ),
            parts,
        })
    }

    /// The shown keyframe's scene and its keyframes, with their ego poses.
    fn scene_keyframes(&self) -> Result<(&str, Vec<SceneKeyframe>)> {
        let scene = &self.source.frames[self.frame].scene;
        let keyframes = self.source.scene_keyframes(scene).ok_or_else(|| {
            Error::Invalid(
                "a scene edit needs every keyframe's ego pose: open a release or generated root with its annotations.json".into(),
            )
        })?;
        Ok((scene, keyframes))
    }

    /// ` (name)` of the class a command sets, for the history list; empty for commands that set
    /// none or several.
    fn class_named(&self, command: &EditCommand) -> String {
        match command {
            EditCommand::SetClass { class, .. } | EditCommand::RelabelInstance { class, .. } => {
                format!(" ({})", self.label.taxonomy().name(*class))
            }
            _ => String::new(),
        }
    }

    /// The command as made here, and its static changes carried into every other keyframe.
    fn carry(
        &self,
        keyframes: &[SceneKeyframe],
        tool: &str,
        command: &EditCommand,
    ) -> Result<Vec<ScenePart>> {
        let here = keyframes
            .iter()
            .find(|k| k.frame == self.frame)
            .expect("the shown frame is a keyframe of its scene");
        let delta = command.apply(&mut self.label.clone())?;
        let statics = StaticChanges::of(self.label, here.ego_to_global, &delta);
        let mut parts = Vec::new();
        for k in keyframes {
            let (command, changes) = if k.frame == self.frame {
                (command.clone(), delta.voxels())
            } else if statics.is_empty() {
                continue;
            } else {
                let mut label = load_label(&k.label)?;
                let carried = statics.carried_into(&label, &k.ego_to_global);
                let n = carried.apply(&mut label)?.voxels();
                (carried, n)
            };
            if changes > 0 {
                parts.push(part(k, tool, command, changes));
            }
        }
        Ok(parts)
    }

    /// The general-object command made on the instance of the same tracked object in every
    /// keyframe where it appears (for a merge: where both objects appear).
    fn per_track(
        &self,
        keyframes: &[SceneKeyframe],
        tool: &str,
        command: &EditCommand,
    ) -> Result<Vec<ScenePart>> {
        let objects = self.objects.ok_or_else(|| {
            Error::Invalid(
                "the scene's general objects are still being tracked: try again in a moment".into(),
            )
        })?;
        let track = |id: u16| {
            objects.track_of(self.frame, id).ok_or_else(|| {
                Error::Invalid(format!(
                    "GO {id} is not among the scene's tracked objects (save first)"
                ))
            })
        };
        let in_keyframe =
            |t: &super::tracks::Track, k: usize| t.members.iter().find(|m| m.0 == k).map(|m| m.1);
        let mut parts = Vec::new();
        for (k, &frame) in objects.frames.iter().enumerate() {
            let keyframe = keyframes
                .iter()
                .find(|kf| kf.frame == frame)
                .expect("tracked keyframes are the scene's");
            let here = match command {
                EditCommand::RelabelInstance { instance, class } => {
                    in_keyframe(track(*instance)?, k).map(|instance| EditCommand::RelabelInstance {
                        instance,
                        class: *class,
                    })
                }
                EditCommand::MarkReviewed { instance, reviewed } => {
                    in_keyframe(track(*instance)?, k).map(|instance| EditCommand::MarkReviewed {
                        instance,
                        reviewed: *reviewed,
                    })
                }
                EditCommand::MergeInstances { keep, merge } => {
                    match (
                        in_keyframe(track(*keep)?, k),
                        in_keyframe(track(*merge)?, k),
                    ) {
                        (Some(keep), Some(merge)) => {
                            Some(EditCommand::MergeInstances { keep, merge })
                        }
                        _ => None,
                    }
                }
                _ => unreachable!("only general-object commands are planned per track"),
            };
            let Some(here) = here else { continue };
            let mut label = load_label(&keyframe.label)?;
            let changes = here.apply(&mut label)?.voxels();
            // A review mark changes no voxel but is the edit itself.
            if changes > 0 || matches!(here, EditCommand::MarkReviewed { .. }) {
                parts.push(part(keyframe, tool, here, changes));
            }
        }
        Ok(parts)
    }
}

fn part(k: &SceneKeyframe, tool: &str, command: EditCommand, changes: usize) -> ScenePart {
    ScenePart {
        keyframe: k.token.clone(),
        path: k.label.clone(),
        tool: tool.to_string(),
        command,
        changes,
    }
}
