# The main job's expert since 12 DAgger rounds (quick.yaml's `distill`, `rounds: 12`, by
# experiments/studies/distillation/distill-rounds12.yaml's rule) on games no model has played: a twenty-fourth set
# (`seed_offset: 27000000`, 400 stage-2 games a cell, 1-4 pursuers, training seeds 0, 1 and
# 2). A measurement, deciding nothing, written before its run, as
# experiments/studies/distillation/rounds8-fresh.yaml was for 8 rounds: criterion 2's mean (issue 13) read from
# 400 fresh games a cell rather than the evaluation seeds' 50. (The twenty-third set was
# read by the 12 rounds' judgement, with other draws.) `rollout-4` plays the 100 games with
# 4 pursuers of experiments/studies/distillation/barrier-pooled.yaml's and rounds8-fresh.yaml's `rollout-4`, for
# `scripts/py experiments/studies/distillation/worst-stretches.py DATA.parquet` (run from experiments/). `mmots run
# experiments/studies/distillation/rounds12-fresh.yaml`, then `scripts/py experiments/studies/distillation/pooled.py
# experiments/studies/distillation/rounds12-fresh.yaml:val24-quick` and `scripts/py experiments/studies/distillation/cell-games.py
# experiments/studies/distillation/rounds12-fresh.yaml val24-quick`.
# Result (2026-12-21, 1 min 13 s on the Zen 4 machine with the trainings and distillations
# cached, alone): the means with 1 / 2 / 3 / 4 pursuers, 400 games a cell, are +714 / +786 /
# +299 / +492 (seed 0), +639 / +765 / +642 / +435 (seed 1) and +742 / +851 / +617 / +447
# (seed 2); standard errors 27-79 with 1 pursuer, 31-65 with 2 and 106-233 with 3 and 4;
# the sum +7 429 (SE 433). All 12 cells are >= 0, the lowest seed 0's with 3 pursuers,
# +299 ± 233 (its worst game pays 147 penalty steps; +447 without it). 0.3-3.3 % of a cell's
# games pay any collision penalty step, the worst 181 steps; contact ends at most 0.01 a
# game; captures 0.82-0.86 with 1 pursuer, 0.95-1.00 with 2-4. `rollout-4`: stretches of 20
# or more collision penalty steps, seeds 0 / 1 / 2: 1 / 1 / 0 (8 rounds 4 / 3 / 3, 5 rounds
# 6 / 3 / 4, on the same games); both far pursuers (the evader about 300 m away) at speed
# commands of 2.0-3.0 m/s.
name: rounds12-fresh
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
  # quick.yaml's and quick-seeds.yaml's distill since 12 rounds (the same keys).
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params:
      {rounds: 12, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}, barrier_weight: 1}
  val24-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 400, policy: expert, label: expert distilled in 12 rounds (validation 24), evader_policy: scripted, max_steps: 1000, seed_offset: 27000000}
  rollout-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [val24-quick]
sweeps:
  seed: [0, 1, 2]
  stages.val24-quick.params.pursuers: [1, 2, 3, 4]
