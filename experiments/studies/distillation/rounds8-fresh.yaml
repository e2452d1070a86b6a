# The main job's expert since 8 DAgger rounds (quick.yaml's `distill`, `rounds: 8`) on games
# no model has played: a twenty-second set (`seed_offset: 25000000`, 400 stage-2 games a
# cell, 1-4 pursuers, training seeds 0, 1 and 2). A measurement, deciding nothing, written
# before its run: criterion 2's mean (issue 13) read from 400 fresh games a cell rather than
# the evaluation seeds' 50, for the expert that meets it there on seeds 0 and 1. (The
# twentieth set, where the same models played 200 games a cell, was read by the lever's
# first judgement; the twenty-first by its second, with other draws.) `rollout-4` plays the
# 100 games with 4 pursuers of experiments/studies/distillation/barrier-pooled.yaml's `rollout-4` (the 5-round
# expert's), for `scripts/py experiments/studies/distillation/worst-stretches.py DATA.parquet` (run from
# experiments/). `mmots run experiments/studies/distillation/rounds8-fresh.yaml`, then `python
# experiments/studies/distillation/pooled.py experiments/studies/distillation/rounds8-fresh.yaml:val22-quick`.
# Result (2026-12-21, 5 min 11 s with the trainings and distillations cached, one job beside
# CI): the means with 1 / 2 / 3 / 4 pursuers, 400 games a cell, are +735 / +710 / +269 / -64
# (seed 0), +781 / +766 / +702 / +422 (seed 1) and +634 / +811 / +451 / +206 (seed 2);
# standard errors 16-83 with 1 pursuer, 31-90 with 2 and 91-565 with 3 and 4; the sum +6 422
# (SE 736). 11 of the 12 cells are >= 0; seed 0's with 4 pursuers is -64 ± 565, and one of
# its 400 games pays 520 penalty steps (-217 159; without that game the cell is +480). 0.0-3.7 %
# of a cell's games pay any collision penalty step, and no cell has more than 0.01 contact
# ends a game. `rollout-4`: stretches of 20 or more collision penalty steps, seeds 0 / 1 / 2:
# 4 / 3 / 3 (the 5-round expert 6 / 3 / 4 on the same games); 6 of the 10 begin with the
# evader 100 m or more away, 5 of those 6 after speed commands of 0.02-0.52 m/s.
name: rounds8-fresh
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
  # quick.yaml's and quick-seeds.yaml's distill (the same keys).
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params:
      {rounds: 8, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}, barrier_weight: 1}
  val22-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 400, policy: expert, label: expert distilled in 8 rounds (validation 22), evader_policy: scripted, max_steps: 1000, seed_offset: 25000000}
  rollout-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [val22-quick]
sweeps:
  seed: [0, 1, 2]
  stages.val22-quick.params.pursuers: [1, 2, 3, 4]
