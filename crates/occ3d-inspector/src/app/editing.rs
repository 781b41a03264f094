//! Editing the shown frame: the edit panel's actions and the dialogs' answers carried out on the
//! editing state through the library's edit model (`occ3d_core::edit`): every change is an
//! `EditCommand`, autosaved, undoable, and followed by the statistics and the display voxel by
//! voxel; saving is atomic and asks before unsaved edits are dropped.

use super::Inspector;
use crate::edit::view::EditAction;
use crate::edit::{
    Answer, Brush, Editor, Pending, RegionPreview, Scope, Step, Tools, central_region, refinable,
};
use crate::messages::Request;
use crate::viewport::orbit::Orbit;
use occ3d_core::edit::command::split_by_box;
use occ3d_core::edit::component::connected_component;
use occ3d_core::edit::diff::DiffCounts;
use occ3d_core::edit::region::refine_region;
use occ3d_core::edit::voxel_box::VoxelBox;
use occ3d_core::edit::{Document, EditCommand};
use occ3d_core::error::{Error, Result};
use occ3d_core::geometry::PinholeCamera;
use occ3d_core::inspect::LoadedFrame;
use occ3d_core::inspect::stats::FrameStats;
use occ3d_core::label::OccLabel;
use occ3d_core::pipeline::config::RefineConfig;
use occ3d_core::pipeline::refine::MaskedCamera;

impl Inspector {
    /// Whether the shown frame has unsaved edits.
    pub fn is_dirty(&self) -> bool {
        self.state.editor.is_dirty()
    }

    /// The editing state.
    pub fn editor(&self) -> &Editor {
        &self.state.editor
    }

    /// The editing tools' options.
    pub fn tools_mut(&mut self) -> &mut Tools {
        &mut self.state.tools
    }

    /// The edit panel's state.
    pub fn edit_panel_mut(&mut self) -> &mut crate::edit::panel::EditPanel {
        &mut self.panels.edit
    }

    /// The shown frame and its document (opened on the first edit). The frame owns the one copy
    /// of the label; the document's session edits it in place.
    fn frame_and_document(&mut self) -> Result<(&mut LoadedFrame, &mut Document)> {
        self.refuse_read_only()?;
        self.refuse_while_rereading()?;
        let frame = self
            .state
            .frames
            .frame
            .as_mut()
            .ok_or_else(|| Error::Invalid("no frame to edit".into()))?;
        if !frame.label.has_release_classes() {
            return Err(Error::Invalid(format!(
                "{} files open read-only: edit an Occ3D copy (`occ3d-studio convert {} --to occ3d \
                 --out labels.npz`)",
                frame.format,
                frame.frame.label.display()
            )));
        }
        if self.state.editor.doc.is_none() {
            self.state.editor.doc = Some(Document::for_file(&frame.frame.label)?);
        }
        Ok((frame, self.state.editor.doc.as_mut().expect("just made")))
    }

    /// An error when another inspector holds the open root.
    pub(crate) fn refuse_read_only(&self) -> Result<()> {
        match self.state.editor.root.refusal() {
            Some(why) => Err(Error::Invalid(why)),
            None => Ok(()),
        }
    }

    /// An error while the shown frame is read again after a scene edit wrote its file.
    pub(crate) fn refuse_while_rereading(&self) -> Result<()> {
        if self.state.frames.rereading {
            return Err(Error::Invalid(
                "the scene edit's keyframe is being read again; edit it once it is shown".into(),
            ));
        }
        Ok(())
    }

    /// Applies `command` from `tool`; returns the voxels changed. With the scope set to the
    /// scene, the edit is planned for every keyframe of the scene and previewed instead (the
    /// count is then the preview's).
    pub fn apply_edit(&mut self, tool: &str, command: EditCommand) -> Result<usize> {
        if self.state.tools.scope == Scope::Scene {
            return self.plan_scene_edit(tool, &command);
        }
        let (frame, doc) = self.frame_and_document()?;
        let n = doc.session.apply(&mut frame.label, tool, command)?;
        self.autosave_and_follow(Step::Forwards);
        Ok(n)
    }

    /// Undoes the last edit.
    pub fn undo(&mut self) -> bool {
        self.step_history(Step::Backwards)
    }

    /// Redoes the last undone edit.
    pub fn redo(&mut self) -> bool {
        self.step_history(Step::Forwards)
    }

