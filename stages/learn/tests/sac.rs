//! SAC learns a tiny task: one pursuer, a still evader, no obstacles, no current. A random
//! pursuer seldom gets within the capture distance in time; a trained one nearly always does.
//! Learning outcomes are asserted over several training seeds (a median or a count, with a
//! margin), so that no machine's rounding decides a test.

use mmots_learn::deterministic;
use mmots_learn::replay::Replay;
use mmots_learn::sac::{Sac, SacConfig};
use mmots_sim::{Action, DynamicsMode, Env, ScenarioConfig};
use rand::{Rng, SeedableRng};

static TORCH: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn tiny() -> Env {
    let mut c = ScenarioConfig::preset("simple", 2, 1).unwrap();
    c.obstacles.clear();
    c.vortices.clear();
    // Starts within a 140 m square in the middle, at least 80 m apart: 300 steps at 3 m/s
    // cover 225 m, so every episode can end in a capture.
    c.max_steps = 300;
    c.spawn.wall_margin = 130.0;
    c.dynamics.mode = DynamicsMode::Kinematic;
    c.spawn.min_separation = 80.0;
    // A clear shaping signal: +-1 per step for closing or opening the distance.
    c.reward.w_approach = 4.0;
    Env::new(c).unwrap()
}

fn to_env(a: &[f32]) -> Action {
    Action::new((a[0] as f64 + 1.0) * 1.5, a[1] as f64 * 2.0)
}

/// Capture rate over `n` evaluation episodes of a policy mapping the pursuer's observation to
/// an action in [-1, 1]^2.
fn capture_rate(env: &mut Env, n: u64, mut policy: impl FnMut(&[f32]) -> Vec<f32>) -> f64 {
    let mut caught = 0;
    for ep in 0..n {
        env.reset(90_000 + ep).unwrap();
        let mut got = false;
        while env.running() {
            let a = policy(env.obs(0));
            env.step_in_place(&[to_env(&a), Action::new(0.0, 0.0)]).unwrap();
            got |= env.infos()[0].captures > 0;
        }
        caught += got as u32;
    }
    caught as f64 / n as f64
}

fn train(seed: u64, episodes: u64) -> Sac {
    deterministic(seed as i64, 1);
    let mut env = tiny();
    let obs_dim = env.obs_size(mmots_sim::Role::Pursuer);
    let cfg = SacConfig { hidden: 64, ..SacConfig::default() };
    let mut sac = Sac::new(obs_dim as i64, 2, cfg).unwrap();
    let mut buf = Replay::new(100_000, obs_dim, 2, seed);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut steps = 0;
    for ep in 0..episodes {
        env.reset(seed * 1000 + ep).unwrap();
        while env.running() {
            let obs = env.obs(0).to_vec();
            let a: Vec<f32> = if steps < 500 {
                vec![rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]
            } else {
                sac.act(&obs, false)
            };
            env.step_in_place(&[to_env(&a), Action::new(0.0, 0.0)]).unwrap();
            // Rewards scaled by 1/10: a capture is worth 90, a closing step 0.1.
            buf.push(&obs, &a, (env.rewards()[0] / 10.0) as f32, env.obs(0), env.terminated()[0]);
            steps += 1;
            if steps >= 500 {
                let b = buf.sample(128);
                sac.update(&b);
            }
        }
    }
    sac
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[test]
fn sac_learns_to_reach_a_still_evader() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let mut env = tiny();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let random = capture_rate(&mut env, 30, |_| vec![rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]);
    let trained: Vec<f64> = [1, 2, 3]
        .into_iter()
        .map(|seed| {
            let sac = train(seed, 30);
            capture_rate(&mut env, 30, |o| sac.act(o, true))
        })
        .collect();
    eprintln!("capture rate: random {random:.2}, SAC from seeds 1, 2, 3: {trained:.2?}");
    assert!(random <= 0.2, "the task is too easy for random: {random}");
    // Seen: 1.00 for each seed in the reproducible mode.
    let m = median(trained.clone());
    assert!(m >= 0.7, "SAC did not learn: median {m:.2} over seeds {trained:.2?} (random {random})");
}

