//! The lockfile beside a spec (`<spec>.lock`, or `<spec>.<profile>.lock`): every instance's
//! key, what it was made of, and its output digests, so that a report can be rebuilt from the
//! lockfile and the store, and `status` can say what changed since.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{io, Error, Result};
use crate::key::KeyMaterial;
use crate::store::{write_atomic, FileEntry};

/// Version of the lockfile format.
pub const LOCK_FORMAT: u32 = 1;

/// One locked instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LockedInstance {
    /// Instance id.
    pub id: String,
    /// Stage key.
    pub key: String,
    /// Digest of its outputs.
    pub output_digest: String,
    /// Output files.
    pub outputs: std::collections::BTreeMap<String, FileEntry>,
    /// What the key was made of.
    pub material: KeyMaterial,
}

/// A whole lockfile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lockfile {
    /// [`LOCK_FORMAT`].
    pub format: u32,
    /// Experiment name.
    pub spec: String,
    /// Profile, if any.
    pub profile: Option<String>,
    /// Instances in plan order.
    pub instances: Vec<LockedInstance>,
    /// Where its content was made: the environment (see [`crate::Kinds::with_numeric`]) of the
    /// last run that computed an instance and changed what is locked. A run that finds
    /// everything cached, or recomputes the same keys and digests, keeps it, so a warm run or a
    /// reproduction on another machine rewrites the same bytes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub made_on: Option<serde_json::Value>,
}

impl Lockfile {
    /// Where the lockfile of `spec` with `profile` lives.
    pub fn path_for(spec: &Path, profile: Option<&str>) -> PathBuf {
        let stem = spec.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "spec".into());
        let name = match profile {
            Some(p) => format!("{stem}.{p}.lock"),
            None => format!("{stem}.lock"),
        };
        spec.with_file_name(name)
    }

    /// Read a lockfile.
    pub fn read(path: &Path) -> Result<Self> {
        let b = std::fs::read(path).map_err(io(path))?;
        serde_json::from_slice(&b)
            .map_err(|e| Error::Corrupt { path: path.into(), message: format!("not a lockfile: {e}") })
    }

    /// Read it if it exists; a corrupt one is reported.
    pub fn read_optional(path: &Path) -> Result<Option<Self>> {
        if path.exists() {
            Self::read(path).map(Some)
        } else {
            Ok(None)
        }
    }

    /// Write atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let mut bytes = serde_json::to_vec_pretty(self).expect("serialisable");
        bytes.push(b'\n');
        write_atomic(dir, path, &bytes)
    }

    /// The entry of instance `id`.
    pub fn get(&self, id: &str) -> Option<&LockedInstance> {
        self.instances.iter().find(|i| i.id == id)
    }
}