    fn step_history(&mut self, step: Step) -> bool {
        let (Some(frame), Some(doc)) = (
            self.state.frames.frame.as_mut(),
            self.state.editor.doc.as_mut(),
        ) else {
            return false;
        };
        let done = match step {
            Step::Forwards => doc.session.redo(&mut frame.label),
            Step::Backwards => doc.session.undo(&mut frame.label),
        };
        if done {
            self.autosave_and_follow(step);
        }
        done
    }

    fn autosave_and_follow(&mut self, step: Step) {
        let Some(doc) = self.state.editor.doc.as_mut() else {
            return;
        };
        if let Err(e) = doc.autosave() {
            self.state.error = Some(e.to_string());
        }
        // The statistics and the display follow the edit's delta: the cost is the edit's, not
        // the grid's.
        let applied = match step {
            Step::Forwards => doc.session.history().last(),
            Step::Backwards => doc.session.redoable().last(),
        };
        let mut changed = None;
        if let (Some(a), Some(frame)) = (applied, &mut self.state.frames.frame) {
            frame.stats.follow(&a.delta, step == Step::Forwards);
            changed = Some(a.delta.changes.iter().map(|c| c.voxel).collect());
        }
        let had_preview = self.state.editor.preview.take().is_some();
        match changed {
            Some(voxels) if !had_preview => self.scene_follow_edit(voxels),
            _ => self.state.display.dirty = true,
        }
        // The filter may hold other voxels of the edited label.
        if !self.state.selecting.selection.is_empty() {
            self.reselect();
        }
    }

    /// Saves the shown frame's edits (Ctrl+S).
    pub fn save(&mut self) -> Result<()> {
        let (Some(doc), Some(frame)) = (&mut self.state.editor.doc, &self.state.frames.frame)
        else {
            return Ok(());
        };
        if let Err(e) = doc.save(&frame.label) {
            let kept = doc.autosave_location().map_or_else(
                || "not autosaved either".to_string(),
                |p| format!("autosaved to {}", p.display()),
            );
            return Err(Error::Invalid(format!(
                "not saved: {e}. {} and its journal are unchanged; the edits stay in this window \
                 ({kept})",
                doc.path.display()
            )));
        }
        self.state.editor.message = Some(format!("saved {}", doc.path.display()));
        // The first save keeps the original: B, when B is the originals.
        self.reload_b();
        // The tracks follow the saved labels: ask again.
        self.state.editor.retrack();
        Ok(())
    }

    /// Asks the loader to track the shown scene's general objects, once per scene (and again
    /// after a save), for sources that know the keyframes' ego poses.
    pub(crate) fn ask_for_objects(&mut self) {
        let (Some(source), Some(frame)) = (&self.state.frames.source, &self.state.frames.frame)
        else {
            return;
        };
        let scene = &frame.frame.scene;
        if source.annotations.is_none() || self.state.editor.objects_asked.as_ref() == Some(scene) {
            return;
        }
        self.state.editor.objects_asked = Some(scene.clone());
        self.state
            .frames
            .send(Request::Objects(source.clone(), scene.clone()));
    }

    /// The instances marked reviewed (see [`Editor::reviewed`]).
    pub fn reviewed(&self) -> &std::collections::BTreeSet<u16> {
        self.state.editor.reviewed()
    }

    /// Called when a new frame is shown: reads the reviewed marks of earlier sessions and offers
    /// recovery of an autosave. The document itself opens on the first edit.
    pub(crate) fn editor_frame_changed(&mut self) {
        self.state.editor.doc = None;
        self.state.editor.preview = None;
        self.state.editor.scene_plan = None;
        self.state.editor.go_selected = None;
        if let Some(f) = &self.state.frames.frame {
            let tax = f.label.taxonomy();
            let kind = (tax.name, f.label.grid.dims);
            if self.state.editor.made_for != Some(kind) {
                self.state.editor.made_for = Some(kind);
                self.state.tools.region = central_region(kind.1);
                self.state.tools.class = tax.general_object;
            }
        }
        let path = self
            .state
            .frames
            .frame
            .as_ref()
            .map(|f| f.frame.label.clone());
        self.state.editor.saved_reviewed = match path.as_deref().map(Document::saved_reviewed) {
            Some(Ok(set)) => set,
            Some(Err(e)) => {
                self.state.error = Some(e.to_string());
                Default::default()
            }
            None => Default::default(),
        };
        self.state.editor.offer_recovery = path.as_deref().is_some_and(Document::has_autosave);
    }

