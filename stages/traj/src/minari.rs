//! Trajectory files as Minari data sets, and back (`../shared/MINARI.md` has the format's facts).
//!
//! Minari is single-agent, so a trajectory file becomes one data set per role
//! (`<root>/mmots/<name>-<role>-v<V>/`, id `mmots/<name>-<role>-v<V>`), each vehicle's
//! trajectory in a game one episode: `data/<k>/episode.arrow` (Arrow IPC file, one record
//! batch) and `data/<k>/metadata.json`, episodes in (game, vehicle) order. An episode of n
//! steps has n + 1 rows: row t holds the observation s_t, the action (surge, yaw rate), eq 22's
//! reward and the vehicle's terminated and truncated flags as the simulator set them; row n
//! holds the final observation (the trajectory file's `final_obs`) and padding. The `infos`
//! struct carries, in row t, the rest of the trajectory row: the state the action was taken in
//! (position, heading, velocities, true current), the step index and time, the return-to-go,
//! and what the step gave (captures, clearance, the reward's four weighted terms, why the
//! vehicle's episode ended, "" while it goes on); row n of `infos` is padding too. With the file's metadata in the data set's
//! `metadata.json` (key `mmots`), [`import`] rebuilds the trajectory file byte for byte.

use std::collections::BTreeMap;
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Float64Type, UInt32Type};
use arrow_array::{
    ArrayRef, BooleanArray, FixedSizeListArray, Float32Array, Float64Array, RecordBatch, StringArray, StructArray,
    UInt32Array,
};
use arrow_schema::{DataType, Field, Fields, Schema, SchemaRef};
use serde_json::{json, Value};

use crate::rows::{read_rows, OwnedRow};
use crate::{Error, Result, TrajectoryWriter};

/// The Minari version written into `metadata.json` (0.4.0 to 0.5.4 load).
pub const MINARI_VERSION: &str = "0.5.4";
/// Minari's namespace for this project's data sets.
pub const NAMESPACE: &str = "mmots";
/// Minari's reader splits an episode file at 131 072 rows.
const MAX_ROWS: usize = 131_072;

/// The f64 fields of `infos`, in order.
const INFO_F64: [&str; 15] = [
    "t",
    "x",
    "y",
    "heading",
    "surge",
    "sway",
    "yaw_rate",
    "current_x",
    "current_y",
    "return_to_go",
    "clearance",
    "reward_collision",
    "reward_approach",
    "reward_capture",
    "reward_vortex",
];

/// One Minari data set written by [`export`].
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// `mmots/<name>-<role>-v<V>`.
    pub id: String,
    /// Its folder.
    pub dir: PathBuf,
    /// The role.
    pub role: String,
    /// Episodes (vehicle trajectories).
    pub episodes: usize,
    /// Steps in all.
    pub steps: usize,
}

/// The Minari id of role `role` of data set `name` at `version`.
pub fn dataset_id(name: &str, role: &str, version: u32) -> String {
    format!("{NAMESPACE}/{name}-{role}-v{version}")
}

fn format_err(path: &Path, message: impl Into<String>) -> Error {
    Error::Format { path: path.to_path_buf(), message: message.into() }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io { path: path.to_path_buf(), source }
}

fn infos_fields() -> Fields {
    let mut f: Vec<Field> = vec![Field::new("step", DataType::UInt32, false)];
    f.extend(INFO_F64.iter().map(|n| Field::new(*n, DataType::Float64, false)));
    f.push(Field::new("captures", DataType::UInt32, false));
    f.push(Field::new("end_reason", DataType::Utf8, false));
    Fields::from(f)
}

