//! The offline learners behind one trait: how the `offline` stage trains a vehicle's networks,
//! and how a trained vehicle acts in the game stages.
//!
//! **A learner** is one module here ([`maidt`], [`bc`], [`cql`]: an `impl Learner` and a
//! [`Registration`]) beside its planning-side module in `mmots_kinds::offline` (its params);
//! each is registered by one line, [`LEARNERS`] here and `mmots_kinds::offline::LEARNERS`
//! there. The stage (`mmots_train::offline`) and the trained-policy loader
//! (`mmots_train::policy`) use only the trait (docs/architecture.md walks through it).

pub mod bc;
pub mod cql;
pub mod maidt;

use std::path::Path;
use std::sync::{Arc, RwLock};

use mmots_kinds::offline::{Algo, Contract, OfflineParams};
use mmots_learn::offline::{LossCurve, Normaliser, OfflineData};
use mmots_sim::policy::Policy;
use serde::de::{MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;

use crate::batched::DtCache;

/// Every offline learner the worker trains, one line each.
pub static LEARNERS: &[&Registration] = &[&maidt::LEARNER, &bc::LEARNER, &cql::LEARNER];

/// Learners added at run time ([`register`]; a plug-in or a test).
static MORE: RwLock<Vec<&'static Registration>> = RwLock::new(Vec::new());

/// Add a learner beside [`LEARNERS`] for this process (its kinds: `mmots_train::kinds()`).
pub fn register(r: &'static Registration) {
    let mut more = MORE.write().unwrap_or_else(|e| e.into_inner());
    if !more.iter().any(|m| m.contract.name == r.contract.name) {
        more.push(r);
    }
}

/// [`LEARNERS`] and the registered ones.
pub fn all() -> Vec<&'static Registration> {
    let more = MORE.read().unwrap_or_else(|e| e.into_inner());
    LEARNERS.iter().copied().chain(more.iter().copied()).collect()
}

/// A learner's settings, built (`Err`: why not).
pub type Built = Result<Box<dyn Learner>, String>;

/// An offline learner as the worker has it.
#[derive(Debug)]
pub struct Registration {
    /// Its planning-side contract (name, settings, params).
    pub contract: &'static Contract,
    /// Its settings from a stage's params (`p.get::<ItsParams>()`); MAIDT's timestep
    /// embedding spans `max_timestep` steps (the data's step limit).
    pub from_params: fn(p: &OfflineParams, max_timestep: i64) -> Built,
    /// Its settings read back from `model.json` (without `algo`).
    pub load: fn(settings: Value) -> Built,
}

/// What a learner's training calls every 50 updates: `(step, loss, save)`, where `save(path)`
/// writes the networks as they are at that step. An error stops the training.
pub type StepHook<'a> = dyn FnMut(u32, f64, &dyn Fn(&Path) -> Result<(), String>) -> Result<(), String> + 'a;

/// An offline learner, implemented on its settings.
pub trait Learner: std::fmt::Debug + Send + Sync {
    /// The settings as `model.json` records them, in order, beside `algo`.
    fn settings(&self) -> Vec<(String, Value)>;

    /// The return each vehicle acts at, for the return-conditioned learners (the others:
    /// none).
    fn target_returns(&self, _data: &[OfflineData]) -> Vec<f64> {
        Vec::new()
    }

    /// Train one vehicle on `data` with `seed` and write its networks to `file`; `hook` is
    /// called every 50 updates by the learners that report steps as they go (MAIDT, whose
    /// `select` keeps candidates), after training by the others.
    fn train(&self, data: &OfflineData, seed: u64, file: &Path, hook: &mut StepHook<'_>) -> Result<LossCurve, String>;

    /// A vehicle acting with the networks in `file`, trained on observations of `obs_dim`
    /// values normalised by `norm`; `target_return` is what a return-conditioned learner aims
    /// at; `shared` holds networks that several vehicles act with in one batched pass.
    fn policy(
        &self,
        file: &Path,
        obs_dim: usize,
        norm: Normaliser,
        target_return: Option<f64>,
        shared: &DtCache,
    ) -> Result<Box<dyn Policy + Send>, String>;

    /// For tests, which downcast to the settings struct.
    fn as_any(&self) -> &dyn std::any::Any;
}

/// The settings of the learner that made an offline model, as `model.json` records them:
/// `algo` first, then the learner's own settings in their order.
#[derive(Debug, Clone)]
pub struct Settings {
    algo: Algo,
    learner: Arc<dyn Learner>,
}

impl PartialEq for Settings {
    fn eq(&self, other: &Self) -> bool {
        self.algo == other.algo && self.learner.settings() == other.learner.settings()
    }
}

fn registration(name: &str) -> Result<&'static Registration, String> {
    let all = all();
    all.iter().find(|r| r.contract.name == name).copied().ok_or_else(|| {
        let names: Vec<&str> = all.iter().map(|r| r.contract.name).collect();
        format!("unknown learner `{name}`, expected one of {}", names.join(", "))
    })
}

impl Settings {
    /// The settings of a stage's params.
    pub fn from_params(p: &OfflineParams, max_timestep: i64) -> Result<Self, String> {
        let r = registration(p.algo().name())?;
        Ok(Self { algo: p.algo(), learner: Arc::from((r.from_params)(p, max_timestep)?) })
    }

