//! A dense array of class ids in an npz (OpenOcc v2's `semantics`, UniOcc's `occ_label`): any
//! integer dtype, the grid's shape, every id one of the taxonomy's.

use crate::error::Result;
use crate::grid::{Dense3, unflat};
use crate::io::npy::{element_i64, shape_str};
use crate::io::npz::NpzReader;
use crate::taxonomy::Taxonomy;

/// Array `key` of `npz` as class ids of `taxonomy` shaped `dims`.
pub fn read(
    npz: &mut NpzReader,
    key: &str,
    dims: [usize; 3],
    taxonomy: &Taxonomy,
) -> Result<Dense3<u8>> {
    let array = npz.read(key)?;
    if !array.dtype.is_integer() || array.shape != dims {
        return Err(npz.error(format!(
            "'{key}' is {} of shape {}, expected an integer array of shape {}",
            array.dtype.numpy_name(),
            shape_str(&array.shape),
            shape_str(&dims)
        )));
    }
    let last = i64::from(taxonomy.free_id());
    let size = array.dtype.size();
    let mut ids = Vec::with_capacity(array.len());
    for (f, b) in array.data().chunks_exact(size).enumerate() {
        let v = element_i64(array.dtype, b);
        if !(0..=last).contains(&v) {
            return Err(npz.error(format!(
                "'{key}' has class id {v} at voxel {:?}; {} ids are 0..{last}",
                unflat(dims, f),
                taxonomy.name
            )));
        }
        ids.push(v as u8);
    }
    Ok(Dense3::from_vec(dims, ids).expect("checked shape"))
}
