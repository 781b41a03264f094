//! The device: a headless wgpu device on whatever adapter wgpu finds (a CPU one in CI), and the
//! texture, upload and wait helpers the renderer's other parts share.

use std::time::Duration;

use occ3d_core::error::{Error, Result};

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
        Gpu::headless_with(wgpu::Features::empty(), "")
    }

    /// [`Gpu::headless`] with `features`; when the adapter lacks them, fails with a message
    /// naming the adapter and `need`, what they are and what needs them.
    pub fn headless_with(features: wgpu::Features, need: &str) -> Result<Gpu> {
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
        if !adapter.features().contains(features) {
            let info = adapter.get_info();
            return Err(Error::Invalid(format!(
                "the graphics adapter {} ({:?}) lacks {need}",
                info.name, info.backend
            )));
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("occ3d-studio"),
            required_features: features,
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

    /// A texture of one mip level and sample.
    pub(crate) fn texture(
        &self,
        size: wgpu::Extent3d,
        dimension: wgpu::TextureDimension,
        format: wgpu::TextureFormat,
        usage: wgpu::TextureUsages,
    ) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension,
            format,
            usage,
            view_formats: &[],
        })
    }

    /// Writes `bytes` (rows of `bytes_per_row`, `rows` rows per layer) into `size` of `texture`
    /// from texel `[x, y, z]` on.
    pub(crate) fn write_texture(
        &self,
        texture: &wgpu::Texture,
        [x, y, z]: [u32; 3],
        bytes: &[u8],
        (bytes_per_row, rows): (u32, u32),
        size: wgpu::Extent3d,
    ) {
        self.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d { x, y, z },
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

    /// Waits until `submission` has executed.
    pub(crate) fn wait(&self, submission: wgpu::SubmissionIndex) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(submission),
                timeout: Some(Duration::from_secs(60)),
            })
            .map(|_| ())
            .map_err(|e| Error::Invalid(format!("the GPU did not finish: {e}")))
    }
}
