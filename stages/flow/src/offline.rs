//! The `offline` stage (paper section V-C, Algorithm 1 lines 18-30): one model per vehicle of
//! a rollout's data set, trained by MAIDT (a Decision Transformer per vehicle, eqs 34-37),
//! behaviour cloning or CQL. Every vehicle's model learns from that vehicle's rows only
//! (decentralised). Writes `<algo>-<vehicle>.safetensors` per vehicle, `model.json` (the
//! card: settings, observation statistics, target returns) and `loss.csv` (Fig 8: the loss of
//! every vehicle every 50 updates).

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

use mmots_learn::bc::{Bc, BcConfig};
use mmots_learn::cql::{Cql, CqlConfig};
use mmots_learn::dt::{DecisionTransformer, DtConfig};
use mmots_learn::maisac::from_command;
use mmots_learn::offline::{LossCurve, Normaliser, OfflineData, Trajectory};
use mmots_pipeline::{InputSpec, ParamError, StageContext, StageKind, StageOutput};
use mmots_sim::{Action, Role, ScenarioConfig};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The offline learners.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    /// A Decision Transformer per vehicle.
    Maidt,
    /// Behaviour cloning.
    Bc,
    /// Conservative Q-learning.
    Cql,
}

impl Algo {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Maidt => "maidt",
            Algo::Bc => "bc",
            Algo::Cql => "cql",
        }
    }
}

/// Parameters of an offline stage; settings a learner does not use are refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OfflineParams {
    /// Which learner.
    pub algo: Algo,
    /// Gradient steps per vehicle (paper: 5000 DT steps an iteration).
    pub steps: u32,
    /// Batch size (default: DT 64, BC and CQL 256).
    #[serde(default)]
    pub batch: Option<usize>,
    /// Learning rate (default: DT 1e-4, BC 1e-3; CQL has `policy_lr` and `q_lr`).
    #[serde(default)]
    pub lr: Option<f64>,
    /// BC and CQL hidden width (256).
    #[serde(default)]
    pub hidden: Option<i64>,
    /// DT context length K (20).
    #[serde(default)]
    pub context: Option<i64>,
    /// DT width (128).
    #[serde(default)]
    pub width: Option<i64>,
    /// DT blocks (3).
    #[serde(default)]
    pub layers: Option<i64>,
    /// DT heads (1).
    #[serde(default)]
    pub heads: Option<i64>,
    /// DT dropout (0.1).
    #[serde(default)]
    pub dropout: Option<f64>,
    /// DT AdamW weight decay (1e-4).
    #[serde(default)]
    pub weight_decay: Option<f64>,
    /// DT warm-up steps (default: a tenth of `steps`, at most 1000).
    #[serde(default)]
    pub warmup: Option<u32>,
    /// DT gradient clip (0.25).
    #[serde(default)]
    pub clip: Option<f64>,
    /// DT return-to-go divisor (1000).
    #[serde(default)]
    pub rtg_scale: Option<f64>,
    /// DT target return when acting (default: the best episode return of that vehicle in the
    /// data; the paper conditions on 18817).
    #[serde(default)]
    pub target_return: Option<f64>,
    /// CQL conservative weight (10).
    #[serde(default)]
    pub cql_weight: Option<f64>,
    /// CQL actions sampled per state (10).
    #[serde(default)]
    pub samples: Option<i64>,
    /// CQL actor learning rate (3e-5).
    #[serde(default)]
    pub policy_lr: Option<f64>,
    /// CQL critic learning rate (3e-4).
    #[serde(default)]
    pub q_lr: Option<f64>,
    /// CQL reward multiplier (0.01).
    #[serde(default)]
    pub reward_scale: Option<f64>,
    /// Train the vehicles of these roles only (default: every vehicle of the data set); an
    /// evaluation whose evader plays the scripted policy needs no evader model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roles: Option<Vec<Role>>,
}

/// What `model.json` of an offline stage holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OfflineCard {
    /// The learner.
    pub algo: Algo,
    /// Trained vehicles in order: name and role.
    pub agents: Vec<(String, Role)>,
    /// Observation size per vehicle.
    pub obs_dims: Vec<usize>,
    /// Observation statistics per vehicle.
    pub norms: Vec<Normaliser>,
    /// Best episode return per vehicle in the data.
    pub best_returns: Vec<f64>,
    /// MAIDT: the target return per vehicle.
    pub target_returns: Vec<f64>,
    /// MAIDT settings.
    pub dt: Option<DtConfig>,
    /// BC settings.
    pub bc: Option<BcConfig>,
    /// CQL settings.
    pub cql: Option<CqlConfig>,
    /// Where the data came from (the rollout's `dataset.json`).
    pub data: Value,
}

