//! `mmots sim` and `mmots scenario`: episodes of the game with the built-in policies,
//! written one row per vehicle per step to Parquet, with a summary and an optional picture.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use mmots_game::game::policy_name;
use mmots_game::policy::PolicySet;
use mmots_game::rollout::write_rollout;
use mmots_plot::Track;
use mmots_sim::{BuiltinPolicy, DynamicsMode, EndReason, Env, Role, ScenarioConfig};

/// The policies `mmots sim` can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PolicyArg {
    /// Pure pursuit / flight with obstacle and vortex avoidance.
    Scripted,
    /// Uniform random commands.
    Random,
}

impl From<PolicyArg> for BuiltinPolicy {
    fn from(p: PolicyArg) -> Self {
        match p {
            PolicyArg::Scripted => BuiltinPolicy::Scripted,
            PolicyArg::Random => BuiltinPolicy::Random,
        }
    }
}

/// Vehicle model on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DynamicsArg {
    /// Fossen's 3-DOF model with the velocity controller.
    Fossen,
    /// Body velocity equals the command.
    Kinematic,
}

/// Which scenario, shared by `sim` and `scenario`.
#[derive(Debug, Args)]
pub struct ScenarioArgs {
    /// Scenario preset: table-i, simple or complex.
    #[arg(long, default_value = "simple", conflicts_with = "scenario_file")]
    pub scenario: String,
    /// A scenario as YAML or JSON (`mmots scenario` prints one to start from); keys it leaves
    /// out take the `simple` preset's values, unknown keys are an error.
    #[arg(long)]
    pub scenario_file: Option<PathBuf>,
    /// Stage of MMOTS: 1 (each pursuer chases its own slow evader) or 2 (N pursuers, 1 evader).
    /// Default: 2, or the file's.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub stage: Option<u8>,
    /// Number of pursuers. Default: 4, or the file's.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=16))]
    pub pursuers: Option<u16>,
    /// Vehicle model. Default: fossen, or the file's.
    #[arg(long, value_enum)]
    pub dynamics: Option<DynamicsArg>,
    /// Step limit of an episode. Default: the scenario's (6000).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_steps: Option<u32>,
}

impl ScenarioArgs {
    /// The resolved scenario.
    pub fn build(&self) -> Result<ScenarioConfig> {
        let mut c = match &self.scenario_file {
            Some(path) => {
                let text =
                    std::fs::read_to_string(path).with_context(|| format!("--scenario-file {}", path.display()))?;
                let mut c: ScenarioConfig =
                    serde_yaml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
                if let Some(s) = self.stage {
                    c.stage = s;
                }
                if let Some(n) = self.pursuers {
                    c.pursuers = n as usize;
                }
                c.validate().with_context(|| format!("{}", path.display()))?;
                c
            }
            None => {
                ScenarioConfig::preset(&self.scenario, self.stage.unwrap_or(2), self.pursuers.unwrap_or(4) as usize)
                    .with_context(|| format!("--scenario {}", self.scenario))?
            }
        };
        match self.dynamics {
            Some(DynamicsArg::Fossen) => c.dynamics.mode = DynamicsMode::Fossen,
            Some(DynamicsArg::Kinematic) => c.dynamics.mode = DynamicsMode::Kinematic,
            None => {}
        }
        if let Some(n) = self.max_steps {
            c.max_steps = n;
        }
        c.validate()?;
        Ok(c)
    }
}

/// Arguments of `mmots sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Policy of the pursuers (and of the evaders unless --evader-policy is given).
    #[arg(long, value_enum, default_value = "scripted")]
    pub policy: PolicyArg,
    /// Policy of the evaders.
    #[arg(long, value_enum)]
    pub evader_policy: Option<PolicyArg>,
    /// Number of episodes; episode i runs with seed S + i.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub episodes: u32,
    /// Base seed S.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Parquet file to write (one row per vehicle per step).
    #[arg(long)]
    pub out: PathBuf,
    /// Picture of one episode's tracks (.png or .svg).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Episode drawn by --plot.
    #[arg(long, default_value_t = 0)]
    pub plot_episode: u32,
}

#[derive(Debug, Default, Clone)]
struct RoleStats {
    vehicles: usize,
    reward: f64,
    captures: u64,
    collisions: u64,
    boundary: u64,
    vortex_entries: u64,
    vortex_ends: u64,
}

/// `mmots scenario`: print the resolved scenario.
pub fn show_scenario(a: &ScenarioArgs) -> Result<()> {
    let c = a.build()?;
    say!("{}", serde_json::to_string_pretty(&c)?);
    Ok(())
}