fn episode_schema(obs_dim: i32) -> SchemaRef {
    let item = |t: DataType| Arc::new(Field::new("item", t, true));
    Arc::new(Schema::new(vec![
        Field::new("observations", DataType::FixedSizeList(item(DataType::Float32), obs_dim), false),
        Field::new("actions", DataType::FixedSizeList(item(DataType::Float64), 2), false),
        Field::new("rewards", DataType::Float64, false),
        Field::new("terminations", DataType::Boolean, false),
        Field::new("truncations", DataType::Boolean, false),
        Field::new("infos", DataType::Struct(infos_fields()), false),
    ]))
}

fn meta<'m>(kv: &'m [(String, String)], key: &str) -> Option<&'m str> {
    kv.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

/// A Box space as Minari serialises it (a JSON string inside the JSON; infinite bounds as
/// the strings "-inf" and "inf").
fn box_space(dtype: &str, low: &[f64], high: &[f64]) -> String {
    let b = |v: &[f64]| -> Vec<Value> {
        v.iter()
            .map(|x| match *x {
                x if x == f64::INFINITY => json!("inf"),
                x if x == f64::NEG_INFINITY => json!("-inf"),
                x => json!(x),
            })
            .collect()
    };
    json!({"type": "Box", "dtype": dtype, "shape": [low.len()], "low": b(low), "high": b(high)}).to_string()
}

