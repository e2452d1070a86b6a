//! The artifact cache on a remote: `actions/<key>.json` (the store's manifest of a stage key)
//! with its files under `blobs/`. `mmots run --remote` consults it through [`RemoteCache`]
//! (the pipeline's [`SecondStore`]); `--push` and `mmots store push|pull` move a spec's
//! artifacts with [`push_artifact`] and [`RemoteCache::fetch`].

use bytes::Bytes;
use mmots_pipeline::key::outputs_digest;
use mmots_pipeline::store::MANIFEST_FORMAT;
use mmots_pipeline::{Manifest, SecondStore, Store};

use crate::{blob_rel, download_path, test_pause, Created, Remote, Result};

/// Where the manifest of `key` lives on a remote.
pub fn action_rel(key: &str) -> String {
    format!("actions/{key}.json")
}

/// A remote as the runner's second store.
#[derive(Debug)]
pub struct RemoteCache<'a> {
    /// The remote.
    pub remote: &'a Remote,
}

/// Check that `m`, read for `key`, is that key's manifest: its material hashes to the key and
/// its output digest is its outputs'.
pub fn check_manifest(m: &Manifest, key: &str) -> std::result::Result<(), String> {
    if m.format != MANIFEST_FORMAT {
        return Err(format!("manifest format {} is not {MANIFEST_FORMAT}", m.format));
    }
    if m.key != key || m.material.key() != key {
        return Err(format!("is not the manifest of key {key} (its material hashes to {})", m.material.key()));
    }
    let digests = m.outputs.iter().map(|(k, v)| (k.clone(), v.sha256.clone())).collect();
    if outputs_digest(&digests) != m.output_digest {
        return Err("its output digest does not match its outputs".into());
    }
    Ok(())
}

impl RemoteCache<'_> {
    /// The manifest of `key` on the remote, checked.
    pub fn manifest(&self, key: &str) -> Result<Option<Manifest>> {
        let rel = action_rel(key);
        let Some(bytes) = self.remote.get(&rel)? else { return Ok(None) };
        let m: Manifest =
            serde_json::from_slice(&bytes).map_err(|e| self.remote.bad_object(&rel, format!("not a manifest: {e}")))?;
        check_manifest(&m, key).map_err(|e| self.remote.bad_object(&rel, e))?;
        Ok(Some(m))
    }

    /// Download `m`'s blobs that `store` lacks (verified), then publish `m` there; returns the
    /// files and bytes received.
    pub fn download(&self, m: &Manifest, store: &Store) -> Result<(usize, u64)> {
        let mut got = Vec::new();
        let mut bytes = 0;
        for (name, f) in &m.outputs {
            if std::fs::metadata(store.blob_path(&f.sha256)).is_ok_and(|md| md.len() == f.size) {
                continue;
            }
            let tmp = download_path(store, &f.sha256);
            if let Err(e) = self.remote.get_blob(&f.sha256, f.size, &tmp) {
                for p in &got {
                    let _ = std::fs::remove_file(p);
                }
                return Err(match e {
                    crate::Error::Object { remote, object, message } => crate::Error::Object {
                        remote,
                        object,
                        message: format!("{message} (output {name} of {}, key {})", m.instance, short(&m.key)),
                    },
                    other => other,
                });
            }
            bytes += f.size;
            got.push(tmp);
        }
        for p in &got {
            store.ingest(p)?;
        }
        store.adopt(m)?;
        Ok((got.len(), bytes))
    }
}

impl SecondStore for RemoteCache<'_> {
    fn lookup(&self, key: &str) -> std::result::Result<Option<Manifest>, String> {
        self.manifest(key).map_err(|e| e.to_string())
    }

    fn fetch(&self, m: &Manifest, store: &Store) -> std::result::Result<(), String> {
        self.download(m, store).map(|_| ()).map_err(|e| e.to_string())
    }
}

/// What [`push_artifact`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Pushed {
    /// Files uploaded.
    pub files: usize,
    /// Their bytes.
    pub bytes: u64,
    /// Whether this call published the manifest (false: the remote had it).
    pub published: bool,
}

/// Upload the artifact `m` of `store`: the blobs the remote lacks, then the manifest (a
/// conditional create: a key's manifest on the remote is never replaced).
pub fn push_artifact(remote: &Remote, store: &Store, m: &Manifest, dry_run: bool) -> Result<Pushed> {
    let rel = action_rel(&m.key);
    let mut p = Pushed::default();
    if remote.head(&rel)?.is_some() {
        return Ok(p);
    }
    for f in m.outputs.values() {
        if remote.head(&blob_rel(&f.sha256))? == Some(f.size) {
            continue;
        }
        p.files += 1;
        p.bytes += f.size;
        if !dry_run {
            remote.put_blob(&f.sha256, f.size, &store.blob_path(&f.sha256))?;
        }
    }
    if dry_run {
        p.published = true;
        return Ok(p);
    }
    test_pause("manifest");
    let bytes = Bytes::from(serde_json::to_vec_pretty(m).expect("serialisable"));
    p.published = remote.create(&rel, bytes)? == Created::Written;
    Ok(p)
}

fn short(key: &str) -> &str {
    &key[..12.min(key.len())]
}
