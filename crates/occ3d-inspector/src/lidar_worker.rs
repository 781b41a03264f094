//! The worker that explains the clicked voxel by the LiDAR: it rebuilds the shown generated
//! keyframe's rays once (the pipeline's aggregation and samples) and keeps them while clicks stay
//! on that keyframe, and keeps the scene's per-sequence stages for its other keyframes; only the
//! latest click waiting is answered.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender};

use super::messages::{Reply, Request};
use occ3d_core::inspect::Source;
use occ3d_core::inspect::lidar_probe::{KeyframeLidar, SceneStages};

/// Answers `Request::Lidar` from `inbox` until the UI goes away.
pub(super) fn lidar_worker(
    inbox: Receiver<Request>,
    outbox: Sender<Reply>,
    wake: Arc<dyn Fn() + Send + Sync>,
) {
    // The rays of one keyframe: its source (held, so no other source reuses the address) and
    // frame index.
    let mut kept: Option<(Arc<Source>, usize, Option<KeyframeLidar>)> = None;
    // The stages of the scene of the kept source's last keyframe.
    let mut stages = SceneStages::default();
    while let Ok(first) = inbox.recv() {
        let Some(Request::Lidar(source, index, flat)) = inbox.try_iter().last().or(Some(first))
        else {
            continue;
        };
        let same = kept
            .as_ref()
            .is_some_and(|(s, i, _)| Arc::ptr_eq(s, &source) && *i == index);
        let started = std::time::Instant::now();
        if !same {
            if !kept
                .as_ref()
                .is_some_and(|(s, _, _)| Arc::ptr_eq(s, &source))
            {
                stages = SceneStages::default();
            }
            match KeyframeLidar::of_frame_with(&source, index, &mut stages) {
                Ok(rays) => kept = Some((source, index, rays)),
                Err(e) => {
                    kept = None;
                    let _ = outbox.send(Reply::Lidar(index, Err(e.to_string())));
                    wake();
                    continue;
                }
            }
        }
        let rays = kept.as_ref().and_then(|k| k.2.as_ref());
        let reply = match rays.map(|r| r.report(flat)).transpose() {
            Ok(report) => Reply::Lidar(index, Ok(report)),
            Err(e) => Reply::Lidar(index, Err(e.to_string())),
        };
        if std::env::var_os("OCC3D_STUDIO_TIMINGS").is_some() {
            let how = if same { "kept" } else { "rebuilt" };
            let ms = started.elapsed().as_secs_f64() * 1e3;
            eprintln!(
                "lidar: frame {} voxel {flat}: rays {how}, answered in {ms:.0} ms",
                index + 1
            );
        }
        if outbox.send(reply).is_err() {
            return;
        }
        wake();
    }
}
