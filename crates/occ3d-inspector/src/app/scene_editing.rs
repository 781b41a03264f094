//! The inspector's scene edits: with the scope set to the whole scene, an edit made in the shown
//! keyframe is planned by the library for every keyframe of its scene and shown as a preview
//! (voxels changed per keyframe); applying, undoing and redoing it go through the library's
//! scene history, which saves each keyframe's file with its journal. The shown frame and the
//! prefetched ones are then read again from disk, and the scene's objects tracked again.

use std::path::PathBuf;

use super::Inspector;
use crate::edit::SceneStep;
use crate::messages::Request;
use occ3d_core::edit::EditCommand;
use occ3d_core::edit::scene_history::SceneEdit;
use occ3d_core::edit::selection::Selection;
use occ3d_core::edit::selection_op::SelectionOp;
use occ3d_core::error::{Error, Result};
use occ3d_core::inspect::scene_edit::EditedKeyframe;

impl Inspector {
    /// A scene edit saves every keyframe it changes, so the shown keyframe's unsaved edits would
    /// be saved with it: it is refused until they are saved or undone.
    fn refuse_when_dirty(&self) -> Result<()> {
        self.refuse_read_only()?;
        self.refuse_while_rereading()?;
        if self.is_dirty() {
            return Err(Error::Invalid(
                "save or undo this keyframe's edits first: a scene edit saves every keyframe it changes".into(),
            ));
        }
        Ok(())
    }

    /// Plans `command` of `tool` for the whole scene and keeps it as the preview; returns the
    /// voxels it would change over all keyframes.
    pub(crate) fn plan_scene_edit(&mut self, tool: &str, command: &EditCommand) -> Result<usize> {
        self.plan_scene(|edited| edited.plan(tool, command))
    }

    /// Plans `op` on `selection` in every keyframe of the scene, as [`Self::plan_scene_edit`].
    pub(crate) fn plan_scene_selection(
        &mut self,
        op: SelectionOp,
        selection: &Selection,
    ) -> Result<usize> {
        self.plan_scene(|edited| edited.plan_selection(op, selection))
    }

    fn plan_scene(
        &mut self,
        plan: impl FnOnce(&EditedKeyframe) -> Result<SceneEdit>,
    ) -> Result<usize> {
        self.refuse_when_dirty()?;
        let (Some(source), Some(frame)) = (&self.state.frames.source, &self.state.frames.frame)
        else {
            return Err(Error::Invalid("no frame to edit".into()));
        };
        let objects = self.state.editor.scene_objects(&frame.frame.scene);
        let started = std::time::Instant::now();
        let edit = plan(&EditedKeyframe {
            source,
            frame: frame.index,
            label: &frame.label,
            objects,
        })?;
        let n = edit.changes();
        self.log_scene("planned", edit.parts.len(), started);
        self.state.editor.scene_plan = Some(edit);
        Ok(n)
    }

    /// The scene edit previewed, if any.
    pub fn scene_plan(&self) -> Option<&SceneEdit> {
        self.state.editor.scene_plan.as_ref()
    }

    /// Applies the previewed scene edit, undoes the last one or redoes the last undone one;
    /// returns the edit and the voxels it changed.
    pub(crate) fn step_scene(&mut self, step: SceneStep) -> Result<Option<(String, usize)>> {
        self.refuse_when_dirty()?;
        let started = std::time::Instant::now();
        let history = &mut self.state.editor.scene_history;
        let done = match step {
            SceneStep::Apply => match self.state.editor.scene_plan.take() {
                Some(plan) => Some(history.apply(plan)?),
                None => None,
            },
            SceneStep::Undo => history.undo()?,
            SceneStep::Redo => history.redo()?,
        };
        let Some(edit) = done else { return Ok(None) };
        let outcome = (edit.name.clone(), edit.changes());
        let paths: Vec<PathBuf> = edit.parts.iter().map(|p| p.path.clone()).collect();
        self.log_scene(step.done(), paths.len(), started);
        self.scene_files_changed(&paths);
        Ok(Some(outcome))
    }

    /// With `OCC3D_STUDIO_TIMINGS`, how long planning or a step of the scene history took.
    fn log_scene(&self, what: &str, parts: usize, started: std::time::Instant) {
        if self.state.frames.timing.log {
            let ms = started.elapsed().as_secs_f64() * 1e3;
            eprintln!("scene edit {what}: {parts} parts, {ms:.0} ms");
        }
    }

    /// Label files changed on disk: prefetched frames are dropped, the scene's objects tracked
    /// again, and the shown frame read again when it is one of them.
    fn scene_files_changed(&mut self, paths: &[PathBuf]) {
        self.state.frames.send(Request::Forget);
        self.state.editor.retrack();
        let shown = self
            .state
            .frames
            .frame
            .as_ref()
            .filter(|f| paths.contains(&f.frame.label))
            .map(|f| f.index);
        if let (Some(index), Some(source)) = (shown, &self.state.frames.source) {
            self.state.editor.doc = None;
            self.state.frames.rereading = true;
            self.state.frames.wanted = Some((index, std::time::Instant::now()));
            self.state
                .frames
                .send(Request::Frame(source.clone(), index));
        }
    }
}
