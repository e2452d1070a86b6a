# Distillation games that start with the pursuers near each other (issue 13, criterion 2's
# mean). experiments/studies/distillation/causes-distilled.yaml found the distilled expert's remaining penalty
# steps mostly beside a teammate; in its worst game two pursuers chase side by side at 14-15 m
# for 85 steps (`pursuer_reward` pays 400 a step to each). The filtered teacher keeps their
# look-ahead points 20 m apart (15 m clearance + 1 m margin + 2 x 2 m look-ahead), but in
# quick's distillation games the pursuers start at least 30 m apart and meet in a few games
# only, so the set holds few rows where the teacher separates teammates. `near_teammates`
# adds E games a round, with each of 2, 3 and 4 pursuers, in which pursuer i > 0 starts 8-25 m
# from pursuer i - 1 (and at least 8 m from every pursuer before it; `spawn.pursuer_spread`).
# Variants on quick's distill (its other params, corrected rows 10 times): `distill-near10`
# (E = 10: 30 more games a round, 70 in all) and `distill-near20` (E = 20: 60 more, 100 in
# all). Each distilled expert plays (its mean action, unfiltered) 200 stage-2 games a cell
# with 1-4 pursuers, from the training seeds 0, 1 and 2 (quick.yaml's and quick-seeds.yaml's
# trainings: from their caches), on a seventh set of validation games (`seed_offset:
# 10000000`); quick's distill is the baseline (its key: from the cache).
# The rule, written before the run: take the variant with the highest sum of the 12 cells'
# mean reward a game (3 seeds x 4 numbers of pursuers), if (a) it is higher than quick's with
# each seed, (b) paired game by game (`scripts/py experiments/studies/distillation/paired-diff.py
# experiments/studies/distillation/distill-near.yaml val7-distilled val7-near...`) the difference of the sums is at
# least 2 standard errors, and (c) no cell's capture rate falls by more than 0.05 against
# quick's; otherwise quick's distill stays. The evaluation seeds decide nothing.
# Result (summed means of the four cells, seeds 0 / 1 / 2): quick's -2 499 / -1 484 / -906
# (sum -4 889); near10 -547 / +1 187 / +718 (+1 359); near20 +6 / +87 / +1 824 (+1 917, the
# highest). near20 is higher than quick's with each seed; paired, +6 806 with a standard error
# of 2 104 (z 3.2; near10 +6 248, z 3.0); its capture rates are within 0.01 below quick's at
# worst (0.83-1.00 against 0.84-1.00). So **near20 is adopted**: quick.yaml and
# quick-seeds.yaml take `near_teammates: {episodes: 20, min: 8, max: 25}`. Collision penalty
# steps a game, summed over the four cells: quick's 11.7 / 11.4 / 9.0, near10 9.6 / 5.3 / 4.3,
# near20 8.4 / 8.1 / 3.6 (vortex steps 3.3 / 1.2 / 1.9 against 0.2 / 0.6 / 0.5). IQM 909-923
# and no contact end a game above 0.005 with any.
# The fit is harder: its loss after the last round is 0.072-0.074 against 0.015 (`distill.csv`),
# and a distillation takes 102-106 s here against 43-44 s (two at once). 7 min 36 s in all.
# `mmots run experiments/studies/distillation/distill-near.yaml`, then `mmots outputs experiments/studies/distillation/distill-near.yaml`.
name: distill-near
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
    params: {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10}
  distill-near10:
    like: distill
    params: {near_teammates: {episodes: 10, min: 8, max: 25}}
  distill-near20:
    like: distill
    params: {near_teammates: {episodes: 20, min: 8, max: 25}}
  val7-distilled:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 7), evader_policy: scripted, max_steps: 1000, seed_offset: 10000000}
  val7-near10:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-near10}
    params: {episodes: 200, policy: expert, label: expert distilled with 10 near-teammate games (validation 7), evader_policy: scripted, max_steps: 1000, seed_offset: 10000000}
  val7-near20:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-near20}
    params: {episodes: 200, policy: expert, label: expert distilled with 20 near-teammate games (validation 7), evader_policy: scripted, max_steps: 1000, seed_offset: 10000000}
  summary:
    kind: summary
    inputs:
      evals: [val7-distilled, val7-near10, val7-near20]
sweeps:
  seed: [0, 1, 2]
  stages.val7-distilled.params.pursuers: [1, 2, 3, 4]
  stages.val7-near10.params.pursuers: [1, 2, 3, 4]
  stages.val7-near20.params.pursuers: [1, 2, 3, 4]
