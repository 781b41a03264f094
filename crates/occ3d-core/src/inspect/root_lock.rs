//! One editor per root: a lock file (`.occ3d-studio.lock`, JSON with the host, the process id
//! and the time) that the inspector holds while a root is open. A second inspector finds it and
//! opens the root read-only, saying who holds it; a lock whose process is gone (same host, no
//! such process) is stale and taken over, and one of this very process (a second window, as the
//! tests open) is shared. The file is removed when the holder that wrote it lets it go.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The lock file's name in a root.
pub const LOCK_FILE: &str = ".occ3d-studio.lock";

/// The most a lock file is read of: a holder's JSON is about a hundred bytes, and a longer file
/// is not one of ours (read whole, a huge file put there would take the memory).
const MAX_LOCK_BYTES: u64 = 4096;

/// The holder that the lock file at `path` names, if it is a lock file at all.
fn read_holder(path: &Path) -> Option<Holder> {
    let mut text = String::new();
    std::fs::File::open(path)
        .ok()?
        .take(MAX_LOCK_BYTES + 1)
        .read_to_string(&mut text)
        .ok()?;
    if text.len() as u64 > MAX_LOCK_BYTES {
        return None;
    }
    serde_json::from_str(&text).ok()
}

/// Who holds a root.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Holder {
    /// Host name.
    pub host: String,
    /// Process id.
    pub pid: u32,
    /// Unix time the lock was taken, seconds.
    pub since: u64,
}

/// A held lock: dropping it removes the lock file (when this holder wrote it).
#[derive(Debug)]
pub struct RootLock {
    path: PathBuf,
    /// This holder wrote the file (a second window of the same process shares the first's).
    owner: bool,
}

/// What taking a root's lock gave.
#[derive(Debug)]
pub enum Taken {
    /// This process holds it now (`stale`: it took over a dead process's lock).
    Held {
        /// The lock.
        lock: RootLock,
        /// The stale holder it replaced, if any.
        stale: Option<Holder>,
    },
    /// Another live inspector holds it.
    Elsewhere(Holder),
}

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

impl Holder {
    /// This process.
    pub fn this_process() -> Holder {
        Holder {
            host: host(),
            pid: std::process::id(),
            since: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
        }
    }

    /// Whether the holder is gone: a process of this host that no longer runs (another host's
    /// process cannot be checked and counts as alive).
    pub fn is_stale(&self) -> bool {
        self.host == host() && !Path::new(&format!("/proc/{}", self.pid)).exists()
    }
}

impl RootLock {
    /// Takes the lock of `root`. A lock file that cannot be read as one counts as stale. An
    /// error only when the lock file cannot be written (a read-only root: the caller opens it
    /// without a lock, and saving will say why it fails).
    pub fn take(root: &Path) -> Result<Taken> {
        let path = root.join(LOCK_FILE);
        let mut stale = None;
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let me = serde_json::to_string(&Holder::this_process()).expect("serialises");
                    f.write_all(me.as_bytes())
                        .and_then(|()| f.sync_all())
                        .map_err(|e| Error::io(&path, e))?;
                    return Ok(Taken::Held {
                        lock: RootLock { path, owner: true },
                        stale,
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = read_holder(&path);
                    let me = Holder::this_process();
                    match holder {
                        // Another window of this process (the tests open one root in several).
                        Some(h) if h.host == me.host && h.pid == me.pid => {
                            let lock = RootLock { path, owner: false };
                            return Ok(Taken::Held { lock, stale: None });
                        }
                        Some(h) if !h.is_stale() => return Ok(Taken::Elsewhere(h)),
                        h => {
                            stale = h;
                            std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
                        }
                    }
                }
                Err(e) => return Err(Error::io(&path, e)),
            }
        }
        Err(Error::bad_file(
            &path,
            "another process took the lock while a stale one was replaced",
        ))
    }
}

impl Drop for RootLock {
    fn drop(&mut self) {
        if self.owner {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(root: &Path, h: &Holder) {
        std::fs::write(root.join(LOCK_FILE), serde_json::to_string(h).unwrap()).unwrap();
    }

    #[test]
    fn a_live_holder_keeps_the_root_a_dead_one_is_replaced_and_dropping_unlocks() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        let Taken::Held { lock, stale: None } = RootLock::take(root).unwrap() else {
            panic!("a free root is taken");
        };
        // Another live process of this host (pid 1 always runs) holds a root: refused.
        let init = Holder {
            pid: 1,
            ..Holder::this_process()
        };
        let dir1 = tempfile::tempdir().unwrap();
        write(dir1.path(), &init);
        assert!(matches!(
            RootLock::take(dir1.path()).unwrap(),
            Taken::Elsewhere(h) if h == init
        ));
        // A second window of this process shares the lock; dropping it leaves the file.
        let Taken::Held { lock: second, .. } = RootLock::take(root).unwrap() else {
            panic!("this process shares its own lock");
        };
        drop(second);
        assert!(
            root.join(LOCK_FILE).exists(),
            "the first holder's file stays"
        );
        drop(lock);
        assert!(!root.join(LOCK_FILE).exists(), "dropping removes the file");
        // A process of this host that does not exist: stale, taken over.
        let dead = Holder {
            pid: u32::MAX - 7,
            ..Holder::this_process()
        };
        write(root, &dead);
        let Taken::Held { stale, .. } = RootLock::take(root).unwrap() else {
            panic!("a stale lock is taken over");
        };
        assert_eq!(stale, Some(dead));
        // Another host's process cannot be checked: it holds the root.
        let other = Holder {
            host: "another-host".into(),
            ..Holder::this_process()
        };
        let dir2 = tempfile::tempdir().unwrap();
        write(dir2.path(), &other);
        assert!(matches!(
            RootLock::take(dir2.path()).unwrap(),
            Taken::Elsewhere(h) if h == other
        ));
    }

    #[test]
    fn a_file_that_is_no_lock_is_taken_over_without_reading_all_of_it() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        // A holder padded past the bound: valid JSON, but not read whole, so not believed.
        let padded = format!(
            "{}{}",
            serde_json::to_string(&Holder {
                pid: 1,
                ..Holder::this_process()
            })
            .unwrap(),
            " ".repeat(MAX_LOCK_BYTES as usize)
        );
        for text in [padded.as_str(), "not json", ""] {
            std::fs::write(root.join(LOCK_FILE), text).unwrap();
            let Taken::Held { lock, stale: None } = RootLock::take(root).unwrap() else {
                panic!("{text:.20?} is no lock: taken over");
            };
            assert_eq!(
                read_holder(&root.join(LOCK_FILE)),
                Some(Holder {
                    since: read_holder(&root.join(LOCK_FILE)).unwrap().since,
                    ..Holder::this_process()
                }),
                "the lock is this process's now"
            );
            drop(lock);
        }
    }
}
