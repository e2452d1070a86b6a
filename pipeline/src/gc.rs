//! Garbage collection, above the store, the lockfiles and the registry: what the recorded
//! lockfiles and registries of a store reach is kept, the rest is swept ([`Store::sweep`]).

use std::collections::BTreeSet;

use crate::lockfile::Lockfile;
use crate::registry::Registry;
use crate::store::{GcReport, Store};
use crate::Result;

/// Remove every manifest and blob of `store` that its recorded lockfiles and registries
/// ([`Store::roots`]; plus `extra_keys` and `extra_blobs`) do not reach. A root that cannot be
/// read keeps nothing (it may have moved; `mmots store gc` is run again once it is back).
pub fn gc(store: &Store, extra_keys: &BTreeSet<String>, extra_blobs: &BTreeSet<String>) -> Result<GcReport> {
    let mut keys = extra_keys.clone();
    let mut blobs = extra_blobs.clone();
    let roots = store.roots()?;
    for l in &roots.lockfiles {
        if let Ok(lf) = Lockfile::read(l) {
            keys.extend(lf.instances.iter().map(|i| i.key.clone()));
        }
    }
    for reg in &roots.registries {
        if let Ok(r) = Registry::open(reg) {
            blobs.extend(r.all_blobs());
        }
    }
    store.sweep(&keys, &blobs)
}
