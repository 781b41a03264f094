//! The wgpu side of the renderer: the device ([`device`]), the pipelines ([`pipelines`]), brick
//! packing as plain CPU code ([`packing`]), drawing ([`draw`]) and readback ([`readback`]). The
//! renderer uploads a grid of display codes and a palette, and draws into textures it owns,
//! read back as RGBA pixels and per-pixel voxel ids.

mod device;
mod draw;
pub mod packing;
mod pipelines;
mod readback;
mod update;

pub use device::Gpu;

use occ3d_core::error::{Error, Result};
use occ3d_core::grid::{Dense3, GridSpec};

use crate::bricks::Bricks;
use pipelines::{COLOR, ID, Pipelines};

/// How one frame is drawn.
#[derive(Clone, Debug)]
pub struct Frame<'a> {
    /// Where from.
    pub view: &'a crate::view::View,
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
    /// Per pixel: 1 + the flat index of the voxel drawn, 0 for none (all 0 when the frame was
    /// drawn without ids).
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
        let color = gpu.texture(size, wgpu::TextureDimension::D2, COLOR, usage);
        let ids = gpu.texture(size, wgpu::TextureDimension::D2, ID, usage);
        Targets {
            size,
            color_view: color.create_view(&Default::default()),
            id_view: ids.create_view(&Default::default()),
            color,
            ids,
        }
    }
}

/// An uploaded grid and the bind group of its frames without a camera image.
struct Scene {
    grid: GridSpec,
    table: wgpu::TextureView,
    pool: wgpu::TextureView,
    /// Width and height of the pool texture's layers (powers of two).
    pool_size: [u32; 2],
    bind: wgpu::BindGroup,
    /// What [`VoxelRenderer::update_voxels`] needs to rewrite bricks in place.
    bricks: update::Resident,
}

/// The camera-image texture of overlay frames and its bind group, kept while the size and the
/// scene stay.
struct Overlay {
    size: wgpu::Extent3d,
    texture: wgpu::Texture,
    bind: wgpu::BindGroup,
}

/// The voxel renderer: fed plain data (a grid of display codes and a palette), it draws into
/// textures it owns; it knows nothing of any UI.
pub struct VoxelRenderer {
    pipelines: Pipelines,
    /// 256 RGBA colours as `vec4<f32>`, a uniform block.
    palette: wgpu::Buffer,
    /// The per-frame parameters, rewritten by each draw.
    params: wgpu::Buffer,
    /// A 1x1 stand-in bound when no camera image is drawn.
    no_image: wgpu::TextureView,
    scene: Option<Scene>,
    targets: Option<Targets>,
    overlay: Option<Overlay>,
    /// Whether the last frame drawn wrote ids (else the id texture is stale).
    last_ids: bool,
}

impl VoxelRenderer {
    /// Compiles the pipelines and allocates the buffers frames share.
    pub fn new(gpu: &Gpu) -> VoxelRenderer {
        let buffer = |label, size| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let one = wgpu::Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        };
        let no_image = gpu.texture(
            one,
            wgpu::TextureDimension::D2,
            COLOR,
            wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        );
        VoxelRenderer {
            pipelines: Pipelines::new(gpu),
            palette: buffer("palette", 256 * 16),
            params: buffer("params", std::mem::size_of::<draw::Params>() as u64),
            no_image: no_image.create_view(&Default::default()),
            scene: None,
            targets: None,
            overlay: None,
            last_ids: false,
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
        let table_c_order = bricks.table.clone();
        let bricks_dims = bricks.dims;
        let packed = packing::pack(bricks, gpu.device.limits().max_texture_dimension_3d)?;
        let usage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST;
        let extent = |[width, height, depth_or_array_layers]: [u32; 3]| wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers,
        };
        let d3 = wgpu::TextureDimension::D3;
        let r32 = wgpu::TextureFormat::R32Uint;
        let [tx, ty, _] = packed.table_size;
        let rgba32 = wgpu::TextureFormat::Rgba32Uint;
        let table = gpu.texture(extent(packed.table_size), d3, rgba32, usage);
        let table_bytes = bytemuck::cast_slice(&packed.table);
        gpu.write_texture(
            &table,
            [0; 3],
            table_bytes,
            (tx * 16, ty),
            extent(packed.table_size),
        );
        let [pw, ph, _] = packed.pool_size;
        let pool = gpu.texture(extent(packed.pool_size), d3, r32, usage);
        // Layer by layer (slab uploads).
        for (z, slab) in packed.pool.chunks((pw * ph) as usize).enumerate() {
            let bytes = bytemuck::cast_slice(slab);
            gpu.write_texture(
                &pool,
                [0, 0, z as u32],
                bytes,
                (pw * 4, ph),
                extent([pw, ph, 1]),
            );
        }
        let colours: Vec<f32> = palette
            .iter()
            .flatten()
            .map(|&c| c as f32 / 255.0)
            .collect();
        gpu.queue
            .write_buffer(&self.palette, 0, bytemuck::cast_slice(&colours));
        let (table_view, pool_view) = (
            table.create_view(&Default::default()),
            pool.create_view(&Default::default()),
        );
        let bind = self.bind_group(gpu, &table_view, &pool_view, &self.no_image);
        self.scene = Some(Scene {
            grid: *grid,
            table: table_view,
            pool: pool_view,
            pool_size: [pw, ph],
            bind,
            bricks: update::Resident {
                dims: bricks_dims,
                table: table_c_order,
                stored: packed.stored,
                capacity: packed.pool.len() / crate::bricks::WORDS_PER_BRICK,
                table_texture: table,
                pool_texture: pool,
            },
        });
        // Its bind group names the old scene's textures.
        self.overlay = None;
        Ok(UploadStats {
            bricks: packed.stored,
            gpu_bytes: (std::mem::size_of_val(packed.table.as_slice())
                + packed.pool.len() * 4
                + 256 * 16) as u64,
        })
    }

    /// Renders `frame` into owned textures and reads the pixels (and voxel ids, when the frame
    /// asks for them) back.
    pub fn render(&mut self, gpu: &Gpu, frame: &Frame<'_>) -> Result<Image> {
        self.draw(gpu, frame)?;
        self.read(gpu)
    }

    /// The colour texture the last frame was drawn into (sRGB bytes in an `Rgba8Unorm` texture),
    /// for compositing into a UI; `None` before the first draw.
    pub fn color_view(&self) -> Option<&wgpu::TextureView> {
        self.targets.as_ref().map(|t| &t.color_view)
    }

    /// Waits until `submission` has executed (for timing [`VoxelRenderer::draw`]).
    pub fn wait(&self, gpu: &Gpu, submission: wgpu::SubmissionIndex) -> Result<()> {
        gpu.wait(submission)
    }

    fn bind_group(
        &self,
        gpu: &Gpu,
        table: &wgpu::TextureView,
        pool: &wgpu::TextureView,
        image: &wgpu::TextureView,
    ) -> wgpu::BindGroup {
        let view = wgpu::BindingResource::TextureView;
        let entries = [
            (0, self.params.as_entire_binding()),
            (1, view(table)),
            (2, view(pool)),
            (3, self.palette.as_entire_binding()),
            (4, view(image)),
        ]
        .map(|(binding, resource)| wgpu::BindGroupEntry { binding, resource });
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("voxels"),
            layout: &self.pipelines.layout,
            entries: &entries,
        })
    }
}
