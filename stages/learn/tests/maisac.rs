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
        ..MaisacConfig::default()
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

/// Games side by side act with a copy of the actors taken on the training's thread and used on
/// another: it acts as the learners themselves, bit for bit, there too; and a training of
/// games side by side gives the same bytes run after run (its two threads never wait on each
/// other's timing) and learns: its weights move from their start.
#[test]
fn the_games_thread_acts_as_the_learners_and_the_same_seed_gives_the_same_bytes() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let run = || {
        let mut e = env();
        let c = MaisacConfig { episodes: 6, games: 3, utd: 0.5, ..cfg() };
        let (agents, hist) = train(&mut e, &c, 5, |_, _| Ok(())).unwrap();
        ((0..agents.len()).map(|i| agents.weights(i)).collect::<Vec<_>>(), hist, agents)
    };
    let (a, ha, agents) = run();
    let (b, hb, _) = run();
    assert_eq!(ha, hb);
    assert!(a.iter().zip(&b).all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())));
    // The same seed with no update (a warm-up longer than the training): the start.
    let mut e = env();
    let (fresh, _) = train(&mut e, &MaisacConfig { episodes: 1, warmup: 1 << 20, ..cfg() }, 5, |_, _| Ok(())).unwrap();
    assert_ne!(fresh.weights(0), a[0], "the updates moved the weights");
    e.reset(2).unwrap();
    let obs: Vec<Vec<&[f32]>> = (0..agents.len()).map(|i| vec![e.obs(i), e.obs(i)]).collect();
    let here = agents.act_games(&obs, true);
    let mut copy = fresh.actors();
    agents.refresh(&mut copy);
    let o = &obs;
    let there = std::thread::scope(|s| s.spawn(move || copy.act_games(o, true)).join().unwrap());
    let bits = |v: &Vec<Vec<[f32; 2]>>| v.iter().flatten().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&here), bits(&there));
    assert_ne!(bits(&here), bits(&fresh.act_games(&obs, true)));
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

/// The training reward's shaping reaches the buffers only: with random actions throughout
/// (a warm-up longer than training), a run with shaping plays the same games and records the
/// same eq-22 rewards and terms as one without, and says what it added.
#[test]
fn shaping_leaves_the_recorded_eq22_reward_untouched() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let run = |shaping: mmots_learn::maisac::Shaping, games: usize| {
        let mut e = env();
        let c = MaisacConfig { warmup: 1_000_000, games, shaping, learn_evaders: false, ..cfg() };
        train(&mut e, &c, 3, |_, _| Ok(())).unwrap().1
    };
    let shaping = mmots_learn::maisac::Shaping {
        pursuit: 5000.0,
        pursuit_range: 200.0,
        safety: 400.0,
        safety_range: 30.0,
        current: 300.0,
        contact: 10_000.0,
        penalty_ramp: 2,
        penalty_late: 3.0,
        penalty_late_from: 2,
    };
    for games in [1, 2] {
        let plain = run(Default::default(), games);
        let shaped = run(shaping, games);
        assert_eq!(plain.len(), shaped.len());
        for (p, s) in plain.iter().zip(&shaped) {
            assert_eq!((p.episode, p.steps, &p.captures, &p.ends), (s.episode, s.steps, &s.captures, &s.ends));
            assert_eq!(p.rewards, s.rewards);
            assert_eq!(p.terms, s.terms);
            for (r, t) in s.rewards.iter().zip(&s.terms) {
                assert!((t.iter().sum::<f64>() - r).abs() < 1e-6 * (1.0 + r.abs()));
            }
            assert!(p.shaping.iter().all(|x| *x == 0.0));
        }
        assert!(shaped.iter().any(|s| s.shaping[..2].iter().any(|x| *x != 0.0)), "shaping added nothing");
    }
}

/// Potential-based shaping pays gamma Phi(s') - Phi(s), with Phi(s') = 0 when the vehicle's
/// episode ended for real, and the contact penalty on a contact end only.
#[test]
fn shaping_is_the_difference_of_potentials() {
    let mut e = env();
    e.reset_in_place(5).unwrap();
    let s = mmots_learn::maisac::Shaping {
        pursuit: 900.0,
        pursuit_range: 200.0,
        safety: 400.0,
        safety_range: 30.0,
        current: 300.0,
        contact: 7000.0,
        penalty_ramp: 0,
        ..Default::default()
    };
    let mut phi: Vec<f64> = (0..2).map(|i| s.potential(&e, i)).collect();
    let mut pol: Vec<Box<dyn Policy + Send>> =
        (0..e.n_agents()).map(|i| mmots_sim::BuiltinPolicy::Random.build(e.role(i), i as u64)).collect();
    let mut contacts = 0;
    while e.running() {
        let active: Vec<bool> = (0..e.n_agents()).map(|i| e.active(i)).collect();
        let acts: Vec<_> = (0..e.n_agents()).map(|i| pol[i].act(&e, i)).collect();
        e.step_in_place(&acts).unwrap();
        for i in 0..2 {
            if !active[i] {
                continue;
            }
            let (r, next) = s.reward(&e, i, phi[i], 0.99, 1.0);
            let ended = e.terminated()[i];
            let want_next = if ended { 0.0 } else { s.potential(&e, i) };
            let contact = matches!(e.infos()[i].end.map(|x| x.as_str()), Some("collision" | "boundary" | "vortex"));
            contacts += contact as u32;
            let want = e.rewards()[i] + 0.99 * want_next - phi[i] - if contact { 7000.0 } else { 0.0 };
            assert!((r - want).abs() < 1e-9, "{r} vs {want}");
            assert_eq!(next, want_next);
            phi[i] = next;
        }
    }
    let _ = contacts;
}

