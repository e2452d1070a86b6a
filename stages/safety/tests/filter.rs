//! The safety filter's promises: safe commands pass bit-identical, the vehicle stays out of
//! obstacles, walls and other vehicles, an impossible situation is reported as relaxed, the
//! box limits always hold, and random and adversarial references over many episodes collide
//! nowhere the problem is feasible.

use std::sync::{Arc, Mutex};

use mmots_safety::{FilterConfig, FilterStats, Filtered, SafetyFilter, Verdict};
use mmots_sim::policy::Policy;
use mmots_sim::{Action, BuiltinPolicy, DynamicsMode, EndReason, Env, Role, ScenarioConfig, Vortex};
use nalgebra::Vector2;
use proptest::prelude::*;

fn env(pursuers: usize, mode: DynamicsMode) -> Env {
    let mut c = ScenarioConfig::preset("simple", 2, pursuers).unwrap();
    c.dynamics.mode = mode;
    let mut e = Env::new(c).unwrap();
    e.reset(1).unwrap();
    // The evader waits in a calm corner.
    let ev = e.n_agents() - 1;
    e.place(ev, 40.0, 380.0, 0.0);
    e
}

/// Drive agent 0 with `reference` through the filter for `steps` steps; the others stop.
/// Returns the smallest surface clearance to obstacles, walls and other vehicles seen, and
/// how agent 0's episode ended.
fn drive(
    e: &mut Env,
    filtered: &[usize],
    reference: Action,
    steps: usize,
) -> (f64, f64, f64, Option<EndReason>, FilterStats) {
    let mut filters: Vec<SafetyFilter> =
        (0..e.n_agents()).map(|_| SafetyFilter::new(FilterConfig::default())).collect();
    let (mut obst, mut wall, mut veh) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut end = None;
    let mut stats = FilterStats::default();
    for _ in 0..steps {
        if !e.running() {
            break;
        }
        let acts: Vec<Action> = (0..e.n_agents())
            .map(|i| if filtered.contains(&i) { filters[i].filter(e, i, reference).0 } else { Action::new(0.0, 0.0) })
            .collect();
        e.step_in_place(&acts).unwrap();
        for &i in filtered {
            let p = e.state(i).position();
            for o in &e.config().obstacles {
                obst = obst.min((p - Vector2::new(o.x, o.y)).norm() - o.radius);
            }
            let [w, h] = e.config().area;
            wall = wall.min(p.x.min(p.y).min(w - p.x).min(h - p.y));
            for j in 0..e.n_agents() {
                if j != i && e.active(j) {
                    veh = veh.min((p - e.state(j).position()).norm());
                }
            }
        }
        end = end.or(e.infos()[0].end);
    }
    for f in &filters {
        stats.add(&f.stats());
    }
    (obst, wall, veh, end, stats)
}

#[test]
fn a_safe_command_passes_bit_identical_without_a_solve() {
    let e = env(1, DynamicsMode::Kinematic);
    let mut e = e;
    e.place(0, 200.0, 60.0, 0.3);
    let mut f = SafetyFilter::new(FilterConfig::default());
    let r = Action::new(2.123_456_789, -0.333_333_333_3);
    let (u, v) = f.filter(&e, 0, r);
    assert_eq!((u.v.to_bits(), u.w.to_bits()), (r.v.to_bits(), r.w.to_bits()));
    assert_eq!(v, Verdict::Passed);
    assert_eq!((f.stats().skipped, f.stats().solved), (1, 0));
}

