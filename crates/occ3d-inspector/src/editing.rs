//! The inspector's editing state and actions: the document of the shown frame, undo/redo, safe
//! saving with confirmation before unsaved edits are dropped, autosave recovery, and the tools
//! (paint, GO instances, connected components, region refinement). Every change is an
//! `edit::EditCommand` applied through the library's edit model; the edit panel's
//! [`EditAction`]s and the dialogs' answers are carried out here.

use super::edit_dialogs::Answer;
use super::edit_panel::{EditAction, EditView};
use super::loader::Request;
use super::scene_edit_panel::SceneView;
use super::scene_editing::Scope;
use super::{Inspector, Orbit};
use occ3d_core::edit::brush::BrushShape;
use occ3d_core::edit::command::split_by_box;
use occ3d_core::edit::component::connected_component;
use occ3d_core::edit::diff::DiffCounts;
use occ3d_core::edit::region::refine_region;
use occ3d_core::edit::scene_history::{SceneEdit, SceneHistory};
use occ3d_core::edit::voxel_box::VoxelBox;
use occ3d_core::edit::{Document, EditCommand};
use occ3d_core::error::{Error, Result};
use occ3d_core::inspect::LoadedFrame;
use occ3d_core::inspect::stats::FrameStats;
use occ3d_core::inspect::tracks::SceneObjects;
use occ3d_core::label::OccLabel;
use occ3d_core::pipeline::config::RefineConfig;
use occ3d_core::pipeline::refine::MaskedCamera;
use std::sync::Arc;

/// The paint tool's mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Brush {
    /// Clicks inspect.
    #[default]
    Off,
    /// Clicks set the brush class.
    Paint,
    /// Clicks free voxels.
    Erase,
}

/// Which way an edit step moved the label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    /// An apply or a redo.
    Forwards,
    /// An undo.
    Backwards,
}

/// What waits for the user's answer about unsaved edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pending {
    /// Switch to this frame.
    Frame(usize),
    /// Close the window.
    Quit,
}

/// A refined region shown as a diff before it is applied.
pub struct RegionPreview {
    /// The command to apply.
    pub command: EditCommand,
    /// The label as it would be.
    pub label: OccLabel,
    /// Added, removed and relabelled voxels.
    pub counts: DiffCounts,
}

/// The options of the editing tools, set in the edit panel and used by the viewport's clicks
/// and the region tool.
#[derive(Default)]
pub struct Tools {
    /// Paint mode.
    pub brush: Brush,
    /// Which voxels a stroke covers: radius, pierce, protected classes, camera-visible only.
    pub shape: BrushShape,
    /// Class painted.
    pub class: u8,
    /// Region box, voxel indices (inclusive).
    pub region: ([usize; 3], [usize; 3]),
    /// Refinement parameters of the region tool.
    pub refine: RefineConfig,
    /// Whether edits are made in the shown keyframe or planned for its whole scene.
    pub scope: Scope,
}

/// Editing state of the inspector.
#[derive(Default)]
pub struct Editor {
    /// The document of the shown frame, once edited.
    pub doc: Option<Document>,
    /// Selected general object.
    pub go_selected: Option<u16>,
    /// The taxonomy and grid the region and class choices were made for: a frame of another
    /// kind resets them.
    made_for: Option<(&'static str, [usize; 3])>,
    /// The previewed region result.
    pub preview: Option<RegionPreview>,
    /// A question about unsaved edits.
    pub pending: Option<Pending>,
    /// General objects marked reviewed in the saved journal (before the frame is edited).
    saved_reviewed: std::collections::BTreeSet<u16>,
    /// An autosave exists for the shown frame: offer recovery.
    pub offer_recovery: bool,
    /// Result of the last action.
    pub message: Option<String>,
    /// The shown scene's general objects tracked across its keyframes (as saved).
    objects: Option<Arc<SceneObjects>>,
    /// The scene whose objects were asked for (or answered).
    objects_asked: Option<String>,
    /// A scene edit planned and shown as a preview, not applied yet.
    pub scene_plan: Option<SceneEdit>,
    /// The scene edits applied in this session, undone and redone whole.
    pub scene_history: SceneHistory,
}

impl Editor {
    /// Whether the shown frame has unsaved edits.
    pub fn is_dirty(&self) -> bool {
        self.doc.as_ref().is_some_and(|d| d.session.is_dirty())
    }

