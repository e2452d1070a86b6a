# A longer training for the expert's mean reward (issue 13): quick.yaml's MAISAC picked as its
# expert the candidate of episode 3199, the last, on seed 0 (maisac version 9), so the training
# may not be done. Here the same training runs 4800 episodes instead of 3200 (`train-4800`:
# 1.5 times the environment steps and the updates), and 4800 episodes at utd 1/24 instead of
# 1/16 (`train-4800-utd`: 1.5 times the environment steps for the same updates), everything
# else as quick.yaml (`train` is quick.yaml's and quick-seeds.yaml's, from their cache), from
# the training seeds 0, 1 and 2; each expert is evaluated in 50 stage-2 games with 1 to 4
# pursuers on the evaluation seeds (one summary a seed). `train-4800` measures and does not
# adopt (its training is about 1.5 times as long). The rule for `train-4800-utd`, written
# after `train-4800`'s results and before its own run (the one that adopted shield penalty 10):
# the quick profile takes 4800 episodes at utd 1/24 if its expert's mean reward on the
# selection games (model.json `selection.reward`) is higher than quick's with all three seeds
# and the cold main job stays within its 25 minutes with it.
# `mmots run experiments/studies/training-levers/long-training.yaml`, then `mmots outputs
# experiments/studies/training-levers/long-training.yaml`.
name: long-training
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
  train-4800:
    kind: maisac
    inputs: {scenario: training-scenario, selection: scenario}
    params:
      episodes: 4800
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
  train-4800-utd:
    kind: maisac
    inputs: {scenario: training-scenario, selection: scenario}
    params:
      episodes: 4800
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.041666666666666664
      stage2_games: 2
      shaping: {safety: 400, safety_range: 30, current: 1000}
      shield: {penalty: 10}
      suboptimal_at: 0.05
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-4800:
    kind: evaluate
    inputs: {scenario: scenario, model: train-4800}
    params: {episodes: 50, policy: expert, label: expert (4800 episodes), evader_policy: scripted, max_steps: 1000}
  eval-4800-utd:
    kind: evaluate
    inputs: {scenario: scenario, model: train-4800-utd}
    params: {episodes: 50, policy: expert, label: expert (4800 episodes at utd 1/24), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-4800, eval-4800-utd]
sweeps:
  seed: [0, 1, 2]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-4800.params.pursuers: [1, 2, 3, 4]
  stages.eval-4800-utd.params.pursuers: [1, 2, 3, 4]