/// Write the trajectory file `parquet` (a data set `name` at `version`, whose registry
/// manifest is `manifest`, with the small text files `extra` beside it) as one Minari data set
/// per role under `root/mmots/`. Each data set is written beside its destination and renamed
/// into place, replacing an older export.
pub fn export(
    parquet: &Path,
    root: &Path,
    name: &str,
    version: u32,
    manifest: &Value,
    extra: &BTreeMap<String, String>,
) -> Result<Vec<Written>> {
    let (rows, kv) = read_rows(parquet).map_err(|e| match e {
        Error::Arrow { source, .. } if source.to_string().contains("final_obs") => format_err(
            parquet,
            "has no `final_obs` column (written by a rollout before its version 3): Minari needs each \
             vehicle's final observation; run the rollout again with this version",
        ),
        other => other,
    })?;
    let scenario: Value = meta(&kv, "mmots.scenario")
        .and_then(|s| serde_json::from_str(s).ok())
        .ok_or_else(|| format_err(parquet, "no `mmots.scenario` metadata: not a trajectory file of mmots"))?;
    let seed: Option<u64> = meta(&kv, "mmots.seed").and_then(|s| s.parse().ok());
    // Vehicles by role, each a trajectory in step order (rows are in (game, step, agent) order).
    let mut roles: BTreeMap<String, BTreeMap<(u32, u16), Vec<&OwnedRow>>> = BTreeMap::new();
    for r in &rows {
        roles.entry(r.role.clone()).or_default().entry((r.episode, r.agent)).or_default().push(r);
    }
    let ns = root.join(NAMESPACE);
    fs::create_dir_all(&ns).map_err(io_err(&ns))?;
    let mut out = Vec::new();
    for (role, vehicles) in &roles {
        let id = dataset_id(name, role, version);
        let dir = ns.join(format!("{name}-{role}-v{version}"));
        let tmp = ns.join(format!(".{name}-{role}-v{version}.{}.partial", std::process::id()));
        let _ = fs::remove_dir_all(&tmp);
        let obs_dim = vehicles.values().next().map_or(0, |v| v[0].obs.len());
        let mut steps = 0usize;
        for (k, ((episode, agent), traj)) in vehicles.iter().enumerate() {
            let last = traj.last().expect("a vehicle has a row");
            let final_obs = last.final_obs.as_ref().filter(|_| last.terminated || last.truncated).ok_or_else(|| {
                format_err(
                    parquet,
                    format!(
                        "game {episode}, vehicle {agent}: its last row (step {}) has no final observation \
                         or neither flag",
                        last.step
                    ),
                )
            })?;
            if traj.len() >= MAX_ROWS {
                return Err(format_err(
                    parquet,
                    format!(
                        "game {episode}, vehicle {agent}: {} steps, more than Minari reads in one file",
                        traj.len()
                    ),
                ));
            }
            if let Some(bad) = traj.iter().find(|r| r.obs.len() != obs_dim) {
                return Err(format_err(
                    parquet,
                    format!(
                        "game {}, vehicle {}: observations of {} values, expected {obs_dim}",
                        bad.episode,
                        bad.agent,
                        bad.obs.len()
                    ),
                ));
            }
            let ep_dir = tmp.join("data").join(k.to_string());
            fs::create_dir_all(&ep_dir).map_err(io_err(&ep_dir))?;
            let batch = episode_batch(obs_dim, traj, final_obs)
                .map_err(|source| Error::Arrow { path: ep_dir.clone(), source })?;
            let file = ep_dir.join("episode.arrow");
            let f = File::create(&file).map_err(io_err(&file))?;
            let arrow = |source| Error::Arrow { path: file.clone(), source };
            let mut w = arrow_ipc::writer::FileWriter::try_new(f, &batch.schema()).map_err(arrow)?;
            w.write(&batch).map_err(arrow)?;
            w.finish().map_err(arrow)?;
            let em = json!({
                "id": k,
                "total_steps": traj.len(),
                "seed": seed.map(|s| s.wrapping_add(*episode as u64)),
                "mmots_game": episode,
                "mmots_vehicle": agent,
                "mmots_role": role,
                "mmots_scenario": scenario.get("name").cloned().unwrap_or(Value::Null),
            });
            write_json(&ep_dir.join("metadata.json"), &em)?;
            steps += traj.len();
        }
        let limits = scenario.get(role.as_str());
        let lim = |k: &str| limits.and_then(|l| l.get(k)).and_then(Value::as_f64);
        let (low, high) = match (lim("v_min"), lim("v_max"), lim("w_max")) {
            (Some(v0), Some(v1), Some(w)) => (vec![v0, -w], vec![v1, w]),
            _ => (vec![f64::NEG_INFINITY; 2], vec![f64::INFINITY; 2]),
        };
        let obs_names: Value = meta(&kv, &format!("mmots.obs_names.{role}"))
            .and_then(|s| serde_json::from_str(s).ok())
            .unwrap_or(Value::Null);
        let top = json!({
            "dataset_id": id,
            "minari_version": MINARI_VERSION,
            "data_format": "arrow",
            "total_episodes": vehicles.len(),
            "total_steps": steps,
            "observation_space": box_space("float32", &vec![f64::NEG_INFINITY; obs_dim], &vec![f64::INFINITY; obs_dim]),
            "action_space": box_space("float64", &low, &high),
            "author": ["mmots"],
            "algorithm_name": meta(&kv, &format!("mmots.policy.{role}")).unwrap_or("unknown"),
            "description": format!(
                "mmots data set {name}@{version}, role {role}: each {role}'s trajectory in a game is an episode \
                 (episode metadata: mmots_game, mmots_vehicle). Actions: commanded surge speed (m/s) and yaw rate \
                 (rad/s). Rewards: eq 22 of Wang et al. 2024. infos[t]: the state action t was taken in and what \
                 step t gave; the last row of infos is padding."
            ),
            "dataset_size": dir_size(&tmp) as f64 / 1e6,
            "mmots": {
                "dataset": manifest,
                "files": extra,
                "role": role,
                "obs_names": obs_names,
                "parquet_metadata": kv.iter().map(|(k, v)| json!([k, v])).collect::<Vec<_>>(),
            },
        });
        write_json(&tmp.join("data").join("metadata.json"), &top)?;
        if dir.exists() {
            fs::remove_dir_all(&dir).map_err(io_err(&dir))?;
        }
        fs::rename(&tmp, &dir).map_err(io_err(&dir))?;
        out.push(Written { id, dir, role: role.clone(), episodes: vehicles.len(), steps });
    }
    Ok(out)
}

