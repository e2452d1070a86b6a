# Distillation games where the teammates are (issue 13, criterion 2's mean). After the
# weighted distillation (experiments/studies/distillation/distill-weight.yaml) most of the distilled expert's
# collision penalty steps are pairs of pursuers within 15 m of each other in games with 3 and 4
# pursuers (experiments/studies/distillation/causes-distilled.yaml: 98 of 112 and 214 of 251 steps), while its
# distillation spends a quarter of its games on 1 pursuer, where no teammate is. Two variants
# keep about the games a round (40) and move them to where the teammates are: `distill-p234`,
# 13 games with each of 2, 3 and 4 pursuers; `distill-p34`, 20 with each of 3 and 4; the rest
# as quick.yaml's distill (5 rounds, the corrected rows 10 times, 3000 fit steps a round).
# All three are played by their mean action, unfiltered, in 50 stage-2 games a cell with 1-4
# pursuers, from the training seeds 0, 1 and 2, on a fifth set of validation games that no
# spec has played (`seed_offset: 8000000`).
# The rule, written before the run: quick.yaml (and quick-seeds.yaml) take the variant whose
# mean reward summed over the four cells and the three seeds is highest, if it is higher than
# quick's distill with each of the three seeds and no cell's capture rate falls by more than
# 0.10; otherwise quick's distill stays. The evaluation seeds decide nothing.
# Result (summed means of seeds 0 / 1 / 2): distill -1 805 / +2 246 / +133 (sum +573),
# distill-p234 -637 / +601 / +2 820 (sum +2 785, the highest), distill-p34 -3 178 / -298 /
# +2 481 (sum -995); captures within 0.06 of distill's everywhere. The highest is below
# quick's distill with seed 1, so neither is adopted: quick's distill stays. Again single
# cells move by up to 2 000 either way, a few games' worth in 50.
# `mmots run experiments/studies/distillation/distill-teammates.yaml`, then `mmots outputs experiments/studies/distillation/distill-teammates.yaml`.
name: distill-teammates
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
  distill-p234:
    like: distill
    params: {pursuers: [2, 3, 4], episodes: 13}
  distill-p34:
    like: distill
    params: {pursuers: [3, 4], episodes: 20}
  val5-distilled:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 50, policy: expert, label: expert distilled (validation 5), evader_policy: scripted, max_steps: 1000, seed_offset: 8000000}
  val5-distilled-p234:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-p234}
    params: {episodes: 50, policy: expert, label: expert distilled on games of 2-4 pursuers (validation 5), evader_policy: scripted, max_steps: 1000, seed_offset: 8000000}
  val5-distilled-p34:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-p34}
    params: {episodes: 50, policy: expert, label: expert distilled on games of 3 and 4 pursuers (validation 5), evader_policy: scripted, max_steps: 1000, seed_offset: 8000000}
  summary:
    kind: summary
    inputs:
      evals: [val5-distilled, val5-distilled-p234, val5-distilled-p34]
sweeps:
  seed: [0, 1, 2]
  stages.val5-distilled.params.pursuers: [1, 2, 3, 4]
  stages.val5-distilled-p234.params.pursuers: [1, 2, 3, 4]
  stages.val5-distilled-p34.params.pursuers: [1, 2, 3, 4]