/// Games side by side: with `stage2_games`, the last games of each round are the stage-2 game
/// of the same scenario (one evader, which ends the game at a capture), and every record says
/// which it was; evaders that learn cannot play them.
#[test]
fn stage2_games_play_beside_the_training_game() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let mut e = env();
    let c = MaisacConfig { games: 2, stage2_games: 1, learn_evaders: false, episodes: 4, ..cfg() };
    let (_, hist) = train(&mut e, &c, 1, |_, _| Ok(())).unwrap();
    let stages: Vec<u8> = hist.iter().map(|h| h.stage).collect();
    assert_eq!(stages, [1, 2, 1, 2]);
    for h in &hist {
        assert_eq!(h.rewards.len(), 4);
        if h.stage == 2 {
            assert_eq!((h.rewards[3], h.ends[3]), (0.0, "absent"));
        }
    }
    let mut e = env();
    let bad = MaisacConfig { games: 2, stage2_games: 1, learn_evaders: true, ..cfg() };
    match train(&mut e, &bad, 1, |_, _| Ok(())) {
        Err(msg) => assert!(msg.contains("stage2_games"), "{msg}"),
        Ok(_) => panic!("learning evaders in stage-2 games was accepted"),
    }
}

/// With `stage2_pursuers` the stage-2 games hold more pursuers than there are learners (pursuer
/// k plays learner k mod 2, the evaluations' map): the training runs to the same bytes for
/// the same seed, its records keep the training game's columns, and the stage-2 game's
/// pursuers are not the 2-pursuer game's. Fewer pursuers than learners is refused.
#[test]
fn stage2_games_may_hold_more_pursuers_than_learners() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let base = MaisacConfig { games: 2, stage2_games: 1, learn_evaders: false, episodes: 4, ..cfg() };
    let run = |c: &MaisacConfig| {
        let mut e = env();
        let (agents, hist) = train(&mut e, c, 3, |_, _| Ok(())).unwrap();
        ((0..agents.len()).map(|i| agents.weights(i)).collect::<Vec<_>>(), hist)
    };
    let four = MaisacConfig { stage2_pursuers: 4, ..base };
    let (w, hist) = run(&four);
    let (w2, hist2) = run(&four);
    assert_eq!(w.len(), 2);
    for (x, y) in w.iter().zip(&w2) {
        assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
    assert_eq!(hist, hist2);
    let (w_two, hist_two) = run(&base);
    assert_ne!(w, w_two);
    for (h, h2) in hist.iter().zip(&hist_two) {
        assert_eq!((h.rewards.len(), h.stage), (4, h2.stage));
        if h.stage == 2 {
            assert_eq!((h.rewards[3], h.ends[3]), (0.0, "absent"));
            assert_ne!(h.rewards[..2], h2.rewards[..2]);
        }
    }
    let mut e = env();
    match train(&mut e, &MaisacConfig { stage2_pursuers: 1, ..base }, 1, |_, _| Ok(())) {
        Err(msg) => assert!(msg.contains("stage2_pursuers"), "{msg}"),
        Ok(_) => panic!("fewer stage-2 pursuers than learners was accepted"),
    }
}

/// With `stage2_separation` the stage-2 games start with the evader farther from the pursuers:
/// the same bytes for the same seed, other stage-2 games than without it, and the first
/// round's stage-1 game (played before any update) unchanged.
#[test]
fn stage2_games_may_start_farther_apart() {
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let base = MaisacConfig { games: 2, stage2_games: 1, learn_evaders: false, episodes: 4, warmup: 1000, ..cfg() };
    let run = |c: &MaisacConfig| {
        let mut e = env();
        train(&mut e, c, 3, |_, _| Ok(())).unwrap().1
    };
    let far = MaisacConfig { stage2_separation: Some(250.0), ..base };
    let (a, b, plain) = (run(&far), run(&far), run(&base));
    assert_eq!(a, b);
    assert_eq!((a[0].stage, a[1].stage), (1, 2));
    assert_eq!(a[0], plain[0], "the stage-1 game is the training scenario's");
    assert_ne!(a[1], plain[1], "the stage-2 game starts elsewhere");
}

