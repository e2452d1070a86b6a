//! The offline learners: a Decision Transformer overfits a small data set, CQL values actions
//! outside the data below what SAC values them, save then load acts identically, and the same
//! seed gives the same weights. Learning outcomes hold over several seeds (a median or a
//! count), so that no machine's rounding decides a test.

use mmots_learn::bc::{Bc, BcConfig};
use mmots_learn::cql::{Cql, CqlConfig};
use mmots_learn::dt::{DecisionTransformer, DtActor, DtConfig, SegmentSampler};
use mmots_learn::offline::{OfflineData, Trajectory};
use mmots_learn::sac::{Sac, SacConfig};
use mmots_learn::Network;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tch::{Kind, Tensor};

/// `n` trajectories of `len` steps in 4 dimensions; the action is a fixed function of the
/// observation and of the step, the reward 1 per step.
fn data(n: usize, len: usize, seed: u64, act: impl Fn(&[f32]) -> [f32; 2]) -> OfflineData {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let trajectories = (0..n)
        .map(|_| {
            let mut t = Trajectory::default();
            for i in 0..len {
                let o: Vec<f32> = (0..4).map(|_| rng.random_range(-1.0..1.0f32)).collect();
                t.act.extend(act(&o));
                t.obs.extend(o);
                t.rew.push(1.0);
                t.rtg.push((len - i) as f32);
            }
            t.terminated = true;
            t
        })
        .collect();
    OfflineData { obs_dim: 4, act_dim: 2, trajectories }
}

fn smooth(o: &[f32]) -> [f32; 2] {
    [(o[0] - 0.5 * o[1]).tanh() * 0.8, (o[2] * o[3] + 0.3).tanh() * 0.8]
}

