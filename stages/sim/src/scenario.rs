//! Scenario configuration: the world (area, obstacles, vortices), the vehicles, the sensors,
//! the reward and the game's stage (paper section VI-A and Table I), with named presets.
//!
//! `table-i` is the paper's literal Table I. Its vortices peak at 0.005 m/s, so `simple`
//! (the default) keeps the layout but makes the vortex cores dangerous; `complex` adds
//! obstacles and vortices. See docs/model.md for every number that the paper does not give.

use serde::{Deserialize, Serialize};

use crate::current::{HadcpConfig, Vortex};
use crate::dynamics::{DynamicsMode, VehicleParams};
use crate::error::{config_err, Error, Result};
use crate::reward::RewardConfig;
use crate::sonar::SonarConfig;

/// A circular obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Centre x (m).
    pub x: f64,
    /// Centre y (m).
    pub y: f64,
    /// Radius (m).
    pub radius: f64,
}

/// The action box of one role (eqs 15-16).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoleLimits {
    /// Smallest commanded surge speed v_min (m/s).
    pub v_min: f64,
    /// Largest commanded surge speed V_max (m/s; Table I: 3.0).
    pub v_max: f64,
    /// Largest commanded yaw-rate magnitude omega_max (rad/s; Table I: 2.0).
    pub w_max: f64,
}

impl Default for RoleLimits {
    fn default() -> Self {
        Self { v_min: 0.0, v_max: 3.0, w_max: 2.0 }
    }
}

/// What happens when a pursuer comes within the target distance of its evader.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnCapture {
    /// The evader reappears at a random free place and the chase goes on (stage 1).
    Respawn,
    /// The game is over: every vehicle terminates (stage 2).
    End,
}

/// Model choice and parameters of the vehicles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsConfig {
    /// Kinematic or Fossen.
    pub mode: DynamicsMode,
    /// Hydrodynamic coefficients and controller (REMUS 100 by default).
    pub vehicle: VehicleParams,
}

/// Rules for random starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpawnConfig {
    /// Smallest distance from a wall (m).
    pub wall_margin: f64,
    /// Smallest distance from an obstacle's surface (m).
    pub obstacle_margin: f64,
    /// Extra distance beyond a vortex's dangerous region (m).
    pub vortex_margin: f64,
    /// Smallest distance between an evader and any pursuer, and between an evader and its
    /// target point (m).
    pub min_separation: f64,
    /// Candidates drawn before giving up.
    pub max_tries: u32,
    /// Pursuers that start near each other (none: every vehicle at least twice the safe
    /// distance from the others, the default and the paper's reading). Not in the paper: the
    /// `distill` stage's games where teammates meet (docs/model.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pursuer_spread: Option<PursuerSpread>,
}

/// Pursuer i > 0 starts between `min` and `max` m from pursuer i - 1 and at least `min` m
/// from every pursuer placed before it (the walls', obstacles' and vortices' margins as for
/// any start); the evader is placed as always, at least `min_separation` from every pursuer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PursuerSpread {
    /// Smallest distance to the pursuers placed before (m).
    pub min: f64,
    /// Largest distance to the pursuer placed just before (m).
    pub max: f64,
}

impl Default for SpawnConfig {
    fn default() -> Self {
        Self {
            wall_margin: 20.0,
            obstacle_margin: 20.0,
            vortex_margin: 10.0,
            min_separation: 100.0,
            max_tries: 100_000,
            pursuer_spread: None,
        }
    }
}

/// What a vehicle observes (eq 14, or eq 14 and more).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Observation {
    /// Eq 14 as the paper lists it (K beams and 7 entries; an evader 2 more).
    #[default]
    Paper,
    /// Eq 14 followed by what the paper's vehicles know but eq 14 leaves out: body velocities,
    /// sine and cosine of the heading and the goal bearing, the current in the body frame, the
    /// own position, the goal distance on a 100 m scale and the nearest teammate
    /// (docs/model.md, "Observation").
    Extended,
    /// The extended observation followed by the nearest vortex's danger region (where the
    /// current alone reaches the safe current): the signed distance to its edge on a 100 m
    /// scale and the sine and cosine of the bearing to its centre. Section III's HADCP
    /// long-range profile reveals the vortex centres, as the scripted policies use them
    /// (docs/model.md, "Observation").
    ExtendedVortex,
}

impl Observation {
    /// Whether it is the paper's.
    pub fn is_paper(&self) -> bool {
        *self == Observation::Paper
    }

