//! The ray-marching pipelines of `shaders/voxels.wgsl` and their bind group layout: fragment
//! passes with and without the voxel-id target, each over the grid's box or, under a camera
//! image, over the whole screen.

use super::device::Gpu;

/// Colour target format (sRGB bytes in a linear texture).
pub const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Voxel-id target format.
pub const ID: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;

/// The compiled pipelines.
pub struct Pipelines {
    /// Bindings: 0 parameters, 1 brick table, 2 brick pool, 3 palette, 4 camera image.
    pub layout: wgpu::BindGroupLayout,
    /// By [with voxel ids][with a camera image].
    by_kind: [[wgpu::RenderPipeline; 2]; 2],
}

impl Pipelines {
    /// Compiles them. (A compute-shader variant measured 40 % slower on lavapipe.)
    pub fn new(gpu: &Gpu) -> Pipelines {
        let shader = gpu
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("voxels"),
                source: wgpu::ShaderSource::Wgsl(
                    include_str!("../../../../shaders/voxels.wgsl").into(),
                ),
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
        let target = |format| {
            Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })
        };
        // Frames over a camera image shade every pixel (full-screen triangle); the others only
        // the pixels covered by the grid box.
        let make = |entry: &str, targets: &[Option<wgpu::ColorTargetState>], overlay: bool| {
            let constants = [
                ("OVERLAY", if overlay { 1.0 } else { 0.0 }),
                ("BRICK", crate::bricks::BRICK as f64),
            ];
            let (vertex, cull_mode) = if overlay {
                ("vs_main", None)
            } else {
                ("vs_box", Some(wgpu::Face::Front))
            };
            gpu.device
                .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("voxels"),
                    layout: Some(&render_layout),
                    vertex: wgpu::VertexState {
                        module: &shader,
                        entry_point: Some(vertex),
                        compilation_options: Default::default(),
                        buffers: &[],
                    },
                    fragment: Some(wgpu::FragmentState {
                        module: &shader,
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
        };
        let both = [target(COLOR), target(ID)];
        let one = [target(COLOR)];
        let by_kind = [false, true].map(|ids| {
            [false, true].map(|overlay| match ids {
                true => make("fs_main", &both, overlay),
                false => make("fs_color", &one, overlay),
            })
        });
        Pipelines { layout, by_kind }
    }

    /// The pipeline of a frame that does or does not write ids, over a camera image or not.
    pub fn get(&self, ids: bool, overlay: bool) -> &wgpu::RenderPipeline {
        &self.by_kind[ids as usize][overlay as usize]
    }
}
