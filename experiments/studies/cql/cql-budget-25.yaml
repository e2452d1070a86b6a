# CQL's budget on the expert data of the 25-game selection (issue 13, criterion 3: a budget at
# which CQL's critic loss moves by less than 10 % over the last fifth of its steps).
# experiments/studies/cql/cql-target.yaml's rule chose 3000 steps with the critics at lr 1e-4 on the expert
# data of the 10-game selection; quick.yaml's expert is now the 25-game selection's
# (experiments/studies/training-levers/selection-size.yaml), and on its data the 3000-step CQL is not level
# (experiments/studies/cql/loss-level.py on the `loss.csv` of quick.yaml's `cql-expert`: pursuer 1 moves
# -11.2 % between steps 2400 and 3000). Here the same CQL (gap 5, q_lr 1e-4, hidden 64,
# batch 64) runs 12 000 steps on quick.yaml's expert data set (the same keys: from its cache);
# the first N steps of a run are those of an N-step run, so its loss.csv says the criterion at
# every budget. The rule, written before the run, is cql-target.yaml's applied again: quick.yaml's
# CQL takes the smallest N (in 1000s, from 2000 to 12 000) at which
# `scripts/py experiments/studies/cql/loss-level.py LOSS.csv 2000,3000,...,12000` says "level"; if none is,
# quick.yaml's CQL stays at 3000 steps and criterion 3's CQL part is reported as not met.
# `mmots run experiments/studies/cql/cql-budget-25.yaml`; `mmots outputs experiments/studies/cql/cql-budget-25.yaml` names the
# loss.csv.
name: cql-budget-25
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
  cql-qlr1e4:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, roles: [pursuer]}