    /// Whether it has the extended entries.
    pub fn is_extended(&self) -> bool {
        matches!(self, Observation::Extended | Observation::ExtendedVortex)
    }
}

/// A whole scenario. Every field has a default; presets fill in the layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioConfig {
    /// Name of the preset it came from.
    pub name: String,
    /// Width and height of the area (m; Table I: 400 x 400). The walls are obstacles.
    pub area: [f64; 2],
    /// Time step Delta T (s; Table I: 0.25).
    pub dt: f64,
    /// Step limit of an episode (Table I: 6000); reaching it truncates.
    pub max_steps: u32,
    /// Stage of MMOTS: 1 (each pursuer chases its own slow evader) or 2 (N pursuers, 1 evader).
    pub stage: u8,
    /// Number of pursuers (stage 1: also the number of evaders).
    pub pursuers: usize,
    /// What a capture does; `None` means the stage's rule (stage 1: respawn, stage 2: end).
    pub on_capture: Option<OnCapture>,
    /// Circular obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Lamb-Oseen vortices of the current.
    pub vortices: Vec<Vortex>,
    /// Current speed (m/s) at and above which a vehicle is in a vortex core and terminates.
    pub core_current: f64,
    /// Action box of the pursuers.
    pub pursuer: RoleLimits,
    /// Action box of the evaders.
    pub evader: RoleLimits,
    /// Collision radius of a vehicle (m); REMUS 100 is 1.6 m long.
    pub vehicle_radius: f64,
    /// Vehicle model.
    pub dynamics: DynamicsConfig,
    /// Active sonar.
    pub sonar: SonarConfig,
    /// Current meter.
    pub hadcp: HadcpConfig,
    /// Reward weights and thresholds.
    pub reward: RewardConfig,
    /// Random-start rules.
    pub spawn: SpawnConfig,
    /// What the vehicles observe (default: eq 14 as the paper lists it). Left out of the
    /// scenario file when it is the paper's, so scenarios that do not set it keep their bytes.
    #[serde(skip_serializing_if = "Observation::is_paper")]
    pub observation: Observation,
}

impl Default for ScenarioConfig {
    fn default() -> Self {
        Self::simple()
    }
}

/// The names [`ScenarioConfig::preset`] knows.
pub const PRESETS: [&str; 3] = ["table-i", "simple", "complex"];

fn obstacle(x: f64, y: f64, radius: f64) -> Obstacle {
    Obstacle { x, y, radius }
}

fn vortex(x: f64, y: f64, strength: f64, radius: f64) -> Vortex {
    Vortex { x, y, strength, radius }
}

impl ScenarioConfig {
    /// Table I literally: two obstacles, two vortices of strength 8 and radius 160 m.
    pub fn table_i() -> Self {
        Self {
            name: "table-i".into(),
            area: [400.0, 400.0],
            dt: 0.25,
            max_steps: 6000,
            stage: 2,
            pursuers: 4,
            on_capture: None,
            obstacles: vec![obstacle(287.0, 300.0, 20.0), obstacle(321.0, 100.0, 20.0)],
            vortices: vec![vortex(155.0, 146.0, 8.0, 160.0), vortex(212.0, 245.0, 8.0, 160.0)],
            core_current: 2.2,
            pursuer: RoleLimits::default(),
            evader: RoleLimits { v_max: 2.0, ..RoleLimits::default() },
            vehicle_radius: 1.0,
            dynamics: DynamicsConfig::default(),
            sonar: SonarConfig::default(),
            hadcp: HadcpConfig::default(),
            reward: RewardConfig::default(),
            spawn: SpawnConfig::default(),
            observation: Observation::Paper,
        }
    }

    /// Table I's layout with dangerous vortices: peak current 2.54 m/s, above the safe
    /// current 1.8 m/s out to 44 m from each centre.
    pub fn simple() -> Self {
        Self {
            name: "simple".into(),
            vortices: vec![vortex(155.0, 146.0, 500.0, 20.0), vortex(212.0, 245.0, 500.0, 20.0)],
            ..Self::table_i()
        }
    }

