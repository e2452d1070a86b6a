//! `mmots sim` end to end: the Parquet file, its metadata, determinism, the picture, and
//! clear errors for bad arguments.

use std::path::Path;
use std::process::{Command, Output};

use arrow_array::{Array, ListArray, RecordBatch};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use sha2::{Digest, Sha256};

fn mmots(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mmots")).args(args).output().expect("run mmots")
}

fn sim(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sim", "--episodes", "2", "--max-steps", "300", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = mmots(&args);
    assert!(o.status.success(), "mmots sim failed: {}", String::from_utf8_lossy(&o.stderr));
    o
}

fn sha(p: &Path) -> String {
    format!("{:x}", Sha256::digest(std::fs::read(p).unwrap()))
}

fn read(p: &Path) -> (Vec<RecordBatch>, Vec<(String, String)>) {
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(p).unwrap()).unwrap();
    let kv = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .iter()
        .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
        .collect();
    (b.build().unwrap().map(|r| r.unwrap()).collect(), kv)
}

#[test]
fn same_seed_gives_byte_identical_parquet() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (dir.path().join("a.parquet"), dir.path().join("b.parquet"), dir.path().join("c.parquet"));
    sim(&a, &["--seed", "7"]);
    sim(&b, &["--seed", "7"]);
    sim(&c, &["--seed", "8"]);
    assert_eq!(sha(&a), sha(&b));
    assert_ne!(sha(&a), sha(&c));
    let (ra, rb) = (dir.path().join("ra.parquet"), dir.path().join("rb.parquet"));
    sim(&ra, &["--seed", "7", "--policy", "random", "--dynamics", "kinematic"]);
    sim(&rb, &["--seed", "7", "--policy", "random", "--dynamics", "kinematic"]);
    assert_eq!(sha(&ra), sha(&rb));
}