type Checks<'a> = Vec<(&'a str, bool, String)>;

fn parse(params: &Value) -> Result<OfflineParams, ParamError> {
    let p: OfflineParams = serde_json::from_value(params.clone()).map_err(ParamError::from_serde)?;
    let pos = |v: Option<f64>| v.is_none_or(|x| x.is_finite() && x > 0.0);
    let unit = |v: Option<f64>| v.is_none_or(|x| (0.0..1.0).contains(&x));
    let checks: Checks = vec![
        ("steps", (1..=10_000_000).contains(&p.steps), format!("expected 1..=10000000, found {}", p.steps)),
        (
            "batch",
            p.batch.is_none_or(|b| (1..=65_536).contains(&b)),
            format!("expected 1..=65536, found {:?}", p.batch),
        ),
        ("lr", pos(p.lr) && p.lr.is_none_or(|x| x < 1.0), format!("expected 0 < lr < 1, found {:?}", p.lr)),
        (
            "hidden",
            p.hidden.is_none_or(|h| (1..=4096).contains(&h)),
            format!("expected 1..=4096, found {:?}", p.hidden),
        ),
        (
            "context",
            p.context.is_none_or(|k| (1..=1000).contains(&k)),
            format!("expected 1..=1000, found {:?}", p.context),
        ),
        ("width", p.width.is_none_or(|w| (1..=4096).contains(&w)), format!("expected 1..=4096, found {:?}", p.width)),
        ("layers", p.layers.is_none_or(|l| (1..=64).contains(&l)), format!("expected 1..=64, found {:?}", p.layers)),
        ("dropout", unit(p.dropout), format!("expected 0 <= dropout < 1, found {:?}", p.dropout)),
        (
            "weight_decay",
            p.weight_decay.is_none_or(|w| w.is_finite() && w >= 0.0),
            format!("expected >= 0, found {:?}", p.weight_decay),
        ),
        ("clip", pos(p.clip), format!("expected a positive number, found {:?}", p.clip)),
        ("rtg_scale", pos(p.rtg_scale), format!("expected a positive number, found {:?}", p.rtg_scale)),
        (
            "target_return",
            p.target_return.is_none_or(f64::is_finite),
            format!("expected a number, found {:?}", p.target_return),
        ),
        (
            "cql_weight",
            p.cql_weight.is_none_or(|w| w.is_finite() && w >= 0.0),
            format!("expected >= 0, found {:?}", p.cql_weight),
        ),
        (
            "samples",
            p.samples.is_none_or(|n| (1..=1000).contains(&n)),
            format!("expected 1..=1000, found {:?}", p.samples),
        ),
        ("policy_lr", pos(p.policy_lr), format!("expected a positive number, found {:?}", p.policy_lr)),
        ("q_lr", pos(p.q_lr), format!("expected a positive number, found {:?}", p.q_lr)),
        ("reward_scale", pos(p.reward_scale), format!("expected a positive number, found {:?}", p.reward_scale)),
        ("roles", p.roles.as_ref().is_none_or(|r| !r.is_empty()), "expected at least one role".to_string()),
    ];
    for (k, ok, msg) in checks {
        if !ok {
            return Err(ParamError::new(k, msg));
        }
    }
    if let (Some(w), Some(h)) = (p.width.or(Some(128)), p.heads.or(Some(1))) {
        if h < 1 || w % h != 0 {
            return Err(ParamError::new("heads", format!("expected a divisor of width {w}, found {h}")));
        }
    }
    // Settings of another learner are a mistake, not something to ignore.
    let foreign: &[(&str, bool)] = match p.algo {
        Algo::Maidt => &[
            ("hidden", p.hidden.is_some()),
            ("cql_weight", p.cql_weight.is_some()),
            ("samples", p.samples.is_some()),
            ("policy_lr", p.policy_lr.is_some()),
            ("q_lr", p.q_lr.is_some()),
            ("reward_scale", p.reward_scale.is_some()),
        ],
        Algo::Bc | Algo::Cql => &[
            ("context", p.context.is_some()),
            ("width", p.width.is_some()),
            ("layers", p.layers.is_some()),
            ("heads", p.heads.is_some()),
            ("dropout", p.dropout.is_some()),
            ("weight_decay", p.weight_decay.is_some()),
            ("warmup", p.warmup.is_some()),
            ("clip", p.clip.is_some()),
            ("rtg_scale", p.rtg_scale.is_some()),
            ("target_return", p.target_return.is_some()),
        ],
    };
    let bc_only_not: &[(&str, bool)] = if p.algo == Algo::Bc {
        &[
            ("cql_weight", p.cql_weight.is_some()),
            ("samples", p.samples.is_some()),
            ("policy_lr", p.policy_lr.is_some()),
            ("q_lr", p.q_lr.is_some()),
            ("reward_scale", p.reward_scale.is_some()),
        ]
    } else if p.algo == Algo::Cql {
        &[("lr", p.lr.is_some())]
    } else {
        &[]
    };
    for (k, set) in foreign.iter().chain(bc_only_not) {
        if *set {
            return Err(ParamError::new(*k, format!("not a setting of {}", p.algo.name())));
        }
    }
    Ok(p)
}

