//! One frame of an OpenOcc v2 evaluation: ground truth and prediction read with their flow (a
//! prediction in another format converted first), every voxel scored (the format has no
//! masks), and RayIoU's true positives scored for flow.

use super::{FrameContext, Job, RayFrame, Totals, add_geometric, cast_rays, prediction_as};
use crate::error::Result;
use crate::formats::{self, Format};

/// Adds frame `job` to `totals`.
pub(super) fn score_frame(
    job: &Job<'_>,
    ctx: &FrameContext<'_>,
    totals: &mut Totals,
) -> Result<Option<RayFrame>> {
    let gt = formats::read(&job.gt.path, Some(Format::OpenOccV2))?;
    let format = ctx.options.pred_format.unwrap_or(Format::OpenOccV2);
    let pred = prediction_as(&job.pred, format, Format::OpenOccV2)?;
    let semantics = (gt.semantics.as_slice(), pred.semantics.as_slice());
    totals.confusion.add(semantics.0, semantics.1, None);
    add_geometric(ctx, totals, &gt.grid, semantics, None);
    // A file without flow holds zeros, as the challenge's loader falls back to.
    let zeros = match gt.flow.is_none() || pred.flow.is_none() {
        true => vec![[0.0f32; 2]; gt.grid.len()],
        false => Vec::new(),
    };
    let gt_flow = gt.flow.as_deref().unwrap_or(&zeros);
    let pred_flow = pred.flow.as_deref().unwrap_or(&zeros);
    Ok(cast_rays(
        ctx,
        &job.gt.token,
        semantics,
        &mut totals.rays,
        Some((gt_flow, pred_flow, &mut totals.flow)),
    ))
}