/// `mmots sim`.
pub fn run(a: &SimArgs) -> Result<()> {
    if a.plot.is_some() && a.plot_episode >= a.episodes {
        anyhow::bail!("--plot-episode {} is not among the {} episodes (0..{})", a.plot_episode, a.episodes, a.episodes);
    }
    if let Some(p) = &a.plot {
        let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !matches!(ext, "png" | "svg") {
            anyhow::bail!("--plot {}: expected a .png or .svg file name", p.display());
        }
    }
    let cfg = a.scenario.build()?;
    let env = Env::new(cfg.clone())?;
    let evader_policy = a.evader_policy.unwrap_or(a.policy);
    let n = env.n_agents();
    let names = env.agent_names();
    let roles: Vec<Role> = (0..n).map(|i| env.role(i)).collect();
    let mut stats = [RoleStats::default(), RoleStats::default()];
    for r in &roles {
        stats[role_index(*r)].vehicles += 1;
    }
    let mut tracks: Vec<Track> = Vec::new();
    let mut episode_ends: Vec<(u32, u32, Vec<Option<EndReason>>)> = Vec::new();
    let started = Instant::now();
    let drawing = a.plot.as_ref().map(|_| a.plot_episode);
    let rows = write_rollout(
        &cfg,
        &PolicySet::builtin(a.policy.into(), evader_policy.into()),
        a.episodes,
        a.seed,
        &a.out,
        |ep, r| {
            let st = &mut stats[role_index(r.role)];
            st.reward += r.reward;
            st.captures += r.info.captures as u64;
            st.vortex_entries += r.info.entered_vortex as u64;
            match r.info.end {
                Some(EndReason::Collision) => st.collisions += 1,
                Some(EndReason::Boundary) => st.boundary += 1,
                Some(EndReason::Vortex) => st.vortex_ends += 1,
                _ => {}
            }
            if drawing == Some(ep) {
                if tracks.is_empty() {
                    tracks = (0..n)
                        .map(|i| Track { label: names[i].clone(), role: roles[i], points: Vec::new(), end: None })
                        .collect();
                }
                let t = &mut tracks[r.agent];
                if t.points.is_empty() {
                    t.points.push((r.state.eta.x, r.state.eta.y));
                }
                if r.info.respawned {
                    t.points.push((f64::NAN, f64::NAN));
                }
                t.points.push((r.position_after.x, r.position_after.y));
                t.end = r.info.end.map(|e| e.as_str().to_string());
            }
        },
        |ep, s| {
            episode_ends.push((ep, s.steps, s.ends.clone()));
            Ok(())
        },
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", a.out.display()))?;
    let secs = started.elapsed().as_secs_f64();
    if let Some(p) = &a.plot {
        // A respawn breaks the evader's line: split tracks at the NaN markers.
        let split: Vec<Track> = tracks.into_iter().flat_map(split_track).collect();
        let title = format!(
            "{} scenario, stage {}, {} pursuer(s), {} policy, episode {} (seed {})",
            cfg.name,
            cfg.stage,
            cfg.pursuers,
            policy_name(BuiltinPolicy::from(a.policy)),
            a.plot_episode,
            a.seed + a.plot_episode as u64
        );
        mmots_plot::draw_tracks(p, &cfg, &split, &title)?;
    }
    print_summary(a, &cfg, &env, &stats, &episode_ends, rows, secs);
    Ok(())
}

fn role_index(r: Role) -> usize {
    match r {
        Role::Pursuer => 0,
        Role::Evader => 1,
    }
}

fn split_track(t: Track) -> Vec<Track> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for p in &t.points {
        if p.0.is_nan() {
            if !cur.is_empty() {
                out.push(Track { points: std::mem::take(&mut cur), end: None, ..t.clone() });
            }
        } else {
            cur.push(*p);
        }
    }
    out.push(Track { points: cur, ..t });
    out
}

fn print_summary(
    a: &SimArgs,
    cfg: &ScenarioConfig,
    env: &Env,
    stats: &[RoleStats; 2],
    ends: &[(u32, u32, Vec<Option<EndReason>>)],
    rows: u64,
    secs: f64,
) {
    say!(
        "scenario {} (stage {}, {} pursuer(s), {} evader(s), {:?} dynamics), r_c = {:.1} m",
        cfg.name,
        cfg.stage,
        cfg.pursuers,
        cfg.evaders(),
        cfg.dynamics.mode,
        env.detection_radius()
    );
    say!("{} episode(s) from seed {}: {} rows -> {} ({:.2} s)", a.episodes, a.seed, rows, a.out.display(), secs);
    say!(
        "{:<8} {:>8} {:>14} {:>16} {:>9} {:>11} {:>9} {:>15} {:>13}",
        "role",
        "vehicles",
        "total reward",
        "reward/episode",
        "captures",
        "collisions",
        "boundary",
        "vortex entries",
        "vortex ends"
    );
    for (name, s) in ["pursuer", "evader"].iter().zip(stats) {
        say!(
            "{:<8} {:>8} {:>14.2} {:>16.2} {:>9} {:>11} {:>9} {:>15} {:>13}",
            name,
            s.vehicles,
            s.reward,
            s.reward / a.episodes as f64,
            s.captures,
            s.collisions,
            s.boundary,
            s.vortex_entries,
            s.vortex_ends
        );
    }
    let mut by_reason = std::collections::BTreeMap::new();
    for (_, _, e) in ends {
        for r in e.iter().flatten() {
            *by_reason.entry(r.as_str()).or_insert(0u32) += 1;
        }
    }
    let reasons: Vec<String> = by_reason.iter().map(|(k, v)| format!("{k}: {v}")).collect();
    let steps: u64 = ends.iter().map(|e| e.1 as u64).sum();
    say!(
        "vehicle episode ends: {}; mean episode length {:.1} steps",
        reasons.join(", "),
        steps as f64 / ends.len() as f64
    );
}
