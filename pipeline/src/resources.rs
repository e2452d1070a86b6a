//! What a stage instance asks a cluster scheduler for: cpus, memory, time, partition, account,
//! gpus and free extra arguments. A kind has defaults ([`crate::StageKind::resources`]); a
//! spec overrides them for every stage (`resources.all`), per kind (`resources.kinds.<kind>`)
//! and per stage (`resources.stages.<stage>`), in that order, and profiles can set any of
//! those paths. Resources are never part of a key: where a stage runs does not change what it
//! computes.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// A partial request, as written in a spec or given by a kind.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resources {
    /// Cpus per task (`--cpus-per-task`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpus: Option<u32>,
    /// Memory per job (`--mem`): a number of MiB, or with a unit `K`, `M`, `G`, `T` (`4G`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub memory: Option<Scalar>,
    /// Wall-clock limit (`--time`): minutes, `30m`, `12h`, `2d`, `HH:MM:SS` or `D-HH:MM:SS`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<Scalar>,
    /// Partition (`--partition`); default: the cluster's default partition.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub partition: Option<String>,
    /// Account (`--account`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub account: Option<String>,
    /// GPUs (`--gpus`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gpus: Option<u32>,
    /// Further `sbatch` arguments, passed as written (e.g. `--constraint=avx2`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extra: Option<Vec<String>>,
}

/// A number or a string in YAML (`memory: 2048` or `memory: 2G`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Scalar {
    /// A bare number.
    Number(u64),
    /// A string with a unit or a format.
    Text(String),
}

impl std::fmt::Display for Scalar {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Scalar::Number(n) => write!(f, "{n}"),
            Scalar::Text(s) => write!(f, "{s}"),
        }
    }
}

impl Resources {
    /// A kind's default: `cpus`, `memory` and `time` as a spec writes them.
    pub fn sized(cpus: u32, memory: &str, time: &str) -> Resources {
        Resources {
            cpus: Some(cpus),
            memory: Some(Scalar::Text(memory.into())),
            time: Some(Scalar::Text(time.into())),
            ..Default::default()
        }
    }

    /// `self` with every field that `over` sets replaced.
    pub fn overridden_by(&self, over: &Resources) -> Resources {
        Resources {
            cpus: over.cpus.or(self.cpus),
            memory: over.memory.clone().or_else(|| self.memory.clone()),
            time: over.time.clone().or_else(|| self.time.clone()),
            partition: over.partition.clone().or_else(|| self.partition.clone()),
            account: over.account.clone().or_else(|| self.account.clone()),
            gpus: over.gpus.or(self.gpus),
            extra: over.extra.clone().or_else(|| self.extra.clone()),
        }
    }

    /// The request, checked: `Err((field, message))` names the field at fault.
    pub fn request(&self) -> Result<Request, (&'static str, String)> {
        let cpus = self.cpus.unwrap_or(1);
        if cpus == 0 {
            return Err(("cpus", "expected at least 1".into()));
        }
        let mem_mb = match &self.memory {
            None => 1024,
            Some(m) => parse_memory_mb(m).map_err(|e| ("memory", e))?,
        };
        let time_min = match &self.time {
            None => 60,
            Some(t) => parse_time_min(t).map_err(|e| ("time", e))?,
        };
        for (field, v) in [("partition", &self.partition), ("account", &self.account)] {
            if let Some(v) = v {
                if v.is_empty() || v.chars().any(|c| c.is_whitespace() || c == ',') {
                    return Err((field, format!("expected a name without spaces or commas, found '{v}'")));
                }
            }
        }
        let extra = self.extra.clone().unwrap_or_default();
        if let Some(x) = extra.iter().find(|x| !x.starts_with('-')) {
            return Err(("extra", format!("each entry is one sbatch option starting with '-', found '{x}'")));
        }
        Ok(Request {
            cpus,
            mem_mb,
            time_min,
            partition: self.partition.clone(),
            account: self.account.clone(),
            gpus: self.gpus.unwrap_or(0),
            extra,
        })
    }
}

/// The `resources:` block of a spec.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResourceSpec {
    /// For every stage.
    #[serde(default, skip_serializing_if = "is_empty")]
    pub all: Resources,
    /// Per kind name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub kinds: BTreeMap<String, Resources>,
    /// Per stage name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub stages: BTreeMap<String, Resources>,
}

