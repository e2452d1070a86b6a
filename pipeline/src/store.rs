//! The artifact store: content-addressed blobs (`blobs/<aa>/<sha256>`) and an action cache
//! (`actions/<key>.json`: stage key -> output manifest). Every write goes to `tmp/`, is
//! fsynced and renamed into place, blobs before the manifest that names them, so a reader
//! never sees a partial artifact. Per-key file locks (`locks/<key>`) make two runs at once
//! compute each key once. `verify` re-hashes everything and moves what is corrupt to
//! `quarantine/`; `gc` removes what no recorded lockfile or registry reaches.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{io, Error, Result};
use crate::key::{hash_file, outputs_digest, KeyMaterial};
use crate::stage::DatasetOut;

/// Environment variable naming the store folder.
pub const STORE_ENV: &str = "MMOTS_STORE";
/// Store folder when neither `--store` nor [`STORE_ENV`] is given.
pub const DEFAULT_STORE: &str = ".mmots";
/// Version of the manifest format.
pub const MANIFEST_FORMAT: u32 = 1;

/// One output file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileEntry {
    /// sha256, hex.
    pub sha256: String,
    /// Size in bytes.
    pub size: u64,
}

/// What a stage produced: the action cache's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: u32,
    /// The stage key.
    pub key: String,
    /// Instance id that produced it (informative: the key is what counts).
    pub instance: String,
    /// Output files by name.
    pub outputs: BTreeMap<String, FileEntry>,
    /// Digest of the outputs: what downstream keys depend on.
    pub output_digest: String,
    /// Data sets to register.
    pub datasets: Vec<DatasetOut>,
    /// What the key was made of.
    pub material: KeyMaterial,
    /// The environment the stage ran under (see [`crate::Kinds::with_numeric`]): numeric
    /// mode, library versions, kernel path, threads, processor. Informative: not in the key.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub environment: Option<serde_json::Value>,
}

/// Where recorded roots live: the lockfiles and registries that `gc` keeps alive.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Roots {
    /// Absolute lockfile paths.
    pub lockfiles: BTreeSet<PathBuf>,
    /// Absolute registry folders.
    pub registries: BTreeSet<PathBuf>,
}

/// What `verify` found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VerifyReport {
    /// Blobs re-hashed.
    pub blobs: usize,
    /// Manifests read.
    pub manifests: usize,
    /// Paths moved to quarantine, with the reason.
    pub quarantined: Vec<(PathBuf, String)>,
}

/// What `gc` removed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GcReport {
    /// Manifests kept and removed.
    pub manifests_kept: usize,
    /// Manifests removed.
    pub manifests_removed: usize,
    /// Blobs kept.
    pub blobs_kept: usize,
    /// Blobs removed.
    pub blobs_removed: usize,
    /// Bytes freed.
    pub bytes_freed: u64,
}

/// A held per-key lock; released on drop (and by the OS if the process dies).
#[derive(Debug)]
pub struct KeyLock {
    _file: File,
}

/// The store.
#[derive(Debug, Clone)]
pub struct Store {
    root: PathBuf,
}

fn fsync_dir(dir: &Path) {
    // Best effort: makes the rename durable on file systems that need it.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Write `bytes` to `dest` atomically through a temporary file in `tmp_dir`.
pub fn write_atomic(tmp_dir: &Path, dest: &Path, bytes: &[u8]) -> Result<()> {
    fs::create_dir_all(tmp_dir).map_err(io(tmp_dir))?;
    let tmp = tmp_dir.join(format!(
        ".{}.{}.{}",
        dest.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        std::process::id(),
        unique()
    ));
    let mut f = File::create(&tmp).map_err(io(&tmp))?;
    f.write_all(bytes).map_err(io(&tmp))?;
    f.sync_all().map_err(io(&tmp))?;
    drop(f);
    if let Some(parent) = dest.parent() {
        fs::create_dir_all(parent).map_err(io(parent))?;
    }
    fs::rename(&tmp, dest).map_err(io(dest))?;
    if let Some(parent) = dest.parent() {
        fsync_dir(parent);
    }
    Ok(())
}

fn unique() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    N.fetch_add(1, Ordering::Relaxed)
}

impl Store {
    /// The store at `root`, created if missing.
    pub fn open(root: impl Into<PathBuf>) -> Result<Self> {
        let root = root.into();
        for d in ["blobs", "actions", "locks", "tmp", "quarantine"] {
            let p = root.join(d);
            fs::create_dir_all(&p).map_err(io(&p))?;
        }
        Ok(Self { root })
    }

