# A margin on eq 18's safe distance in the training game (issue 13, docs/model.md "Training
# levers", "A margin on the safe distance"): the quick profile's MAISAC (`train`, as
# quick.yaml has it) beside the same training with the training game's l_min at 20 m and
# 25 m instead of Table I's 15 m. The evaluation game, the expert's selection, the data sets
# and every evaluation keep 15 m. Each expert is evaluated in 50 stage-2 games with 1 to 4
# pursuers on the evaluation seeds. `causes-*`: 40 games of the quick expert and of the 20 m one
# with 3 and 4 pursuers on the rollout seeds (not the evaluation's), whose penalty steps
# `scripts/py experiments/tools/penalty-causes.py DATA.parquet` sorts by what they were near. About 11
# minutes a training with two at once in the reproducible mode. `mmots run
# experiments/studies/training-levers/margin.yaml`, then `mmots outputs experiments/studies/training-levers/margin.yaml` for the summary and the
# rollouts' files.
name: margin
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
  ts-margin20:
    kind: scenario
    params:
      base: simple
      overrides:
        observation: extended-vortex
        spawn: {min_separation: 40}
        reward: {w_approach: 20, w_collision: 0.1, w_vortex: 0.1, safe_distance: 20}
  ts-margin25:
    kind: scenario
    params:
      base: simple
      overrides:
        observation: extended-vortex
        spawn: {min_separation: 40}
        reward: {w_approach: 20, w_collision: 0.1, w_vortex: 0.1, safe_distance: 25}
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
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-margin20:
    kind: maisac
    inputs: {scenario: ts-margin20, selection: scenario}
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
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-margin25:
    kind: maisac
    inputs: {scenario: ts-margin25, selection: scenario}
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
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-margin20:
    kind: evaluate
    inputs: {scenario: scenario, model: train-margin20}
    params: {episodes: 50, policy: expert, label: expert (training l_min 20 m), evader_policy: scripted, max_steps: 1000}
  eval-margin25:
    kind: evaluate
    inputs: {scenario: scenario, model: train-margin25}
    params: {episodes: 50, policy: expert, label: expert (training l_min 25 m), evader_policy: scripted, max_steps: 1000}
  causes-expert-3:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 40, policy: expert, evader_policy: scripted, pursuers: 3, max_steps: 1000}
  causes-expert-4:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 40, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  causes-margin20-3:
    kind: rollout
    inputs: {scenario: scenario, model: train-margin20}
    params: {episodes: 40, policy: expert, evader_policy: scripted, pursuers: 3, max_steps: 1000}
  causes-margin20-4:
    kind: rollout
    inputs: {scenario: scenario, model: train-margin20}
    params: {episodes: 40, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-margin20, eval-margin25]
sweeps:
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-margin20.params.pursuers: [1, 2, 3, 4]
  stages.eval-margin25.params.pursuers: [1, 2, 3, 4]
