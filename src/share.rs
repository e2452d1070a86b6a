//! Sharing: `mmots remote ...`, `mmots datasets push|pull|list --remote`, `mmots store
//! push|pull`, `mmots run --remote [--push]`, and data sets as Minari data sets
//! (`datasets export|import --format minari`).

use std::path::Path;

use anyhow::{bail, Context, Result};
use clap::{Subcommand, ValueEnum};
use mmots_pipeline::registry::{parse_ref, DatasetManifest};
use mmots_pipeline::{Manifest, Plan, Registry, Store};
use mmots_remote::cache::{push_artifact, RemoteCache};
use mmots_remote::config::{default_path, RemoteSpec, Remotes};
use mmots_remote::{datasets, Remote};

/// `mmots remote`.
#[derive(Debug, Subcommand)]
pub enum RemoteCmd {
    /// Name a remote: s3://bucket/prefix or file:///absolute/path. Credentials are never
    /// stored: they come from AWS_ACCESS_KEY_ID and AWS_SECRET_ACCESS_KEY.
    Add {
        /// Its name.
        name: String,
        /// s3://bucket/prefix or file:///absolute/path.
        url: String,
        /// The S3 endpoint, for a server other than AWS (default: $AWS_ENDPOINT_URL).
        #[arg(long)]
        endpoint: Option<String>,
        /// The S3 region (default: $AWS_REGION, else us-east-1).
        #[arg(long)]
        region: Option<String>,
    },
    /// The named remotes and the file they are in.
    List,
    /// Forget a named remote (nothing on the remote is touched).
    Remove {
        /// Its name.
        name: String,
    },
}

/// A data set's format on disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// The files as they are, with manifest.json (pyarrow and polars read them).
    Folder,
    /// Minari's Arrow layout, one data set per vehicle role (minari.load_dataset reads it).
    Minari,
}

/// `mmots remote ...`.
pub fn remote_cmd(c: &RemoteCmd) -> Result<()> {
    let path = default_path();
    let mut remotes = Remotes::read(&path)?;
    match c {
        RemoteCmd::Add { name, url, endpoint, region } => {
            remotes
                .add(name, RemoteSpec { url: url.clone(), endpoint: endpoint.clone(), region: region.clone() })
                .map_err(anyhow::Error::msg)?;
            remotes.write(&path)?;
            say!("remote {name}: {url} (in {})", path.display());
        }
        RemoteCmd::List => {
            if remotes.remotes.is_empty() {
                say!("no remotes in {}", path.display());
            }
            for (name, s) in &remotes.remotes {
                let mut extra = String::new();
                if let Some(e) = &s.endpoint {
                    extra.push_str(&format!("  endpoint {e}"));
                }
                if let Some(r) = &s.region {
                    extra.push_str(&format!("  region {r}"));
                }
                say!("{name:<16} {}{extra}", s.url);
            }
        }
        RemoteCmd::Remove { name } => {
            if remotes.remotes.remove(name).is_none() {
                bail!("{}: no remote named '{name}'", path.display());
            }
            remotes.write(&path)?;
            say!("removed remote {name}");
        }
    }
    Ok(())
}

/// Open the remote a REMOTE argument names (a name of the remotes file, or a URL) and check
/// that it answers.
pub fn open_remote(arg: &str) -> Result<Remote> {
    let path = default_path();
    let (label, spec) = Remotes::read(&path)?.resolve(arg, &path)?;
    let r = Remote::open(&label, &spec)?;
    r.check()?;
    Ok(r)
}

fn mib(bytes: u64) -> String {
    format!("{:.2} MiB", bytes as f64 / (1 << 20) as f64)
}

/// The line that says what a push or pull moved.
fn say(m: &datasets::Moved, r: &Remote, dry_run: bool, push: bool) {
    let (dir, verb, other, done, had) = match (push, dry_run) {
        (true, true) => ("->", "would send", "already there", "would publish it", "the remote already has it"),
        (true, false) => ("->", "sent", "already there", "published", "the remote already has it"),
        (false, true) => ("<-", "would receive", "already here", "would register it", "already registered here"),
        (false, false) => ("<-", "received", "already here", "registered", "already registered here"),
    };
    let state = if m.published { done } else { had };
    say!("{} {dir} {}: {verb} {} file(s), {} ({} {other}); {state}", m.id, r.label(), m.files, mib(m.bytes), m.present);
}