impl OfflineParams {
    /// The DT settings, with `max_timestep` from the data's step limit.
    pub fn dt(&self, max_timestep: i64) -> DtConfig {
        let d = DtConfig::default();
        DtConfig {
            context: self.context.unwrap_or(d.context),
            width: self.width.unwrap_or(d.width),
            layers: self.layers.unwrap_or(d.layers),
            heads: self.heads.unwrap_or(d.heads),
            dropout: self.dropout.unwrap_or(d.dropout),
            lr: self.lr.unwrap_or(d.lr),
            weight_decay: self.weight_decay.unwrap_or(d.weight_decay),
            warmup: self.warmup.unwrap_or((self.steps / 10).clamp(1, 1000)),
            clip: self.clip.unwrap_or(d.clip),
            batch: self.batch.unwrap_or(d.batch),
            steps: self.steps,
            rtg_scale: self.rtg_scale.unwrap_or(d.rtg_scale),
            max_timestep,
        }
    }

    /// The BC settings.
    pub fn bc(&self) -> BcConfig {
        let d = BcConfig::default();
        BcConfig {
            hidden: self.hidden.unwrap_or(d.hidden),
            lr: self.lr.unwrap_or(d.lr),
            batch: self.batch.unwrap_or(d.batch),
            steps: self.steps,
        }
    }

    /// The CQL settings.
    pub fn cql(&self) -> CqlConfig {
        let d = CqlConfig::default();
        CqlConfig {
            hidden: self.hidden.unwrap_or(d.hidden),
            policy_lr: self.policy_lr.unwrap_or(d.policy_lr),
            q_lr: self.q_lr.unwrap_or(d.q_lr),
            weight: self.cql_weight.unwrap_or(d.weight),
            samples: self.samples.unwrap_or(d.samples),
            batch: self.batch.unwrap_or(d.batch),
            steps: self.steps,
            reward_scale: self.reward_scale.unwrap_or(d.reward_scale),
            ..d
        }
    }
}

/// A rollout's data set split by vehicle: names and roles, and each vehicle's trajectories
/// with actions mapped back to [-1, 1] by its role's limits.
pub struct VehicleData {
    /// Vehicle names and roles, in agent order.
    pub agents: Vec<(String, Role)>,
    /// Each vehicle's data.
    pub data: Vec<OfflineData>,
    /// The scenario the data was recorded in.
    pub scenario: ScenarioConfig,
}

