# Where the quick expert's collision penalty steps come from, now that it is picked on 25
# games a cell (issue 13; margin.yaml's `causes-*` did the same for the 10-game expert): 40
# games of quick.yaml's expert with 2, 3 and 4 pursuers on the rollout seeds (not the
# evaluation's), whose penalty steps `scripts/py experiments/tools/penalty-causes.py DATA.parquet` sorts
# by what they were near. The training is quick.yaml's (the same key: from its cache). `mmots
# run experiments/studies/training-levers/causes-25.yaml`, then `mmots outputs experiments/studies/training-levers/causes-25.yaml` for the
# rollouts' files.
name: causes-25
seed: 0
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {observation: extended-vortex}}}
  training-scenario:
    kind: scenario
    params:
      base: simple
      overrides:
        observation: extended-vortex
        spawn: {min_separation: 40}
        reward: {w_approach: 20, w_collision: 0.1, w_vortex: 0.1}
  train:
    kind: maisac
    inputs: {scenario: training-scenario, selection: scenario}
    params:
      episodes: 3200
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.0625
      stage2_games: 2
      shaping: {safety: 400, safety_range: 30, current: 1000}
      shield: {penalty: 10}
      suboptimal_at: 0.05
      select: {every: 160, episodes: 25, pursuers: [1, 2, 3, 4], max_steps: 1000}
  causes:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 40, policy: expert, evader_policy: scripted, max_steps: 1000}
sweeps:
  stages.causes.params.pursuers: [2, 3, 4]
