//! Dense per-voxel arrays in `[x, y, z]` C order, the memory layout of the Occ3D npz files.

/// A dense 3-D array with C-order (`[x, y, z]`, z fastest) storage.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Dense3<T> {
    dims: [usize; 3],
    data: Vec<T>,
}

impl<T: Copy> Dense3<T> {
    /// An array of `dims` filled with `value`.
    pub fn filled(dims: [usize; 3], value: T) -> Self {
        Dense3 {
            dims,
            data: vec![value; dims[0] * dims[1] * dims[2]],
        }
    }

    /// Wraps C-order `data`; fails when its length does not match `dims`.
    pub fn from_vec(dims: [usize; 3], data: Vec<T>) -> Result<Self, String> {
        let expected = dims[0] * dims[1] * dims[2];
        if data.len() != expected {
            return Err(format!(
                "{} values cannot fill a {}x{}x{} array ({expected} needed)",
                data.len(),
                dims[0],
                dims[1],
                dims[2]
            ));
        }
        Ok(Dense3 { dims, data })
    }

    /// `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Whether the array has no elements.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Flat index of `[i, j, k]`.
    #[inline]
    pub fn flat(&self, ijk: [usize; 3]) -> usize {
        (ijk[0] * self.dims[1] + ijk[1]) * self.dims[2] + ijk[2]
    }

    /// The value at `[i, j, k]`.
    #[inline]
    pub fn get(&self, ijk: [usize; 3]) -> T {
        self.data[self.flat(ijk)]
    }

    /// Sets the value at `[i, j, k]`.
    #[inline]
    pub fn set(&mut self, ijk: [usize; 3], value: T) {
        let f = self.flat(ijk);
        self.data[f] = value;
    }

    /// The C-order storage.
    pub fn as_slice(&self) -> &[T] {
        &self.data
    }

    /// The C-order storage, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// Takes the storage out.
    pub fn into_vec(self) -> Vec<T> {
        self.data
    }

    /// A new array of the same shape with `f` applied to every element.
    pub fn map<U: Copy>(&self, mut f: impl FnMut(T) -> U) -> Dense3<U> {
        Dense3 {
            dims: self.dims,
            data: self.data.iter().map(|&v| f(v)).collect(),
        }
    }
}

impl Dense3<u8> {
    /// Number of non-zero elements.
    pub fn count_nonzero(&self) -> usize {
        self.data.iter().filter(|&&v| v != 0).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c_order_layout() {
        let mut a = Dense3::filled([2, 3, 4], 0u8);
        a.set([1, 2, 3], 7);
        assert_eq!(a.as_slice()[12 + 8 + 3], 7);
        assert_eq!(a.get([1, 2, 3]), 7);
        assert_eq!(a.count_nonzero(), 1);
        assert!(Dense3::from_vec([2, 2, 2], vec![0u8; 7]).is_err());
    }
}
