//! The 3D viewport on the GPU: the renderer (`render::VoxelRenderer`) draws into its own target
//! during egui-wgpu's prepare step, and a small blit pipeline composites that target into egui's
//! render pass during paint. Uploads happen only when the displayed grid changes.

use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Instant;

use eframe::egui_wgpu::{self, CallbackResources, CallbackTrait, ScreenDescriptor};
use egui::PaintCallbackInfo;

use occ3d_core::grid::{Dense3, GridSpec};
use occ3d_render::{Frame, Gpu, View, VoxelRenderer};

/// A grid of display codes to show, with a version that changes when its content does.
#[derive(Clone)]
pub struct Scene {
    /// Bumped on every change.
    pub version: u64,
    /// The grid.
    pub grid: GridSpec,
    /// Display codes.
    pub codes: Arc<Dense3<u8>>,
    /// Palette of the codes.
    pub palette: Arc<[[u8; 4]; 256]>,
    /// Set when these codes differ from version `since` only at some voxels (an edit).
    pub edit: Option<SceneEdit>,
}

/// The voxels whose codes changed since an earlier version of a scene.
#[derive(Clone)]
pub struct SceneEdit {
    /// That version.
    pub since: u64,
    /// Flat indices.
    pub voxels: Arc<Vec<u32>>,
}

/// Brings `renderer`, holding version `uploaded` of a scene, up to `scene`: in place when only
/// an edit's voxels changed since, by a whole upload otherwise.
pub fn sync(
    renderer: &mut VoxelRenderer,
    gpu: &Gpu,
    uploaded: &mut Option<u64>,
    scene: &Scene,
) -> occ3d_core::error::Result<()> {
    if *uploaded == Some(scene.version) {
        return Ok(());
    }
    let in_place = match &scene.edit {
        Some(e) if *uploaded == Some(e.since) => {
            renderer.update_voxels(gpu, &scene.codes, &e.voxels)?
        }
        _ => false,
    };
    if !in_place {
        renderer.upload(gpu, &scene.grid, &scene.codes, &scene.palette)?;
    }
    *uploaded = Some(scene.version);
    Ok(())
}

/// What one viewport draw depended on.
#[derive(Clone, Debug, PartialEq)]
struct DrawnFrame {
    version: u64,
    view: View,
    size: [u32; 2],
    background: [u8; 4],
    ego: bool,
}

/// The panes the viewport can draw: A, and B beside it when two label sets are compared.
pub const PANES: usize = 2;

/// One pane's renderer and what it holds.
struct Pane {
    renderer: VoxelRenderer,
    uploaded: Option<u64>,
    /// What the colour target holds: a repaint that would draw the same (hover, a spinner
    /// elsewhere) only blits it.
    drawn: Option<DrawnFrame>,
    bind: Option<(wgpu::Extent3d, wgpu::BindGroup)>,
    /// The last draw failed with this message.
    error: Option<String>,
}

/// GPU state kept by egui-wgpu between frames.
pub struct ViewportResources {
    gpu: Gpu,
    panes: Vec<Pane>,
    blit: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    /// How long the last voxel draw of the first pane took.
    draw_time: DrawTime,
}

/// The milliseconds of the viewport's last voxel draw (submission to completion), shared between
/// the paint callback that measures it and the UI that sizes the next frames by it.
#[derive(Clone, Debug, Default)]
pub struct DrawTime(Arc<AtomicU32>);

impl DrawTime {
    /// The last draw's milliseconds (0 before the first).
    pub fn ms(&self) -> f32 {
        f32::from_bits(self.0.load(Ordering::Relaxed))
    }

    fn set(&self, ms: f32) {
        self.0.store(ms.to_bits(), Ordering::Relaxed);
    }
}

