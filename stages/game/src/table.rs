//! The evaluation table, `eval.parquet`: one row an episode. Its one schema, one writer (the
//! `evaluate` stage) and one reader (the `summary` stage, the report, and anything else that
//! wants the rows).

use std::path::Path;
use std::sync::Arc;

use arrow_array::builder::{BooleanBuilder, Float64Builder, ListBuilder, StringBuilder, UInt32Builder, UInt64Builder};
use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, UInt32Type, UInt64Type};
use arrow_array::{Array, ArrayRef, RecordBatch};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;

use mmots_pipeline::StageError;

/// One episode of an evaluation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EvalRecord {
    /// Scenario name.
    pub scenario: String,
    /// The pursuers' policy as tables name it (`bc + filter`, a `label`).
    pub policy: String,
    /// The evaders' policy.
    pub evader_policy: String,
    /// Number of pursuers.
    pub pursuers: u32,
    /// Episode index within the evaluation.
    pub episode: u32,
    /// The episode's seed.
    pub seed: u64,
    /// The pursuers' total eq-22 reward.
    pub pursuer_reward: f64,
    /// The evaders' total reward.
    pub evader_reward: f64,
    /// Every vehicle's reward, pursuers first.
    pub vehicle_rewards: Vec<f64>,
    /// Captures by the pursuers.
    pub captures: u32,
    /// Whether there was one.
    pub captured: bool,
    /// Time to the first capture (s).
    pub first_capture_s: Option<f64>,
    /// Pursuers that ended by a collision.
    pub collisions: u32,
    /// Pursuers that ended at the boundary.
    pub boundary: u32,
    /// The pursuers' vortex entries.
    pub vortex_entries: u32,
    /// Pursuers that ended in a vortex core.
    pub vortex_ends: u32,
    /// Steps of the episode.
    pub steps: u32,
    /// Why it ended: `captured`, `step-limit`, `evader-lost`, `pursuers-lost`.
    pub end: String,
    /// Whether the pursuers' commands went through the safety filter.
    pub filtered: bool,
    /// Filtered steps, solves, relaxed solves, failed solves.
    pub filter: [u64; 4],
    /// The pursuers' reward by weighted term: r_C, r_E1, r_E2, r_T (summing to
    /// `pursuer_reward`).
    pub terms: [f64; 4],
    /// The pursuers' steps with the collision penalty and with the vortex penalty (eq 18).
    pub penalty_steps: [u32; 2],
}

/// The columns, in the file's order.
pub const COLUMNS: [&str; 29] = [
    "scenario",
    "policy",
    "evader_policy",
    "pursuers",
    "episode",
    "seed",
    "pursuer_reward",
    "evader_reward",
    "vehicle_rewards",
    "captures",
    "captured",
    "first_capture_s",
    "collisions",
    "boundary",
    "vortex_entries",
    "vortex_ends",
    "steps",
    "end",
    "filtered",
    "filter_steps",
    "filter_solved",
    "filter_relaxed",
    "filter_failed",
    "pursuer_r_collision",
    "pursuer_r_approach",
    "pursuer_r_capture",
    "pursuer_r_vortex",
    "collision_penalty_steps",
    "vortex_penalty_steps",
];

