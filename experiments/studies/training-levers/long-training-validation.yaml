# A longer training, judged on validation games (issue 13, the expert's mean reward).
# long-training.yaml (seeds 0-2) and long-training-fresh.yaml (seeds 3, 4) ran quick.yaml's
# MAISAC for 4800 episodes instead of 3200. The first 3200 episodes of the longer training are
# quick's, so its candidates include quick's and its selection reward can only rise or stay:
# on 2 of the 5 seeds it kept quick's expert, on the other 3 it raised 11 of their 12 mean
# rewards on the evaluation games. long-training-fresh's rule (a higher selection reward with
# both seeds) failed on a tie. Here the same two trainings run from the training seeds 5 and
# 6, which no spec has trained from, and each expert plays 50 stage-2 games a cell with 1 to 4
# pursuers on the validation games (the selection seeds, `seed_offset: 2000000`), not the
# evaluation's.
# The rule, written before the run: quick.yaml takes 4800 episodes if, on the validation
# games, the 4800-episode expert's mean reward summed over the four cells is higher than the
# 3200-episode one's with at least one of the seeds 5 and 6 and lower with neither (the same
# expert gives the same games: equal), and the cold main job stays within its 25 minutes.
# `mmots run experiments/studies/training-levers/long-training-validation.yaml`, then `mmots outputs
# experiments/studies/training-levers/long-training-validation.yaml`.
name: long-training-validation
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
    params: {episodes: 50, policy: expert, label: expert (validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  eval-4800:
    kind: evaluate
    inputs: {scenario: scenario, model: train-4800}
    params: {episodes: 50, policy: expert, label: expert (4800 episodes; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-4800]
sweeps:
  seed: [5, 6]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-4800.params.pursuers: [1, 2, 3, 4]
