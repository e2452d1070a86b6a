# A small MAISAC training with the quick profile's kind of settings (games side by side,
# stage-2 games, shaping, a selection), for the checkpoint tests (tests/learning.rs,
# tests/slurm.rs).
name: ck
seed: 3
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {spawn: {min_separation: 40}}}}
  train:
    kind: maisac
    inputs: {scenario: scenario, selection: scenario}
    params: {episodes: 48, max_steps: 80, hidden: 16, batch: 16, warmup: 40, replay: 1000, games: 3, utd: 0.5,
      learn_evaders: false, stage2_games: 1, shaping: {safety: 400},
      select: {episodes: 1, pursuers: [2], every: 12, max_steps: 60}}
