//! TFRecord framing: each record is a little-endian u64 length, the masked CRC32C of those 8
//! bytes, the data, and the masked CRC32C of the data. Masking is TensorFlow's:
//! `((crc >> 15) | (crc << 17)) + 0xa282ead8`. Every check names the file, the record index and
//! its byte offset.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use crate::error::{Error, Result};

/// Where one record's data lies in its file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecordSpan {
    /// Byte offset of the data.
    pub offset: u64,
    /// Data length.
    pub len: u64,
    /// The data's masked CRC32C, as the file records it.
    pub data_crc: u32,
}

/// TensorFlow's CRC mask.
pub fn masked_crc(bytes: &[u8]) -> u32 {
    let crc = crc32c::crc32c(bytes);
    (crc.rotate_right(15)).wrapping_add(0xa282_ead8)
}

/// The records of the TFRecord file `path` read through `file`, checking every length CRC and
/// that each record fits in the file; data CRCs are checked by [`check_data`] when a record is
/// read. Reads 16 bytes per record.
pub fn index_records<R: Read + Seek>(path: &Path, file: &mut R) -> Result<Vec<RecordSpan>> {
    let io = |e: std::io::Error| Error::io(path, e);
    let file_len = file.seek(SeekFrom::End(0)).map_err(io)?;
    let mut spans = Vec::new();
    let mut at = 0u64;
    while at < file_len {
        let bad = |what: String| {
            Error::bad_file(path, format!("record {} at byte {at}: {what}", spans.len()))
        };
        if file_len - at < 12 {
            return Err(bad(format!(
                "truncated header ({} of 12 bytes)",
                file_len - at
            )));
        }
        let mut header = [0u8; 12];
        file.seek(SeekFrom::Start(at)).map_err(io)?;
        file.read_exact(&mut header).map_err(io)?;
        let len = u64::from_le_bytes(header[..8].try_into().expect("8 bytes"));
        let len_crc = u32::from_le_bytes(header[8..12].try_into().expect("4 bytes"));
        if masked_crc(&header[..8]) != len_crc {
            return Err(bad(
                "length CRC mismatch (not a TFRecord file, or corrupt)".into()
            ));
        }
        let data = at + 12;
        let remain = (file_len - data).saturating_sub(4);
        if len > remain {
            return Err(bad(format!(
                "truncated: claims {len} data bytes, {remain} remain"
            )));
        }
        let mut crc = [0u8; 4];
        file.seek(SeekFrom::Start(data + len)).map_err(io)?;
        file.read_exact(&mut crc).map_err(io)?;
        spans.push(RecordSpan {
            offset: data,
            len,
            data_crc: u32::from_le_bytes(crc),
        });
        at = data + len + 4;
    }
    Ok(spans)
}

/// Checks the data of record `index` against its CRC.
pub fn check_data(path: &Path, index: usize, span: RecordSpan, data: &[u8]) -> Result<()> {
    if masked_crc(data) != span.data_crc {
        return Err(Error::bad_file(
            path,
            format!(
                "record {index} at byte {}: data CRC mismatch (corrupt record)",
                span.offset - 12
            ),
        ));
    }
    Ok(())
}

/// Reads record `index` (at `span`) through `file` and checks its CRC.
pub fn read_record<R: Read + Seek>(
    path: &Path,
    file: &mut R,
    index: usize,
    span: RecordSpan,
) -> Result<Vec<u8>> {
    let io = |e: std::io::Error| Error::io(path, e);
    let mut data = vec![0u8; span.len as usize];
    file.seek(SeekFrom::Start(span.offset)).map_err(io)?;
    file.read_exact(&mut data).map_err(io)?;
    check_data(path, index, span, &data)?;
    Ok(data)
}

/// Writes `records` as a TFRecord file's bytes.
pub fn encode_records<'a>(records: impl IntoIterator<Item = &'a [u8]>) -> Vec<u8> {
    let mut out = Vec::new();
    for r in records {
        let len = (r.len() as u64).to_le_bytes();
        out.extend_from_slice(&len);
        out.extend_from_slice(&masked_crc(&len).to_le_bytes());
        out.extend_from_slice(r);
        out.extend_from_slice(&masked_crc(r).to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masked_crc_matches_tensorflow_for_known_inputs() {
        // CRC32C("123456789") = 0xe3069283 (RFC 3720 check value), masked by TensorFlow's rule.
        let crc = crc32c::crc32c(b"123456789");
        assert_eq!(crc, 0xe306_9283);
        assert_eq!(
            masked_crc(b"123456789"),
            crc.rotate_right(15).wrapping_add(0xa282_ead8)
        );
    }

    #[test]
    fn records_round_trip_and_damage_is_named() {
        use std::io::Cursor;
        let p = Path::new("seg.tfrecord");
        let bytes = encode_records([b"first".as_slice(), b"".as_slice(), b"third one".as_slice()]);
        let spans = index_records(p, &mut Cursor::new(&bytes)).unwrap();
        assert_eq!(spans.len(), 3);
        let data: Vec<Vec<u8>> = spans
            .iter()
            .enumerate()
            .map(|(i, s)| read_record(p, &mut Cursor::new(&bytes), i, *s).unwrap())
            .collect();
        assert_eq!(data, [b"first".to_vec(), Vec::new(), b"third one".to_vec()]);
        // A flipped data byte fails that record only.
        let mut flipped = bytes.clone();
        flipped[12] ^= 1;
        let spans = index_records(p, &mut Cursor::new(&flipped)).unwrap();
        let err = read_record(p, &mut Cursor::new(&flipped), 0, spans[0])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("seg.tfrecord") && err.contains("record 0") && err.contains("data CRC"),
            "{err}"
        );
        assert!(read_record(p, &mut Cursor::new(&flipped), 1, spans[1]).is_ok());
        // Truncation and a bad length CRC are named with the record and offset.
        let cut = &bytes[..bytes.len() - 3];
        let err = index_records(p, &mut Cursor::new(cut))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("record 2") && err.contains("truncated"),
            "{err}"
        );
        let mut bad_len = bytes.clone();
        bad_len[8] ^= 0xff;
        let err = index_records(p, &mut Cursor::new(&bad_len))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("record 0 at byte 0") && err.contains("length CRC"),
            "{err}"
        );
    }
}
