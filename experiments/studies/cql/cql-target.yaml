# CQL's target critics and critic rate (issue 13, criterion 3: a budget at which CQL's critic
# loss moves by less than 10 % over the last fifth of its steps). In quick.yaml's run (12 000
# Lagrangian steps, gap 5, tau 0.005) the loss falls to about 15-20 by step 2000 and then rises
# to 110-120 by step 12 000 (experiments/studies/cql/loss-level.py: not level at any budget). A reading:
# with targets that follow the critics by tau = 0.005 a step, a value 100 steps of the game
# deep needs some 1 / tau x 1 / (1 - gamma) updates to reach the critics, about 20 000 to
# 60 000 here, so over 12 000 steps the values and with them the TD errors are still growing.
# Two variants, each from quick.yaml's expert data set (the same keys: from its cache):
# `cql_tau: 0.02` (targets 4x as fast) and `q_lr: 1e-4` (the critics at a third of their rate,
# the other lever named in the last note). Both gap 5, 12 000 steps, hidden 64, batch 64; the
# first N steps of a run are those of an N-step run, so each loss.csv says the criterion at
# every budget. Each is played in 50 games a cell with 1 to 4 pursuers on the validation games
# (the selection seeds, `seed_offset: 2000000`), not the evaluation's.
# `mmots run experiments/studies/cql/cql-target.yaml`; `mmots outputs experiments/studies/cql/cql-target.yaml` names
# the loss.csv files; `python3 experiments/studies/cql/loss-level.py LOSS.csv 2000,3000,...,12000`.
# The rule, written before the run: a variant passes at N (in 1000s, from 2000 to 12 000) when
# loss-level.py says "level" at N. If some variant passes, quick.yaml's CQL takes the variant
# and the N that is smallest; at the same N, the variant with the higher mean validation
# capture rate over the four cells. If none passes, quick.yaml's CQL stays as it is.
name: cql-target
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
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  expert-data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 40, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 1000, dataset: quick-expert}
  cql-tau02:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, cql_tau: 0.02, roles: [pursuer]}
  cql-qlr1e4:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, roles: [pursuer]}
  val-cql-tau02:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-tau02}
    params: {episodes: 50, policy: cql, label: cql (tau 0.02; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-qlr1e4:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-qlr1e4}
    params: {episodes: 50, policy: cql, label: cql (q_lr 1e-4; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  summary:
    kind: summary
    inputs:
      evals: [val-cql-tau02, val-cql-qlr1e4]
sweeps:
  stages.val-cql-tau02.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-qlr1e4.params.pursuers: [1, 2, 3, 4]
