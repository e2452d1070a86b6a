# Wider students in the distillation (issue 13, criterion 2's mean). docs/model.md,
# "Distilling the safety filter into the expert" and the sections after it: the distilled
# expert's mean with 4 pursuers is below 0 on seeds 0 and 1 over 1200 validation games a cell
# (`experiments/studies/distillation/pooled.py`), from the 4-7 % of games in which a pursuer pays tens of collision
# penalty steps, stalled or running along an obstacle or a wall inside its 15 m, in states
# where the filtered teacher keeps clear. Every lever so far kept the student the expert's own
# actor (hidden 64, two layers) and moved which games pay, not how many. The student has to
# hold the pursuit and the filter's corrections near every kind of hazard in 64 units; the
# filter's QP is a sharp function of the state. `student_hidden: H` fits fresh students of
# width H instead (seeded from the stage seed; the rest of quick's distill, the near-teammate
# games included). Variants: `distill-fresh64` (a fresh student of the expert's width: what
# starting afresh does alone), `distill-wide128` and `distill-wide256`. Each distilled expert
# plays (its mean action, unfiltered) 200 stage-2 games a cell with 1-4 pursuers, from the
# training seeds 0, 1 and 2 (quick.yaml's and quick-seeds.yaml's trainings and quick's
# distillation: from their caches), on a thirteenth set of validation games (`seed_offset:
# 16000000`).
# The rule, written before the run (distill-near.yaml's): take the variant with the highest
# sum of the 12 cells' mean reward a game (3 seeds x 4 numbers of pursuers), if (a) it is
# higher than quick's with each seed, (b) paired game by game (`python
# experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-student.yaml val13-quick val13-...`) the
# difference of the sums is at least 2 standard errors, and (c) no cell's capture rate falls
# by more than 0.05 against quick's; otherwise quick's distill stays. The evaluation seeds
# decide nothing.
# Result on the thirteenth set (summed means of the four cells, seeds 0 / 1 / 2): quick's
# -978 / +1 236 / +2 355 (sum +2 613); fresh64 -2 368 / -291 / -1 533 (-4 191); wide128 +815 /
# +1 113 / +355 (+2 282); wide256 +1 603 / +2 516 / +2 016 (+6 136, the highest). Paired
# against quick's: fresh64 -6 804 (SE 1 649, z -4.1), wide128 -330 (SE 1 363, z -0.2),
# wide256 +3 523 (SE 1 116, z 3.2). wide256's captures are within 0.04 of quick's, but its
# sum is lower with seed 2 (+2 016 against +2 355), so by (a) **it is not adopted** on this
# set. A distillation of width 256 took 449-462 s here (quick's 102-106 s), width 128
# 162-171 s, fresh 64 108-131 s (two at once). 25 min 11 s.
# A second look, written after that result and before its run: wide256 (the same instances,
# from the cache) and quick's play a fourteenth set of validation games (`val14-quick`,
# `val14-wide256`, `seed_offset: 17000000`, 200 games a cell), and quick's distill takes
# `student_hidden: 256` if wide256 passes the same rule (a)-(c) there against quick's
# (`scripts/py experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-student.yaml val14-quick
# val14-wide256`); otherwise quick's distill stays.
# Result on the fourteenth set: quick's +1 167 / +443 / +2 337 (+3 947), wide256 +1 903 /
# +2 218 / +1 193 (+5 314); paired +1 366 (SE 1 078, z 1.3). Lower with seed 2 again: **not
# adopted**; quick's distill stays. 3 min 59 s.
# `mmots run experiments/studies/distillation/distill-student.yaml`, then `mmots outputs experiments/studies/distillation/distill-student.yaml`.
name: distill-student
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
  distill-fresh64:
    like: distill
    params: {student_hidden: 64}
  distill-wide128:
    like: distill
    params: {student_hidden: 128}
  distill-wide256:
    like: distill
    params: {student_hidden: 256}
  val13-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 13), evader_policy: scripted, max_steps: 1000, seed_offset: 16000000}
  val13-fresh64:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-fresh64}
    params: {episodes: 200, policy: expert, label: expert distilled into a fresh student of width 64 (validation 13), evader_policy: scripted, max_steps: 1000, seed_offset: 16000000}
  val13-wide128:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-wide128}
    params: {episodes: 200, policy: expert, label: expert distilled into a fresh student of width 128 (validation 13), evader_policy: scripted, max_steps: 1000, seed_offset: 16000000}
  val13-wide256:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-wide256}
    params: {episodes: 200, policy: expert, label: expert distilled into a fresh student of width 256 (validation 13), evader_policy: scripted, max_steps: 1000, seed_offset: 16000000}
  val14-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 14), evader_policy: scripted, max_steps: 1000, seed_offset: 17000000}
  val14-wide256:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-wide256}
    params: {episodes: 200, policy: expert, label: expert distilled into a fresh student of width 256 (validation 14), evader_policy: scripted, max_steps: 1000, seed_offset: 17000000}
  summary:
    kind: summary
    inputs:
      evals: [val13-quick, val13-fresh64, val13-wide128, val13-wide256, val14-quick, val14-wide256]
sweeps:
  seed: [0, 1, 2]
  stages.val13-quick.params.pursuers: [1, 2, 3, 4]
  stages.val13-fresh64.params.pursuers: [1, 2, 3, 4]
  stages.val13-wide128.params.pursuers: [1, 2, 3, 4]
  stages.val13-wide256.params.pursuers: [1, 2, 3, 4]
  stages.val14-quick.params.pursuers: [1, 2, 3, 4]
  stages.val14-wide256.params.pursuers: [1, 2, 3, 4]
