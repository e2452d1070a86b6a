//! Helpers of more than one test binary.

use std::path::Path;

/// The training spec of the checkpoint tests.
pub const RESUMABLE: &str = include_str!("../data/resumable.yaml");

/// Episodes the latest complete checkpoint in the store `store` holds (0: none).
pub fn checkpointed_episodes(store: &Path) -> u32 {
    let Ok(keys) = std::fs::read_dir(store.join("checkpoints")) else { return 0 };
    keys.flatten()
        .filter_map(|k| std::fs::read_to_string(k.path().join("state/complete")).ok())
        .filter_map(|t| t.split_whitespace().next()?.parse().ok())
        .max()
        .unwrap_or(0)
}