    /// Which learner.
    pub fn algo(&self) -> Algo {
        self.algo
    }

    /// The learner.
    pub fn learner(&self) -> &dyn Learner {
        self.learner.as_ref()
    }
}

impl Serialize for Settings {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let fields = self.learner.settings();
        let mut m = s.serialize_map(Some(fields.len() + 1))?;
        m.serialize_entry("algo", self.algo.name())?;
        for (k, v) in &fields {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for Settings {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let mut v = Value::deserialize(d)?;
        let name = v.get("algo").and_then(Value::as_str).ok_or_else(|| D::Error::missing_field("algo"))?.to_string();
        let r = registration(&name).map_err(D::Error::custom)?;
        if let Value::Object(m) = &mut v {
            m.remove("algo");
        }
        let learner = (r.load)(v).map_err(D::Error::custom)?;
        Ok(Self { algo: Algo::named(r.contract.name), learner: Arc::from(learner) })
    }
}

/// A struct's fields in their order, as serde writes them (the order `model.json` keeps).
pub fn fields<T: Serialize>(t: &T) -> Vec<(String, Value)> {
    struct Ordered(Vec<(String, Value)>);
    impl<'de> Deserialize<'de> for Ordered {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl<'de> Visitor<'de> for V {
                type Value = Ordered;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    f.write_str("a map")
                }
                fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Ordered, A::Error> {
                    let mut v = Vec::new();
                    while let Some(e) = a.next_entry::<String, Value>()? {
                        v.push(e);
                    }
                    Ok(Ordered(v))
                }
            }
            d.deserialize_map(V)
        }
    }
    let text = serde_json::to_string(t).expect("serialisable");
    serde_json::from_str::<Ordered>(&text).expect("a struct serialises as a map").0
}

pub(crate) fn tch(file: &Path) -> impl Fn(mmots_learn::TchError) -> String + '_ {
    move |e| format!("{}: {e}", file.display())
}

#[cfg(test)]
mod tests {
    use super::*;
    use mmots_learn::bc::BcConfig;
    use mmots_learn::cql::CqlConfig;
    use mmots_learn::dt::DtConfig;
    use serde_json::json;

    fn parse(v: Value) -> Settings {
        Settings::from_params(&mmots_kinds::offline::parse(&v).unwrap(), 6000).unwrap()
    }

    fn get<T: 'static + Clone>(s: &Settings) -> T {
        s.learner().as_any().downcast_ref::<T>().expect("its settings").clone()
    }

    #[test]
    fn the_kinds_defaults_are_the_learners_defaults() {
        // The planning side (mmots-kinds, no libtorch) fills in each learner's defaults; they
        // must be the learn crate's, or a spec that leaves a setting out would get another.
        // 10 000 steps: MAIDT's warm-up default, a tenth of them, is then the config's 1000.
        let steps = 10_000;
        let dt = DtConfig { steps, ..DtConfig::default() };
        assert_eq!(get::<maidt::Maidt>(&parse(json!({"algo": "maidt", "steps": steps}))).cfg, dt);
        let exact = DtConfig { gelu: mmots_learn::dt::Gelu::Exact, ..dt };
        let e = parse(json!({"algo": "maidt", "steps": steps, "gelu": "exact"}));
        assert_eq!(get::<maidt::Maidt>(&e).cfg, exact);
        // The default GELU is left out of the card, so the cards of before read and write the
        // same; the exact one is named.
        let tanh = parse(json!({"algo": "maidt", "steps": steps}));
        assert!(serde_json::to_value(&tanh).unwrap().get("gelu").is_none());
        assert_eq!(serde_json::to_value(&e).unwrap()["gelu"], "exact");
        let bc = BcConfig { steps, ..BcConfig::default() };
        assert_eq!(get::<BcConfig>(&parse(json!({"algo": "bc", "steps": steps}))), bc);
        let cql = CqlConfig { steps, ..CqlConfig::default() };
        assert_eq!(get::<CqlConfig>(&parse(json!({"algo": "cql", "steps": steps}))), cql);
        // The card names its learner by the tag the params have, first, and reads back.
        let card = serde_json::to_string(&parse(json!({"algo": "bc", "steps": steps}))).unwrap();
        assert!(card.starts_with(r#"{"algo":"bc","hidden":256,"#), "{card}");
        let back: Settings = serde_json::from_str(&card).unwrap();
        assert_eq!(back.algo().name(), "bc");
        assert_eq!(serde_json::to_string(&back).unwrap(), card);
        let e = serde_json::from_str::<Settings>(r#"{"algo":"dqn"}"#).unwrap_err().to_string();
        assert!(e.contains("unknown learner `dqn`"), "{e}");
    }

    #[test]
    fn every_learner_is_registered_on_both_sides() {
        let here: Vec<&str> = LEARNERS.iter().map(|r| r.contract.name).collect();
        let there: Vec<&str> = mmots_kinds::offline::LEARNERS.iter().map(|c| c.name).collect();
        assert_eq!(here, there);
    }
}
