//! The `scenario` stage: its params (a named preset plus overrides) resolved into the full
//! scenario, checked, and written as `scenario.json` for the stages below. A spec holds as
//! many scenarios as it has `scenario` stages (`params: {base: complex}`).

use mmots_pipeline::spec::merge;
use mmots_pipeline::{OutputSpec, ParamError, StageContext, StageError, StageKind, StageOutput};
use mmots_sim::{Error as SimError, ScenarioConfig};
use serde::Deserialize;
use serde_json::Value;

/// The resolved scenario, as JSON.
pub const SCENARIO_JSON: OutputSpec = OutputSpec::file("scenario.json");

/// A `scenario` stage's params.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Block {
    /// Preset name.
    base: String,
    /// Values that replace the preset's, merged key by key.
    #[serde(default)]
    overrides: Value,
}

/// Resolve a `scenario` stage's params into a checked scenario; errors name the key path
/// below the params (`base`, `overrides.<...>`).
pub fn resolve_block(block: &Value) -> Result<ScenarioConfig, ParamError> {
    if block.as_object().is_none_or(|m| m.is_empty()) {
        return Err(ParamError::new("", "expected a preset and its overrides, e.g. `params: {base: simple}`"));
    }
    let b: Block = serde_json::from_value(block.clone()).map_err(ParamError::from_serde)?;
    let preset = ScenarioConfig::preset(&b.base, 2, 4).map_err(|e| ParamError::new("base", e.to_string()))?;
    let mut v = serde_json::to_value(&preset).expect("serialisable");
    if !b.overrides.is_null() {
        if !b.overrides.is_object() {
            return Err(ParamError::new("overrides", "expected a mapping"));
        }
        merge(&mut v, &b.overrides);
    }
    let c: ScenarioConfig = serde_json::from_value(v).map_err(|e| ParamError::new("overrides", e.to_string()))?;
    c.validate().map_err(|e| match e {
        SimError::Config { path, message } => ParamError::new(format!("overrides.{path}"), message),
        other => ParamError::new("overrides", other.to_string()),
    })?;
    Ok(c)
}

/// The `scenario` kind.
pub struct ScenarioKind;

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
    fn code(&self) -> &'static str {
        crate::CODE
    }
    fn resolve(&self, params: &Value) -> Result<Value, ParamError> {
        resolve_block(params)?;
        Ok(params.clone())
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let c = resolve_block(ctx.params).map_err(StageError::from)?;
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