fn is_empty(r: &Resources) -> bool {
    *r == Resources::default()
}

impl ResourceSpec {
    /// Whether nothing is set.
    pub fn is_empty(&self) -> bool {
        *self == ResourceSpec::default()
    }

    /// The key path that sets `field` for stage `stage` of kind `kind`: the most specific of
    /// `resources.stages.<stage>`, `resources.kinds.<kind>`, `resources.all`, else the kind's
    /// default.
    pub fn origin(&self, stage: &str, kind: &str, field: &str) -> String {
        let set = |x: Option<&Resources>| {
            x.is_some_and(|x| serde_json::to_value(x).ok().is_some_and(|v| v.get(field).is_some()))
        };
        if set(self.stages.get(stage)) {
            format!("resources.stages.{stage}.{field}")
        } else if set(self.kinds.get(kind)) {
            format!("resources.kinds.{kind}.{field}")
        } else if set(Some(&self.all)) {
            format!("resources.all.{field}")
        } else {
            format!("resources (the default of kind '{kind}').{field}")
        }
    }

    /// What stage `stage` of kind `kind` asks for, over the kind's `default`.
    pub fn for_stage(&self, default: &Resources, kind: &str, stage: &str) -> Resources {
        let mut r = default.overridden_by(&self.all);
        if let Some(k) = self.kinds.get(kind) {
            r = r.overridden_by(k);
        }
        if let Some(s) = self.stages.get(stage) {
            r = r.overridden_by(s);
        }
        r
    }
}

/// A complete, checked request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Request {
    /// Cpus per task.
    pub cpus: u32,
    /// Memory in MiB.
    pub mem_mb: u64,
    /// Time limit in minutes.
    pub time_min: u64,
    /// Partition, if named.
    pub partition: Option<String>,
    /// Account, if named.
    pub account: Option<String>,
    /// GPUs.
    pub gpus: u32,
    /// Extra sbatch arguments.
    pub extra: Vec<String>,
}

impl Request {
    /// The `sbatch` arguments for this request.
    pub fn sbatch_args(&self) -> Vec<String> {
        let mut a = vec![
            format!("--cpus-per-task={}", self.cpus),
            format!("--mem={}M", self.mem_mb),
            format!("--time={}", self.time_min),
        ];
        if let Some(p) = &self.partition {
            a.push(format!("--partition={p}"));
        }
        if let Some(x) = &self.account {
            a.push(format!("--account={x}"));
        }
        if self.gpus > 0 {
            a.push(format!("--gpus={}", self.gpus));
        }
        a.extend(self.extra.iter().cloned());
        a
    }

    /// This request with time and memory multiplied by `factor` (a retry after a TIMEOUT or an
    /// OUT_OF_MEMORY).
    pub fn grown(&self, factor: f64) -> Request {
        Request {
            mem_mb: ((self.mem_mb as f64) * factor).ceil() as u64,
            time_min: ((self.time_min as f64) * factor).ceil() as u64,
            ..self.clone()
        }
    }
}

/// MiB from `2048`, `512M`, `4G`, `1T`, `1048576K`.
pub fn parse_memory_mb(s: &Scalar) -> Result<u64, String> {
    let text = s.to_string();
    let t = text.trim();
    let (num, mult) = match t.chars().last() {
        Some(c) if c.is_ascii_digit() => (t, 1.0),
        Some('K' | 'k') => (&t[..t.len() - 1], 1.0 / 1024.0),
        Some('M' | 'm') => (&t[..t.len() - 1], 1.0),
        Some('G' | 'g') => (&t[..t.len() - 1], 1024.0),
        Some('T' | 't') => (&t[..t.len() - 1], 1024.0 * 1024.0),
        _ => return Err(format!("expected MiB or a number with K, M, G or T, found '{text}'")),
    };
    let v: f64 =
        num.trim().parse().map_err(|_| format!("expected MiB or a number with K, M, G or T, found '{text}'"))?;
    let mb = (v * mult).ceil();
    if !(mb >= 1.0 && mb.is_finite()) {
        return Err(format!("expected at least 1M, found '{text}'"));
    }
    Ok(mb as u64)
}

