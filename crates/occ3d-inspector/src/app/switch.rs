//! Switching frames: a frame arriving from the loader becomes the shown one (the display, the
//! cameras, the probe and the editing state follow it), its consistency figures are asked for
//! once its first draw is out, and once that draw is presented the switch's time is recorded
//! and the frames likeliest next are prefetched.

use std::sync::Arc;

use super::Inspector;
use crate::messages::Request;
use occ3d_core::inspect::LoadedFrame;

impl Inspector {
    /// Records the switch whose first draw was presented and asks the loader to prefetch, now
    /// that the switch is done, the frame the next-unreviewed key would show and the presented
    /// frame's neighbours.
    pub(crate) fn finish_switch(&mut self) {
        let draw_ms = self.viewport.last_draw_ms();
        let Some(index) = self.state.frames.finish_switch(draw_ms) else {
            return;
        };
        let Some(source) = self.state.frames.source.clone() else {
            return;
        };
        let neighbours = [index + 1, index.wrapping_sub(1)];
        let mut wanted: Vec<usize> = Vec::new();
        // Not the shown frame itself (the next unreviewed frame can be it): its copy would go
        // stale with the first save.
        for i in self.unreviewed_after(index).into_iter().chain(neighbours) {
            if i != index && !wanted.contains(&i) {
                wanted.push(i);
            }
        }
        self.state.frames.send(Request::Prefetch(source, wanted));
    }

    /// Once no switch waits for its first draw (or none can be drawn: no GPU), the consistency
    /// figures and the scene's objects may take the cores.
    pub(crate) fn ask_when_idle(&mut self) {
        if self.state.frames.switching() && self.viewport.gpu_ready() {
            return;
        }
        if let Some(request) = self.state.frames.consistency_due.take() {
            self.state.frames.send(request);
        }
        self.ask_for_objects();
    }

    /// Shows `frame`, when it is the one wanted.
    pub(crate) fn show_frame(&mut self, frame: LoadedFrame) {
        if !self.state.frames.accept(frame.index) {
            return;
        }
        let s = &mut self.state;
        s.frames.rereading = false;
        s.display
            .frame_changed(s.frames.frame.as_ref(), &frame, &s.settings);
        self.panels.cameras.reset(frame.cameras.len());
        s.frames.consistency_due = None;
        if let Some(source) = &s.frames.source
            && frame.cameras.iter().any(|c| c.mask.is_some())
        {
            let label = Arc::new(frame.label.clone());
            let request =
                Request::Consistency(source.clone(), frame.index, frame.frame.clone(), label);
            s.frames.consistency_due = Some(request);
        }
        s.probe.clear();
        s.frames.frame = Some(frame);
        self.editor_frame_changed();
        self.selection_frame_changed();
    }

    /// Asks the LiDAR worker what the shown keyframe's rays make of voxel `flat`, when the
    /// source is a generated root (whose scene the rays are rebuilt from); whether it asked.
    pub(crate) fn ask_lidar(&mut self, flat: usize) -> bool {
        let frames = &self.state.frames;
        let (Some(source), Some(frame)) = (&frames.source, &frames.frame) else {
            return false;
        };
        if source.generation.is_none() || source.keyframe(&frame.frame).is_none() {
            return false;
        }
        let request = Request::Lidar(source.clone(), frame.index, flat);
        self.state.frames.send(request);
        true
    }
}
