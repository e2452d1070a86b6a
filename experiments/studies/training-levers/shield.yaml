# A safety filter in training (issue 13, docs/model.md "A safety filter in training"): the
# quick profile's MAISAC (`train`, as quick.yaml has it) beside the same training with the
# CBF-QP filter of the evaluations (`filter: true`'s settings) watching every pursuer's command
# (`shield`): the learner pays 100 times the squared correction the filter would make (in its
# normalised action space, where a full stop from full speed is 4) on top of its training
# reward, and in `train-shield-x` the training games also play the filtered command. The
# expert's selection and the evaluations play the actor unfiltered (its mean action), so what
# is measured is whether the learner has learned to need no correction. Each expert is
# evaluated in 50 stage-2 games with 1 to 4 pursuers on the evaluation seeds. `mmots run
# experiments/studies/training-levers/shield.yaml`, then `mmots outputs experiments/studies/training-levers/shield.yaml`.
name: shield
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
  train-shield:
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
      shield: {penalty: 100}
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-shield-x:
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
      shield: {penalty: 100, execute: true}
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-shield:
    kind: evaluate
    inputs: {scenario: scenario, model: train-shield}
    params: {episodes: 50, policy: expert, label: expert (shield penalty 100), evader_policy: scripted, max_steps: 1000}
  eval-shield-x:
    kind: evaluate
    inputs: {scenario: scenario, model: train-shield-x}
    params: {episodes: 50, policy: expert, label: expert (shield penalty 100 played), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-shield, eval-shield-x]
sweeps:
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-shield.params.pursuers: [1, 2, 3, 4]
  stages.eval-shield-x.params.pursuers: [1, 2, 3, 4]
