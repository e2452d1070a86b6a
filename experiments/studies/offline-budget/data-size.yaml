# The size of the offline data sets (issue 13, docs/model.md "The quick profile"): MAIDT
# learns from 40 games of the quick profile's expert (quick.yaml's data set) and from 80 and 160,
# and from 80 games of the suboptimal checkpoint, and at 6000 steps instead of 3000 from 40 and
# 80 expert games and 40 suboptimal ones, each evaluated in 50 stage-2 games with 1 to 4
# pursuers on the evaluation seeds; BC on the same data beside it. The training, the data sets
# of 40 games, their 6000-step MAIDTs (quick.yaml's since maidt-steps.yaml chose 6000) and BC
# are quick.yaml's own instances (cached after the main job).
# About 15 minutes after the main job, two at once, in the reproducible mode.
# `mmots run experiments/studies/offline-budget/data-size.yaml`, then `mmots outputs experiments/studies/offline-budget/data-size.yaml`.
name: data-size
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
  expert-data-80:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 80, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 1000}
  expert-data-160:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 160, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 1000}
  suboptimal-data-80:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 80, policy: suboptimal, evader_policy: scripted, pursuers: 2, max_steps: 1000}
  maidt-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: maidt, steps: 3000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  maidt-suboptimal:
    kind: offline
    inputs: {data: suboptimal-data}
    params: {algo: maidt, steps: 3000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  maidt-expert-80:
    kind: offline
    inputs: {data: expert-data-80}
    params: {algo: maidt, steps: 3000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  maidt-expert-160:
    kind: offline
    inputs: {data: expert-data-160}
    params: {algo: maidt, steps: 3000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  maidt-suboptimal-80:
    kind: offline
    inputs: {data: suboptimal-data-80}
    params: {algo: maidt, steps: 3000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  bc-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: bc, steps: 1000, roles: [pursuer]}
  bc-expert-80:
    kind: offline
    inputs: {data: expert-data-80}
    params: {algo: bc, steps: 1000, roles: [pursuer]}
  bc-expert-160:
    kind: offline
    inputs: {data: expert-data-160}
    params: {algo: bc, steps: 1000, roles: [pursuer]}
  eval-maidt-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert}
    params: {episodes: 50, policy: maidt, label: maidt (expert data), evader_policy: scripted, max_steps: 1000}
  eval-maidt-suboptimal:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-suboptimal}
    params: {episodes: 50, policy: maidt, label: maidt (suboptimal data), evader_policy: scripted, max_steps: 1000}
  eval-maidt-expert-80:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert-80}
    params: {episodes: 50, policy: maidt, label: maidt (expert data; 80 games), evader_policy: scripted, max_steps: 1000}
  eval-maidt-expert-160:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert-160}
    params: {episodes: 50, policy: maidt, label: maidt (expert data; 160 games), evader_policy: scripted, max_steps: 1000}
  eval-maidt-suboptimal-80:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-suboptimal-80}
    params: {episodes: 50, policy: maidt, label: maidt (suboptimal data; 80 games), evader_policy: scripted, max_steps: 1000}
  eval-bc-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: bc-expert}
    params: {episodes: 50, policy: bc, evader_policy: scripted, max_steps: 1000}
  eval-bc-expert-80:
    kind: evaluate
    inputs: {scenario: scenario, model: bc-expert-80}
    params: {episodes: 50, policy: bc, label: bc (80 games), evader_policy: scripted, max_steps: 1000}
  eval-bc-expert-160:
    kind: evaluate
    inputs: {scenario: scenario, model: bc-expert-160}
    params: {episodes: 50, policy: bc, label: bc (160 games), evader_policy: scripted, max_steps: 1000}
  maidt-expert-6000:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: maidt, steps: 6000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  maidt-expert-80-6000:
    kind: offline
    inputs: {data: expert-data-80}
    params: {algo: maidt, steps: 6000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  eval-maidt-expert-6000:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert-6000}
    params: {episodes: 50, policy: maidt, label: maidt (expert data; 6000 steps), evader_policy: scripted, max_steps: 1000}
  eval-maidt-expert-80-6000:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert-80-6000}
    params: {episodes: 50, policy: maidt, label: maidt (expert data; 80 games; 6000 steps), evader_policy: scripted, max_steps: 1000}
  maidt-suboptimal-6000:
    kind: offline
    inputs: {data: suboptimal-data}
    params: {algo: maidt, steps: 6000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, roles: [pursuer]}
  eval-maidt-suboptimal-6000:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-suboptimal-6000}
    params: {episodes: 50, policy: maidt, label: maidt (suboptimal data; 6000 steps), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-maidt-expert, eval-maidt-suboptimal, eval-maidt-expert-80, eval-maidt-expert-160, eval-maidt-suboptimal-80, eval-bc-expert, eval-bc-expert-80, eval-bc-expert-160, eval-maidt-expert-6000, eval-maidt-expert-80-6000, eval-maidt-suboptimal-6000]
sweeps:
  stages.eval-maidt-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-suboptimal.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-expert-80.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-expert-160.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-suboptimal-80.params.pursuers: [1, 2, 3, 4]
  stages.eval-bc-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-bc-expert-80.params.pursuers: [1, 2, 3, 4]
  stages.eval-bc-expert-160.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-expert-6000.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-expert-80-6000.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-suboptimal-6000.params.pursuers: [1, 2, 3, 4]
