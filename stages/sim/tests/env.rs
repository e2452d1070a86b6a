//! The environment API: observations, termination versus truncation, captures, determinism
//! and the batched form.

use mmots_sim::policy::Policy;
use mmots_sim::{Action, BatchEnv, BuiltinPolicy, DynamicsMode, EndReason, Env, Error, Role, ScenarioConfig};

fn scenario(stage: u8, pursuers: usize, mode: DynamicsMode) -> ScenarioConfig {
    let mut c = ScenarioConfig::preset("simple", stage, pursuers).unwrap();
    c.dynamics.mode = mode;
    c
}

fn all(env: &Env, a: Action) -> Vec<Action> {
    vec![a; env.n_agents()]
}

/// Park everyone far apart in calm water so that only the vehicle under test moves.
fn park(env: &mut Env) {
    let spots = [
        (30.0, 370.0),
        (100.0, 370.0),
        (30.0, 300.0),
        (370.0, 370.0),
        (370.0, 30.0),
        (30.0, 30.0),
        (250.0, 30.0),
        (60.0, 120.0),
    ];
    for (i, (x, y)) in spots.iter().take(env.n_agents()).enumerate() {
        env.place(i, *x, *y, 0.0);
    }
}

#[test]
fn reset_gives_fixed_sizes_per_role() {
    let mut env = Env::new(scenario(2, 3, DynamicsMode::Fossen)).unwrap();
    let obs = env.reset(1).unwrap();
    assert_eq!(obs.len(), 4);
    assert_eq!(env.agent_names(), ["pursuer_0", "pursuer_1", "pursuer_2", "evader_0"]);
    for (i, o) in obs.iter().enumerate() {
        assert_eq!(o.len(), env.obs_size(env.role(i)));
        assert!(o.iter().all(|x| x.is_finite()));
        // Beams are fractions of r_c.
        assert!(o[..16].iter().all(|l| (0.0..=1.0).contains(l)));
    }
    assert_eq!(env.obs_size(Role::Pursuer) + 2, env.obs_size(Role::Evader));
}

