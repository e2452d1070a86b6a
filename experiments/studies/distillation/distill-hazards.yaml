# Distillation games that start near obstacles and walls (issue 13, criterion 2's mean). After
# the near-teammate games (experiments/studies/distillation/distill-near.yaml, adopted) the expert's penalty steps
# with 4 pursuers, where the main job's negative cells are, are near obstacles and walls, none
# near a teammate (experiments/studies/distillation/causes-distilled.yaml's `causes-near-4`). The analogous lever:
# the distillation's games start nearer those hazards, so that the set holds more rows where
# the teacher steers clear of them. No new code: `distill-hazards` reads a scenario whose
# spawns keep 8 m (not 20 m) from walls and obstacles and 0 m (not 10 m) beyond a vortex's
# danger region (`spawn: {obstacle_margin: 8, wall_margin: 8, vortex_margin: 0}`, as
# experiments/studies/training-levers/spawn-near.yaml did for training) for all its games, the near-teammate ones
# included; everything else as quick's distill. It plays (its mean action, unfiltered) 200
# stage-2 games a cell with 1-4 pursuers in the evaluation scenario, from the training seeds 0,
# 1 and 2 (quick.yaml's and quick-seeds.yaml's trainings: from their caches), on a ninth set of
# validation games (`seed_offset: 12000000`); quick's distill is the baseline (from the cache).
# The rule, written before the run (distill-near.yaml's): the variant is taken if (a) its sum
# of the 12 cells' mean reward a game is higher than quick's with each seed, (b) paired game
# by game (`scripts/py experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-hazards.yaml val9-distilled
# val9-hazards`) the difference of the sums is at least 2 standard errors, and (c) no cell's
# capture rate falls by more than 0.05 against quick's; otherwise quick's distill stays. The
# evaluation seeds decide nothing.
# Result (summed means of the four cells, seeds 0 / 1 / 2): quick's +390 / +1 723 / +2 283
# (sum +4 396); distill-hazards +1 388 / +721 / +2 311 (+4 420). Lower than quick's with seed
# 1, and paired +23 with a standard error of 1 056 (z 0.02): **not adopted**, quick's distill
# stays. Captures within 0.02 of quick's. Collision penalty steps a game, summed over the
# four cells: quick's 7.0 / 4.1 / 2.8, distill-hazards 4.5 / 6.2 / 2.6. A distillation took
# 115-122 s (two at once); 5 min 10 s in all. On this set quick's distilled expert has a mean
# >= 0 in 10 of the 12 cells.
# `mmots run experiments/studies/distillation/distill-hazards.yaml`, then `mmots outputs experiments/studies/distillation/distill-hazards.yaml`.
name: distill-hazards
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
  near-hazards:
    kind: scenario
    params:
      base: simple
      overrides: {observation: extended-vortex, spawn: {obstacle_margin: 8, wall_margin: 8, vortex_margin: 0}}
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params:
      {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}}
  distill-hazards:
    like: distill
    inputs: {model: train, scenario: near-hazards}
  val9-distilled:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 9), evader_policy: scripted, max_steps: 1000, seed_offset: 12000000}
  val9-hazards:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-hazards}
    params: {episodes: 200, policy: expert, label: expert distilled in games that start near hazards (validation 9), evader_policy: scripted, max_steps: 1000, seed_offset: 12000000}
  summary:
    kind: summary
    inputs:
      evals: [val9-distilled, val9-hazards]
sweeps:
  seed: [0, 1, 2]
  stages.val9-distilled.params.pursuers: [1, 2, 3, 4]
  stages.val9-hazards.params.pursuers: [1, 2, 3, 4]
