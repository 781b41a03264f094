//! The `.npy` array format (numpy's `format.py`, versions 1.0-3.0): header parsing with exact
//! validation of dtype, byte order, memory order and shape, and writing in numpy's own layout.

/// Element types we read. Byte order is normalised to little-endian on load.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DType {
    /// `|b1`
    Bool,
    /// `|u1`
    U8,
    /// `|i1`
    I8,
    /// `u2`
    U16,
    /// `i2`
    I16,
    /// `u4`
    U32,
    /// `i4`
    I32,
    /// `u8`
    U64,
    /// `i8`
    I64,
    /// `f4`
    F32,
    /// `f8`
    F64,
}

impl DType {
    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            DType::Bool | DType::U8 | DType::I8 => 1,
            DType::U16 | DType::I16 => 2,
            DType::U32 | DType::I32 | DType::F32 => 4,
            DType::U64 | DType::I64 | DType::F64 => 8,
        }
    }

    /// numpy's name of the type (`uint8`, `float64`, ...).
    pub fn numpy_name(self) -> &'static str {
        match self {
            DType::Bool => "bool",
            DType::U8 => "uint8",
            DType::I8 => "int8",
            DType::U16 => "uint16",
            DType::I16 => "int16",
            DType::U32 => "uint32",
            DType::I32 => "int32",
            DType::U64 => "uint64",
            DType::I64 => "int64",
            DType::F32 => "float32",
            DType::F64 => "float64",
        }
    }

    /// The little-endian `descr` string numpy writes.
    fn descr(self) -> &'static str {
        match self {
            DType::Bool => "|b1",
            DType::U8 => "|u1",
            DType::I8 => "|i1",
            DType::U16 => "<u2",
            DType::I16 => "<i2",
            DType::U32 => "<u4",
            DType::I32 => "<i4",
            DType::U64 => "<u8",
            DType::I64 => "<i8",
            DType::F32 => "<f4",
            DType::F64 => "<f8",
        }
    }

    fn parse(descr: &str) -> Result<(DType, bool), String> {
        let (order, code) = descr.split_at(descr.len().min(1));
        let big = match order {
            "<" | "|" | "=" => false,
            ">" => true,
            _ => return Err(format!("unsupported dtype '{descr}'")),
        };
        let t = match code {
            "b1" => DType::Bool,
            "u1" => DType::U8,
            "i1" => DType::I8,
            "u2" => DType::U16,
            "i2" => DType::I16,
            "u4" => DType::U32,
            "i4" => DType::I32,
            "u8" => DType::U64,
            "i8" => DType::I64,
            "f4" => DType::F32,
            "f8" => DType::F64,
            _ => return Err(format!("unsupported dtype '{descr}'")),
        };
        Ok((t, big))
    }

    /// Whether the type holds integers (or booleans).
    pub fn is_integer(self) -> bool {
        !matches!(self, DType::F32 | DType::F64)
    }
}

/// The header of a `.npy` file: what the data bytes after it must be.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Header {
    /// Element type.
    pub dtype: DType,
    /// Stored big-endian (normalised on load).
    pub big_endian: bool,
    /// Array shape.
    pub shape: Vec<usize>,
    /// Where the data starts (magic, version, length and header text before it).
    pub data_offset: usize,
    /// Data bytes the shape and dtype need.
    pub data_bytes: usize,
}

impl Header {
    /// Parses the header at the start of `raw`, which may hold only a prefix of the file:
    /// `Ok(None)` when the prefix ends inside the header. Rejects bad magic, unknown versions
    /// and dtypes, Fortran order and shapes whose size overflows.
    pub fn parse(raw: &[u8]) -> Result<Option<Header>, String> {
        match Header::parse_in_any_order(raw)? {
            Some((header, false)) => Ok(Some(header)),
            Some((header, true)) => Err(format!(
                "array of shape {} is stored in Fortran order; Occ3D files are C order \
                 (save with np.ascontiguousarray)",
                shape_str(&header.shape)
            )),
            None => Ok(None),
        }
    }