/// Write `rows` to `path` (Parquet, snappy).
pub fn write(path: &Path, rows: &[EvalRecord]) -> Result<(), String> {
    let (mut scen, mut pol, mut epol) = (StringBuilder::new(), StringBuilder::new(), StringBuilder::new());
    let (mut pursuers, mut episode, mut steps, mut captures) =
        (UInt32Builder::new(), UInt32Builder::new(), UInt32Builder::new(), UInt32Builder::new());
    let (mut collisions, mut boundary, mut ventries, mut vends) =
        (UInt32Builder::new(), UInt32Builder::new(), UInt32Builder::new(), UInt32Builder::new());
    let mut seed = UInt64Builder::new();
    let (mut preward, mut ereward, mut first) = (Float64Builder::new(), Float64Builder::new(), Float64Builder::new());
    let mut vehicle_rewards = ListBuilder::new(Float64Builder::new());
    let mut captured = BooleanBuilder::new();
    let mut end = StringBuilder::new();
    let mut filtered = BooleanBuilder::new();
    let mut filter: [UInt64Builder; 4] = std::array::from_fn(|_| UInt64Builder::new());
    let mut terms: [Float64Builder; 4] = std::array::from_fn(|_| Float64Builder::new());
    let mut penalty: [UInt32Builder; 2] = std::array::from_fn(|_| UInt32Builder::new());
    for r in rows {
        scen.append_value(&r.scenario);
        pol.append_value(&r.policy);
        epol.append_value(&r.evader_policy);
        pursuers.append_value(r.pursuers);
        episode.append_value(r.episode);
        seed.append_value(r.seed);
        preward.append_value(r.pursuer_reward);
        ereward.append_value(r.evader_reward);
        vehicle_rewards.values().append_slice(&r.vehicle_rewards);
        vehicle_rewards.append(true);
        captures.append_value(r.captures);
        captured.append_value(r.captured);
        first.append_option(r.first_capture_s);
        collisions.append_value(r.collisions);
        boundary.append_value(r.boundary);
        ventries.append_value(r.vortex_entries);
        vends.append_value(r.vortex_ends);
        steps.append_value(r.steps);
        end.append_value(&r.end);
        filtered.append_value(r.filtered);
        for (b, v) in filter.iter_mut().zip(r.filter) {
            b.append_value(v);
        }
        for (b, v) in terms.iter_mut().zip(r.terms) {
            b.append_value(v);
        }
        for (b, v) in penalty.iter_mut().zip(r.penalty_steps) {
            b.append_value(v);
        }
    }
    let [mut f_steps, mut f_solved, mut f_relaxed, mut f_failed] = filter;
    let [mut t_c, mut t_e1, mut t_e2, mut t_t] = terms;
    let [mut c_steps, mut v_steps] = penalty;
    let arrays: [ArrayRef; 29] = [
        Arc::new(scen.finish()),
        Arc::new(pol.finish()),
        Arc::new(epol.finish()),
        Arc::new(pursuers.finish()),
        Arc::new(episode.finish()),
        Arc::new(seed.finish()),
        Arc::new(preward.finish()),
        Arc::new(ereward.finish()),
        Arc::new(vehicle_rewards.finish()),
        Arc::new(captures.finish()),
        Arc::new(captured.finish()),
        Arc::new(first.finish()),
        Arc::new(collisions.finish()),
        Arc::new(boundary.finish()),
        Arc::new(ventries.finish()),
        Arc::new(vends.finish()),
        Arc::new(steps.finish()),
        Arc::new(end.finish()),
        Arc::new(filtered.finish()),
        Arc::new(f_steps.finish()),
        Arc::new(f_solved.finish()),
        Arc::new(f_relaxed.finish()),
        Arc::new(f_failed.finish()),
        Arc::new(t_c.finish()),
        Arc::new(t_e1.finish()),
        Arc::new(t_e2.finish()),
        Arc::new(t_t.finish()),
        Arc::new(c_steps.finish()),
        Arc::new(v_steps.finish()),
    ];
    let batch = RecordBatch::try_from_iter(COLUMNS.into_iter().zip(arrays)).map_err(|e| e.to_string())?;
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let props = WriterProperties::builder().set_compression(Compression::SNAPPY).build();
    let mut w = ArrowWriter::try_new(file, batch.schema(), Some(props)).map_err(|e| e.to_string())?;
    w.write(&batch).map_err(|e| e.to_string())?;
    w.close().map_err(|e| e.to_string())?;
    Ok(())
}

