//! MAISAC over the stage-1 game: one SAC per vehicle, deterministic weights for a seed, and
//! checkpoints that load back into a policy acting exactly as the trained actor.

use mmots_learn::maisac::{train, MaisacConfig, SacPolicy};
use mmots_learn::sac::{Actor, SacConfig};
use mmots_sim::policy::Policy;
use mmots_sim::{DynamicsMode, Env, ScenarioConfig};

static TORCH: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn env() -> Env {
    let mut c = ScenarioConfig::preset("simple", 1, 2).unwrap();
    c.max_steps = 60;
    c.dynamics.mode = DynamicsMode::Kinematic;
    Env::new(c).unwrap()
}

fn cfg() -> MaisacConfig {
    MaisacConfig {
        sac: SacConfig { hidden: 32, ..SacConfig::default() },
        episodes: 3,
        warmup: 40,
        batch: 32,
        replay: 1000,
        reward_scale: 0.01,
        learn_evaders: true,
    }
}

#[test]
fn every_vehicle_learns_on_its_own_and_the_same_seed_gives_the_same_weights() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let run = |seed| {
        let mut e = env();
        let mut seen = 0;
        let (agents, hist) = train(&mut e, &cfg(), seed, |_, a| {
            seen += 1;
            assert_eq!(a.len(), 4);
            Ok(())
        })
        .unwrap();
        assert_eq!((seen, hist.len()), (3, 3));
        assert!(hist.iter().all(|h| h.rewards.len() == 4 && h.steps > 0));
        (0..agents.len()).map(|i| agents.weights(i)).collect::<Vec<_>>()
    };
    let (a, b, c) = (run(7), run(7), run(8));
    assert_eq!(a.len(), 4);
    for (x, y) in a.iter().zip(&b) {
        assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
    assert_ne!(a, c);
    // Independent networks: two pursuers with the same architecture end up different.
    assert_ne!(a[0], a[1]);
}

#[test]
fn a_saved_actor_acts_as_the_trained_one() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let mut e = env();
    let (agents, _) = train(&mut e, &cfg(), 3, |_, _| Ok(())).unwrap();
    let path = dir.path().join("pursuer_0.safetensors");
    agents.save_actor(0, &path).unwrap();
    let d = e.obs_size(mmots_sim::Role::Pursuer) as i64;
    let mut pol = SacPolicy::new(Actor::load(&path, d, 2, 32).unwrap());
    e.reset(11).unwrap();
    for _ in 0..20 {
        // The actor taken out of the ensemble acts bit for bit as the file; the ensemble
        // itself (batched products) to rounding.
        let lim = e.limits(mmots_sim::Role::Pursuer);
        let want = mmots_learn::maisac::to_command(&agents.actor(0).unwrap().act(e.obs(0)), lim);
        let got = pol.act(&e, 0);
        assert_eq!((want.v.to_bits(), want.w.to_bits()), (got.v.to_bits(), got.w.to_bits()));
        let inside = mmots_learn::maisac::to_command(&agents.act(0, e.obs(0), true), lim);
        assert!((inside.v - got.v).abs() < 1e-5 && (inside.w - got.w).abs() < 1e-5);
        let acts: Vec<_> =
            (0..e.n_agents()).map(|i| if i == 0 { got } else { mmots_sim::Action::new(1.0, 0.1) }).collect();
        e.step_in_place(&acts).unwrap();
        if !e.running() {
            break;
        }
    }
}

#[test]
fn ippo_trains_one_ppo_per_vehicle_deterministically() {
    use mmots_learn::ppo::{train as ippo, PpoConfig};
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let cfg = PpoConfig { hidden: 32, horizon: 50, epochs: 2, minibatch: 16, ..PpoConfig::default() };
    let run = |seed| {
        let mut e = env();
        let (agents, hist) = ippo(&mut e, &cfg, 3, seed, |_, a| {
            assert_eq!(a.len(), 4);
            Ok(())
        })
        .unwrap();
        assert_eq!(hist.len(), 3);
        agents.iter().map(|a| a.weights()).collect::<Vec<_>>()
    };
    let fresh = {
        let e = env();
        mmots_learn::seeded(7, || mmots_learn::ppo::Ppo::new(e.obs_size(e.role(0)) as i64, 2, cfg).unwrap().weights())
    };
    let (a, b, c) = (run(7), run(7), run(8));
    assert!(a == b, "same seed, same weights");
    assert!(a != c);
    assert!(a[0] != fresh, "the first pursuer's networks were updated");
}