    /// More obstacles and vortices than `simple`.
    pub fn complex() -> Self {
        Self {
            name: "complex".into(),
            obstacles: vec![
                obstacle(287.0, 300.0, 20.0),
                obstacle(321.0, 100.0, 20.0),
                obstacle(80.0, 320.0, 18.0),
                obstacle(110.0, 60.0, 15.0),
                obstacle(260.0, 180.0, 15.0),
                obstacle(40.0, 180.0, 15.0),
            ],
            vortices: vec![
                vortex(155.0, 146.0, 500.0, 20.0),
                vortex(212.0, 245.0, 500.0, 20.0),
                vortex(330.0, 225.0, -450.0, 18.0),
                vortex(70.0, 250.0, -450.0, 18.0),
            ],
            ..Self::simple()
        }
    }

    /// A preset by name, set up for `stage` with `pursuers` pursuers. In stage 1 the evaders
    /// are slow (1 m/s), in stage 2 the single evader is faster (2 m/s).
    pub fn preset(name: &str, stage: u8, pursuers: usize) -> Result<Self> {
        let mut c = match name {
            "table-i" => Self::table_i(),
            "simple" => Self::simple(),
            "complex" => Self::complex(),
            _ => {
                return Err(Error::UnknownScenario { name: name.into(), known: PRESETS.join(", ") });
            }
        };
        c.stage = stage;
        c.pursuers = pursuers;
        c.evader.v_max = if stage == 1 { 1.0 } else { 2.0 };
        c.validate()?;
        Ok(c)
    }

    /// The capture rule in force.
    pub fn capture_rule(&self) -> OnCapture {
        self.on_capture.unwrap_or(if self.stage == 1 { OnCapture::Respawn } else { OnCapture::End })
    }

    /// Number of evaders: one per pursuer in stage 1, one in stage 2.
    pub fn evaders(&self) -> usize {
        if self.stage == 1 {
            self.pursuers
        } else {
            1
        }
    }

