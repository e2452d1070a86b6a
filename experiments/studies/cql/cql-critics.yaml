# CQL's critics at a third of their rate (issue 13, criterion 3). quick.yaml's CQL (critics at
# 1e-4, actor at 1e-3 after 2000 warm steps by BC's squared error, 3000 steps) is level by
# loss-level.py on seed 0's data only, and the same CQL run 12 000 steps is level at no budget on
# all three seeds' data; with its critics at 3e-5 it is level at every budget from 3000 to 6000
# on all three (experiments/studies/cql/cql-seeds.yaml, `cql-q3e5-12000`). This spec plays that variant at
# its budget against quick's CQL on the validation games of seed 0 (the selection seeds,
# `seed_offset: 2000000`; 50 games a cell with 1 to 4 pursuers), quick.yaml's expert data.
# The rule, written before the run:
# 1. N is the smallest budget (in 1000s, above the 2000 warm steps) at which loss-level.py says
#    "level" for `cql-q3e5-12000` on all three seeds' data: 3000 (read before this spec was
#    written, from experiments/studies/cql/cql-seeds.yaml's loss.csv files).
# 2. `cql-q3e5-3000` is trained N steps and played on the validation games.
# 3. quick.yaml's CQL takes it if its capture rate summed over the four cells is higher than
#    quick's CQL's on the same games (1.50, experiments/studies/cql/cql-mse.yaml); otherwise quick.yaml's CQL
#    stays. The evaluation seeds decide nothing.
# Result: 0.04 / 0.18 / 0.24 / 0.28 (0.74) against 1.50, so quick's CQL stayed.
# A second rule for the same critics, written after that result and before this one's run (so
# it is a second look at the same validation games, and says so):
# 1. N is now the largest budget (in 1000s, up to 12 000) at which loss-level.py says "level"
#    for `cql-q3e5-12000` on all three seeds' data: 6000 (7000 moves on seeds 1 and 2; read
#    from the same loss.csv files before these stages were written).
# 2. `cql-q3e5-6000` is trained N steps and played on the same validation games.
# 3. quick.yaml's CQL takes it if its summed capture is higher than 1.50; otherwise it stays.
# Result: 0.10 / 0.24 / 0.32 / 0.56 (1.22), with 0.80-2.64 contact ends a game, against 1.50:
# not adopted either (6000 steps took 319 s here, beside a build).
# `mmots run experiments/studies/cql/cql-critics.yaml`; `mmots outputs experiments/studies/cql/cql-critics.yaml` names
# the summary.
name: cql-critics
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
  cql:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 3000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  cql-q3e5-3000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 3000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.00003, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  cql-q3e5-6000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 6000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.00003, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  val-cql:
    kind: evaluate
    inputs: {scenario: scenario, model: cql}
    params: {episodes: 50, policy: cql, label: cql (quick; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-q3e5-3000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-q3e5-3000}
    params: {episodes: 50, policy: cql, label: cql (critics 3e-5; 3000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-q3e5-6000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-q3e5-6000}
    params: {episodes: 50, policy: cql, label: cql (critics 3e-5; 6000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  summary:
    kind: summary
    inputs:
      evals: [val-cql, val-cql-q3e5-3000, val-cql-q3e5-6000]
sweeps:
  stages.val-cql.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-q3e5-3000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-q3e5-6000.params.pursuers: [1, 2, 3, 4]
