# A smaller behaviour term for CQL (issue 13, criterion 4 for CQL). experiments/studies/cql/cql-bc.yaml's
# rule gave quick.yaml's CQL BC's squared error beside its critics (`bc_lambda: 1`): it
# captures in 0.54-0.90 on its validation games where the CQL before captured in 0.02-0.48,
# but no variant met criterion 4 there (the filter added +0.20 and +0.24 with 1 pursuer to
# `bc_lambda` 1 and 2.5), and in the main job the filter adds +0.16 with 3 pursuers, 0.01 over.
# The lower lambda went, the better it did there (2.5: sum 2.86; 1: 3.16), and BC itself
# keeps its captures through the filter (within 0.08). This spec measures two smaller
# lambdas at quick.yaml's CQL settings otherwise, on quick.yaml's expert data (the same keys:
# from its cache), at quick's budget of 4000 steps:
#   `cql-bc05`: `bc_lambda: 0.5`;
#   `cql-bc025`: `bc_lambda: 0.25`.
# The rule, written and committed before the run:
# 1. A variant whose loss is not level at 4000 (`scripts/py experiments/studies/cql/loss-level.py LOSS.csv
#    4000`, criterion 3) is out. (In cql-bc.yaml the term moved the critics' loss by less
#    than 7 % up to step 6000, so the budget is not searched again.)
# 2. Each variant left and quick.yaml's own CQL (`cql-expert`, its key) are played in 50 games a
#    cell with 1 to 4 pursuers on a twenty-seventh set of games no model has played
#    (`seed_offset: 30000000`), without and with the safety filter.
# 3. quick.yaml's CQL becomes one of the variants left, or stays as it is: first those whose
#    capture rate through the filter is within 0.15 of the unfiltered one in every cell
#    (criterion 4 on these games), and among them (or among all, if none is) the one with the
#    highest unfiltered capture rate summed over the four cells; quick's own wins a tie. The
#    evaluation seeds decide nothing.
# Result (2026-12-22, 5 min 00 s beside a CI run): all three are level at 4000 (rule 1;
# `bc_lambda` 0.5: pursuer 0 +5.3 % between the end points and -3.6 % along the line, pursuer
# 1 -4.3 % and +3.0 %; 0.25: +9.7 % and -0.1 %, +1.0 % and +8.2 %). On these games (rule 2;
# capture rates with 1 / 2 / 3 / 4 pursuers, unfiltered, then through the filter):
#   quick's own (1):  0.50 / 0.74 / 0.84 / 0.90 (sum 2.98); 0.66 / 0.86 / 0.92 / 0.94 (+0.16 with 1)
#   bc_lambda 0.5:    0.46 / 0.70 / 0.80 / 0.88 (sum 2.84); 0.56 / 0.86 / 0.92 / 0.94 (+0.16 with 2)
#   bc_lambda 0.25:   0.54 / 0.76 / 0.86 / 0.84 (sum 3.00); 0.56 / 0.86 / 0.90 / 0.92 (at most +0.10)
# Only `bc_lambda: 0.25` meets criterion 4 on these games, so rule 3 takes it: quick.yaml's
# CQL is now `bc_lambda: 0.25`. The three sums are within one standard error of a cell's rate
# (about 0.07) of each other, and the filter's gains differ by 0.06 at most from cell to
# cell: the rule's choice, not a measured difference in skill.
# `mmots run experiments/studies/cql/cql-bc-lower.yaml`; `mmots outputs experiments/studies/cql/cql-bc-lower.yaml` names
# the loss.csv and summary files.
name: cql-bc-lower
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
  # The expert's pursuer actors taught the safety filter by DAgger (docs/model.md, "Distilling
  # the safety filter into the expert"; experiments/studies/distillation/distill.yaml's rule chose it; the barrier
  # term at weight 1, "A barrier term in the fit", by experiments/studies/distillation/distill-draws.yaml's rule;
  # 12 DAgger rounds, "More DAgger rounds, with the barrier term", by
  # experiments/studies/distillation/distill-rounds8-draws.yaml's rule (8 against 5) and then
  # experiments/studies/distillation/distill-rounds12.yaml's (12 against 8)):
  # the expert that the data sets, the evaluations and the report call `expert` is this one.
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
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, bc_lambda: 1, roles: [pursuer]}
  cql-bc05:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, bc_lambda: 0.5, roles: [pursuer]}
  cql-bc025:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, bc_lambda: 0.25, roles: [pursuer]}
  val-cql:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, label: cql (quick; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 30000000}
  val-cql-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, label: cql (quick; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 30000000, filter: true}
  val-cql-bc05:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc05}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 0.5; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 30000000}
  val-cql-bc05-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc05}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 0.5; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 30000000, filter: true}
  val-cql-bc025:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc025}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 0.25; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 30000000}
  val-cql-bc025-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc025}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 0.25; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 30000000, filter: true}
  summary:
    kind: summary
    inputs:
      evals: [val-cql, val-cql-filter, val-cql-bc05, val-cql-bc05-filter, val-cql-bc025, val-cql-bc025-filter]
sweeps:
  stages.val-cql.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-filter.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc05.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc05-filter.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc025.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc025-filter.params.pursuers: [1, 2, 3, 4]
