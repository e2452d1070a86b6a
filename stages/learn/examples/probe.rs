//! Train MAISAC in the stage-1 game and print every episode: a probe for choosing the quick
//! profile's scale. `cargo run --release -p mmots-learn --example probe -- EPISODES STEPS
//! HIDDEN BATCH REWARD_SCALE WARMUP [SCENARIO]`; environment variables SEP, APPROACH,
//! COLLISION and CAPTURE override the spawn separation and the reward weights, EVADERS trains
//! the evaders too.

use mmots_learn::maisac::{train, MaisacConfig};
use mmots_learn::sac::SacConfig;
use mmots_sim::{Env, ScenarioConfig};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, d: f64| a.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let mut cfg = ScenarioConfig::preset(a.get(6).map_or("simple", |s| s.as_str()), 1, 2).expect("preset");
    cfg.max_steps = num(1, 1000.0) as u32;
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = var("SEP") {
        cfg.spawn.min_separation = v;
    }
    if let Some(v) = var("APPROACH") {
        cfg.reward.w_approach = v;
    }
    if let Some(v) = var("COLLISION") {
        cfg.reward.w_collision = v;
    }
    if let Some(v) = var("CAPTURE") {
        cfg.reward.w_capture = v;
    }
    let mc = MaisacConfig {
        sac: SacConfig { hidden: num(2, 128.0) as i64, ..SacConfig::default() },
        episodes: num(0, 20.0) as u32,
        warmup: num(5, 2000.0) as usize,
        batch: num(3, 128.0) as usize,
        replay: 200_000,
        reward_scale: num(4, 0.01),
        learn_evaders: std::env::var("EVADERS").is_ok(),
        ..MaisacConfig::default()
    };
    let mut env = Env::new(cfg).expect("env");
    let t0 = std::time::Instant::now();
    train(&mut env, &mc, 0, |r, _| {
        println!(
            "ep {:3} steps {:5} reward {:?} captures {:?} near {:?} ends {:?} ({:.0} s)",
            r.episode,
            r.steps,
            r.rewards.iter().map(|x| x.round()).collect::<Vec<_>>(),
            r.captures,
            r.near_steps,
            r.ends,
            t0.elapsed().as_secs_f64()
        );
        Ok(())
    })
    .expect("train");
}