    /// Check every value; errors name the key path.
    pub fn validate(&self) -> Result<()> {
        let [w, h] = self.area;
        if !(w.is_finite() && h.is_finite() && w >= 10.0 && h >= 10.0 && w <= 1e6 && h <= 1e6) {
            return Err(config_err("area", format!("expected two sides in 10..=1e6 m, found [{w}, {h}]")));
        }
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 10.0) {
            return Err(config_err("dt", format!("expected 0 < dt <= 10 s, found {}", self.dt)));
        }
        if self.max_steps == 0 {
            return Err(config_err("max_steps", "expected at least 1 step, found 0"));
        }
        if !(1..=2).contains(&self.stage) {
            return Err(config_err("stage", format!("expected 1 or 2, found {}", self.stage)));
        }
        if !(1..=16).contains(&self.pursuers) {
            return Err(config_err("pursuers", format!("expected 1..=16 pursuers, found {}", self.pursuers)));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let inside = o.x >= 0.0 && o.x <= w && o.y >= 0.0 && o.y <= h;
            if !(o.radius.is_finite() && o.radius > 0.0 && inside) {
                return Err(config_err(
                    format!("obstacles[{i}]"),
                    format!(
                        "expected a positive radius and a centre inside the area, found ({}, {}) r={}",
                        o.x, o.y, o.radius
                    ),
                ));
            }
        }
        for (i, v) in self.vortices.iter().enumerate() {
            if !(v.x.is_finite() && v.y.is_finite() && v.strength.is_finite()) {
                return Err(config_err(format!("vortices[{i}]"), "expected finite centre and strength"));
            }
            if !(v.radius.is_finite() && v.radius > 0.0) {
                return Err(config_err(
                    format!("vortices[{i}].radius"),
                    format!("expected a positive radius, found {}", v.radius),
                ));
            }
        }
        if !(self.core_current.is_finite() && self.core_current > 0.0) {
            return Err(config_err("core_current", format!("expected a positive speed, found {}", self.core_current)));
        }
        for (role, l) in [("pursuer", &self.pursuer), ("evader", &self.evader)] {
            if !(l.v_min.is_finite() && l.v_max.is_finite() && 0.0 <= l.v_min && l.v_min <= l.v_max && l.v_max <= 20.0)
            {
                return Err(config_err(
                    format!("{role}.v_max"),
                    format!("expected 0 <= v_min <= v_max <= 20 m/s, found v_min={} v_max={}", l.v_min, l.v_max),
                ));
            }
            if !(l.w_max.is_finite() && l.w_max > 0.0 && l.w_max <= 10.0) {
                return Err(config_err(
                    format!("{role}.w_max"),
                    format!("expected 0 < w_max <= 10 rad/s, found {}", l.w_max),
                ));
            }
        }
        if !(self.vehicle_radius.is_finite()
            && self.vehicle_radius > 0.0
            && self.vehicle_radius < self.reward.safe_distance)
        {
            return Err(config_err(
                "vehicle_radius",
                format!(
                    "expected 0 < radius < reward.safe_distance ({}), found {}",
                    self.reward.safe_distance, self.vehicle_radius
                ),
            ));
        }
        self.reward.validate("reward")?;
        self.sonar.validate("sonar")?;
        if !(self.hadcp.relative_error >= 0.0 && self.hadcp.relative_error < 1.0) {
            return Err(config_err(
                "hadcp.relative_error",
                format!("expected 0..1, found {}", self.hadcp.relative_error),
            ));
        }
        if !(self.hadcp.absolute_error >= 0.0 && self.hadcp.absolute_error < 10.0) {
            return Err(config_err(
                "hadcp.absolute_error",
                format!("expected 0..10 m/s, found {}", self.hadcp.absolute_error),
            ));
        }
        self.dynamics.vehicle.validate("dynamics.vehicle")?;
        let s = &self.spawn;
        for (k, v) in [
            ("wall_margin", s.wall_margin),
            ("obstacle_margin", s.obstacle_margin),
            ("vortex_margin", s.vortex_margin),
            ("min_separation", s.min_separation),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(config_err(format!("spawn.{k}"), format!("expected a finite distance >= 0, found {v}")));
            }
        }
        if 2.0 * s.wall_margin >= w.min(h) {
            return Err(config_err(
                "spawn.wall_margin",
                format!("{} m leaves no room in a {w} x {h} m area", s.wall_margin),
            ));
        }
        if s.max_tries == 0 {
            return Err(config_err("spawn.max_tries", "expected at least 1"));
        }
        if let Some(PursuerSpread { min, max }) = s.pursuer_spread {
            if !(min.is_finite() && min > 2.0 * self.vehicle_radius) {
                return Err(config_err(
                    "spawn.pursuer_spread.min",
                    format!("expected a distance > 2 vehicle radii ({} m), found {min}", 2.0 * self.vehicle_radius),
                ));
            }
            if !(max.is_finite() && max >= min && max < w.min(h)) {
                return Err(config_err(
                    "spawn.pursuer_spread.max",
                    format!("expected a distance in [min, {}) m, found {max}", w.min(h)),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid() {
        for name in PRESETS {
            for (stage, n) in [(1, 2), (2, 1), (2, 4)] {
                let c = ScenarioConfig::preset(name, stage, n).unwrap();
                assert_eq!(c.name, name);
            }
        }
    }

    #[test]
    fn simple_vortices_are_dangerous_and_table_i_are_not() {
        let s = ScenarioConfig::simple();
        for v in &s.vortices {
            assert!(v.peak_speed() > s.reward.safe_current && v.peak_speed() > s.core_current);
            let r = v.outer_radius_above(s.reward.safe_current);
            assert!((30.0..80.0).contains(&r), "danger radius {r}");
        }
        for v in &ScenarioConfig::table_i().vortices {
            assert!(v.peak_speed() < 0.01);
        }
    }

    #[test]
    fn unknown_keys_and_bad_values_are_refused() {
        let e = serde_json::from_str::<ScenarioConfig>(r#"{"dtt": 0.1}"#).unwrap_err().to_string();
        assert!(e.contains("unknown field `dtt`"), "{e}");
        let c = ScenarioConfig { dt: -1.0, ..ScenarioConfig::simple() };
        assert!(c.validate().unwrap_err().to_string().starts_with("dt:"));
        let mut c = ScenarioConfig::simple();
        c.obstacles[1].radius = 0.0;
        assert!(c.validate().unwrap_err().to_string().starts_with("obstacles[1]:"));
        let mut c = ScenarioConfig::simple();
        c.sonar.source_level_db = 20.0;
        assert!(c.validate().unwrap_err().to_string().starts_with("sonar:"));
        assert!(matches!(ScenarioConfig::preset("nope", 2, 1), Err(Error::UnknownScenario { .. })));
        assert!(ScenarioConfig::preset("simple", 3, 1).unwrap_err().to_string().starts_with("stage:"));
    }

    #[test]
    fn config_round_trips_through_json() {
        let c = ScenarioConfig::complex();
        let back: ScenarioConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(c, back);
    }
}
