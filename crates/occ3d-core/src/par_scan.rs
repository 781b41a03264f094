//! Parallel scans of large slices (point clouds, their origins and labels) in fixed-size chunks,
//! so that what a scan finds is the same whatever the thread count.

use rayon::prelude::*;

/// Elements each thread takes at once where a whole cloud is scanned in parallel.
pub(crate) const SCAN_CHUNK: usize = 1 << 16;

/// The index of the first of `values` for which `bad` holds, scanned in parallel chunks.
pub(crate) fn position_first<T: Sync>(
    values: &[T],
    bad: impl Fn(&T) -> bool + Sync,
) -> Option<usize> {
    values
        .par_chunks(SCAN_CHUNK)
        .enumerate()
        .find_map_first(|(c, chunk)| Some(c * SCAN_CHUNK + chunk.iter().position(&bad)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_bad_value_is_found_whatever_chunk_holds_it() {
        let n = 3 * SCAN_CHUNK + 11;
        let at = |bad: &[usize]| {
            let values: Vec<bool> = (0..n).map(|i| bad.contains(&i)).collect();
            position_first(&values, |&b| b)
        };
        assert_eq!(at(&[]), None);
        assert_eq!(at(&[n - 1]), Some(n - 1));
        assert_eq!(at(&[2 * SCAN_CHUNK + 3, SCAN_CHUNK]), Some(SCAN_CHUNK));
        assert_eq!(at(&[3 * SCAN_CHUNK, 5, SCAN_CHUNK - 1]), Some(5));
        assert_eq!(position_first(&[] as &[u8], |_| true), None);
    }
}
