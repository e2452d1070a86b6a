# A barrier term in the distillation's fit (issue 13, criterion 2's mean). The distilled
# expert's mean with 4 pursuers is below 0 on seeds 0 and 1 over 1200 validation games a cell,
# from the 4-7 % of games in which a pursuer pays tens of collision penalty steps, most of
# them running along an obstacle or a wall inside its 15 m (docs/model.md, "Stage-2 training
# games that start far, ..." and "Wider students"). The fit is the squared error of the
# student's mean action to the filtered teacher's: it pulls an error towards a hazard and one
# away from it alike, and the student's errors near a hazard are what the costly games are
# made of. `barrier_weight: W` adds W times the squared distance by which the student's mean
# action leaves each of the filter's half-planes at that state (its barrier rows, the 4
# nearest the teacher's action, moved out where needed so that the teacher's action keeps
# them; docs/model.md, "A barrier term in the fit"). Variants: `distill-barrier10` and
# `distill-barrier100` (quick's distill otherwise, the expert's width and the near-teammate
# games included). Each distilled expert plays (its mean action, unfiltered) 200 stage-2
# games a cell with 1-4 pursuers, from the training seeds 0, 1 and 2 (quick.yaml's and
# quick-seeds.yaml's trainings and quick's distillation: from their caches), on a seventeenth
# set of validation games (`seed_offset: 20000000`).
# The rule, written before the run (distill-adopt.yaml's, and a second set, since the best of
# two variants on one set is chosen by that set's noise too): take the variant with the
# highest sum of the 12 cells' mean reward a game (3 seeds x 4 numbers of pursuers) if, paired
# game by game against quick's (`scripts/py experiments/studies/distillation/paired-diff.py
# experiments/studies/distillation/distill-barrier.yaml val17-quick val17-barrierW`), (a) the difference of the
# sums is at least 2 of its standard errors, (b) no seed's difference is below -2 of that
# seed's standard errors, and (c) no cell's capture rate falls by more than 0.05; it then
# plays an eighteenth set (`seed_offset: 21000000`, 200 games a cell, stages added after this
# run) against quick's, and quick.yaml's and quick-seeds.yaml's distill take its
# `barrier_weight` if (a)-(c) hold there too. Otherwise quick's distill stays. The evaluation
# seeds decide nothing.
# Result on the seventeenth set (summed means of the four cells, seeds 0 / 1 / 2): quick's
# -116 / +64 / +1 946 (sum +1 894); barrier10 +2 255 / +2 468 / +659 (+5 382, the highest);
# barrier100 +1 041 / +1 456 / +913 (+3 410). Paired against quick's: barrier10 +3 488 (SE
# 1 298, z 2.7), by seed +2 371 (SE 725) / +2 404 (SE 890) / -1 287 (SE 607, z -2.1);
# barrier100 +1 516 (SE 1 436, z 1.1). barrier10 passes (a), but seed 2's difference is below
# -2 standard errors (b) and seed 0's capture rate with 1 pursuer falls from 0.84 to 0.765 (c):
# **not adopted**, and the eighteenth set is not played for it. barrier100 captures in
# 0.59-0.90 (quick's 0.82-1.00). The term halves the collision penalty steps a game with 4
# pursuers on seeds 0 and 1 (4.8 to 2.0, 3.7 to 0.5 at weight 10) and doubles them on seed 2
# (2.2 to 4.7). 10 min 4 s.
# A second round, written after that result and before its run: weights 1 and 3
# (`distill-barrier1`, `distill-barrier3`), and quick's, on the eighteenth set
# (`seed_offset: 21000000`, 200 games a cell), by the same rule (a)-(c), and the variant that
# passes plays a nineteenth set (`seed_offset: 22000000`) to confirm it, as above.
# Result on the eighteenth set: quick's +1 208 / +1 084 / +2 136 (+4 428); barrier1 +1 344 /
# +2 337 / +1 794 (+5 475, the highest; its 12 cells all >= 0), paired +1 048 (SE 1 002, z
# 1.0); barrier3 +1 777 / +921 / +572 (+3 270), paired -1 156 (SE 1 505, z -0.8). Neither
# passes (a): **not adopted**, and quick's distill stays. Captures within 0.04 of quick's.
# 9 min 27 s.
# Rollouts for `scripts/py experiments/studies/distillation/worst-stretches.py` (deciding nothing): `far-quick-4`
# (distill-speed.yaml's instances) and `far-barrier10-4`, 100 games with 4 pursuers a seed on
# the rollout seeds. Stretches of 20 or more penalty steps, seeds 0 / 1 / 2: quick's 7 / 9 /
# 1, barrier10 3 / 2 / 5.
# `mmots run experiments/studies/distillation/distill-barrier.yaml`, then `mmots outputs experiments/studies/distillation/distill-barrier.yaml`.
name: distill-barrier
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
  distill-barrier10:
    like: distill
    params: {barrier_weight: 10}
  distill-barrier100:
    like: distill
    params: {barrier_weight: 100}
  distill-barrier1:
    like: distill
    params: {barrier_weight: 1}
  distill-barrier3:
    like: distill
    params: {barrier_weight: 3}
  val17-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 17), evader_policy: scripted, max_steps: 1000, seed_offset: 20000000}
  val17-barrier10:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier10}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 10 (validation 17), evader_policy: scripted, max_steps: 1000, seed_offset: 20000000}
  val17-barrier100:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier100}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 100 (validation 17), evader_policy: scripted, max_steps: 1000, seed_offset: 20000000}
  val18-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 18), evader_policy: scripted, max_steps: 1000, seed_offset: 21000000}
  val18-barrier1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier1}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 1 (validation 18), evader_policy: scripted, max_steps: 1000, seed_offset: 21000000}
  val18-barrier3:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier3}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 3 (validation 18), evader_policy: scripted, max_steps: 1000, seed_offset: 21000000}
  far-quick-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  far-barrier10-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill-barrier10}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [val17-quick, val17-barrier10, val17-barrier100, val18-quick, val18-barrier1, val18-barrier3]
sweeps:
  seed: [0, 1, 2]
  stages.val17-quick.params.pursuers: [1, 2, 3, 4]
  stages.val17-barrier10.params.pursuers: [1, 2, 3, 4]
  stages.val17-barrier100.params.pursuers: [1, 2, 3, 4]
  stages.val18-quick.params.pursuers: [1, 2, 3, 4]
  stages.val18-barrier1.params.pursuers: [1, 2, 3, 4]
  stages.val18-barrier3.params.pursuers: [1, 2, 3, 4]
