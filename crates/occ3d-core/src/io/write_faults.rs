//! Write failures injected on purpose, so that tests can show what a full disk or a read-only
//! root does to a save without needing one: on the calling thread only, every write of a file
//! under a chosen folder fails with a chosen OS error (after half of an atomic write's bytes, as
//! a disk filling up would). No write is affected unless a test asks.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

thread_local! {
    static FAULT: RefCell<Option<(PathBuf, i32)>> = const { RefCell::new(None) };
}

/// From now on, on this thread, writes of files under `folder` fail with OS error `errno`
/// (28: no space left on device; 30: read-only file system); `None` stops it.
pub fn fail_writes_under(fault: Option<(&Path, i32)>) {
    FAULT.with(|f| *f.borrow_mut() = fault.map(|(p, e)| (p.to_path_buf(), e)));
}

/// The injected error for a write of `path`, if one is set for it.
pub fn check(path: &Path) -> std::io::Result<()> {
    FAULT.with(|f| match &*f.borrow() {
        Some((folder, errno)) if path.starts_with(folder) => {
            Err(std::io::Error::from_raw_os_error(*errno))
        }
        _ => Ok(()),
    })
}
