//! Camera visibility (the paper's Algorithm 3) as a wgpu compute pass, bit-identical to the core's
//! `camera_observed`. The CPU sets up each pixel ray's traversal with the core's own `VoxelRay`
//! (one implementation of the pixel rays, the clipping and the EPS nudge); the shader
//! (`camera_visibility.wgsl` beside this file) runs the steps in f64, comparing and adding only, which
//! IEEE 754 hardware rounds exactly as the CPU does (no multiply, so no fused multiply-add can
//! creep in), and marks a bit map of the observed voxels up to each ray's first occupied one.
//! The rays skip the empty space the core's `camera_skip` finds (a 64th of the rays walked on the
//! CPU first), and those of its settled tiles are left out, as the CPU pass does; the result is
//! the union with what those rays observed.
//! A driver's f64 is its own implementation, so bit-identity is tested on lavapipe and must be
//! checked once on any other driver (README: `visibility` with and without
//! `--gpu` writes the same file). Rays go up in bounded chunks, at most two in flight, so memory
//! stays a few tens of MB whatever the image sizes; the grid's two bit maps are an eighth of a
//! byte per voxel (20 MB each on the 164M-voxel Occ3D-Waymo fine grid).

use rayon::prelude::*;
use std::num::NonZeroU64;

use occ3d_core::error::{Error, Result};
use occ3d_core::geometry::PinholeCamera;
use occ3d_core::grid::bits::VoxelBits;
use occ3d_core::grid::{Dense3, GridSpec};
use occ3d_core::raycast::RaySteps;
use occ3d_core::visibility::{
    CameraCaster, CameraSkip, CameraVisibilityOptions, SafeDepths, camera_skip,
    check_camera_inputs, for_each_row_traversal, pixel_rows,
};

use crate::gpu::Gpu;

/// Rays per chunk, about 16 MB of them.
const CHUNK_RAYS: usize = 1 << 18;
/// The shader's workgroup size.
const WORKGROUP: u32 = 64;
/// The shader's stand-in for infinity (`FAR`).
const FAR: f64 = 1e300;

/// One ray's traversal as the shader reads it (64 bytes, `Ray` in the shader).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuRay {
    t_max: [f64; 3],
    t_delta: [f64; 3],
    flat: u32,
    remaining_xy: u32,
    remaining_z_signs: u32,
    pad: u32,
}

impl GpuRay {
    fn new(steps: &RaySteps) -> GpuRay {
        let far = |t: f64| if t.is_finite() { t } else { FAR };
        let r = steps.remaining.map(|n| n as u32);
        let backwards = (0..3).fold(0u32, |bits, k| {
            bits | (u32::from(steps.stride[k] < 0) << (16 + k))
        });
        GpuRay {
            t_max: steps.t_max.map(far),
            t_delta: steps.t_delta.map(far),
            flat: steps.flat as u32,
            remaining_xy: r[0] | (r[1] << 16),
            remaining_z_signs: r[2] | backwards,
            pad: 0,
        }
    }
}

/// The uniform block of a dispatch (`Params` in the shader).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    stride_x: i32,
    stride_y: i32,
    count: u32,
    pad: u32,
}