    /// The store at `root` for reading only: nothing is created (a missing store is empty).
    pub fn at(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    /// The store folder from `--store`, then [`STORE_ENV`], then [`DEFAULT_STORE`].
    pub fn resolve_root(flag: Option<&Path>) -> PathBuf {
        flag.map(Path::to_path_buf)
            .or_else(|| std::env::var_os(STORE_ENV).map(PathBuf::from))
            .unwrap_or_else(|| PathBuf::from(DEFAULT_STORE))
    }

    /// Root folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Where blob `sha` lives.
    pub fn blob_path(&self, sha: &str) -> PathBuf {
        self.root.join("blobs").join(&sha[..2.min(sha.len())]).join(sha)
    }

    fn action_path(&self, key: &str) -> PathBuf {
        self.root.join("actions").join(format!("{key}.json"))
    }

    /// A fresh, empty folder for a stage to write into.
    pub fn scratch(&self, key: &str) -> Result<PathBuf> {
        let d = self.root.join("tmp").join(format!("{key}.{}.{}", std::process::id(), unique()));
        fs::create_dir_all(&d).map_err(io(&d))?;
        Ok(d)
    }

    /// The checkpoint folder of `key` (not created here): kept across failed and killed runs,
    /// removed when the key's artifact is published.
    pub fn checkpoint_dir(&self, key: &str) -> PathBuf {
        self.root.join("checkpoints").join(key)
    }

    /// Remove scratch folders of `key` left by runs that died. Call with the key's lock held.
    pub fn clean_scratch(&self, key: &str) {
        if let Ok(rd) = fs::read_dir(self.root.join("tmp")) {
            for e in rd.flatten() {
                if e.file_name().to_string_lossy().starts_with(&format!("{key}.")) {
                    let _ = fs::remove_dir_all(e.path());
                }
            }
        }
    }

    /// Block until this process holds the lock of `key`.
    pub fn lock(&self, key: &str) -> Result<KeyLock> {
        let p = self.root.join("locks").join(key);
        let f = File::options().create(true).truncate(false).write(true).open(&p).map_err(io(&p))?;
        f.lock().map_err(io(&p))?;
        Ok(KeyLock { _file: f })
    }

    /// Move a finished file into the blobs; returns its entry. The file is consumed.
    pub fn ingest(&self, file: &Path) -> Result<FileEntry> {
        let (sha256, size) = hash_file(file)?;
        let dest = self.blob_path(&sha256);
        if dest.exists() {
            fs::remove_file(file).map_err(io(file))?;
        } else {
            File::open(file).and_then(|f| f.sync_all()).map_err(io(file))?;
            let parent = dest.parent().expect("blob has a folder");
            fs::create_dir_all(parent).map_err(io(parent))?;
            fs::rename(file, &dest).map_err(io(&dest))?;
            fsync_dir(parent);
        }
        Ok(FileEntry { sha256, size })
    }

    /// Make the blobs of `m`, a manifest of `other`, present here too (hard links where the
    /// file system allows, copies otherwise), so that a stage run against this store can read
    /// them. The manifest itself is not published here.
    pub fn link_from(&self, other: &Store, m: &Manifest) -> Result<()> {
        for f in m.outputs.values() {
            let dest = self.blob_path(&f.sha256);
            if dest.exists() {
                continue;
            }
            let src = other.blob_path(&f.sha256);
            let parent = dest.parent().expect("blob has a folder");
            fs::create_dir_all(parent).map_err(io(parent))?;
            if fs::hard_link(&src, &dest).is_err() {
                let tmp = self.root.join("tmp").join(format!("link.{}", unique_stamp()));
                fs::copy(&src, &tmp).map_err(io(&src))?;
                fs::rename(&tmp, &dest).map_err(io(&dest))?;
            }
        }
        Ok(())
    }

    /// Copy a file into the blobs (for imports); returns its entry.
    pub fn ingest_copy(&self, file: &Path) -> Result<FileEntry> {
        let tmp = self.root.join("tmp").join(format!("import.{}.{}", std::process::id(), unique()));
        fs::copy(file, &tmp).map_err(io(file))?;
        self.ingest(&tmp)
    }

    /// The manifest of `key`, if present, parseable and with every blob present at its size.
    pub fn cached(&self, key: &str) -> Option<Manifest> {
        let m = self.manifest(key).ok().flatten()?;
        let complete = m.key == key
            && m.outputs.values().all(|f| fs::metadata(self.blob_path(&f.sha256)).is_ok_and(|md| md.len() == f.size));
        complete.then_some(m)
    }

    /// Read the manifest of `key`.
    pub fn manifest(&self, key: &str) -> Result<Option<Manifest>> {
        let p = self.action_path(key);
        match fs::read(&p) {
            Ok(bytes) => serde_json::from_slice(&bytes)
                .map(Some)
                .map_err(|e| Error::Corrupt { path: p, message: format!("not a manifest: {e}") }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(Error::Io { path: p, cause: e }),
        }
    }

    /// Publish a manifest: the last write of a stage.
    pub fn publish(
        &self,
        key: &str,
        instance: &str,
        outputs: BTreeMap<String, FileEntry>,
        datasets: Vec<DatasetOut>,
        material: KeyMaterial,
        environment: Option<serde_json::Value>,
    ) -> Result<Manifest> {
        let digests: BTreeMap<String, String> = outputs.iter().map(|(k, v)| (k.clone(), v.sha256.clone())).collect();
        let m = Manifest {
            format: MANIFEST_FORMAT,
            key: key.into(),
            instance: instance.into(),
            output_digest: outputs_digest(&digests),
            outputs,
            datasets,
            material,
            environment,
        };
        let bytes = serde_json::to_vec_pretty(&m).expect("serialisable");
        write_atomic(&self.root.join("tmp"), &self.action_path(key), &bytes)?;
        Ok(m)
    }

    /// Publish `m`, a manifest made elsewhere (a remote cache's), whose blobs are already here
    /// at their sizes; refused otherwise.
    pub fn adopt(&self, m: &Manifest) -> Result<()> {
        if let Some((name, f)) =
            m.outputs.iter().find(|(_, f)| !fs::metadata(self.blob_path(&f.sha256)).is_ok_and(|md| md.len() == f.size))
        {
            return Err(Error::Corrupt {
                path: self.blob_path(&f.sha256),
                message: format!("output {name} of key {} is not in the store at its size", m.key),
            });
        }
        let bytes = serde_json::to_vec_pretty(m).expect("serialisable");
        write_atomic(&self.root.join("tmp"), &self.action_path(&m.key), &bytes)
    }

    /// Record a lockfile or registry folder as a root for `gc`.
    pub fn add_root(&self, lockfile: Option<&Path>, registry: Option<&Path>) -> Result<()> {
        let _l = self.lock("roots")?;
        let mut roots = self.roots()?;
        let abs = |p: &Path| fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        let mut changed = false;
        if let Some(l) = lockfile {
            changed |= roots.lockfiles.insert(abs(l));
        }
        if let Some(r) = registry {
            changed |= roots.registries.insert(abs(r));
        }
        if changed {
            write_atomic(
                &self.root.join("tmp"),
                &self.root.join("roots.json"),
                &serde_json::to_vec_pretty(&roots).expect("serialisable"),
            )?;
        }
        Ok(())
    }

    /// The recorded roots.
    pub fn roots(&self) -> Result<Roots> {
        let p = self.root.join("roots.json");
        match fs::read(&p) {
            Ok(b) => serde_json::from_slice(&b).map_err(|e| Error::Corrupt { path: p, message: e.to_string() }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Roots::default()),
            Err(e) => Err(Error::Io { path: p, cause: e }),
        }
    }

    fn all_blobs(&self) -> Vec<PathBuf> {
        let mut out = Vec::new();
        if let Ok(rd) = fs::read_dir(self.root.join("blobs")) {
            for d in rd.flatten() {
                if let Ok(inner) = fs::read_dir(d.path()) {
                    out.extend(inner.flatten().map(|e| e.path()));
                }
            }
        }
        out.sort();
        out
    }

    fn all_manifests(&self) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = fs::read_dir(self.root.join("actions"))
            .map(|rd| rd.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "json")).collect())
            .unwrap_or_default();
        out.sort();
        out
    }

    fn quarantine(&self, p: &Path, why: String, report: &mut VerifyReport) -> Result<()> {
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let dest = self.root.join("quarantine").join(format!("{name}.{}", unique_stamp()));
        fs::rename(p, &dest).map_err(io(p))?;
        report.quarantined.push((p.to_path_buf(), why));
        Ok(())
    }

    /// Re-hash every blob and check every manifest. A blob whose content does not match its
    /// name, an unreadable manifest, and a manifest whose blobs are missing or corrupt are
    /// moved to `quarantine/`; the next run recomputes them.
    pub fn verify(&self) -> Result<VerifyReport> {
        let mut r = VerifyReport::default();
        let mut bad_blobs = BTreeSet::new();
        for b in self.all_blobs() {
            r.blobs += 1;
            let name = b.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let (sha, _) = hash_file(&b)?;
            if sha != name {
                bad_blobs.insert(name.clone());
                self.quarantine(&b, format!("content hashes to {sha}"), &mut r)?;
            }
        }
        for m in self.all_manifests() {
            r.manifests += 1;
            let parsed: std::result::Result<Manifest, String> = fs::read(&m)
                .map_err(|e| e.to_string())
                .and_then(|b| serde_json::from_slice(&b).map_err(|e| e.to_string()));
            match parsed {
                Err(e) => self.quarantine(&m, format!("unreadable manifest: {e}"), &mut r)?,
                Ok(man) => {
                    let stem = m.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                    let missing = man
                        .outputs
                        .iter()
                        .find(|(_, f)| bad_blobs.contains(&f.sha256) || !self.blob_path(&f.sha256).exists());
                    if stem != man.key {
                        self.quarantine(&m, format!("manifest is for key {}", man.key), &mut r)?;
                    } else if let Some((name, f)) = missing {
                        self.quarantine(
                            &m,
                            format!("output {name} (blob {}) is missing or corrupt", f.sha256),
                            &mut r,
                        )?;
                    }
                }
            }
        }
        Ok(r)
    }

    /// Remove every manifest whose key is not in `keys`, then every blob that neither `blobs`
    /// nor a kept manifest names. What to keep is decided above the store ([`crate::gc`]).
    pub fn sweep(&self, keys: &BTreeSet<String>, blobs: &BTreeSet<String>) -> Result<GcReport> {
        let mut blobs = blobs.clone();
        let mut rep = GcReport::default();
        for m in self.all_manifests() {
            let stem = m.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            if keys.contains(&stem) {
                rep.manifests_kept += 1;
                if let Ok(Some(man)) = self.manifest(&stem) {
                    blobs.extend(man.outputs.values().map(|f| f.sha256.clone()));
                }
            } else {
                fs::remove_file(&m).map_err(io(&m))?;
                rep.manifests_removed += 1;
            }
        }
        for b in self.all_blobs() {
            let name = b.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            if blobs.contains(&name) {
                rep.blobs_kept += 1;
            } else {
                rep.bytes_freed += fs::metadata(&b).map(|m| m.len()).unwrap_or(0);
                fs::remove_file(&b).map_err(io(&b))?;
                rep.blobs_removed += 1;
            }
        }
        Ok(rep)
    }
}

