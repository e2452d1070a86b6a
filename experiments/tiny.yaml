# The learning chain at a tiny scale, in seconds: MAISAC, an expert data set, MAIDT, BC and CQL
# on it, evaluations with 1 and 4 pursuers, and a report. Its lockfile is committed, made in the
# reproducible numeric mode, and `mmots verify experiments/tiny.yaml` recomputes it from an empty
# store: on any x86-64 machine every output digest should be the committed one (CI checks it).
# tests/learning.rs runs it too. Its MAIDT uses the exact GELU, which ATen hands to oneDNN, so
# that the check covers oneDNN's kernel choice too (docs/guide.md, "The same bytes on every
# machine"). Its CQL starts with quick.yaml's warm start (3 steps by BC's squared error, then 2
# following the critics), so that the check covers both of CQL's actor losses.
name: tiny
seed: 3
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {spawn: {min_separation: 40}}}}
  train:
    kind: maisac
    inputs: {scenario: scenario}
    params: {episodes: 2, max_steps: 80, hidden: 16, batch: 16, warmup: 40, replay: 1000}
  data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 2, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 80, dataset: tiny-expert}
  maidt:
    kind: offline
    inputs: {data: data}
    params: {algo: maidt, steps: 6, batch: 4, context: 4, width: 16, layers: 1, gelu: exact, roles: [pursuer]}
  bc:
    kind: offline
    inputs: {data: data}
    params: {algo: bc, steps: 20, hidden: 16, batch: 16}
  cql:
    kind: offline
    inputs: {data: data}
    params: {algo: cql, steps: 5, hidden: 16, batch: 16, bc_start: 3, bc_fit: mse}
  eval-maidt:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt}
    params: {episodes: 2, policy: maidt, evader_policy: scripted, max_steps: 60}
  eval-bc:
    kind: evaluate
    inputs: {scenario: scenario, model: bc}
    params: {episodes: 2, policy: bc, evader_policy: scripted, max_steps: 60, filter: true}
  eval-cql:
    kind: evaluate
    inputs: {scenario: scenario, model: cql}
    params: {episodes: 2, policy: cql, evader_policy: scripted, max_steps: 60}
  tracks:
    kind: rollout
    inputs: {scenario: scenario, model: maidt}
    params: {episodes: 1, policy: maidt, evader_policy: scripted, pursuers: 4, max_steps: 60}
  report:
    kind: report
    inputs: {histories: [train], losses: [maidt, bc, cql], evals: [eval-maidt, eval-bc, eval-cql], tracks: [tracks]}
    params: {title: Tiny, smooth: 1, bootstrap: 200}
sweeps:
  stages.eval-maidt.params.pursuers: [1, 4]
  stages.eval-bc.params.pursuers: [1, 4]
  stages.eval-cql.params.pursuers: [1, 4]
