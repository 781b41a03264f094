//! The wgpu side of the renderer: a headless device on whatever adapter wgpu finds (a CPU one in
//! CI), the ray-marching pipeline, uploads of the brick table, pool and palette, and rendering
//! into textures the renderer owns, read back as RGBA pixels and per-pixel voxel ids.

use std::time::Duration;

use bytemuck::{Pod, Zeroable};
use glam::DVec3;
use wgpu::util::DeviceExt;

use super::bricks::Bricks;
use super::view::View;
use occ3d_core::error::{Error, Result};
use occ3d_core::grid::{Dense3, GridSpec};

/// A device and queue.
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter is (name, backend).
    pub info: wgpu::AdapterInfo,
}

const NO_ADAPTER: &str = "no graphics adapter found: install a software one (Debian: \
    `apt-get install mesa-vulkan-drivers libvulkan1` for lavapipe, or libegl1 + libgl1-mesa-dri \
    for llvmpipe) or a GPU driver; WGPU_BACKEND=vulkan|gl selects the backend";

impl Gpu {
    /// A headless device (no window, no display) on the adapter wgpu prefers, honouring
    /// `WGPU_BACKEND`; requests the adapter's real limits rather than the defaults.
    pub fn headless() -> Result<Gpu> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        };
        let adapter = pollster::block_on(instance.request_adapter(&options))
            .map_err(|e| Error::Invalid(format!("{NO_ADAPTER} ({e})")))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("occ3d-studio"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| Error::Invalid(format!("could not open the graphics device: {e}")))?;
        Ok(Gpu {
            device,
            queue,
            info: adapter.get_info(),
        })
    }
}

/// The uniform block of `shaders/voxels.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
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
}

fn v4(v: DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

/// How one frame is drawn.
#[derive(Clone, Debug)]
pub struct Frame<'a> {
    /// Where from.
    pub view: &'a View,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Background colour (sRGB RGBA).
    pub background: [u8; 4],
    /// Draw the ego vehicle as a box at the origin.
    pub ego: bool,
    /// A camera image (RGBA, `width` x `height`) under the voxels, with the voxels' opacity.
    pub overlay: Option<(&'a [u8], f32)>,
    /// Also write the voxel id of every pixel (GPU picking, tests); otherwise only colour is
    /// drawn and [`Image::ids`] holds zeros.
    pub ids: bool,
}

/// A rendered frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// RGBA bytes, row-major.
    pub rgba: Vec<u8>,
    /// Per pixel: 1 + the flat index of the voxel drawn, 0 for none.
    pub ids: Vec<u32>,
}

/// What an upload cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UploadStats {
    /// Bricks stored.
    pub bricks: usize,
    /// Bytes of GPU textures.
    pub gpu_bytes: u64,
}

/// The colour and id textures frames are drawn into.
struct Targets {
    size: wgpu::Extent3d,
    color: wgpu::Texture,
    ids: wgpu::Texture,
    color_view: wgpu::TextureView,
    id_view: wgpu::TextureView,
}

impl Targets {
    fn new(gpu: &Gpu, size: wgpu::Extent3d) -> Targets {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::TEXTURE_BINDING;
        let color = texture(gpu, size, wgpu::TextureDimension::D2, COLOR, usage);
        let ids = texture(gpu, size, wgpu::TextureDimension::D2, ID, usage);
        Targets {
            size,
            color_view: color.create_view(&Default::default()),
            id_view: ids.create_view(&Default::default()),
            color,
            ids,
        }
    }
}

struct Scene {
    grid: GridSpec,
    table: wgpu::TextureView,
    pool: wgpu::TextureView,
    /// Width and height of the pool texture's layers (powers of two).
    pool_size: [u32; 2],
}

/// The voxel renderer: fed plain data (a grid of display codes and a palette), it draws into
/// textures it owns; it knows nothing of any UI.
pub struct VoxelRenderer {
    /// By [with voxel ids][with a camera image]: pipelines that write only what a frame needs.
    pipelines: [[wgpu::RenderPipeline; 2]; 2],
    layout: wgpu::BindGroupLayout,
    /// 256 RGBA colours as `vec4<f32>`, a uniform block.
    palette: wgpu::Buffer,
    /// A 1x1 stand-in bound when no camera image is drawn.
    no_image: wgpu::TextureView,
    scene: Option<Scene>,
    targets: Option<Targets>,
}

