# The corrected states weighted in the distillation (issue 13, criterion 2's mean). The
# distilled expert of quick.yaml still pays eq 18's collision penalty in a few games with 2-4
# pursuers, and neither more DAgger (experiments/studies/distillation/distill-rounds.yaml) nor a wider teacher
# (experiments/studies/distillation/distill-margin.yaml) changed that beyond the spread of a few games. The rows
# where the filter changes the teacher's command, the states near a hazard, are 5-10 % of the
# set (quick.yaml's distill.csv, `corrected_share`), so the squared error the student is fitted
# by is mostly about states where nothing is at stake. Two variants put each such row into the
# set k times (`corrected_weight`, stages/kinds/src/distill.rs): `distill-w4` (k = 4) and
# `distill-w10` (k = 10); the rest as quick.yaml's distill (5 rounds of 10 games with each of
# 1-4 pursuers, 3000 fit steps a round). All three are played by their mean action,
# unfiltered, in 50 stage-2 games a cell with 1-4 pursuers, from the training seeds 0, 1 and 2,
# on a fourth set of validation games that no spec has played (`seed_offset: 7000000`).
# The rule, written before the run: quick.yaml (and quick-seeds.yaml) take the variant whose
# mean reward summed over the four cells and the three seeds is highest, if it is higher than
# quick's distill with each of the three seeds and no cell's capture rate falls by more than
# 0.10; otherwise quick's distill stays. The evaluation seeds decide nothing.
# Result (summed means of seeds 0 / 1 / 2): distill -2 151 / -2 153 / +1 928 (sum -2 375),
# distill-w4 -1 273 / -1 214 / +1 616 (sum -871), distill-w10 -338 / -1 748 / +2 253 (sum +167,
# the highest); distill-w10's capture rates are within 0.06 of distill's in every cell (seed 2
# with 3 pursuers 0.92 against 0.98). distill-w10 is higher than quick's distill with all three
# seeds, so it is adopted: quick.yaml's and quick-seeds.yaml's distill take `corrected_weight:
# 10`. Its collision penalty steps a game, summed over the cells: 7.6 / 10.3 / 1.7 against
# distill's 9.2 / 10.3 / 3.3.
# `mmots run experiments/studies/distillation/distill-weight.yaml`, then `mmots outputs experiments/studies/distillation/distill-weight.yaml`.
name: distill-weight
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
  distill-w4:
    like: distill
    params: {corrected_weight: 4}
  distill-w10:
    like: distill
    params: {corrected_weight: 10}
  val4-distilled:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 50, policy: expert, label: expert distilled (validation 4), evader_policy: scripted, max_steps: 1000, seed_offset: 7000000}
  val4-distilled-w4:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-w4}
    params: {episodes: 50, policy: expert, label: expert distilled with corrected rows 4 times (validation 4), evader_policy: scripted, max_steps: 1000, seed_offset: 7000000}
  val4-distilled-w10:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-w10}
    params: {episodes: 50, policy: expert, label: expert distilled with corrected rows 10 times (validation 4), evader_policy: scripted, max_steps: 1000, seed_offset: 7000000}
  summary:
    kind: summary
    inputs:
      evals: [val4-distilled, val4-distilled-w4, val4-distilled-w10]
sweeps:
  seed: [0, 1, 2]
  stages.val4-distilled.params.pursuers: [1, 2, 3, 4]
  stages.val4-distilled-w4.params.pursuers: [1, 2, 3, 4]
  stages.val4-distilled-w10.params.pursuers: [1, 2, 3, 4]
