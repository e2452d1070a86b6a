# A scripted teacher for far pursuers (issue 13, criterion 2's mean). docs/model.md, "Stage-2
# training games that start far, and why a far pursuer slows": in 200 games with 4 pursuers,
# 191 of the distilled expert's 317 penalty steps were paid 250-350 m from the evader, by
# pursuers that slow to 0.4-1 m/s without turning and drift into an obstacle's or a wall's
# 15 m; `experiments/studies/distillation/far-probe.py` puts it on the nearest vortex's danger region ahead (with
# those 3 entries set to their mean near the evader, 84 % of the slow far rows are fast).
# The undistilled expert does the same, and the filtered teacher inherits it. The scripted
# pursuer steers round the vortices' and obstacles' keep-out rings (docs/model.md, "Scripted
# policies"). `far_teacher: {distance: D}` makes it, filtered as the expert is, the teacher of
# every pursuer step farther than D from the evader; within D the expert teaches, as before.
# Variants on quick's distill (its other params, the near-teammate games included):
# `distill-far150` (D = 150 m) and `distill-far250` (D = 250 m). Each distilled expert plays
# (its mean action, unfiltered) 200 stage-2 games a cell with 1-4 pursuers, from the training
# seeds 0, 1 and 2 (quick.yaml's and quick-seeds.yaml's trainings and quick's distillation:
# from their caches), on an eleventh set of validation games (`seed_offset: 14000000`).
# The rule, written before the run (distill-near.yaml's): take the variant with the highest
# sum of the 12 cells' mean reward a game (3 seeds x 4 numbers of pursuers), if (a) it is
# higher than quick's with each seed, (b) paired game by game (`python
# experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-far.yaml val11-quick val11-far...`) the
# difference of the sums is at least 2 standard errors, and (c) no cell's capture rate falls
# by more than 0.05 against quick's; otherwise quick's distill stays. The evaluation seeds
# decide nothing.
# Result (summed means of the four cells, seeds 0 / 1 / 2): quick's +790 / +1 886 / +2 296
# (sum +4 973); far150 -5 798 / -344 / +518 (-5 624); far250 +498 / +1 211 / +1 991 (+3 699,
# the higher). Paired against quick's: far150 -10 597 (SE 1 895, z -5.6), far250 -1 273 (SE
# 1 185, z -1.1). far150's capture rates fell by 0.06-0.14 in 6 of 12 cells and its collision
# steps a game rose (sum of cells 22.5 / 8.9 / 7.0 against 6.4 / 4.1 / 3.0); far250 is within
# 0.02 of quick's captures, with 5.9 / 4.5 / 3.7 collision steps. So **neither is adopted**:
# quick's distill stays. The scripted teacher taught 59-61 % of the pursuer steps beyond 150 m
# and 14-16 % beyond 250 m (`far_share` of each `model.json`). On this set quick's distilled
# expert has a mean >= 0 in 11 of the 12 cells (seed 0 with 4 pursuers: -594). 9 min 01 s.
# `mmots run experiments/studies/distillation/distill-far.yaml`, then `mmots outputs experiments/studies/distillation/distill-far.yaml`.
name: distill-far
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
  distill-far150:
    like: distill
    params: {far_teacher: {distance: 150}}
  distill-far250:
    like: distill
    params: {far_teacher: {distance: 250}}
  val11-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 11), evader_policy: scripted, max_steps: 1000, seed_offset: 14000000}
  val11-far150:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-far150}
    params: {episodes: 200, policy: expert, label: expert distilled with a scripted teacher beyond 150 m (validation 11), evader_policy: scripted, max_steps: 1000, seed_offset: 14000000}
  val11-far250:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-far250}
    params: {episodes: 200, policy: expert, label: expert distilled with a scripted teacher beyond 250 m (validation 11), evader_policy: scripted, max_steps: 1000, seed_offset: 14000000}
  summary:
    kind: summary
    inputs:
      evals: [val11-quick, val11-far150, val11-far250]
sweeps:
  seed: [0, 1, 2]
  stages.val11-quick.params.pursuers: [1, 2, 3, 4]
  stages.val11-far150.params.pursuers: [1, 2, 3, 4]
  stages.val11-far250.params.pursuers: [1, 2, 3, 4]