/// `mmots datasets push`.
pub fn push(
    reference: &str,
    remote: &str,
    target: Option<&str>,
    dry_run: bool,
    store: &Store,
    reg: &Registry,
) -> Result<()> {
    let r = open_remote(remote)?;
    say(&datasets::push(&r, reg, store, reference, target, dry_run)?, &r, dry_run, true);
    Ok(())
}

/// `mmots datasets pull`.
pub fn pull(reference: &str, remote: &str, dry_run: bool, store: &Store, reg: &Registry) -> Result<()> {
    let r = open_remote(remote)?;
    say(&datasets::pull(&r, reg, store, reference, dry_run)?, &r, dry_run, false);
    Ok(())
}

/// `mmots datasets list --remote`.
pub fn list_remote(remote: &str) -> Result<()> {
    let r = open_remote(remote)?;
    let all = datasets::list(&r)?;
    if all.is_empty() {
        say!("no data sets on {}", r.label());
    }
    for l in all {
        let m = &l.manifest;
        let bytes: u64 = m.files.iter().map(|f| f.size).sum();
        say!("{:<28} {} rows, {} episodes, {}, content {}", m.id, m.rows, m.episodes, mib(bytes), &l.content[..12]);
    }
    Ok(())
}

/// The trajectory file of a data set (its one Parquet file).
fn trajectory_file(m: &DatasetManifest) -> Result<&mmots_pipeline::registry::DatasetFile> {
    let mut pq = m.files.iter().filter(|f| f.name.ends_with(".parquet"));
    match (pq.next(), pq.next()) {
        (Some(f), None) => Ok(f),
        _ => bail!(
            "{}: a Minari export needs exactly one Parquet file, it has {:?}",
            m.id,
            m.files.iter().map(|f| &f.name).collect::<Vec<_>>()
        ),
    }
}

/// `mmots datasets export NAME --format minari`.
pub fn export_minari(reference: &str, dir: &Path, store: &Store, reg: &Registry) -> Result<()> {
    let (n, v) = parse_ref(reference);
    let m = reg.show(&n, v)?;
    let problems = reg.verify(store, &m.name, Some(m.version))?;
    if !problems.is_empty() {
        bail!("{}: refusing to export: {}", m.id, problems.join("; "));
    }
    let f = trajectory_file(&m)?;
    let manifest = serde_json::to_value(&m)?;
    // The data set's other files (dataset.json) travel as text in the Minari metadata.
    let mut extra = std::collections::BTreeMap::new();
    for o in m.files.iter().filter(|o| o.name != f.name) {
        let p = store.blob_path(&o.sha256);
        let text = std::fs::read_to_string(&p).with_context(|| {
            format!(
                "{}: file {} of {} is not text; a Minari export carries only text beside the Parquet file",
                p.display(),
                o.name,
                m.id
            )
        })?;
        extra.insert(o.name.clone(), text);
    }
    let written = mmots_traj::minari::export(&store.blob_path(&f.sha256), dir, &m.name, m.version, &manifest, &extra)
        .with_context(|| format!("exporting {} as Minari data sets", m.id))?;
    for w in &written {
        say!("{}: {} episodes, {} steps in {}", w.id, w.episodes, w.steps, w.dir.display());
    }
    say!(
        "load with: MINARI_DATASETS_PATH={} python -c 'import minari; d = minari.load_dataset(\"{}\"); print(d.total_episodes)'",
        dir.display(),
        written.first().map_or(String::new(), |w| w.id.clone())
    );
    Ok(())
}

