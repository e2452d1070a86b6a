# A larger selection set for the expert (issue 13, the expert's mean reward). quick.yaml's
# MAISAC picks its expert among the checkpoints of every 160th episode by the mean reward of 10
# stage-2 games with each of 1 to 4 pursuers (`select.episodes: 10`). On every seed measured
# so far a few costly games make the expert's mean negative while its IQM is above +900
# (docs/results.md, docs/model.md), and the best of 20 candidates on 40 games is partly the
# luck of those games. Here quick's
# training (`train`) and the same with 25 games a cell (`train-select25`; the cold main job has
# about 10 minutes free for its extra games) run from the training seeds 7 and 8, which no
# spec has trained from, and each expert plays 50 stage-2 games a cell with 1 to 4 pursuers on
# validation games that neither selection played: `seed_offset: 3000000` (the selection plays
# episode i at seed S + 2000000 + i, the evaluation at S + 1000000 + i).
# The rule, written before the run: quick.yaml takes `select.episodes: 25` if, on these
# validation games, the expert's mean reward summed over the four cells is higher than quick's
# with at least one of the seeds and lower with neither (the same candidate gives the same
# games: equal), and the cold main job stays within its 25 minutes with it.
# `mmots run experiments/studies/training-levers/selection-size.yaml`, then `mmots outputs experiments/studies/training-levers/selection-size.yaml`.
name: selection-size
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
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-select25:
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
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, label: expert (validation 3M), evader_policy: scripted, max_steps: 1000, seed_offset: 3000000}
  eval-select25:
    kind: evaluate
    inputs: {scenario: scenario, model: train-select25}
    params: {episodes: 50, policy: expert, label: expert (selection of 25 a cell; validation 3M), evader_policy: scripted, max_steps: 1000, seed_offset: 3000000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-select25]
sweeps:
  seed: [7, 8]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-select25.params.pursuers: [1, 2, 3, 4]
