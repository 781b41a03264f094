//! Decoding camera images and 2D semantic masks with bounded memory: a header may not claim
//! more than [`MAX_SIDE`] pixels a side, and the decoder may not allocate more than
//! [`MAX_DECODE_BYTES`], so a small hostile file fails at its header instead of allocating
//! what it claims.

use std::path::Path;

use crate::error::{Error, Result};

/// Largest width or height accepted (real cameras: 1600 to 1920 pixels).
pub const MAX_SIDE: u32 = 16384;

/// Largest decoder allocation, bytes (a 4096x4096 RGBA image is 64 MiB).
pub const MAX_DECODE_BYTES: u64 = 96 * 1024 * 1024;

/// Decodes the image at `path` (format from its contents); `what` names it in errors.
pub fn decode_image(path: &Path, what: &str) -> Result<image::DynamicImage> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    decode_image_bytes(&bytes, &path.display().to_string(), what)
}

/// Decodes an image held in memory; `origin` (a file, or a record of one) and `what` name it in
/// errors.
pub fn decode_image_bytes(bytes: &[u8], origin: &str, what: &str) -> Result<image::DynamicImage> {
    let bad =
        |e: &dyn std::fmt::Display| Error::Invalid(format!("{origin}: not a readable {what}: {e}"));
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| bad(&e))?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    limits.max_alloc = Some(MAX_DECODE_BYTES);
    reader.limits(limits);
    reader.decode().map_err(|e| bad(&e))
}