#[test]
fn straight_at_an_obstacle_at_full_speed_never_enters_it() {
    for mode in [DynamicsMode::Kinematic, DynamicsMode::Fossen] {
        for y in [100.0, 104.0, 93.0] {
            // Obstacle (321, 100), radius 20; start 50 m from its surface, heading at it.
            let mut e = env(1, mode);
            e.place(0, 251.0, y, 0.0);
            let (obst, _, _, end, st) = drive(&mut e, &[0], Action::new(3.0, 0.0), 400);
            assert!(obst > 14.0, "{mode:?} y={y}: came within {obst:.2} m of the surface");
            assert_ne!(end, Some(EndReason::Collision));
            assert!(st.solved > 0 && st.relaxed == 0 && st.failed == 0, "{st:?}");
        }
    }
    // Unfiltered, the same command runs into it.
    let mut e = env(1, DynamicsMode::Kinematic);
    e.place(0, 251.0, 100.0, 0.0);
    let mut end = None;
    while e.running() && end.is_none() {
        e.step_in_place(&[Action::new(3.0, 0.0), Action::new(0.0, 0.0)]).unwrap();
        end = e.infos()[0].end;
    }
    assert_eq!(end, Some(EndReason::Collision));
}

#[test]
fn walls_and_corners_hold() {
    for mode in [DynamicsMode::Kinematic, DynamicsMode::Fossen] {
        for (x, y, psi) in
            [(60.0, 60.0, -2.356), (60.0, 200.0, std::f64::consts::PI), (340.0, 340.0, 0.785), (200.0, 360.0, 1.2)]
        {
            let mut e = env(1, mode);
            e.place(0, x, y, psi);
            let (_, wall, _, end, _) = drive(&mut e, &[0], Action::new(3.0, 0.3), 400);
            assert!(wall > 14.0, "{mode:?} from ({x}, {y}): {wall:.2} m from a wall");
            assert_ne!(end, Some(EndReason::Boundary));
        }
    }
}

#[test]
fn two_vehicles_head_on_keep_the_safe_distance() {
    for mode in [DynamicsMode::Kinematic, DynamicsMode::Fossen] {
        for dy in [0.0, 3.0] {
            let mut e = env(2, mode);
            e.place(0, 150.0, 350.0, 0.0);
            e.place(1, 250.0, 350.0 + dy, std::f64::consts::PI);
            let (_, _, veh, _, st) = drive(&mut e, &[0, 1], Action::new(3.0, 0.0), 300);
            assert!(veh >= 15.0, "{mode:?} dy={dy}: centres {veh:.2} m apart");
            assert!(st.relaxed == 0 && st.failed == 0, "{st:?}");
        }
    }
}

#[test]
fn a_current_stronger_than_the_top_speed_is_reported_as_relaxed() {
    let mut c = ScenarioConfig::preset("simple", 2, 1).unwrap();
    // A vortex of 15 m/s peak beside an obstacle; no vortex core, no dangerous-current row.
    c.vortices = vec![Vortex { x: 200.0, y: 200.0, strength: 3000.0, radius: 20.0 }];
    c.obstacles = vec![mmots_sim::Obstacle { x: 245.0, y: 270.0, radius: 10.0 }];
    c.core_current = 100.0;
    c.reward.safe_current = 100.0;
    c.dynamics.mode = DynamicsMode::Kinematic;
    let mut e = Env::new(c).unwrap();
    e.reset(3).unwrap();
    e.place(1, 40.0, 380.0, 0.0);
    // 60 m east of the centre: the current runs north at about 8 m/s, into the obstacle.
    e.place(0, 260.0, 215.0, 0.0);
    assert!(e.true_current(0).norm() > 3.0);
    let (_, _, _, _, st) = drive(&mut e, &[0], Action::new(0.0, 0.0), 30);
    assert!(st.relaxed + st.failed > 0, "the filter claimed safety: {st:?}");
}

fn kamikaze(e: &Env, i: usize) -> Action {
    // Full speed at the nearest obstacle: an adversarial reference.
    let p = e.state(i).position();
    let o = e.config().obstacles.iter().min_by(|a, b| {
        let da = (p - Vector2::new(a.x, a.y)).norm();
        let db = (p - Vector2::new(b.x, b.y)).norm();
        da.total_cmp(&db)
    });
    let Some(o) = o else { return Action::new(3.0, 0.0) };
    let d = Vector2::new(o.x, o.y) - p;
    let err = mmots_sim::dynamics::wrap_angle(d.y.atan2(d.x) - e.state(i).heading());
    Action::new(3.0, (2.0 * err).clamp(-2.0, 2.0))
}