/// Read a trajectory file into per-vehicle data.
pub fn read_vehicle_data(path: &Path) -> Result<VehicleData, String> {
    let t = mmots_traj::read(path).map_err(|e| e.to_string())?;
    let meta: BTreeMap<&str, &str> = t.metadata.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
    let scenario: ScenarioConfig = serde_json::from_str(
        meta.get("mmots.scenario").ok_or_else(|| format!("{}: no mmots.scenario metadata", path.display()))?,
    )
    .map_err(|e| format!("{}: mmots.scenario: {e}", path.display()))?;
    let n = t.agent.iter().map(|&a| a as usize + 1).max().unwrap_or(0);
    if n == 0 {
        return Err(format!("{}: no rows", path.display()));
    }
    let np = scenario.pursuers;
    let mut agents = Vec::with_capacity(n);
    let mut data = Vec::with_capacity(n);
    for i in 0..n {
        let role = if i < np { Role::Pursuer } else { Role::Evader };
        let name = if i < np { format!("pursuer_{i}") } else { format!("evader_{}", i - np) };
        agents.push((name, role));
        data.push(OfflineData { obs_dim: 0, act_dim: 2, trajectories: Vec::new() });
    }
    // Rows are in step order within an episode; one open trajectory per vehicle.
    let mut open: Vec<Option<(u32, Trajectory)>> = vec![None; n];
    for r in 0..t.step.len() {
        let i = t.agent[r] as usize;
        let role = agents[i].1;
        if t.role[r] != role.as_str() {
            return Err(format!(
                "{}: row {r}: agent {i} is a {}, the scenario says {}",
                path.display(),
                t.role[r],
                role.as_str()
            ));
        }
        let limits = if role == Role::Pursuer { &scenario.pursuer } else { &scenario.evader };
        let ep = t.episode[r];
        if open[i].as_ref().is_some_and(|(e, _)| *e != ep) {
            let (_, tr) = open[i].take().expect("checked");
            data[i].trajectories.push(tr);
        }
        let (_, tr) = open[i].get_or_insert_with(|| (ep, Trajectory::default()));
        let obs = &t.obs[r];
        if data[i].obs_dim == 0 {
            data[i].obs_dim = obs.len();
        } else if data[i].obs_dim != obs.len() {
            return Err(format!(
                "{}: row {r}: observation of {} values, earlier {}",
                path.display(),
                obs.len(),
                data[i].obs_dim
            ));
        }
        tr.obs.extend_from_slice(obs);
        let a = from_command(Action::new(t.action_v[r], t.action_w[r]), limits);
        tr.act.extend(a.iter().map(|x| x.clamp(-1.0, 1.0)));
        tr.rew.push(t.reward[r] as f32);
        tr.rtg.push(t.return_to_go[r] as f32);
        tr.terminated = t.terminated[r];
    }
    for (i, o) in open.into_iter().enumerate() {
        if let Some((_, tr)) = o {
            data[i].trajectories.push(tr);
        }
    }
    Ok(VehicleData { agents, data, scenario })
}

/// The `offline` kind.
pub struct OfflineKind;

