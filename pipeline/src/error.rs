//! The pipeline's one error type, grouped by cause.

use std::path::PathBuf;

/// Everything that can go wrong in the pipeline.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The spec is malformed; nothing has run and the store is untouched.
    #[error("{0}")]
    Spec(#[from] SpecError),
    /// File-system trouble, with the path.
    #[error("{path}: {cause}")]
    Io {
        /// The file or folder concerned.
        path: PathBuf,
        /// The cause (written into the message, and so not a `source`: a chain printed whole
        /// would say it twice).
        cause: std::io::Error,
    },
    /// A store entry, lockfile or manifest that cannot be read.
    #[error("{path}: {message}")]
    Corrupt {
        /// The file concerned.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A stage failed while running.
    #[error("stage {instance}: {message}")]
    Stage {
        /// The stage instance, e.g. `eval[pursuers=2]`.
        instance: String,
        /// What went wrong.
        message: String,
    },
    /// The run was interrupted (Ctrl-C); nothing partial was published.
    #[error("interrupted: {0} stage(s) did not finish; nothing partial was published")]
    Interrupted(usize),
    /// A data-set registry operation was refused.
    #[error("dataset {name}: {message}")]
    Dataset {
        /// Name (or name@version).
        name: String,
        /// Why.
        message: String,
    },
}

/// Result with the pipeline's error.
pub type Result<T> = std::result::Result<T, Error>;

/// A malformed spec: file, position where known, key path, and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}{}: {message}", location(file, *line, *column), if path.is_empty() { String::new() } else { format!(": {path}") })]
pub struct SpecError {
    /// The spec file.
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column, when known.
    pub column: Option<usize>,
    /// Dotted key path, e.g. `stages.eval.params.episodes`.
    pub path: String,
    /// What was expected and what was found.
    pub message: String,
}

fn location(file: &str, line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!("{file}:{l}:{c}"),
        (Some(l), None) => format!("{file}:{l}"),
        _ => file.to_string(),
    }
}

pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Error {
    let path = path.into();
    move |cause| Error::Io { path, cause }
}
