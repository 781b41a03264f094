//! The ray-marching pipelines of `voxels.wgsl` (beside this file) and their bind group layout: fragment
//! passes with and without the voxel-id target, each over the grid's box or, under a camera
//! image, over the whole screen, with pinhole or lens-bent rays. Each is compiled the first time
//! a frame needs it (a Waymo lens pipeline is never compiled for nuScenes).

use std::sync::OnceLock;

use super::device::Gpu;

/// Colour target format (sRGB bytes in a linear texture).
pub const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Voxel-id target format.
pub const ID: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;

/// What a frame's pipeline does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PipelineKind {
    /// Writes the voxel-id target.
    pub ids: bool,
    /// Shades over a camera image (every pixel) instead of the grid's box.
    pub overlay: bool,
    /// Bends the rays by a lens distortion.
    pub lens: bool,
}

impl PipelineKind {
    fn index(self) -> usize {
        usize::from(self.ids) * 4 + usize::from(self.overlay) * 2 + usize::from(self.lens)
    }
}

/// The pipelines, compiled on first use.
pub struct Pipelines {
    /// Bindings: 0 parameters, 1 brick table, 2 brick pool, 3 palette, 4 camera image.
    pub layout: wgpu::BindGroupLayout,
    render_layout: wgpu::PipelineLayout,
    shader: wgpu::ShaderModule,
    device: wgpu::Device,
    /// By [`PipelineKind::index`].
    by_kind: [OnceLock<wgpu::RenderPipeline>; 8],
}

impl Pipelines {
    /// The shader and layouts; no pipeline yet. (A compute-shader variant measured 40 % slower
    /// on lavapipe.)
    pub fn new(gpu: &Gpu) -> Pipelines {
        let shader = gpu
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("voxels"),
                source: wgpu::ShaderSource::Wgsl(include_str!("voxels.wgsl").into()),
            });
        let stages = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let texture = |binding, sample_type, view_dimension| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: stages,
            ty: wgpu::BindingType::Texture {
                sample_type,
                view_dimension,
                multisampled: false,
            },
            count: None,
        };
        let uniform = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: stages,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let (uint, d3) = (
            wgpu::TextureSampleType::Uint,
            wgpu::TextureViewDimension::D3,
        );
        let float = wgpu::TextureSampleType::Float { filterable: false };
        let entries = [
            uniform(0),
            texture(1, uint, d3),
            texture(2, uint, d3),
            uniform(3),
            texture(4, float, wgpu::TextureViewDimension::D2),
        ];
        let layout = gpu
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("voxels"),
                entries: &entries,
            });
        let render_layout = gpu
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("voxels"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
        Pipelines {
            layout,
            render_layout,
            shader,
            device: gpu.device.clone(),
            by_kind: Default::default(),
        }
    }

    /// The pipeline of `kind`, compiled now if no frame needed it before.
    pub fn get(&self, kind: PipelineKind) -> &wgpu::RenderPipeline {
        self.by_kind[kind.index()].get_or_init(|| self.compile(kind))
    }

    fn compile(&self, kind: PipelineKind) -> wgpu::RenderPipeline {
        let target = |format| {
            Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })
        };
        let flag = |on: bool| if on { 1.0 } else { 0.0 };
        let constants = [
            ("OVERLAY", flag(kind.overlay)),
            ("LENS", flag(kind.lens)),
            ("BRICK", crate::bricks::BRICK as f64),
        ];
        // Frames over a camera image shade every pixel (full-screen triangle); the others only
        // the pixels covered by the grid box.
        let (vertex, cull_mode) = if kind.overlay {
            ("vs_main", None)
        } else {
            ("vs_box", Some(wgpu::Face::Front))
        };
        let both = [target(COLOR), target(ID)];
        let (entry, targets) = if kind.ids {
            ("fs_main", &both[..])
        } else {
            ("fs_color", &both[..1])
        };
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("voxels"),
                layout: Some(&self.render_layout),
                vertex: wgpu::VertexState {
                    module: &self.shader,
                    entry_point: Some(vertex),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    buffers: &[],
                },
                fragment: Some(wgpu::FragmentState {
                    module: &self.shader,
                    entry_point: Some(entry),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    targets,
                }),
                primitive: wgpu::PrimitiveState {
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                multiview_mask: None,
                cache: None,
            })
    }
}
