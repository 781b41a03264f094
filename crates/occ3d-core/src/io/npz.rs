//! `.npz` archives (numpy `savez` / `savez_compressed`: a zip of `.npy` entries) read key by key,
//! so that a caller inflates only the arrays it needs, and written atomically.

use std::io::{Cursor, Read, Write};
use std::path::{Path, PathBuf};

use super::npy::{Header, NpyArray};

/// Deflate's largest possible expansion: 258 bytes from one 2-bit code of a length-258 match
/// copy, i.e. about 1032 output bytes per input byte.
const MAX_DEFLATE_RATIO: u64 = 1032;

/// The longest `.npy` header accepted (numpy writes about 128 bytes; version 2 allows 4 GB).
const MAX_NPY_HEADER: usize = 64 * 1024;
use crate::error::{Error, Result};

/// An opened `.npz` archive. The file is read into memory once; entries inflate on demand. A
/// clone shares the bytes, so that clones inflate different entries on different threads.
#[derive(Clone)]
pub struct NpzReader {
    path: PathBuf,
    /// Length of the file, the bound of every size its entries claim.
    len: u64,
    archive: zip::ZipArchive<Cursor<SharedBytes>>,
}

/// File bytes shared between clones of a reader.
#[derive(Clone)]
struct SharedBytes(std::sync::Arc<Vec<u8>>);

impl AsRef<[u8]> for SharedBytes {
    fn as_ref(&self) -> &[u8] {
        &self.0
    }
}

impl NpzReader {
    /// Opens `path`. Fails with a message naming the file when it is missing or not a zip.
    pub fn open(path: impl AsRef<Path>) -> Result<NpzReader> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        NpzReader::from_bytes(path, bytes)
    }

    /// Reads an archive held in memory; `path` is used in messages.
    pub fn from_bytes(path: impl AsRef<Path>, bytes: Vec<u8>) -> Result<NpzReader> {
        let path = path.as_ref().to_path_buf();
        if bytes.is_empty() {
            return Err(Error::bad_file(&path, "file is empty, not an npz archive"));
        }
        let len = bytes.len() as u64;
        let bytes = SharedBytes(std::sync::Arc::new(bytes));
        let archive = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| {
            Error::bad_file(
                &path,
                format!("not a readable npz archive (truncated or corrupt zip: {e})"),
            )
        })?;
        Ok(NpzReader { path, len, archive })
    }

    /// The file this archive came from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Array names (entry names without `.npy`), sorted.
    pub fn keys(&self) -> Vec<String> {
        let mut keys: Vec<String> = self
            .archive
            .file_names()
            .filter_map(|n| n.ok())
            .map(|n| n.strip_suffix(".npy").unwrap_or(&n).to_string())
            .collect();
        keys.sort();
        keys
    }

    /// Whether the archive holds array `key`.
    pub fn contains(&self, key: &str) -> bool {
        self.archive.index_for_name(&format!("{key}.npy")).is_some()
    }

    /// Inflates and parses array `key`.
    pub fn read(&mut self, key: &str) -> Result<NpyArray> {
        self.read_reusing(key, Vec::new())
    }

    /// [`NpzReader::read`] into `buffer`'s allocation (see [`NpyArray::into_buffer`]), so that
    /// loops over many files allocate nothing per array.
    pub fn read_reusing(&mut self, key: &str, buffer: Vec<u8>) -> Result<NpyArray> {
        if !self.contains(key) {
            return Err(Error::bad_file(
                &self.path,
                format!(
                    "missing array '{key}' (the archive holds: {})",
                    self.keys().join(", ")
                ),
            ));
        }
        let raw = self
            .inflate(&format!("{key}.npy"), buffer)
            .map_err(|e| Error::bad_file(&self.path, format!("array '{key}' is corrupt ({e})")))?;
        NpyArray::parse(raw).map_err(|m| Error::bad_file(&self.path, format!("array '{key}': {m}")))
    }

    /// The uncompressed bytes of entry `name`: deflated entries are inflated in one call into a
    /// buffer of the recorded size and checked against the recorded CRC-32.
    ///
    /// Nothing is allocated from a size the archive claims before it is checked: the compressed
    /// size against the file, the uncompressed size against deflate's maximum ratio, and both
    /// against the length the entry's own `.npy` header needs (read from the first inflated
    /// bytes). A lying or bomb archive fails after a few kilobytes of work.
    fn inflate(&mut self, name: &str, mut out: Vec<u8>) -> Result<Vec<u8>, String> {
        let needed = self.npy_len(name)?;
        let archive_len = self.len;
        let mut entry = self
            .archive
            .by_name_raw(name.as_bytes())
            .map_err(|e| e.to_string())?;
        let (size, compressed, crc) = (entry.size(), entry.compressed_size(), entry.crc32());
        if compressed > archive_len {
            return Err(format!(
                "the archive claims {compressed} compressed bytes, more than its {archive_len}"
            ));
        }
        if size != needed as u64 {
            return Err(format!(
                "the archive records {size} bytes but the .npy header needs {needed}"
            ));
        }
        let method = entry.compression();
        let size = size as usize;
        let data = match method {
            zip::CompressionMethod::Stored => {
                if compressed != size as u64 {
                    return Err(format!(
                        "stored entry of {size} bytes claims {compressed} stored bytes"
                    ));
                }
                out.clear();
                out.reserve(size);
                entry.read_to_end(&mut out).map_err(|e| e.to_string())?;
                out
            }
            zip::CompressionMethod::Deflated => {
                if size as u64 > compressed.saturating_mul(MAX_DEFLATE_RATIO) + 1024 {
                    return Err(format!(
                        "{compressed} compressed bytes cannot inflate to the {size} recorded \
                         (deflate's limit is {MAX_DEFLATE_RATIO}:1)"
                    ));
                }
                let mut stored = Vec::with_capacity(compressed as usize);
                entry.read_to_end(&mut stored).map_err(|e| e.to_string())?;
                out.clear();
                out.resize(size, 0);
                let n = libdeflater::Decompressor::new()
                    .deflate_decompress(&stored, &mut out)
                    .map_err(|e| format!("inflate failed: {e:?}"))?;
                if n != size {
                    return Err(format!("inflated to {n} bytes, the archive records {size}"));
                }
                out
            }
            other => return Err(format!("unsupported zip compression {other:?}")),
        };
        if data.len() != size {
            return Err(format!(
                "holds {} bytes, the archive records {size}",
                data.len()
            ));
        }
        if libdeflater::crc32(&data) != crc {
            return Err("CRC-32 mismatch".into());
        }
        Ok(data)
    }

    /// The length entry `name` must have, from its `.npy` header.
    fn npy_len(&mut self, name: &str) -> Result<usize, String> {
        Ok(self.npy_header(name)?.file_len())
    }

    /// The shape of array `key`, from its header alone.
    pub fn shape(&mut self, key: &str) -> Result<Vec<usize>> {
        self.header(key).map(|h| h.shape)
    }

    /// The `.npy` header of array `key` (dtype and shape), without inflating its data.
    pub fn header(&mut self, key: &str) -> Result<Header> {
        self.npy_header(&format!("{key}.npy"))
            .map_err(|e| Error::bad_file(&self.path, format!("array '{key}': {e}")))
    }

    /// The `.npy` header of entry `name`: the entry is inflated by streaming only until the
    /// header is complete (at most [`MAX_NPY_HEADER`] bytes).
    fn npy_header(&mut self, name: &str) -> Result<Header, String> {
        let entry = self.archive.by_name(name).map_err(|e| e.to_string())?;
        let mut prefix = Vec::with_capacity(256);
        let mut reader = entry.take(MAX_NPY_HEADER as u64);
        let mut chunk = [0u8; 256];
        loop {
            let n = reader.read(&mut chunk).map_err(|e| e.to_string())?;
            prefix.extend_from_slice(&chunk[..n]);
            if let Some(h) = Header::parse(&prefix)? {
                return Ok(h);
            }
            if n == 0 {
                return Err(if prefix.len() >= MAX_NPY_HEADER {
                    format!("the .npy header is longer than {MAX_NPY_HEADER} bytes")
                } else {
                    "truncated .npy header".into()
                });
            }
        }
    }

    /// Reads `key` when present.
    pub fn read_optional(&mut self, key: &str) -> Result<Option<NpyArray>> {
        if self.contains(key) {
            self.read(key).map(Some)
        } else {
            Ok(None)
        }
    }

    /// Error naming this archive.
    pub fn error(&self, message: impl Into<String>) -> Error {
        Error::bad_file(&self.path, message)
    }
}

