# A longer training on fresh seeds (issue 13, the expert's mean reward). long-training.yaml ran
# quick.yaml's MAISAC for 4800 episodes instead of 3200 from the training seeds 0, 1 and 2: on
# seeds 0 and 1 it raised 7 of the 8 mean rewards on the evaluation games, on seed 2 it kept
# the same expert. Those seeds suggested the test, so they cannot be its evidence: here the
# same two trainings (`train`, quick.yaml's 3200 episodes, and `train-4800`) run from the
# training seeds 3 and 4, which no spec has trained from, everything else as quick.yaml; each
# expert is evaluated in 50 stage-2 games with 1 to 4 pursuers on the evaluation seeds (one
# summary a seed).
# The rule, written before the run: quick.yaml takes 4800 episodes if, with both seeds 3 and
# 4, the 4800-episode expert's mean reward on the selection games (model.json
# `selection.reward`) is higher than the 3200-episode one's (the same candidate, which gives
# the same reward, is not higher), and the cold main job stays within its 25 minutes with it.
# The evaluation games are reported beside it and do not decide.
# `mmots run experiments/studies/training-levers/long-training-fresh.yaml`, then `mmots outputs
# experiments/studies/training-levers/long-training-fresh.yaml`.
name: long-training-fresh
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
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-4800:
    kind: evaluate
    inputs: {scenario: scenario, model: train-4800}
    params: {episodes: 50, policy: expert, label: expert (4800 episodes), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-4800]
sweeps:
  seed: [3, 4]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-4800.params.pursuers: [1, 2, 3, 4]
