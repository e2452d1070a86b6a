//! Every column of a trajectory file, row by row, owned: what a faithful conversion to another
//! format (Minari's) and back needs, where the offline learners read only [`crate::Table`].

use std::fs::File;
use std::path::Path;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Float64Type, UInt16Type, UInt32Type};
use arrow_array::{Array, RecordBatch};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::{Error, Result, Row};

/// One row of a trajectory file, owned (see [`Row`] for the meaning of each field).
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)]
pub struct OwnedRow {
    pub episode: u32,
    pub agent: u16,
    pub role: String,
    pub step: u32,
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub surge: f64,
    pub sway: f64,
    pub yaw_rate: f64,
    pub current_x: f64,
    pub current_y: f64,
    pub obs: Vec<f32>,
    pub action_v: f64,
    pub action_w: f64,
    pub reward: f64,
    pub return_to_go: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub end_reason: Option<String>,
    pub captures: u32,
    pub clearance: f64,
    pub reward_terms: [f64; 4],
    pub final_obs: Option<Vec<f32>>,
}

impl OwnedRow {
    /// The row to hand to [`crate::TrajectoryWriter::push`].
    pub fn as_row(&self) -> Row<'_> {
        Row {
            episode: self.episode,
            agent: self.agent,
            role: &self.role,
            step: self.step,
            t: self.t,
            x: self.x,
            y: self.y,
            heading: self.heading,
            surge: self.surge,
            sway: self.sway,
            yaw_rate: self.yaw_rate,
            current_x: self.current_x,
            current_y: self.current_y,
            obs: &self.obs,
            action_v: self.action_v,
            action_w: self.action_w,
            reward: self.reward,
            return_to_go: self.return_to_go,
            terminated: self.terminated,
            truncated: self.truncated,
            end_reason: self.end_reason.as_deref(),
            captures: self.captures,
            clearance: self.clearance,
            reward_terms: self.reward_terms,
            final_obs: self.final_obs.as_deref(),
        }
    }
}

/// A file's key-value metadata, in order.
pub type Metadata = Vec<(String, String)>;