/// Bad shaping settings are refused with the field's name; the default is the paper's reward.
#[test]
fn shaping_settings_are_checked() {
    use mmots_learn::maisac::Shaping;
    assert!(Shaping::default().is_none() && Shaping::default().check().is_ok());
    let bad = Shaping { pursuit_range: 0.0, ..Shaping::default() };
    assert_eq!(bad.check().unwrap_err().0, "pursuit_range");
    let bad = Shaping { contact: f64::NAN, ..Shaping::default() };
    assert_eq!(bad.check().unwrap_err().0, "contact");
    let e = serde_json::from_str::<Shaping>(r#"{"pursuit": 1, "pursiut_range": 2}"#).unwrap_err().to_string();
    assert!(e.contains("unknown field `pursiut_range`"), "{e}");
}

#[test]
fn a_training_resumed_from_any_checkpoint_ends_as_the_uninterrupted_one() {
    use mmots_learn::maisac::train_resumable;
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    // One game and several side by side (the second core's path), warm-up crossed mid-way.
    for games in [1, 3] {
        let c = MaisacConfig { episodes: 6, games, ..cfg() };
        let dir = tempfile::tempdir().unwrap();
        let mut e = env();
        let mut snaps = Vec::new();
        let (whole, hist) = train_resumable(
            &mut e,
            &c,
            9,
            None,
            None,
            |s| {
                let d = dir.path().join(format!("after-{}", s.episodes_done()));
                std::fs::create_dir(&d).unwrap();
                s.write(&d)?;
                snaps.push(d);
                Ok(())
            },
            |_, _| Ok(()),
        )
        .unwrap();
        assert!(snaps.len() >= 2, "{games} games: {} snapshots", snaps.len());
        let weights: Vec<Vec<f32>> = (0..whole.len()).map(|i| whole.weights(i)).collect();
        for d in &snaps[..snaps.len() - 1] {
            let mut e = env();
            let mut later = 0;
            let (resumed, h2) = train_resumable(
                &mut e,
                &c,
                9,
                Some(d),
                None,
                |_| Ok(()),
                |_, _| {
                    later += 1;
                    Ok(())
                },
            )
            .unwrap();
            assert!(later > 0 && later < 6, "it went on from the checkpoint, not from the start ({later} episodes)");
            assert_eq!(h2, hist, "{games} games, from {}: the same episode records", d.display());
            for (i, w) in weights.iter().enumerate() {
                assert!(resumed.weights(i) == *w, "{games} games, from {}: vehicle {i}'s weights differ", d.display());
            }
        }
        // A truncated state is refused with its path, not half-loaded.
        let state = snaps[0].join("state.bin");
        let b = std::fs::read(&state).unwrap();
        std::fs::write(&state, &b[..b.len() / 2]).unwrap();
        let mut e = env();
        let err = train_resumable(&mut e, &c, 9, Some(&snaps[0]), None, |_| Ok(()), |_, _| Ok(())).err().unwrap();
        assert!(err.contains("state.bin") && err.contains("truncated"), "{err}");
    }
}

/// A training shield that stops every vehicle: the command it lets through is the slowest
/// speed with no turn.
struct Stop;

impl mmots_learn::maisac::Shield for Stop {
    fn safe(&mut self, env: &Env, i: usize, _u: mmots_sim::Action) -> mmots_sim::Action {
        mmots_sim::Action::new(env.limits(env.role(i)).v_min, 0.0)
    }
}

/// The shield's penalty reaches the buffers only, like shaping: with random actions throughout,
/// a shielded run that does not play the filtered command plays the same games and records the
/// same eq-22 rewards as an unshielded one, and its training reward is lower by the penalty on
/// every correction; one that plays it plays other games. A shield without its settings, or
/// settings without a shield, is refused.
#[test]
fn the_shield_penalises_corrections_and_plays_them_only_when_told() {
    use mmots_learn::maisac::{train_resumable, ShieldConfig};
    let _g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    let run = |shield: Option<ShieldConfig>| {
        let mut e = env();
        let c = MaisacConfig { warmup: 1_000_000, games: 2, shield, learn_evaders: false, ..cfg() };
        let mut stop = Stop;
        let sh = shield.map(|_| &mut stop as &mut dyn mmots_learn::maisac::Shield);
        train_resumable(&mut e, &c, 3, None, sh, |_| Ok(()), |_, _| Ok(())).unwrap().1
    };
    let plain = run(None);
    let kept = run(Some(ShieldConfig { penalty: 100.0, execute: false }));
    for (p, s) in plain.iter().zip(&kept) {
        assert_eq!((p.steps, &p.rewards, &p.terms, &p.ends), (s.steps, &s.rewards, &s.terms, &s.ends));
        for i in 0..2 {
            assert!(s.shaping[i] < p.shaping[i] - 1.0, "pursuer {i}: {} against {}", s.shaping[i], p.shaping[i]);
        }
    }
    let played = run(Some(ShieldConfig { penalty: 0.0, execute: true }));
    assert!(plain.iter().zip(&played).any(|(p, s)| p.terms != s.terms), "the filtered commands were not played");
    assert!(played.iter().all(|s| s.shaping[..2].iter().all(|x| *x == 0.0)), "no penalty at weight 0");
    let mut e = env();
    let c = MaisacConfig { shield: Some(ShieldConfig { penalty: 1.0, execute: false }), ..cfg() };
    let err = train_resumable(&mut e, &c, 3, None, None, |_| Ok(()), |_, _| Ok(())).err().unwrap();
    assert!(err.contains("shield"), "{err}");
}
