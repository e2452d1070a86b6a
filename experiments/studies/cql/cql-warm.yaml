# CQL's actor, warm-started (issue 13, criteria 3 and 4). quick.yaml's CQL captures in 0.10 /
# 0.12 / 0.26 / 0.16 of the main job's games with 1-4 pursuers while BC, on the same expert
# data, captures in 0.86-1.00: its actor, at 3e-5 for 8000 steps, barely leaves its start.
# Kumar et al. 2020's own code starts the actor with behaviour cloning (`policy_eval_start`:
# for the first steps the actor loss is alpha log pi(a~|s) - log pi(a_data|s), the critics
# learn throughout) and runs it at 1e-4; this spec measures both on quick.yaml's expert data
# (the same keys: from its cache). Two variants, each 12 000 steps, the rest as quick.yaml's
# CQL (gap 5, critics at 1e-4, hidden 64, batch 64): `cql-a1e4` (the actor at 1e-4, no warm
# start: the control) and `cql-a1e4-bc6000` (and a warm start of 6000 steps, `bc_start`; at
# 1e-4 a shorter one leaves the actor far from the data, the unit test's rates suggest). The
# first N steps of a run are those of an N-step run, so each loss.csv says criterion 3 at
# every budget. Each is played at 12 000 steps in 50 games a cell with 1 to 4 pursuers on the
# validation games (the selection seeds, `seed_offset: 2000000`), not the evaluation's,
# beside quick.yaml's own CQL (`cql`, its key) on the same games.
# The rule, written before the run:
# 1. A variant's budget N is the smallest N (in 1000s, from 2000 to 12 000; for the warm start,
#    above its `bc_start`) at which `scripts/py experiments/studies/cql/loss-level.py LOSS.csv
#    2000,3000,...,12000` says "level"; a variant with none is out.
# 2. Each variant left is then trained N steps and played on the same validation games (stages
#    added below after the first run, named `cql-...-N` and `val-cql-...-N`; at N = 12 000 the
#    first run's).
# 3. quick.yaml's CQL takes the variant (at its N) with the highest validation capture rate
#    summed over the four cells, if that sum is higher than quick.yaml's CQL's and the cold
#    main job with it stays within 25 minutes; otherwise quick.yaml's CQL stays as it is. The
#    evaluation seeds decide nothing.
# `mmots run experiments/studies/cql/cql-warm.yaml`; `mmots outputs experiments/studies/cql/cql-warm.yaml` names the
# loss.csv and summary files.
name: cql-warm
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
    params: {algo: cql, steps: 8000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, roles: [pursuer]}
  cql-a1e4:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.0001, roles: [pursuer]}
  cql-a1e4-bc6000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.0001, bc_start: 6000, roles: [pursuer]}
  # Added after the first run, by rule 2: the control is level first at N = 3000; the warm
  # start at no N above 6000, so it is out. `cql-a1e4-bc6000-6000` is its actor at the end of
  # the warm start (6000 steps, all of them by likelihood), played to see what the warm start
  # gave before the critics took over; it decides nothing.
  cql-a1e4-3000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 3000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.0001, roles: [pursuer]}
  cql-a1e4-bc6000-6000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 6000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.0001, bc_start: 6000, roles: [pursuer]}
  # And the same likelihood fit at BC's rate (1e-3, 2000 steps, all of them the warm start),
  # to tell the rate from the fit; it decides nothing either.
  cql-bc-a1e3-2000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 2000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, roles: [pursuer]}
  val-cql-bc-a1e3-2000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-bc-a1e3-2000}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-3; 2000 steps; all the warm start; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-a1e4-3000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-a1e4-3000}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-4; 3000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-a1e4-bc6000-6000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-a1e4-bc6000-6000}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-4; the warm start's 6000 steps alone; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql:
    kind: evaluate
    inputs: {scenario: scenario, model: cql}
    params: {episodes: 50, policy: cql, label: cql (quick; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-a1e4:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-a1e4}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-4; 12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-a1e4-bc6000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-a1e4-bc6000}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-4; warm start 6000; 12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  summary:
    kind: summary
    inputs:
      evals: [val-cql, val-cql-a1e4, val-cql-a1e4-bc6000, val-cql-a1e4-3000, val-cql-a1e4-bc6000-6000, val-cql-bc-a1e3-2000]
sweeps:
  stages.val-cql.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-a1e4.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-a1e4-bc6000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-a1e4-3000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-a1e4-bc6000-6000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-bc-a1e3-2000.params.pursuers: [1, 2, 3, 4]
