//! What a run's records were made from, by content: the SHA-256 of every input file that changes
//! a record (an object's file and mesh, its generated grasp file, the protocol, convention and
//! gripper files). `run.json` keeps them so that a resume over changed files is refused, and the
//! summary keeps them so that a reader can tell which file contents a result came from.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// What an input file is to the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputRole {
    /// An object's file: an ACRONYM h5, a mesh or an object spec.
    Object,
    /// The mesh an ACRONYM file or an object spec names.
    Mesh,
    /// A generated grasp file.
    Grasps,
    Protocol,
    Convention,
    GripperSpec,
    GripperUrdf,
    /// An MJCF gripper's model (its interface file is the `gripper_spec`).
    GripperMjcf,
}

impl InputRole {
    fn describe(self) -> &'static str {
        match self {
            InputRole::Object => "object file",
            InputRole::Mesh => "mesh",
            InputRole::Grasps => "grasp file",
            InputRole::Protocol => "protocol file",
            InputRole::Convention => "convention file",
            InputRole::GripperSpec => "gripper spec",
            InputRole::GripperUrdf => "gripper URDF",
            InputRole::GripperMjcf => "gripper MJCF",
        }
    }
}

/// One input file and the SHA-256 of its bytes when the run read it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    pub role: InputRole,
    /// The object it belongs to; absent for the run's own files (protocol, convention, gripper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object: Option<String>,
    /// Absolute, as the run found it.
    pub path: PathBuf,
    pub sha256: String,
}

impl InputFile {
    /// Hashes `path`'s bytes.
    pub fn read(role: InputRole, object: Option<&str>, path: &Path) -> Result<InputFile> {
        Ok(InputFile {
            role,
            object: object.map(str::to_string),
            path: std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()),
            sha256: sha256_file(path)?,
        })
    }

    fn key(&self) -> (InputRole, Option<&str>) {
        (self.role, self.object.as_deref())
    }
}

/// The hex SHA-256 of a file's bytes.
pub fn sha256_file(path: &Path) -> Result<String> {
    let mut file = std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let mut hasher = Sha256::new();
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        let read = file.read(&mut buffer).with_context(|| format!("{}: cannot read", path.display()))?;
        if read == 0 {
            break;
        }
        hasher.update(&buffer[..read]);
    }
    Ok(format!("{:x}", hasher.finalize()))
}

/// Refuses `now` when a file it names (by role and object) had other bytes in `earlier`, naming
/// the file and both hashes; returns the union (what `run.json` keeps for the next resume).
/// Inputs only one side has (objects added to the run, or not given this time) are kept.
pub fn check_unchanged(earlier: &[InputFile], now: &[InputFile]) -> Result<Vec<InputFile>> {
    let mut union: BTreeMap<(InputRole, Option<&str>), &InputFile> = earlier.iter().map(|f| (f.key(), f)).collect();
    for file in now {
        match union.get(&file.key()) {
            Some(before) if before.sha256 != file.sha256 => bail!(
                "{}: the {}{} changed since this run began (sha256 {} then, {} now): its records would mix two inputs; \
                 restore the file or choose a new --out",
                file.path.display(),
                file.role.describe(),
                file.object.as_deref().map(|o| format!(" of {o}")).unwrap_or_default(),
                before.sha256,
                file.sha256
            ),
            Some(_) => {}
            None => {
                union.insert(file.key(), file);
            }
        }
    }
    Ok(union.into_values().cloned().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changed_file_is_refused_naming_it_and_both_hashes_and_new_ones_are_kept() {
        let dir = tempfile::tempdir().unwrap();
        let grasps = dir.path().join("g.npy");
        std::fs::write(&grasps, b"first").unwrap();
        let before = InputFile::read(InputRole::Grasps, Some("mug"), &grasps).unwrap();
        assert_eq!(before.sha256, format!("{:x}", Sha256::digest(b"first")));
        std::fs::write(&grasps, b"second").unwrap();
        let after = InputFile::read(InputRole::Grasps, Some("mug"), &grasps).unwrap();
        let e = check_unchanged(std::slice::from_ref(&before), std::slice::from_ref(&after)).unwrap_err().to_string();
        assert!(e.contains("g.npy: the grasp file of mug changed") && e.contains(&before.sha256) && e.contains(&after.sha256), "{e}");
        let other = InputFile { object: Some("bowl".into()), ..after.clone() };
        let union = check_unchanged(std::slice::from_ref(&before), &[before.clone(), other.clone()]).unwrap();
        assert_eq!(union, vec![other, before], "the same file passes, another object's is added");
    }
}
