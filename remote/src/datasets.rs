//! Data sets on a remote: `mmots datasets push|pull|list --remote`.
//!
//! A version on the remote is `datasets/<name>/v<N>.json` (the registry's manifest) with its
//! files under `blobs/`. A push uploads the blobs the remote lacks, then creates the manifest
//! only if no manifest is at that name and version (a conditional create), so a version is
//! immutable and a reader sees it whole or not at all; a push killed before the manifest leaves
//! only blobs, which the next push finds and does not send again. A pull downloads into the
//! store's `tmp/`, checks every file's sha256 and size, and registers nothing unless all match.

use std::collections::BTreeMap;

use bytes::Bytes;
use mmots_pipeline::registry::{parse_ref, DatasetManifest};
use mmots_pipeline::{Registry, Store};

use crate::{blob_rel, download_path, test_pause, Created, Error, Remote, Result};

/// Where a data set's version lives on a remote.
pub fn manifest_rel(name: &str, version: u32) -> String {
    format!("datasets/{name}/v{version}.json")
}

/// What a push or pull moved (or, with `dry_run`, would move).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Moved {
    /// `name@version` on the remote.
    pub id: String,
    /// Files sent or received.
    pub files: usize,
    /// Their bytes.
    pub bytes: u64,
    /// Files the other side already had.
    pub present: usize,
    /// Whether the manifest was published (push) or registered (pull) by this call; false
    /// when the remote or registry already had that version with this content.
    pub published: bool,
}

/// One version on a remote.
#[derive(Debug, Clone, PartialEq)]
pub struct Listed {
    /// Its manifest.
    pub manifest: DatasetManifest,
    /// Content digest (the files' hashes).
    pub content: String,
}

/// The versions of `name` on the remote, in order.
fn versions(remote: &Remote, name: &str) -> Result<Vec<u32>> {
    let mut v: Vec<u32> = remote
        .list(&format!("datasets/{name}/"))?
        .into_iter()
        .filter_map(|(p, _)| p.strip_prefix(&format!("datasets/{name}/v"))?.strip_suffix(".json")?.parse().ok())
        .collect();
    v.sort_unstable();
    Ok(v)
}

/// The manifest of `name@version` on the remote, parsed and checked against its path.
fn read_manifest(remote: &Remote, name: &str, version: u32) -> Result<Option<DatasetManifest>> {
    let rel = manifest_rel(name, version);
    let Some(bytes) = remote.get(&rel)? else { return Ok(None) };
    let m: DatasetManifest =
        serde_json::from_slice(&bytes).map_err(|e| remote.bad_object(&rel, format!("not a data-set manifest: {e}")))?;
    if m.name != name || m.version != version {
        return Err(remote.bad_object(&rel, format!("holds the manifest of {}@{}", m.name, m.version)));
    }
    Ok(Some(m))
}

/// Every data set on the remote: (name, versions) with each version's manifest.
pub fn list(remote: &Remote) -> Result<Vec<Listed>> {
    let mut names: BTreeMap<String, Vec<u32>> = BTreeMap::new();
    for (p, _) in remote.list("datasets/")? {
        let Some(rest) = p.strip_prefix("datasets/") else { continue };
        let Some((name, file)) = rest.split_once('/') else { continue };
        if let Some(v) = file.strip_prefix('v').and_then(|f| f.strip_suffix(".json")).and_then(|v| v.parse().ok()) {
            names.entry(name.to_string()).or_default().push(v);
        }
    }
    let mut out = Vec::new();
    for (name, mut vs) in names {
        vs.sort_unstable();
        for v in vs {
            if let Some(m) = read_manifest(remote, &name, v)? {
                out.push(Listed { content: m.content_digest(), manifest: m });
            }
        }
    }
    Ok(out)
}

