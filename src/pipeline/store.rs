//! `mmots store ...` and `mmots datasets ...`.

use super::*;

/// `mmots store ...`.
pub fn store_cmd(c: &StoreCmd) -> Result<()> {
    match c {
        StoreCmd::Verify(p) => {
            let s = p.store()?;
            let r = s.verify()?;
            for (path, why) in &r.quarantined {
                say!("quarantined {}: {why}", path.display());
            }
            say!("{} blob(s) and {} manifest(s) checked, {} quarantined", r.blobs, r.manifests, r.quarantined.len());
            Ok(())
        }
        StoreCmd::Push(m) | StoreCmd::Pull(m) => {
            let (plan, kinds) = load(&m.spec, m.profile.as_deref(), m.numeric.mode()?, None)?;
            let store = m.places.store()?;
            let r = crate::share::open_remote(&m.remote)?;
            if matches!(c, StoreCmd::Push(_)) {
                crate::share::push_plan(&plan, &kinds, &store, &r, m.dry_run)
            } else {
                crate::share::pull_plan(&plan, &kinds, &store, &r, m.dry_run)
            }
        }
        StoreCmd::Gc(p) => {
            let s = p.store()?;
            let r = mmots_pipeline::gc::gc(&s, &BTreeSet::new(), &BTreeSet::new())?;
            say!(
                "kept {} manifest(s) and {} blob(s); removed {} manifest(s) and {} blob(s), {} bytes",
                r.manifests_kept,
                r.blobs_kept,
                r.manifests_removed,
                r.blobs_removed,
                r.bytes_freed
            );
            Ok(())
        }
    }
}

/// `mmots datasets ...`.
pub fn datasets_cmd(c: &DatasetsCmd) -> Result<()> {
    match c {
        DatasetsCmd::List { remote: Some(r), .. } => crate::share::list_remote(r)?,
        DatasetsCmd::List { remote: None, places: p } => {
            let reg = p.registry()?;
            for (name, versions) in reg.list()? {
                let m = reg.show(&name, None)?;
                say!("{name:<24} versions {:?}  latest {}: {} rows, {} episodes", versions, m.id, m.rows, m.episodes);
            }
        }
        DatasetsCmd::Show { name, places } => {
            let (n, v) = parse_ref(name);
            say!("{}", serde_json::to_string_pretty(&places.registry()?.show(&n, v)?)?);
        }
        DatasetsCmd::Verify { name, places } => {
            let (n, v) = parse_ref(name);
            let reg = places.registry()?;
            let m = reg.show(&n, v)?;
            let problems = reg.verify(&places.store()?, &n, Some(m.version))?;
            if !problems.is_empty() {
                bail!("{}: {}", m.id, problems.join("; "));
            }
            say!("{}: {} file(s) verified", m.id, m.files.len());
        }
        DatasetsCmd::Push { name, remote, as_, dry_run, places } => {
            crate::share::push(name, remote, as_.as_deref(), *dry_run, &places.store()?, &places.registry()?)?
        }
        DatasetsCmd::Pull { name, remote, dry_run, places } => {
            crate::share::pull(name, remote, *dry_run, &places.store()?, &places.registry()?)?
        }
        DatasetsCmd::Export { name, dir, format: crate::share::Format::Minari, places } => {
            crate::share::export_minari(name, dir, &places.store()?, &places.registry()?)?
        }
        DatasetsCmd::Export { name, dir, format: crate::share::Format::Folder, places } => {
            let (n, v) = parse_ref(name);
            let out = places.registry()?.export(&places.store()?, &n, v, dir)?;
            say!("exported to {}", out.display());
        }
        DatasetsCmd::Import { dir, format: crate::share::Format::Minari, places } => {
            crate::share::import_minari(dir, &places.store()?, &places.registry()?)?
        }
        DatasetsCmd::Import { dir, format: crate::share::Format::Folder, places } => {
            for (m, new) in places.registry()?.import_dir(&places.store()?, dir)? {
                say!("imported {}{}", m.id, if new { "" } else { " (already registered)" });
            }
        }
    }
    Ok(())
}