/// The bytes of a compressed `.npz` archive (`np.savez_compressed` layout) holding `arrays`.
pub fn npz_bytes(arrays: &[(&str, &NpyArray)]) -> std::io::Result<Vec<u8>> {
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .large_file(false);
    for (key, array) in arrays {
        let bytes = array.to_npy_bytes();
        let opts = options.large_file(bytes.len() as u64 >= u32::MAX as u64);
        zip.start_file(format!("{key}.npy"), opts)
            .map_err(std::io::Error::other)?;
        zip.write_all(&bytes)?;
    }
    Ok(zip.finish().map_err(std::io::Error::other)?.into_inner())
}

/// Writes a compressed `.npz` at `path` atomically (see [`write_atomic`]).
pub fn write_npz(path: impl AsRef<Path>, arrays: &[(&str, &NpyArray)]) -> Result<()> {
    let path = path.as_ref();
    let bytes = npz_bytes(arrays).map_err(|e| Error::io(path, e))?;
    write_atomic(path, &bytes)
}

/// The points of [`write_atomic`] where a test can make the process die, named by the
/// `OCC3D_STUDIO_CRASH_AT` environment variable: half the temporary file written, the whole of
/// it written and fsynced, and the rename done. The process aborts there as a kill would (no
/// clean-up runs), so the crash-safety tests need no timing.
const CRASH_POINTS: [&str; 3] = ["partial-write", "before-rename", "after-rename"];

fn crash_point(name: &str) {
    debug_assert!(CRASH_POINTS.contains(&name));
    if std::env::var_os("OCC3D_STUDIO_CRASH_AT").is_some_and(|v| v == name) {
        std::process::abort();
    }
}

/// Writes `bytes` to `path` so that `path` always holds either its old content or all of the new:
/// a temporary file in the same folder is written and fsynced, then renamed over `path`, and the
/// folder is fsynced.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| Error::Invalid(format!("{}: not a file path", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        let (head, tail) = bytes.split_at(bytes.len() / 2);
        f.write_all(head)?;
        super::write_faults::check(path)?;
        crash_point("partial-write");
        f.write_all(tail)?;
        f.sync_all()?;
        drop(f);
        crash_point("before-rename");
        std::fs::rename(&tmp, path)?;
        crash_point("after-rename");
        if let Ok(d) = std::fs::File::open(&dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}