/// Camera visibility on a GPU; see the module documentation.
pub struct GpuCameraCaster {
    gpu: Gpu,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

impl GpuCameraCaster {
    /// The pass on the adapter wgpu prefers (honouring `WGPU_BACKEND`), which must run f64
    /// shaders.
    pub fn new() -> Result<GpuCameraCaster> {
        let gpu = Gpu::headless_with(
            wgpu::Features::SHADER_F64,
            "64-bit float shaders (SHADER_F64), which GPU camera visibility needs (lavapipe, \
             WGPU_BACKEND=vulkan, has them)",
        )?;
        let module = gpu
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("camera visibility"),
                source: wgpu::ShaderSource::Wgsl(include_str!("camera_visibility.wgsl").into()),
            });
        let storage = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = gpu
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("camera visibility"),
                entries: &[
                    storage(0, true),
                    storage(1, true),
                    storage(2, false),
                    wgpu::BindGroupLayoutEntry {
                        binding: 3,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: NonZeroU64::new(size_of::<Params>() as u64),
                        },
                        count: None,
                    },
                ],
            });
        let pipeline_layout = gpu
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("camera visibility"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
        let pipeline = gpu
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("camera visibility"),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            });
        Ok(GpuCameraCaster {
            gpu,
            pipeline,
            layout,
        })
    }

    /// The adapter the pass runs on.
    pub fn adapter(&self) -> &wgpu::AdapterInfo {
        &self.gpu.info
    }

    fn buffer(&self, size: usize, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera visibility"),
            size: size.max(4) as u64,
            usage,
            mapped_at_creation: false,
        })
    }
}

impl CameraCaster for GpuCameraCaster {
    fn observed(
        &self,
        grid: &GridSpec,
        occupied: &Dense3<u8>,
        cameras: &[PinholeCamera],
        options: CameraVisibilityOptions,
    ) -> Result<Dense3<u8>> {
        check_camera_inputs(grid, occupied, cameras, options)?;
        check_grid_fits(grid)?;
        // The shader reads the bit maps' u64 words as pairs of u32 words, as a little-endian
        // host (every wgpu one) lays them out: voxel `flat` is bit `flat % 32` of u32 `flat / 32`.
        let bits = VoxelBits::of_nonzero(occupied.as_slice());
        let bytes = bits.words().len() * 8;
        let storage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        let occupied_buf = self.buffer(bytes, storage);
        self.gpu
            .queue
            .write_buffer(&occupied_buf, 0, bytemuck::cast_slice(bits.words()));
        drop(bits);
        let seen_buf = self.buffer(bytes, storage | wgpu::BufferUsages::COPY_SRC);
        let skip: CameraSkip<VoxelBits> =
            camera_skip(grid, occupied.as_slice(), cameras, options.pixel_stride);
        let chunks = RayChunks::new(grid, cameras, &skip.depths, options.pixel_stride)?;
        // Two sets of chunk buffers: one being filled while the other is traversed.
        let ray_bufs = [(); 2].map(|_| self.buffer(chunks.capacity * size_of::<GpuRay>(), storage));
        let param_bufs = [(); 2].map(|_| {
            self.buffer(
                size_of::<Params>(),
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            )
        });
        let groups = [0, 1].map(|i| {
            self.gpu
                .device
                .create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("camera visibility"),
                    layout: &self.layout,
                    entries: &[
                        entry(0, &ray_bufs[i]),
                        entry(1, &occupied_buf),
                        entry(2, &seen_buf),
                        entry(3, &param_bufs[i]),
                    ],
                })
        });
        let strides = Params {
            stride_x: (grid.dims[1] * grid.dims[2]) as i32,
            stride_y: grid.dims[2] as i32,
            count: 0,
            pad: 0,
        };
        let mut in_flight: [Option<wgpu::SubmissionIndex>; 2] = [None, None];
        for (n, rays) in chunks.into_iter().enumerate() {
            let slot = n % 2;
            if let Some(done) = in_flight[slot].take() {
                self.gpu.wait(done)?;
            }
            let params = Params {
                count: rays.len() as u32,
                ..strides
            };
            let queue = &self.gpu.queue;
            queue.write_buffer(&ray_bufs[slot], 0, bytemuck::cast_slice(&rays));
            queue.write_buffer(&param_bufs[slot], 0, bytemuck::bytes_of(&params));
            let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &groups[slot], &[]);
                pass.dispatch_workgroups((rays.len() as u32).div_ceil(WORKGROUP), 1, 1);
            }
            in_flight[slot] = Some(queue.submit([encoder.finish()]));
        }
        let mut seen = VoxelBits::from_words(self.read_words(&seen_buf, bytes / 8)?, grid.len())
            .expect("as many words as the occupancy's");
        seen.union_with(std::slice::from_ref(&skip.sparse));
        Ok(Dense3::from_vec(grid.dims, seen.to_bytes(1)).expect("grid-sized map"))
    }
}