/// Read every row of an evaluation table. A file that is not Parquet, is truncated, or lacks a
/// column (or has it with another type) is an error naming the path and the column.
pub fn read(path: &Path) -> Result<Vec<EvalRecord>, StageError> {
    let at = |e: &dyn std::fmt::Display| StageError::new(e.to_string()).in_file(path.display());
    let f = std::fs::File::open(path).map_err(|e| at(&e))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(f).and_then(|b| b.build()).map_err(|e| at(&e))?;
    let mut rows = Vec::new();
    for batch in reader {
        let b = batch.map_err(|e| at(&e))?;
        let col = |n: &str| b.column_by_name(n).ok_or_else(|| at(&format!("no column {n}")));
        let typed = |n: &str, want: &str| at(&format!("column {n} is not {want}"));
        let s =
            |n: &str| col(n).and_then(|c| c.as_string_opt::<i32>().cloned().ok_or_else(|| typed(n, "a string column")));
        let u32c =
            |n: &str| col(n).and_then(|c| c.as_primitive_opt::<UInt32Type>().cloned().ok_or_else(|| typed(n, "u32")));
        let u64c =
            |n: &str| col(n).and_then(|c| c.as_primitive_opt::<UInt64Type>().cloned().ok_or_else(|| typed(n, "u64")));
        let f64c =
            |n: &str| col(n).and_then(|c| c.as_primitive_opt::<Float64Type>().cloned().ok_or_else(|| typed(n, "f64")));
        let boolc =
            |n: &str| col(n).and_then(|c| c.as_boolean_opt().cloned().ok_or_else(|| typed(n, "a boolean column")));
        let (scen, pol, epol, end) = (s("scenario")?, s("policy")?, s("evader_policy")?, s("end")?);
        let [pursuers, episode, captures, collisions, boundary, ventries, vends, steps, c_steps, v_steps] = [
            "pursuers",
            "episode",
            "captures",
            "collisions",
            "boundary",
            "vortex_entries",
            "vortex_ends",
            "steps",
            "collision_penalty_steps",
            "vortex_penalty_steps",
        ]
        .map(u32c);
        let [seed, f_steps, f_solved, f_relaxed, f_failed] =
            ["seed", "filter_steps", "filter_solved", "filter_relaxed", "filter_failed"].map(u64c);
        let [preward, ereward, first, t_c, t_e1, t_e2, t_t] = [
            "pursuer_reward",
            "evader_reward",
            "first_capture_s",
            "pursuer_r_collision",
            "pursuer_r_approach",
            "pursuer_r_capture",
            "pursuer_r_vortex",
        ]
        .map(f64c);
        let (captured, filtered) = (boolc("captured")?, boolc("filtered")?);
        let vehicle = col("vehicle_rewards")?
            .as_list_opt::<i32>()
            .cloned()
            .ok_or_else(|| typed("vehicle_rewards", "a list column"))?;
        let (pursuers, episode, captures, collisions, boundary) =
            (pursuers?, episode?, captures?, collisions?, boundary?);
        let (ventries, vends, steps, c_steps, v_steps) = (ventries?, vends?, steps?, c_steps?, v_steps?);
        let (seed, f_steps, f_solved, f_relaxed, f_failed) = (seed?, f_steps?, f_solved?, f_relaxed?, f_failed?);
        let (preward, ereward, first, t_c, t_e1, t_e2, t_t) = (preward?, ereward?, first?, t_c?, t_e1?, t_e2?, t_t?);
        for r in 0..b.num_rows() {
            let v = vehicle.value(r);
            let v = v.as_primitive_opt::<Float64Type>().ok_or_else(|| typed("vehicle_rewards", "a list of f64"))?;
            rows.push(EvalRecord {
                scenario: scen.value(r).into(),
                policy: pol.value(r).into(),
                evader_policy: epol.value(r).into(),
                pursuers: pursuers.value(r),
                episode: episode.value(r),
                seed: seed.value(r),
                pursuer_reward: preward.value(r),
                evader_reward: ereward.value(r),
                vehicle_rewards: v.values().to_vec(),
                captures: captures.value(r),
                captured: captured.value(r),
                first_capture_s: first.is_valid(r).then(|| first.value(r)),
                collisions: collisions.value(r),
                boundary: boundary.value(r),
                vortex_entries: ventries.value(r),
                vortex_ends: vends.value(r),
                steps: steps.value(r),
                end: end.value(r).into(),
                filtered: filtered.value(r),
                filter: [f_steps.value(r), f_solved.value(r), f_relaxed.value(r), f_failed.value(r)],
                terms: [t_c.value(r), t_e1.value(r), t_e2.value(r), t_t.value(r)],
                penalty_steps: [c_steps.value(r), v_steps.value(r)],
            });
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_and_a_missing_column_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("eval.parquet");
        let rows = vec![
            EvalRecord {
                scenario: "simple".into(),
                policy: "bc + filter".into(),
                evader_policy: "scripted".into(),
                pursuers: 2,
                seed: 1_000_000,
                pursuer_reward: -12.5,
                vehicle_rewards: vec![-6.0, -6.5, 3.0],
                captures: 1,
                captured: true,
                first_capture_s: Some(41.5),
                end: "captured".into(),
                filtered: true,
                filter: [10, 4, 1, 0],
                terms: [-1.0, 2.0, 3.0, -16.5],
                penalty_steps: [2, 7],
                ..Default::default()
            },
            EvalRecord { episode: 1, end: "step-limit".into(), ..Default::default() },
        ];
        write(&p, &rows).unwrap();
        assert_eq!(read(&p).unwrap(), rows);
        // A table without the summary's columns is refused with the column's name.
        let batch = RecordBatch::try_from_iter([(
            "scenario",
            Arc::new(arrow_array::StringArray::from(vec!["simple"])) as ArrayRef,
        )])
        .unwrap();
        let q = dir.path().join("short.parquet");
        let mut w = ArrowWriter::try_new(std::fs::File::create(&q).unwrap(), batch.schema(), None).unwrap();
        w.write(&batch).unwrap();
        w.close().unwrap();
        let e = read(&q).unwrap_err();
        assert_eq!(e.file.as_deref(), Some(q.display().to_string().as_str()), "the file as a field");
        assert!(e.message.contains("no column"), "{e}");
        assert!(e.to_string().starts_with(&format!("{}: ", q.display())), "{e}");
        std::fs::write(&q, b"not parquet").unwrap();
        assert_eq!(read(&q).unwrap_err().file, Some(q.display().to_string()));
    }
}
