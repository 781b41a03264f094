//! One Waymo segment file: its records indexed on open (16 bytes read per record), each frame
//! read, CRC-checked and decoded only when asked for, so a 1 GB segment costs its index until
//! frames are used.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use prost::Message;

use super::proto::Frame;
use super::tfrecord::{RecordSpan, index_records, read_record};
use crate::error::{Error, Result};

/// An open segment.
pub struct WaymoSegment {
    path: PathBuf,
    file: Mutex<File>,
    records: Vec<RecordSpan>,
    /// The frame [`WaymoSegment::frame_shared`] decoded last: a keyframe's five camera images
    /// come from one decode.
    last: Mutex<Option<(usize, Arc<Frame>)>>,
}

impl WaymoSegment {
    /// Opens `path` and indexes its records.
    pub fn open(path: impl AsRef<Path>) -> Result<WaymoSegment> {
        let path = path.as_ref().to_path_buf();
        let mut file = File::open(&path).map_err(|e| Error::io(&path, e))?;
        let records = index_records(&path, &mut file)?;
        if records.is_empty() {
            return Err(Error::bad_file(&path, "no records: an empty segment"));
        }
        Ok(WaymoSegment {
            path,
            file: Mutex::new(file),
            records,
            last: Mutex::new(None),
        })
    }

    /// The segment file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Frames in the segment.
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// Whether it has no frames (never, once open).
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// Frame `index`, decoded once for consecutive asks of the same frame (the last frame
    /// asked for is kept, no more).
    pub fn frame_shared(&self, index: usize) -> Result<Arc<Frame>> {
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((i, frame)) = last.as_ref()
            && *i == index
        {
            return Ok(frame.clone());
        }
        let frame = Arc::new(self.frame(index)?);
        *last = Some((index, frame.clone()));
        Ok(frame)
    }

    /// Reads and decodes frame `index`.
    pub fn frame(&self, index: usize) -> Result<Frame> {
        let span = *self.records.get(index).ok_or_else(|| {
            Error::Invalid(format!(
                "{}: no frame {index} (the segment has {})",
                self.path.display(),
                self.records.len()
            ))
        })?;
        let data = {
            let mut file = self.file.lock().unwrap_or_else(|p| p.into_inner());
            read_record(&self.path, &mut *file, index, span)?
        };
        Frame::decode(bytes::Bytes::from(data)).map_err(|e| {
            Error::bad_file(
                &self.path,
                format!("record {index}: not a Frame protocol buffer: {e}"),
            )
        })
    }
}
