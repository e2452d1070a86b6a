//! The data-set registry: named, versioned, checksummed data sets. The index
//! (`<dir>/index.json`) and one manifest per version (`<dir>/<name>/v<N>.json`) live in the
//! registry folder (`datasets/` of the repository by default); the data lives in the store, or
//! in a folder written by `export` that pyarrow or polars read as it is. A new version is made
//! only when the content differs from every existing version of that name.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::{io, Error, Result};
use crate::key::{hash_file, sha256_hex};
use crate::store::{write_atomic, FileEntry, Store};

/// Version of the data-set manifest format.
pub const DATASET_FORMAT: u32 = 1;

/// One file of a data set.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct DatasetFile {
    /// File name.
    pub name: String,
    /// sha256, hex.
    pub sha256: String,
    /// Size in bytes.
    pub size: u64,
}

/// Where a data set came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Producer {
    /// Stage key of the producing stage.
    pub stage_key: String,
    /// Its instance id.
    pub instance: String,
    /// Experiment name.
    pub spec: String,
}

/// The manifest of one version of a data set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetManifest {
    /// `name@version`.
    pub id: String,
    /// Name.
    pub name: String,
    /// Version, from 1.
    pub version: u32,
    /// [`DATASET_FORMAT`].
    pub format_version: u32,
    /// Files with their hashes and sizes.
    pub files: Vec<DatasetFile>,
    /// Rows.
    pub rows: u64,
    /// Episodes.
    pub episodes: u64,
    /// Column names and types.
    pub schema: Value,
    /// Producing stage.
    pub producer: Producer,
    /// Scenario, policy, seeds and whatever else the stage recorded.
    pub info: Value,
    /// Creation time, seconds since 1970 (UTC).
    pub created_unix: u64,
}

