# CQL at twice the quick profile's budget (docs/model.md, "The quick profile", CQL): the
# quick profile's training and expert data set (the same keys, so they come from quick.yaml's
# cache) and CQL with 4000 steps and the critics at 1e-4 instead of 2000 at 3e-4, to see
# whether its critic loss levels off (the criterion of issue 13: it moves by less than 10 %
# over the last fifth of its steps); and CQL at the quick profile's 2000 steps with the
# conservative weight at 5 and 1 instead of 10, each with quick's `cql-expert` evaluated in 50
# stage-2 games with 1 to 4 pursuers on the evaluation seeds; and CQL with 12 000 steps, at the
# quick profile's settings and with the actor at 1e-4, played in 50 games a cell on the
# validation games (the selection seeds). `mmots run
# experiments/studies/cql/cql-budget.yaml`; `mmots outputs experiments/studies/cql/cql-budget.yaml` gives the loss.csv
# files and the summary.
name: cql-budget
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
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  expert-data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 40, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 1000, dataset: quick-expert}
  cql-4000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, q_lr: 0.0001, roles: [pursuer]}
  cql-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 2000, hidden: 64, batch: 64, roles: [pursuer]}
  cql-w5:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 2000, hidden: 64, batch: 64, cql_weight: 5, roles: [pursuer]}
  cql-w1:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 2000, hidden: 64, batch: 64, cql_weight: 1, roles: [pursuer]}
  cql-12000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, roles: [pursuer]}
  cql-12000-a1e4:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, policy_lr: 0.0001, roles: [pursuer]}
  val-cql-12000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-12000}
    params: {episodes: 50, policy: cql, label: cql (12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-12000-a1e4:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-12000-a1e4}
    params: {episodes: 50, policy: cql, label: cql (12000 steps; actor 1e-4; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  eval-cql-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, evader_policy: scripted, max_steps: 1000}
  eval-cql-w5:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-w5}
    params: {episodes: 50, policy: cql, label: cql (conservative weight 5), evader_policy: scripted, max_steps: 1000}
  eval-cql-w1:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-w1}
    params: {episodes: 50, policy: cql, label: cql (conservative weight 1), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-cql-expert, eval-cql-w5, eval-cql-w1, val-cql-12000, val-cql-12000-a1e4]
sweeps:
  stages.eval-cql-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-cql-w5.params.pursuers: [1, 2, 3, 4]
  stages.eval-cql-w1.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-12000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-12000-a1e4.params.pursuers: [1, 2, 3, 4]
