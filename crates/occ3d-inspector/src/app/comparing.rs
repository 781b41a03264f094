//! Comparing the shown labels (A) with a second label set (B): choosing B puts it in the source
//! (so that every frame loaded after carries its B) and reads the shown frame's B at once; the
//! flicker and the side-by-side view change only what is drawn.

use std::sync::Arc;

use super::Inspector;
use crate::action::CompareAction;
use crate::messages::Request;
use occ3d_core::error::Result;
use occ3d_core::inspect::compare::CompareWith;

impl Inspector {
    /// Carries out a compare action; an error is shown in the window.
    pub(crate) fn compare(&mut self, action: CompareAction) {
        let with = match action {
            CompareAction::Originals => Ok(Some(Some(CompareWith::Originals))),
            CompareAction::Pick => match self.state.settings.file_dialog().pick_folder() {
                Some(p) => self.comparison_at(&p).map(|c| Some(Some(c))),
                None => Ok(None),
            },
            CompareAction::Open(p) => self.comparison_at(&p).map(|c| Some(Some(c))),
            CompareAction::Stop => Ok(Some(None)),
            CompareAction::Flicker => {
                let d = &mut self.state.display;
                d.show_b = !d.show_b;
                d.dirty = true;
                Ok(None)
            }
            CompareAction::SideBySide(on) => {
                self.state.display.side_by_side = on;
                self.state.display.dirty = true;
                Ok(None)
            }
        };
        match with {
            Ok(Some(with)) => self.compare_with(with),
            Ok(None) => {}
            Err(e) => self.state.error = Some(e.to_string()),
        }
    }

    /// B as the root or folder at `path`, matched to the open source's frames.
    fn comparison_at(&self, path: &std::path::Path) -> Result<CompareWith> {
        let source = self.state.frames.source.as_ref().ok_or_else(|| {
            occ3d_core::error::Error::Invalid("open labels first, then compare them".into())
        })?;
        source.comparison(path)
    }

    /// Compares with `with` (none: stops comparing): the source carries it from now on, the
    /// prefetched frames (loaded without it) are dropped, and the shown frame's B is read.
    fn compare_with(&mut self, with: Option<CompareWith>) {
        let Some(source) = &self.state.frames.source else {
            return;
        };
        let mut changed = (**source).clone();
        changed.compare = with;
        let source = Arc::new(changed);
        self.state.frames.source = Some(source.clone());
        self.state.frames.send(Request::Forget);
        if source.compare.is_none() {
            self.state.display.show_b = false;
        }
        self.reload_b();
    }

    /// Reads the shown frame's B again (after choosing B, or after a save wrote an original).
    pub(crate) fn reload_b(&mut self) {
        let (Some(source), Some(frame)) = (&self.state.frames.source, &mut self.state.frames.frame)
        else {
            return;
        };
        frame.compare = source.compare_of(&frame.frame, &frame.label);
        self.state.display.dirty = true;
    }
}