#[test]
fn parquet_has_the_columns_rows_and_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sub/dir/s.parquet");
    let png = dir.path().join("s.png");
    let o = sim(&out, &["--pursuers", "2", "--plot", png.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    for word in ["pursuer", "evader", "total reward", "captures", "collisions", "vortex entries"] {
        assert!(stdout.contains(word), "summary lacks '{word}':\n{stdout}");
    }
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    let (batches, kv) = read(&out);
    let schema = batches[0].schema();
    for col in [
        "episode",
        "agent",
        "role",
        "t",
        "x",
        "y",
        "heading",
        "surge",
        "current_x",
        "current_y",
        "obs",
        "action_v",
        "action_w",
        "reward",
        "terminated",
        "truncated",
    ] {
        assert!(schema.field_with_name(col).is_ok(), "missing column {col}");
    }
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    assert!(rows > 0);
    // Observation sizes: 16 beams + 7 for a pursuer, + 9 for the evader.
    let b = &batches[0];
    let obs = b.column_by_name("obs").unwrap().as_any().downcast_ref::<ListArray>().unwrap();
    let agent = b.column_by_name("agent").unwrap().as_any().downcast_ref::<arrow_array::UInt16Array>().unwrap();
    for r in 0..b.num_rows() {
        let want = if agent.value(r) < 2 { 23 } else { 25 };
        assert_eq!(obs.value(r).len(), want);
    }
    // The reward's weighted terms sum to it; each vehicle's last row, and only it, carries the
    // observation after its step, and it ended (terminated or truncated) there.
    let f64s = |b: &arrow_array::RecordBatch, n: &str| -> Vec<f64> {
        b.column_by_name(n).unwrap().as_any().downcast_ref::<arrow_array::Float64Array>().unwrap().values().to_vec()
    };
    let bools = |b: &arrow_array::RecordBatch, n: &str| -> Vec<bool> {
        let a = b.column_by_name(n).unwrap().as_any().downcast_ref::<arrow_array::BooleanArray>().unwrap();
        (0..a.len()).map(|i| a.value(i)).collect()
    };
    let mut finals = 0;
    for b in &batches {
        let reward = f64s(b, "reward");
        let terms: Vec<Vec<f64>> = ["reward_collision", "reward_approach", "reward_capture", "reward_vortex"]
            .iter()
            .map(|n| f64s(b, n))
            .collect();
        let (term, trunc) = (bools(b, "terminated"), bools(b, "truncated"));
        let fin = b.column_by_name("final_obs").unwrap().as_any().downcast_ref::<ListArray>().unwrap();
        let obs = b.column_by_name("obs").unwrap().as_any().downcast_ref::<ListArray>().unwrap();
        for r in 0..b.num_rows() {
            let sum: f64 = terms.iter().map(|t| t[r]).sum();
            assert!((sum - reward[r]).abs() < 1e-9, "row {r}: terms sum to {sum}, reward {}", reward[r]);
            assert_eq!(fin.is_valid(r), term[r] || trunc[r], "row {r}");
            if fin.is_valid(r) {
                finals += 1;
                assert_eq!(fin.value(r).len(), obs.value(r).len());
            }
        }
    }
    // One final row per vehicle per episode: 3 vehicles, as many episodes as the file has.
    let episodes = kv.iter().find(|(k, _)| k == "mmots.episodes").unwrap().1.parse::<usize>().unwrap();
    assert_eq!(finals, 3 * episodes);
    let scenario = &kv.iter().find(|(k, _)| k == "mmots.scenario").unwrap().1;
    let v: serde_json::Value = serde_json::from_str(scenario).unwrap();
    assert_eq!(v["name"], "simple");
    assert_eq!(v["pursuers"], 2);
    assert_eq!(v["obstacles"].as_array().unwrap().len(), 2);
    for key in ["x", "y", "strength", "radius"] {
        assert!(v["vortices"][0][key].is_number(), "vortex lacks {key}");
    }
    for key in ["sonar", "reward", "dynamics", "hadcp", "spawn", "area", "dt", "max_steps"] {
        assert!(!v[key].is_null(), "scenario lacks {key}");
    }
    // The true current column is the field at (x, y).
    let x = b.column_by_name("x").unwrap().as_any().downcast_ref::<arrow_array::Float64Array>().unwrap();
    let y = b.column_by_name("y").unwrap().as_any().downcast_ref::<arrow_array::Float64Array>().unwrap();
    let cx = b.column_by_name("current_x").unwrap().as_any().downcast_ref::<arrow_array::Float64Array>().unwrap();
    let sc: mmots_sim::ScenarioConfig = serde_json::from_str(scenario).unwrap();
    let field = mmots_sim::CurrentField { vortices: sc.vortices };
    for r in (0..b.num_rows()).step_by(37) {
        let c = field.velocity(nalgebra::Vector2::new(x.value(r), y.value(r)));
        assert!((c.x - cx.value(r)).abs() < 1e-12);
    }
}

#[test]
fn pyarrow_reads_the_file() {
    // scripts/test points MMOTS_PYTHON at the venv that has pyarrow.
    let Ok(python) = std::env::var("MMOTS_PYTHON") else {
        eprintln!("MMOTS_PYTHON is not set: run through scripts/test to check pyarrow");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.parquet");
    sim(&out, &["--pursuers", "1"]);
    let script = "import sys, json, pyarrow.parquet as pq\n\
        t = pq.read_table(sys.argv[1])\n\
        md = pq.read_metadata(sys.argv[1]).metadata\n\
        sc = json.loads(md[b'mmots.scenario'])\n\
        print(t.num_rows, len(t.column('obs')[0]), sc['name'], t.column('role')[0])";
    let o = Command::new(python).args(["-c", script, out.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = String::from_utf8_lossy(&o.stdout);
    let parts: Vec<&str> = s.split_whitespace().collect();
    assert!(parts[0].parse::<usize>().unwrap() > 0);
    assert_eq!(parts[1..], ["23", "simple", "pursuer"]);
}

#[test]
fn bad_arguments_give_clear_errors_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.parquet");
    let o = out.to_str().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (&["sim", "--scenario", "nope", "--out", o], "unknown scenario 'nope' (known: table-i, simple, complex)"),
        (&["sim", "--episodes", "0", "--out", o], "--episodes"),
        (&["sim", "--pursuers", "0", "--out", o], "--pursuers"),
        (&["sim", "--stage", "3", "--out", o], "--stage"),
        (&["sim", "--plot", "a.jpg", "--out", o], "expected a .png or .svg"),
        (&["sim", "--policy", "clever", "--out", o], "invalid value 'clever'"),
    ];
    for (args, want) in cases {
        let r = mmots(args);
        assert!(!r.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(want), "{args:?}: stderr lacks '{want}':\n{err}");
    }
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no partial file left");
}

#[test]
fn scenario_files_are_read_and_checked() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f.parquet");
    let good = dir.path().join("good.yaml");
    std::fs::write(&good, "name: mine\nstage: 2\npursuers: 1\nobstacles: [{x: 200, y: 200, radius: 30}]\nvortices: []\nreward:\n  w_approach: 0.2\n").unwrap();
    let o =
        mmots(&["sim", "--scenario-file", good.to_str().unwrap(), "--max-steps", "50", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, kv) = read(&out);
    let v: serde_json::Value =
        serde_json::from_str(&kv.iter().find(|(k, _)| k == "mmots.scenario").unwrap().1).unwrap();
    assert_eq!(v["name"], "mine");
    assert_eq!(v["reward"]["w_approach"], 0.2);
    assert_eq!(v["reward"]["w_capture"], 1.0, "keys left out take the defaults");
    assert_eq!(v["obstacles"][0]["radius"], 30.0);

    let cases = [
        ("name: x\nrewrad:\n  w_capture: 2\n", "unknown field `rewrad`"),
        ("name: x\nreward:\n  w_capture: -1\n", "reward.w_capture"),
        ("name: x\nsonar:\n  beams: many\n", "line 3"),
        ("name: x\nobstacles: [{x: 900, y: 1, radius: 5}]\n", "obstacles[0]"),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let f = dir.path().join(format!("bad{i}.yaml"));
        std::fs::write(&f, text).unwrap();
        let bad_out = dir.path().join(format!("bad{i}.parquet"));
        let r = mmots(&["sim", "--scenario-file", f.to_str().unwrap(), "--out", bad_out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success());
        assert!(
            err.contains(want) && err.contains(&format!("bad{i}.yaml")),
            "case {i}: stderr lacks '{want}' or the file:\n{err}"
        );
        assert!(!bad_out.exists());
    }
}

#[test]
fn every_subcommand_has_help() {
    for args in [&["--help"][..], &["sim", "--help"], &["scenario", "--help"]] {
        let o = mmots(args);
        assert!(o.status.success());
        assert!(String::from_utf8_lossy(&o.stdout).contains("Usage"));
    }
    let o = mmots(&["scenario", "--scenario", "complex"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["vortices"].as_array().unwrap().len(), 4);
}

/// A command whose reader has gone (`mmots ... | head -1`) ends quietly: exit 0, no panic.
/// The pipe's read end is closed before the command starts, so its first line meets a
/// closed pipe every time.
#[test]
fn a_closed_stdout_ends_a_command_quietly() {
    for args in [&["scenario", "--scenario", "simple"][..], &["datasets", "list"][..], &["--help"][..]] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let dir = std::env::temp_dir().join(format!("mmots-pipe-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_mmots"))
            .current_dir(&dir)
            .args(args)
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(matches!(o.status.code(), Some(0) | Some(141)), "{args:?}: {:?} {err}", o.status);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
