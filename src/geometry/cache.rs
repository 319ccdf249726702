//! The on-disk cache of convex decompositions, safe to share between processes (array tasks on
//! one file system) and usable read-only. Layout (docs/cache.md):
//!
//! `<dir>/hulls/<first two hex digits of the key>/<key>.json`
//!
//! The key is a SHA-256 of the mesh's vertex and triangle bytes, the backend and its parameters
//! (see [`crate::geometry::decomposition`]), so a changed mesh or setting never reuses a stale
//! entry. An entry is written with [`crate::atomic::write_atomic`]: readers see the old entry,
//! the new one, or none — never a torn one. A process about to compute an entry takes its lock
//! (`<dir>/locks/<key>.lock`, an `flock` with the holder's pid written in it): another process
//! wanting the same entry waits for it and then reads the entry instead of computing it again;
//! the kernel drops the lock of a process that dies, so a killed owner's work is taken over at
//! once. A cache whose locks cannot be made (read-only) is read without them.

use std::fs::OpenOptions;
use std::io::Write;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};

/// Default cache folder: `$MJGRASP_CACHE`, else `$XDG_CACHE_HOME/mjgrasp`, else `~/.cache/mjgrasp`.
pub fn default_cache_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("MJGRASP_CACHE") {
        return Some(PathBuf::from(dir));
    }
    let base = std::env::var_os("XDG_CACHE_HOME").map(PathBuf::from).or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("mjgrasp"))
}

/// A cache folder, or none (every decomposition is computed).
#[derive(Debug, Default)]
pub struct HullCache {
    dir: Option<PathBuf>,
    /// A failed write is reported once per run, then entries are only read.
    write_failed: AtomicBool,
}

impl HullCache {
    pub fn new(dir: Option<PathBuf>) -> Self {
        HullCache { dir, write_failed: AtomicBool::new(false) }
    }

    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// Where the entry for `key` lives.
    pub fn entry_path(&self, key: &str) -> Option<PathBuf> {
        Some(self.dir.as_ref()?.join("hulls").join(&key[..2]).join(format!("{key}.json")))
    }

    /// The bytes stored under `key`, if any.
    pub fn read(&self, key: &str) -> Option<Vec<u8>> {
        std::fs::read(self.entry_path(key)?).ok()
    }

    /// Reports an entry that could not be used; the caller computes it again.
    pub fn report_invalid(&self, key: &str, problem: &str) {
        if let Some(path) = self.entry_path(key) {
            eprintln!("mjgrasp: warning: {}: unusable cache entry ({problem}); decomposing again", path.display());
        }
    }

    /// The lock of `key`'s entry (`what` names it in messages), once no other process holds it:
    /// a process that finds another one computing the same entry says so once and waits.
    /// `None` when the cache has no folder or the lock cannot be made (a read-only cache).
    pub fn lock(&self, key: &str, what: &str) -> Option<EntryLock> {
        let path = self.dir.as_ref()?.join("locks").join(format!("{key}.lock"));
        std::fs::create_dir_all(path.parent()?).ok()?;
        let mut file = OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).ok()?;
        // SAFETY: flock on a descriptor this function owns; the lock goes with the descriptor.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
            let holder = holder(&std::fs::read_to_string(&path).unwrap_or_default(), std::process::id());
            eprintln!("mjgrasp: {what}: {holder} is decomposing it into the cache; waiting for it ({})", path.display());
            // SAFETY: as above, now blocking until the holder finishes or dies.
            if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX) } != 0 {
                return None;
            }
        }
        let _ = file.set_len(0).and_then(|()| write!(file, "{}", std::process::id()));
        Some(EntryLock { _file: file })
    }

    /// Stores `bytes` under `key`. A cache that cannot be written (read-only, full, not ours)
    /// is said once on stderr; the run goes on with what it computed.
    pub fn write(&self, key: &str, bytes: &[u8]) {
        let Some(path) = self.entry_path(key) else { return };
        if self.write_failed.load(Ordering::Relaxed) {
            return;
        }
        if let Err(e) = write_entry(&path, bytes)
            && !self.write_failed.swap(true, Ordering::Relaxed)
        {
            let dir = self.dir.as_ref().expect("a path implies a folder");
            eprintln!("mjgrasp: warning: cache {} cannot be written ({e:#}); decompositions are used but not stored", dir.display());
        }
    }
}

/// Who holds a lock, from the pid its lock file holds. The holder writes its pid just after it
/// takes the lock, so the file may still be empty; and the holder may be this very process.
fn holder(lock_file: &str, own_pid: u32) -> String {
    match lock_file.trim() {
        "" => "another worker".to_string(),
        pid if pid == own_pid.to_string() => "another worker of this process".to_string(),
        pid => format!("process {pid}"),
    }
}

/// An entry's lock, held while it lives; closing the file (or the process ending) drops it.
pub struct EntryLock {
    _file: std::fs::File,
}

fn write_entry(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().expect("an entry has a folder");
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    crate::atomic::write_atomic(path, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lock_is_said_to_be_held_by_its_process_or_by_a_worker_when_no_other_pid_is_written() {
        assert_eq!(holder("4242\n", 7), "process 4242");
        assert_eq!(holder("", 7), "another worker");
        assert_eq!(holder("7", 7), "another worker of this process");
    }

    #[test]
    fn entries_round_trip_under_a_two_digit_folder_and_leave_no_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let cache = HullCache::new(Some(dir.path().to_path_buf()));
        let key = "ab".to_string() + &"0".repeat(62);
        assert_eq!(cache.read(&key), None);
        cache.write(&key, b"{}");
        assert_eq!(cache.read(&key).as_deref(), Some(&b"{}"[..]));
        let folder = dir.path().join("hulls/ab");
        let names: Vec<String> = std::fs::read_dir(&folder).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert_eq!(names, [format!("{key}.json")]);
    }

    #[test]
    fn a_reader_sees_a_whole_entry_or_none_while_another_writer_rewrites_it() {
        let dir = tempfile::tempdir().unwrap();
        let cache = HullCache::new(Some(dir.path().to_path_buf()));
        let key = "ef".to_string() + &"2".repeat(62);
        let payloads: Vec<Vec<u8>> = (0..4u8).map(|k| vec![b'a' + k; 1 << 20]).collect();
        let stop = AtomicBool::new(false);
        std::thread::scope(|s| {
            s.spawn(|| {
                for k in 0..40 {
                    cache.write(&key, &payloads[k % payloads.len()]);
                }
                stop.store(true, Ordering::Relaxed);
            });
            let mut reads = 0;
            while !stop.load(Ordering::Relaxed) {
                if let Some(bytes) = cache.read(&key) {
                    assert!(payloads.contains(&bytes), "a torn entry of {} bytes", bytes.len());
                    reads += 1;
                }
            }
            assert!(reads > 0);
        });
    }

    #[test]
    fn an_unwritable_cache_is_read_and_not_written() {
        let dir = tempfile::tempdir().unwrap();
        // A file where the cache folder's `hulls` should be: every write fails.
        std::fs::write(dir.path().join("hulls"), b"").unwrap();
        let cache = HullCache::new(Some(dir.path().to_path_buf()));
        let key = "cd".to_string() + &"1".repeat(62);
        cache.write(&key, b"{}");
        assert!(cache.write_failed.load(Ordering::Relaxed));
        assert_eq!(cache.read(&key), None);
    }
}
