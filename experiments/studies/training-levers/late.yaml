# A last phase with heavier penalties (issue 13, docs/model.md "Training levers", "A last
# phase with heavier penalties"): the quick profile's MAISAC (`train`, as quick.yaml has it)
# beside the same training whose last quarter (episodes 2400-3199) counts eq 22's penalties at
# 5x and 10x the training game's weight (delta_C = delta_T = 0.5 and 1.0, Table I's, against
# the approach term's 20x): the training game pays 8 approach steps for one penalty step, the
# evaluation game 16 000, and the expert's worst games hug an obstacle for tens of penalty
# steps to save a detour. Each expert is evaluated in 50 stage-2 games with 1 to 4 pursuers on
# the evaluation seeds. About 12 minutes with the two trainings at once in the reproducible
# mode. `mmots run experiments/studies/training-levers/late.yaml`, then `mmots outputs experiments/studies/training-levers/late.yaml`.
name: late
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
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-late5:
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
      shaping: {safety: 400, safety_range: 30, current: 1000, penalty_late: 5, penalty_late_from: 2400}
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-late10:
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
      shaping: {safety: 400, safety_range: 30, current: 1000, penalty_late: 10, penalty_late_from: 2400}
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-late5:
    kind: evaluate
    inputs: {scenario: scenario, model: train-late5}
    params: {episodes: 50, policy: expert, label: expert (penalties 5x from episode 2400), evader_policy: scripted, max_steps: 1000}
  eval-late10:
    kind: evaluate
    inputs: {scenario: scenario, model: train-late10}
    params: {episodes: 50, policy: expert, label: expert (penalties 10x from episode 2400), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-late5, eval-late10]
sweeps:
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-late5.params.pursuers: [1, 2, 3, 4]
  stages.eval-late10.params.pursuers: [1, 2, 3, 4]