fn episode_batch(
    obs_dim: usize,
    traj: &[&OwnedRow],
    final_obs: &[f32],
) -> std::result::Result<RecordBatch, arrow_schema::ArrowError> {
    let n = traj.len();
    let schema = episode_schema(obs_dim as i32);
    let mut obs: Vec<f32> = Vec::with_capacity((n + 1) * obs_dim);
    for r in traj {
        obs.extend_from_slice(&r.obs);
    }
    obs.extend_from_slice(final_obs);
    let mut act: Vec<f64> = traj.iter().flat_map(|r| [r.action_v, r.action_w]).collect();
    act.extend([0.0, 0.0]);
    let pad = |mut v: Vec<f64>| {
        v.push(0.0);
        v
    };
    let field_of = |i: usize| match schema.field(i).data_type() {
        DataType::FixedSizeList(f, _) => f.clone(),
        _ => unreachable!("list columns"),
    };
    let observations =
        FixedSizeListArray::try_new(field_of(0), obs_dim as i32, Arc::new(Float32Array::from(obs)), None)?;
    let actions = FixedSizeListArray::try_new(field_of(1), 2, Arc::new(Float64Array::from(act)), None)?;
    let rewards = Float64Array::from(pad(traj.iter().map(|r| r.reward).collect()));
    let flag = |f: fn(&OwnedRow) -> bool| {
        let mut v: Vec<bool> = traj.iter().map(|r| f(r)).collect();
        v.push(false);
        BooleanArray::from(v)
    };
    let get: [fn(&OwnedRow) -> f64; 15] = [
        |r| r.t,
        |r| r.x,
        |r| r.y,
        |r| r.heading,
        |r| r.surge,
        |r| r.sway,
        |r| r.yaw_rate,
        |r| r.current_x,
        |r| r.current_y,
        |r| r.return_to_go,
        |r| r.clearance,
        |r| r.reward_terms[0],
        |r| r.reward_terms[1],
        |r| r.reward_terms[2],
        |r| r.reward_terms[3],
    ];
    let mut info_cols: Vec<ArrayRef> = Vec::new();
    let mut steps: Vec<u32> = traj.iter().map(|r| r.step).collect();
    steps.push(0);
    info_cols.push(Arc::new(UInt32Array::from(steps)));
    for g in get {
        info_cols.push(Arc::new(Float64Array::from(pad(traj.iter().map(|r| g(r)).collect()))));
    }
    let mut caps: Vec<u32> = traj.iter().map(|r| r.captures).collect();
    caps.push(0);
    info_cols.push(Arc::new(UInt32Array::from(caps)));
    let mut ends: Vec<&str> = traj.iter().map(|r| r.end_reason.as_deref().unwrap_or("")).collect();
    ends.push("");
    info_cols.push(Arc::new(StringArray::from(ends)));
    let infos = StructArray::try_new(infos_fields(), info_cols, None)?;
    RecordBatch::try_new(
        schema,
        vec![
            Arc::new(observations),
            Arc::new(actions),
            Arc::new(rewards),
            Arc::new(flag(|r| r.terminated)),
            Arc::new(flag(|r| r.truncated)),
            Arc::new(infos),
        ],
    )
}

fn write_json(path: &Path, v: &Value) -> Result<()> {
    fs::write(path, serde_json::to_vec_pretty(v).expect("serialisable")).map_err(io_err(path))
}

fn dir_size(dir: &Path) -> u64 {
    let mut total = 0;
    if let Ok(rd) = fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            total += if p.is_dir() { dir_size(&p) } else { e.metadata().map_or(0, |m| m.len()) };
        }
    }
    total
}

/// What [`import`] rebuilt.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The registry manifest the export recorded (`metadata.json`, key `mmots.dataset`).
    pub manifest: Value,
    /// The Minari data sets read (one per role).
    pub ids: Vec<String>,
    /// Rows of the rebuilt trajectory file.
    pub rows: u64,
    /// The data set's other files, by name, as the export recorded them.
    pub extra: BTreeMap<String, String>,
}

