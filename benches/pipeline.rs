//! Pipeline overheads: sha256 throughput of the store's hashing, and the warm re-run of a spec
//! with 56 stage instances of the game's stages (7 seeds x {scenario, rollout, 4 evaluations,
//! a random evaluation, a summary}, 10 episodes of at most 1500 steps each) next to its cold
//! run. `cargo bench --bench pipeline`.

use std::hint::black_box;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mmots_pipeline::key::sha256_hex;
use mmots_pipeline::progress::Quiet;
use mmots_pipeline::{plan, LocalExecutor, RunOptions, Runner, SpecFile, Store};

const SPEC: &str = "name: bench
scenario: {base: simple, overrides: {max_steps: 1500}}
stages:
  scenario: {kind: scenario}
  data: {kind: rollout, inputs: {scenario: scenario}, params: {episodes: 10, pursuers: 2, dataset: bench}}
  eval: {kind: evaluate, inputs: {scenario: scenario}, params: {episodes: 10}}
  eval-random: {kind: evaluate, inputs: {scenario: scenario}, params: {episodes: 10, policy: random, pursuers: 2}}
  summary: {kind: summary, inputs: {evals: [eval, eval-random]}}
sweeps:
  seed: [0, 1, 2, 3, 4, 5, 6]
  stages.eval.params.pursuers: [1, 2, 3, 4]
";

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("hash");
    let buf: Vec<u8> = (0..64u32 << 20).map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8).collect();
    g.throughput(Throughput::Bytes(buf.len() as u64));
    g.bench_function("sha256_64MiB", |b| b.iter(|| black_box(sha256_hex(&buf))));
    g.finish();

    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bench.yaml"), SPEC).unwrap();
    let kinds = mmots_kinds::contracts();
    let store = Store::open(dir.path().join("store")).unwrap();
    let cancel = AtomicBool::new(false);
    let jobs = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let run = || {
        let file = SpecFile::read(&dir.path().join("bench.yaml")).unwrap();
        let p = plan(&file, None, &kinds).unwrap();
        let r = Runner {
            plan: &p,
            kinds: &kinds,
            store: &store,
            registry: None,
            progress: &Quiet,
            cancel: &cancel,
            remote: None,
        };
        r.run(&LocalExecutor { jobs }, &RunOptions::default(), Some(&dir.path().join("bench.lock"))).unwrap()
    };
    let t = Instant::now();
    let cold = run();
    let cold_s = t.elapsed().as_secs_f64();
    assert_eq!(cold.ran(), 56);
    eprintln!("cold run: {} instances in {cold_s:.3} s ({jobs} jobs)", cold.instances.len());
    let mut g = c.benchmark_group("pipeline");
    g.sample_size(20);
    g.bench_function("plan_56_instances", |b| {
        b.iter(|| {
            let file = SpecFile::read(&dir.path().join("bench.yaml")).unwrap();
            black_box(plan(&file, None, &kinds).unwrap())
        })
    });
    g.bench_function("warm_rerun_56_instances", |b| {
        b.iter(|| {
            let r = run();
            assert_eq!(r.cached(), 56);
            black_box(r)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
