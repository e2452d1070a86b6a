# Distilling the safety filter into the expert (issue 13, criterion 2's mean reward). On every
# seed the expert's IQM is above +900 while its mean is negative: a few games pay tens of
# collision penalty steps (400 each) near obstacles, walls and teammates (docs/model.md, "Where
# the collision penalty steps come from"). The CBF-QP filter keeps every learner clear of them
# (the report's `+ filter` rows: BC and MAIDT at >= 0 mean with their captures), but criterion
# 2 plays the actor's own mean action. `distill` (docs/model.md, "Distilling the safety filter
# into the expert") fits the expert's actors by DAgger to the filtered expert's commands in the
# states the games visit (5 rounds of 10 stage-2 games with each of 1-4 pursuers, on seeds of
# their own from 4 000 000; round 0 plays the filtered expert, later rounds the student
# unfiltered), so that the actor alone keeps the filter's clearance.
# Here quick's training from the training seeds 0, 1 and 2 (the caches of quick.yaml and
# quick-seeds.yaml), its expert and the distilled one, each played unfiltered by its mean
# action in 50 stage-2 games a cell with 1 to 4 pursuers on validation games that no
# selection, rollout, distillation or evaluation played (`seed_offset: 3000000`).
# The rule, written before the run: quick.yaml (and quick-seeds.yaml) take the distilled expert
# (its data sets and its evaluations read `distill`) if, on these validation games, its mean
# reward summed over the four cells is higher than the expert's with all three seeds, and no
# cell's capture rate falls by more than 0.10. The evaluation seeds decide nothing.
# `mmots run experiments/studies/distillation/distill.yaml`, then `mmots outputs experiments/studies/distillation/distill.yaml`.
name: distill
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
  val-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, label: expert (validation), evader_policy: scripted, max_steps: 1000, seed_offset: 3000000}
  val-distilled:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 50, policy: expert, label: expert distilled (validation), evader_policy: scripted, max_steps: 1000, seed_offset: 3000000}
  summary:
    kind: summary
    inputs:
      evals: [val-expert, val-distilled]
sweeps:
  seed: [0, 1, 2]
  stages.val-expert.params.pursuers: [1, 2, 3, 4]
  stages.val-distilled.params.pursuers: [1, 2, 3, 4]
