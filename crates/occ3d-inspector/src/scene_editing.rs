//! The inspector's scene edits: with the scope set to the whole scene, an edit made in the shown
//! keyframe is planned by the library for every keyframe of its scene and shown as a preview
//! (voxels changed per keyframe); applying, undoing and redoing it go through the library's
//! scene history, which saves each keyframe's file with its journal. The shown frame and the
//! prefetched ones are then read again from disk, and the scene's objects tracked again.

use std::path::PathBuf;

use super::Inspector;
use super::loader::Request;
use occ3d_core::edit::EditCommand;
use occ3d_core::edit::scene_history::SceneEdit;
use occ3d_core::error::{Error, Result};
use occ3d_core::inspect::scene_edit::EditedKeyframe;

/// Which keyframes an edit is made in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Scope {
    /// The shown keyframe only.
    #[default]
    Keyframe,
    /// Every keyframe of the shown one's scene (planned, previewed, then applied).
    Scene,
}

/// Which way the scene history moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneStep {
    /// Apply the previewed scene edit.
    Apply,
    /// Undo the last scene edit in every keyframe it changed.
    Undo,
    /// Redo the last undone scene edit.
    Redo,
}

impl SceneStep {
    /// The past tense, for the panel's message.
    pub fn done(self) -> &'static str {
        match self {
            SceneStep::Apply => "applied",
            SceneStep::Undo => "undid",
            SceneStep::Redo => "redid",
        }
    }
}

impl Inspector {
    /// How many keyframes the shown frame's scene has, when a scene edit can be planned there
    /// (every keyframe's ego pose is known), or why not.
    pub fn scene_scope(&self) -> std::result::Result<usize, &'static str> {
        let (Some(source), Some(frame)) = (&self.source, &self.frame) else {
            return Err("no frame loaded");
        };
        source
            .scene_keyframe_count(&frame.frame.scene)
            .ok_or("scene edits need every keyframe's ego pose (a root with annotations.json)")
    }

    /// A scene edit saves every keyframe it changes, so the shown keyframe's unsaved edits would
    /// be saved with it: it is refused until they are saved or undone.
    fn refuse_when_dirty(&self) -> Result<()> {
        if self.is_dirty() {
            return Err(Error::Invalid(
                "save or undo this keyframe's edits first: a scene edit saves every keyframe it changes".into(),
            ));
        }
        Ok(())
    }

    /// Plans `command` of `tool` for the whole scene and keeps it as the preview; returns the
    /// voxels it would change over all keyframes.
    pub(super) fn plan_scene_edit(&mut self, tool: &str, command: &EditCommand) -> Result<usize> {
        self.refuse_when_dirty()?;
        let (Some(source), Some(frame)) = (&self.source, &self.frame) else {
            return Err(Error::Invalid("no frame to edit".into()));
        };
        let objects = self.editor.scene_objects(&frame.frame.scene);
        let started = std::time::Instant::now();
        let edit = EditedKeyframe {
            source,
            frame: frame.index,
            label: &frame.label,
            objects,
        }
        .plan(tool, command)?;
        let n = edit.changes();
        self.log_scene("planned", edit.parts.len(), started);
        self.editor.scene_plan = Some(edit);
        Ok(n)
    }

    /// The scene edit previewed, if any.
    pub fn scene_plan(&self) -> Option<&SceneEdit> {
        self.editor.scene_plan.as_ref()
    }

    /// Applies the previewed scene edit, undoes the last one or redoes the last undone one;
    /// returns the edit and the voxels it changed.
    pub(super) fn step_scene(&mut self, step: SceneStep) -> Result<Option<(String, usize)>> {
        self.refuse_when_dirty()?;
        let started = std::time::Instant::now();
        let history = &mut self.editor.scene_history;
        let done = match step {
            SceneStep::Apply => match self.editor.scene_plan.take() {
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
        if self.log_timings {
            let ms = started.elapsed().as_secs_f64() * 1e3;
            eprintln!("scene edit {what}: {parts} parts, {ms:.0} ms");
        }
    }

    /// Label files changed on disk: prefetched frames are dropped, the scene's objects tracked
    /// again, and the shown frame read again when it is one of them.
    fn scene_files_changed(&mut self, paths: &[PathBuf]) {
        self.loader.send(Request::Forget);
        self.editor.retrack();
        let shown = self
            .frame
            .as_ref()
            .filter(|f| paths.contains(&f.frame.label))
            .map(|f| f.index);
        if let (Some(index), Some(source)) = (shown, &self.source) {
            self.editor.doc = None;
            self.wanted = Some((index, std::time::Instant::now()));
            self.loader.send(Request::Frame(source.clone(), index));
        }
    }
}
