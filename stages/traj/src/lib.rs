//! Trajectory records of the simulator, one row per vehicle per step, written to Parquet with
//! arrow-rs so that pyarrow and polars read them as they are. The file is written beside its
//! destination and renamed into place when complete, so a reader never sees half a file.

pub mod minari;
mod reader;
pub mod rows;
pub mod stats;
mod writer;

pub use reader::{read, Table};
pub use writer::TrajectoryWriter;

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::builder::{
    BooleanBuilder, Float32Builder, Float64Builder, ListBuilder, StringBuilder, UInt16Builder, UInt32Builder,
};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

/// Errors of the trajectory writer.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// File-system trouble, with the path.
    #[error("{path}: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Arrow or Parquet refused the data.
    #[error("{path}: {source}")]
    Parquet {
        /// The file concerned.
        path: PathBuf,
        /// The cause.
        source: parquet::errors::ParquetError,
    },
    /// Arrow refused a batch.
    #[error("{path}: {source}")]
    Arrow {
        /// The file concerned.
        path: PathBuf,
        /// The cause.
        source: arrow_schema::ArrowError,
    },
    /// The content is not what the conversion needs.
    #[error("{path}: {message}")]
    Format {
        /// The file or folder concerned.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Result with this crate's error.
pub type Result<T> = std::result::Result<T, Error>;

/// One vehicle at one step: the state s_t, the action a_t and what followed (eq 23).
#[derive(Debug, Clone, PartialEq)]
pub struct Row<'a> {
    /// Episode index within the file.
    pub episode: u32,
    /// Agent index (pursuers first).
    pub agent: u16,
    /// "pursuer" or "evader".
    pub role: &'a str,
    /// Step index t.
    pub step: u32,
    /// Time t * dt (s).
    pub t: f64,
    /// Position x (m).
    pub x: f64,
    /// Position y (m).
    pub y: f64,
    /// Heading psi (rad).
    pub heading: f64,
    /// Surge speed through the water u (m/s).
    pub surge: f64,
    /// Sway speed through the water v (m/s).
    pub sway: f64,
    /// Yaw rate r (rad/s).
    pub yaw_rate: f64,
    /// True current x at (x, y) (m/s).
    pub current_x: f64,
    /// True current y at (x, y) (m/s).
    pub current_y: f64,
    /// Observation s_t (eq 14).
    pub obs: &'a [f32],
    /// Commanded surge speed, after clamping (m/s).
    pub action_v: f64,
    /// Commanded yaw rate, after clamping (rad/s).
    pub action_w: f64,
    /// Reward r_t (eq 22).
    pub reward: f64,
    /// Return-to-go R_t = sum of this vehicle's rewards from t to the end of its episode
    /// (eq 35: the reverse cumulative sum).
    pub return_to_go: f64,
    /// The vehicle's episode ended for real after this step.
    pub terminated: bool,
    /// The vehicle's episode was cut off after this step.
    pub truncated: bool,
    /// Why it ended, when it did.
    pub end_reason: Option<&'a str>,
    /// Captures during this step.
    pub captures: u32,
    /// Clearance after the step (m).
    pub clearance: f64,
    /// What each term of eq 22 added to `reward`, weighted (delta x r): r_C (eq 18), r_E1
    /// (eq 19), r_E2 (eq 20), r_T (eq 21), in that order; the four sum to `reward`.
    pub reward_terms: [f64; 4],
    /// The observation after the step, on the vehicle's last row (terminated or truncated)
    /// only: what an offline-RL data set needs as the episode's final observation (Minari's
    /// row n + 1). Null on every other row, whose next observation is the next row's `obs`.
    pub final_obs: Option<&'a [f32]>,
}

/// The Arrow schema of a trajectory file.
pub fn schema() -> SchemaRef {
    let f = |n: &str, t: DataType| Field::new(n, t, false);
    Arc::new(Schema::new(vec![
        f("episode", DataType::UInt32),
        f("agent", DataType::UInt16),
        f("role", DataType::Utf8),
        f("step", DataType::UInt32),
        f("t", DataType::Float64),
        f("x", DataType::Float64),
        f("y", DataType::Float64),
        f("heading", DataType::Float64),
        f("surge", DataType::Float64),
        f("sway", DataType::Float64),
        f("yaw_rate", DataType::Float64),
        f("current_x", DataType::Float64),
        f("current_y", DataType::Float64),
        f("obs", DataType::List(Arc::new(Field::new("item", DataType::Float32, true)))),
        f("action_v", DataType::Float64),
        f("action_w", DataType::Float64),
        f("reward", DataType::Float64),
        f("return_to_go", DataType::Float64),
        f("terminated", DataType::Boolean),
        f("truncated", DataType::Boolean),
        Field::new("end_reason", DataType::Utf8, true),
        f("captures", DataType::UInt32),
        f("clearance", DataType::Float64),
        f("reward_collision", DataType::Float64),
        f("reward_approach", DataType::Float64),
        f("reward_capture", DataType::Float64),
        f("reward_vortex", DataType::Float64),
        Field::new("final_obs", DataType::List(Arc::new(Field::new("item", DataType::Float32, true))), true),
    ]))
}

