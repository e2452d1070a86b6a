# CQL's actor, warm-started by BC's squared error (issue 13, criteria 3 and 4). quick.yaml's
# CQL captures in 0.08 / 0.12 / 0.18 / 0.20 of the validation games with 1-4 pursuers while BC,
# on the same expert data, captures in 0.86-1.00 of the main job's. experiments/studies/cql/cql-warm.yaml
# found that a warm start by likelihood (Kumar et al. 2020's code) does not bring CQL's
# tanh-Gaussian actor near the expert, even at BC's rate (0.22-0.64). This spec tries the fit
# BC itself uses, the squared error of the mean action (`bc_fit: mse`, the entropy term kept),
# on quick.yaml's expert data (the same keys: from the cache). Two variants, each 12 000 steps,
# the rest as quick.yaml's CQL (gap 5, critics at 1e-4, hidden 64, batch 64):
# `cql-a1e4-mse6000` (actor at 1e-4, warm start 6000 steps: cql-warm.yaml's likelihood variant
# with the other fit) and `cql-a1e3-mse2000` (actor at 1e-3, warm start 2000 steps: BC's rate and
# about its length, then the critics at the same rate). The first N steps of a run are those of
# an N-step run, so each loss.csv says criterion 3 at every budget. `cql-a1e3-mse2000-2000` is the
# second variant's warm start alone (2000 steps); it decides nothing, it says what the fit gave
# before the critics took over. Each is played in 50 games a cell with 1 to 4 pursuers on the
# validation games (the selection seeds, `seed_offset: 2000000`), beside quick.yaml's own CQL
# (`cql`, its key: from experiments/studies/cql/cql-warm.yaml's cache).
# The rule, written before the run:
# 1. A variant's budget N is the smallest N (in 1000s, from 2000 to 12 000, above its
#    `bc_start`) at which `scripts/py experiments/studies/cql/loss-level.py LOSS.csv 2000,3000,...,12000` says
#    "level"; a variant with none is out.
# 2. Each variant left is trained N steps and played on the same validation games (stages added
#    below after the first run, `cql-...-N` and `val-cql-...-N`; at N = 12 000 the first run's).
# 3. quick.yaml's CQL takes the variant (at its N) with the highest validation capture rate
#    summed over the four cells, if that sum is higher than quick.yaml's CQL's (0.58); otherwise
#    quick.yaml's CQL stays as it is. N <= 12 000 keeps CQL within 1.5x its present steps (on the
#    AVX-512 AMD, 230 s for 8000: the main job stays under 25 minutes there). The evaluation
#    seeds decide nothing.
# `mmots run experiments/studies/cql/cql-mse.yaml`; `mmots outputs experiments/studies/cql/cql-mse.yaml` names the
# loss.csv and summary files.
name: cql-mse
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
  cql-a1e4-mse6000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.0001, bc_start: 6000, bc_fit: mse, roles: [pursuer]}
  cql-a1e3-mse2000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  cql-a1e3-mse2000-2000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 2000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  # Added after the first run, by rule 2: `cql-a1e3-mse2000` is level first at N = 3000 (both
  # pursuers, `loss-level.py`), and at 8000, and at no other N from 3000 to 12 000;
  # `cql-a1e4-mse6000` at no N, so it is out.
  cql-a1e3-mse2000-3000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 3000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, roles: [pursuer]}
  # Added after the adoption, to decide nothing: the likelihood fit (the default `bc_fit`) in
  # the adopted variant's place (actor 1e-3, 2000 warm steps), at 12 000 and 3000 steps, to
  # tell whether the fit matters once the actor follows the critics at this rate.
  cql-a1e3-lik2000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 12000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, roles: [pursuer]}
  cql-a1e3-lik2000-3000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 3000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, roles: [pursuer]}
  val-cql:
    kind: evaluate
    inputs: {scenario: scenario, model: cql}
    params: {episodes: 50, policy: cql, label: cql (quick; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-a1e4-mse6000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-a1e4-mse6000}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-4; warm start 6000 by mse; 12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-a1e3-mse2000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-a1e3-mse2000}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-3; warm start 2000 by mse; 12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-a1e3-mse2000-2000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-a1e3-mse2000-2000}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-3; the warm start by mse alone; 2000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-a1e3-mse2000-3000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-a1e3-mse2000-3000}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-3; warm start 2000 by mse; 3000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-a1e3-lik2000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-a1e3-lik2000}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-3; warm start 2000 by likelihood; 12000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  val-cql-a1e3-lik2000-3000:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-a1e3-lik2000-3000}
    params: {episodes: 50, policy: cql, label: cql (actor 1e-3; warm start 2000 by likelihood; 3000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  summary:
    kind: summary
    inputs:
      evals: [val-cql, val-cql-a1e4-mse6000, val-cql-a1e3-mse2000, val-cql-a1e3-mse2000-2000, val-cql-a1e3-mse2000-3000, val-cql-a1e3-lik2000, val-cql-a1e3-lik2000-3000]
sweeps:
  stages.val-cql.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-a1e4-mse6000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-a1e3-mse2000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-a1e3-mse2000-2000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-a1e3-mse2000-3000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-a1e3-lik2000.params.pursuers: [1, 2, 3, 4]
  stages.val-cql-a1e3-lik2000-3000.params.pursuers: [1, 2, 3, 4]