#[test]
fn same_seed_same_episode_other_seed_other_episode() {
    let run = |seed: u64| {
        let mut env = Env::new(scenario(2, 2, DynamicsMode::Fossen)).unwrap();
        env.reset(seed).unwrap();
        let mut pols: Vec<_> =
            (0..env.n_agents()).map(|i| BuiltinPolicy::Random.build(env.role(i), 9 + i as u64)).collect();
        let mut trace = Vec::new();
        while env.running() && env.t() < 300 {
            let acts: Vec<Action> = (0..env.n_agents()).map(|i| pols[i].act(&env, i)).collect();
            env.step_in_place(&acts).unwrap();
            trace.extend(env.obs_flat().iter().map(|x| x.to_bits()));
            trace.extend(env.rewards().iter().map(|x| x.to_bits() as u32));
        }
        trace
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
}

#[test]
fn wall_terminates_and_step_limit_truncates() {
    let mut env = Env::new(scenario(2, 1, DynamicsMode::Kinematic)).unwrap();
    env.reset(3).unwrap();
    park(&mut env);
    env.place(0, 10.0, 200.0, std::f64::consts::PI);
    let stop = Action::new(0.0, 0.0);
    let mut acts = all(&env, stop);
    acts[0] = Action::new(3.0, 0.0);
    let mut steps = 0;
    while env.running() {
        env.step_in_place(&acts).unwrap();
        steps += 1;
        if env.infos()[0].end.is_some() {
            break;
        }
    }
    assert_eq!(env.infos()[0].end, Some(EndReason::Boundary));
    assert!(env.terminated()[0] && !env.truncated()[0]);
    // The wall is within 15 m all the way: eq 18 fires.
    assert_eq!(env.infos()[0].terms.collision, -400.0);
    assert_eq!(steps, 12, "9 m at 0.75 m a step");
    // The evader has no opponent left: truncated, not terminated.
    assert_eq!(env.infos()[1].end, Some(EndReason::NoOpponent));
    assert!(env.truncated()[1] && !env.terminated()[1]);
    assert!(!env.running());
    assert_eq!(env.obs(0)[16 + 6], 1.0, "done flag in the last observation");
    assert!(matches!(env.step_in_place(&acts), Err(Error::NotRunning(_))));

    let mut c = scenario(2, 1, DynamicsMode::Kinematic);
    c.max_steps = 7;
    let mut env = Env::new(c).unwrap();
    env.reset(3).unwrap();
    park(&mut env);
    let mut n = 0;
    while env.running() {
        env.step_in_place(&all(&env, stop)).unwrap();
        n += 1;
    }
    assert_eq!(n, 7);
    assert!(env.truncated().iter().all(|&t| t) && env.terminated().iter().all(|&t| !t));
    assert!(env.infos().iter().all(|i| i.end == Some(EndReason::StepLimit)));
}

#[test]
fn obstacle_and_vortex_core_terminate() {
    let mut env = Env::new(scenario(2, 2, DynamicsMode::Fossen)).unwrap();
    env.reset(4).unwrap();
    park(&mut env);
    // Obstacle at (287, 300) with radius 20: start 10 m from its surface, heading at it.
    env.place(0, 257.0, 300.0, 0.0);
    // Vortex at (155, 146): start just outside its dangerous ring, heading at the centre.
    env.place(1, 155.0, 146.0 - 60.0, std::f64::consts::FRAC_PI_2);
    assert!(env.true_current(1).norm() < 1.8);
    let mut acts = all(&env, Action::new(0.0, 0.0));
    acts[0] = Action::new(3.0, 0.0);
    acts[1] = Action::new(3.0, 0.0);
    let mut ends = [None, None];
    let mut entered = false;
    while env.running() && (ends[0].is_none() || ends[1].is_none()) {
        env.step_in_place(&acts).unwrap();
        for (k, end) in ends.iter_mut().enumerate() {
            if end.is_none() {
                *end = env.infos()[k].end;
            }
        }
        entered |= env.infos()[1].entered_vortex;
        if ends[1].is_none() && env.active(1) {
            let t = env.infos()[1].terms;
            // Inside the ring the measured current is above 1.8 m/s: eq 21 fires.
            let measured = env.measured_current(1).norm();
            assert_eq!(t.vortex != 0.0, measured >= 1.8);
        }
    }
    assert_eq!(ends[0], Some(EndReason::Collision));
    assert_eq!(ends[1], Some(EndReason::Vortex));
    assert!(entered);
}

#[test]
fn stage_two_capture_ends_the_game() {
    let mut env = Env::new(scenario(2, 2, DynamicsMode::Kinematic)).unwrap();
    env.reset(8).unwrap();
    park(&mut env);
    // Evader at rest 30 m ahead of pursuer 0.
    env.place(2, 230.0, 60.0, 0.0);
    env.place(0, 200.0, 60.0, 0.0);
    let mut acts = all(&env, Action::new(0.0, 0.0));
    acts[0] = Action::new(2.0, 0.0);
    let mut rewards = Vec::new();
    while env.running() {
        env.step_in_place(&acts).unwrap();
        rewards.push(env.rewards()[0]);
    }
    // 30 m -> 25 m takes 10 steps of 0.5 m: nine steps of approach, then the capture.
    assert_eq!(rewards.len(), 10);
    assert!(rewards[..9].iter().all(|&r| (r - 0.025).abs() < 1e-12), "{rewards:?}");
    assert!((rewards[9] - (900.0 + 0.025)).abs() < 1e-9);
    assert_eq!(env.infos()[0].captures, 1);
    assert_eq!(env.infos()[2].captures, 1);
    assert!(env.infos().iter().all(|i| i.end == Some(EndReason::Captured)));
    assert!(env.terminated().iter().all(|&t| t));
}

#[test]
fn stage_one_capture_respawns_the_evader() {
    let mut env = Env::new(scenario(1, 2, DynamicsMode::Kinematic)).unwrap();
    env.reset(2).unwrap();
    park(&mut env);
    env.place(2, 230.0, 60.0, 0.0);
    env.place(0, 210.0, 60.0, 0.0);
    env.step_in_place(&all(&env, Action::new(0.0, 0.0))).unwrap();
    assert_eq!(env.infos()[0].captures, 1);
    assert!(env.infos()[2].respawned);
    assert!(env.running() && env.active(0) && env.active(2));
    let d = (env.state(2).position() - env.state(0).position()).norm();
    assert!(d >= env.config().spawn.min_separation);
    // Progress is measured from the new place: heading for it earns the approach term
    // (measured from the old place, 20 m away, it would be a loss).
    let to = env.state(2).position() - env.state(0).position();
    env.place(0, 210.0, 60.0, to.y.atan2(to.x));
    let mut acts = all(&env, Action::new(0.0, 0.0));
    acts[0] = Action::new(3.0, 0.0);
    env.step_in_place(&acts).unwrap();
    assert!(env.infos()[0].goal_distance > 25.0);
    assert_eq!(env.infos()[0].terms.approach, 0.25);
    assert_eq!(env.infos()[0].captures, 0);
}

#[test]
fn bad_actions_are_refused() {
    let mut env = Env::new(scenario(2, 1, DynamicsMode::Kinematic)).unwrap();
    assert!(matches!(env.step_in_place(&[Action::default(); 2]), Err(Error::NotRunning(_))));
    env.reset(0).unwrap();
    assert!(env.step_in_place(&[Action::default()]).is_err());
    let e = env.step_in_place(&[Action::new(f64::NAN, 0.0), Action::default()]).unwrap_err();
    assert!(e.to_string().contains("agent 0"), "{e}");
    // Out-of-box commands are clamped (eq 15).
    env.step_in_place(&[Action::new(99.0, -99.0), Action::default()]).unwrap();
    assert_eq!(env.last_action(0), Action::new(3.0, -2.0));
}

fn capture_rate(policy: BuiltinPolicy, episodes: u64) -> f64 {
    let mut c = scenario(2, 2, DynamicsMode::Kinematic);
    c.max_steps = 1500;
    let mut env = Env::new(c).unwrap();
    let mut captured = 0;
    for ep in 0..episodes {
        env.reset(1000 + ep).unwrap();
        let mut pols: Vec<Box<dyn Policy + Send>> = (0..env.n_agents())
            .map(|i| match env.role(i) {
                Role::Pursuer => policy.build(Role::Pursuer, ep * 10 + i as u64),
                Role::Evader => BuiltinPolicy::Scripted.build(Role::Evader, 0),
            })
            .collect();
        let mut caught = false;
        while env.running() {
            let acts: Vec<Action> = (0..env.n_agents()).map(|i| pols[i].act(&env, i)).collect();
            env.step_in_place(&acts).unwrap();
            caught |= env.infos()[..2].iter().any(|i| i.captures > 0);
        }
        captured += caught as u32;
    }
    captured as f64 / episodes as f64
}

#[test]
fn scripted_pursuers_capture_far_more_often_than_random_ones() {
    let scripted = capture_rate(BuiltinPolicy::Scripted, 20);
    let random = capture_rate(BuiltinPolicy::Random, 20);
    assert!(scripted >= 0.6, "scripted capture rate {scripted}");
    assert!(scripted >= random + 0.4, "scripted {scripted} vs random {random}");
}

#[test]
fn batch_matches_single_environments() {
    let cfg = scenario(2, 2, DynamicsMode::Fossen);
    let mut batch = BatchEnv::new(cfg.clone(), 3, 100).unwrap();
    let mut singles: Vec<Env> = (0..3)
        .map(|e| {
            let mut env = Env::new(cfg.clone()).unwrap();
            env.reset(100 + e).unwrap();
            env
        })
        .collect();
    let mut pol = BuiltinPolicy::Random.build(Role::Pursuer, 1);
    for _ in 0..200 {
        let mut acts = Vec::new();
        for s in &singles {
            for i in 0..s.n_agents() {
                acts.push(pol.act(s, i));
            }
        }
        batch.step(&acts).unwrap();
        for (e, s) in singles.iter_mut().enumerate() {
            if s.running() {
                s.step_in_place(&acts[e * 3..(e + 1) * 3]).unwrap();
                assert_eq!(batch.env(e).obs_flat(), s.obs_flat());
                assert_eq!(&batch.rewards()[e * 3..(e + 1) * 3], s.rewards());
            }
        }
    }
    let before: Vec<u64> = (0..3).map(|e| batch.episode_of(e)).collect();
    let n = batch.restart_finished().unwrap();
    let after: Vec<u64> = (0..3).map(|e| batch.episode_of(e)).collect();
    assert_eq!(after.iter().filter(|&&k| k >= 3).count(), n);
    assert_eq!(before, [0, 1, 2]);
}

mod invariants {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Random starts are clear of obstacles, walls and dangerous current; observations stay
        /// finite with beams in [0, 1]; a flag is never both terminated and truncated.
        #[test]
        fn episodes_keep_their_invariants(seed in 0u64..10_000, complex in any::<bool>(), stage in 1u8..=2, n in 1usize..=4) {
            let mut c = ScenarioConfig::preset(if complex { "complex" } else { "simple" }, stage, n).unwrap();
            c.max_steps = 200;
            let mut env = Env::new(c.clone()).unwrap();
            env.reset(seed).unwrap();
            for i in 0..env.n_agents() {
                let p = env.state(i).position();
                prop_assert!(p.x >= 20.0 && p.y >= 20.0 && p.x <= 380.0 && p.y <= 380.0);
                for o in &c.obstacles {
                    prop_assert!((p - nalgebra::Vector2::new(o.x, o.y)).norm() - o.radius >= 20.0);
                }
                prop_assert!(env.true_current(i).norm() < c.reward.safe_current);
            }
            let mut pol = BuiltinPolicy::Random.build(Role::Pursuer, seed);
            while env.running() {
                let acts: Vec<Action> = (0..env.n_agents()).map(|i| pol.act(&env, i)).collect();
                env.step_in_place(&acts).unwrap();
                for i in 0..env.n_agents() {
                    let o = env.obs(i);
                    prop_assert!(o.iter().all(|x| x.is_finite()));
                    prop_assert!(o[..16].iter().all(|l| (0.0..=1.0).contains(l)));
                    prop_assert!(!(env.terminated()[i] && env.truncated()[i]));
                    let a = env.last_action(i);
                    let l = env.limits(env.role(i));
                    prop_assert!(a.v >= l.v_min && a.v <= l.v_max && a.w.abs() <= l.w_max);
                }
            }
            prop_assert!(env.t() <= 200);
        }
    }
}