/// The folders of the Minari data sets of `name` at `version` (every role) that `dir` holds:
/// `dir` is a folder [`export`] wrote into (holding `mmots/`), a namespace folder, or one of
/// the data sets (its sibling roles are found beside it).
pub fn find(dir: &Path) -> Result<Vec<PathBuf>> {
    let base = if dir.join("data").join("metadata.json").is_file() {
        dir.parent().map(Path::to_path_buf).unwrap_or_default()
    } else if dir.join(NAMESPACE).is_dir() {
        dir.join(NAMESPACE)
    } else {
        dir.to_path_buf()
    };
    let want = dir.join("data").join("metadata.json").is_file().then(|| dataset_key(dir)).transpose()?;
    let mut groups: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
    for e in fs::read_dir(&base).map_err(io_err(&base))?.flatten() {
        let p = e.path();
        if p.join("data").join("metadata.json").is_file() && !e.file_name().to_string_lossy().starts_with('.') {
            groups.entry(dataset_key(&p)?).or_default().push(p);
        }
    }
    match want {
        Some(w) => Ok(groups.remove(&w).unwrap_or_default()),
        None if groups.len() == 1 => Ok(groups.into_values().next().expect("one group")),
        None if groups.is_empty() => {
            Err(format_err(dir, "holds no Minari data set written by mmots (no <name>-<role>-v<N>/data/metadata.json)"))
        }
        None => Err(format_err(
            dir,
            format!(
                "holds several mmots data sets ({}): name one of their folders",
                groups.keys().cloned().collect::<Vec<_>>().join(", ")
            ),
        )),
    }
}

fn top_metadata(dir: &Path) -> Result<Value> {
    let p = dir.join("data").join("metadata.json");
    let b = fs::read(&p).map_err(io_err(&p))?;
    serde_json::from_slice(&b).map_err(|e| format_err(&p, format!("not JSON: {e}")))
}

/// The registry id (`name@version`) an exported data set came from.
fn dataset_key(dir: &Path) -> Result<String> {
    let m = top_metadata(dir)?;
    m.pointer("/mmots/dataset/id").and_then(Value::as_str).map(str::to_string).ok_or_else(|| {
        format_err(
            &dir.join("data").join("metadata.json"),
            "no `mmots.dataset.id`: not a data set exported by mmots (only those can be imported: the \
             trajectory file needs the state columns they carry in `infos`)",
        )
    })
}

