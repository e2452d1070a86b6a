# The main job's expert since the barrier term (quick.yaml's `distill`, `barrier_weight: 1`)
# on the validation games that played it before: the eighteenth and nineteenth sets
# (`seed_offset` 21000000 and 22000000, 200 stage-2 games a cell, 1-4 pursuers, training
# seeds 0, 1 and 2), where experiments/studies/distillation/distill-barrier.yaml's `val18-barrier1` and
# experiments/studies/distillation/distill-draws.yaml's `val19-barrier1` evaluated the same model (the same keys).
# A measurement, deciding nothing: criterion 2's mean read from 400 games a cell rather than
# the evaluation seeds' 50 (issue 13). `mmots run experiments/studies/distillation/barrier-pooled.yaml`, then
# `scripts/py experiments/studies/distillation/pooled.py experiments/studies/distillation/barrier-pooled.yaml:val18-barrier1
# experiments/studies/distillation/barrier-pooled.yaml:val19-barrier1`.
# Result (2026-12-21, 3 min 52 s with the trainings and distillations cached): the means with
# 1 / 2 / 3 / 4 pursuers, 400 games a cell, are +593 / +608 / -26 / +203 (seed 0), +784 / +681
# / +579 / -383 (seed 1) and +743 / +710 / +61 / -321 (seed 2); standard errors 16-50 with 1
# pursuer, 75-125 with 2 and 142-342 with 3 and 4; the sum +4 231 (SE 642). On the evaluation
# seeds (50 games a cell) the same model has -715 with 4 pursuers on seed 0 and -414 with 3 on
# seed 1, its only negative cells.
# `rollout-4` (17 s): stretches of 20 or more collision penalty steps in 100 games with 4
# pursuers, seeds 0 / 1 / 2: 6 / 3 / 4 (quick's before the barrier term, on the same games in
# distill-barrier.yaml's `far-quick-4`: 7 / 9 / 1). 10 of the 13 begin with the evader 100 m
# or more away, and 5 of them after speed commands of 0.02-0.79 m/s: the far pursuer that
# slows near a hazard is still the main cause (docs/model.md, "Stage-2 training games that
# start far").
name: barrier-pooled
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
      {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}, barrier_weight: 1}
  val18-barrier1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 1 (validation 18), evader_policy: scripted, max_steps: 1000, seed_offset: 21000000}
  val19-barrier1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 1 (validation 19), evader_policy: scripted, max_steps: 1000, seed_offset: 22000000}
  # 100 games with 4 pursuers rolled out step by step, for `scripts/py experiments/studies/distillation/worst-stretches.py
  # DATA.parquet` (the same games as distill-barrier.yaml's `far-quick-4`, whose model was
  # quick's distill before the barrier term).
  rollout-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 100, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [val18-barrier1, val19-barrier1]
sweeps:
  seed: [0, 1, 2]
  stages.val18-barrier1.params.pursuers: [1, 2, 3, 4]
  stages.val19-barrier1.params.pursuers: [1, 2, 3, 4]
