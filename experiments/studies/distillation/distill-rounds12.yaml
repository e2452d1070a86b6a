# Twelve DAgger rounds against the main job's eight (issue 13, criterion 2's mean). With 8
# rounds (quick.yaml's distill since the last regeneration of 2026-12-21) seed 0's mean with 4
# pursuers is about 0 on fresh games (experiments/studies/distillation/rounds8-fresh.yaml: -64 ± 565), and the
# long penalty stretches left are mostly far pursuers that slow near a hazard. 8 rounds
# against 5 made them rarer (experiments/studies/distillation/distill-rounds8-draws.yaml); this asks whether 4 more
# do it again. Five draws a side: quick's 8-round draws 3-7 (`reroll` 3 to 7, the same keys as
# distill-rounds8-draws.yaml's `rounds8-r3`..`r7`, cached) against 12 rounds with the same
# rerolls, each playing (its mean action, unfiltered) 200 stage-2 games a cell with 1-4
# pursuers, from the training seeds 0, 1 and 2, on a twenty-third set of validation games
# (`seed_offset: 26000000`), which no model has played.
# The rule, written before the run (distill-rounds8-draws.yaml's): quick.yaml's and
# quick-seeds.yaml's distill take `rounds: 12` (with the main job and its docs regenerated,
# which the next round must do if it passes) if, by `scripts/py experiments/studies/distillation/paired-diff.py
# experiments/studies/distillation/distill-rounds12.yaml
# val23-rounds8-r3,val23-rounds8-r4,val23-rounds8-r5,val23-rounds8-r6,val23-rounds8-r7
# val23-rounds12-r3,val23-rounds12-r4,val23-rounds12-r5,val23-rounds12-r6,val23-rounds12-r7`
# (each game's reward the mean of a side's five draws), (a) the difference of the sums of the
# 12 cells is at least 2 of the games' and the draws' standard errors together (the script's
# last line), (b) no seed's difference is below -2 of that seed's standard errors, and (c) no
# cell's capture rate, the mean of the five draws' (`scripts/py experiments/studies/distillation/draw-captures.py` with
# the same two stage lists), is lower than 8 rounds' by more than
# 0.05; otherwise the distill stays at 8 rounds. The evaluation seeds decide nothing. The
# cost: about 20 s a round on the main job's critical path.
# Result (2026-12-21, 28 min 15 s on the Zen 4 machine, the trainings and the 8-round draws
# cached): summed means of the 12 cells, 8 rounds' five draws +7 102 / +6 901 / +5 891 /
# +4 909 / +5 853, 12 rounds' +7 896 / +8 102 / +8 538 / +6 820 / +7 770. The difference
# +1 694; by seed +289 (SE 227, z 1.3) / +983 (SE 253, z 3.9) / +422 (SE 175, z 2.4); the
# games' standard error 382, the draws' 488, together 620: **z 2.73, so (a) holds**; (b)
# holds (every seed higher) and (c) holds (the largest fall of a capture rate 0.012, seed 2
# with 1 pursuer). **It passes**: the distill is to take `rounds: 12`. The round that ran
# this had no time left to regenerate the main job; the next one did (2026-12-21: quick.yaml
# and quick-seeds.yaml take `rounds: 12`, and experiments/studies/distillation/rounds12-fresh.yaml plays the
# adopted experts on fresh games).
# Collision penalty steps a game with 2-4 pursuers (means of five draws) fall in 8 of the 9
# cells (seed 1 with 4 pursuers 2.66 to 1.55). Each 12-round distillation took 161-209 s,
# two at a time (8 rounds: 117-154 s in distill-rounds8-draws.yaml's run).
# `mmots run experiments/studies/distillation/distill-rounds12.yaml`, then `mmots outputs experiments/studies/distillation/distill-rounds12.yaml`.
name: distill-rounds12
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
  # quick.yaml's distill before 8 rounds; only the template of the draws below.
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params:
      {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}, barrier_weight: 1}
  rounds8-r3:
    like: distill
    params: {rounds: 8, reroll: 3}
  rounds8-r4:
    like: distill
    params: {rounds: 8, reroll: 4}
  rounds8-r5:
    like: distill
    params: {rounds: 8, reroll: 5}
  rounds8-r6:
    like: distill
    params: {rounds: 8, reroll: 6}
  rounds8-r7:
    like: distill
    params: {rounds: 8, reroll: 7}
  # The lever: 12 DAgger rounds instead of 8, the same five draws.
  rounds12-r3:
    like: distill
    params: {rounds: 12, reroll: 3}
  rounds12-r4:
    like: distill
    params: {rounds: 12, reroll: 4}
  rounds12-r5:
    like: distill
    params: {rounds: 12, reroll: 5}
  rounds12-r6:
    like: distill
    params: {rounds: 12, reroll: 6}
  rounds12-r7:
    like: distill
    params: {rounds: 12, reroll: 7}
  val23-rounds8-r3:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r3}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 4 (validation 23), evader_policy: scripted, max_steps: 1000, seed_offset: 26000000}
  val23-rounds8-r4:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r4}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 5 (validation 23), evader_policy: scripted, max_steps: 1000, seed_offset: 26000000}
  val23-rounds8-r5:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r5}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 6 (validation 23), evader_policy: scripted, max_steps: 1000, seed_offset: 26000000}
  val23-rounds8-r6:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r6}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 7 (validation 23), evader_policy: scripted, max_steps: 1000, seed_offset: 26000000}
  val23-rounds8-r7:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r7}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 8 (validation 23), evader_policy: scripted, max_steps: 1000, seed_offset: 26000000}
  val23-rounds12-r3:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds12-r3}
    params: {episodes: 200, policy: expert, label: expert distilled in 12 rounds draw 4 (validation 23), evader_policy: scripted, max_steps: 1000, seed_offset: 26000000}
  val23-rounds12-r4:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds12-r4}
    params: {episodes: 200, policy: expert, label: expert distilled in 12 rounds draw 5 (validation 23), evader_policy: scripted, max_steps: 1000, seed_offset: 26000000}
  val23-rounds12-r5:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds12-r5}
    params: {episodes: 200, policy: expert, label: expert distilled in 12 rounds draw 6 (validation 23), evader_policy: scripted, max_steps: 1000, seed_offset: 26000000}
  val23-rounds12-r6:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds12-r6}
    params: {episodes: 200, policy: expert, label: expert distilled in 12 rounds draw 7 (validation 23), evader_policy: scripted, max_steps: 1000, seed_offset: 26000000}
  val23-rounds12-r7:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds12-r7}
    params: {episodes: 200, policy: expert, label: expert distilled in 12 rounds draw 8 (validation 23), evader_policy: scripted, max_steps: 1000, seed_offset: 26000000}
  summary:
    kind: summary
    inputs:
      evals: [val23-rounds8-r3, val23-rounds8-r4, val23-rounds8-r5, val23-rounds8-r6, val23-rounds8-r7, val23-rounds12-r3, val23-rounds12-r4, val23-rounds12-r5, val23-rounds12-r6, val23-rounds12-r7]
sweeps:
  seed: [0, 1, 2]
  stages.val23-rounds8-r3.params.pursuers: [1, 2, 3, 4]
  stages.val23-rounds8-r4.params.pursuers: [1, 2, 3, 4]
  stages.val23-rounds8-r5.params.pursuers: [1, 2, 3, 4]
  stages.val23-rounds8-r6.params.pursuers: [1, 2, 3, 4]
  stages.val23-rounds8-r7.params.pursuers: [1, 2, 3, 4]
  stages.val23-rounds12-r3.params.pursuers: [1, 2, 3, 4]
  stages.val23-rounds12-r4.params.pursuers: [1, 2, 3, 4]
  stages.val23-rounds12-r5.params.pursuers: [1, 2, 3, 4]
  stages.val23-rounds12-r6.params.pursuers: [1, 2, 3, 4]
  stages.val23-rounds12-r7.params.pursuers: [1, 2, 3, 4]
