//! Stage keys: sha256 over a versioned canonical encoding of everything that determines a
//! stage's output (its kind and the kind's version, the code identity, its resolved
//! parameters, its seed, the numeric environment if its floats
//! depend on it, and the content digests of its inputs).
//!
//! The encoding is JSON with object keys sorted (serde_json's map is ordered) behind a format
//! tag; raise [`KEY_FORMAT`] if the encoding itself ever changes. Because inputs enter by
//! content digest, an upstream stage that reruns and produces the same bytes leaves every key
//! below it unchanged (early cutoff).

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::error::{io, Result};

/// Version of the key encoding. 2: the scenario block left the material (it is a `scenario`
/// stage's params) and every kind has its own code identity.
pub const KEY_FORMAT: u32 = 2;

/// Everything a key is made of; kept in manifests and lockfiles so that `status` can say
/// which part changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeyMaterial {
    /// [`KEY_FORMAT`].
    pub format: u32,
    /// Kind name.
    pub kind: String,
    /// The kind's behaviour version.
    pub kind_version: u32,
    /// Code identity of the stage crate (its version).
    pub code: String,
    /// Resolved parameters.
    pub params: Value,
    /// Seed.
    pub seed: u64,
    /// Input name -> content digests of the upstream artifacts, in plan order.
    pub inputs: BTreeMap<String, Vec<String>>,
    /// Input name -> the upstream instance ids, for kinds whose output names them (a report
    /// labels its figures by instance); absent for every other kind, whose keys it leaves as
    /// they were.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_ids: Option<BTreeMap<String, Vec<String>>>,
    /// Input name -> the upstream stage keys, for the same kinds (a report names the key each
    /// figure came from, so an upstream whose key moved while its bytes did not still gives
    /// another report); absent for every other kind.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_keys: Option<BTreeMap<String, Vec<String>>>,
    /// The numeric environment (see [`crate::Kinds::with_numeric`]), for kinds whose float
    /// results depend on the kernels they run on; absent for every other kind, whose keys it
    /// leaves as they were.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub numeric: Option<Value>,
}

impl KeyMaterial {
    /// The canonical bytes that are hashed.
    pub fn canonical(&self) -> Vec<u8> {
        let mut out = format!("mmots-stage-key/v{KEY_FORMAT}\n").into_bytes();
        out.extend(serde_json::to_vec(&serde_json::to_value(self).expect("serialisable")).expect("serialisable"));
        out
    }

    /// The key: lower-case hex sha256 of [`KeyMaterial::canonical`].
    pub fn key(&self) -> String {
        hex(&Sha256::digest(self.canonical()))
    }

    /// What differs from `old`, in words, for `mmots status`.
    pub fn diff(&self, old: &KeyMaterial) -> Vec<String> {
        let mut why = Vec::new();
        if self.format != old.format {
            why.push(format!("key format {} -> {}", old.format, self.format));
        }
        if self.kind != old.kind {
            why.push(format!("kind {} -> {}", old.kind, self.kind));
        }
        if self.kind_version != old.kind_version || self.code != old.code {
            why.push(format!(
                "code changed ({} v{} -> {} v{})",
                old.code, old.kind_version, self.code, self.kind_version
            ));
        }
        if self.params != old.params {
            let mut d = Vec::new();
            diff_values("", &old.params, &self.params, &mut d);
            why.push(format!("params changed: {}", d.join(", ")));
        }
        if self.seed != old.seed {
            why.push(format!("seed {} -> {}", old.seed, self.seed));
        }
        if self.numeric != old.numeric {
            let mut d = Vec::new();
            let (o, n) = (old.numeric.clone().unwrap_or(Value::Null), self.numeric.clone().unwrap_or(Value::Null));
            diff_values("numeric", &o, &n, &mut d);
            why.push(format!("numeric environment changed: {}", d.join(", ")));
        }
        for (name, digests) in &self.inputs {
            if old.inputs.get(name) != Some(digests) {
                why.push(format!("input '{name}' changed"));
            } else if self.input_keys.as_ref().map(|k| k.get(name)) != old.input_keys.as_ref().map(|k| k.get(name)) {
                why.push(format!("input '{name}' has another key (the same bytes)"));
            }
        }
        why
    }
}