    /// Recovers the autosaved session of the shown frame.
    pub fn recover(&mut self) -> Result<()> {
        let path = self
            .state
            .frames
            .frame
            .as_ref()
            .map(|f| f.frame.label.clone())
            .ok_or_else(|| Error::Invalid("no frame".into()))?;
        let (doc, label) = Document::recover(&path)?;
        if let Some(frame) = &mut self.state.frames.frame {
            frame.label = label;
            frame.stats = FrameStats::of(&frame.label);
        }
        self.state.editor.doc = Some(doc);
        self.state.editor.offer_recovery = false;
        self.state.editor.preview = None;
        self.state.display.dirty = true;
        Ok(())
    }

    /// Declines recovery: the autosave is deleted.
    pub fn discard_recovery(&mut self) -> Result<()> {
        self.state.editor.offer_recovery = false;
        match &self.state.frames.frame {
            Some(f) => Document::discard_autosave(&f.frame.label),
            None => Ok(()),
        }
    }

    /// Paints (or erases) around voxel `flat` with the brush options.
    pub fn paint_at(&mut self, flat: usize) -> Result<usize> {
        let Some(frame) = &self.state.frames.frame else {
            return Ok(0);
        };
        let label = &frame.label;
        let t = &self.state.tools;
        let voxels = t.shape.voxels(label, label.grid.unflat(flat));
        let (tool, class) = if t.brush == Brush::Erase {
            ("erase", label.taxonomy().free_id())
        } else {
            ("paint", t.class)
        };
        self.apply_edit(tool, EditCommand::SetClass { voxels, class })
    }

    /// Relabels the 26-connected component of same-class voxels containing `flat`.
    pub fn relabel_component(&mut self, flat: usize, class: u8) -> Result<usize> {
        let Some(frame) = &self.state.frames.frame else {
            return Ok(0);
        };
        let label = &frame.label;
        if label.semantics.as_slice()[flat] == label.taxonomy().free_id() {
            return Err(Error::Invalid("the clicked voxel is free".into()));
        }
        let voxels = connected_component(&label.semantics, flat);
        self.apply_edit("component-relabel", EditCommand::SetClass { voxels, class })
    }