    /// [`Header::parse`] that also accepts Fortran order, and says whether the array is stored
    /// in it.
    pub fn parse_in_any_order(raw: &[u8]) -> Result<Option<(Header, bool)>, String> {
        if raw.len() >= 6 && raw[..6] != MAGIC[..] {
            return Err("not a .npy array (bad magic)".into());
        }
        if raw.len() < 10 {
            return Ok(None);
        }
        let (header_len, start) = match raw[6] {
            1 => (u16::from_le_bytes([raw[8], raw[9]]) as usize, 10),
            2 | 3 => {
                if raw.len() < 12 {
                    return Ok(None);
                }
                (
                    u32::from_le_bytes([raw[8], raw[9], raw[10], raw[11]]) as usize,
                    12,
                )
            }
            v => return Err(format!("unsupported .npy version {v}")),
        };
        let end = start + header_len;
        if raw.len() < end {
            return Ok(None);
        }
        let text = std::str::from_utf8(&raw[start..end])
            .map_err(|_| "the .npy header is not text".to_string())?;
        let dict = HeaderDict::parse(text)?;
        let (dtype, big_endian) = DType::parse(&dict.descr)?;
        let data_bytes = dict
            .shape
            .iter()
            .try_fold(dtype.size(), |a, &d| a.checked_mul(d))
            .filter(|&b| b.checked_add(end).is_some())
            .ok_or("array shape overflows")?;
        Ok(Some((
            Header {
                dtype,
                big_endian,
                shape: dict.shape,
                data_offset: end,
                data_bytes,
            },
            dict.fortran_order,
        )))
    }

    /// The whole file's length: header and data.
    pub fn file_len(&self) -> usize {
        self.data_offset + self.data_bytes
    }
}

/// A parsed `.npy` array: little-endian C-order element bytes, its type and shape.
#[derive(Clone, Debug)]
pub struct NpyArray {
    /// Element type.
    pub dtype: DType,
    /// Shape, outermost first.
    pub shape: Vec<usize>,
    raw: Vec<u8>,
    offset: usize,
}

const MAGIC: &[u8] = b"\x93NUMPY";

impl PartialEq for NpyArray {
    fn eq(&self, other: &Self) -> bool {
        self.dtype == other.dtype && self.shape == other.shape && self.data() == other.data()
    }
}

impl NpyArray {
    /// An array from little-endian C-order element bytes.
    pub fn new(dtype: DType, shape: Vec<usize>, data: Vec<u8>) -> Result<NpyArray, String> {
        let n: usize = shape.iter().product();
        if n * dtype.size() != data.len() {
            return Err(format!(
                "{} bytes do not hold a {} array of shape {}",
                data.len(),
                dtype.numpy_name(),
                shape_str(&shape)
            ));
        }
        Ok(NpyArray {
            dtype,
            shape,
            raw: data,
            offset: 0,
        })
    }

    /// Parses a whole `.npy` file. Rejects Fortran order, unknown dtypes and size mismatches.
    pub fn parse(raw: Vec<u8>) -> Result<NpyArray, String> {
        let header = Header::parse(&raw)?.ok_or("truncated .npy header")?;
        NpyArray::with_header(raw, header)
    }

    /// [`NpyArray::parse`] of a 1-D or 2-D array that may be stored in Fortran order (numpy
    /// writes one when the array was built by stacking columns), brought to C order.
    pub fn parse_rows(raw: Vec<u8>) -> Result<NpyArray, String> {
        let (header, fortran) = Header::parse_in_any_order(&raw)?.ok_or("truncated .npy header")?;
        let mut array = NpyArray::with_header(raw, header)?;
        if let (true, &[rows, columns]) = (fortran, &array.shape[..]) {
            let size = array.dtype.size();
            let stored = array.data().to_vec();
            let data = array.data_mut();
            for r in 0..rows {
                for c in 0..columns {
                    let (to, from) = ((r * columns + c) * size, (c * rows + r) * size);
                    data[to..to + size].copy_from_slice(&stored[from..from + size]);
                }
            }
        } else if fortran && array.shape.len() > 2 {
            return Err(format!(
                "array of shape {} is stored in Fortran order; save it with np.ascontiguousarray",
                shape_str(&array.shape)
            ));
        }
        Ok(array)
    }

    /// The array of a whole file `raw` whose header is `header`.
    fn with_header(mut raw: Vec<u8>, header: Header) -> Result<NpyArray, String> {
        let (dtype, big_endian, end) = (header.dtype, header.big_endian, header.data_offset);
        if raw.len() - end != header.data_bytes {
            return Err(format!(
                "{} array of shape {} needs {} data bytes but the entry holds {} \
                 (truncated or corrupt)",
                dtype.numpy_name(),
                shape_str(&header.shape),
                header.data_bytes,
                raw.len() - end
            ));
        }
        if big_endian && dtype.size() > 1 {
            for chunk in raw[end..].chunks_exact_mut(dtype.size()) {
                chunk.reverse();
            }
        }
        Ok(NpyArray {
            dtype,
            shape: header.shape,
            raw,
            offset: end,
        })
    }