fn small_dt() -> DtConfig {
    DtConfig {
        context: 8,
        width: 64,
        layers: 2,
        dropout: 0.0,
        lr: 1e-3,
        warmup: 10,
        batch: 32,
        steps: 400,
        rtg_scale: 10.0,
        max_timestep: 64,
        ..DtConfig::default()
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn decision_transformer_overfits_a_small_data_set() {
    let d = data(6, 30, 1, smooth);
    let cfg = small_dt();
    let mut falls = Vec::new();
    for seed in [3, 4, 5] {
        let fresh = mmots_learn::seeded(seed, || DecisionTransformer::new(4, 2, cfg, d.normaliser()));
        let mut sampler = SegmentSampler::new(&d, &fresh.norm, cfg.context as usize, cfg.rtg_scale, 9).unwrap();
        let probe = sampler.sample(256);
        let before = fresh.loss(&probe, false).double_value(&[]);
        let (dt, curve) = DecisionTransformer::train(&d, &cfg, seed, |_, _, _| Ok(())).unwrap();
        let after = dt.loss(&probe, false).double_value(&[]);
        assert_eq!(curve.step.len(), 8);
        falls.push(before / after);
    }
    eprintln!("DT loss falls (before / after) for seeds 3, 4, 5: {falls:.1?}");
    let m = median(falls.clone());
    assert!(m >= 10.0, "the loss did not fall tenfold: median fall {m:.1} over {falls:.1?}");
}

#[test]
fn padding_does_not_change_the_prediction_at_real_positions() {
    // The same 3 real steps, once alone (padded to K) and once as the end of a longer history
    // whose earlier steps are masked out: the prediction at the last step is the same.
    let d = data(2, 12, 2, smooth);
    let cfg = small_dt();
    let dt = mmots_learn::seeded(5, || DecisionTransformer::new(4, 2, cfg, d.normaliser()));
    let mut s = SegmentSampler::new(&d, &dt.norm, cfg.context as usize, cfg.rtg_scale, 1).unwrap().sample(1);
    s.mask = Tensor::from_slice(&[0f32, 0., 0., 0., 0., 1., 1., 1.]).view([1, 8]);
    let a = dt.forward(&s, false).select(1, 7);
    s.obs = s.obs.shallow_clone() * s.mask.unsqueeze(2) + (1.0 - s.mask.unsqueeze(2)) * 5.0;
    let b = dt.forward(&s, false).select(1, 7);
    assert!(f64::try_from((a - b).abs().max()).unwrap() < 1e-5);
}

#[test]
fn the_short_last_block_computes_the_same_actions() {
    let d = data(3, 15, 3, smooth);
    let cfg = DtConfig { layers: 3, ..small_dt() };
    let dt = mmots_learn::seeded(8, || DecisionTransformer::new(4, 2, cfg, d.normaliser()));
    let s = SegmentSampler::new(&d, &dt.norm, cfg.context as usize, cfg.rtg_scale, 2).unwrap().sample(16);
    let short = dt.forward_with(&s, false, false);
    let full = dt.forward_with(&s, false, true);
    assert_eq!(short.size(), vec![16, 8, 2]);
    assert!(f64::try_from((short - full).abs().max()).unwrap() < 1e-5);
}

/// The exact GELU (`gelu: exact`) computes the same network within the two functions' gap
/// (under 1e-3 at every unit), not the same bits, and still learns the data.
#[test]
fn the_exact_gelu_is_the_tanh_one_within_its_gap_and_learns() {
    use mmots_learn::dt::Gelu;
    let d = data(6, 30, 1, smooth);
    let tanh = small_dt();
    let exact = DtConfig { gelu: Gelu::Exact, ..tanh };
    let a = mmots_learn::seeded(5, || DecisionTransformer::new(4, 2, tanh, d.normaliser()));
    let b = mmots_learn::seeded(5, || DecisionTransformer::new(4, 2, exact, d.normaliser()));
    assert!(a.weights() == b.weights(), "the same initialisation");
    let s = SegmentSampler::new(&d, &a.norm, tanh.context as usize, tanh.rtg_scale, 2).unwrap().sample(64);
    let gap = f64::try_from((a.forward(&s, false) - b.forward(&s, false)).abs().max()).unwrap();
    assert!(gap > 0.0 && gap < 1e-2, "exact against tanh GELU: largest action difference {gap}");
    let probe = SegmentSampler::new(&d, &a.norm, tanh.context as usize, tanh.rtg_scale, 9).unwrap().sample(256);
    let mut falls = Vec::new();
    for seed in [3, 4, 5] {
        let fresh = mmots_learn::seeded(seed, || DecisionTransformer::new(4, 2, exact, d.normaliser()));
        let before = fresh.loss(&probe, false).double_value(&[]);
        let (dt, _) = DecisionTransformer::train(&d, &exact, seed, |_, _, _| Ok(())).unwrap();
        falls.push(before / dt.loss(&probe, false).double_value(&[]));
    }
    let m = median(falls.clone());
    assert!(m >= 10.0, "with the exact GELU the loss did not fall tenfold: median {m:.1} over {falls:.1?}");
}

#[test]
fn dt_save_then_load_acts_identically_and_weights_are_deterministic() {
    let d = data(3, 20, 4, smooth);
    let cfg = DtConfig { steps: 30, ..small_dt() };
    let (a, _) = DecisionTransformer::train(&d, &cfg, 11, |_, _, _| Ok(())).unwrap();
    let (b, _) = DecisionTransformer::train(&d, &cfg, 11, |_, _, _| Ok(())).unwrap();
    assert!(a.weights() == b.weights(), "same seed, same weights");
    let (c, _) = DecisionTransformer::train(&d, &cfg, 12, |_, _, _| Ok(())).unwrap();
    assert!(a.weights() != c.weights());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dt.safetensors");
    a.save(&path).unwrap();
    let loaded = DecisionTransformer::load(&path, 4, 2, cfg, a.norm.clone()).unwrap();
    let (mut x, mut y) = (DtActor::new(a, 20.0), DtActor::new(loaded, 20.0));
    for t in 0..12 {
        let o = &d.trajectories[0].obs[t * 4..(t + 1) * 4];
        assert_eq!(x.act(o, 1.0), y.act(o, 1.0));
    }
}

#[test]
fn bc_learns_the_actions_and_round_trips() {
    let d = data(8, 50, 5, smooth);
    let cfg = BcConfig { hidden: 64, steps: 600, batch: 64, ..BcConfig::default() };
    let falls: Vec<f64> = [1, 2, 3]
        .into_iter()
        .map(|seed| {
            let (_, curve) = Bc::train(&d, &cfg, seed).unwrap();
            curve.loss[0] / curve.loss.last().unwrap()
        })
        .collect();
    eprintln!("BC loss falls (first / last) for seeds 1, 2, 3: {falls:.1?}");
    let m = median(falls.clone());
    assert!(m > 5.0, "BC did not learn the actions: median fall {m:.1} over {falls:.1?}");
    let (bc, _) = Bc::train(&d, &cfg, 1).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bc.safetensors");
    bc.save(&path).unwrap();
    let back = Bc::load(&path, 4, 2, 64, bc.norm.clone()).unwrap();
    let o = &d.trajectories[1].obs[..4];
    assert_eq!(bc.act(o), back.act(o));
    let (again, _) = Bc::train(&d, &cfg, 1).unwrap();
    assert!(bc.weights() == again.weights());
}

#[test]
fn cql_values_actions_outside_the_data_below_sac() {
    // Every action in the data is near (0.5, 0.5); reward 1 per step. SAC's critics, trained
    // offline on the same batches, extrapolate to the unseen corner (-0.9, -0.9); CQL's
    // conservative term pushes it down.
    let d = data(20, 50, 6, |o| [0.5 + 0.05 * o[0], 0.5 + 0.05 * o[1]]);
    let tr = d.transitions();
    let steps = 500;
    let cfg = CqlConfig { hidden: 64, steps, batch: 128, reward_scale: 1.0, ..CqlConfig::default() };
    let norm = d.normaliser();
    let n = 200i64;
    let obs = Tensor::from_slice(&tr.obs[..(n * 4) as usize]).view([n, 4]);
    let ood = Tensor::full([n, 2], -0.9, (Kind::Float, tch::Device::Cpu));
    let data_act = Tensor::from_slice(&tr.act[..(n * 2) as usize]).view([n, 2]);
    let mut held = Vec::new();
    for seed in [7, 8, 9] {
        let (cql, _) = Cql::train(&d, &cfg, seed).unwrap();
        let sac = mmots_learn::seeded(seed, || {
            let mut sac = Sac::new(4, 2, SacConfig { hidden: 64, ..SacConfig::default() }).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            for _ in 0..steps {
                let mut b = tr.sample(128, 1.0, &mut rng);
                b.obs = norm.tensor(&b.obs);
                b.next = norm.tensor(&b.next);
                sac.update(&b);
            }
            sac
        });
        let q_cql_ood = cql.value(&obs, &ood).mean(Kind::Float).double_value(&[]);
        let q_cql_data = cql.value(&obs, &data_act).mean(Kind::Float).double_value(&[]);
        let q_sac_ood = sac.value(&norm.tensor(&obs), &ood).mean(Kind::Float).double_value(&[]);
        eprintln!("seed {seed}: CQL outside {q_cql_ood:.3}, on the data {q_cql_data:.3}; SAC outside {q_sac_ood:.3}");
        held.push(q_cql_ood < q_sac_ood && q_cql_ood < q_cql_data);
    }
    // Outside the data CQL is below SAC and below its own value of the data's actions.
    let count = held.iter().filter(|h| **h).count();
    assert!(count >= 2, "CQL was conservative for {count} of 3 seeds: {held:?}");
    let (cql, _) = Cql::train(&d, &cfg, 7).unwrap();
    let (again, _) = Cql::train(&d, &cfg, 7).unwrap();
    assert!(cql.weights() == again.weights());
}

#[test]
fn cqls_warm_start_brings_the_actor_to_the_data() {
    // With `bc_start` covering the whole run the actor learns the data's actions, by likelihood
    // or by BC's squared error (`bc_mse`): its mean action ends far nearer them than where it
    // started. (That the default keeps its bytes is what the committed lockfiles' CQL stages
    // check.)
    let d = data(20, 50, 6, smooth);
    let tr = d.transitions();
    let n = 500i64;
    let obs = Tensor::from_slice(&tr.obs[..(n * 4) as usize]).view([n, 4]);
    let data_act = Tensor::from_slice(&tr.act[..(n * 2) as usize]).view([n, 2]);
    let steps = 800;
    let err = |c: &Cql| (c.mean_action(&obs) - &data_act).pow_tensor_scalar(2).mean(Kind::Float).double_value(&[]);
    for bc_mse in [false, true] {
        let cfg = CqlConfig {
            hidden: 32,
            batch: 64,
            steps,
            policy_lr: 1e-3,
            reward_scale: 1.0,
            bc_start: Some(steps),
            bc_mse,
            ..CqlConfig::default()
        };
        for seed in [1, 2, 3] {
            let start = mmots_learn::seeded(seed, || Cql::new(4, 2, cfg, d.normaliser()).unwrap());
            let (cloned, _) = Cql::train(&d, &cfg, seed).unwrap();
            let (e0, e) = (err(&start), err(&cloned));
            eprintln!("mse {bc_mse}, seed {seed}: squared error of the mean action {e0:.4} at the start, {e:.4} after");
            assert!(e < 0.25 * e0, "mse {bc_mse}, seed {seed}: {e} against {e0} at the start");
        }
    }
}

#[test]
fn cqls_behaviour_term_keeps_the_actor_near_the_data() {
    // The data's actions scatter around `smooth`, and the reward is the first action: the
    // critics (with a small conservative weight) learn that more of it pays, so an actor that
    // follows them moves its first action up from the data's. With `bc_lambda` (TD3+BC's
    // form, no warm start) BC's squared error holds it back: for every seed its mean action
    // stays nearer `smooth` than the actor of SAC's term alone, and moves up less.
    let mut d = data(20, 50, 6, smooth);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for t in &mut d.trajectories {
        for (i, a) in t.act.iter_mut().enumerate() {
            *a = (*a + rng.random_range(-0.3..0.3f32)).clamp(-0.99, 0.99);
            if i % 2 == 0 {
                t.rew[i / 2] = *a;
            }
        }
    }
    let tr = d.transitions();
    let n = 500i64;
    let obs = Tensor::from_slice(&tr.obs[..(n * 4) as usize]).view([n, 4]);
    let clean: Vec<f32> = tr.obs[..(n * 4) as usize].chunks(4).flat_map(smooth).collect();
    let clean = Tensor::from_slice(&clean).view([n, 2]);
    let gap = |c: &Cql| {
        let diff = c.mean_action(&obs) - &clean;
        let up = diff.select(1, 0).mean(Kind::Float).double_value(&[]);
        (diff.pow_tensor_scalar(2).mean(Kind::Float).double_value(&[]), up)
    };
    let cfg = |bc_lambda| CqlConfig {
        hidden: 32,
        batch: 64,
        steps: 800,
        policy_lr: 1e-3,
        reward_scale: 1.0,
        weight: 0.5,
        bc_lambda,
        ..CqlConfig::default()
    };
    for seed in [1, 2, 3] {
        let (kept, _) = Cql::train(&d, &cfg(Some(0.5)), seed).unwrap();
        let (free, _) = Cql::train(&d, &cfg(None), seed).unwrap();
        let ((e, up), (e_free, up_free)) = (gap(&kept), gap(&free));
        eprintln!("seed {seed}: squared error {e:.4} and first action {up:+.3} with the term, {e_free:.4} and {up_free:+.3} without");
        assert!(e < e_free && up < up_free, "seed {seed}: {e}, {up:+} with the term; {e_free}, {up_free:+} without");
    }
}

#[test]
fn cql_in_the_lagrangian_form_holds_the_weighted_gap_near_its_target() {
    // The multiplier alpha' rises while weight x gap is above the target and falls while it
    // is below: with a target far above what the data gives it goes towards 0, with one far
    // below it grows; a fixed weight keeps it at 1 and gives the bytes it gave before.
    let d = data(20, 50, 6, |o| [0.5 + 0.05 * o[0], 0.5 + 0.05 * o[1]]);
    let tr = d.transitions();
    let run = |lagrange: Option<f64>, seed: u64| {
        let cfg = CqlConfig { hidden: 32, batch: 64, reward_scale: 1.0, lagrange, ..CqlConfig::default() };
        mmots_learn::seeded(seed, || {
            let mut cql = Cql::new(4, 2, cfg, d.normaliser()).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut last = None;
            for _ in 0..300 {
                let mut b = tr.sample(64, 1.0, &mut rng);
                b.obs = cql.norm.tensor(&b.obs);
                b.next = cql.norm.tensor(&b.next);
                last = Some(cql.update(&b));
            }
            last.unwrap()
        })
    };
    for seed in [1, 2, 3] {
        let (high, low, fixed) = (run(Some(1e4), seed), run(Some(1e-3), seed), run(None, seed));
        eprintln!(
            "seed {seed}: alpha' {:.3} (target 1e4), {:.3} (target 1e-3); weighted gap {:.3} / {:.3}",
            high.alpha_prime,
            low.alpha_prime,
            10.0 * high.conservative,
            10.0 * low.conservative
        );
        assert!(high.alpha_prime < 0.95 && low.alpha_prime > 1.05, "seed {seed}: {high:?} {low:?}");
        assert_eq!(fixed.alpha_prime, 1.0);
    }
}

#[test]
fn trainings_on_two_threads_at_once_give_the_weights_they_give_alone() {
    // Torch has one generator per process; every draw of a training is seeded from the
    // training's seed and the draw's number, so a training next to another is unchanged.
    let d = data(4, 25, 6, smooth);
    let cfg = DtConfig { steps: 40, dropout: 0.1, ..small_dt() };
    let alone = DecisionTransformer::train(&d, &cfg, 11, |_, _, _| Ok(())).unwrap().0.weights();
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| DecisionTransformer::train(&d, &cfg, 11, |_, _, _| Ok(())).unwrap().0.weights());
        let b = s.spawn(|| DecisionTransformer::train(&d, &cfg, 12, |_, _, _| Ok(())).unwrap().0.weights());
        (a.join().unwrap(), b.join().unwrap())
    });
    assert!(alone.iter().zip(&a).all(|(x, y)| x.to_bits() == y.to_bits()), "the training changed beside another");
    assert_ne!(a, b, "another seed, other weights");
}