impl ViewportResources {
    /// Builds the renderer on eframe's device and registers it with egui-wgpu; returns where
    /// the viewport's draw times will be found.
    pub fn install(state: &egui_wgpu::RenderState) -> DrawTime {
        let gpu = Gpu {
            device: state.device.clone(),
            queue: state.queue.clone(),
            info: state.adapter.get_info(),
        };
        let panes = (0..PANES)
            .map(|_| Pane {
                renderer: VoxelRenderer::new(&gpu),
                uploaded: None,
                drawn: None,
                bind: None,
                error: None,
            })
            .collect();
        let device = &gpu.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("blit"),
            source: wgpu::ShaderSource::Wgsl(include_str!("blit.wgsl").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blit"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let blit = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("blit"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(state.target_format.into())],
            }),
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            multiview_mask: None,
            cache: None,
        });
        let decode = u32::from(state.target_format.is_srgb());
        let params = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("blit"),
                contents: bytemuck::cast_slice(&[decode, 0, 0, 0]),
                usage: wgpu::BufferUsages::UNIFORM,
            },
        );
        let resources = ViewportResources {
            gpu,
            panes,
            blit,
            layout,
            params,
            draw_time: DrawTime::default(),
        };
        let draw_time = resources.draw_time.clone();
        state.renderer.write().callback_resources.insert(resources);
        draw_time
    }

    fn prepare(
        &mut self,
        pane: usize,
        scene: &Scene,
        frame: &Frame<'_>,
    ) -> occ3d_core::error::Result<()> {
        let p = &mut self.panes[pane];
        sync(&mut p.renderer, &self.gpu, &mut p.uploaded, scene)?;
        let this = DrawnFrame {
            version: scene.version,
            view: frame.view.clone(),
            size: [frame.width, frame.height],
            background: frame.background,
            ego: frame.ego,
        };
        if p.drawn.as_ref() != Some(&this) {
            p.drawn = None;
            // Waited for, so that the time is the draw's own: the window would wait for it
            // before presenting anyway.
            let started = Instant::now();
            let submitted = p.renderer.draw(&self.gpu, frame)?;
            p.renderer.wait(&self.gpu, submitted)?;
            if pane == 0 {
                self.draw_time.set(started.elapsed().as_secs_f32() * 1e3);
            }
            p.drawn = Some(this);
        }
        let size = wgpu::Extent3d {
            width: frame.width,
            height: frame.height,
            depth_or_array_layers: 1,
        };
        if p.bind.as_ref().is_none_or(|(s, _)| *s != size) {
            let view = p.renderer.color_view().expect("just drawn");
            let bind = self
                .gpu
                .device
                .create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("blit"),
                    layout: &self.layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: self.params.as_entire_binding(),
                        },
                    ],
                });
            p.bind = Some((size, bind));
        }
        Ok(())
    }
}

/// One frame of a viewport pane.
pub struct ViewportCallback {
    /// Which pane (0: A; 1: B beside it).
    pub pane: usize,
    /// What to draw.
    pub scene: Scene,
    /// From where.
    pub view: View,
    /// Target size in physical pixels.
    pub size: [u32; 2],
    /// Background colour.
    pub background: [u8; 4],
    /// Draw the ego box.
    pub ego: bool,
}

impl CallbackTrait for ViewportCallback {
    fn prepare(
        &self,
        _device: &wgpu::Device,
        _queue: &wgpu::Queue,
        _screen: &ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(res) = resources.get_mut::<ViewportResources>() else {
            return Vec::new();
        };
        let frame = Frame {
            view: &self.view,
            width: self.size[0].max(1),
            height: self.size[1].max(1),
            background: self.background,
            ego: self.ego,
            overlay: None,
            ids: false,
        };
        let pane = self.pane.min(PANES - 1);
        let error = res
            .prepare(pane, &self.scene, &frame)
            .err()
            .map(|e| e.to_string());
        res.panes[pane].error = error;
        Vec::new()
    }

    fn paint(
        &self,
        _info: PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &CallbackResources,
    ) {
        let Some(res) = resources.get::<ViewportResources>() else {
            return;
        };
        let Some(p) = res.panes.get(self.pane) else {
            return;
        };
        if let (Some((_, bind)), None) = (&p.bind, &p.error) {
            pass.set_pipeline(&res.blit);
            pass.set_bind_group(0, bind, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}