/// Every row of a trajectory file and its key-value metadata (what was given to
/// [`crate::TrajectoryWriter::create`]: without the Arrow schema the writer adds). A file without one of the
/// columns of [`crate::schema`] (one written before the `final_obs` column, say) is an error
/// naming the path and the column.
pub fn read_rows(path: &Path) -> Result<(Vec<OwnedRow>, Metadata)> {
    let file = File::open(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let pq = |source| Error::Parquet { path: path.to_path_buf(), source };
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(pq)?;
    let metadata = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                // The Arrow writer's own copy of the schema, which it writes again.
                .filter(|k| k.key != "ARROW:schema")
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    let mut rows = Vec::new();
    for batch in builder.build().map_err(pq)? {
        let b = batch.map_err(|source| Error::Arrow { path: path.to_path_buf(), source })?;
        batch_rows(path, &b, &mut rows)?;
    }
    Ok((rows, metadata))
}

fn batch_rows(path: &Path, b: &RecordBatch, out: &mut Vec<OwnedRow>) -> Result<()> {
    let missing = |name: &str| Error::Arrow {
        path: path.to_path_buf(),
        source: arrow_schema::ArrowError::SchemaError(format!("no column '{name}' of the expected type")),
    };
    let col = |n: &str| b.column_by_name(n).ok_or_else(|| missing(n));
    let u32s = |n: &str| col(n)?.as_primitive_opt::<UInt32Type>().ok_or_else(|| missing(n));
    let f64s = |n: &str| col(n)?.as_primitive_opt::<Float64Type>().ok_or_else(|| missing(n));
    let bools = |n: &str| col(n)?.as_boolean_opt().ok_or_else(|| missing(n));
    let strs = |n: &str| col(n)?.as_string_opt::<i32>().ok_or_else(|| missing(n));
    let lists = |n: &str| col(n)?.as_list_opt::<i32>().ok_or_else(|| missing(n));
    let (episode, step, captures) = (u32s("episode")?, u32s("step")?, u32s("captures")?);
    let agent = col("agent")?.as_primitive_opt::<UInt16Type>().ok_or_else(|| missing("agent"))?;
    let names = [
        "t",
        "x",
        "y",
        "heading",
        "surge",
        "sway",
        "yaw_rate",
        "current_x",
        "current_y",
        "action_v",
        "action_w",
        "reward",
        "return_to_go",
        "clearance",
        "reward_collision",
        "reward_approach",
        "reward_capture",
        "reward_vortex",
    ];
    let f: Vec<_> = names.iter().map(|n| f64s(n)).collect::<Result<_>>()?;
    let (role, end_reason) = (strs("role")?, strs("end_reason")?);
    let (terminated, truncated) = (bools("terminated")?, bools("truncated")?);
    let (obs, final_obs) = (lists("obs")?, lists("final_obs")?);
    let floats = |l: &arrow_array::ListArray, i: usize, n: &str| -> Result<Vec<f32>> {
        let v = l.value(i);
        Ok(v.as_primitive_opt::<Float32Type>().ok_or_else(|| missing(n))?.values().to_vec())
    };
    for i in 0..b.num_rows() {
        out.push(OwnedRow {
            episode: episode.value(i),
            agent: agent.value(i),
            role: role.value(i).to_string(),
            step: step.value(i),
            t: f[0].value(i),
            x: f[1].value(i),
            y: f[2].value(i),
            heading: f[3].value(i),
            surge: f[4].value(i),
            sway: f[5].value(i),
            yaw_rate: f[6].value(i),
            current_x: f[7].value(i),
            current_y: f[8].value(i),
            obs: floats(obs, i, "obs")?,
            action_v: f[9].value(i),
            action_w: f[10].value(i),
            reward: f[11].value(i),
            return_to_go: f[12].value(i),
            terminated: terminated.value(i),
            truncated: truncated.value(i),
            end_reason: end_reason.is_valid(i).then(|| end_reason.value(i).to_string()),
            captures: captures.value(i),
            clearance: f[13].value(i),
            reward_terms: [f[14].value(i), f[15].value(i), f[16].value(i), f[17].value(i)],
            final_obs: if final_obs.is_valid(i) { Some(floats(final_obs, i, "final_obs")?) } else { None },
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TrajectoryWriter;

    #[test]
    fn every_column_reads_back_as_written() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        let row = OwnedRow {
            episode: 3,
            agent: 1,
            role: "pursuer".into(),
            step: 9,
            t: 2.25,
            x: 1.0,
            y: 2.0,
            heading: 0.5,
            surge: 1.5,
            sway: -0.1,
            yaw_rate: 0.1,
            current_x: 0.2,
            current_y: -0.2,
            obs: vec![0.5, -1.0],
            action_v: 2.0,
            action_w: -0.5,
            reward: -400.0,
            return_to_go: -12.5,
            terminated: true,
            truncated: false,
            end_reason: Some("capture".into()),
            captures: 1,
            clearance: 3.0,
            reward_terms: [-400.0, 0.5, 0.0, -0.5],
            final_obs: Some(vec![0.25, 0.75]),
        };
        let other = OwnedRow { step: 8, terminated: false, end_reason: None, final_obs: None, ..row.clone() };
        let mut w = TrajectoryWriter::create(&p, vec![("k".into(), "v".into())]).unwrap();
        w.push(&other.as_row()).unwrap();
        w.push(&row.as_row()).unwrap();
        w.finish().unwrap();
        let (rows, meta) = read_rows(&p).unwrap();
        assert_eq!(rows, vec![other, row]);
        assert_eq!(meta, vec![("k".to_string(), "v".to_string())]);
    }
}