/// Several vehicles' contexts in one batched pass give each the action it gets alone (to
/// rounding), over a whole episode with contexts of different lengths.
#[test]
fn batched_contexts_act_as_each_alone() {
    use mmots_learn::dt::DtState;
    let d = data(4, 30, 3, smooth);
    let dt = mmots_learn::seeded(9, || DecisionTransformer::new(4, 2, small_dt(), d.normaliser()));
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    // Three vehicles; the second starts 5 steps late, so the contexts differ in length.
    let mut alone: Vec<DtState> = (0..3).map(|v| DtState::new(&dt, 10.0 + v as f64)).collect();
    let mut batched = alone.clone();
    let mut worst = 0f32;
    for step in 0..20 {
        let obs: Vec<Vec<f32>> = (0..3).map(|_| (0..4).map(|_| rng.random_range(-1.0..1.0f32)).collect()).collect();
        let on: Vec<usize> = (0..3).filter(|&v| v != 1 || step >= 5).collect();
        let rows: Vec<_> = on.iter().map(|&v| batched[v].push(&dt, &obs[v], 1.0)).collect();
        let out = dt.act_rows(&rows);
        for (&v, a) in on.iter().zip(&out) {
            let row = alone[v].push(&dt, &obs[v], 1.0);
            let single = dt.act_rows(std::slice::from_ref(&row)).swap_remove(0);
            alone[v].record(&single);
            batched[v].record(a);
            for (x, y) in a.iter().zip(&single) {
                worst = worst.max((x - y).abs());
            }
        }
    }
    assert!(worst < 1e-5, "batched and single actions differ by {worst}");
}
