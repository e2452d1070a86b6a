# The weighted distillation against the unweighted one on 200 games a cell (issue 13,
# criterion 2's mean), to decide nothing. experiments/studies/distillation/distill-weight.yaml's rule adopted
# `corrected_weight: 10` on 50 games a cell; on the evaluation seeds the two were even (the
# sums of seeds 0-2: -5 094 against -5 028), and the unweighted expert's sum moved by about
# 2 000 from one 50-game validation set to the next. Here both are played (their mean action,
# unfiltered) in 200 stage-2 games a cell with 1-4 pursuers, from the training seeds 0, 1 and
# 2, on a sixth set of validation games (`seed_offset: 9000000`), with the same trainings and
# distillations (distill-weight.yaml's keys: from its cache). 200 games halve the standard
# error of a cell's mean against 50.
# Result (summed means of the four cells, seeds 0 / 1 / 2): unweighted -1 424 / -1 810 / -189
# (sum -3 424), weighted -1 030 / -1 066 / +1 743 (sum -353): higher with each seed, and in
# 9 of the 12 cells. Paired game by game (the same seeds), the difference of the sums is
# +3 071 with a standard error of 1 881 (z 1.6): in the weighting's favour, but not beyond
# doubt at 200 games a cell (`scripts/py experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-power.yaml
# val6-distilled val6-distilled-w10`). Means >= 0: 7 of 12 cells weighted, 4 unweighted; capture rates
# within 0.04 in every cell. Collision penalty steps a game, summed over the four cells:
# 8.5 / 9.0 / 2.6 weighted against 9.6 / 9.7 / 7.1.
# `mmots run experiments/studies/distillation/distill-power.yaml`, then `mmots outputs experiments/studies/distillation/distill-power.yaml`.
name: distill-power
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
      select: {every: 160, episodes: 25, pursuers: [1, 2, 3, 4], max_steps: 1000}
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params: {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003}
  distill-w10:
    like: distill
    params: {corrected_weight: 10}
  val6-distilled:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 6), evader_policy: scripted, max_steps: 1000, seed_offset: 9000000}
  val6-distilled-w10:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-w10}
    params: {episodes: 200, policy: expert, label: expert distilled with corrected rows 10 times (validation 6), evader_policy: scripted, max_steps: 1000, seed_offset: 9000000}
  summary:
    kind: summary
    inputs:
      evals: [val6-distilled, val6-distilled-w10]
sweeps:
  seed: [0, 1, 2]
  stages.val6-distilled.params.pursuers: [1, 2, 3, 4]
  stages.val6-distilled-w10.params.pursuers: [1, 2, 3, 4]