const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const ID: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
/// Ego body in the ego frame (rear axle at the origin), metres.
const EGO_MIN: DVec3 = DVec3::new(-1.0, -0.95, 0.0);
const EGO_MAX: DVec3 = DVec3::new(3.7, 0.95, 1.6);
/// Width of the voxel outlines, pixels.
const EDGE: f32 = 0.9;

fn texture(
    gpu: &Gpu,
    size: wgpu::Extent3d,
    dim: wgpu::TextureDimension,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: dim,
        format,
        usage,
        view_formats: &[],
    })
}

fn write(
    gpu: &Gpu,
    tex: &wgpu::Texture,
    bytes: &[u8],
    bytes_per_row: u32,
    rows: u32,
    size: wgpu::Extent3d,
) {
    gpu.queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: tex,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(bytes_per_row),
            rows_per_image: Some(rows),
        },
        size,
    );
}

impl VoxelRenderer {
    /// Compiles the pipelines (`shaders/voxels.wgsl`): fragment passes with and without the id
    /// target. (A compute-shader variant measured 40 % slower on lavapipe.)
    pub fn new(gpu: &Gpu) -> VoxelRenderer {
        let shader = gpu
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("voxels"),
                source: wgpu::ShaderSource::Wgsl(
                    include_str!("../../../shaders/voxels.wgsl").into(),
                ),
            });
        let stages = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let tex = |binding, sample_type, view_dimension| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: stages,
            ty: wgpu::BindingType::Texture {
                sample_type,
                view_dimension,
                multisampled: false,
            },
            count: None,
        };
        let float = wgpu::TextureSampleType::Float { filterable: false };
        let entries = [
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: stages,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            tex(
                1,
                wgpu::TextureSampleType::Uint,
                wgpu::TextureViewDimension::D3,
            ),
            tex(
                2,
                wgpu::TextureSampleType::Uint,
                wgpu::TextureViewDimension::D3,
            ),
            wgpu::BindGroupLayoutEntry {
                binding: 3,
                visibility: stages,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            tex(4, float, wgpu::TextureViewDimension::D2),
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
        let color_target = Some(wgpu::ColorTargetState {
            format: COLOR,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        });
        let id_target = Some(wgpu::ColorTargetState {
            format: ID,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        });
        // Frames over a camera image shade every pixel (full-screen triangle); the others only
        // the pixels covered by the grid box.
        let make = |entry: &str, targets: &[Option<wgpu::ColorTargetState>], overlay: bool| {
            let constants = [
                ("OVERLAY", if overlay { 1.0 } else { 0.0 }),
                ("BRICK", super::bricks::BRICK as f64),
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
        let both = [color_target.clone(), id_target];
        let one = [color_target];
        let pipelines = [false, true].map(|ids| {
            [false, true].map(|overlay| match ids {
                true => make("fs_main", &both, overlay),
                false => make("fs_color", &one, overlay),
            })
        });
        let palette = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("palette"),
            size: 256 * 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let one = wgpu::Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        };
        let no_image = texture(
            gpu,
            one,
            wgpu::TextureDimension::D2,
            COLOR,
            wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        );
        VoxelRenderer {
            pipelines,
            layout,
            palette,
            no_image: no_image.create_view(&Default::default()),
            scene: None,
            targets: None,
        }
    }

    /// Uploads a grid of display codes (see `render::layers`) and its palette, as bricks.
    pub fn upload(
        &mut self,
        gpu: &Gpu,
        grid: &GridSpec,
        codes: &Dense3<u8>,
        palette: &[[u8; 4]; 256],
    ) -> Result<UploadStats> {
        if codes.dims() != grid.dims {
            return Err(Error::Invalid(format!(
                "render: codes are {:?}, the grid is {:?}",
                codes.dims(),
                grid.dims
            )));
        }
        let bricks = Bricks::build(codes);
        let limits = gpu.device.limits();
        if bricks
            .dims
            .iter()
            .any(|&d| d as u32 > limits.max_texture_dimension_3d)
        {
            return Err(Error::Invalid(format!(
                "render: {:?} bricks exceed the adapter's 3D texture limit {}",
                bricks.dims, limits.max_texture_dimension_3d
            )));
        }
        // The pool is a 3D texture of bricks' words, filled layer by layer (slab uploads).
        // Power-of-two layer sides, so that the shader addresses texels with shifts and masks
        // (integer division is scalarised on CPU rasterisers).
        let side = prev_power_of_two(limits.max_texture_dimension_3d.min(2048)) as usize;
        let texels = bricks.pool.len().max(1);
        let rows = texels.div_ceil(side).next_power_of_two().min(side);
        let pool_dims = [side, rows, texels.div_ceil(side * rows)];
        if pool_dims[2] > side {
            return Err(Error::Invalid(format!(
                "render: {} occupied bricks exceed the adapter's 3D texture limit {side}",
                bricks.stored()
            )));
        }
        let [bx, by, bz] = bricks.dims.map(|d| d as u32);
        // The shader reads bricks as (x, y, z) texel coordinates; the table is C order with z
        // fastest, so it is uploaded as a texture of width bz, height by, depth bx... transposed
        // here into x fastest.
        let mut table = vec![0u32; bricks.table.len()];
        for x in 0..bx as usize {
            for y in 0..by as usize {
                for z in 0..bz as usize {
                    table[(z * by as usize + y) * bx as usize + x] =
                        bricks.table[(x * by as usize + y) * bz as usize + z];
                }
            }
        }
        let tsize = wgpu::Extent3d {
            width: bx,
            height: by,
            depth_or_array_layers: bz,
        };
        let usage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST;
        let table_tex = texture(
            gpu,
            tsize,
            wgpu::TextureDimension::D3,
            wgpu::TextureFormat::R32Uint,
            usage,
        );
        write(
            gpu,
            &table_tex,
            bytemuck::cast_slice(&table),
            bx * 4,
            by,
            tsize,
        );
        let stored = bricks.stored();
        let mut pool = bricks.pool;
        let layer = pool_dims[0] * pool_dims[1];
        pool.resize(layer * pool_dims[2], 0);
        let [pw, ph, pd] = pool_dims.map(|d| d as u32);
        let pool_tex = texture(
            gpu,
            wgpu::Extent3d {
                width: pw,
                height: ph,
                depth_or_array_layers: pd,
            },
            wgpu::TextureDimension::D3,
            wgpu::TextureFormat::R32Uint,
            usage,
        );
        for (z, slab) in pool.chunks(layer).enumerate() {
            gpu.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &pool_tex,
                    mip_level: 0,
                    origin: wgpu::Origin3d {
                        x: 0,
                        y: 0,
                        z: z as u32,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                bytemuck::cast_slice(slab),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(pw * 4),
                    rows_per_image: Some(ph),
                },
                wgpu::Extent3d {
                    width: pw,
                    height: ph,
                    depth_or_array_layers: 1,
                },
            );
        }
        let colours: Vec<f32> = palette
            .iter()
            .flatten()
            .map(|&c| c as f32 / 255.0)
            .collect();
        gpu.queue
            .write_buffer(&self.palette, 0, bytemuck::cast_slice(&colours));
        let gpu_bytes = (table.len() * 4 + pool.len() * 4 + 256 * 16) as u64;
        self.scene = Some(Scene {
            grid: *grid,
            table: table_tex.create_view(&Default::default()),
            pool: pool_tex.create_view(&Default::default()),
            pool_size: [pw, ph],
        });
        Ok(UploadStats {
            bricks: stored,
            gpu_bytes,
        })
    }

    /// Renders `frame` into owned textures and reads the pixels and voxel ids back.
    pub fn render(&mut self, gpu: &Gpu, frame: &Frame<'_>) -> Result<Image> {
        self.draw(gpu, frame)?;
        self.read(gpu)
    }

    /// Renders `frame` into the renderer's colour and id textures (kept between frames of the
    /// same size) without reading them back: the per-frame cost of an interactive viewport.
    pub fn draw(&mut self, gpu: &Gpu, frame: &Frame<'_>) -> Result<wgpu::SubmissionIndex> {
        let scene = self
            .scene
            .as_ref()
            .ok_or_else(|| Error::Invalid("render: nothing uploaded".into()))?;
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
        let targets = self.targets.as_ref().expect("just made");
        let mut opacity = 1.0;
        let image = match frame.overlay {
            Some((rgba, alpha)) => {
                if rgba.len() != (w * h * 4) as usize {
                    return Err(Error::Invalid(format!(
                        "render: overlay image is not {w}x{h} RGBA"
                    )));
                }
                let tex = texture(
                    gpu,
                    size,
                    wgpu::TextureDimension::D2,
                    COLOR,
                    wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                );
                write(gpu, &tex, rgba, w * 4, h, size);
                opacity = alpha;
                tex.create_view(&Default::default())
            }
            None => self.no_image.clone(),
        };
        let params = self.params(scene, frame, opacity);
        let uniform = gpu
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("voxels"),
                contents: bytemuck::bytes_of(&params),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let entries = [
            wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(&scene.table),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(&scene.pool),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: self.palette.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: wgpu::BindingResource::TextureView(&image),
            },
        ];
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let bind = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("voxels"),
                layout: &self.layout,
                entries: &entries,
            });
            let [r, g, b, a] = frame.background.map(|c| c as f64 / 255.0);
            let bg = wgpu::Color { r, g, b, a };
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
                attachment(&targets.color_view, bg),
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
            pass.set_pipeline(
                &self.pipelines[frame.ids as usize][frame.overlay.is_some() as usize],
            );
            pass.set_bind_group(0, &bind, &[]);
            pass.draw(if frame.overlay.is_some() { 0..3 } else { 0..36 }, 0..1);
        }
        Ok(gpu.queue.submit([encoder.finish()]))
    }

    /// Reads the colour and id textures back (after the frames drawn so far have executed).
    pub fn read(&self, gpu: &Gpu) -> Result<Image> {
        let t = self
            .targets
            .as_ref()
            .ok_or_else(|| Error::Invalid("render: nothing drawn".into()))?;
        let (w, h) = (t.size.width, t.size.height);
        let padded = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let mut copy = |tex: &wgpu::Texture| {
            let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size: (padded * h) as u64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture: tex,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &buf,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded),
                        rows_per_image: Some(h),
                    },
                },
                t.size,
            );
            buf
        };
        let color_buf = copy(&t.color);
        let id_buf = copy(&t.ids);
        let done = gpu.queue.submit([encoder.finish()]);
        let rgba = map(gpu, &color_buf, done.clone(), padded, w, h)?;
        let id_bytes = map(gpu, &id_buf, done, padded, w, h)?;
        Ok(Image {
            width: w,
            height: h,
            rgba,
            ids: bytemuck::pod_collect_to_vec(&id_bytes),
        })
    }

    /// The colour texture the last frame was drawn into (sRGB bytes in an `Rgba8Unorm` texture),
    /// for compositing into a UI; `None` before the first draw.
    pub fn color_view(&self) -> Option<&wgpu::TextureView> {
        self.targets.as_ref().map(|t| &t.color_view)
    }

    /// Waits until `submission` has executed (for timing [`VoxelRenderer::draw`]).
    pub fn wait(&self, gpu: &Gpu, submission: wgpu::SubmissionIndex) -> Result<()> {
        gpu.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(submission),
                timeout: Some(Duration::from_secs(60)),
            })
            .map(|_| ())
            .map_err(|e| Error::Invalid(format!("render: the GPU did not finish: {e}")))
    }

    fn params(&self, scene: &Scene, frame: &Frame<'_>, opacity: f32) -> Params {
        let g = &scene.grid;
        let rays = frame.view.rays(frame.width, frame.height);
        // Every view is a pinhole or an orthographic basis, so the projection exists.
        let to_clip = rays
            .world_to_clip(frame.width, frame.height)
            .map_or([[0.0; 4]; 4], |m| m.as_mat4().to_cols_array_2d());
        let min = DVec3::from(g.min);
        let inv = DVec3::from(g.voxel_size).recip();
        let to_voxel = |p: DVec3| (p - min) * inv;
        let bg = frame.background.map(|c| c as f32 / 255.0);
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
            background: bg,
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
        }
    }
}

/// The largest power of two not above `n` (n >= 1).
fn prev_power_of_two(n: u32) -> u32 {
    1 << (31 - n.leading_zeros())
}

fn map(
    gpu: &Gpu,
    buf: &wgpu::Buffer,
    submission: wgpu::SubmissionIndex,
    padded: u32,
    w: u32,
    h: u32,
) -> Result<Vec<u8>> {
    let slice = buf.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    gpu.device
        .poll(wgpu::PollType::Wait {
            submission_index: Some(submission),
            timeout: Some(Duration::from_secs(60)),
        })
        .map_err(|e| Error::Invalid(format!("render: the GPU did not finish: {e}")))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| Error::Invalid(format!("render: readback failed: {e:?}")))?;
    let mut out = Vec::with_capacity((w * h * 4) as usize);
    for row in data.chunks(padded as usize).take(h as usize) {
        out.extend_from_slice(&row[..(w * 4) as usize]);
    }
    Ok(out)
}
