//! The review state of an opened root as the inspector works with it: each frame's status in
//! `review.json` (see [`crate::review::state`]), set one frame at a time and saved at once,
//! atomically; the next unreviewed frame after the one shown, in the frames' order; and the
//! progress of the root and of the frame's scene.

use std::path::PathBuf;

use super::source::{Source, SourceKind};
use crate::error::Result;
use crate::release::GtFrame;
use crate::review::state::{Progress, Review, ReviewFile, Status};

/// The reviews of a root's frames.
pub struct ReviewSession {
    root: PathBuf,
    frames: Vec<GtFrame>,
    file: ReviewFile,
}

impl ReviewSession {
    /// The reviews of `source`'s root; `None` for a lone label file (it has no root to keep
    /// `review.json` in). Fails, naming the file, on a review file of another root.
    pub fn open(source: &Source) -> Result<Option<ReviewSession>> {
        if source.kind == SourceKind::LabelFile {
            return Ok(None);
        }
        let frames = source.gt_frames();
        let file = ReviewFile::open(&source.root, &frames)?;
        Ok(Some(ReviewSession {
            root: source.root.clone(),
            frames,
            file,
        }))
    }

    /// The review of frame `index`.
    pub fn review(&self, index: usize) -> Review {
        self.frames
            .get(index)
            .map(|f| self.file.get(&f.scene, &f.token))
            .unwrap_or_default()
    }

    /// The review of the frame `token` of `scene`.
    pub fn review_of(&self, scene: &str, token: &str) -> Review {
        self.file.get(scene, token)
    }

    /// Sets frame `index`'s status (its note kept) and saves `review.json`.
    pub fn set_status(&mut self, index: usize, status: Status) -> Result<()> {
        let Some(f) = self.frames.get(index) else {
            return Ok(());
        };
        let review = Review {
            status,
            ..self.file.get(&f.scene, &f.token)
        };
        let (scene, token) = (f.scene.clone(), f.token.clone());
        let before = self.file.clone();
        self.file.set(&scene, &token, review);
        self.file
            .save(&self.root)
            .inspect_err(|_| self.file = before)
    }

    /// The first unreviewed frame after `index`, wrapping around; `None` when every frame is
    /// reviewed.
    pub fn next_unreviewed(&self, index: usize) -> Option<usize> {
        let order: Vec<usize> = (0..self.frames.len()).collect();
        self.next_unreviewed_in(&order, index)
    }

    /// The first unreviewed frame after `index` in `order` (frame indices, as a sorted queue
    /// shows them), wrapping around; from the start of `order` when `index` is not in it.
    pub fn next_unreviewed_in(&self, order: &[usize], index: usize) -> Option<usize> {
        let n = order.len();
        let start = order
            .iter()
            .position(|&i| i == index)
            .unwrap_or(n.checked_sub(1)?);
        (1..=n)
            .map(|d| order[(start + d) % n])
            .find(|&i| !self.review(i).status.is_reviewed())
    }

    /// Reviewed of total for the root, and for frame `index`'s scene.
    pub fn progress(&self, index: usize) -> (Progress, Progress) {
        let (all, per_scene) = self.file.progress(&self.frames);
        let scene = self
            .frames
            .get(index)
            .and_then(|f| per_scene.get(&f.scene).copied())
            .unwrap_or_default();
        (all, scene)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inspect::source::FrameRef;

    fn source(root: &std::path::Path) -> Source {
        let mut s = Source::open(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../sample-scenes/occ3d-nuscenes-sample/labels.npz")
                .as_path(),
        )
        .unwrap();
        s.kind = SourceKind::Release;
        s.root = root.to_path_buf();
        s.frames = (0..4)
            .map(|i| FrameRef {
                scene: format!("scene-{}", i / 2),
                token: format!("t{i}"),
                label: root.join(format!("{i}.npz")),
            })
            .collect();
        s
    }

    #[test]
    fn statuses_save_at_once_skip_to_the_next_unreviewed_and_count_progress() {
        let dir = tempfile::tempdir().unwrap();
        let src = source(dir.path());
        let mut r = ReviewSession::open(&src).unwrap().unwrap();
        assert_eq!(r.next_unreviewed(0), Some(1));
        r.set_status(1, Status::NeedsFix).unwrap();
        r.set_status(2, Status::Ok).unwrap();
        assert_eq!(r.next_unreviewed(0), Some(3));
        assert_eq!(r.next_unreviewed(3), Some(0), "wraps around");
        // In a queue's order: after 3 come 1 and 2 (reviewed), then 0.
        assert_eq!(r.next_unreviewed_in(&[3, 1, 2, 0], 3), Some(0));
        assert_eq!(
            r.next_unreviewed_in(&[3, 1, 2, 0], 0),
            Some(3),
            "wraps around"
        );
        assert_eq!(r.next_unreviewed_in(&[2, 0], 1), Some(0), "from the start");
        assert_eq!(r.next_unreviewed_in(&[], 1), None);
        let (all, scene) = r.progress(1);
        assert_eq!(
            (all.reviewed, all.total, scene.reviewed, scene.total),
            (2, 4, 1, 2)
        );
        // Saved: a new session reads it back.
        let again = ReviewSession::open(&src).unwrap().unwrap();
        assert_eq!(again.review(1).status, Status::NeedsFix);
        assert_eq!(again.review(2).status, Status::Ok);
        r.set_status(0, Status::Ok).unwrap();
        r.set_status(3, Status::Fixed).unwrap();
        assert_eq!(r.next_unreviewed(0), None);
        // A lone label file has no review file.
        let mut lone = src.clone();
        lone.kind = SourceKind::LabelFile;
        assert!(ReviewSession::open(&lone).unwrap().is_none());
    }
}
