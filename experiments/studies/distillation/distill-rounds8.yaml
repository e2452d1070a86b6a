# More DAgger rounds in the distillation, against three draws of quick's (issue 13, criterion
# 2's mean). With the barrier term (quick.yaml's distill since 2026-12-21) the costly games
# left are mostly far pursuers that slow near a hazard (experiments/studies/distillation/barrier-pooled.yaml's
# `rollout-4`). More rounds (`rounds: 8`, 5 in quick) add games played by the student itself,
# so its set holds more of its own far-and-slow states with the filter's label (experiments/
# distill-rounds.yaml tried 10 rounds on the first distillation, one draw a side). Three draws of
# each (`reroll` 0, 1, 2; quick's draw 1 is the main job's `distill`) play (their mean action,
# unfiltered) 200 stage-2 games a cell with 1-4 pursuers, from the training seeds 0, 1 and 2,
# on a twentieth set of validation games (`seed_offset: 23000000`), which no model has played.
# The rule, written before the run (distill-draws.yaml's): quick.yaml's and quick-seeds.yaml's
# distill take `rounds: 8` (with the main job and its docs regenerated) if, by `python
# experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-rounds8.yaml
# val20-quick,val20-quick-r1,val20-quick-r2 val20-rounds8,val20-rounds8-r1,val20-rounds8-r2`
# (each game's reward the mean of a side's three draws), (a) the difference of the sums of the
# 12 cells is at least 2 of the games' and the draws' standard errors together (the script's
# last line), (b) no seed's difference is below -2 of that seed's standard errors, and (c) no
# cell's capture rate, the mean of the three draws', is lower than quick's by more than 0.05;
# otherwise quick's distill stays. The evaluation seeds decide nothing. The cost: 8 rounds take
# about 1.6 times the distillation's time, on the main job's critical path.
# Result (2026-12-21, 19 min 37 s on the Zen 4 machine, the trainings and quick's draw 1
# cached): summed means of the 12 cells, quick's three draws +5 931 / +4 192 / +6 473, 8
# rounds' +8 146 / +6 202 / +8 744. The difference +2 165; by seed +204 (SE 222, z 0.9) /
# +1 404 (SE 359, z 3.9) / +557 (SE 303, z 1.8); the games' standard error 520, the draws'
# 1 031, together 1 155: **z 1.88, so (a) fails** and quick's distill stays at 5 rounds. (b)
# holds (every seed higher), and (c) holds (the largest fall of a capture rate 0.022, seed 2
# with 1 pursuer). Collision penalty steps a game with 2-4 pursuers, means of three draws,
# fall in 8 of the 9 cells (seed 1: 1.38 / 1.68 / 1.55 to 0.36 / 0.85 / 0.60), and the draws'
# spread, not the games', is what keeps z under 2. Each 8-round distillation took 150-173 s
# (5 rounds: about 106 s).
# `mmots run experiments/studies/distillation/distill-rounds8.yaml`, then `mmots outputs experiments/studies/distillation/distill-rounds8.yaml`.
name: distill-rounds8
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
  # quick.yaml's and quick-seeds.yaml's distill (the same keys), and two more draws of it.
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params:
      {rounds: 5, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}, barrier_weight: 1}
  distill-r1:
    like: distill
    params: {reroll: 1}
  distill-r2:
    like: distill
    params: {reroll: 2}
  # The lever: 8 DAgger rounds instead of 5, three draws.
  rounds8:
    like: distill
    params: {rounds: 8}
  rounds8-r1:
    like: distill
    params: {rounds: 8, reroll: 1}
  rounds8-r2:
    like: distill
    params: {rounds: 8, reroll: 2}
  val20-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 20), evader_policy: scripted, max_steps: 1000, seed_offset: 23000000}
  val20-quick-r1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-r1}
    params: {episodes: 200, policy: expert, label: expert distilled draw 2 (validation 20), evader_policy: scripted, max_steps: 1000, seed_offset: 23000000}
  val20-quick-r2:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-r2}
    params: {episodes: 200, policy: expert, label: expert distilled draw 3 (validation 20), evader_policy: scripted, max_steps: 1000, seed_offset: 23000000}
  val20-rounds8:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds (validation 20), evader_policy: scripted, max_steps: 1000, seed_offset: 23000000}
  val20-rounds8-r1:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r1}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 2 (validation 20), evader_policy: scripted, max_steps: 1000, seed_offset: 23000000}
  val20-rounds8-r2:
    kind: evaluate
    inputs: {scenario: scenario, model: rounds8-r2}
    params: {episodes: 200, policy: expert, label: expert distilled in 8 rounds draw 3 (validation 20), evader_policy: scripted, max_steps: 1000, seed_offset: 23000000}
  summary:
    kind: summary
    inputs:
      evals: [val20-quick, val20-quick-r1, val20-quick-r2, val20-rounds8, val20-rounds8-r1, val20-rounds8-r2]
sweeps:
  seed: [0, 1, 2]
  stages.val20-quick.params.pursuers: [1, 2, 3, 4]
  stages.val20-quick-r1.params.pursuers: [1, 2, 3, 4]
  stages.val20-quick-r2.params.pursuers: [1, 2, 3, 4]
  stages.val20-rounds8.params.pursuers: [1, 2, 3, 4]
  stages.val20-rounds8-r1.params.pursuers: [1, 2, 3, 4]
  stages.val20-rounds8-r2.params.pursuers: [1, 2, 3, 4]