impl GpuCameraCaster {
    /// The first `words` u64 words of `buffer`, after every submitted pass.
    fn read_words(&self, buffer: &wgpu::Buffer, words: usize) -> Result<Vec<u64>> {
        let staging = self.buffer(
            words * 8,
            wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        );
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, (words * 8) as u64);
        let done = self.gpu.queue.submit([encoder.finish()]);
        staging.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        // Waiting for the copy also runs the mapping.
        self.gpu.wait(done)?;
        let data = staging.slice(..).get_mapped_range().map_err(|e| {
            Error::Invalid(format!("GPU camera visibility: read-back failed: {e:?}"))
        })?;
        Ok(bytemuck::pod_collect_to_vec(&data[..words * 8]))
    }
}

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

/// Flat indices must fit the shader's `i32` and step counts its 16 bits.
fn check_grid_fits(grid: &GridSpec) -> Result<()> {
    if grid.len() >= i32::MAX as usize || grid.dims.iter().any(|&d| d > u16::MAX as usize) {
        return Err(Error::Invalid(format!(
            "GPU camera visibility: the grid {:?} is too large for the GPU pass (at most 2^31 \
             voxels and 65535 per axis); use the CPU pass",
            grid.dims
        )));
    }
    Ok(())
}

/// The pixel rays of every camera, in chunks of whole rows of at most `capacity` rays (about
/// [`CHUNK_RAYS`]).
struct RayChunks<'a> {
    grid: &'a GridSpec,
    cameras: &'a [PinholeCamera],
    depths: &'a [SafeDepths],
    stride: u32,
    rows: Vec<(usize, u32)>,
    rows_per_chunk: usize,
    widest: usize,
    capacity: usize,
}

impl<'a> RayChunks<'a> {
    fn new(
        grid: &'a GridSpec,
        cameras: &'a [PinholeCamera],
        depths: &'a [SafeDepths],
        stride: u32,
    ) -> Result<Self> {
        let widest = cameras
            .iter()
            .map(|c| c.width.div_ceil(stride) as usize)
            .max()
            .unwrap_or(1)
            .max(1);
        let rows_per_chunk = (CHUNK_RAYS / widest).max(1);
        let capacity = rows_per_chunk * widest;
        if capacity > (u16::MAX as usize) * WORKGROUP as usize {
            return Err(Error::Invalid(format!(
                "GPU camera visibility: an image row of {widest} rays is more than one dispatch \
                 holds; use the CPU pass"
            )));
        }
        Ok(RayChunks {
            grid,
            cameras,
            depths,
            stride,
            rows: pixel_rows(cameras, stride),
            rows_per_chunk,
            widest,
            capacity,
        })
    }

    /// Each chunk's rays with a non-empty traversal, set up by the core in parallel by rows and
    /// started past the empty space that [`camera_skip`] lets them skip.
    fn into_iter(self) -> impl Iterator<Item = Vec<GpuRay>> + 'a {
        let starts = (0..self.rows.len()).step_by(self.rows_per_chunk);
        starts.map(move |start| {
            let end = (start + self.rows_per_chunk).min(self.rows.len());
            self.rows[start..end]
                .par_iter()
                .flat_map_iter(|&(c, v)| self.row(c, v))
                .collect()
        })
    }

    fn row(&self, c: usize, v: u32) -> Vec<GpuRay> {
        let mut row = Vec::with_capacity(self.widest);
        let depths = &self.depths[c];
        for_each_row_traversal(
            self.grid,
            &self.cameras[c],
            v,
            self.stride,
            |u| depths.cast(u, v),
            |_, _, ray| {
                if let Some(steps) = ray.steps() {
                    row.push(GpuRay::new(&steps));
                }
            },
        );
        row
    }
}