impl StageKind for OfflineKind {
    /// An offline training (MAIDT's Decision Transformer is the heaviest).
    fn resources(&self) -> mmots_pipeline::resources::Resources {
        mmots_pipeline::resources::Resources::sized(1, "4G", "12h")
    }
    fn name(&self) -> &'static str {
        "offline"
    }
    fn version(&self) -> u32 {
        // 2: torch's draws seeded per draw (`mmots_learn::draw`), so trainings run at once.
        // 3: the Decision Transformer on the fused AdamW (`mmots_learn::optim`).
        // 4: BC and CQL on it too (libtorch's Adam was not reproducible across processors).
        4
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[InputSpec { name: "data", all: false, optional: false }]
    }
    fn resolve(&self, params: &Value, _: &Value) -> Result<Value, ParamError> {
        Ok(serde_json::to_value(parse(params)?).expect("serialisable"))
    }
    fn numeric(&self, _: &Value) -> bool {
        true
    }
    fn work_units(&self, params: &Value) -> u64 {
        params["steps"].as_u64().unwrap_or(1).div_ceil(50)
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, String> {
        let p = parse(ctx.params).map_err(|e| format!("{}: {}", e.path, e.message))?;
        let input = ctx.input("data")?;
        let mut vd = read_vehicle_data(input.file("data.parquet")?)?;
        if let Some(roles) = &p.roles {
            let keep: Vec<bool> = vd.agents.iter().map(|(_, r)| roles.contains(r)).collect();
            let mut k = keep.iter();
            vd.agents.retain(|_| *k.next().expect("one flag per vehicle"));
            let mut k = keep.iter();
            vd.data.retain(|_| *k.next().expect("one flag per vehicle"));
            if vd.agents.is_empty() {
                return Err(format!("roles {roles:?}: the data set has no vehicle of these roles"));
            }
        }
        let data_info: Value = match input.files.get("dataset.json") {
            Some(f) => serde_json::from_slice(&std::fs::read(f).map_err(|e| format!("{}: {e}", f.display()))?)
                .map_err(|e| format!("{}: {e}", f.display()))?,
            None => Value::Null,
        };
        let out = ctx.out_dir;
        let algo = p.algo;
        let n = vd.agents.len();
        let mut curves: Vec<LossCurve> = Vec::with_capacity(n);
        let mut target_returns = Vec::new();
        let max_t = vd.scenario.max_steps as i64;
        // The bar has steps/50 units for the whole stage: vehicle i's step s is at
        // (i * steps + s) / (50 n) of it.
        let total_units = (p.steps as u64).div_ceil(50);
        let done = std::cell::Cell::new(0u64);
        let advance = |i: usize, s: u64, msg: &str| {
            let at = ((i as u64 * p.steps as u64 + s) * total_units) / (p.steps as u64 * n as u64);
            if at > done.get() {
                ctx.progress.inc(at - done.get(), msg);
                done.set(at);
            }
        };
        for (i, ((name, _), data)) in vd.agents.iter().zip(&vd.data).enumerate() {
            if data.steps() == 0 {
                return Err(format!("{name} has no step in the data set"));
            }
            // Each vehicle's seed differs, so that two vehicles with the same data still differ.
            let seed = ctx.seed.wrapping_mul(1_000_003).wrapping_add(i as u64);
            let file = out.join(format!("{}-{name}.safetensors", algo.name()));
            let curve = match algo {
                Algo::Maidt => {
                    let cfg = p.dt(max_t);
                    let (dt, curve) = DecisionTransformer::train(data, &cfg, seed, |step, loss| {
                        if ctx.cancelled() {
                            return Err("cancelled".into());
                        }
                        advance(i, step as u64, &format!("{name}: step {step}, loss {loss:.4}"));
                        Ok(())
                    })?;
                    dt.save(&file).map_err(|e| e.to_string())?;
                    target_returns.push(p.target_return.unwrap_or_else(|| data.best_return()));
                    curve
                }
                Algo::Bc => {
                    let (bc, curve) = Bc::train(data, &p.bc(), seed).map_err(|e| e.to_string())?;
                    bc.save(&file).map_err(|e| e.to_string())?;
                    curve
                }
                Algo::Cql => {
                    let (cql, curve) = Cql::train(data, &p.cql(), seed).map_err(|e| e.to_string())?;
                    cql.save_actor(&file).map_err(|e| e.to_string())?;
                    curve
                }
            };
            if algo != Algo::Maidt {
                let units = (p.steps as u64).div_ceil(50);
                ctx.progress.inc(
                    units,
                    &format!("{name}: {} steps, loss {:.4}", p.steps, curve.loss.last().unwrap_or(&f64::NAN)),
                );
            }
            if ctx.cancelled() {
                return Err("cancelled".into());
            }
            curves.push(curve);
        }
        let mut csv = String::from("step");
        for (name, _) in &vd.agents {
            let _ = write!(csv, ",{name}");
        }
        csv.push('\n');
        let rows = curves.iter().map(|c| c.step.len()).min().unwrap_or(0);
        for r in 0..rows {
            let _ = write!(csv, "{}", curves[0].step[r]);
            for c in &curves {
                let _ = write!(csv, ",{:.6}", c.loss[r]);
            }
            csv.push('\n');
        }
        let card = OfflineCard {
            algo,
            agents: vd.agents.clone(),
            obs_dims: vd.data.iter().map(|d| d.obs_dim).collect(),
            norms: vd.data.iter().map(OfflineData::normaliser).collect(),
            best_returns: vd.data.iter().map(OfflineData::best_return).collect(),
            target_returns,
            dt: (algo == Algo::Maidt).then(|| p.dt(max_t)),
            bc: (algo == Algo::Bc).then(|| p.bc()),
            cql: (algo == Algo::Cql).then(|| p.cql()),
            data: data_info,
        };
        std::fs::write(out.join("loss.csv"), csv).map_err(|e| e.to_string())?;
        std::fs::write(out.join("model.json"), serde_json::to_vec_pretty(&card).expect("serialisable"))
            .map_err(|e| e.to_string())?;
        Ok(StageOutput::default())
    }
}
