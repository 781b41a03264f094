//! The loader's replies taken into the state: a source opened (with its review statuses), a
//! frame loaded, consistency figures, tracked objects, the LiDAR's answer, or a failure.

use super::Inspector;
use crate::messages::Reply;
use occ3d_core::inspect::review::ReviewSession;

impl Inspector {
    /// Takes the replies that arrived.
    pub(crate) fn receive(&mut self) {
        let replies = self.state.frames.poll();
        self.handle(replies);
    }

    /// Takes a frame asked for in this pass that arrives within a few milliseconds (see
    /// `Frames::poll_just_requested`), so that the viewport draws it in this very pass.
    pub(crate) fn receive_requested_frame(&mut self) {
        let replies = self.state.frames.poll_just_requested();
        if !replies.is_empty() {
            self.handle(replies);
            self.refresh_scene();
        }
    }

    fn handle(&mut self, replies: Vec<Reply>) {
        for reply in replies {
            let s = &mut self.state;
            let shown = s.frames.shown();
            match reply {
                Reply::Opened(source) => {
                    s.error = None;
                    s.review = ReviewSession::open(&source).unwrap_or_else(|e| {
                        s.error = Some(e.to_string());
                        None
                    });
                    self.lock_root(&source);
                    self.state.frames.source = Some(source);
                    self.panels.queue.clear();
                }
                Reply::Frame(frame) => self.show_frame(*frame),
                Reply::Consistency(index, per_camera) => {
                    if let Some(frame) = s.frames.frame.as_ref().filter(|f| f.index == index) {
                        self.panels.cameras.set_consistency(frame, &per_camera);
                    }
                }
                Reply::ConsistencyFailed(index, message) => {
                    if shown == Some(index) {
                        self.panels.cameras.consistency_failed(&message);
                    }
                }
                Reply::Objects(scene, objects) => s.editor.objects_tracked(&scene, objects),
                Reply::Lidar(index, answer) => {
                    if shown == Some(index) {
                        s.probe.lidar_answered(answer);
                    }
                }
                Reply::ObjectsFailed(scene, message) => {
                    s.editor.objects_tracked(&scene, None);
                    s.editor.message = Some(format!("tracking {scene}'s objects: {message}"));
                }
                Reply::Failed(message) => {
                    s.error = Some(message);
                    s.frames.wanted = None;
                }
            }
        }
    }
}
