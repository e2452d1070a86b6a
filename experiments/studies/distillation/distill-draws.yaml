# A lever against three draws of the baseline, on a fresh set (issue 13, criterion 2's mean).
# experiments/studies/distillation/distill-reroll.yaml found that two draws of quick's own distillation (the same
# setting, other seeds: `reroll`) differ from it by up to 1 738 in a seed's sum on one set,
# in the pattern that refused every lever (seeds 0 and 1 higher, seed 2 lower), so a rule
# against one baseline draw partly tests the draw. This spec applies a rule written for
# several draws a side. The lever is the barrier term at weight 1 (`barrier_weight: 1`,
# docs/model.md, "A barrier term in the fit"): on the eighteenth set its one draw summed
# +1 048 over quick's one (z 1.0) with every cell >= 0 and captures within 0.04, and weight
# 10's cost in captures with 1 pursuer and on seed 2 held over three draws. Three draws of
# each (`reroll` 0, 1, 2; quick's and distill-reroll.yaml's draws and distill-barrier.yaml's
# `distill-barrier1` from the cache, two new draws of weight 1) play (their mean action,
# unfiltered) 200 stage-2 games a cell with 1-4 pursuers, from the training seeds 0, 1 and 2,
# on a nineteenth set of validation games (`seed_offset: 22000000`), which no model has
# played. Weight 10's three draws play it too and decide nothing.
# The rule, written before the run: quick.yaml's and quick-seeds.yaml's distill take
# `barrier_weight: 1` (with the main job and its docs regenerated) if, by `python
# experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-draws.yaml
# val19-quick,val19-quick-r1,val19-quick-r2 val19-barrier1,val19-barrier1-r1,val19-barrier1-r2`
# (each game's reward the mean of a side's three draws), (a) the difference of the sums of the
# 12 cells is at least 2 of the games' and the draws' standard errors together (the script's
# last line), (b) no seed's difference is below -2 of that seed's standard errors, and (c) no
# cell's capture rate, the mean of the three draws', is lower than quick's by more than 0.05;
# otherwise quick's distill stays. The evaluation seeds decide nothing.
# Result (summed means of the 12 cells; seeds 0 / 1 / 2 of the differences): quick's three
# draws -535, +1 488, -848; weight 1's +2 986, +3 831, +3 352. The difference +3 355, by seed
# +1 592 (SE 527, z 3.0) / +1 271 (SE 469, z 2.7) / +492 (SE 460, z 1.1); the games' standard
# error 843, the draws' 772, together 1 143: z 2.9. The largest fall of a capture rate (the
# mean of three draws) is 0.022 (seed 0, 1 pursuer). (a), (b) and (c) hold: **weight 1 is
# adopted** for quick.yaml and quick-seeds.yaml's distill, to take effect with the main job's
# regeneration. Collision penalty steps a game with 3 pursuers (means of three draws), seeds
# 0 / 1 / 2: 3.10 / 3.30 / 2.91 with quick's, 1.32 / 1.52 / 2.52 with weight 1. Weight 10
# (deciding nothing): +4 426, +2 657, +4 529; the difference +3 836, by seed +1 455 / +1 782
# / +599, z 2.5 with both errors; its captures fall by up to 0.072 (seed 0, 1 pursuer).
# 15 min 40 s.
# `mmots run experiments/studies/distillation/distill-draws.yaml`, then `mmots outputs experiments/studies/distillation/distill-draws.yaml`.
name: distill-draws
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
    params:
      {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}}
  distill-r1:
    like: distill
    params: {reroll: 1}
  distill-r2:
    like: distill
    params: {reroll: 2}
  distill-barrier1:
    like: distill
    params: {barrier_weight: 1}
  distill-barrier1-r1:
    like: distill
    params: {barrier_weight: 1, reroll: 1}
  distill-barrier1-r2:
    like: distill
    params: {barrier_weight: 1, reroll: 2}
  distill-barrier10:
    like: distill
    params: {barrier_weight: 10}
  distill-barrier10-r1:
    like: distill
    params: {barrier_weight: 10, reroll: 1}
  distill-barrier10-r2:
    like: distill
    params: {barrier_weight: 10, reroll: 2}
  val19-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 19), evader_policy: scripted, max_steps: 1000, seed_offset: 22000000}
  val19-quick-r1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-r1}
    params: {episodes: 200, policy: expert, label: expert distilled draw 2 (validation 19), evader_policy: scripted, max_steps: 1000, seed_offset: 22000000}
  val19-quick-r2:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-r2}
    params: {episodes: 200, policy: expert, label: expert distilled draw 3 (validation 19), evader_policy: scripted, max_steps: 1000, seed_offset: 22000000}
  val19-barrier1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier1}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 1 (validation 19), evader_policy: scripted, max_steps: 1000, seed_offset: 22000000}
  val19-barrier1-r1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier1-r1}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 1 draw 2 (validation 19), evader_policy: scripted, max_steps: 1000, seed_offset: 22000000}
  val19-barrier1-r2:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier1-r2}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 1 draw 3 (validation 19), evader_policy: scripted, max_steps: 1000, seed_offset: 22000000}
  val19-barrier10:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier10}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 10 (validation 19), evader_policy: scripted, max_steps: 1000, seed_offset: 22000000}
  val19-barrier10-r1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier10-r1}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 10 draw 2 (validation 19), evader_policy: scripted, max_steps: 1000, seed_offset: 22000000}
  val19-barrier10-r2:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier10-r2}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 10 draw 3 (validation 19), evader_policy: scripted, max_steps: 1000, seed_offset: 22000000}
  summary:
    kind: summary
    inputs:
      evals: [val19-quick, val19-quick-r1, val19-quick-r2, val19-barrier1, val19-barrier1-r1, val19-barrier1-r2, val19-barrier10, val19-barrier10-r1, val19-barrier10-r2]
sweeps:
  seed: [0, 1, 2]
  stages.val19-quick.params.pursuers: [1, 2, 3, 4]
  stages.val19-quick-r1.params.pursuers: [1, 2, 3, 4]
  stages.val19-quick-r2.params.pursuers: [1, 2, 3, 4]
  stages.val19-barrier1.params.pursuers: [1, 2, 3, 4]
  stages.val19-barrier1-r1.params.pursuers: [1, 2, 3, 4]
  stages.val19-barrier1-r2.params.pursuers: [1, 2, 3, 4]
  stages.val19-barrier10.params.pursuers: [1, 2, 3, 4]
  stages.val19-barrier10-r1.params.pursuers: [1, 2, 3, 4]
  stages.val19-barrier10-r2.params.pursuers: [1, 2, 3, 4]
