//! How fast the commands that train nothing start: each one run as a process, start to exit,
//! `mmots` (which does not link libtorch) beside `mmots-worker numeric` (which loads it, as
//! every process that computes with libtorch does). `cargo bench --bench startup`.
//!
//! - `--help`
//! - `status` of experiments/smoke.yaml against an empty store (plans and keys 10 instances)
//! - `scenario` (the simple preset, resolved, as JSON)
//! - `sim`: one 1-step episode to Parquet
//! - `datasets list` of an empty registry
//! - `store verify` of an empty store

use std::path::Path;
use std::process::{Command, Stdio};

use criterion::{criterion_group, criterion_main, Criterion};

fn run(exe: &str, args: &[&str], env: &[(&str, &Path)]) {
    let ok = Command::new(exe)
        .args(args)
        .envs(env.iter().map(|(k, v)| (*k, v.as_os_str())))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .expect("start")
        .success();
    assert!(ok, "{exe} {args:?} failed");
}

fn bench(c: &mut Criterion) {
    let mmots = env!("CARGO_BIN_EXE_mmots");
    let worker = env!("CARGO_BIN_EXE_mmots-worker");
    let dir = tempfile::tempdir().unwrap();
    let store = dir.path().join("store");
    let registry = dir.path().join("registry");
    let out = dir.path().join("sim.parquet");
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/smoke.yaml");
    let env = [("MMOTS_STORE", store.as_path()), ("MMOTS_REGISTRY", registry.as_path())];
    std::fs::create_dir_all(&store).unwrap();
    let mut g = c.benchmark_group("startup");
    g.sample_size(20);
    g.bench_function("mmots --help", |b| b.iter(|| run(mmots, &["--help"], &env)));
    g.bench_function("mmots status smoke.yaml", |b| b.iter(|| run(mmots, &["status", spec.to_str().unwrap()], &env)));
    g.bench_function("mmots scenario", |b| b.iter(|| run(mmots, &["scenario"], &env)));
    g.bench_function("mmots sim (1 step)", |b| {
        b.iter(|| run(mmots, &["sim", "--episodes", "1", "--max-steps", "1", "--out", out.to_str().unwrap()], &env))
    });
    g.bench_function("mmots datasets list", |b| b.iter(|| run(mmots, &["datasets", "list"], &env)));
    g.bench_function("mmots store verify", |b| b.iter(|| run(mmots, &["store", "verify"], &env)));
    g.sample_size(10);
    g.bench_function("mmots-worker numeric (loads libtorch)", |b| b.iter(|| run(worker, &["numeric"], &env)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