/// `mmots datasets import DIR --format minari`: rebuild the trajectory file from the Minari data
/// sets of one export and register it under the name and version it was exported from, after
/// checking that it is the exported file byte for byte.
pub fn import_minari(dir: &Path, store: &Store, reg: &Registry) -> Result<()> {
    let dirs = mmots_traj::minari::find(dir)?;
    let tmp = store.root().join("tmp").join(format!("minari-import.{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).with_context(|| format!("{}", tmp.display()))?;
    let result = (|| -> Result<(DatasetManifest, bool, Vec<String>)> {
        let probe = tmp.join("rebuilt.parquet");
        let imported = mmots_traj::minari::import(&dirs, &probe)?;
        let m: DatasetManifest = serde_json::from_value(imported.manifest.clone()).with_context(|| {
            format!("{}: `mmots.dataset` is not a data-set manifest", dirs[0].join("data/metadata.json").display())
        })?;
        let f = trajectory_file(&m)?;
        std::fs::rename(&probe, tmp.join(&f.name)).with_context(|| format!("{}", tmp.display()))?;
        for (name, text) in &imported.extra {
            if name.contains('/') || name.starts_with('.') || name == &f.name {
                bail!(
                    "{}: `mmots.files` names '{name}', not a plain file name",
                    dirs[0].join("data/metadata.json").display()
                );
            }
            std::fs::write(tmp.join(name), text).with_context(|| format!("{}", tmp.join(name).display()))?;
        }
        let (m, new) = reg.import_manifest(store, m, &tmp).map_err(|e| {
            anyhow::anyhow!(
                "{e}\n(the file rebuilt from {} is not the one exported: the Minari data sets were changed, or one \
                 role is missing)",
                dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
            )
        })?;
        Ok((m, new, imported.ids))
    })();
    let _ = std::fs::remove_dir_all(&tmp);
    let (m, new, ids) = result?;
    say!("imported {} from {}{}", m.id, ids.join(", "), if new { "" } else { " (already registered)" });
    Ok(())
}

/// The manifests of a plan's instances found in `store`, else on the remote (walking the plan:
/// an instance is known once its inputs are).
fn resolve(
    plan: &Plan,
    kinds: &mmots_pipeline::Kinds,
    store: &Store,
    cache: Option<&RemoteCache<'_>>,
) -> Result<Vec<Option<Manifest>>> {
    mmots_pipeline::run::manifests_by(plan, kinds, |k| match store.cached(k) {
        Some(m) => Ok(Some(m)),
        None => match cache {
            Some(c) => c.manifest(k),
            None => Ok(None),
        },
    })
    .map_err(anyhow::Error::from)
}

/// Upload every instance of `plan` that the store holds and the remote lacks.
pub fn push_plan(plan: &Plan, kinds: &mmots_pipeline::Kinds, store: &Store, r: &Remote, dry_run: bool) -> Result<()> {
    let ms = resolve(plan, kinds, store, None)?;
    let (mut n, mut files, mut bytes, mut missing) = (0, 0, 0, 0);
    for (inst, m) in plan.instances.iter().zip(&ms) {
        let Some(m) = m else {
            missing += 1;
            continue;
        };
        let p = push_artifact(r, store, m, dry_run).with_context(|| format!("pushing {}", inst.id))?;
        if p.published {
            n += 1;
            files += p.files;
            bytes += p.bytes;
        }
    }
    let verb = if dry_run { "would push" } else { "pushed" };
    say!(
        "{}: {verb} {n} artifact(s), {files} file(s), {} to {}; {} already there; {missing} not in the store",
        plan.name,
        mib(bytes),
        r.label(),
        ms.iter().flatten().count() - n
    );
    Ok(())
}

/// `mmots store pull SPEC REMOTE`: download every instance of the plan that the remote has and
/// the store lacks (each file verified).
pub fn pull_plan(plan: &Plan, kinds: &mmots_pipeline::Kinds, store: &Store, r: &Remote, dry_run: bool) -> Result<()> {
    let cache = RemoteCache { remote: r };
    let ms = resolve(plan, kinds, store, Some(&cache))?;
    let (mut n, mut files, mut bytes, mut here) = (0, 0, 0u64, 0);
    for (inst, m) in plan.instances.iter().zip(&ms) {
        let Some(m) = m else { continue };
        if store.cached(&m.key).is_some() {
            here += 1;
            continue;
        }
        n += 1;
        if dry_run {
            bytes += m.outputs.values().filter(|f| !store.blob_path(&f.sha256).exists()).map(|f| f.size).sum::<u64>();
            continue;
        }
        let (f, b) = cache.download(m, store).with_context(|| format!("pulling {}", inst.id))?;
        files += f;
        bytes += b;
    }
    let missing = ms.iter().filter(|m| m.is_none()).count();
    let verb = if dry_run { "would fetch" } else { "fetched" };
    say!(
        "{}: {verb} {n} artifact(s), {files} file(s), {} from {}; {here} already here; {missing} on neither",
        plan.name,
        mib(bytes),
        r.label()
    );
    Ok(())
}