#[test]
fn same_seed_same_weights() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let a = train(3, 5).weights();
    let b = train(3, 5).weights();
    let c = train(4, 5).weights();
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_ne!(a, c);
}

/// Two vehicles, each in its own copy of the tiny task, trained as one ensemble.
fn train_ensemble(seed: u64, episodes: u64) -> mmots_learn::ensemble::SacEnsemble {
    mmots_learn::seeded(seed, || {
        let mut envs = [tiny(), tiny()];
        let obs_dim = envs[0].obs_size(mmots_sim::Role::Pursuer);
        let cfg = SacConfig { hidden: 64, ..SacConfig::default() };
        let mut ens = mmots_learn::ensemble::SacEnsemble::new(2, obs_dim as i64, 2, cfg).unwrap();
        let mut bufs: Vec<Replay> = (0..2).map(|i| Replay::new(100_000, obs_dim, 2, seed + i as u64)).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut steps = 0;
        for ep in 0..episodes {
            for (i, env) in envs.iter_mut().enumerate() {
                env.reset(seed * 1000 + ep * 2 + i as u64).unwrap();
            }
            // Both copies run 300 steps (the tiny task's limit) unless one ends early; a copy
            // that ended waits for the other.
            while envs.iter().any(|e| e.running()) {
                let obs: Vec<Vec<f32>> = envs.iter().map(|e| e.obs(0).to_vec()).collect();
                let refs: Vec<&[f32]> = obs.iter().map(|o| o.as_slice()).collect();
                let acts: Vec<Vec<f32>> = if steps < 500 {
                    (0..2).map(|_| vec![rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]).collect()
                } else {
                    ens.act(&refs, false)
                };
                for (i, env) in envs.iter_mut().enumerate() {
                    if env.running() {
                        env.step_in_place(&[to_env(&acts[i]), Action::new(0.0, 0.0)]).unwrap();
                        let r = (env.rewards()[0] / 10.0) as f32;
                        bufs[i].push(&obs[i], &acts[i], r, env.obs(0), env.terminated()[0]);
                    }
                }
                steps += 1;
                if steps >= 500 {
                    let batches = [bufs[0].sample(128), bufs[1].sample(128)];
                    ens.update(&batches);
                }
            }
        }
        ens
    })
}

#[test]
fn an_ensemble_of_two_learns_the_task_for_both_and_each_member_is_a_sac_actor() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let mut env = tiny();
    let d = env.obs_size(mmots_sim::Role::Pursuer);
    let mut rates = Vec::new();
    for seed in [1, 2] {
        let ens = train_ensemble(seed, 30);
        for i in 0..2 {
            let path = dir.path().join(format!("actor-{seed}-{i}.safetensors"));
            ens.save_actor(i, &path).unwrap();
            let actor = mmots_learn::sac::Actor::load(&path, d as i64, 2, 64).unwrap();
            // The saved member acts as the member does inside the ensemble.
            let o: Vec<f32> = (0..d).map(|j| (j as f32 * 0.37).sin()).collect();
            let inside = &ens.act(&[o.as_slice(), o.as_slice()], true)[i as usize];
            let alone = actor.act(&o);
            assert!(inside.iter().zip(&alone).all(|(x, y)| (x - y).abs() < 1e-6), "{inside:?} vs {alone:?}");
            rates.push(capture_rate(&mut env, 30, |o| actor.act(o)));
        }
    }
    eprintln!("ensemble members (seed 1: 0, 1; seed 2: 0, 1): capture rates {rates:.2?}");
    // Both members of both trainings learn; one of four may fall short of the margin.
    let learned = rates.iter().filter(|&&r| r >= 0.7).count();
    assert!(learned >= 3, "only {learned} of 4 members learned: {rates:.2?}");
}

