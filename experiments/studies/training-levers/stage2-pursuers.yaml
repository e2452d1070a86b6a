# Stage-2 training games of 4 pursuers (issue 13, docs/model.md "Training levers"): quick.yaml's
# training plays 2 of its 8 games in stage 2 with the 2 pursuers it trains, while the
# evaluations play 1 to 4 pursuers, pursuer k driven by trained pursuer k mod 2. So pursuers 0
# and 2, which share an actor, never meet in training, and the expert's penalty steps grow with
# the number of pursuers (seed 0: 0.0 / 6.6 / 10.1 / 11.6 collision steps a game with 1-4).
# Here the two stage-2 games hold 4 pursuers, pursuer k driven by trained pursuer k mod 2 and its
# transitions in that pursuer's buffer (`stage2_pursuers: 4`), everything else as quick.yaml
# (`train` is quick.yaml's and quick-seeds.yaml's, from their cache), from the training seeds
# 0, 1 and 2; each expert is evaluated in 50 stage-2 games with 1 to 4 pursuers on the
# evaluation seeds (one summary a seed).
# The rule, written before the run (the one that adopted shield penalty 10 and refused 30): the
# quick profile takes `stage2_pursuers: 4` if its expert's mean reward on the selection games
# (model.json `selection.reward`, the held-out games the expert was picked on) is higher than
# quick's with all three seeds. The evaluation is reported beside it and does not decide.
# `mmots run experiments/studies/training-levers/stage2-pursuers.yaml`, then `mmots outputs experiments/studies/training-levers/stage2-pursuers.yaml`.
name: stage2-pursuers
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
  train-stage2x4p:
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
      stage2_pursuers: 4
      shield: {penalty: 10}
      suboptimal_at: 0.05
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-stage2x4p:
    kind: evaluate
    inputs: {scenario: scenario, model: train-stage2x4p}
    params: {episodes: 50, policy: expert, label: expert (stage-2 games of 4 pursuers), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-stage2x4p]
sweeps:
  seed: [0, 1, 2]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-stage2x4p.params.pursuers: [1, 2, 3, 4]