/// What a kind's params put in its key, declared: every field of `p` as serde writes it,
/// except a field at its default, unless `always` names it. A field (a dotted path for one in
/// a nested struct, e.g. `select.score`) is at its default when the params without it
/// deserialise to `p` again, so a field added later with a serde default leaves every
/// earlier key alone, with no `skip_serializing_if`. `always` lists the fields with a default
/// that entered the key before, each with everything below it (a required field is always
/// kept: without it nothing deserialises).
pub fn key_params<P: Serialize + serde::de::DeserializeOwned + PartialEq>(p: &P, always: &[&str]) -> Value {
    let mut v = serde_json::to_value(p).expect("params serialise");
    let mut paths = Vec::new();
    object_paths(&v, "", &mut paths);
    // Children before their parents: a nested struct whose fields are all at their defaults
    // is then itself judged whole.
    for path in paths.iter().rev() {
        // A declared path keeps itself and everything below it.
        if always.iter().any(|a| path == a || path.strip_prefix(a).is_some_and(|r| r.starts_with('.'))) {
            continue;
        }
        let mut w = v.clone();
        if remove_path(&mut w, path) && serde_json::from_value::<P>(w.clone()).is_ok_and(|q| q == *p) {
            v = w;
        }
    }
    v
}

/// Every key path of the objects in `v`, parents before their children (not into arrays).
fn object_paths(v: &Value, prefix: &str, out: &mut Vec<String>) {
    if let Value::Object(m) = v {
        for (k, child) in m {
            let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            out.push(path.clone());
            object_paths(child, &path, out);
        }
    }
}

/// Remove the dotted `path` from `v`; false when it is not there.
fn remove_path(v: &mut Value, path: &str) -> bool {
    let (parent, last) = match path.rsplit_once('.') {
        Some((a, b)) => (Some(a), b),
        None => (None, path),
    };
    let mut at = v;
    if let Some(parent) = parent {
        for k in parent.split('.') {
            match at.get_mut(k) {
                Some(next) => at = next,
                None => return false,
            }
        }
    }
    at.as_object_mut().is_some_and(|m| m.remove(last).is_some())
}

fn diff_values(path: &str, old: &Value, new: &Value, out: &mut Vec<String>) {
    diff_present(path, Some(old), Some(new), out)
}

/// `diff_values` where a side may lack the field: a field left out and one written as `null`
/// give other keys, so they are told apart (`absent`).
fn diff_present(path: &str, old: Option<&Value>, new: Option<&Value>, out: &mut Vec<String>) {
    match (old, new) {
        (Some(Value::Object(a)), Some(Value::Object(b))) => {
            let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
            for k in keys {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                diff_present(&p, a.get(k), b.get(k), out);
            }
        }
        (a, b) if a != b => {
            let show = |v: Option<&Value>| v.map_or_else(|| "absent".to_string(), Value::to_string);
            out.push(format!("{path} {} -> {}", show(a), show(b)))
        }
        _ => {}
    }
}

