# CQL with a behaviour term throughout (issue 13, criterion 4 for CQL). quick.yaml's CQL (4000
# steps on the 12-round expert's data, experiments/studies/cql/cql-mixed.yaml's budget) meets criterion 4 on
# the evaluation seeds by a margin of 0.01 and fails it on cql-mixed.yaml's validation games
# (the filter adds +0.34 with 3 pursuers), because it ends 0.98-2.56 games in contact with a
# hazard where BC ends 0.12-0.22: once its actor follows the critics after the 2000-step warm
# start, nothing holds it to the expert's actions, and the critics of expert data cannot know
# what a hazard costs (cql-mixed.yaml's header). TD3+BC (Fujimoto and Gu 2021) keeps BC's
# squared error in the actor's loss throughout, beside the critics' term over the batch's mean
# |Q| (`bc_lambda`, new: docs/model.md "BC and CQL"). This spec measures two variants of 12 000
# steps with quick.yaml's CQL settings otherwise (gap 5, critics at 1e-4, actor at 1e-3 after
# 2000 steps of BC's squared error, hidden 64, batch 64), on quick.yaml's expert data (the same
# keys: from its cache):
#   `cql-bc1-12000`: `bc_lambda: 1`;
#   `cql-bc25-12000`: `bc_lambda: 2.5`, TD3+BC's own value.
# The first N steps of a run are those of an N-step run, so each loss.csv says criterion 3 at
# every budget.
# The rule, written and committed before the run:
# 1. A variant's budget N is the smallest N (in 1000s, from 3000 to 12 000) at which
#    `scripts/py experiments/studies/cql/loss-level.py LOSS.csv 3000,4000,...,12000` says "level"; a variant
#    with none is out.
# 2. Each variant left is trained N steps and played in 50 games a cell with 1 to 4 pursuers
#    on a twenty-sixth set of games no model has played (`seed_offset: 29000000`), without and
#    with the safety filter (stages added below after the first run, `cql-bc...-N`,
#    `val-cql-bc...-N` and `val-cql-bc...-N-filter`; at N = 12 000 the first run's models).
#    quick.yaml's own CQL (`cql-expert`, its key) is played on the same games (`val-cql`,
#    `val-cql-filter`).
# 3. quick.yaml's CQL becomes one of the variants left, or stays as it is: among the variants
#    left and quick's own, first those whose capture rate through the filter is within 0.15 of
#    the unfiltered one in every cell (criterion 4 on these games), and among them (or among
#    all, if none is) the one with the highest unfiltered capture rate summed over the four
#    cells; quick's own wins a tie. The evaluation seeds decide nothing.
# `val-cql-bc...-12000(-filter)` play the 12 000-step models; they decide nothing unless rule 1
# gives N = 12 000.
# Result (2026-12-22, 16 min 49 s for the first run, 4 min 21 s for rule 2's stages): both
# variants are level at N = 4000 only (rule 1). On these games (rule 2; capture rates with 1 /
# 2 / 3 / 4 pursuers, unfiltered, then through the filter):
#   quick's own:     0.02 / 0.44 / 0.40 / 0.48 (sum 1.34); 0.06 / 0.54 / 0.56 / 0.68 (+0.20 with 4)
#   bc_lambda 1:     0.54 / 0.88 / 0.84 / 0.90 (sum 3.16); 0.74 / 0.82 / 0.92 / 0.96 (+0.20 with 1)
#   bc_lambda 2.5:   0.36 / 0.82 / 0.74 / 0.94 (sum 2.86); 0.60 / 0.80 / 0.84 / 0.98 (+0.24 with 1)
# None meets criterion 4 on these games, so rule 3 takes the highest unfiltered sum:
# quick.yaml's CQL is now `bc_lambda: 1` at 4000 steps. Contact ends a game fall from
# 0.98-2.48 (quick's own) to 0.34-0.66. At 12 000 steps (not level, so not a budget) the term
# gives 0.72 / 0.86 / 0.98 / 1.00 with `bc_lambda: 1` and the filter adds 0.00 / 0.06 / 0.02 /
# 0.00 (docs/model.md, the quick profile's CQL bullet).
# `mmots run experiments/studies/cql/cql-bc.yaml`; `mmots outputs experiments/studies/cql/cql-bc.yaml` names the
# loss.csv and summary files.
name: cql-bc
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
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  cql-bc1-12000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, bc_lambda: 1, roles: [pursuer]}
  cql-bc25-12000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, bc_lambda: 2.5, roles: [pursuer]}
  # Added after the first run, by rule 2: both variants are level first at N = 4000 and at no
  # other N from 3000 to 12 000 (`loss-level.py`; `cql-bc1-12000`: pursuer 0 +0.8 % between
  # the end points and -6.9 % along the line, pursuer 1 -7.2 % and +0.5 %; `cql-bc25-12000`:
  # -2.9 % and -8.5 %, -8.4 % and -0.8 %).
  cql-bc1-4000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, bc_lambda: 1, roles: [pursuer]}
  cql-bc25-4000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, bc_lambda: 2.5, roles: [pursuer]}
  val-cql:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, label: cql (quick; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 29000000}
  val-cql-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, label: cql (quick; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 29000000, filter: true}
  val-cql-bc1-12000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc1-12000}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 1; 12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 29000000}
  val-cql-bc1-12000-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc1-12000}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 1; 12000 steps; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 29000000, filter: true}
  val-cql-bc25-12000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc25-12000}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 2.5; 12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 29000000}
  val-cql-bc25-12000-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc25-12000}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 2.5; 12000 steps; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 29000000, filter: true}
  val-cql-bc1-4000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc1-4000}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 1; 4000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 29000000}
  val-cql-bc1-4000-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc1-4000}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 1; 4000 steps; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 29000000, filter: true}
  val-cql-bc25-4000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc25-4000}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 2.5; 4000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 29000000}
  val-cql-bc25-4000-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc25-4000}
    params: {episodes: 50, policy: cql, label: cql (bc_lambda 2.5; 4000 steps; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 29000000, filter: true}
  summary:
    kind: summary
    inputs:
      evals: [val-cql, val-cql-filter, val-cql-bc1-12000, val-cql-bc1-12000-filter, val-cql-bc25-12000, val-cql-bc25-12000-filter, val-cql-bc1-4000, val-cql-bc1-4000-filter, val-cql-bc25-4000, val-cql-bc25-4000-filter]
sweeps:
  stages.val-cql.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-filter.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc1-12000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc1-12000-filter.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc25-12000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc25-12000-filter.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc1-4000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc1-4000-filter.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc25-4000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc25-4000-filter.params.pursuers: [1, 2, 3, 4]
