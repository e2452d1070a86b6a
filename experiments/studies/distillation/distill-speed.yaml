# A floor on the far pursuers' speed in the distillation's teacher (issue 13, criterion 2's
# mean). docs/model.md, "Stage-2 training games that start far, why a far pursuer slows, and a
# scripted teacher for it": with 4 pursuers most of the distilled expert's penalty steps are
# paid 250-350 m from the evader by pursuers that slow to 0.4-1 m/s, without turning, before a
# vortex's danger region, and drift into an obstacle's or a wall's 15 m. A scripted teacher
# beyond 150 or 250 m (experiments/studies/distillation/distill-far.yaml) took the expert's steering away and was
# not adopted. Here the expert keeps its steering: `far_speed: {distance: D, min: 2.0}` raises
# the teacher's speed command of a pursuer farther than D from the evader to at least 2 m/s
# (the stage-2 evader's speed) before the filter, which keeps clear of the danger regions and
# the obstacles, so that the teacher goes round where the expert stalls. Within D the teacher
# is the filtered expert, as before. Variants on quick's distill (its other params, the
# near-teammate games included): `distill-speed100` (D = 100 m) and `distill-speed200`
# (D = 200 m). Each distilled expert plays (its mean action, unfiltered) 200 stage-2 games a
# cell with 1-4 pursuers, from the training seeds 0, 1 and 2 (quick.yaml's and
# quick-seeds.yaml's trainings and quick's distillation: from their caches), on a twelfth set
# of validation games (`seed_offset: 15000000`).
# The rule, written before the run (distill-near.yaml's): take the variant with the highest
# sum of the 12 cells' mean reward a game (3 seeds x 4 numbers of pursuers), if (a) it is
# higher than quick's with each seed, (b) paired game by game (`python
# experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-speed.yaml val12-quick val12-speed...`) the
# difference of the sums is at least 2 standard errors, and (c) no cell's capture rate falls
# by more than 0.05 against quick's; otherwise quick's distill stays. The evaluation seeds
# decide nothing.
# Result (summed means of the four cells, seeds 0 / 1 / 2): quick's -185 / -141 / +1 223
# (sum +897); speed100 +676 / -745 / +283 (+213); speed200 +747 / -1 378 / +339 (-292).
# Paired against quick's: speed100 -684 (SE 1 549, z -0.4), speed200 -1 189 (SE 1 505,
# z -0.8). Both are higher with seed 0 and lower with seeds 1 and 2, captures within 0.04 of
# quick's. So **neither is adopted**: quick's distill stays. The floor raised 14-19 % of the
# teacher's pursuer steps beyond 100 m and 5-9 % beyond 200 m (`floored_share` of each
# `model.json`). On this set quick's distilled expert has a mean >= 0 in 7 of the 12 cells.
# 8 min 58 s. Added after the result (they decide nothing; 19 s): `far-quick-4` (the same
# instances as experiments/studies/distillation/stage2-far.yaml's), `far-speed100-4` and `far-speed200-4`, 100
# games with 4 pursuers a seed on the rollout seeds, for `scripts/py experiments/studies/distillation/far-pursuers.py`:
# the floor removes the far stalls (rows 300-350 m from the evader below 1.2 m/s: 0.124 /
# 0.167 / 0.118 with quick's, 0.009 / 0.046 / 0.004 with speed100, 0.063 / 0.058 / 0.042
# with speed200), and the penalty rows 250 m and more from the evader (159 / 472 / 18) fall
# to 141 / 63 / 31 and 5 / 97 / 55, but those nearer the evader rise on some seeds (all
# rows 285 / 801 / 69 against 426 / 401 / 37 and 486 / 136 / 152).
# `mmots run experiments/studies/distillation/distill-speed.yaml`, then `mmots outputs experiments/studies/distillation/distill-speed.yaml`.
name: distill-speed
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
  distill-speed100:
    like: distill
    params: {far_speed: {distance: 100, min: 2.0}}
  distill-speed200:
    like: distill
    params: {far_speed: {distance: 200, min: 2.0}}
  val12-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 12), evader_policy: scripted, max_steps: 1000, seed_offset: 15000000}
  val12-speed100:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-speed100}
    params: {episodes: 200, policy: expert, label: expert distilled with its speed at least 2 m/s beyond 100 m (validation 12), evader_policy: scripted, max_steps: 1000, seed_offset: 15000000}
  val12-speed200:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-speed200}
    params: {episodes: 200, policy: expert, label: expert distilled with its speed at least 2 m/s beyond 200 m (validation 12), evader_policy: scripted, max_steps: 1000, seed_offset: 15000000}
  far-quick-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  far-speed100-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill-speed100}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  far-speed200-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill-speed200}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [val12-quick, val12-speed100, val12-speed200]
sweeps:
  seed: [0, 1, 2]
  stages.val12-quick.params.pursuers: [1, 2, 3, 4]
  stages.val12-speed100.params.pursuers: [1, 2, 3, 4]
  stages.val12-speed200.params.pursuers: [1, 2, 3, 4]
