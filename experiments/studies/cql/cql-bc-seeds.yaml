# quick.yaml's CQL (4000 steps, the actor at 1e-3 after 2000 warm steps by BC's squared error,
# then the critics' term with BC's squared error kept, `bc_lambda: 0.25`: experiments/
# cql-bc-lower.yaml's choice, made on seed 0's data and validation games; `cql-bc1` the
# `bc_lambda: 1` of experiments/studies/cql/cql-bc.yaml's choice before it) on the expert data of the three seeds of
# experiments/quick-seeds.yaml (the same keys: from its cache; seed 0's are the main job's),
# evaluated as quick.yaml evaluates it: 50 stage-2 games a cell with 1 to 4 pursuers on the
# evaluation seeds, with and without the safety filter. It decides nothing; it says whether the
# choice holds on data it was not made on: the loss's level at 4000 steps (`python3
# experiments/studies/cql/loss-level.py LOSS.csv 4000` on each `cql-expert` loss.csv), the capture rates
# and criterion 4 (`mmots outputs experiments/studies/cql/cql-bc-seeds.yaml` names them).
# Result of the first run, `bc_lambda: 1` (2026-12-22, 2 min 34 s; seed 0's instances from the
# main job's cache; now `cql-bc1`): capture rates
# with 1 / 2 / 3 / 4 pursuers, unfiltered, then through the filter:
#   seed 0: 0.64 / 0.74 / 0.78 / 0.86; 0.76 / 0.84 / 0.94 / 0.96 (+0.12 / +0.10 / +0.16 / +0.10)
#   seed 1: 0.80 / 0.88 / 0.90 / 0.92; 0.80 / 0.84 / 0.94 / 0.94 (0.00 / -0.04 / +0.04 / +0.02)
#   seed 2: 0.64 / 0.72 / 0.88 / 0.82; 0.66 / 0.78 / 0.92 / 0.92 (+0.02 / +0.06 / +0.04 / +0.10)
# so criterion 4 holds on seeds 1 and 2 and is missed on seed 0 by 0.01 with 3 pursuers; 0.04-0.88
# contact ends a game unfiltered, none through the filter. The loss is level at 4000 on seeds 0
# and 2 and not on seed 1 (-11.4 % and -10.6 % between the end points).
# Result with `bc_lambda: 0.25` (2026-12-22, 5 min 47 s beside another run; seed 0 from the
# main job's cache):
#   seed 0: 0.66 / 0.72 / 0.86 / 0.90; 0.68 / 0.76 / 0.90 / 0.98 (+0.02 / +0.04 / +0.04 / +0.08)
#   seed 1: 0.70 / 0.80 / 0.96 / 0.98; 0.72 / 0.92 / 0.98 / 0.96 (+0.02 / +0.12 / +0.02 / -0.02)
#   seed 2: 0.76 / 0.78 / 0.92 / 0.86; 0.74 / 0.88 / 0.90 / 0.92 (-0.02 / +0.10 / -0.02 / +0.06)
# so criterion 4 holds on all three seeds; 0.04-0.78 contact ends a game unfiltered, none
# through the filter. The loss is level at 4000 on seed 0 only (seed 1: pursuer 1's line
# -14.3 %; seed 2: pursuer 0's line +20.8 %, pursuer 1's end points +14.2 %).
name: cql-bc-seeds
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
  # As in quick.yaml: the same training stopped at its suboptimal checkpoint, so that what
  # reads that checkpoint runs beside the training.
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params:
      {rounds: 12, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}, barrier_weight: 1}
  expert-data:
    kind: rollout
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 40, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 1000, dataset: quick-expert}
  cql-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, bc_lambda: 0.25, roles: [pursuer]}
  # quick.yaml's CQL of experiments/studies/cql/cql-bc.yaml's rule, before cql-bc-lower.yaml's (the same
  # keys as this spec's first run's `cql-expert`).
  cql-bc1:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, bc_lambda: 1, roles: [pursuer]}
  eval-cql-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, evader_policy: scripted, max_steps: 1000}
  eval-cql-expert-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, evader_policy: scripted, max_steps: 1000, filter: true}
  eval-cql-bc1:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc1}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 1), evader_policy: scripted, max_steps: 1000}
  eval-cql-bc1-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc1}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 1), evader_policy: scripted, max_steps: 1000, filter: true}
  summary:
    kind: summary
    inputs:
      evals: [eval-cql-expert, eval-cql-expert-filter, eval-cql-bc1, eval-cql-bc1-filter]
sweeps:
  seed: [0, 1, 2]
  stages.eval-cql-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-cql-expert-filter.params.pursuers: [1, 2, 3, 4]
  stages.eval-cql-bc1.params.pursuers: [1, 2, 3, 4]
  stages.eval-cql-bc1-filter.params.pursuers: [1, 2, 3, 4]
