# Training games that start near hazards (issue 13, docs/model.md "Training levers"): the
# expert's mean reward stays negative because of a few games a cell in which a pursuer stays
# within 15 m of an obstacle, a wall or a teammate, or in fast current, for 50-390 steps
# (docs/results.md). Every training game spawns its vehicles at least 20 m from walls and
# obstacles and 10 m beyond a vortex's danger region, so the learner rarely starts where it
# must get out of a hazard. Here the training scenario spawns them 8 m from walls and
# obstacles and at the danger region's edge (`spawn: {obstacle_margin: 8, wall_margin: 8,
# vortex_margin: 0}`; a vehicle may start inside eq 18's 15 m), everything else as quick.yaml
# (`train` is quick.yaml's and quick-seeds.yaml's, from their cache), from the training seeds
# 0, 1 and 2; the selection, data sets and evaluations keep the default spawns. Each expert is
# evaluated in 50 stage-2 games with 1 to 4 pursuers on the evaluation seeds (one summary a
# seed).
# The rule, written before the run (the one that adopted shield penalty 10 and refused 30): the
# quick profile takes these spawns if its expert's mean reward on the selection games
# (model.json `selection.reward`, the held-out games the expert was picked on) is higher than
# quick's with all three seeds. The evaluation is reported beside it and does not decide.
# `mmots run experiments/studies/training-levers/spawn-near.yaml`, then `mmots outputs experiments/studies/training-levers/spawn-near.yaml`.
name: spawn-near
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
  training-scenario-near:
    kind: scenario
    params:
      base: simple
      overrides:
        observation: extended-vortex
        spawn: {min_separation: 40, obstacle_margin: 8, wall_margin: 8, vortex_margin: 0}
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
  train-near:
    kind: maisac
    inputs: {scenario: training-scenario-near, selection: scenario}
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
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-near:
    kind: evaluate
    inputs: {scenario: scenario, model: train-near}
    params: {episodes: 50, policy: expert, label: expert (spawns near hazards), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-near]
sweeps:
  seed: [0, 1, 2]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-near.params.pursuers: [1, 2, 3, 4]
