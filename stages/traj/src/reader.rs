//! The trajectory reader: a file of [`crate::TrajectoryWriter`] back into columns.

use super::*;

/// The columns of a trajectory file that the offline learners read, one entry per row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Episode index.
    pub episode: Vec<u32>,
    /// Agent index.
    pub agent: Vec<u16>,
    /// Role name per row.
    pub role: Vec<String>,
    /// Step index.
    pub step: Vec<u32>,
    /// Position x before the step (m).
    pub x: Vec<f64>,
    /// Position y before the step (m).
    pub y: Vec<f64>,
    /// Captures during the step.
    pub captures: Vec<u32>,
    /// Observations, `obs_dim` values per row (every row of one role has the same size).
    pub obs: Vec<Vec<f32>>,
    /// Commanded surge speed.
    pub action_v: Vec<f64>,
    /// Commanded yaw rate.
    pub action_w: Vec<f64>,
    /// Reward.
    pub reward: Vec<f64>,
    /// Return-to-go.
    pub return_to_go: Vec<f64>,
    /// Terminated flag.
    pub terminated: Vec<bool>,
    /// Truncated flag.
    pub truncated: Vec<bool>,
    /// The file's key-value metadata.
    pub metadata: Vec<(String, String)>,
}

/// Read a trajectory file written by [`TrajectoryWriter`]. A file that is not Parquet, is
/// truncated, or lacks a column is an error naming the path and the problem.
pub fn read(path: &Path) -> Result<Table> {
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float32Type, Float64Type, UInt16Type, UInt32Type};
    use arrow_array::Array;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let file = File::open(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let pq = |source| Error::Parquet { path: path.to_path_buf(), source };
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(pq)?;
    let mut out = Table::default();
    if let Some(kv) = builder.metadata().file_metadata().key_value_metadata() {
        out.metadata = kv.iter().map(|k| (k.key.clone(), k.value.clone().unwrap_or_default())).collect();
    }
    let reader = builder.build().map_err(pq)?;
    let missing = |name: &str| Error::Arrow {
        path: path.to_path_buf(),
        source: arrow_schema::ArrowError::SchemaError(format!("no column '{name}' of the expected type")),
    };
    for batch in reader {
        let b = batch.map_err(|source| Error::Arrow { path: path.to_path_buf(), source })?;
        let col = |n: &str| b.column_by_name(n).ok_or_else(|| missing(n));
        macro_rules! prim {
            ($name:literal, $t:ty, $dst:expr) => {{
                let a = col($name)?.as_primitive_opt::<$t>().ok_or_else(|| missing($name))?;
                $dst.extend(a.values().iter().copied());
            }};
        }
        prim!("episode", UInt32Type, out.episode);
        prim!("agent", UInt16Type, out.agent);
        prim!("step", UInt32Type, out.step);
        prim!("x", Float64Type, out.x);
        prim!("y", Float64Type, out.y);
        prim!("captures", UInt32Type, out.captures);
        prim!("action_v", Float64Type, out.action_v);
        prim!("action_w", Float64Type, out.action_w);
        prim!("reward", Float64Type, out.reward);
        prim!("return_to_go", Float64Type, out.return_to_go);
        let role = col("role")?.as_string_opt::<i32>().ok_or_else(|| missing("role"))?;
        out.role.extend(role.iter().map(|s| s.unwrap_or_default().to_string()));
        for (name, dst) in [("terminated", &mut out.terminated), ("truncated", &mut out.truncated)] {
            let a = col(name)?.as_boolean_opt().ok_or_else(|| missing(name))?;
            dst.extend(a.iter().map(|v| v.unwrap_or(false)));
        }
        let obs = col("obs")?.as_list_opt::<i32>().ok_or_else(|| missing("obs"))?;
        for i in 0..obs.len() {
            let v = obs.value(i);
            let f = v.as_primitive_opt::<Float32Type>().ok_or_else(|| missing("obs"))?;
            out.obs.push(f.values().to_vec());
        }
    }
    Ok(out)
}
