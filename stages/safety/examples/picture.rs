//! The picture of the README: one vehicle driven at full speed straight at an obstacle, once
//! unfiltered (it hits it) and once through the safety filter (it slides round it).
//! `cargo run -p mmots-safety --example picture -- docs/filter.png`

use mmots_plot::{draw_tracks, Track};
use mmots_safety::{FilterConfig, SafetyFilter};
use mmots_sim::{Action, Env, Role, ScenarioConfig};

fn track(filtered: bool) -> Track {
    let c = ScenarioConfig::preset("simple", 2, 1).unwrap();
    let mut e = Env::new(c).unwrap();
    e.reset(1).unwrap();
    e.place(1, 40.0, 380.0, 0.0);
    e.place(0, 250.0, 70.0, 0.36);
    let mut f = SafetyFilter::new(FilterConfig::default());
    let mut points = vec![(250.0, 70.0)];
    let mut end = None;
    for _ in 0..200 {
        if !e.running() {
            break;
        }
        let reference = Action::new(3.0, 0.0);
        let u = if filtered { f.filter(&e, 0, reference).0 } else { reference };
        e.step_in_place(&[u, Action::new(0.0, 0.0)]).unwrap();
        let p = e.state(0).position();
        points.push((p.x, p.y));
        end = end.or(e.infos()[0].end.map(|x| x.as_str().to_string()));
    }
    let label = if filtered { format!("filtered ({} solves)", f.stats().solved) } else { "unfiltered".to_string() };
    Track { label, role: Role::Pursuer, points, end }
}

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "docs/filter.png".into());
    let c = ScenarioConfig::preset("simple", 2, 1).unwrap();
    let tracks = [track(false), track(true)];
    draw_tracks(std::path::Path::new(&out), &c, &tracks, "command (3 m/s, 0 rad/s) at an obstacle, Fossen dynamics")
        .unwrap();
    println!("wrote {out}");
}