/// Returns-to-go of one vehicle's episode (eq 35): `R_t = r_t + R_{t+1}`, the last one equal
/// to the last reward. Summed in f64 from the end.
pub fn returns_to_go(rewards: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; rewards.len()];
    let mut acc = 0.0;
    for (o, r) in out.iter_mut().zip(rewards).rev() {
        acc += r;
        *o = acc;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};

    fn row(obs: &[f32]) -> Row<'_> {
        Row {
            episode: 0,
            agent: 1,
            role: "evader",
            step: 3,
            t: 0.75,
            x: 1.0,
            y: 2.0,
            heading: 0.5,
            surge: 1.5,
            sway: 0.0,
            yaw_rate: 0.1,
            current_x: 0.2,
            current_y: -0.1,
            obs,
            action_v: 2.0,
            action_w: -0.5,
            reward: 0.025,
            return_to_go: 1.5,
            terminated: false,
            truncated: true,
            end_reason: Some("step-limit"),
            captures: 0,
            clearance: 40.0,
            reward_terms: [0.0, 0.025, 0.0, 0.0],
            final_obs: None,
        }
    }

    #[test]
    fn writes_rows_and_metadata_atomically() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        let mut w = TrajectoryWriter::create(&path, vec![("mmots.scenario".into(), "{}".into())]).unwrap();
        for _ in 0..10 {
            w.push(&row(&[0.1, 0.2, 0.3])).unwrap();
        }
        assert!(!path.exists(), "nothing is published before finish");
        assert_eq!(w.finish().unwrap(), 10);
        let r = SerializedFileReader::new(File::open(&path).unwrap()).unwrap();
        let meta = r.metadata().file_metadata();
        assert_eq!(meta.num_rows(), 10);
        let kv = meta.key_value_metadata().unwrap();
        assert!(kv.iter().any(|k| k.key == "mmots.scenario" && k.value.as_deref() == Some("{}")));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left");
    }

    #[test]
    fn dropped_writer_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        let mut w = TrajectoryWriter::create(&path, vec![]).unwrap();
        w.push(&row(&[1.0])).unwrap();
        drop(w);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn read_gives_back_what_was_written() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        let mut w = TrajectoryWriter::create(&path, vec![("k".into(), "v".into())]).unwrap();
        for k in 0..5 {
            let obs = [k as f32, 0.5];
            let mut r = row(&obs);
            r.step = k;
            r.reward = k as f64;
            w.push(&r).unwrap();
        }
        w.finish().unwrap();
        let t = read(&path).unwrap();
        assert_eq!(t.step, vec![0, 1, 2, 3, 4]);
        assert_eq!(t.obs[3], vec![3.0, 0.5]);
        assert_eq!(t.reward[4], 4.0);
        assert_eq!(t.role[0], "evader");
        assert!(t.truncated.iter().all(|&b| b));
        assert!(t.metadata.contains(&("k".to_string(), "v".to_string())));
    }

    #[test]
    fn truncated_file_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        let mut w = TrajectoryWriter::create(&path, vec![]).unwrap();
        w.push(&row(&[1.0])).unwrap();
        w.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let e = read(&path).unwrap_err().to_string();
        assert!(e.starts_with(&path.display().to_string()), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn returns_to_go_is_the_reverse_cumulative_sum(
            r in proptest::collection::vec(-1000.0f64..1000.0, 0..200)
        ) {
            let g = returns_to_go(&r);
            proptest::prop_assert_eq!(g.len(), r.len());
            if let (Some(first), Some(last)) = (g.first(), g.last()) {
                proptest::prop_assert_eq!(*last, *r.last().unwrap());
                let total: f64 = r.iter().sum();
                proptest::prop_assert!((first - total).abs() <= 1e-9 * (1.0 + total.abs()) + 1e-6);
            }
            for t in 0..r.len().saturating_sub(1) {
                proptest::prop_assert!((g[t] - (r[t] + g[t + 1])).abs() < 1e-9);
            }
        }
    }
}
