# How many steps MAIDT trains (issue 13, docs/model.md "The quick profile"), chosen on
# validation games and not on the evaluation's: MAIDT at 3000, 6000 and 9000 steps on the
# quick profile's expert and suboptimal data sets (40 games each), each evaluated in 50 stage-2
# games with 1 to 4 pursuers on the selection seeds (`seed_offset: 2000000`, the games MAISAC's
# `select` picks its expert on: S + 2 000 000 + i, disjoint from the data sets' S + i and the
# evaluation's S + 1 000 000 + i). The rule, fixed before the run: quick.yaml takes the step
# count whose MAIDT on the expert data has the highest capture rate averaged over 1 to 4
# pursuers on these games (a tie: the fewer steps), for both data sets alike. The training, the
# data sets and the 3000- and 6000-step MAIDTs are quick.yaml's and data-size.yaml's own
# instances (cached after those); the 9000-step ones take about 13 minutes, two at once.
# `mmots run experiments/studies/offline-budget/maidt-steps.yaml`, then `mmots outputs experiments/studies/offline-budget/maidt-steps.yaml`.
name: maidt-steps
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
  complex:
    kind: scenario
    params: {base: complex, overrides: {observation: extended-vortex}}
  long:
    kind: scenario
    params: {base: simple, overrides: {name: simple-long, observation: extended-vortex, on_capture: respawn}}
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
  suboptimal-data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 40, policy: suboptimal, evader_policy: scripted, pursuers: 2, max_steps: 1000, dataset: quick-suboptimal}
  maidt-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: maidt, steps: 3000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  val-maidt-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert}
    params: {episodes: 50, policy: maidt, label: maidt (expert data; 3000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  maidt-expert-6000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: maidt, steps: 6000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  val-maidt-expert-6000:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert-6000}
    params: {episodes: 50, policy: maidt, label: maidt (expert data; 6000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  maidt-expert-9000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: maidt, steps: 9000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  val-maidt-expert-9000:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert-9000}
    params: {episodes: 50, policy: maidt, label: maidt (expert data; 9000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  maidt-suboptimal:
    kind: offline
    inputs: {data: suboptimal-data}
    params: {algo: maidt, steps: 3000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  val-maidt-suboptimal:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-suboptimal}
    params: {episodes: 50, policy: maidt, label: maidt (suboptimal data; 3000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  maidt-suboptimal-6000:
    kind: offline
    inputs: {data: suboptimal-data}
    params: {algo: maidt, steps: 6000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  val-maidt-suboptimal-6000:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-suboptimal-6000}
    params: {episodes: 50, policy: maidt, label: maidt (suboptimal data; 6000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  maidt-suboptimal-9000:
    kind: offline
    inputs: {data: suboptimal-data}
    params: {algo: maidt, steps: 9000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  val-maidt-suboptimal-9000:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-suboptimal-9000}
    params: {episodes: 50, policy: maidt, label: maidt (suboptimal data; 9000 steps; validation), evader_policy: scripted, max_steps: 1000, seed_offset: 2000000}
  summary:
    kind: summary
    inputs:
      evals: [val-maidt-expert, val-maidt-expert-6000, val-maidt-expert-9000, val-maidt-suboptimal, val-maidt-suboptimal-6000, val-maidt-suboptimal-9000]
sweeps:
  stages.val-maidt-expert.params.pursuers: [1, 2, 3, 4]
  stages.val-maidt-expert-6000.params.pursuers: [1, 2, 3, 4]
  stages.val-maidt-expert-9000.params.pursuers: [1, 2, 3, 4]
  stages.val-maidt-suboptimal.params.pursuers: [1, 2, 3, 4]
  stages.val-maidt-suboptimal-6000.params.pursuers: [1, 2, 3, 4]
  stages.val-maidt-suboptimal-9000.params.pursuers: [1, 2, 3, 4]