    /// The instances marked reviewed (journaled with the edits, so they persist): the edit
    /// session's once the frame is edited, the saved journal's before.
    pub fn reviewed(&self) -> &std::collections::BTreeSet<u16> {
        match &self.doc {
            Some(doc) => doc.reviewed(),
            None => &self.saved_reviewed,
        }
    }

    /// Takes the tracked objects of `scene` when they are the ones asked for last.
    pub(super) fn objects_tracked(&mut self, scene: &str, objects: Option<Arc<SceneObjects>>) {
        if self.objects_asked.as_deref() == Some(scene) {
            self.objects = objects;
        }
    }

    /// The tracked objects of `scene`, when they are known.
    pub(super) fn scene_objects(&self, scene: &str) -> Option<&SceneObjects> {
        self.objects.as_deref().filter(|o| o.scene == scene)
    }

    /// The saved labels changed: track the scene's objects again.
    pub(super) fn retrack(&mut self) {
        self.objects_asked = None;
    }

    /// What the edit panel shows of `frame`, whose clicked voxel is `clicked` and whose scene
    /// has `keyframes` (or cannot take scene edits, for the reason given).
    pub(super) fn view<'a>(
        &'a self,
        frame: &'a LoadedFrame,
        clicked: Option<usize>,
        keyframes: std::result::Result<usize, &'static str>,
    ) -> EditView<'a> {
        let objects = self
            .scene_objects(&frame.frame.scene)
            .map(|o| (o, frame.index));
        EditView {
            objects,
            label: &frame.label,
            instances: frame.stats.instances(),
            session: self.doc.as_ref().map(|d| &d.session),
            dirty: self.is_dirty(),
            reviewed: self.reviewed(),
            selected: self.go_selected,
            preview: self.preview.as_ref().map(|p| p.counts),
            refinable: refinable(Some(frame)),
            clicked,
            message: self.message.as_deref(),
            scene: SceneView {
                keyframes,
                plan: self.scene_plan.as_ref(),
                history: &self.scene_history,
                shown: &frame.frame.token,
            },
        }
    }
}

/// Whether region refinement can run on `frame`, or why not.
fn refinable(frame: Option<&LoadedFrame>) -> std::result::Result<(), &'static str> {
    match frame {
        None => Err("no frame loaded"),
        Some(f) if !f.cameras.iter().any(|c| c.mask.is_some()) => Err(
            "only labels are loaded: refinement needs the scene's cameras and 2D masks (open a generate output beside its scene)",
        ),
        Some(_) => Ok(()),
    }
}

/// The region tool's starting box on a grid of `dims`: the central tenth of the columns, every
/// height (voxels 90..=110 x 90..=110 x 0..=15 on the 200x200x16 grid).
fn central_region(dims: [usize; 3]) -> ([usize; 3], [usize; 3]) {
    let lo = |n: usize| n * 9 / 20;
    let hi = |n: usize| (n * 11 / 20).min(n - 1);
    (
        [lo(dims[0]), lo(dims[1]), 0],
        [hi(dims[0]), hi(dims[1]), dims[2] - 1],
    )
}

impl Inspector {
    /// Whether the shown frame has unsaved edits.
    pub fn is_dirty(&self) -> bool {
        self.editor.is_dirty()
    }

    /// The editing state.
    pub fn editor(&self) -> &Editor {
        &self.editor
    }

    /// The editing tools' options.
    pub fn tools_mut(&mut self) -> &mut Tools {
        &mut self.tools
    }

    /// The edit panel's state.
    pub fn edit_panel_mut(&mut self) -> &mut super::EditPanel {
        &mut self.edit_panel
    }

    /// The shown frame and its document (opened on the first edit). The frame owns the one copy
    /// of the label; the document's session edits it in place.
    fn frame_and_document(&mut self) -> Result<(&mut LoadedFrame, &mut Document)> {
        let frame = self
            .frame
            .as_mut()
            .ok_or_else(|| Error::Invalid("no frame to edit".into()))?;
        if self.editor.doc.is_none() {
            self.editor.doc = Some(Document::for_file(&frame.frame.label)?);
        }
        Ok((frame, self.editor.doc.as_mut().expect("just made")))
    }

