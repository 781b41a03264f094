//! Drawing one frame: the per-frame parameters written into the renderer's one uniform buffer,
//! the camera image (when there is one) into a texture kept while its size stays, and one pass of
//! the pipeline the frame needs.

use bytemuck::{Pod, Zeroable};
use glam::DVec3;

use super::pipelines::{COLOR, PipelineKind};
use super::{Frame, Gpu, Overlay, Scene, Targets, VoxelRenderer};
use crate::view::{LensRays, RayBasis};
use occ3d_core::error::{Error, Result};

/// The uniform block of `voxels.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct Params {
    origin: [f32; 4],
    ox: [f32; 4],
    oy: [f32; 4],
    dir0: [f32; 4],
    dx: [f32; 4],
    dy: [f32; 4],
    grid_min: [f32; 4],
    inv_voxel: [f32; 4],
    dims: [u32; 4],
    background: [f32; 4],
    ego_min: [f32; 4],
    ego_max: [f32; 4],
    style: [f32; 4],
    to_clip: [[f32; 4]; 4],
    box_min: [f32; 4],
    box_max: [f32; 4],
    lens_k: [f32; 4],
    lens_f: [f32; 4],
    lens_x: [f32; 4],
    lens_r0: [f32; 4],
    lens_r1: [f32; 4],
    lens_r2: [f32; 4],
}

/// Ego body in the ego frame (rear axle at the origin), metres.
const EGO_MIN: DVec3 = DVec3::new(-1.0, -0.95, 0.0);
const EGO_MAX: DVec3 = DVec3::new(3.7, 0.95, 1.6);
/// Width of the voxel outlines, pixels.
const EDGE: f32 = 0.9;

fn v4(v: DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

impl VoxelRenderer {
    /// Renders `frame` into the renderer's colour and id textures (kept between frames of the
    /// same size) without reading them back: the per-frame cost of an interactive viewport.
    pub fn draw(&mut self, gpu: &Gpu, frame: &Frame<'_>) -> Result<wgpu::SubmissionIndex> {
        if self.scene.is_none() {
            return Err(Error::Invalid("render: nothing uploaded".into()));
        }
        let (w, h) = (frame.width, frame.height);
        let max = gpu.device.limits().max_texture_dimension_2d;
        if w == 0 || h == 0 || w > max || h > max {
            return Err(Error::Invalid(format!(
                "render: image size {w}x{h} is outside 1..{max}"
            )));
        }
        let size = wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        };
        if self.targets.as_ref().is_none_or(|t| t.size != size) {
            self.targets = Some(Targets::new(gpu, size));
        }
        let opacity = match frame.overlay {
            Some((rgba, alpha)) => {
                if rgba.len() != (w * h * 4) as usize {
                    return Err(Error::Invalid(format!(
                        "render: overlay image is not {w}x{h} RGBA"
                    )));
                }
                if self.overlay.as_ref().is_none_or(|o| o.size != size) {
                    self.overlay = Some(self.overlay_for(gpu, size));
                }
                let texture = &self.overlay.as_ref().expect("just made").texture;
                gpu.write_texture(texture, [0; 3], rgba, (w * 4, h), size);
                alpha
            }
            None => 1.0,
        };
        let scene = self.scene.as_ref().expect("checked");
        let rays = frame.view.rays(w, h);
        let kind = PipelineKind {
            ids: frame.ids,
            overlay: frame.overlay.is_some(),
            lens: rays.lens.is_some(),
        };
        let params = params(scene, frame, &rays, opacity);
        gpu.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let bind = match frame.overlay {
            Some(_) => &self.overlay.as_ref().expect("made above").bind,
            None => &scene.bind,
        };
        let targets = self.targets.as_ref().expect("made above");
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let [r, g, b, a] = frame.background.map(|c| c as f64 / 255.0);
            let attachment = |view, clear| {
                Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(clear),
                        store: wgpu::StoreOp::Store,
                    },
                })
            };
            let both = [
                attachment(&targets.color_view, wgpu::Color { r, g, b, a }),
                attachment(&targets.id_view, wgpu::Color::TRANSPARENT),
            ];
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("voxels"),
                color_attachments: if frame.ids { &both } else { &both[..1] },
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(self.pipelines.get(kind));
            pass.set_bind_group(0, bind, &[]);
            pass.draw(if frame.overlay.is_some() { 0..3 } else { 0..36 }, 0..1);
        }
        self.last_ids = frame.ids;
        Ok(gpu.queue.submit([encoder.finish()]))
    }

    fn overlay_for(&self, gpu: &Gpu, size: wgpu::Extent3d) -> Overlay {
        let texture = gpu.texture(
            size,
            wgpu::TextureDimension::D2,
            COLOR,
            wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        );
        let scene = self.scene.as_ref().expect("drawn after an upload");
        let view = texture.create_view(&Default::default());
        Overlay {
            size,
            bind: self.bind_group(gpu, &scene.table, &scene.pool, &view),
            texture,
        }
    }
}

fn params(scene: &Scene, frame: &Frame<'_>, rays: &RayBasis, opacity: f32) -> Params {
    let g = &scene.grid;
    // Every view without a lens is a pinhole or an orthographic basis, so the projection
    // exists; with one the box pass covers the screen instead.
    let to_clip = rays
        .world_to_clip(frame.width, frame.height)
        .map_or([[0.0; 4]; 4], |m| m.as_mat4().to_cols_array_2d());
    let min = DVec3::from(g.min);
    let inv = DVec3::from(g.voxel_size).recip();
    let to_voxel = |p: DVec3| (p - min) * inv;
    Params {
        origin: v4(rays.origin, 0.0),
        ox: v4(rays.ox, 0.0),
        oy: v4(rays.oy, 0.0),
        dir0: v4(rays.dir0, 0.0),
        dx: v4(rays.dx, 0.0),
        dy: v4(rays.dy, 0.0),
        grid_min: v4(min, 0.0),
        inv_voxel: v4(inv, 0.0),
        dims: [
            g.dims[0] as u32,
            g.dims[1] as u32,
            g.dims[2] as u32,
            scene.pool_size[0].trailing_zeros(),
        ],
        background: frame.background.map(|c| c as f32 / 255.0),
        ego_min: v4(to_voxel(EGO_MIN), if frame.ego { 1.0 } else { 0.0 }),
        ego_max: v4(to_voxel(EGO_MAX), 0.0),
        style: [
            opacity,
            EDGE,
            scene.pool_size[1].trailing_zeros() as f32,
            0.0,
        ],
        to_clip,
        box_min: v4(min, 0.0),
        box_max: v4(DVec3::from(g.max()), 0.0),
        ..lens_params(rays.lens.as_ref())
    }
}

/// The lens fields of [`Params`] (all zero without a lens).
fn lens_params(lens: Option<&LensRays>) -> Params {
    let zero = Params::zeroed();
    let Some(l) = lens else {
        return zero;
    };
    let (d, k) = (l.lens.distortion(), &l.intrinsics);
    let r = glam::DMat3::from_quat(l.rotation);
    let f = |v: [f64; 4]| v.map(|x| x as f32);
    Params {
        lens_k: f([d.k1, d.k2, d.p1, d.p2]),
        lens_f: f([k[0][0], k[1][1], k[0][2], k[1][2]]),
        lens_x: f([d.k3, k[0][1], 0.0, 0.0]),
        lens_r0: v4(r.x_axis, 0.0),
        lens_r1: v4(r.y_axis, 0.0),
        lens_r2: v4(r.z_axis, 0.0),
        ..zero
    }
}