/// Lower-case hex of bytes.
pub fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    bytes.iter().fold(String::with_capacity(bytes.len() * 2), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// sha256 of bytes, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// sha256 and size of a file, streamed.
pub fn hash_file(path: &Path) -> Result<(String, u64)> {
    let mut f = std::fs::File::open(path).map_err(io(path))?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut size = 0u64;
    loop {
        let n = f.read(&mut buf).map_err(io(path))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
        size += n as u64;
    }
    Ok((hex(&h.finalize()), size))
}

/// Digest of a set of output files (name -> sha256): what downstream keys depend on.
pub fn outputs_digest(files: &BTreeMap<String, String>) -> String {
    sha256_hex(&serde_json::to_vec(files).expect("serialisable"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Inner {
        every: u32,
        #[serde(default)]
        score: u8,
        #[serde(default)]
        max_steps: Option<u32>,
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct P {
        steps: u32,
        #[serde(default = "ten")]
        batch: u32,
        #[serde(default)]
        gap: Option<f64>,
        #[serde(default)]
        select: Option<Inner>,
        #[serde(default)]
        added_later: bool,
    }

    fn ten() -> u32 {
        10
    }

    #[test]
    fn a_field_at_its_default_stays_out_of_the_key_unless_declared() {
        let p = P { steps: 5, batch: 10, gap: None, select: None, added_later: false };
        // `batch` was in the key before: declared; the rest at their defaults stay out.
        assert_eq!(key_params(&p, &["batch"]), serde_json::json!({"steps": 5, "batch": 10}));
        let q = P { gap: Some(2.5), added_later: true, ..p };
        assert_eq!(
            key_params(&q, &["batch"]),
            serde_json::json!({"steps": 5, "batch": 10, "gap": 2.5, "added_later": true})
        );
        // Nested: a declared path stays (as null), a default one goes, a required one stays.
        let s = P { select: Some(Inner { every: 50, score: 0, max_steps: None }), ..q };
        let v = key_params(&s, &["batch", "select.max_steps"]);
        assert_eq!(v["select"], serde_json::json!({"every": 50, "max_steps": null}));
    }
    use proptest::prelude::*;
    use serde_json::json;

    fn base() -> KeyMaterial {
        KeyMaterial {
            format: KEY_FORMAT,
            kind: "rollout".into(),
            kind_version: 1,
            code: "0.1.0".into(),
            params: json!({"episodes": 4, "policy": "scripted"}),
            seed: 0,
            inputs: BTreeMap::from([("scenario".to_string(), vec!["ab".to_string()])]),
            input_ids: None,
            input_keys: None,
            numeric: None,
        }
    }

    #[test]
    fn object_key_order_does_not_matter() {
        let a: Value = serde_json::from_str(r#"{"b": 1, "a": {"y": 2, "x": 3}}"#).unwrap();
        let b: Value = serde_json::from_str(r#"{"a": {"x": 3, "y": 2}, "b": 1}"#).unwrap();
        let (mut ka, mut kb) = (base(), base());
        ka.params = a;
        kb.params = b;
        assert_eq!(ka.key(), kb.key());
    }

    #[test]
    fn diff_names_what_changed() {
        let mut b = base();
        b.params["episodes"] = json!(6);
        b.kind_version = 2;
        let why = b.diff(&base());
        assert_eq!(why, ["code changed (0.1.0 v1 -> 0.1.0 v2)", "params changed: episodes 4 -> 6"]);
        let mut c = base();
        c.numeric = Some(json!({"mode": "fast"}));
        let mut d = base();
        d.numeric = Some(json!({"mode": "reproducible"}));
        assert_eq!(c.diff(&d), ["numeric environment changed: numeric.mode \"reproducible\" -> \"fast\""]);
    }

    #[test]
    fn a_key_without_a_numeric_environment_is_what_it_was() {
        // The encoding of kinds that do not depend on the kernels is unchanged: old stores
        // and lockfiles stay valid for them.
        let text = String::from_utf8(base().canonical()).unwrap();
        assert!(!text.contains("numeric"), "{text}");
    }

    proptest! {
        /// A key changes exactly when one of its inputs changes.
        #[test]
        fn key_changes_exactly_when_an_input_changes(
            field in 0usize..8, episodes in 0u64..1000, seed in 0u64..1000, digest in "[0-9a-f]{8}", v in 1u32..5,
        ) {
            let a = base();
            let mut b = base();
            match field {
                0 => b.params["episodes"] = json!(episodes),
                1 => b.seed = seed,
                2 => b.inputs.insert("scenario".into(), vec![digest.clone()]).map(|_| ()).unwrap_or(()),
                3 => b.kind_version = v,
                4 => b.code = format!("0.{v}.0"),
                6 => b.numeric = Some(json!({"mode": "fast", "cpu": digest})),
                _ => {}
            }
            prop_assert_eq!(a == b, a.key() == b.key());
        }
    }
}