/// Rebuild the trajectory file of the Minari data sets in `dirs` (every role of one exported
/// data set, from [`find`]) at `dest`.
pub fn import(dirs: &[PathBuf], dest: &Path) -> Result<Imported> {
    let mut rows: Vec<OwnedRow> = Vec::new();
    let mut kv: Option<Vec<(String, String)>> = None;
    let mut manifest = Value::Null;
    let mut extra = BTreeMap::new();
    let mut ids = Vec::new();
    for dir in dirs {
        let top = top_metadata(dir)?;
        let mp = dir.join("data").join("metadata.json");
        let field = |k: &str| top.get(k).ok_or_else(|| format_err(&mp, format!("no `{k}`")));
        let id = field("dataset_id")?.as_str().unwrap_or_default().to_string();
        let role =
            top.pointer("/mmots/role").and_then(Value::as_str).ok_or_else(|| format_err(&mp, "no `mmots.role`"))?;
        let these: Vec<(String, String)> = top
            .pointer("/mmots/parquet_metadata")
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|p| Some((p.get(0)?.as_str()?.to_string(), p.get(1)?.as_str()?.to_string())))
                    .collect()
            })
            .ok_or_else(|| format_err(&mp, "no `mmots.parquet_metadata`"))?;
        match &kv {
            Some(k) if *k != these => {
                return Err(format_err(&mp, "its trajectory metadata differs from the other roles'"))
            }
            _ => kv = Some(these),
        }
        manifest = top.pointer("/mmots/dataset").cloned().unwrap_or(Value::Null);
        if let Some(files) = top.pointer("/mmots/files").and_then(Value::as_object) {
            extra = files.iter().filter_map(|(k, v)| Some((k.clone(), v.as_str()?.to_string()))).collect();
        }
        let episodes =
            field("total_episodes")?.as_u64().ok_or_else(|| format_err(&mp, "`total_episodes` is not a count"))?;
        let mut steps = 0u64;
        for k in 0..episodes {
            let ep_dir = dir.join("data").join(k.to_string());
            let em_path = ep_dir.join("metadata.json");
            let em: Value = fs::read(&em_path)
                .map_err(io_err(&em_path))
                .and_then(|b| serde_json::from_slice(&b).map_err(|e| format_err(&em_path, format!("not JSON: {e}"))))?;
            let num =
                |k: &str| em.get(k).and_then(Value::as_u64).ok_or_else(|| format_err(&em_path, format!("no `{k}`")));
            let (game, vehicle) = (num("mmots_game")? as u32, num("mmots_vehicle")? as u16);
            let n = episode_rows(&ep_dir, role, game, vehicle, &mut rows)?;
            if n as u64 != num("total_steps")? {
                return Err(format_err(
                    &em_path,
                    format!("total_steps says {} but the episode has {n} steps", num("total_steps")?),
                ));
            }
            steps += n as u64;
        }
        if Some(steps) != field("total_steps")?.as_u64() {
            return Err(format_err(
                &mp,
                format!("total_steps says {} but the episodes hold {steps}", field("total_steps")?),
            ));
        }
        ids.push(id);
    }
    // The trajectory file's order: game, then step, then vehicle.
    rows.sort_by_key(|r| (r.episode, r.step, r.agent));
    let mut w = TrajectoryWriter::create(dest, kv.unwrap_or_default())?;
    for r in &rows {
        w.push(&r.as_row())?;
    }
    let n = w.finish()?;
    Ok(Imported { manifest, ids, rows: n, extra })
}