/// Minutes from `90`, `30m`, `12h`, `2d`, `HH:MM:SS`, `MM:SS` or `D-HH[:MM[:SS]]` (seconds
/// rounded up to whole minutes).
pub fn parse_time_min(s: &Scalar) -> Result<u64, String> {
    let text = s.to_string();
    let bad = || format!("expected minutes, '30m', '12h', '2d', 'HH:MM:SS' or 'D-HH:MM:SS', found '{text}'");
    let t = text.trim();
    let num = |x: &str| x.parse::<u64>().map_err(|_| bad());
    let secs = if let Some(v) = t.strip_suffix('d') {
        num(v)? * 86400
    } else if let Some(v) = t.strip_suffix('h') {
        num(v)? * 3600
    } else if let Some(v) = t.strip_suffix('m') {
        num(v)? * 60
    } else if let Some(v) = t.strip_suffix('s') {
        num(v)?
    } else {
        let (days, rest) = match t.split_once('-') {
            Some((d, r)) => (num(d)?, r),
            None => (0, t),
        };
        let parts: Vec<u64> = rest.split(':').map(num).collect::<Result<_, _>>()?;
        let hms = match (t.contains('-'), parts.as_slice()) {
            (false, [m]) => m * 60,
            (false, [m, s]) => m * 60 + s,
            (_, [h, m, s]) => h * 3600 + m * 60 + s,
            (true, [h]) => h * 3600,
            (true, [h, m]) => h * 3600 + m * 60,
            _ => return Err(bad()),
        };
        days * 86400 + hms
    };
    if secs == 0 {
        return Err(format!("expected a positive time, found '{text}'"));
    }
    Ok(secs.div_ceil(60))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: &str) -> Scalar {
        Scalar::Text(s.into())
    }

    #[test]
    fn memory_and_time_formats() {
        assert_eq!(parse_memory_mb(&Scalar::Number(2048)), Ok(2048));
        assert_eq!(parse_memory_mb(&t("4G")), Ok(4096));
        assert_eq!(parse_memory_mb(&t("512M")), Ok(512));
        assert_eq!(parse_memory_mb(&t("1.5G")), Ok(1536));
        assert!(parse_memory_mb(&t("lots")).unwrap_err().contains("'lots'"));
        assert!(parse_memory_mb(&t("0G")).is_err());
        assert_eq!(parse_time_min(&Scalar::Number(90)), Ok(90));
        assert_eq!(parse_time_min(&t("12h")), Ok(720));
        assert_eq!(parse_time_min(&t("2d")), Ok(2880));
        assert_eq!(parse_time_min(&t("01:30:00")), Ok(90));
        assert_eq!(parse_time_min(&t("1-02:00:00")), Ok(1560));
        assert_eq!(parse_time_min(&t("1-02")), Ok(1560));
        assert_eq!(parse_time_min(&t("10:30")), Ok(11));
        assert!(parse_time_min(&t("soon")).is_err());
        assert!(parse_time_min(&t("0m")).is_err());
    }

    #[test]
    fn overrides_apply_in_order() {
        let default = Resources { cpus: Some(1), time: Some(t("4h")), ..Default::default() };
        let spec: ResourceSpec = serde_yaml::from_str(
            "all: {partition: long}\nkinds: {train: {time: 24h, memory: 8G}}\nstages: {expert: {time: 2d}}\n",
        )
        .unwrap();
        let r = spec.for_stage(&default, "train", "expert").request().unwrap();
        assert_eq!((r.cpus, r.mem_mb, r.time_min), (1, 8192, 2880));
        assert_eq!(r.partition.as_deref(), Some("long"));
        let r = spec.for_stage(&default, "evaluate", "eval").request().unwrap();
        assert_eq!((r.mem_mb, r.time_min), (1024, 240));
        assert!(r.sbatch_args().contains(&"--partition=long".to_string()));
        let e = Resources { cpus: Some(0), ..Default::default() }.request().unwrap_err();
        assert_eq!(e.0, "cpus");
        let e = Resources { extra: Some(vec!["constraint=x".into()]), ..Default::default() }.request().unwrap_err();
        assert_eq!(e.0, "extra");
        assert!(serde_yaml::from_str::<ResourceSpec>("all: {cpu: 2}\n").unwrap_err().to_string().contains("cpu"));
    }
}