#[test]
fn an_ensemble_gives_the_same_weights_for_the_same_seed() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let a = train_ensemble(3, 3).weights();
    let b = train_ensemble(3, 3).weights();
    let c = train_ensemble(4, 3).weights();
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_ne!(a, c);
}

/// `Actor::fit_mean` (the `distill` stage's fit) moves a trained actor's mean action onto new
/// labels from its own weights, writes what `Actor::load` reads back, and refuses rows that do
/// not pair up.
#[test]
fn an_actor_fitted_to_labels_acts_as_they_say_and_reads_back() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let (d, hidden) = (6usize, 32i64);
    let sac = mmots_learn::seeded(3, || Sac::new(d as i64, 2, SacConfig { hidden, ..SacConfig::default() })).unwrap();
    let path = dir.path().join("actor.safetensors");
    sac.save_actor(&path).unwrap();
    let mut actor = mmots_learn::sac::Actor::load(&path, d as i64, 2, hidden).unwrap();
    // The label: a smooth function of the observation the fresh actor knows nothing of.
    let target = |o: &[f32]| [(o[0] - o[1]).tanh() * 0.7, -0.4 + 0.3 * o[2]];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let (mut obs, mut labels) = (Vec::new(), Vec::new());
    for _ in 0..2000 {
        let o: Vec<f32> = (0..d).map(|_| rng.random_range(-1.0..1.0f32)).collect();
        labels.extend(target(&o));
        obs.extend(o);
    }
    let (before, after) = actor.fit_mean(&obs, &labels, 1500, 64, 3e-3, 1).unwrap();
    assert!(after < 0.1 * before && after < 0.01, "loss {before} -> {after}");
    let o: Vec<f32> = (0..d).map(|j| (j as f32 * 0.37).sin() * 0.8).collect();
    let (a, want) = (actor.act(&o), target(&o));
    assert!(a.iter().zip(want).all(|(x, y)| (x - y).abs() < 0.15), "{a:?} against {want:?}");
    let saved = dir.path().join("fitted.safetensors");
    actor.save(&saved).unwrap();
    let back = mmots_learn::sac::Actor::load(&saved, d as i64, 2, hidden).unwrap();
    assert_eq!(back.act(&o), a, "read back, it acts the same");
    assert!(actor.fit_mean(&obs[..d * 10], &labels[..2 * 11], 1, 4, 1e-3, 0).is_err(), "10 rows against 11 labels");
}

/// `Actor::widened` (the `distill` stage's `student_init: widened`) acts as the actor it widens,
/// and a fit then moves it; it refuses to narrow; a saved widened actor reads back at its width.
#[test]
fn a_widened_actor_acts_as_the_one_it_widens_until_fitted() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let (d, hidden) = (6usize, 16i64);
    let sac = mmots_learn::seeded(4, || Sac::new(d as i64, 2, SacConfig { hidden, ..SacConfig::default() })).unwrap();
    let path = dir.path().join("actor.safetensors");
    sac.save_actor(&path).unwrap();
    let actor = mmots_learn::sac::Actor::load(&path, d as i64, 2, hidden).unwrap();
    let mut wide = mmots_learn::seeded(5, || actor.widened(48)).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
    let rows: Vec<Vec<f32>> = (0..50).map(|_| (0..d).map(|_| rng.random_range(-1.0..1.0f32)).collect()).collect();
    for o in &rows {
        let (a, w) = (actor.act(o), wide.act(o));
        assert!(a.iter().zip(&w).all(|(x, y)| (x - y).abs() < 1e-5), "{a:?} against {w:?}");
    }
    assert!(mmots_learn::seeded(5, || actor.widened(8)).is_err(), "narrower than 16");
    let obs: Vec<f32> = rows.concat();
    let labels: Vec<f32> = rows.iter().flat_map(|o| [o[0].tanh() * 0.5, -0.3]).collect();
    let (before, after) = wide.fit_mean(&obs, &labels, 300, 16, 3e-3, 2).unwrap();
    assert!(after < 0.5 * before, "loss {before} -> {after}");
    let saved = dir.path().join("wide.safetensors");
    wide.save(&saved).unwrap();
    let back = mmots_learn::sac::Actor::load(&saved, d as i64, 2, 48).unwrap();
    assert_eq!(back.act(&rows[0]), wide.act(&rows[0]));
    assert!(mmots_learn::sac::Actor::load(&saved, d as i64, 2, hidden).is_err(), "saved at 48 units, not 16");
}

