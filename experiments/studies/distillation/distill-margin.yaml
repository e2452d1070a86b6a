# A wider teacher for the distilled expert (issue 13, criterion 2's mean). The distilled
# expert of quick.yaml still pays eq 18's collision penalty in a few games with 2-4 pursuers
# (reports/quick/report.md: 2, 4 and 5 games of 50, r_C -1 144 / -2 592 / -1 216 a game, no
# vortex steps), and more DAgger did not help (experiments/studies/distillation/distill-rounds.yaml). The student
# imitates the filtered teacher only approximately, so a teacher that keeps exactly eq 18's
# 15 m (plus the filter's default margin of 1 m) leaves a student that strays inside it. Two
# variants widen the teacher's filter, the inflated radius of every obstacle and vehicle:
# `distill-m2`, margin 2 m; `distill-m3`, margin 3 m (the filter's `margin`, stages/safety;
# the evaluations' filter keeps 1 m). A larger margin would keep a pursuer's look-ahead point
# 15 + m + 4 m from the evader's and so block captures head on (capture at 25 m, eq 20).
# All three are played by their mean action, unfiltered, in 50 stage-2 games a cell with 1-4
# pursuers, from the training seeds 0, 1 and 2, on a third set of validation games that no
# spec has played (`seed_offset: 6000000`).
# The rule, written before the run: quick.yaml (and quick-seeds.yaml) take the variant whose
# mean reward summed over the four cells and the three seeds is highest, if it is higher than
# quick's distill with each of the three seeds and no cell's capture rate falls by more than
# 0.10; otherwise quick's distill stays. The evaluation seeds decide nothing.
# Result (summed means of seeds 0 / 1 / 2): distill +242 / -600 / -876 (sum -1 233),
# distill-m2 +605 / +205 / -1 694 (sum -884, the highest), distill-m3 -32 / +11 / -1 353 (sum
# -1 374); captures within 0.06 of distill's everywhere. The highest is below quick's distill
# with seed 2, so neither is adopted: quick's distill stays. As with distill-rounds.yaml, the
# variants move single cells by up to 2 000 either way, a few games' worth in 50.
# `mmots run experiments/studies/distillation/distill-margin.yaml`, then `mmots outputs experiments/studies/distillation/distill-margin.yaml`.
name: distill-margin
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
  distill-m2:
    like: distill
    params: {filter: {margin: 2.0}}
  distill-m3:
    like: distill
    params: {filter: {margin: 3.0}}
  val3-distilled:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 50, policy: expert, label: expert distilled (validation 3), evader_policy: scripted, max_steps: 1000, seed_offset: 6000000}
  val3-distilled-m2:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-m2}
    params: {episodes: 50, policy: expert, label: expert distilled with a teacher margin of 2 m (validation 3), evader_policy: scripted, max_steps: 1000, seed_offset: 6000000}
  val3-distilled-m3:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-m3}
    params: {episodes: 50, policy: expert, label: expert distilled with a teacher margin of 3 m (validation 3), evader_policy: scripted, max_steps: 1000, seed_offset: 6000000}
  summary:
    kind: summary
    inputs:
      evals: [val3-distilled, val3-distilled-m2, val3-distilled-m3]
sweeps:
  seed: [0, 1, 2]
  stages.val3-distilled.params.pursuers: [1, 2, 3, 4]
  stages.val3-distilled-m2.params.pursuers: [1, 2, 3, 4]
  stages.val3-distilled-m3.params.pursuers: [1, 2, 3, 4]
