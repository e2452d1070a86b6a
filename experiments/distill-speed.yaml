# A floor on the far pursuers' speed in the distillation's teacher (issue 13, criterion 2's
# mean). docs/model.md, "Stage-2 training games that start far, why a far pursuer slows, and a
# scripted teacher for it": with 4 pursuers most of the distilled expert's penalty steps are
# paid 250-350 m from the evader by pursuers that slow to 0.4-1 m/s, without turning, before a
# vortex's danger region, and drift into an obstacle's or a wall's 15 m. A scripted teacher
# beyond 150 or 250 m (experiments/distill-far.yaml) took the expert's steering away and was
# not adopted. Here the expert keeps its steering: `far_speed: {distance: D, min: 2.0}` raises
# the teacher's speed command of a pursuer farther than D from the evader to at least 2 m/s
# (the stage-2 evader's speed) before the filter, which keeps clear of the danger regions and
# the obstacles, so that the teacher goes round where the expert stalls. Within D the teacher
# is the filtered expert, as before. Variants on quick's distill (its other params, the
# near-teammate games included): `distill-speed100` (D = 100 m) and `distill-speed200`
# (D = 200 m). Each distilled expert plays (its mean action, unfiltered) 200 stage-2 games a
# cell with 1-4 pursuers, from the training seeds 0, 1 and 2 (quick.yaml's and
# quick-seeds.yaml's trainings and quick's distillation: from their caches), on a twelfth set
# of validation games (`seed_offset: 15000000`).
# The rule, written before the run (distill-near.yaml's): take the variant with the highest
# sum of the 12 cells' mean reward a game (3 seeds x 4 numbers of pursuers), if (a) it is
# higher than quick's with each seed, (b) paired game by game (`python
# experiments/paired-diff.py experiments/distill-speed.yaml val12-quick val12-speed...`) the
# difference of the sums is at least 2 standard errors, and (c) no cell's capture rate falls
# by more than 0.05 against quick's; otherwise quick's distill stays. The evaluation seeds
# decide nothing.
# `mmots run experiments/distill-speed.yaml`, then `mmots outputs experiments/distill-speed.yaml`.
name: distill-speed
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
  distill-speed100:
    like: distill
    params: {far_speed: {distance: 100, min: 2.0}}
  distill-speed200:
    like: distill
    params: {far_speed: {distance: 200, min: 2.0}}
  val12-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 12), evader_policy: scripted, max_steps: 1000, seed_offset: 15000000}
  val12-speed100:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-speed100}
    params: {episodes: 200, policy: expert, label: expert distilled with its speed at least 2 m/s beyond 100 m (validation 12), evader_policy: scripted, max_steps: 1000, seed_offset: 15000000}
  val12-speed200:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-speed200}
    params: {episodes: 200, policy: expert, label: expert distilled with its speed at least 2 m/s beyond 200 m (validation 12), evader_policy: scripted, max_steps: 1000, seed_offset: 15000000}
  summary:
    kind: summary
    inputs:
      evals: [val12-quick, val12-speed100, val12-speed200]
sweeps:
  seed: [0, 1, 2]
  stages.val12-quick.params.pursuers: [1, 2, 3, 4]
  stages.val12-speed100.params.pursuers: [1, 2, 3, 4]
  stages.val12-speed200.params.pursuers: [1, 2, 3, 4]