/// Push `reference` (`NAME` or `NAME@V`, latest when no version) of the local registry to the
/// remote, under `target` (`NAME@V`, default the same name and version). Refused, with the next
/// free version, when the remote has that version with other content.
pub fn push(
    remote: &Remote,
    registry: &Registry,
    store: &Store,
    reference: &str,
    target: Option<&str>,
    dry_run: bool,
) -> Result<Moved> {
    let (name, version) = parse_ref(reference);
    let mut m = registry.show(&name, version)?;
    let problems = registry.verify(store, &m.name, Some(m.version))?;
    if !problems.is_empty() {
        return Err(Error::Pipeline(mmots_pipeline::Error::Dataset {
            name: m.id.clone(),
            message: format!("refusing to push: {}", problems.join("; ")),
        }));
    }
    let (tname, tversion) = match target {
        Some(t) => match parse_ref(t) {
            (n, Some(v)) if v > 0 => (n, v),
            _ => {
                return Err(Error::Remote {
                    remote: remote.label().into(),
                    message: format!("--as {t}: name a version, NAME@V with V >= 1"),
                })
            }
        },
        None => (m.name.clone(), m.version),
    };
    m.name = tname.clone();
    m.version = tversion;
    m.id = format!("{tname}@{tversion}");
    let content = m.content_digest();
    let refuse = |remote: &Remote, other: &DatasetManifest| -> Result<Moved> {
        let next = versions(remote, &tname)?.last().copied().unwrap_or(0) + 1;
        Err(remote.bad_object(
            &manifest_rel(&tname, tversion),
            format!(
                "{tname}@{tversion} is on the remote with other content (digest {}, this one {}); versions are \
                 immutable: push it as the next free version, --as {tname}@{next}",
                short(&other.content_digest()),
                short(&content)
            ),
        ))
    };
    let mut moved = Moved { id: m.id.clone(), ..Moved::default() };
    if let Some(existing) = read_manifest(remote, &tname, tversion)? {
        if existing.content_digest() == content {
            moved.present = m.files.len();
            return Ok(moved);
        }
        return refuse(remote, &existing);
    }
    for f in &m.files {
        let there = remote.head(&blob_rel(&f.sha256))?;
        if there == Some(f.size) {
            moved.present += 1;
            continue;
        }
        moved.files += 1;
        moved.bytes += f.size;
        if !dry_run {
            remote.put_blob(&f.sha256, f.size, &store.blob_path(&f.sha256))?;
        }
    }
    if dry_run {
        moved.published = true;
        return Ok(moved);
    }
    test_pause("manifest");
    let bytes = Bytes::from(serde_json::to_vec_pretty(&m).expect("serialisable"));
    match remote.create(&manifest_rel(&tname, tversion), bytes)? {
        Created::Written => moved.published = true,
        // Another pusher won the race: fine if it pushed this content.
        Created::Existed => match read_manifest(remote, &tname, tversion)? {
            Some(existing) if existing.content_digest() == content => {}
            Some(existing) => return refuse(remote, &existing),
            None => return Err(remote.bad_object(&manifest_rel(&tname, tversion), "exists but cannot be read")),
        },
    }
    Ok(moved)
}

/// Pull `reference` (`NAME` or `NAME@V`, latest on the remote when no version) into the store
/// and the registry, under the same name and version. Every file is verified before anything
/// is registered; on a mismatch nothing is.
pub fn pull(remote: &Remote, registry: &Registry, store: &Store, reference: &str, dry_run: bool) -> Result<Moved> {
    let (name, version) = parse_ref(reference);
    let version = match version {
        Some(v) => v,
        None => *versions(remote, &name)?.last().ok_or_else(|| Error::Remote {
            remote: remote.label().into(),
            message: format!("no data set '{name}' on the remote (`mmots datasets list --remote {}`)", remote.label()),
        })?,
    };
    let m = read_manifest(remote, &name, version)?.ok_or_else(|| Error::Remote {
        remote: remote.label().into(),
        message: format!(
            "no {name}@{version} on the remote (it has: {:?})",
            versions(remote, &name).unwrap_or_default()
        ),
    })?;
    let mut moved = Moved { id: m.id.clone(), ..Moved::default() };
    if let Ok(local) = registry.show(&name, Some(version)) {
        if local.content_digest() != m.content_digest() {
            return Err(Error::Pipeline(mmots_pipeline::Error::Dataset {
                name: m.id.clone(),
                message: format!(
                    "this registry ({}) has that version with other content; not pulled",
                    registry.dir().display()
                ),
            }));
        }
        if registry.verify(store, &name, Some(version))?.is_empty() {
            moved.present = m.files.len();
            return Ok(moved);
        }
    }
    let mut downloaded = Vec::new();
    let result = (|| -> Result<()> {
        for f in &m.files {
            let local = store.blob_path(&f.sha256);
            if std::fs::metadata(&local).is_ok_and(|md| md.len() == f.size) {
                moved.present += 1;
                continue;
            }
            moved.files += 1;
            moved.bytes += f.size;
            if dry_run {
                continue;
            }
            let tmp = download_path(store, &f.sha256);
            remote.get_blob(&f.sha256, f.size, &tmp).map_err(|e| match e {
                Error::Object { remote, object, message } => {
                    Error::Object { remote, object, message: format!("{message} (file {} of {})", f.name, m.id) }
                }
                other => other,
            })?;
            downloaded.push(tmp);
        }
        Ok(())
    })();
    if let Err(e) = result {
        for p in &downloaded {
            let _ = std::fs::remove_file(p);
        }
        return Err(e);
    }
    if dry_run {
        moved.published = true;
        return Ok(moved);
    }
    for p in &downloaded {
        store.ingest(p)?;
    }
    let (_, new) = registry.register(m)?;
    moved.published = new;
    Ok(moved)
}

fn short(digest: &str) -> &str {
    &digest[..12.min(digest.len())]
}