#[test]
fn extended_vortex_observation_points_at_the_nearest_danger_region() {
    use mmots_sim::Observation;
    let mut cfg = scenario(2, 2, DynamicsMode::Kinematic);
    cfg.observation = Observation::ExtendedVortex;
    let mut env = Env::new(cfg.clone()).unwrap();
    env.reset(3).unwrap();
    let v = env.current_field().vortices[0];
    let r = env.danger_radius(0);
    // Pursuer 0 40 m due west of the first vortex's danger edge, heading north: the vortex
    // lies to its right (bearing -pi/2).
    park(&mut env);
    env.place(0, v.x - r - 40.0, v.y, std::f64::consts::FRAC_PI_2);
    let o = env.obs(0);
    let n = o.len();
    assert_eq!(n, env.obs_size(Role::Pursuer));
    let names = mmots_sim::obs_names(Role::Pursuer, cfg.sonar.beams, cfg.observation);
    assert_eq!(names.len(), n);
    assert_eq!(names[n - 3], "vortex_danger_edge_distance/100m");
    assert!((o[n - 3] - 0.4).abs() < 0.02, "edge distance {}", o[n - 3]);
    assert!((o[n - 2] + 1.0).abs() < 0.02, "sin bearing {}", o[n - 2]);
    assert!(o[n - 1].abs() < 0.05, "cos bearing {}", o[n - 1]);
    // Inside the region the distance is negative.
    env.place(0, v.x - r + 10.0, v.y, 0.0);
    let o = env.obs(0);
    assert!(o[n - 3] < 0.0, "inside: {}", o[n - 3]);
    // The extended observation has three entries fewer.
    cfg.observation = Observation::Extended;
    assert_eq!(env.obs_size(Role::Pursuer), Env::new(cfg).unwrap().obs_size(Role::Pursuer) + 3);
}