    /// Applies `command` from `tool`; returns the voxels changed. With the scope set to the
    /// scene, the edit is planned for every keyframe of the scene and previewed instead (the
    /// count is then the preview's).
    pub fn apply_edit(&mut self, tool: &str, command: EditCommand) -> Result<usize> {
        if self.tools.scope == Scope::Scene {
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
        let (Some(frame), Some(doc)) = (self.frame.as_mut(), self.editor.doc.as_mut()) else {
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
        let Some(doc) = self.editor.doc.as_mut() else {
            return;
        };
        if let Err(e) = doc.autosave() {
            self.error = Some(e.to_string());
        }
        // The statistics and the display follow the edit's delta: the cost is the edit's, not
        // the grid's.
        let applied = match step {
            Step::Forwards => doc.session.history().last(),
            Step::Backwards => doc.session.redoable().last(),
        };
        let mut changed = None;
        if let (Some(a), Some(frame)) = (applied, &mut self.frame) {
            frame.stats.follow(&a.delta, step == Step::Forwards);
            changed = Some(a.delta.changes.iter().map(|c| c.voxel).collect());
        }
        let had_preview = self.editor.preview.take().is_some();
        match changed {
            Some(voxels) if !had_preview => self.scene_follow_edit(voxels),
            _ => self.scene_dirty = true,
        }
    }

    /// Saves the shown frame's edits (Ctrl+S).
    pub fn save(&mut self) -> Result<()> {
        let (Some(doc), Some(frame)) = (&mut self.editor.doc, &self.frame) else {
            return Ok(());
        };
        doc.save(&frame.label)?;
        self.editor.message = Some(format!("saved {}", doc.path.display()));
        // The tracks follow the saved labels: ask again.
        self.editor.retrack();
        Ok(())
    }

    /// Asks the loader to track the shown scene's general objects, once per scene (and again
    /// after a save), for sources that know the keyframes' ego poses.
    pub(super) fn ask_for_objects(&mut self) {
        let (Some(source), Some(frame)) = (&self.source, &self.frame) else {
            return;
        };
        let scene = &frame.frame.scene;
        if source.annotations.is_none() || self.editor.objects_asked.as_ref() == Some(scene) {
            return;
        }
        self.editor.objects_asked = Some(scene.clone());
        self.loader
            .send(Request::Objects(source.clone(), scene.clone()));
    }

    /// The instances marked reviewed (see [`Editor::reviewed`]).
    pub fn reviewed(&self) -> &std::collections::BTreeSet<u16> {
        self.editor.reviewed()
    }

    /// Called when a new frame is shown: reads the reviewed marks of earlier sessions and offers
    /// recovery of an autosave. The document itself opens on the first edit.
    pub(super) fn editor_frame_changed(&mut self) {
        self.editor.doc = None;
        self.editor.preview = None;
        self.editor.scene_plan = None;
        self.editor.go_selected = None;
        if let Some(f) = &self.frame {
            let tax = f.label.taxonomy();
            let kind = (tax.name, f.label.grid.dims);
            if self.editor.made_for != Some(kind) {
                self.editor.made_for = Some(kind);
                self.tools.region = central_region(kind.1);
                self.tools.class = tax.general_object;
            }
        }
        let path = self.frame.as_ref().map(|f| f.frame.label.clone());
        self.editor.saved_reviewed = match path.as_deref().map(Document::saved_reviewed) {
            Some(Ok(set)) => set,
            Some(Err(e)) => {
                self.error = Some(e.to_string());
                Default::default()
            }
            None => Default::default(),
        };
        self.editor.offer_recovery = path.as_deref().is_some_and(Document::has_autosave);
    }

    /// Recovers the autosaved session of the shown frame.
    pub fn recover(&mut self) -> Result<()> {
        let path = self
            .frame
            .as_ref()
            .map(|f| f.frame.label.clone())
            .ok_or_else(|| Error::Invalid("no frame".into()))?;
        let (doc, label) = Document::recover(&path)?;
        if let Some(frame) = &mut self.frame {
            frame.label = label;
            frame.stats = FrameStats::of(&frame.label);
        }
        self.editor.doc = Some(doc);
        self.editor.offer_recovery = false;
        self.editor.preview = None;
        self.scene_dirty = true;
        Ok(())
    }

    /// Declines recovery: the autosave is deleted.
    pub fn discard_recovery(&mut self) -> Result<()> {
        self.editor.offer_recovery = false;
        match &self.frame {
            Some(f) => Document::discard_autosave(&f.frame.label),
            None => Ok(()),
        }
    }

    /// Paints (or erases) around voxel `flat` with the brush options.
    pub fn paint_at(&mut self, flat: usize) -> Result<usize> {
        let Some(frame) = &self.frame else {
            return Ok(0);
        };
        let label = &frame.label;
        let t = &self.tools;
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
        let Some(frame) = &self.frame else {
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
        refinable(self.frame.as_ref())
    }

    /// Computes the refined region as a preview (not applied).
    pub fn preview_region(&mut self) -> Result<DiffCounts> {
        self.region_refinable()
            .map_err(|e| Error::Invalid(e.into()))?;
        let frame = self.frame.as_ref().expect("checked");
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
        let (min, max) = self.tools.region;
        let command = refine_region(
            &frame.label,
            &masked,
            &cameras,
            &self.tools.refine,
            min,
            max,
        )?;
        let mut label = frame.label.clone();
        command.apply(&mut label)?;
        let counts = DiffCounts::between(
            label.semantics.as_slice(),
            frame.label.semantics.as_slice(),
            label.taxonomy().free_id(),
        );
        self.editor.preview = Some(RegionPreview {
            command,
            label,
            counts,
        });
        self.scene_dirty = true;
        Ok(counts)
    }

    /// Applies the previewed region.
    pub fn apply_preview(&mut self) -> Result<usize> {
        match self.editor.preview.take() {
            Some(p) => self.apply_edit("refine-region", p.command),
            None => Ok(0),
        }
    }

    /// Drops the preview.
    pub fn discard_preview(&mut self) {
        self.editor.preview = None;
        self.scene_dirty = true;
    }

    /// Carries out what the edit panel asked for, and reports the outcome in the panel.
    pub(super) fn perform_edit(&mut self, action: EditAction) {
        let changed = |n: usize| Some(format!("{n} voxels changed"));
        let planned = |n: usize| {
            Some(format!(
                "scene edit previewed: {n} voxels in the keyframes listed, not applied yet"
            ))
        };
        let scene = self.tools.scope == Scope::Scene;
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
                    self.error = Some(e.to_string());
                }
                return;
            }
            EditAction::Edit { tool, command } => self.apply_edit(tool, command).map(edited),
            EditAction::Select(id) => {
                self.select_instance(id);
                return;
            }
            EditAction::SplitOff(id) => match &self.frame {
                Some(frame) => {
                    let (min, max) = self.tools.region;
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
                self.editor.scene_plan = None;
                Ok(None)
            }
        };
        match result {
            Ok(Some(m)) => self.editor.message = Some(m),
            Ok(None) => {}
            Err(e) => self.editor.message = Some(format!("error: {e}")),
        }
    }

    /// Selects general object `id`: the orbit frames it, the viewport and cameras highlight it.
    fn select_instance(&mut self, id: u16) {
        self.editor.go_selected = Some(id);
        let centroid = self.frame.as_ref().and_then(|f| {
            f.stats
                .instances()
                .into_iter()
                .find(|i| i.id == id)
                .map(|i| i.centroid)
        });
        if let Some(target) = centroid {
            self.orbit = Orbit {
                target,
                distance: 15.0,
                ..self.orbit
            };
        }
        self.highlight_instance(Some(id));
    }

    /// Acts on the answer to a dialog of `edit_dialogs`.
    pub(super) fn answer(&mut self, ctx: &egui::Context, answer: Answer) {
        match answer {
            Answer::Save | Answer::Discard | Answer::Cancel => {
                let Some(pending) = self.editor.pending.take() else {
                    return;
                };
                let proceed = match answer {
                    Answer::Save => match self.save() {
                        Ok(()) => true,
                        Err(e) => {
                            self.error = Some(e.to_string());
                            false
                        }
                    },
                    Answer::Discard => {
                        // Discarded on purpose: no recovery offer next time.
                        if let Some(doc) = self.editor.doc.take()
                            && let Err(e) = Document::discard_autosave(&doc.path)
                        {
                            self.error = Some(e.to_string());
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
                    self.error = Some(e.to_string());
                }
            }
        }
    }
}
