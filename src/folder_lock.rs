//! One writer per output folder: `eval` and `merge` hold an exclusive `flock` on
//! `<folder>/.mjgrasp.lock` while they write, so a second writer (a re-submitted job, a typo in an
//! array's output path) is refused at once instead of doubling the folder's records. The lock
//! file names its holder (host, pid, start time); the kernel drops the lock of a process that dies,
//! so a killed run never blocks its resume, which says whose lock it found left. On NFS, Linux
//! emulates `flock` with the server's byte-range locks (NLM or NFSv4), which hold across clients;
//! Lustre needs the `flock` mount option. A file system without locks is said once, and the run
//! goes on unguarded (docs/schema.md).

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::fd::AsRawFd;
use std::path::Path;

use anyhow::{Context, Result, bail};

pub const LOCK_FILE: &str = ".mjgrasp.lock";

/// The folder's lock, held while this lives.
pub struct FolderLock {
    file: Option<File>,
}

/// Takes `folder`'s lock, or refuses with who holds it.
pub fn lock_folder(folder: &Path) -> Result<FolderLock> {
    let path = folder.join(LOCK_FILE);
    let mut file =
        OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).with_context(|| format!("{}: cannot open", path.display()))?;
    // SAFETY: flock on a descriptor this function owns; the lock goes with the descriptor.
    if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
        let error = std::io::Error::last_os_error();
        if error.raw_os_error() == Some(libc::EWOULDBLOCK) {
            let holder = read_holder(&mut file);
            bail!(
                "{}: another mjgrasp is writing to this folder ({}); wait for it to end, or choose another --out",
                folder.display(),
                if holder.is_empty() { "it has not said who it is yet".to_string() } else { holder }
            );
        }
        eprintln!("mjgrasp: warning: {}: cannot be locked ({error}); a second writer to this folder would not be refused", path.display());
        return Ok(FolderLock { file: None });
    }
    let left = read_holder(&mut file);
    if !left.is_empty() {
        eprintln!("mjgrasp: {}: the lock of an earlier writer that ended without releasing it ({left}); going on", folder.display());
    }
    file.set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| write!(file, "{}", holder_text()))
        .with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(FolderLock { file: Some(file) })
}

impl Drop for FolderLock {
    /// An empty lock file: the next writer finds the folder released, not abandoned.
    fn drop(&mut self) {
        if let Some(file) = &self.file {
            let _ = file.set_len(0);
        }
    }
}

fn read_holder(file: &mut File) -> String {
    let mut text = String::new();
    let _ = file.rewind().and_then(|()| file.read_to_string(&mut text));
    text.trim().to_string()
}

/// `host node12, pid 4242, started at 1766380000 (Unix time)`.
fn holder_text() -> String {
    let mut name = [0u8; 256];
    // SAFETY: gethostname writes at most `len` bytes into the buffer it is given.
    let host = if unsafe { libc::gethostname(name.as_mut_ptr().cast(), name.len()) } == 0 {
        String::from_utf8_lossy(&name[..name.iter().position(|&b| b == 0).unwrap_or(name.len())]).into_owned()
    } else {
        "an unknown host".into()
    };
    let started = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    format!("host {host}, pid {}, started at {started} (Unix time)", std::process::id())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_holder_and_a_released_one_is_taken_quietly() {
        let dir = tempfile::tempdir().unwrap();
        let first = lock_folder(dir.path()).unwrap();
        let refused = lock_folder(dir.path()).err().expect("a second writer is refused").to_string();
        assert!(refused.contains("another mjgrasp is writing") && refused.contains(&format!("pid {}", std::process::id())), "{refused}");
        drop(first);
        assert_eq!(std::fs::read_to_string(dir.path().join(LOCK_FILE)).unwrap(), "", "released");
        let again = lock_folder(dir.path()).unwrap();
        assert!(std::fs::read_to_string(dir.path().join(LOCK_FILE)).unwrap().starts_with("host "));
        drop(again);
    }
}
