# Where the distilled expert's collision penalty steps come from (issue 13, criterion 2's
# mean; causes-25.yaml did the same for the expert before distillation): 40 games of
# quick.yaml's distilled expert (`distill`, with the corrected rows 10 times) with 2, 3 and 4
# pursuers on the rollout seeds (not the evaluation's), whose penalty steps
# `scripts/py experiments/tools/penalty-causes.py DATA.parquet` sorts by what they were near. The
# training and the distillation were quick.yaml's when it was written (the same keys); `causes`
# is the distillation before the near-teammate games, `causes-near` the one after
# (experiments/studies/distillation/distill-near.yaml; quick.yaml's since). Results (penalty steps; near an
# obstacle / a wall / a teammate / unattributed; games with any):
#   causes, 2 / 3 / 4 pursuers: 0; 112 (9 / 0 / 98 / 5; 3 games); 251 (30 / 0 / 214 / 7; 4).
#   causes-near: 106 (0 / 0 / 102 / 4; 1 game); 53 (50 / 0 / 0 / 3; 2); 156 (130 / 22 / 0 / 4;
#   4). Teammate steps 312 -> 102 over the three, obstacles and walls 39 -> 202: on 40 games
#   a cell the total moves little (363 -> 315), and between causes.
#   causes-near-4 (200 games with 4 pursuers): 317 steps in 9 games, 242 near an obstacle, 66
#   near a wall, 9 unattributed, **none near a teammate**; the worst 63, 55, 45, 41. `mmots run
# experiments/studies/distillation/causes-distilled.yaml`, then `mmots outputs experiments/studies/distillation/causes-distilled.yaml`
# for the rollouts' files.
name: causes-distilled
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
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params: {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10}
  causes:
    kind: rollout
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 40, policy: expert, evader_policy: scripted, max_steps: 1000}
  # The distillation with the near-teammate games (experiments/studies/distillation/distill-near.yaml's rule
  # adopted it; quick.yaml's `distill` since), on the same games.
  distill-near:
    like: distill
    params: {near_teammates: {episodes: 20, min: 8, max: 25}}
  causes-near:
    kind: rollout
    inputs: {scenario: scenario, model: distill-near}
    params: {episodes: 40, policy: expert, evader_policy: scripted, max_steps: 1000}
  # 200 games with 4 pursuers, where the negative cells of the main job and its seeds are.
  causes-near-4:
    kind: rollout
    inputs: {scenario: scenario, model: distill-near}
    params: {episodes: 200, policy: expert, evader_policy: scripted, pursuers: 4, max_steps: 1000}
sweeps:
  stages.causes.params.pursuers: [2, 3, 4]
  stages.causes-near.params.pursuers: [2, 3, 4]
