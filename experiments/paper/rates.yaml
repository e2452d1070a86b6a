# What one unit of each paper-scale stage costs on this machine, for the core-hour estimates
# of experiments/paper/README.md, with Table I's settings (the `paper` profiles): MAISAC with
# hidden 256, batch 256, one update per vehicle per step, every vehicle learning; IPPO with
# hidden 256 and 2048-step rollouts; MAIDT with context 20, width 128, 3 layers, batch 64; BC;
# CQL with hidden 256, batch 256; 6000-step games of 4 pursuers played by the MAISAC actor and
# 64 games side by side played by MAIDT. A unit is an environment step (its history.csv or
# eval.parquet counts them: games end early, so lengths are measured, not assumed) or a
# gradient step (the difference of a short and a long run, without the start-up).
# `experiments/paper/estimate` runs it on a store of its own, one instance at a time.
name: rates
seed: 0
stages:
  scenario: {kind: scenario, params: {base: simple}}
  maisac:
    kind: maisac
    inputs: {scenario: scenario}
    params: {episodes: 4, max_steps: 6000, hidden: 256, batch: 256, warmup: 1000, replay: 500000, learn_evaders: true}
  ippo:
    kind: ippo
    inputs: {scenario: scenario}
    params: {episodes: 12, max_steps: 6000, hidden: 256, horizon: 2048}
  data:
    kind: rollout
    inputs: {scenario: scenario, model: maisac}
    params: {episodes: 4, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 500, dataset: rates-data}
  maidt-short:
    kind: offline
    inputs: {data: data}
    params: {algo: maidt, steps: 20, batch: 64, lr: 0.0001, context: 20, width: 128, layers: 3, roles: [pursuer]}
  maidt-long:
    kind: offline
    inputs: {data: data}
    params: {algo: maidt, steps: 60, batch: 64, lr: 0.0001, context: 20, width: 128, layers: 3, roles: [pursuer]}
  bc-short:
    kind: offline
    inputs: {data: data}
    params: {algo: bc, steps: 200, roles: [pursuer]}
  bc-long:
    kind: offline
    inputs: {data: data}
    params: {algo: bc, steps: 600, roles: [pursuer]}
  cql-short:
    kind: offline
    inputs: {data: data}
    params: {algo: cql, steps: 20, hidden: 256, batch: 256, roles: [pursuer]}
  cql-long:
    kind: offline
    inputs: {data: data}
    params: {algo: cql, steps: 60, hidden: 256, batch: 256, roles: [pursuer]}
  eval-sac:
    kind: evaluate
    inputs: {scenario: scenario, model: maisac}
    params: {episodes: 8, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 6000}
  eval-dt:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-short}
    params: {episodes: 64, policy: maidt, evader_policy: scripted, pursuers: 4, max_steps: 500}
  eval-filter:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 8, policy: scripted, pursuers: 4, max_steps: 6000, filter: true}