/// Read one episode file back into rows; returns its steps.
fn episode_rows(ep_dir: &Path, role: &str, game: u32, vehicle: u16, out: &mut Vec<OwnedRow>) -> Result<usize> {
    let file = ep_dir.join("episode.arrow");
    let f = File::open(&file).map_err(io_err(&file))?;
    let arrow = |source| Error::Arrow { path: file.clone(), source };
    let reader = arrow_ipc::reader::FileReader::try_new(f, None).map_err(arrow)?;
    let batches: Vec<RecordBatch> = reader.collect::<std::result::Result<_, _>>().map_err(arrow)?;
    let [b] = batches.as_slice() else {
        return Err(format_err(&file, format!("{} record batches, expected one", batches.len())));
    };
    let bad = |what: &str| format_err(&file, format!("column `{what}` is missing or of another type"));
    let col = |n: &str| b.column_by_name(n).ok_or_else(|| bad(n));
    let list = |n: &str| col(n)?.as_fixed_size_list_opt().ok_or_else(|| bad(n));
    let (obs, act) = (list("observations")?, list("actions")?);
    let obs_v = obs.values().as_primitive_opt::<Float32Type>().ok_or_else(|| bad("observations"))?.values();
    let act_v = act.values().as_primitive_opt::<Float64Type>().ok_or_else(|| bad("actions"))?.values();
    let rewards = col("rewards")?.as_primitive_opt::<Float64Type>().ok_or_else(|| bad("rewards"))?;
    let term = col("terminations")?.as_boolean_opt().ok_or_else(|| bad("terminations"))?;
    let trunc = col("truncations")?.as_boolean_opt().ok_or_else(|| bad("truncations"))?;
    let infos = col("infos")?.as_struct_opt().ok_or_else(|| bad("infos"))?;
    let info = |n: &str| infos.column_by_name(n).ok_or_else(|| bad(&format!("infos.{n}")));
    let f64s: Vec<&Float64Array> = INFO_F64
        .iter()
        .map(|n| info(n)?.as_primitive_opt::<Float64Type>().ok_or_else(|| bad(&format!("infos.{n}"))))
        .collect::<Result<_>>()?;
    let step = info("step")?.as_primitive_opt::<UInt32Type>().ok_or_else(|| bad("infos.step"))?;
    let captures = info("captures")?.as_primitive_opt::<UInt32Type>().ok_or_else(|| bad("infos.captures"))?;
    let ends = info("end_reason")?.as_string_opt::<i32>().ok_or_else(|| bad("infos.end_reason"))?;
    let d = obs.value_length() as usize;
    let rows = b.num_rows();
    if rows < 2 || act.value_length() != 2 {
        return Err(format_err(
            &file,
            format!("{rows} rows with actions of {} values: expected n + 1 >= 2 rows of 2", act.value_length()),
        ));
    }
    let n = rows - 1;
    for t in 0..n {
        out.push(OwnedRow {
            episode: game,
            agent: vehicle,
            role: role.to_string(),
            step: step.value(t),
            t: f64s[0].value(t),
            x: f64s[1].value(t),
            y: f64s[2].value(t),
            heading: f64s[3].value(t),
            surge: f64s[4].value(t),
            sway: f64s[5].value(t),
            yaw_rate: f64s[6].value(t),
            current_x: f64s[7].value(t),
            current_y: f64s[8].value(t),
            obs: obs_v[t * d..(t + 1) * d].to_vec(),
            action_v: act_v[2 * t],
            action_w: act_v[2 * t + 1],
            reward: rewards.value(t),
            return_to_go: f64s[9].value(t),
            terminated: term.value(t),
            truncated: trunc.value(t),
            end_reason: Some(ends.value(t)).filter(|s| !s.is_empty()).map(str::to_string),
            captures: captures.value(t),
            clearance: f64s[10].value(t),
            reward_terms: [f64s[11].value(t), f64s[12].value(t), f64s[13].value(t), f64s[14].value(t)],
            final_obs: (t + 1 == n).then(|| obs_v[n * d..(n + 1) * d].to_vec()),
        });
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two games, two pursuers and an evader; vehicle 1 ends early in game 0.
    fn trajectory(path: &Path) -> Vec<OwnedRow> {
        let mut rows = Vec::new();
        for episode in 0..2u32 {
            for step in 0..4u32 {
                for agent in 0..3u16 {
                    let last = if agent == 1 && episode == 0 { 2 } else { 3 };
                    if step > last {
                        continue;
                    }
                    let role = if agent < 2 { "pursuer" } else { "evader" };
                    let dim = if agent < 2 { 3 } else { 2 };
                    let v = (episode * 100 + step * 10 + agent as u32) as f32;
                    rows.push(OwnedRow {
                        episode,
                        agent,
                        role: role.into(),
                        step,
                        t: step as f64 * 0.25,
                        x: v as f64,
                        y: -(v as f64),
                        heading: 0.1,
                        surge: 1.0,
                        sway: 0.0,
                        yaw_rate: 0.2,
                        current_x: 0.3,
                        current_y: -0.3,
                        obs: vec![v; dim],
                        action_v: 1.5 + v as f64,
                        action_w: -0.5,
                        reward: v as f64 / 7.0,
                        return_to_go: 2.0,
                        terminated: step == last && agent == 1,
                        truncated: step == last && agent != 1,
                        end_reason: (step == last).then(|| if agent == 1 { "collision" } else { "step-limit" }.into()),
                        captures: 0,
                        clearance: 30.0,
                        reward_terms: [0.0, v as f64 / 7.0, 0.0, 0.0],
                        final_obs: (step == last).then(|| vec![v + 0.5; dim]),
                    });
                }
            }
        }
        let meta = vec![
            (
                "mmots.scenario".to_string(),
                r#"{"name":"t","pursuer":{"v_min":0.0,"v_max":3.0,"w_max":1.0}}"#.to_string(),
            ),
            ("mmots.seed".to_string(), "7".to_string()),
        ];
        let mut w = TrajectoryWriter::create(path, meta).unwrap();
        for r in &rows {
            w.push(&r.as_row()).unwrap();
        }
        w.finish().unwrap();
        rows
    }

    #[test]
    fn an_export_has_n_plus_one_rows_per_vehicle_and_imports_back_byte_for_byte() {
        let dir = tempfile::tempdir().unwrap();
        let src = dir.path().join("data.parquet");
        let rows = trajectory(&src);
        let manifest = json!({"id": "t@2"});
        let extra = BTreeMap::from([("dataset.json".to_string(), "{}".to_string())]);
        let written = export(&src, &dir.path().join("m"), "t", 2, &manifest, &extra).unwrap();
        let ids: Vec<&str> = written.iter().map(|w| w.id.as_str()).collect();
        assert_eq!(ids, ["mmots/t-evader-v2", "mmots/t-pursuer-v2"]);
        let pursuer = &written[1];
        assert_eq!((pursuer.episodes, pursuer.steps), (4, rows.iter().filter(|r| r.role == "pursuer").count()));
        // Episode 1 is game 0, vehicle 1: 3 steps, 4 rows, the last its final observation.
        let f = File::open(pursuer.dir.join("data/1/episode.arrow")).unwrap();
        let b = arrow_ipc::reader::FileReader::try_new(f, None).unwrap().next().unwrap().unwrap();
        assert_eq!(b.num_rows(), 4);
        let obs = b.column_by_name("observations").unwrap().as_fixed_size_list();
        let last = obs.value(3);
        assert_eq!(last.as_primitive::<Float32Type>().values().as_ref(), &[21.5f32; 3]);
        let term = b.column_by_name("terminations").unwrap().as_boolean();
        assert_eq!((0..4).map(|i| term.value(i)).collect::<Vec<_>>(), [false, false, true, false]);
        let top: Value = serde_json::from_slice(&fs::read(pursuer.dir.join("data/metadata.json")).unwrap()).unwrap();
        assert_eq!(top["dataset_id"], "mmots/t-pursuer-v2");
        assert!(top["observation_space"].as_str().unwrap().contains("\"-inf\""));
        assert!(top["action_space"].as_str().unwrap().contains("\"high\":[3.0,1.0]"));

        let back = dir.path().join("back.parquet");
        let found = find(&dir.path().join("m")).unwrap();
        assert_eq!(found.len(), 2);
        let imported = import(&found, &back).unwrap();
        assert_eq!(imported.manifest, manifest);
        assert_eq!(imported.extra, extra);
        assert_eq!(fs::read(&back).unwrap(), fs::read(&src).unwrap());
        // One role alone does not rebuild the file.
        let only = dir.path().join("only.parquet");
        import(&found[1..], &only).unwrap();
        assert_ne!(fs::read(&only).unwrap(), fs::read(&src).unwrap());
    }

    #[test]
    fn a_vehicle_without_a_final_observation_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let src = dir.path().join("data.parquet");
        let mut rows = trajectory(&src);
        for r in rows.iter_mut() {
            r.final_obs = None;
        }
        let mut w = TrajectoryWriter::create(&src, vec![("mmots.scenario".into(), "{}".into())]).unwrap();
        for r in &rows {
            w.push(&r.as_row()).unwrap();
        }
        w.finish().unwrap();
        let e = export(&src, dir.path(), "t", 1, &Value::Null, &BTreeMap::new()).unwrap_err().to_string();
        assert!(e.contains("data.parquet") && e.contains("no final observation"), "{e}");
        assert!(!dir.path().join("mmots/t-pursuer-v1").exists());
    }
}
