//! What each instance would do now, without running anything.

use super::*;

impl Runner<'_> {
    /// What each instance would do now: cached, or why it would run.
    pub fn status(&self, lock: Option<&Lockfile>, force: &BTreeSet<String>) -> Vec<StatusLine> {
        let ms = self.cached_manifests();
        let mut out = Vec::new();
        for (i, inst) in self.plan.instances.iter().enumerate() {
            let Some(inputs) = inputs_of(inst, &ms) else {
                let waits: Vec<String> = missing_inputs(inst, &ms).map(|u| self.plan.instances[u].id.clone()).collect();
                out.push(StatusLine {
                    id: inst.id.clone(),
                    key: None,
                    cached: false,
                    why: vec![format!("after {}", waits.join(", "))],
                });
                continue;
            };
            let mat = material(self.plan, inst, self.kinds, &inputs);
            let key = mat.key();
            let cached = ms[i].is_some() && !force.contains(&inst.stage);
            let why = if cached {
                Vec::new()
            } else if force.contains(&inst.stage) && ms[i].is_some() {
                vec!["forced".into()]
            } else {
                match lock.and_then(|l| l.get(&inst.id)) {
                    None => vec!["new: not in the lockfile".into()],
                    Some(old) if old.key == key => vec!["not in the store (removed or quarantined)".into()],
                    Some(old) => mat.diff(&old.material),
                }
            };
            out.push(StatusLine { id: inst.id.clone(), key: Some(key), cached, why });
        }
        out
    }
}

/// One line of `mmots status`.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusLine {
    /// Instance id.
    pub id: String,
    /// Key, when its inputs are known.
    pub key: Option<String>,
    /// In the store.
    pub cached: bool,
    /// Why it would run (empty when cached).
    pub why: Vec<String>,
}
