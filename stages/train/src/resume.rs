//! A MAISAC training's checkpoints, so that a killed run goes on where it stopped with the same
//! bytes: the training's state, what the kind keeps between episodes, the files written so
//! far and the selection's candidates, in the folder the pipeline gives the key.

use std::path::Path;

use serde_json::Value;

/// What the `maisac` kind keeps between episodes besides the training itself.
pub(crate) struct Kept {
    /// (episode, training reward) of the best episode so far.
    pub(crate) best: Option<(u32, f64)>,
    /// The suboptimal checkpoint's (episode, training reward).
    pub(crate) sub: Option<(u32, f64)>,
    /// history.csv so far.
    pub(crate) csv: String,
}

/// Seconds between two checkpoints of a training: `MMOTS_CHECKPOINT_SECS` (0: after every
/// round of games), else 300. Checkpoints never change an artifact's bytes, so this is not
/// part of any key.
pub(crate) fn checkpoint_interval() -> std::time::Duration {
    let secs = std::env::var("MMOTS_CHECKPOINT_SECS").ok().and_then(|v| v.parse::<u64>().ok()).unwrap_or(300);
    std::time::Duration::from_secs(secs)
}

/// A training's checkpoints in the folder the pipeline gives the key: `state/` is the last
/// complete one (`learn/` the training's state, `kept.json` the kind's, `out/` the files
/// written so far, `complete` last); a new one is written beside it and renamed over it.
pub(crate) struct Checkpoint<'a> {
    dir: &'a Path,
}

pub(crate) type Tried = Vec<(u32, f64, f64, f64)>;

impl<'a> Checkpoint<'a> {
    pub(crate) fn new(dir: &'a Path) -> Self {
        Self { dir }
    }

    /// The last complete checkpoint, if any (`state/`, or an `old.*` left by a crash between
    /// two renames).
    pub(crate) fn latest(&self) -> Option<std::path::PathBuf> {
        let state = self.dir.join("state");
        if state.join("complete").is_file() {
            return Some(state);
        }
        std::fs::read_dir(self.dir).ok()?.flatten().map(|e| e.path()).find(|p| {
            p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("old.")) && p.join("complete").is_file()
        })
    }

    pub(crate) fn write(
        &self,
        snap: &mmots_learn::maisac::TrainSnapshot<'_>,
        out: &Path,
        kept: &Kept,
        picker: Option<(&Tried, Option<usize>)>,
    ) -> Result<(), String> {
        let err = |p: &Path, e: std::io::Error| format!("checkpoint {}: {e}", p.display());
        let tmp = self.dir.join(format!("tmp.{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(tmp.join("learn")).map_err(|e| err(&tmp, e))?;
        std::fs::create_dir_all(tmp.join("out")).map_err(|e| err(&tmp, e))?;
        snap.write(&tmp.join("learn"))?;
        let bits = |x: Option<(u32, f64)>| x.map(|(e, r)| (e, r.to_bits()));
        let json = serde_json::json!({
            "best": bits(kept.best),
            "sub": bits(kept.sub),
            "csv": kept.csv,
            "picker": picker.map(|(t, b)| serde_json::json!({
                "tried": t.iter().map(|(e, a, c, k)| (*e, a.to_bits(), c.to_bits(), k.to_bits())).collect::<Vec<_>>(),
                "best": b,
            })),
        });
        std::fs::write(tmp.join("kept.json"), serde_json::to_vec(&json).expect("serialisable"))
            .map_err(|e| err(&tmp, e))?;
        for e in std::fs::read_dir(out).map_err(|e| err(out, e))?.flatten() {
            std::fs::copy(e.path(), tmp.join("out").join(e.file_name())).map_err(|x| err(&e.path(), x))?;
        }
        std::fs::write(tmp.join("complete"), format!("{} episodes\n", snap.episodes_done()))
            .map_err(|e| err(&tmp, e))?;
        let state = self.dir.join("state");
        let old = self.dir.join(format!("old.{}", std::process::id()));
        if state.exists() {
            std::fs::rename(&state, &old).map_err(|e| err(&state, e))?;
        }
        std::fs::rename(&tmp, &state).map_err(|e| err(&tmp, e))?;
        let _ = std::fs::remove_dir_all(&old);
        Ok(())
    }

    /// Put the files and the kind's state of checkpoint `dir` back; the selection's candidates
    /// if it had a selection.
    #[allow(clippy::type_complexity)]
    pub(crate) fn restore(
        &self,
        dir: &Path,
        out: &Path,
        kept: &mut Kept,
    ) -> Result<Option<(Tried, Option<usize>)>, String> {
        let bad = |m: String| format!("checkpoint {}: {m}", dir.display());
        for e in std::fs::read_dir(dir.join("out")).map_err(|e| bad(e.to_string()))?.flatten() {
            std::fs::copy(e.path(), out.join(e.file_name())).map_err(|e| bad(e.to_string()))?;
        }
        let text = std::fs::read(dir.join("kept.json")).map_err(|e| bad(e.to_string()))?;
        let v: Value = serde_json::from_slice(&text).map_err(|e| bad(format!("kept.json: {e}")))?;
        let pair = |v: &Value| -> Option<(u32, f64)> {
            let a = v.as_array()?;
            Some((a.first()?.as_u64()? as u32, f64::from_bits(a.get(1)?.as_u64()?)))
        };
        kept.best = pair(&v["best"]);
        kept.sub = pair(&v["sub"]);
        kept.csv = v["csv"].as_str().ok_or_else(|| bad("kept.json: no csv".into()))?.to_string();
        let picker = v.get("picker").filter(|p| !p.is_null()).map(|p| {
            let tried = p["tried"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .filter_map(|t| {
                            let t = t.as_array()?;
                            Some((
                                t.first()?.as_u64()? as u32,
                                f64::from_bits(t.get(1)?.as_u64()?),
                                f64::from_bits(t.get(2)?.as_u64()?),
                                t.get(3).and_then(Value::as_u64).map_or(f64::NAN, f64::from_bits),
                            ))
                        })
                        .collect()
                })
                .unwrap_or_default();
            (tried, p["best"].as_u64().map(|b| b as usize))
        });
        Ok(picker)
    }
}
