//! Whole-file writes that a crash cannot leave half-done: write a sibling temporary file, then
//! rename it over the target (atomic on one file system).

use std::path::Path;

use anyhow::{Context, Result};

pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    // The process id keeps two processes writing the same file from sharing a temporary.
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    let tmp = Path::new(&tmp);
    std::fs::write(tmp, bytes).with_context(|| format!("{}: cannot write", tmp.display()))?;
    std::fs::rename(tmp, path).with_context(|| format!("{}: cannot write", path.display()))
}