    /// Element bytes, little-endian, C order.
    pub fn data(&self) -> &[u8] {
        &self.raw[self.offset..]
    }

    /// Element bytes, mutable.
    pub fn data_mut(&mut self) -> &mut [u8] {
        &mut self.raw[self.offset..]
    }

    /// Takes the element bytes out.
    pub fn into_data(mut self) -> Vec<u8> {
        self.raw.drain(..self.offset);
        self.raw
    }

    /// Gives the whole buffer back (header included) for reuse by the next read.
    pub fn into_buffer(self) -> Vec<u8> {
        self.raw
    }

    /// Converts every element to one byte with `f` (given the element's little-endian bytes),
    /// in place, and makes this a `uint8` array of the same shape.
    pub fn into_u8_with(mut self, f: impl Fn(&[u8]) -> u8) -> NpyArray {
        let size = self.dtype.size();
        let n = self.len();
        let o = self.offset;
        for i in 0..n {
            // Element i is read before byte o + i is written, and o + i <= o + i * size.
            let v = f(&self.raw[o + i * size..o + (i + 1) * size]);
            self.raw[o + i] = v;
        }
        self.raw.truncate(o + n);
        self.dtype = DType::U8;
        self
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// Whether the array has no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The `.npy` file bytes, header laid out as numpy writes it (v1.0, padded to 64 bytes).
    pub fn to_npy_bytes(&self) -> Vec<u8> {
        let shape = shape_str(&self.shape);
        let mut header = format!(
            "{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}",
            self.dtype.descr()
        );
        let unpadded = MAGIC.len() + 4 + header.len() + 1;
        header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
        header.push('\n');
        let mut out = Vec::with_capacity(10 + header.len() + self.data().len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(self.data());
        out
    }

    /// Values as `f64` (any numeric dtype).
    pub fn to_f64_vec(&self) -> Vec<f64> {
        let d = self.data();
        let s = self.dtype.size();
        (0..self.len())
            .map(|i| element_f64(self.dtype, &d[i * s..i * s + s]))
            .collect()
    }

    /// Values as `i64`; `None` for float arrays.
    pub fn to_i64_vec(&self) -> Option<Vec<i64>> {
        if !self.dtype.is_integer() {
            return None;
        }
        let s = self.dtype.size();
        Some(
            self.data()
                .chunks_exact(s)
                .map(|b| element_i64(self.dtype, b))
                .collect(),
        )
    }
}

/// One little-endian element as `i64` (floats truncated toward zero).
pub fn element_i64(dtype: DType, b: &[u8]) -> i64 {
    match dtype {
        DType::Bool | DType::U8 => b[0] as i64,
        DType::I8 => b[0] as i8 as i64,
        DType::U16 => u16::from_le_bytes([b[0], b[1]]) as i64,
        DType::I16 => i16::from_le_bytes([b[0], b[1]]) as i64,
        DType::U32 => u32::from_le_bytes(b.try_into().unwrap()) as i64,
        DType::I32 => i32::from_le_bytes(b.try_into().unwrap()) as i64,
        DType::U64 => u64::from_le_bytes(b.try_into().unwrap()).min(i64::MAX as u64) as i64,
        DType::I64 => i64::from_le_bytes(b.try_into().unwrap()),
        DType::F32 | DType::F64 => element_f64(dtype, b) as i64,
    }
}

/// One little-endian element as `f64` (any numeric dtype).
pub fn element_f64(dtype: DType, b: &[u8]) -> f64 {
    match dtype {
        DType::F32 => f32::from_le_bytes(b.try_into().unwrap()) as f64,
        DType::F64 => f64::from_le_bytes(b.try_into().unwrap()),
        DType::U64 => u64::from_le_bytes(b.try_into().unwrap()) as f64,
        _ => element_i64(dtype, b) as f64,
    }
}

/// `(200, 200, 16)` as numpy prints it.
pub fn shape_str(shape: &[usize]) -> String {
    match shape.len() {
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The three keys of a `.npy` header dictionary.
struct HeaderDict {
    descr: String,
    fortran_order: bool,
    shape: Vec<usize>,
}

impl HeaderDict {
    /// Parses the Python dict literal numpy writes, e.g.
    /// `{'descr': '|u1', 'fortran_order': False, 'shape': (200, 200, 16), }`.
    fn parse(text: &str) -> Result<HeaderDict, String> {
        let bad = || format!("malformed .npy header {:?}", text.trim());
        let body = text
            .trim()
            .strip_prefix('{')
            .and_then(|t| t.strip_suffix('}'))
            .ok_or_else(bad)?;
        let mut descr = None;
        let mut fortran = None;
        let mut shape = None;
        let mut rest = body.trim_start();
        while !rest.is_empty() {
            let quote = rest.chars().next().ok_or_else(bad)?;
            if quote != '\'' && quote != '"' {
                return Err(bad());
            }
            let close = rest[1..].find(quote).ok_or_else(bad)? + 1;
            let key = &rest[1..close];
            rest = rest[close + 1..]
                .trim_start()
                .strip_prefix(':')
                .ok_or_else(bad)?
                .trim_start();
            let value_end = if rest.starts_with('(') {
                rest.find(')').ok_or_else(bad)? + 1
            } else if rest.starts_with('\'') || rest.starts_with('"') {
                let q = rest.chars().next().unwrap();
                rest[1..].find(q).ok_or_else(bad)? + 2
            } else {
                rest.find(',').unwrap_or(rest.len())
            };
            let value = rest[..value_end].trim();
            match key {
                "descr" => descr = Some(value.trim_matches(['\'', '"']).to_string()),
                "fortran_order" => {
                    fortran = Some(match value {
                        "True" => true,
                        "False" => false,
                        _ => return Err(bad()),
                    })
                }
                "shape" => {
                    let inner = value
                        .strip_prefix('(')
                        .and_then(|v| v.strip_suffix(')'))
                        .ok_or_else(bad)?;
                    let dims = inner
                        .split(',')
                        .map(str::trim)
                        .filter(|s| !s.is_empty())
                        .map(|s| s.trim_end_matches('L').parse::<usize>())
                        .collect::<Result<Vec<_>, _>>()
                        .map_err(|_| bad())?;
                    shape = Some(dims);
                }
                _ => {}
            }
            rest = rest[value_end..].trim_start();
            rest = rest.strip_prefix(',').unwrap_or(rest).trim_start();
        }
        match (descr, fortran, shape) {
            (Some(descr), Some(fortran_order), Some(shape)) => Ok(HeaderDict {
                descr,
                fortran_order,
                shape,
            }),
            _ => Err(bad()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn npy(header: &str, data: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn round_trips_and_pads_like_numpy() {
        let a = NpyArray::new(DType::U8, vec![2, 3, 4], (0..24).collect()).unwrap();
        let bytes = a.to_npy_bytes();
        // numpy pads magic + header to a multiple of 64 bytes.
        let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + header_len) % 64, 0);
        assert_eq!(NpyArray::parse(bytes).unwrap(), a);
    }

    #[test]
    fn rejects_fortran_order_and_short_data() {
        let h = "{'descr': '|u1', 'fortran_order': True, 'shape': (2, 2), }\n";
        let e = NpyArray::parse(npy(h, &[0; 4])).unwrap_err();
        assert!(e.contains("Fortran"), "{e}");
        let h = "{'descr': '|u1', 'fortran_order': False, 'shape': (2, 2), }\n";
        let e = NpyArray::parse(npy(h, &[0; 3])).unwrap_err();
        assert!(e.contains("truncated"), "{e}");
        let h = "{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }\n";
        assert!(NpyArray::parse(npy(h, &[0; 16])).is_err());
    }

    #[test]
    fn big_endian_is_normalised() {
        let h = "{'descr': '>u2', 'fortran_order': False, 'shape': (2,), }\n";
        let a = NpyArray::parse(npy(h, &[0, 1, 1, 0])).unwrap();
        assert_eq!(a.to_i64_vec().unwrap(), vec![1, 256]);
    }

    #[test]
    fn scalar_and_1d_shapes() {
        let h = "{'descr': '<f8', 'shape': (), 'fortran_order': False}";
        let a = NpyArray::parse(npy(h, &2.5f64.to_le_bytes())).unwrap();
        assert_eq!(a.shape, Vec::<usize>::new());
        assert_eq!(a.to_f64_vec(), vec![2.5]);
        assert_eq!(shape_str(&[5]), "(5,)");
    }
}