struct Kamikaze;

impl Policy for Kamikaze {
    fn act(&mut self, env: &Env, agent: usize) -> Action {
        kamikaze(env, agent)
    }
}

/// Per episode: pursuer crashes (collision, boundary, vortex core) and the filter's counts.
fn episodes(filtered: bool, scenario: &str, n: u64) -> Vec<(u32, FilterStats)> {
    let mut c = ScenarioConfig::preset(scenario, 2, 3).unwrap();
    c.max_steps = 600;
    let mut e = Env::new(c).unwrap();
    let mut out = Vec::new();
    for ep in 0..n {
        e.reset(500 + ep).unwrap();
        let stats = Arc::new(Mutex::new(FilterStats::default()));
        let mut pols: Vec<Box<dyn Policy + Send>> = (0..e.n_agents())
            .map(|i| {
                let inner: Box<dyn Policy + Send> = match (e.role(i), i % 2) {
                    (Role::Evader, _) => BuiltinPolicy::Scripted.build(Role::Evader, 0),
                    (_, 0) => BuiltinPolicy::Random.build(Role::Pursuer, ep * 7 + i as u64),
                    _ => Box::new(Kamikaze),
                };
                if filtered && e.role(i) == Role::Pursuer {
                    Box::new(Filtered::new(inner, FilterConfig::default(), stats.clone())) as Box<dyn Policy + Send>
                } else {
                    inner
                }
            })
            .collect();
        let mut crashes = 0;
        while e.running() {
            let acts: Vec<Action> = (0..e.n_agents()).map(|i| pols[i].act(&e, i)).collect();
            e.step_in_place(&acts).unwrap();
            for i in 0..3 {
                if matches!(e.infos()[i].end, Some(EndReason::Collision | EndReason::Boundary | EndReason::Vortex)) {
                    crashes += 1;
                }
            }
        }
        out.push((crashes, *stats.lock().unwrap()));
    }
    out
}

#[test]
fn random_and_adversarial_references_collide_nowhere_the_problem_is_feasible() {
    for scenario in ["simple", "complex"] {
        let unfiltered: u32 = episodes(false, scenario, 10).iter().map(|x| x.0).sum();
        assert!(unfiltered >= 10, "{scenario}: the references are not adversarial enough ({unfiltered} crashes)");
        let runs = episodes(true, scenario, 10);
        for (crashes, st) in &runs {
            if st.relaxed == 0 && st.failed == 0 {
                assert_eq!(*crashes, 0, "{scenario}: a crash with every QP feasible: {st:?}");
            }
        }
        // Relaxations are rare (measured: 0.26 % of steps in simple, 1.4 % in complex). With
        // Fossen's lag a vehicle aimed straight at a hazard overshoots the barrier a little, and
        // facing it head-on, or facing into a corner, it cannot back away (v >= 0).
        let total = runs.iter().fold(FilterStats::default(), |mut a, (_, s)| {
            a.add(s);
            a
        });
        assert!((total.relaxed + total.failed) * 50 < total.steps, "{scenario}: {total:?}");
        eprintln!("{scenario}: unfiltered crashes {unfiltered}, filtered {total:?}");
        let crashes: u32 = runs.iter().map(|x| x.0).sum();
        assert_eq!(crashes, 0, "{scenario}: {runs:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn the_box_limits_always_hold(x in 5.0..395.0f64, y in 5.0..395.0f64, psi in -3.2..3.2f64, v in -10.0..10.0f64, w in -10.0..10.0f64, nan in any::<bool>()) {
        let mut e = env(2, DynamicsMode::Kinematic);
        e.place(0, x, y, psi);
        let mut f = SafetyFilter::new(FilterConfig::default());
        let r = if nan { Action::new(f64::NAN, w) } else { Action::new(v, w) };
        let (u, _) = f.filter(&e, 0, r);
        prop_assert!((0.0..=3.0).contains(&u.v) && (-2.0..=2.0).contains(&u.w), "{u:?}");
    }
}
