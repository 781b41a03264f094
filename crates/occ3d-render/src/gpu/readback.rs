//! Reading a drawn frame back: the colour texture always, the id texture only when the frame
//! wrote ids (otherwise its content belongs to an earlier frame and is not copied).

use super::{Gpu, Image, VoxelRenderer};
use occ3d_core::error::{Error, Result};

impl VoxelRenderer {
    /// Reads the last frame back (after the frames drawn so far have executed).
    pub fn read(&self, gpu: &Gpu) -> Result<Image> {
        let t = self
            .targets
            .as_ref()
            .ok_or_else(|| Error::Invalid("render: nothing drawn".into()))?;
        let (w, h) = (t.size.width, t.size.height);
        // Both formats are 4 bytes per texel.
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
        let id_buf = self.last_ids.then(|| copy(&t.ids));
        let done = gpu.queue.submit([encoder.finish()]);
        for buf in std::iter::once(&color_buf).chain(&id_buf) {
            buf.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        }
        // Waiting for the copies also runs the mapping callbacks.
        gpu.wait(done)?;
        let rgba = unpad(&color_buf, padded, w, h)?;
        let ids = match &id_buf {
            Some(buf) => bytemuck::pod_collect_to_vec(&unpad(buf, padded, w, h)?),
            None => vec![0; (w * h) as usize],
        };
        Ok(Image {
            width: w,
            height: h,
            rgba,
            ids,
        })
    }
}

/// The `w` x `h` texels of 4 bytes of a mapped copy in `buf`, rows `padded` bytes apart.
fn unpad(buf: &wgpu::Buffer, padded: u32, w: u32, h: u32) -> Result<Vec<u8>> {
    let data = buf
        .slice(..)
        .get_mapped_range()
        .map_err(|e| Error::Invalid(format!("render: readback failed: {e:?}")))?;
    let mut out = Vec::with_capacity((w * h * 4) as usize);
    for row in data.chunks(padded as usize).take(h as usize) {
        out.extend_from_slice(&row[..(w * 4) as usize]);
    }
    Ok(out)
}
