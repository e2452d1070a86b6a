# A stronger training shield for the expert's mean reward (issue 13, docs/model.md "A safety
# filter in training"): quick.yaml's training pays 10 times the squared correction the CBF-QP
# would make to each command (`shield: {penalty: 10}`), which cut the penalty steps and lifted
# the IQM above +500 in 11 of 12 cells (three seeds, 1-4 pursuers), but left the mean reward
# negative in 9 of 12: a few games a cell pay tens of penalty steps. Here the penalty is 30,
# everything else as quick.yaml (`train` is quick.yaml's and quick-seeds.yaml's, from their
# cache), from the training seeds 0, 1 and 2; each expert is evaluated in 50 stage-2 games
# with 1 to 4 pursuers on the evaluation seeds (one summary a seed).
# The rule, written before the run (the one that adopted penalty 10): the quick profile takes
# penalty 30 if its expert's mean reward on the selection games (model.json `selection.reward`,
# the held-out games the expert was picked on) is higher than quick's with all three seeds.
# The evaluation is reported beside it and does not decide.
# `mmots run experiments/studies/training-levers/shield-30.yaml`, then `mmots outputs experiments/studies/training-levers/shield-30.yaml`.
name: shield-30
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
  train-shield30:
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
      shield: {penalty: 30}
      suboptimal_at: 0.05
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-shield30:
    kind: evaluate
    inputs: {scenario: scenario, model: train-shield30}
    params: {episodes: 50, policy: expert, label: expert (shield penalty 30), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-shield30]
sweeps:
  seed: [0, 1, 2]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-shield30.params.pursuers: [1, 2, 3, 4]
