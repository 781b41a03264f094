//! PNG output (renders, screenshots), written atomically like every other file.

use std::path::Path;

use image::ImageEncoder as _;

use crate::error::{Error, Result};

/// Writes `rgba` (`width` x `height`, row-major RGBA) as a PNG: temp file, fsync, rename.
pub fn save_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<()> {
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
        .map_err(|e| Error::bad_file(path, format!("cannot encode the PNG: {e}")))?;
    super::npz::write_atomic(path, &bytes)
}
