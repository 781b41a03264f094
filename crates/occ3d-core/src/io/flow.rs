//! The per-voxel flow array as OpenOcc v2 lays it out and Occ3D labels written with flow carry
//! it: `flow`, float32 or float64 of shape (X, Y, Z, 2), `[vx, vy]` in m/s, every value finite.

use super::npy::{DType, NpyArray, element_f64, shape_str};
use super::npz::NpzReader;
use crate::error::Result;
use crate::label::check_flow;

/// The key of the flow array.
pub const FLOW_KEY: &str = "flow";

/// Reads the `flow` array of `npz` for a grid of `dims`.
pub fn read_flow(npz: &mut NpzReader, dims: [usize; 3]) -> Result<Vec<[f32; 2]>> {
    let flow = npz.read(FLOW_KEY)?;
    let want = [dims[0], dims[1], dims[2], 2];
    if !matches!(flow.dtype, DType::F32 | DType::F64) || flow.shape != want {
        return Err(npz.error(format!(
            "'flow' is {} of shape {}, expected float32 or float64 of shape {}",
            flow.dtype.numpy_name(),
            shape_str(&flow.shape),
            shape_str(&want)
        )));
    }
    let size = flow.dtype.size();
    let values: Vec<[f32; 2]> = flow
        .data()
        .chunks_exact(2 * size)
        .map(|b| [0, 1].map(|k| element_f64(flow.dtype, &b[k * size..(k + 1) * size]) as f32))
        .collect();
    check_flow(&values, dims).map_err(|m| npz.error(m))?;
    Ok(values)
}

/// The float32 `flow` array of a grid of `dims`: `flow`, or zero everywhere when `None`.
pub fn flow_array(dims: [usize; 3], flow: Option<&[[f32; 2]]>) -> NpyArray {
    let n = dims.iter().product::<usize>();
    let bytes: Vec<u8> = match flow {
        Some(flow) => flow
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect(),
        None => vec![0; n * 8],
    };
    NpyArray::new(DType::F32, vec![dims[0], dims[1], dims[2], 2], bytes).expect("grid-sized")
}
