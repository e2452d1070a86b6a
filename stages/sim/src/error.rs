//! The simulator's one error type.

/// Everything that can go wrong when configuring or stepping the simulator.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is out of range or inconsistent; `path` is the key path.
    #[error("{path}: {message}")]
    Config {
        /// Dotted key path of the offending value, e.g. `sonar.frequency_khz`.
        path: String,
        /// What was expected and what was found.
        message: String,
    },
    /// No scenario preset with that name.
    #[error("unknown scenario '{name}' (known: {known})")]
    UnknownScenario {
        /// The name asked for.
        name: String,
        /// Comma-separated list of the presets.
        known: String,
    },
    /// Random placement failed: the free space is too small for the spawn rules.
    #[error("could not place {what} after {tries} tries: the free space is too small for the spawn margins")]
    Spawn {
        /// What was being placed.
        what: String,
        /// How many candidates were drawn.
        tries: u32,
    },
    /// An action was not a finite number or the action vector had the wrong length.
    #[error("invalid action for agent {agent}: {message}")]
    Action {
        /// Agent index.
        agent: usize,
        /// What was wrong.
        message: String,
    },
    /// `step` was called before `reset` or after the episode ended.
    #[error("step called on an environment that is {0}; call reset first")]
    NotRunning(&'static str),
}

/// Result with the simulator's error.
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn config_err(path: impl Into<String>, message: impl Into<String>) -> Error {
    Error::Config { path: path.into(), message: message.into() }
}