    /// Whether region refinement can run on the shown frame, or why not.
    pub fn region_refinable(&self) -> std::result::Result<(), &'static str> {
        refinable(self.state.frames.frame.as_ref())
    }

    /// Computes the refined region as a preview (not applied).
    pub fn preview_region(&mut self) -> Result<DiffCounts> {
        let (min, max) = self.state.tools.region;
        self.preview_refined(|label, masked, cameras, config| {
            refine_region(label, masked, cameras, config, min, max)
        })
    }

    /// Computes the command `refine` makes of the shown label with its masked cameras, its
    /// cameras and the region tool's parameters, and keeps it as the preview (not applied).
    pub(crate) fn preview_refined(
        &mut self,
        refine: impl FnOnce(
            &OccLabel,
            &[MaskedCamera],
            &[PinholeCamera],
            &RefineConfig,
        ) -> Result<EditCommand>,
    ) -> Result<DiffCounts> {
        self.region_refinable()
            .map_err(|e| Error::Invalid(e.into()))?;
        let frame = self.state.frames.frame.as_ref().expect("checked");
        let masked: Vec<MaskedCamera> = frame
            .cameras
            .iter()
            .filter_map(|c| {
                c.mask.as_ref().map(|m| MaskedCamera {
                    camera: c.camera.clone(),
                    mask: m.clone(),
                })
            })
            .collect();
        let cameras: Vec<_> = frame.cameras.iter().map(|c| c.camera.clone()).collect();
        let command = refine(&frame.label, &masked, &cameras, &self.state.tools.refine)?;
        let mut label = frame.label.clone();
        command.apply(&mut label)?;
        let counts = DiffCounts::between(
            label.semantics.as_slice(),
            frame.label.semantics.as_slice(),
            label.taxonomy().free_id(),
        );
        self.state.editor.preview = Some(RegionPreview {
            command,
            label,
            counts,
        });
        self.state.display.dirty = true;
        Ok(counts)
    }

    /// Applies the previewed region.
    pub fn apply_preview(&mut self) -> Result<usize> {
        match self.state.editor.preview.take() {
            Some(p) => self.apply_edit("refine-region", p.command),
            None => Ok(0),
        }
    }

    /// Drops the preview.
    pub fn discard_preview(&mut self) {
        self.state.editor.preview = None;
        self.state.display.dirty = true;
    }

    /// Carries out what the edit panel asked for, and reports the outcome in the panel.
    pub(crate) fn perform_edit(&mut self, action: EditAction) {
        let changed = |n: usize| Some(format!("{n} voxels changed"));
        let planned = |n: usize| {
            Some(format!(
                "scene edit previewed: {n} voxels in the keyframes listed, not applied yet"
            ))
        };
        let scene = self.state.tools.scope == Scope::Scene;
        let edited = move |n: usize| if scene { planned(n) } else { changed(n) };
        let result: Result<Option<String>> = match action {
            EditAction::Undo => {
                self.undo();
                Ok(None)
            }
            EditAction::Redo => {
                self.redo();
                Ok(None)
            }
            EditAction::Save => {
                if let Err(e) = self.save() {
                    self.state.error = Some(e.to_string());
                }
                return;
            }
            EditAction::Edit { tool, command } => self.apply_edit(tool, command).map(edited),
            EditAction::Select(id) => {
                self.select_instance(id);
                return;
            }
            EditAction::SplitOff(id) => match &self.state.frames.frame {
                Some(frame) => {
                    let (min, max) = self.state.tools.region;
                    let command = split_by_box(&frame.label, id, &VoxelBox { min, max });
                    self.apply_edit("go-split", command).map(edited)
                }
                None => Ok(None),
            },
            EditAction::RelabelComponent { flat, class } => {
                self.relabel_component(flat, class).map(edited)
            }
            EditAction::PreviewRegion => self.preview_region().map(|c| changed(c.total())),
            EditAction::ApplyPreview => self.apply_preview().map(edited),
            EditAction::DiscardPreview => {
                self.discard_preview();
                Ok(None)
            }
            EditAction::Scene(step) => self.step_scene(step).map(|done| {
                Some(match done {
                    Some((name, n)) => format!("{} {name}: {n} voxels", step.done()),
                    None => "nothing to do".into(),
                })
            }),
            EditAction::DiscardScenePlan => {
                self.state.editor.scene_plan = None;
                Ok(None)
            }
        };
        match result {
            Ok(Some(m)) => self.state.editor.message = Some(m),
            Ok(None) => {}
            Err(e) => self.state.editor.message = Some(format!("error: {e}")),
        }
    }

    /// Selects general object `id`: the orbit frames it, the viewport and cameras highlight it.
    fn select_instance(&mut self, id: u16) {
        self.state.editor.go_selected = Some(id);
        let centroid = self.state.frames.frame.as_ref().and_then(|f| {
            f.stats
                .instances()
                .into_iter()
                .find(|i| i.id == id)
                .map(|i| i.centroid)
        });
        if let Some(target) = centroid {
            self.state.display.orbit = Orbit {
                target,
                distance: 15.0,
                ..self.state.display.orbit
            };
        }
        self.highlight_instance(Some(id));
    }

    /// Acts on the answer to a dialog of `edit/dialogs.rs`.
    pub(crate) fn answer(&mut self, ctx: &egui::Context, answer: Answer) {
        match answer {
            Answer::Save | Answer::Discard | Answer::Cancel => {
                let Some(pending) = self.state.editor.pending.take() else {
                    return;
                };
                let proceed = match answer {
                    Answer::Save => match self.save() {
                        Ok(()) => true,
                        Err(e) => {
                            self.state.error = Some(e.to_string());
                            false
                        }
                    },
                    Answer::Discard => {
                        // Discarded on purpose: no recovery offer next time.
                        if let Some(doc) = self.state.editor.doc.take()
                            && let Err(e) = Document::discard_autosave(&doc.path)
                        {
                            self.state.error = Some(e.to_string());
                        }
                        true
                    }
                    _ => false,
                };
                if proceed {
                    match pending {
                        Pending::Frame(i) => self.go_to(i),
                        Pending::Quit => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
                    }
                }
            }
            Answer::Recover | Answer::DiscardRecovery => {
                let done = if answer == Answer::Recover {
                    self.recover()
                } else {
                    self.discard_recovery()
                };
                if let Err(e) = done {
                    self.state.error = Some(e.to_string());
                }
            }
        }
    }
}
