//! The `scenario` stage: the spec's scenario block (a named preset plus overrides) resolved
//! into the full scenario, checked, and written as `scenario.json` for the stages below. A
//! stage may give its own block as params (`params: {base: complex}`), so that one spec can
//! hold several scenarios.

use mmots_pipeline::{OutputSpec, ParamError, StageContext, StageError, StageKind, StageOutput};
use mmots_sim::{Error as SimError, ScenarioConfig};
use serde::Deserialize;
use serde_json::Value;

/// The resolved scenario, as JSON.
pub const SCENARIO_JSON: OutputSpec = OutputSpec::file("scenario.json");

/// The spec's `scenario:` block.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Block {
    /// Preset name.
    base: String,
    /// Values that replace the preset's, merged key by key.
    #[serde(default)]
    overrides: Value,
}

fn merge(into: &mut Value, over: &Value) {
    match (into, over) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in b {
                merge(a.entry(k.clone()).or_insert(Value::Null), v);
            }
        }
        (slot, v) => *slot = v.clone(),
    }
}

/// Resolve a scenario block into a checked scenario.
pub fn resolve_block(block: &Value) -> Result<ScenarioConfig, ParamError> {
    if block.is_null() {
        return Err(ParamError::new(
            "scenario",
            "the spec has no scenario block (expected `scenario: {base: simple}`)",
        ));
    }
    let b: Block = serde_json::from_value(block.clone()).map_err(|e| ParamError::new("scenario", e.to_string()))?;
    let preset = ScenarioConfig::preset(&b.base, 2, 4).map_err(|e| ParamError::new("scenario.base", e.to_string()))?;
    let mut v = serde_json::to_value(&preset).expect("serialisable");
    if !b.overrides.is_null() {
        if !b.overrides.is_object() {
            return Err(ParamError::new("scenario.overrides", "expected a mapping"));
        }
        merge(&mut v, &b.overrides);
    }
    let c: ScenarioConfig =
        serde_json::from_value(v).map_err(|e| ParamError::new("scenario.overrides", e.to_string()))?;
    c.validate().map_err(|e| match e {
        SimError::Config { path, message } => ParamError::new(format!("scenario.overrides.{path}"), message),
        other => ParamError::new("scenario.overrides", other.to_string()),
    })?;
    Ok(c)
}

/// The `scenario` kind.
pub struct ScenarioKind;

fn own_block(params: &Value) -> bool {
    params.as_object().is_some_and(|m| !m.is_empty())
}

impl StageKind for ScenarioKind {
    fn name(&self) -> &'static str {
        "scenario"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &[SCENARIO_JSON]
    }
    fn version(&self) -> u32 {
        1
    }
    fn uses_scenario(&self) -> bool {
        true
    }
    fn resolve(&self, params: &Value, scenario: &Value) -> Result<Value, ParamError> {
        if own_block(params) {
            // Errors point below the stage's params rather than at the spec's block.
            resolve_block(params).map_err(|e| {
                ParamError::new(e.path.trim_start_matches("scenario").trim_start_matches('.'), e.message)
            })?;
            return Ok(params.clone());
        }
        resolve_block(scenario)?;
        Ok(Value::Object(Default::default()))
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let block = if own_block(ctx.params) { ctx.params } else { ctx.scenario };
        let c = resolve_block(block).map_err(|e| StageError::new(e.message).at_path(e.path))?;
        let bytes = serde_json::to_vec_pretty(&c).map_err(|e| e.to_string())?;
        std::fs::write(ctx.out_dir.join(SCENARIO_JSON.name), bytes).map_err(|e| e.to_string())?;
        ctx.progress.inc(1, &c.name);
        Ok(StageOutput::default())
    }
}

/// Read the `scenario.json` of the `scenario` input.
pub fn read_scenario(ctx: &StageContext<'_>) -> Result<ScenarioConfig, StageError> {
    read_scenario_from(ctx, "scenario")
}

/// Read the `scenario.json` of the input `name`.
pub fn read_scenario_from(ctx: &StageContext<'_>, name: &str) -> Result<ScenarioConfig, StageError> {
    ctx.input(name)?.read_json(SCENARIO_JSON.name)
}