impl DatasetManifest {
    /// Digest of the content (the files' hashes), which decides whether a version is new.
    pub fn content_digest(&self) -> String {
        let files: BTreeMap<&str, &str> = self.files.iter().map(|f| (f.name.as_str(), f.sha256.as_str())).collect();
        sha256_hex(&serde_json::to_vec(&files).expect("serialisable"))
    }
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct Index {
    format: u32,
    /// name -> versions in order.
    datasets: BTreeMap<String, Vec<IndexEntry>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct IndexEntry {
    version: u32,
    content: String,
    created_unix: u64,
}

/// The registry folder.
#[derive(Debug, Clone)]
pub struct Registry {
    dir: PathBuf,
}

/// Parse `NAME` or `NAME@VERSION`.
pub fn parse_ref(s: &str) -> (String, Option<u32>) {
    match s.rsplit_once('@') {
        Some((n, v)) => match v.trim_start_matches('v').parse() {
            Ok(v) => (n.to_string(), Some(v)),
            Err(_) => (s.to_string(), None),
        },
        None => (s.to_string(), None),
    }
}

impl Registry {
    /// The registry in `dir`, created if missing.
    pub fn open(dir: impl Into<PathBuf>) -> Result<Self> {
        let dir = dir.into();
        fs::create_dir_all(&dir).map_err(io(&dir))?;
        Ok(Self { dir })
    }

    /// Its folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn index(&self) -> Result<Index> {
        let p = self.dir.join("index.json");
        match fs::read(&p) {
            Ok(b) => serde_json::from_slice(&b).map_err(|e| Error::Corrupt { path: p, message: e.to_string() }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                Ok(Index { format: DATASET_FORMAT, ..Index::default() })
            }
            Err(e) => Err(Error::Io { path: p, cause: e }),
        }
    }

    fn with_lock<T>(&self, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let p = self.dir.join(".lock");
        let file = fs::File::options().create(true).truncate(false).write(true).open(&p).map_err(io(&p))?;
        file.lock().map_err(io(&p))?;
        f()
    }

    fn manifest_path(&self, name: &str, version: u32) -> PathBuf {
        self.dir.join(name).join(format!("v{version}.json"))
    }

    /// Record a data set. Returns its manifest and whether it is a new version (the same
    /// content under the same name returns the existing version).
    pub fn register(&self, mut m: DatasetManifest) -> Result<(DatasetManifest, bool)> {
        check_name(&m.name)?;
        self.with_lock(|| {
            let mut idx = self.index()?;
            let content = m.content_digest();
            let versions = idx.datasets.entry(m.name.clone()).or_default();
            if let Some(e) = versions.iter().find(|e| e.content == content) {
                return Ok((self.show(&m.name, Some(e.version))?, false));
            }
            let version = if m.version > 0 {
                if versions.iter().any(|e| e.version == m.version) {
                    return Err(Error::Dataset {
                        name: format!("{}@{}", m.name, m.version),
                        message: "that version exists here with other content; refusing to overwrite it".into(),
                    });
                }
                m.version
            } else {
                versions.iter().map(|e| e.version).max().unwrap_or(0) + 1
            };
            m.version = version;
            m.id = format!("{}@{}", m.name, version);
            versions.push(IndexEntry { version, content, created_unix: m.created_unix });
            versions.sort_by_key(|e| e.version);
            let tmp = self.dir.join(".tmp");
            write_atomic(
                &tmp,
                &self.manifest_path(&m.name, version),
                &serde_json::to_vec_pretty(&m).expect("serialisable"),
            )?;
            write_atomic(&tmp, &self.dir.join("index.json"), &serde_json::to_vec_pretty(&idx).expect("serialisable"))?;
            Ok((m, true))
        })
    }

    /// Every data set's latest manifest... and all versions: (name, versions).
    pub fn list(&self) -> Result<Vec<(String, Vec<u32>)>> {
        Ok(self.index()?.datasets.into_iter().map(|(n, v)| (n, v.iter().map(|e| e.version).collect())).collect())
    }

    /// The manifest of `name` at `version` (latest when `None`).
    pub fn show(&self, name: &str, version: Option<u32>) -> Result<DatasetManifest> {
        let idx = self.index()?;
        let versions = idx.datasets.get(name).ok_or_else(|| Error::Dataset {
            name: name.into(),
            message: format!("not registered (known: {})", idx.datasets.keys().cloned().collect::<Vec<_>>().join(", ")),
        })?;
        let v = match version {
            Some(v) => versions.iter().find(|e| e.version == v).map(|e| e.version),
            None => versions.last().map(|e| e.version),
        }
        .ok_or_else(|| Error::Dataset {
            name: format!("{name}@{}", version.unwrap_or(0)),
            message: format!("no such version (have: {:?})", versions.iter().map(|e| e.version).collect::<Vec<_>>()),
        })?;
        let p = self.manifest_path(name, v);
        let b = fs::read(&p).map_err(io(&p))?;
        serde_json::from_slice(&b).map_err(|e| Error::Corrupt { path: p, message: e.to_string() })
    }

    /// Every blob any version refers to (for `gc`).
    pub fn all_blobs(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Ok(list) = self.list() {
            for (name, versions) in list {
                for v in versions {
                    if let Ok(m) = self.show(&name, Some(v)) {
                        out.extend(m.files.into_iter().map(|f| f.sha256));
                    }
                }
            }
        }
        out
    }

    /// Re-hash a version's files in the store; returns the problems found (empty when clean).
    pub fn verify(&self, store: &Store, name: &str, version: Option<u32>) -> Result<Vec<String>> {
        let m = self.show(name, version)?;
        let mut problems = Vec::new();
        for f in &m.files {
            let p = store.blob_path(&f.sha256);
            if !p.exists() {
                problems.push(format!("{}: missing from the store ({})", f.name, p.display()));
                continue;
            }
            let (sha, size) = hash_file(&p)?;
            if sha != f.sha256 || size != f.size {
                problems.push(format!(
                    "{}: expected sha256 {} ({} bytes), found {sha} ({size} bytes)",
                    f.name, f.sha256, f.size
                ));
            }
        }
        Ok(problems)
    }

    /// Write a version's files and its manifest (`manifest.json`) into `dir/<name>-v<N>/`;
    /// returns that folder.
    pub fn export(&self, store: &Store, name: &str, version: Option<u32>, dir: &Path) -> Result<PathBuf> {
        let m = self.show(name, version)?;
        let problems = self.verify(store, name, Some(m.version))?;
        if !problems.is_empty() {
            return Err(Error::Dataset {
                name: m.id.clone(),
                message: format!("refusing to export: {}", problems.join("; ")),
            });
        }
        let out = dir.join(format!("{}-v{}", m.name, m.version));
        fs::create_dir_all(&out).map_err(io(&out))?;
        for f in &m.files {
            let dest = out.join(&f.name);
            fs::copy(store.blob_path(&f.sha256), &dest).map_err(io(&dest))?;
        }
        write_atomic(&out, &out.join("manifest.json"), &serde_json::to_vec_pretty(&m).expect("serialisable"))?;
        Ok(out)
    }

    /// Import a folder written by `export`: every file's hash is checked against the manifest
    /// (a mismatch is refused and nothing is registered), then the files enter the store and the
    /// manifest the registry under its name and version.
    pub fn import(&self, store: &Store, dir: &Path) -> Result<(DatasetManifest, bool)> {
        let mp = dir.join("manifest.json");
        let b = fs::read(&mp).map_err(io(&mp))?;
        let m: DatasetManifest =
            serde_json::from_slice(&b).map_err(|e| Error::Corrupt { path: mp.clone(), message: e.to_string() })?;
        self.import_manifest(store, m, dir)
    }

    /// Import what `export` wrote: `dir` is either one data set's folder (its `manifest.json`
    /// and files), or the folder `export` was given, whose `NAME-vN` folders are imported one
    /// after another in name order. Each import is whole or nothing (see [`Registry::import`]);
    /// one that fails stops the rest, and those before it stay registered.
    pub fn import_dir(&self, store: &Store, dir: &Path) -> Result<Vec<(DatasetManifest, bool)>> {
        if dir.join("manifest.json").is_file() {
            return Ok(vec![self.import(store, dir)?]);
        }
        let entries = fs::read_dir(dir).map_err(io(dir))?;
        let mut found = Vec::new();
        for e in entries {
            let p = e.map_err(io(dir))?.path();
            if p.join("manifest.json").is_file() {
                found.push(p);
            }
        }
        if found.is_empty() {
            return Err(Error::Corrupt {
                path: dir.into(),
                message: "no manifest.json here, and no folder with one (`mmots datasets export NAME DIR` writes \
                          DIR/NAME-vN/manifest.json and the files beside it)"
                    .into(),
            });
        }
        found.sort();
        found.iter().map(|p| self.import(store, p)).collect()
    }

    /// Import the data set `m` whose files are in `dir` under their names: every file's hash
    /// is checked against `m` (a mismatch is refused and nothing is registered), then the files
    /// enter the store and `m` the registry under its name and version.
    pub fn import_manifest(&self, store: &Store, m: DatasetManifest, dir: &Path) -> Result<(DatasetManifest, bool)> {
        if m.format_version != DATASET_FORMAT {
            return Err(Error::Dataset {
                name: m.id,
                message: format!("format version {} is not {DATASET_FORMAT}", m.format_version),
            });
        }
        for f in &m.files {
            let p = dir.join(&f.name);
            let (sha, size) = hash_file(&p)?;
            if sha != f.sha256 || size != f.size {
                return Err(Error::Dataset {
                    name: m.id.clone(),
                    message: format!(
                        "{}: expected sha256 {} ({} bytes), found {sha} ({size} bytes); not imported",
                        p.display(),
                        f.sha256,
                        f.size
                    ),
                });
            }
        }
        for f in &m.files {
            let e: FileEntry = store.ingest_copy(&dir.join(&f.name))?;
            debug_assert_eq!(e.sha256, f.sha256);
        }
        self.register(m)
    }
}

fn check_name(name: &str) -> Result<()> {
    if !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        Ok(())
    } else {
        Err(Error::Dataset { name: name.into(), message: "names use letters, digits, '-' or '_'".into() })
    }
}

/// Seconds since 1970.
pub fn now_unix() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0)
}
