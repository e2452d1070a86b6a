# Longer fits for the distilled expert (issue 13, criterion 2's mean). With the near-teammate
# games of experiments/studies/distillation/distill-near.yaml (adopted) the student fits its set less well: the
# squared error after the last round is 0.072-0.074 against 0.015 without them
# (`distill.csv`), and the fit takes the same 3000 steps of batch 256 a round on a set of
# 1.2-1.4 million rows, about half an epoch. So the student may be short of steps, not of
# games. Variants on quick's distill (corrected rows 10 times, 20 near-teammate games a round):
# `distill-fit6k` (6000 steps a round) and `distill-fit12k` (12 000). Each distilled expert
# plays (its mean action, unfiltered) 200 stage-2 games a cell with 1-4 pursuers, from the
# training seeds 0, 1 and 2 (quick.yaml's and quick-seeds.yaml's trainings: from their
# caches), on an eighth set of validation games (`seed_offset: 11000000`); quick's distill is
# the baseline (its key: from the cache).
# The rule, written before the run (distill-near.yaml's): take the variant with the highest
# sum of the 12 cells' mean reward a game, if (a) it is higher than quick's with each seed,
# (b) paired game by game (`scripts/py experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-fit.yaml
# val8-distilled val8-fit...`) the difference of the sums is at least 2 standard errors, and
# (c) no cell's capture rate falls by more than 0.05 against quick's; otherwise quick's
# distill stays. The evaluation seeds decide nothing.
# Result (summed means of the four cells, seeds 0 / 1 / 2): quick's +154 / +1 232 / +2 542
# (sum +3 928); fit6k +1 045 / +1 915 / +1 601 (+4 560, the highest); fit12k +59 / -347 /
# +1 755 (+1 466). fit6k is below quick's with seed 2, and paired it is +633 with a standard
# error of 1 235 (z 0.5; fit12k -2 461, z -1.8): **neither is adopted**, quick's distill
# stays. The longer fits do lower the loss after the last round (0.064-0.072 with 6000 steps,
# 0.056-0.060 with 12 000, against 0.072-0.074), so the student's fit is not what holds the
# games back. Captures within 0.02 of quick's everywhere. A distillation took 264-348 s
# (6000) and 499-622 s (12 000) here, beside CI. 27 min 12 s in all.
# `mmots run experiments/studies/distillation/distill-fit.yaml`, then `mmots outputs experiments/studies/distillation/distill-fit.yaml`.
name: distill-fit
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
    params:
      {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}}
  distill-fit6k:
    like: distill
    params: {steps: 6000}
  distill-fit12k:
    like: distill
    params: {steps: 12000}
  val8-distilled:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 8), evader_policy: scripted, max_steps: 1000, seed_offset: 11000000}
  val8-fit6k:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-fit6k}
    params: {episodes: 200, policy: expert, label: expert distilled with 6000 fit steps a round (validation 8), evader_policy: scripted, max_steps: 1000, seed_offset: 11000000}
  val8-fit12k:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-fit12k}
    params: {episodes: 200, policy: expert, label: expert distilled with 12000 fit steps a round (validation 8), evader_policy: scripted, max_steps: 1000, seed_offset: 11000000}
  summary:
    kind: summary
    inputs:
      evals: [val8-distilled, val8-fit6k, val8-fit12k]
sweeps:
  seed: [0, 1, 2]
  stages.val8-distilled.params.pursuers: [1, 2, 3, 4]
  stages.val8-fit6k.params.pursuers: [1, 2, 3, 4]
  stages.val8-fit12k.params.pursuers: [1, 2, 3, 4]
