# Adopting width-256 students, by a rule written for it (issue 13, criterion 2's mean). On three
# validation sets fresh students of width 256 (`student_hidden: 256`) summed more than quick's
# distill: paired z 3.2, 1.3 and 1.6 (experiments/studies/distillation/distill-student.yaml, sets 13 and 14;
# experiments/studies/distillation/distill-widened.yaml, set 15), 3.5 together; pooled over those 600 games a cell
# their mean is >= 0 in all 12 cells, quick's in 9. The rule those sets were played under
# asked for a higher sum with each seed, and seed 2's was lower on all three (paired z -0.7,
# -1.8, -1.7), so it refused width 256 each time. The last round's note (issue 13, stop 38)
# wrote down, before this set existed, the rule this spec plays: it asks for the whole to be
# higher beyond noise and no seed to be lower beyond noise, rather than every seed higher.
# `distill-wide256` is the same instances as distill-student.yaml's (from the cache); both it
# and quick's distilled expert play (their mean action, unfiltered) 200 stage-2 games a cell
# with 1-4 pursuers, from the training seeds 0, 1 and 2, on a sixteenth set of validation
# games (`seed_offset: 19000000`), which no model has played.
# The rule, written before the run: quick.yaml's and quick-seeds.yaml's distill take
# `student_hidden: 256` if, paired game by game (`scripts/py experiments/studies/distillation/paired-diff.py
# experiments/studies/distillation/distill-adopt.yaml val16-quick val16-wide256`), (a) the difference of the sums
# of the 12 cells' mean reward a game (3 seeds x 4 numbers of pursuers) is at least 2 of its
# standard errors, (b) no seed's difference of its 4 cells' sums is below -2 of that seed's
# standard errors, and (c) no cell's capture rate falls by more than 0.05 against quick's;
# otherwise quick's distill stays. The evaluation seeds decide nothing.
# `mmots run experiments/studies/distillation/distill-adopt.yaml`, then `mmots outputs experiments/studies/distillation/distill-adopt.yaml`.
name: distill-adopt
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
  distill-wide256:
    like: distill
    params: {student_hidden: 256}
  val16-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 16), evader_policy: scripted, max_steps: 1000, seed_offset: 19000000}
  val16-wide256:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-wide256}
    params: {episodes: 200, policy: expert, label: expert distilled into a fresh student of width 256 (validation 16), evader_policy: scripted, max_steps: 1000, seed_offset: 19000000}
  summary:
    kind: summary
    inputs:
      evals: [val16-quick, val16-wide256]
sweeps:
  seed: [0, 1, 2]
  stages.val16-quick.params.pursuers: [1, 2, 3, 4]
  stages.val16-wide256.params.pursuers: [1, 2, 3, 4]