fn unique_stamp() -> String {
    format!("{}-{}", std::process::id(), unique())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::key::KEY_FORMAT;

    fn material() -> KeyMaterial {
        KeyMaterial {
            format: KEY_FORMAT,
            kind: "k".into(),
            kind_version: 1,
            code: "0".into(),
            params: serde_json::json!({}),
            seed: 0,
            inputs: BTreeMap::new(),
            input_ids: None,
            input_keys: None,
            numeric: None,
        }
    }

    #[test]
    fn publish_then_cached_then_corruption_is_quarantined() {
        let dir = tempfile::tempdir().unwrap();
        let s = Store::open(dir.path()).unwrap();
        let scratch = s.scratch("k1").unwrap();
        std::fs::write(scratch.join("a.txt"), b"hello").unwrap();
        let e = s.ingest(&scratch.join("a.txt")).unwrap();
        assert_eq!(e.size, 5);
        let m =
            s.publish("k1", "a", BTreeMap::from([("a.txt".to_string(), e.clone())]), vec![], material(), None).unwrap();
        assert_eq!(s.cached("k1"), Some(m));
        assert!(s.verify().unwrap().quarantined.is_empty());
        std::fs::write(s.blob_path(&e.sha256), b"HELLO").unwrap();
        let r = s.verify().unwrap();
        assert_eq!(r.quarantined.len(), 2, "the blob and the manifest that names it: {r:?}");
        assert!(s.cached("k1").is_none());
        assert!(s.verify().unwrap().quarantined.is_empty(), "clean after quarantine");
    }

    #[test]
    fn lock_is_exclusive_across_handles() {
        let dir = tempfile::tempdir().unwrap();
        let s = Store::open(dir.path()).unwrap();
        let held = s.lock("k").unwrap();
        let p = dir.path().join("locks/k");
        let f = File::options().write(true).open(&p).unwrap();
        assert!(f.try_lock().is_err());
        drop(held);
        assert!(f.try_lock().is_ok());
    }
}
