//! The `--gpu` flag of the subcommands that cast camera rays: camera visibility on a GPU compute
//! pass (bit-identical to the CPU's, which stays the default).

use occ3d_core::error::Result;
use occ3d_core::visibility::{CameraCaster, CpuCameraCaster};
use occ3d_render::GpuCameraCaster;

/// The GPU pass when `gpu` is set (saying on stderr which adapter runs it), else the CPU's.
pub fn camera_caster(gpu: bool) -> Result<Box<dyn CameraCaster>> {
    if !gpu {
        return Ok(Box::new(CpuCameraCaster));
    }
    let caster = GpuCameraCaster::new()?;
    let info = caster.adapter();
    eprintln!(
        "camera visibility on the GPU: {} ({:?})",
        info.name, info.backend
    );
    Ok(Box::new(caster))
}
