//! The key of an instance: its material from its kind, params, seed and inputs' digests.

use super::*;

/// The key material of `inst` given its inputs' manifests.
pub fn material(plan: &Plan, inst: &Instance, kinds: &Kinds, inputs: &BTreeMap<String, Vec<&Manifest>>) -> KeyMaterial {
    let kind = kinds.get(&inst.kind).expect("planned kinds exist");
    let input_ids = kind.reads_input_ids().then(|| {
        inst.inputs
            .iter()
            .map(|(k, v)| (k.clone(), v.iter().map(|&i| plan.instances[i].id.clone()).collect()))
            .collect()
    });
    KeyMaterial {
        format: KEY_FORMAT,
        kind: inst.kind.clone(),
        kind_version: kind.version(),
        code: kind.code().to_string(),
        params: inst.params.clone(),
        seed: inst.seed,
        inputs: inputs.iter().map(|(k, v)| (k.clone(), v.iter().map(|m| m.output_digest.clone()).collect())).collect(),
        input_ids,
        input_keys: kind
            .reads_input_ids()
            .then(|| inputs.iter().map(|(k, v)| (k.clone(), v.iter().map(|m| m.key.clone()).collect())).collect()),
        numeric: kind.numeric(&inst.params).then(|| kinds.numeric_identity().cloned()).flatten(),
    }
}

/// The key of instance `i` when the manifest of every input is in `stored` (indexed like the
/// plan's instances).
pub fn key_if_stored(plan: &Plan, kinds: &Kinds, i: usize, stored: &[Option<Manifest>]) -> Option<String> {
    let inst = &plan.instances[i];
    Some(material(plan, inst, kinds, &inputs_of(inst, stored)?).key())
}

/// The inputs of `inst` that `manifests` has no manifest for, as instance indices.
pub(super) fn missing_inputs<'a>(
    inst: &'a Instance,
    manifests: &'a [Option<Manifest>],
) -> impl Iterator<Item = usize> + 'a {
    inst.inputs.values().flatten().copied().filter(|&u| manifests[u].is_none())
}

/// What each instance waits for before an executor starts it: for the instances `runs`
/// selects, their inputs that `waits_for` keeps; nothing for the others.
pub(super) fn dependencies(
    plan: &Plan,
    runs: impl Fn(usize) -> bool,
    waits_for: impl Fn(usize) -> bool,
) -> Vec<Vec<usize>> {
    (0..plan.instances.len())
        .map(|i| match runs(i) {
            true => plan.instances[i].inputs.values().flatten().copied().filter(|&u| waits_for(u)).collect(),
            false => Vec::new(),
        })
        .collect()
}

/// Copies of the manifests of `inst`'s inputs by input name, every one of which `manifests`
/// must hold (the caller checked, or just put them there).
pub(super) fn owned_inputs(inst: &Instance, manifests: &[Option<Manifest>]) -> BTreeMap<String, Vec<Manifest>> {
    let refs = inputs_of(inst, manifests).expect("every input in the store");
    refs.into_iter().map(|(name, ms)| (name, ms.into_iter().cloned().collect())).collect()
}

/// The manifests of `inst`'s inputs by input name, when all of them are in `manifests`.
pub(super) fn inputs_of<'m>(
    inst: &Instance,
    manifests: &'m [Option<Manifest>],
) -> Option<BTreeMap<String, Vec<&'m Manifest>>> {
    let mut out = BTreeMap::new();
    for (name, ups) in &inst.inputs {
        let ms: Option<Vec<&Manifest>> = ups.iter().map(|&u| manifests[u].as_ref()).collect();
        out.insert(name.clone(), ms?);
    }
    Some(out)
}

/// The manifests of the plan's instances that `store` holds, found by walking the plan (the
/// instances below a missing one stay `None`).
pub fn stored_manifests(plan: &Plan, kinds: &Kinds, store: &Store) -> Vec<Option<Manifest>> {
    let Ok(ms) = manifests_by(plan, kinds, |k| Ok::<_, std::convert::Infallible>(store.cached(k)));
    ms
}

/// The manifests of the plan's instances that `find` gives by key, found by walking the plan
/// (the instances below a missing one stay `None`); the first error of `find` is returned.
pub fn manifests_by<E>(
    plan: &Plan,
    kinds: &Kinds,
    mut find: impl FnMut(&str) -> std::result::Result<Option<Manifest>, E>,
) -> std::result::Result<Vec<Option<Manifest>>, E> {
    let mut ms: Vec<Option<Manifest>> = vec![None; plan.instances.len()];
    for i in 0..plan.instances.len() {
        ms[i] = match key_if_stored(plan, kinds, i, &ms) {
            Some(k) => find(&k)?,
            None => None,
        };
    }
    Ok(ms)
}

/// The planned key of every instance: its key material with each input's content digest
/// replaced by that input's planned key. It depends only on the plan and the code (not on
/// what the store holds), so it names a computation before its inputs exist: a cluster job is
/// submitted under it and checks it before running, and two submitters of the same plan find
/// each other's queued jobs by it.
pub fn planned_keys(plan: &Plan, kinds: &Kinds) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(plan.instances.len());
    for inst in &plan.instances {
        let mut mat = material(plan, inst, kinds, &BTreeMap::new());
        mat.inputs = inst
            .inputs
            .iter()
            .map(|(k, v)| (k.clone(), v.iter().map(|&u| format!("planned:{}", out[u])).collect()))
            .collect();
        out.push(mat.key());
    }
    out
}
