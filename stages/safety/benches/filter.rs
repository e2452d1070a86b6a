//! Time per filtered vehicle-step, with and without a solve, and the share of steps that skip
//! the solve, over real episodes (simple scenario, 3 pursuers and a scripted evader, Fossen
//! dynamics): scripted, random and adversarial (full speed at the nearest obstacle) references.
//! `cargo bench -p mmots-safety --bench filter`; the table is printed before criterion's lines.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use mmots_safety::{FilterConfig, SafetyFilter, Verdict};
use mmots_sim::policy::Policy;
use mmots_sim::{Action, BuiltinPolicy, Env, Role, ScenarioConfig};
use nalgebra::Vector2;

struct Kamikaze;

impl Policy for Kamikaze {
    fn act(&mut self, e: &Env, i: usize) -> Action {
        let p = e.state(i).position();
        let o = e
            .config()
            .obstacles
            .iter()
            .min_by(|a, b| (p - Vector2::new(a.x, a.y)).norm().total_cmp(&(p - Vector2::new(b.x, b.y)).norm()));
        let Some(o) = o else { return Action::new(3.0, 0.0) };
        let d = Vector2::new(o.x, o.y) - p;
        Action::new(
            3.0,
            (2.0 * mmots_sim::dynamics::wrap_angle(d.y.atan2(d.x) - e.state(i).heading())).clamp(-2.0, 2.0),
        )
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

fn episodes(name: &str, reference: &dyn Fn(u64, usize) -> Box<dyn Policy + Send>) {
    let mut c = ScenarioConfig::preset("simple", 2, 3).unwrap();
    c.max_steps = 1500;
    let mut e = Env::new(c).unwrap();
    let (mut solve_us, mut pass_us) = (Vec::new(), Vec::new());
    let mut relaxed = 0;
    for ep in 0..10u64 {
        e.reset(7000 + ep).unwrap();
        let mut pols: Vec<Box<dyn Policy + Send>> = (0..e.n_agents())
            .map(|i| {
                if e.role(i) == Role::Evader {
                    BuiltinPolicy::Scripted.build(Role::Evader, 0)
                } else {
                    reference(ep, i)
                }
            })
            .collect();
        let mut filters: Vec<SafetyFilter> =
            (0..e.n_agents()).map(|_| SafetyFilter::new(FilterConfig::default())).collect();
        while e.running() {
            let mut acts = Vec::with_capacity(e.n_agents());
            for i in 0..e.n_agents() {
                let r = pols[i].act(&e, i);
                if e.role(i) == Role::Pursuer && e.active(i) {
                    let t = Instant::now();
                    let (u, v) = filters[i].filter(&e, i, r);
                    let us = t.elapsed().as_secs_f64() * 1e6;
                    match v {
                        Verdict::Passed => pass_us.push(us),
                        Verdict::Relaxed(_) => {
                            relaxed += 1;
                            solve_us.push(us)
                        }
                        _ => solve_us.push(us),
                    }
                    acts.push(u);
                } else {
                    acts.push(r);
                }
            }
            e.step_in_place(&acts).unwrap();
        }
    }
    let n = solve_us.len() + pass_us.len();
    let p99 = {
        let mut s = solve_us.clone();
        s.sort_by(f64::total_cmp);
        s.get(s.len() * 99 / 100).copied().unwrap_or(f64::NAN)
    };
    eprintln!(
        "{name:<12} {n:>7} steps  skip {:>5.1} %  median with solve {:>6.1} us (p99 {:>6.1})  median without {:>5.2} us  relaxed {relaxed}",
        100.0 * pass_us.len() as f64 / n as f64,
        median(&mut solve_us),
        p99,
        median(&mut pass_us)
    );
}

fn bench(c: &mut Criterion) {
    eprintln!("reference     vehicle-steps  share that skips the solve, time per filtered step");
    episodes("scripted", &|_, _| BuiltinPolicy::Scripted.build(Role::Pursuer, 0));
    episodes("random", &|ep, i| BuiltinPolicy::Random.build(Role::Pursuer, ep * 10 + i as u64));
    episodes("adversarial", &|_, _| Box::new(Kamikaze));

    let mut cfg = ScenarioConfig::preset("simple", 2, 1).unwrap();
    cfg.dynamics.mode = mmots_sim::DynamicsMode::Kinematic;
    let mut e = Env::new(cfg).unwrap();
    e.reset(1).unwrap();
    e.place(1, 40.0, 380.0, 0.0);
    // 20 m from the surface of the obstacle at (321, 100), heading at it too fast: every call
    // solves (and the hard problem is feasible).
    e.place(0, 279.0, 103.0, 0.0);
    let mut f = SafetyFilter::new(FilterConfig::default());
    assert!(matches!(f.filter(&e, 0, Action::new(3.0, 0.0)).1, Verdict::Solved));
    let mut g = c.benchmark_group("filter");
    g.bench_function("with_solve", |b| b.iter(|| black_box(f.filter(&e, 0, black_box(Action::new(3.0, 0.0))))));
    e.place(0, 200.0, 40.0, 0.0);
    g.bench_function("already_safe", |b| b.iter(|| black_box(f.filter(&e, 0, black_box(Action::new(2.0, 0.1))))));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
