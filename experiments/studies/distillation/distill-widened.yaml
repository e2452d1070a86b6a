# A wider student that starts as the expert (issue 13, criterion 2's mean). In
# experiments/studies/distillation/distill-student.yaml fresh students of width 256 (`student_hidden: 256`) summed
# +6 136 against quick's +2 613 on the thirteenth validation set (paired z 3.2) and +1 366
# more on the fourteenth (z 1.3), higher with seeds 0 and 1 on both and lower with seed 2 on
# both, so not adopted; fresh students of the expert's width 64 summed far less than quick's
# (z -4.1): starting afresh costs, and the width more than pays it back on seeds 0 and 1.
# `student_init: widened` keeps both: the expert's actor widened to 256 units a layer, acting
# as the expert does until the fit moves it (Net2WiderNet with zero outgoing weights for the
# new units; docs/model.md). Variant: `distill-widened256` (quick's distill otherwise, the
# near-teammate games included). Each distilled expert plays (its mean action, unfiltered) 200
# stage-2 games a cell with 1-4 pursuers, from the training seeds 0, 1 and 2 (quick.yaml's and
# quick-seeds.yaml's trainings and quick's distillation: from their caches), on a fifteenth
# set of validation games (`seed_offset: 18000000`). `distill-wide256` (the same instances as
# distill-student.yaml's) plays them too and decides nothing.
# The rule, written before the run (distill-near.yaml's, for widened256 alone): quick's
# distill takes `student_hidden: 256, student_init: widened` if (a) the sum of widened256's 12
# cells' mean reward a game (3 seeds x 4 numbers of pursuers) is higher than quick's with each
# seed, (b) paired game by game (`scripts/py experiments/studies/distillation/paired-diff.py
# experiments/studies/distillation/distill-widened.yaml val15-quick val15-widened256`) the difference of the sums
# is at least 2 standard errors, and (c) no cell's capture rate falls by more than 0.05
# against quick's; otherwise quick's distill stays. The evaluation seeds decide nothing.
# Result (summed means of the four cells, seeds 0 / 1 / 2): quick's +319 / +1 198 / +2 220
# (sum +3 737); widened256 +1 567 / +2 503 / +1 076 (+5 146); paired +1 408 (SE 1 277, z 1.1).
# Higher with seeds 0 and 1, lower with seed 2, captures within 0.03 of quick's: **not
# adopted**; quick's distill stays. wide256 (deciding nothing) +1 788 / +2 443 / +1 270
# (+5 501), paired against quick's +1 764 (SE 1 070, z 1.6); widened256 against wide256 -355
# (SE 1 119). The widened students start from the expert's loss (round 0: 0.1334, as
# quick's) and end lower than the fresh ones (0.034-0.040 against 0.047-0.051); they took
# 429-514 s here, two at once. 18 min 54 s.
# `mmots run experiments/studies/distillation/distill-widened.yaml`, then `mmots outputs experiments/studies/distillation/distill-widened.yaml`.
name: distill-widened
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
  distill-wide256:
    like: distill
    params: {student_hidden: 256}
  distill-widened256:
    like: distill
    params: {student_hidden: 256, student_init: widened}
  val15-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 15), evader_policy: scripted, max_steps: 1000, seed_offset: 18000000}
  val15-widened256:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-widened256}
    params: {episodes: 200, policy: expert, label: expert distilled into its actor widened to 256 (validation 15), evader_policy: scripted, max_steps: 1000, seed_offset: 18000000}
  val15-wide256:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-wide256}
    params: {episodes: 200, policy: expert, label: expert distilled into a fresh student of width 256 (validation 15), evader_policy: scripted, max_steps: 1000, seed_offset: 18000000}
  summary:
    kind: summary
    inputs:
      evals: [val15-quick, val15-widened256, val15-wide256]
sweeps:
  seed: [0, 1, 2]
  stages.val15-quick.params.pursuers: [1, 2, 3, 4]
  stages.val15-widened256.params.pursuers: [1, 2, 3, 4]
  stages.val15-wide256.params.pursuers: [1, 2, 3, 4]