#[test]
fn pursuers_start_near_each_other_only_when_asked() {
    use mmots_sim::PursuerSpread;
    let far = |env: &Env, i: usize, j: usize| (env.state(i).position() - env.state(j).position()).norm();
    let mut plain = Env::new(scenario(2, 4, DynamicsMode::Fossen)).unwrap();
    let mut cfg = scenario(2, 4, DynamicsMode::Fossen);
    cfg.spawn.pursuer_spread = Some(PursuerSpread { min: 8.0, max: 25.0 });
    let mut near = Env::new(cfg.clone()).unwrap();
    let mut nearest_plain = f64::INFINITY;
    for seed in 0..200 {
        plain.reset(seed).unwrap();
        near.reset(seed).unwrap();
        for i in 0..4 {
            for j in 0..i {
                nearest_plain = nearest_plain.min(far(&plain, i, j));
                assert!(far(&near, i, j) >= 8.0, "seed {seed}: pursuers {j} and {i}");
            }
            if i > 0 {
                assert!(far(&near, i, i - 1) <= 25.0 + 1e-9, "seed {seed}: pursuer {i}");
            }
            assert!(near.clearance(i) > 1.0 && near.config().spawn.min_separation <= far(&near, 4, i));
        }
    }
    // The default keeps every pair twice the safe distance apart.
    assert!(nearest_plain >= 30.0, "{nearest_plain}");
    // The option is out of the scenario's bytes unless set, and checked by key.
    let plain_json = serde_json::to_value(plain.config()).unwrap();
    assert!(plain_json["spawn"].get("pursuer_spread").is_none(), "{plain_json}");
    for (spread, key) in [((2.0, 25.0), "spawn.pursuer_spread.min"), ((8.0, 7.0), "spawn.pursuer_spread.max")] {
        cfg.spawn.pursuer_spread = Some(PursuerSpread { min: spread.0, max: spread.1 });
        match cfg.validate() {
            Err(Error::Config { path, .. }) => assert_eq!(path, key),
            other => panic!("{spread:?}: {other:?}"),
        }
    }
}
