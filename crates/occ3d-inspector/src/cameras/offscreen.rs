//! Offscreen renders on the window's device, through the same renderer as headless mode: the
//! camera strip's reprojections and screenshot exports.

use crate::viewport::gpu::{Scene, sync};
use occ3d_core::error::Result;
use occ3d_core::geometry::PinholeCamera;
use occ3d_core::inspect::Rgba;
use occ3d_render::{Frame, Gpu, Image, View, VoxelRenderer};

/// A renderer of its own (so that its uploads and targets do not disturb the viewport's).
pub struct Offscreen {
    gpu: Gpu,
    renderer: VoxelRenderer,
    uploaded: Option<u64>,
}

/// Background of exported images and camera renders.
pub const BACKGROUND: [u8; 4] = [255, 255, 255, 255];

impl Offscreen {
    /// On eframe's device.
    pub fn new(state: &eframe::egui_wgpu::RenderState) -> Offscreen {
        let gpu = Gpu {
            device: state.device.clone(),
            queue: state.queue.clone(),
            info: state.adapter.get_info(),
        };
        Offscreen {
            renderer: VoxelRenderer::new(&gpu),
            gpu,
            uploaded: None,
        }
    }

    fn upload(&mut self, scene: &Scene) -> Result<()> {
        sync(&mut self.renderer, &self.gpu, &mut self.uploaded, scene)
    }

    /// `scene` seen by `view` at `width` x `height`.
    pub fn render(&mut self, scene: &Scene, view: &View, width: u32, height: u32) -> Result<Image> {
        self.upload(scene)?;
        self.renderer.render(
            &self.gpu,
            &Frame {
                view,
                width,
                height,
                background: BACKGROUND,
                ego: true,
                overlay: None,
                ids: false,
            },
        )
    }

    /// `scene` reprojected into `camera` over `image` (scaled to the image's size).
    pub fn camera(
        &mut self,
        scene: &Scene,
        camera: &PinholeCamera,
        image: &Rgba,
        opacity: f32,
    ) -> Result<Image> {
        self.upload(scene)?;
        let view = View::Camera(camera.scaled(image.width, image.height));
        self.renderer.render(
            &self.gpu,
            &Frame {
                view: &view,
                width: image.width,
                height: image.height,
                background: BACKGROUND,
                ego: false,
                overlay: Some((&image.pixels, opacity)),
                ids: false,
            },
        )
    }
}
