# quick.yaml's CQL (3000 steps, the actor at 1e-3 after 2000 warm steps by BC's squared error:
# experiments/studies/cql/cql-mse.yaml's choice, made on seed 0's data and validation games) on the expert
# data of the three seeds of experiments/quick-seeds.yaml (the same keys: from its cache; seed 0
# from the main job's), evaluated as quick.yaml evaluates it: 50 stage-2 games a cell with 1 to
# 4 pursuers on the evaluation seeds, with and without the safety filter. It decides nothing; it
# says whether the choice holds on data it was not made on: the loss's level at 3000 steps
# (`scripts/py experiments/studies/cql/loss-level.py LOSS.csv 3000` on each `cql-expert` loss.csv), the
# capture rates and criterion 4 (`mmots outputs experiments/studies/cql/cql-seeds.yaml` names them).
name: cql-seeds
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
  expert-data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 40, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 1000, dataset: quick-expert}
  cql-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 3000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  # The same CQL for 12 000 steps, to read from its loss.csv at which budgets it is level on
  # each seed's data (`loss-level.py LOSS.csv 3000,4000,...,12000`); it is not played. Seed 0's
  # has the key of experiments/studies/cql/cql-mse.yaml's `cql-a1e3-mse2000`, so it comes from that cache.
  cql-expert-12000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  # And with its critics at a third of their rate (q_lr 3e-5), to see whether a slower critic
  # settles on every seed's data (measured 2026-12-20 after the runs above; it decides nothing).
  # Both 12 000-step CQLs are played on the validation games (the selection seeds).
  cql-q3e5-12000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.00003, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  val-cql-expert-12000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert-12000}
    params: {episodes: 50, policy: cql, label: cql (12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-q3e5-12000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-q3e5-12000}
    params: {episodes: 50, policy: cql, label: cql (critics 3e-5; 12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  eval-cql-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, evader_policy: scripted, max_steps: 1000}
  eval-cql-expert-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, evader_policy: scripted, max_steps: 1000, filter: true}
  summary:
    kind: summary
    inputs:
      evals: [eval-cql-expert, eval-cql-expert-filter, val-cql-expert-12000, val-cql-q3e5-12000]
sweeps:
  seed: [0, 1, 2]
  stages.eval-cql-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-cql-expert-filter.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-expert-12000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-q3e5-12000.params.pursuers: [1, 2, 3, 4]