/// `Actor::fit_mean_with`'s barrier term (the `distill` stage's `barrier_weight`). The labels'
/// speed entry is noise the actor cannot fit, and each row's half-plane `x0 <= label0` passes
/// through its label. The squared error alone leaves the mean action near the noise's mean, on
/// the wrong side of about half the half-planes, by up to 0.125 on average (0.09-0.11 here: the
/// actor fits some of the noise). The barrier term at weight 10 moves it to the safe side
/// (near -0.27, and 0.026 outside, in theory) and leaves the other entry where it was. The
/// losses returned are the squared error's, so the barrier fit's is the higher. Three seeds;
/// mismatched half-planes are refused.
#[test]
fn a_barrier_term_moves_the_fitted_action_into_its_half_planes() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let (d, n, per_row) = (4usize, 400usize, 2usize);
    for seed in 0..3u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(100 + seed);
        let obs: Vec<f32> = (0..n * d).map(|_| rng.random_range(-1.0..1.0f32)).collect();
        let labels: Vec<f32> = (0..n).flat_map(|_| [rng.random_range(-0.5..0.5f32), 0.2]).collect();
        // x0 <= label0, then an all-zero half-plane (holds everywhere).
        let planes: Vec<f32> = (0..n).flat_map(|r| [1.0, 0.0, labels[2 * r], 0.0, 0.0, 0.0]).collect();
        let fit = |weight: Option<f64>| {
            let mut actor = mmots_learn::seeded(seed, || mmots_learn::sac::Actor::fresh(d as i64, 2, 16));
            let barrier = weight.map(|w| mmots_learn::sac::Barrier { rows: &planes, per_row, weight: w });
            let (_, after) = actor.fit_mean_with(&obs, &labels, barrier, 1500, 64, 3e-3, seed).unwrap();
            let acts: Vec<Vec<f32>> = (0..n).map(|r| actor.act(&obs[r * d..(r + 1) * d])).collect();
            let outside = (0..n).map(|r| (acts[r][0] - labels[2 * r]).max(0.0) as f64).sum::<f64>() / n as f64;
            let w_mean = acts.iter().map(|a| a[1] as f64).sum::<f64>() / n as f64;
            (after, outside, w_mean)
        };
        let (mse_plain, out_plain, w_plain) = fit(None);
        let (mse_barrier, out_barrier, w_barrier) = fit(Some(10.0));
        // `cargo test -p mmots-learn --test sac a_barrier -- --nocapture` shows them.
        eprintln!("seed {seed}: outside on average {out_plain:.3} without the term, {out_barrier:.3} with it");
        assert!(out_plain > 0.06, "seed {seed}: the squared error alone is {out_plain} outside on average");
        assert!(out_barrier < 0.5 * out_plain, "seed {seed}: {out_barrier} outside with the term, {out_plain} without");
        assert!((w_plain - 0.2).abs() < 0.05 && (w_barrier - 0.2).abs() < 0.05, "{w_plain} {w_barrier}");
        assert!(mse_barrier > mse_plain, "seed {seed}: squared error {mse_barrier} with the term, {mse_plain} without");
    }
    let mut actor = mmots_learn::seeded(0, || mmots_learn::sac::Actor::fresh(d as i64, 2, 16));
    let (obs, labels) = (vec![0f32; 10 * d], vec![0f32; 20]);
    let short = vec![0f32; 9 * per_row * 3];
    let barrier = mmots_learn::sac::Barrier { rows: &short, per_row, weight: 1.0 };
    assert!(actor.fit_mean_with(&obs, &labels, Some(barrier), 1, 4, 1e-3, 0).is_err(), "9 rows of half-planes for 10");
}
