# More DAgger for the distilled expert (issue 13, criterion 2's mean). quick.yaml's `distill`
# (5 rounds of 10 games with each of 1-4 pursuers; experiments/studies/distillation/distill.yaml) left the worst
# games with 3 and 4 pursuers, and in its own rounds the student, unfiltered, scored far below
# the filtered teacher (distill.csv). Two variants give the student more of its own states:
# `distill-r10`, 10 rounds; `distill-e20`, 20 games a cell a round. Each costs about twice the
# stage's time (about 45 s more on the main job's critical path here). All three are played
# by their mean action in 50 stage-2 games a cell with 1-4 pursuers, from the training seeds
# 0, 1 and 2, on a second set of validation games that no spec has played
# (`seed_offset: 5000000`; distill.yaml's rule was read on the games from 3 000 000).
# The rule, written before the run: quick.yaml (and quick-seeds.yaml) take the variant whose
# mean reward summed over the four cells and the three seeds is highest, if it is higher than
# quick's distill with each of the three seeds and no cell's capture rate falls by more than
# 0.10; otherwise quick's distill stays. The evaluation seeds decide nothing.
# Result (summed means of seeds 0 / 1 / 2): distill -510 / -478 / +528, distill-r10 -1 141 /
# +295 / +1 284 (sum +438, the highest), distill-e20 +634 / -1 714 / +1 118 (sum +38). The
# highest is below quick's distill with seed 0, so neither is adopted: quick's distill stays.
# `mmots run experiments/studies/distillation/distill-rounds.yaml`, then `mmots outputs experiments/studies/distillation/distill-rounds.yaml`.
name: distill-rounds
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
    params: {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003}
  distill-r10:
    like: distill
    params: {rounds: 10}
  distill-e20:
    like: distill
    params: {episodes: 20}
  val2-distilled:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 50, policy: expert, label: expert distilled (validation 2), evader_policy: scripted, max_steps: 1000, seed_offset: 5000000}
  val2-distilled-r10:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-r10}
    params: {episodes: 50, policy: expert, label: expert distilled 10 rounds (validation 2), evader_policy: scripted, max_steps: 1000, seed_offset: 5000000}
  val2-distilled-e20:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-e20}
    params: {episodes: 50, policy: expert, label: expert distilled 20 games a round (validation 2), evader_policy: scripted, max_steps: 1000, seed_offset: 5000000}
  summary:
    kind: summary
    inputs:
      evals: [val2-distilled, val2-distilled-r10, val2-distilled-e20]
sweeps:
  seed: [0, 1, 2]
  stages.val2-distilled.params.pursuers: [1, 2, 3, 4]
  stages.val2-distilled-r10.params.pursuers: [1, 2, 3, 4]
  stages.val2-distilled-e20.params.pursuers: [1, 2, 3, 4]
