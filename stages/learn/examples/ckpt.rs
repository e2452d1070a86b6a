//! Probe: train MAISAC at the quick profile's scale, keep every episode's actors, and play
//! some of them in the stage-2 game with 2 pursuers. `ckpt EPISODES EVAL_EPISODES EVERY`.
use mmots_learn::maisac::{train, MaisacConfig, SacPolicy};
use mmots_learn::sac::{Actor, SacConfig};
use mmots_sim::{Action, Env, Policy, ScenarioConfig};

fn play(actors: &[std::path::PathBuf], pursuers: usize, episodes: u64, hidden: i64) -> Vec<f64> {
    let mut cfg = ScenarioConfig::preset("simple", 2, pursuers).expect("preset");
    cfg.max_steps = 1000;
    let mut env = Env::new(cfg).expect("env");
    let n = env.n_agents();
    let d = env.obs_size(env.role(0)) as i64;
    let mut pol: Vec<Box<dyn Policy + Send>> = (0..pursuers)
        .map(|k| {
            Box::new(SacPolicy::new(Actor::load(&actors[k % actors.len()], d, 2, hidden).unwrap()))
                as Box<dyn Policy + Send>
        })
        .collect();
    pol.push(mmots_sim::BuiltinPolicy::Scripted.build(env.role(n - 1), 0));
    let mut out = Vec::new();
    for ep in 0..episodes {
        let seed = 1_000_000 + ep;
        env.reset_in_place(seed).unwrap();
        for p in pol.iter_mut() {
            p.reset(seed);
        }
        let mut tot = 0.0;
        let mut acts = vec![Action::default(); n];
        while env.running() {
            for i in 0..n {
                if env.active(i) {
                    acts[i] = pol[i].act(&env, i);
                }
            }
            env.step_in_place(&acts).unwrap();
            for i in 0..pursuers {
                tot += env.rewards()[i];
            }
        }
        out.push(tot);
    }
    out
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, d: u64| a.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (episodes, eval_eps, every) = (num(0, 120) as u32, num(1, 10), num(2, 10) as u32);
    let hidden = 64;
    let mut cfg = ScenarioConfig::preset("simple", 1, 2).expect("preset");
    cfg.max_steps = 500;
    cfg.spawn.min_separation = 40.0;
    cfg.reward.w_approach = 0.2;
    let mc = MaisacConfig {
        sac: SacConfig { hidden, ..SacConfig::default() },
        episodes,
        warmup: 2000,
        batch: 64,
        replay: 100_000,
        reward_scale: 0.01,
        learn_evaders: false,
        ..MaisacConfig::default()
    };
    let dir = std::env::temp_dir().join("mmots-ckpt");
    std::fs::create_dir_all(&dir).unwrap();
    let mut env = Env::new(cfg).expect("env");
    let mut train_rewards = Vec::new();
    train(&mut env, &mc, 0, |r, agents| {
        train_rewards.push(r.rewards[..2].iter().sum::<f64>() / 2.0);
        for i in 0..agents.len() {
            agents.save_actor(i, &dir.join(format!("ep{}-p{i}.safetensors", r.episode))).unwrap();
        }
        Ok(())
    })
    .unwrap();
    let mut best: Vec<usize> = (0..train_rewards.len()).collect();
    best.sort_by(|x, y| train_rewards[*y].total_cmp(&train_rewards[*x]));
    let mut eps: Vec<u32> = (0..episodes).filter(|e| e % every == every - 1).collect();
    eps.extend(best[..8].iter().map(|&e| e as u32));
    for e in eps {
        let files: Vec<_> = (0..2).map(|i| dir.join(format!("ep{e}-p{i}.safetensors"))).collect();
        let mut line = format!("ep {e:3} train {:8.0}", train_rewards[e as usize]);
        for np in [1, 2, 4] {
            let r = play(&files, np, eval_eps, hidden);
            let mean = r.iter().sum::<f64>() / r.len() as f64;
            let ok = r.iter().filter(|x| **x > -1000.0).count();
            line += &format!(" | {np}p mean {mean:8.0} ok {ok:2}/{}", r.len());
        }
        println!("{line}");
    }
}
