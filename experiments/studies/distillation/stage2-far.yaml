# Stage-2 training games that start far (issue 13, criterion 2's mean). In 200 games of quick's
# distilled expert with 4 pursuers (experiments/studies/distillation/causes-distilled.yaml's `causes-near-4`), 191
# of the 317 penalty steps were paid by a pursuer 250-350 m from the evader, moving at
# 0.4-1 m/s and drifting into an obstacle's or a wall's 15 m (`python
# experiments/studies/distillation/far-pursuers.py DATA.parquet`: after step 30, a pursuer 300-350 m from the evader
# is below 1.2 m/s in 17 % of its steps, one 50-100 m away in 1 %). Such starts are rare in
# training: every training game spawns the evader at least 40 m from the pursuers (the
# evaluations and the data sets: 100 m), the stage-1 evader is caught fast, and the stage-2
# evader (2 m/s) is chased in 2 of the 8 games only. `stage2_separation: 150` starts the
# evader of those 2 games at least 150 m from each pursuer; nothing else changes. Each
# variant is trained, distilled as quick's is, and its distilled expert plays (its mean
# action, unfiltered) 200 stage-2 games a cell with 1-4 pursuers, from the training seeds 0, 1
# and 2 (quick's trainings and distillations: from quick.yaml's and quick-seeds.yaml's
# caches), on a tenth set of validation games (`seed_offset: 13000000`).
# The rule, written before the run (distill-near.yaml's): take `train-far` if (a) its sum of
# the 12 cells' mean reward a game (3 seeds x 4 numbers of pursuers) is higher than quick's,
# and higher with each seed, (b) paired game by game (`scripts/py experiments/studies/distillation/paired-diff.py
# experiments/studies/distillation/stage2-far.yaml val10-quick val10-far`) the difference of the sums is at least 2
# standard errors, and (c) no cell's capture rate falls by more than 0.05 against quick's;
# otherwise quick's training stays. The evaluation seeds decide nothing.
# Result (summed means of the four cells, seeds 0 / 1 / 2): quick's +732 / +1 262 / +1 476
# (sum +3 470); far starts +800 / +553 / -2 559 (-1 206). Lower with seeds 1 and 2; paired,
# -4 676 with a standard error of 1 893 (z -2.5); seed 1's capture rate with 1 pursuer fell
# from 0.91 to 0.58, seed 2's with 1 and 2 pursuers by 0.06 and 0.07. So **not adopted**: quick's
# training stays. The far pursuers' speed (`far-quick-4`, `far-far-4`: 100 games with 4
# pursuers a seed, rollout seeds) moved with the seed, as the training levers of docs/model.md
# did: share of rows below 1.2 m/s 300-350 m from the evader 0.124 -> 0.070 with seed 0, 0.167
# -> 0.479 with seed 1, 0.118 -> 0.257 with seed 2. 31 min 48 s in all (the three trainings
# 880-888 s, two at once, and the third beside the evaluations).
# `mmots run experiments/studies/distillation/stage2-far.yaml`, then `mmots outputs experiments/studies/distillation/stage2-far.yaml`.
name: stage2-far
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
  train-far:
    like: train
    params: {stage2_separation: 150}
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params:
      {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}}
  distill-far:
    like: distill
    inputs: {model: train-far, scenario: scenario}
  val10-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 10), evader_policy: scripted, max_steps: 1000, seed_offset: 13000000}
  val10-far:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-far}
    params: {episodes: 200, policy: expert, label: expert trained with far stage-2 starts then distilled (validation 10), evader_policy: scripted, max_steps: 1000, seed_offset: 13000000}
  # What the far starts did to the far pursuers' speed (a description, not the rule):
  # `scripts/py experiments/studies/distillation/far-pursuers.py DATA.parquet` on each rollout's data.
  far-quick-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  far-undistilled-4:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  far-far-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill-far}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [val10-quick, val10-far]
sweeps:
  seed: [0, 1, 2]
  stages.val10-quick.params.pursuers: [1, 2, 3, 4]
  stages.val10-far.params.pursuers: [1, 2, 3, 4]
