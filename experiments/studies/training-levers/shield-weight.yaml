# The safety filter in training at a tenth of shield.yaml's weight (issue 13, docs/model.md "A
# safety filter in training"): shield.yaml's penalty of 100 stopped pursuit (capture 0.02-0.16)
# and its played filter let the learner pay more penalty steps once it played alone; here the
# learner pays 10 times the squared correction the CBF-QP would make (its normalised action
# space, where a full stop from full speed is 4), the game plays its own command. `train` is
# quick.yaml's (from its cache; seeds 1 and 2 from quick-seeds.yaml's). The expert's selection and the evaluations play the actor
# unfiltered; each expert in 50 stage-2 games with 1 to 4 pursuers on the evaluation seeds,
# from the training seeds 0, 1 and 2 (one summary each).
# `mmots run experiments/studies/training-levers/shield-weight.yaml`, then `mmots outputs experiments/studies/training-levers/shield-weight.yaml`.
name: shield-weight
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
  train-shield10:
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
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-shield10:
    kind: evaluate
    inputs: {scenario: scenario, model: train-shield10}
    params: {episodes: 50, policy: expert, label: expert (shield penalty 10), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-shield10]
sweeps:
  seed: [0, 1, 2]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-shield10.params.pursuers: [1, 2, 3, 4]
