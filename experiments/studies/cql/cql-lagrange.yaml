# CQL in its Lagrangian form (issue 13, criterion 3: a budget at which CQL's critic loss moves
# by less than 10 % over the last fifth of its steps; docs/model.md, "The quick profile", CQL).
# cql-budget.yaml showed the fixed-weight loss falling to 12-16 by step 1200 and rising for the
# rest of 12 000 steps. Here the conservative term's multiplier is a dual variable that holds
# weight x (logsumexp_a Q - Q(s, a_data)) near a target gap (`cql_gap`: 5 and 10, the values
# of Kumar et al. 2020's Lagrangian runs, not tuned here), weight 10 as in quick.yaml, 12 000
# steps; the first N steps of a run are those of an N-step run (CQL has no schedule), so its
# loss.csv says the criterion at every budget up to 12 000. The training and the expert data
# set are quick.yaml's (the same keys: from its cache). Each CQL is played in 50 games a cell
# with 1 to 4 pursuers on the validation games (the selection seeds, `seed_offset: 2000000`),
# not the evaluation's. `mmots run experiments/studies/cql/cql-lagrange.yaml`; `mmots outputs
# experiments/studies/cql/cql-lagrange.yaml` gives the loss.csv files and the summary.
# The rule, written before the run: the movement over the last fifth of a budget N is the
# change between the loss at 0.8 N and at N, and the least-squares line's over (0.8 N, N],
# each relative, for both vehicles; if both are below 10 % at some N (in 1000s, from 2000) for
# a gap, quick.yaml's CQL takes the smallest such N with that gap (gap 5 first if both pass).
name: cql-lagrange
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
  cql-gap5:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, roles: [pursuer]}
  cql-gap10:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 10, roles: [pursuer]}
  val-cql-gap5:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-gap5}
    params: {episodes: 50, policy: cql, label: cql (gap 5; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-gap10:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-gap10}
    params: {episodes: 50, policy: cql, label: cql (gap 10; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  summary:
    kind: summary
    inputs:
      evals: [val-cql-gap5, val-cql-gap10]
sweeps:
  stages.val-cql-gap5.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-gap10.params.pursuers: [1, 2, 3, 4]
