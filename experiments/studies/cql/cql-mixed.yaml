# CQL on the expert and the suboptimal data together (issue 13, criteria 3 and 4). With the
# 12-round expert, quick.yaml's CQL (3000 steps on the expert data) is not level by
# loss-level.py (the least-squares lines over its last fifth fall by 10.2 % and 12.7 %), and
# the safety filter adds 0.18 and 0.20 to its capture rate with 3 and 4 pursuers, because it
# ends 2.1-2.3 games in contact where BC ends 0.1-0.2. `experiments/studies/cql/data-penalties.py` says why
# a critic of the expert data cannot know what a hazard costs: 0.29 % of seed 0's expert rows
# pay a collision penalty and none a current penalty; the suboptimal data set has 2.66 %.
# CQL is meant for data of mixed quality (D4RL's "medium-expert" sets are two such sets
# concatenated), so this spec gives the offline stage a second data set (`extra_data`, new:
# the rows of both, docs/model.md "CQL on mixed data") and measures, on quick.yaml's data sets
# (the same keys: from its cache), two variants of 12 000 steps with quick.yaml's CQL settings
# (gap 5, critics at 1e-4, actor at 1e-3 after 2000 steps of BC's squared error, hidden 64,
# batch 64):
#   `cql-expert-12000`: on the expert data, as quick.yaml's (cql-budget-25.yaml's budget rule,
#   applied again to the 12-round expert's data);
#   `cql-mixed-12000`: on the expert and the suboptimal data.
# The first N steps of a run are those of an N-step run, so each loss.csv says criterion 3 at
# every budget.
# The rule, written and committed before the run:
# 1. A variant's budget N is the smallest N (in 1000s, from 3000 to 12 000, above its
#    `bc_start`) at which `scripts/py experiments/studies/cql/loss-level.py LOSS.csv 3000,4000,...,12000`
#    says "level"; a variant with none is out.
# 2. Each variant left is trained N steps and played in 50 games a cell with 1 to 4 pursuers
#    on a twenty-fifth set of games no model has played (`seed_offset: 28000000`), without
#    and with the safety filter (stages added below after the first run, `cql-...-N`,
#    `val-cql-...-N` and `val-cql-...-N-filter`; at N = 12 000 the first run's models).
# 3. quick.yaml's CQL takes one of the variants left: first those whose capture rate through
#    the filter is within 0.15 of the unfiltered one in every cell (criterion 4 on these
#    games), and among them (or among all, if none is) the one with the highest unfiltered
#    capture rate summed over the four cells. If no variant is left, quick.yaml's CQL stays as
#    it is and criterion 3 stays unmet. If the mixed variant is taken, Fig 13's CQL learns
#    from both data sets while MAIDT and BC learn from the expert's, and the report's label
#    says so. The evaluation seeds decide nothing.
# `val-cql` and `val-cql-filter` play quick.yaml's own CQL (`cql-expert`, its key) on the same
# games, and `val-cql-expert-12000(-filter)` and `val-cql-mixed-12000(-filter)` the 12 000-step
# models; they decide nothing unless rule 1 gives N = 12 000.
# Result (2026-12-21, 11 min 45 s for the first run, 3 min 41 s for rule 2's stages):
# `cql-expert-12000` is level at N = 4000 only, `cql-mixed-12000` at no N (rule 1), so quick.yaml's
# CQL takes 4000 steps on the expert data (rule 3; it is the only variant left). On these
# games it captures in 0.02 / 0.38 / 0.40 / 0.52 (sum 1.32; quick's 3000 steps 1.78) and
# through the filter in 0.10 / 0.40 / 0.74 / 0.72, so criterion 4 is not met here (+0.34 with
# 3 pursuers). The mixed data's CQL at 12 000 steps captures in 0.16 / 0.28 / 0.56 / 0.42,
# with 0.66-2.00 contact ends a game against 0.78-1.24 for the expert data's: the mixed data
# do not teach it to avoid hazards (docs/model.md, "The quick profile", CQL).
# `mmots run experiments/studies/cql/cql-mixed.yaml`; `mmots outputs experiments/studies/cql/cql-mixed.yaml` names the
# loss.csv and summary files.
name: cql-mixed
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
  # The same training, stopped after the round that holds the suboptimal checkpoint (the same
  # weights, docs/pipeline.md "A stage like another"), so that the suboptimal data, its MAIDT
  # and their evaluations run while `train` goes on.
  train-suboptimal:
    like: train
    params: {stop: suboptimal}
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
  suboptimal-data:
    kind: rollout
    inputs: {scenario: scenario, model: train-suboptimal}
    params: {episodes: 40, policy: suboptimal, evader_policy: scripted, pursuers: 2, max_steps: 1000, dataset: quick-suboptimal}
  cql-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 3000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  cql-expert-12000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  cql-mixed-12000:
    kind: offline
    inputs: {data: expert-data, extra_data: suboptimal-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  # Added after the first run, by rule 2: `cql-expert-12000` is level first at N = 4000 (both
  # pursuers, `loss-level.py`: pursuer 0 -3.6 % between the end points and -8.9 % along the
  # line, pursuer 1 -8.3 % and -1.9 %), and at no other N from 3000 to 12 000;
  # `cql-mixed-12000` at no N, so it is out.
  cql-expert-4000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  val-cql:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, label: cql (quick; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 28000000}
  val-cql-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, label: cql (quick; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 28000000, filter: true}
  val-cql-expert-12000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert-12000}
    params: {episodes: 50, policy: cql, label: cql (expert data; 12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 28000000}
  val-cql-expert-12000-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert-12000}
    params: {episodes: 50, policy: cql, label: cql (expert data; 12000 steps; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 28000000, filter: true}
  val-cql-mixed-12000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-mixed-12000}
    params: {episodes: 50, policy: cql, label: cql (expert + suboptimal data; 12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 28000000}
  val-cql-mixed-12000-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-mixed-12000}
    params: {episodes: 50, policy: cql, label: cql (expert + suboptimal data; 12000 steps; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 28000000, filter: true}
  val-cql-expert-4000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert-4000}
    params: {episodes: 50, policy: cql, label: cql (expert data; 4000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 28000000}
  val-cql-expert-4000-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert-4000}
    params: {episodes: 50, policy: cql, label: cql (expert data; 4000 steps; filter; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 28000000, filter: true}
  summary:
    kind: summary
    inputs:
      evals: [val-cql, val-cql-filter, val-cql-expert-12000, val-cql-expert-12000-filter, val-cql-mixed-12000, val-cql-mixed-12000-filter, val-cql-expert-4000, val-cql-expert-4000-filter]
sweeps:
  stages.val-cql.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-filter.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-expert-12000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-expert-12000-filter.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-mixed-12000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-mixed-12000-filter.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-expert-4000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-expert-4000-filter.params.pursuers: [1, 2, 3, 4]
