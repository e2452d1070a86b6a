# Eight DAgger rounds judged again, on fresh draws and a fresh set (issue 13, criterion 2's
# mean). experiments/studies/distillation/distill-rounds8.yaml found 8 rounds (`rounds: 8`, 5 in quick; with the
# barrier term on both sides) higher on every seed, by +2 165 over the 12 cells, but z 1.88
# with the draws' spread in the error (1 031, twice the games' 520), under its rule's 2, so it
# was not adopted. Its note asked for a second judgement with the rule written first, a fresh
# set and more draws a side. Here: five draws a side that no run has drawn (`reroll` 3, 4, 5,
# 6, 7, for quick's distill and for 8 rounds alike), each playing (its mean action,
# unfiltered) 200 stage-2 games a cell with 1-4 pursuers, from the training seeds 0, 1 and 2,
# on a twenty-first set of validation games (`seed_offset: 24000000`), which no model has
# played. The draws 0-2 of distill-rounds8.yaml are left out, so that this judgement shares
# neither games nor draws with the one before it.
# The rule, written before the run (distill-draws.yaml's and distill-rounds8.yaml's):
# quick.yaml's and quick-seeds.yaml's distill take `rounds: 8` (with the main job and its docs
# regenerated) if, by `scripts/py experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-rounds8-draws.yaml
# val21-quick-r3,val21-quick-r4,val21-quick-r5,val21-quick-r6,val21-quick-r7
# val21-rounds8-r3,val21-rounds8-r4,val21-rounds8-r5,val21-rounds8-r6,val21-rounds8-r7`
# (each game's reward the mean of a side's five draws), (a) the difference of the sums of the
# 12 cells is at least 2 of the games' and the draws' standard errors together (the script's
# last line), (b) no seed's difference is below -2 of that seed's standard errors, and (c) no
# cell's capture rate, the mean of the five draws' (`scripts/py experiments/studies/distillation/draw-captures.py` with
# the same two stage lists), is lower than quick's by more than 0.05;
# otherwise quick's distill stays at 5 rounds. The evaluation seeds decide nothing. The cost:
# an 8-round distillation took 150-173 s against about 106 s, on the main job's critical path.
# Result (2026-12-21, 32 min 52 s on the Zen 4 machine, the trainings cached): summed means of
# the 12 cells, quick's five draws +1 709 / +4 286 / +5 994 / +4 682 / +2 619, 8 rounds'
# +6 584 / +6 483 / +6 329 / +7 830 / +6 162. The difference +2 820; by seed +1 658 (SE 356,
# z 4.7) / +424 (SE 236, z 1.8) / +737 (SE 244, z 3.0); the games' standard error 492, the
# draws' 817, together 953: **z 2.96, so (a) holds**; (b) holds (every seed higher), and (c)
# holds (the largest fall of a capture rate 0.006, seed 0 with 1 pursuer and seed 1 with 2 and
# seed 2 with 3). **Adopted**: quick.yaml's and quick-seeds.yaml's distill take `rounds: 8`.
# Collision penalty steps a game with 2-4 pursuers (means of five draws) fall in 7 of the 9
# cells (seed 0: 1.52 / 2.36 / 3.47 to 0.53 / 0.92 / 1.76). Each 8-round distillation took
# 117-154 s, a 5-round one 68-85 s, two at a time.
# `mmots run experiments/studies/distillation/distill-rounds8-draws.yaml`, then `mmots outputs experiments/studies/distillation/distill-rounds8-draws.yaml`.
name: distill-rounds8-draws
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
  # quick.yaml's and quick-seeds.yaml's distill (the same keys); it is not evaluated here, only
  # the template of the draws below.
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params:
      {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}, barrier_weight: 1}
  distill-r3:
    like: distill
    params: {reroll: 3}
  distill-r4:
    like: distill
    params: {reroll: 4}
  distill-r5:
    like: distill
    params: {reroll: 5}
  distill-r6:
    like: distill
    params: {reroll: 6}
  distill-r7:
    like: distill
    params: {reroll: 7}
  # The lever: 8 DAgger rounds instead of 5, five fresh draws.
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
  val21-quick-r3:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-r3}
    params: {episodes: 200, policy: expert, label: expert distilled draw 4 (validation 21), evader_policy: scripted, max_steps: 1000, seed_offset: 24000000}
  val21-quick-r4:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-r4}
    params: {episodes: 200, policy: expert, label: expert distilled draw 5 (validation 21), evader_policy: scripted, max_steps: 1000, seed_offset: 24000000}
  val21-quick-r5:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-r5}
    params: {episodes: 200, policy: expert, label: expert distilled draw 6 (validation 21), evader_policy: scripted, max_steps: 1000, seed_offset: 24000000}
  val21-quick-r6:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-r6}
    params: {episodes: 200, policy: expert, label: expert distilled draw 7 (validation 21), evader_policy: scripted, max_steps: 1000, seed_offset: 24000000}
  val21-quick-r7:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-r7}
    params: {episodes: 200, policy: expert, label: expert distilled draw 8 (validation 21), evader_policy: scripted, max_steps: 1000, seed_offset: 24000000}
  val21-rounds8-r3:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r3}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 4 (validation 21), evader_policy: scripted, max_steps: 1000, seed_offset: 24000000}
  val21-rounds8-r4:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r4}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 5 (validation 21), evader_policy: scripted, max_steps: 1000, seed_offset: 24000000}
  val21-rounds8-r5:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r5}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 6 (validation 21), evader_policy: scripted, max_steps: 1000, seed_offset: 24000000}
  val21-rounds8-r6:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r6}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 7 (validation 21), evader_policy: scripted, max_steps: 1000, seed_offset: 24000000}
  val21-rounds8-r7:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r7}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 8 (validation 21), evader_policy: scripted, max_steps: 1000, seed_offset: 24000000}
  summary:
    kind: summary
    inputs:
      evals: [val21-quick-r3, val21-quick-r4, val21-quick-r5, val21-quick-r6, val21-quick-r7, val21-rounds8-r3, val21-rounds8-r4, val21-rounds8-r5, val21-rounds8-r6, val21-rounds8-r7]
sweeps:
  seed: [0, 1, 2]
  stages.val21-quick-r3.params.pursuers: [1, 2, 3, 4]
  stages.val21-quick-r4.params.pursuers: [1, 2, 3, 4]
  stages.val21-quick-r5.params.pursuers: [1, 2, 3, 4]
  stages.val21-quick-r6.params.pursuers: [1, 2, 3, 4]
  stages.val21-quick-r7.params.pursuers: [1, 2, 3, 4]
  stages.val21-rounds8-r3.params.pursuers: [1, 2, 3, 4]
  stages.val21-rounds8-r4.params.pursuers: [1, 2, 3, 4]
  stages.val21-rounds8-r5.params.pursuers: [1, 2, 3, 4]
  stages.val21-rounds8-r6.params.pursuers: [1, 2, 3, 4]
  stages.val21-rounds8-r7.params.pursuers: [1, 2, 3, 4]
