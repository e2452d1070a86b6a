# Two more draws of quick's own distillation (issue 13, criterion 2's mean). Every lever of
# the distillation so far that raised seeds 0 and 1 lowered seed 2 (width 256 on four
# validation sets, the barrier term at weight 10; docs/model.md, "Wider students" and "A
# barrier term in the fit"), and the rules asked each seed not to fall. A distillation is one
# draw: its DAgger games after round 0 and its fits' minibatches follow its seeds, so another
# draw of the same setting from the same expert is another student. `reroll: k` (new) moves
# every seed of the distillation by k x 100 000 000; `distill-reroll1` and `distill-reroll2`
# are quick's distill otherwise. They play the seventeenth and eighteenth validation sets
# (`seed_offset: 20000000` and `21000000`, 200 games a cell), which quick's distilled expert
# has played in experiments/distill-barrier.yaml (the same instances, from the cache).
# This is a measurement, not a choice: how far apart two draws of one setting are, seed by
# seed and in the units the rules use (`python experiments/paired-diff.py
# experiments/distill-reroll.yaml val17-quick val17-reroll1`, and so on), against the
# differences the levers made. Nothing is adopted from it. The evaluation seeds decide nothing.
# `mmots run experiments/distill-reroll.yaml`, then `mmots outputs experiments/distill-reroll.yaml`.
name: distill-reroll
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
  distill-reroll1:
    like: distill
    params: {reroll: 1}
  distill-reroll2:
    like: distill
    params: {reroll: 2}
  val17-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 17), evader_policy: scripted, max_steps: 1000, seed_offset: 20000000}
  val17-reroll1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-reroll1}
    params: {episodes: 200, policy: expert, label: expert distilled draw 2 (validation 17), evader_policy: scripted, max_steps: 1000, seed_offset: 20000000}
  val17-reroll2:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-reroll2}
    params: {episodes: 200, policy: expert, label: expert distilled draw 3 (validation 17), evader_policy: scripted, max_steps: 1000, seed_offset: 20000000}
  val18-quick:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 200, policy: expert, label: expert distilled (validation 18), evader_policy: scripted, max_steps: 1000, seed_offset: 21000000}
  val18-reroll1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-reroll1}
    params: {episodes: 200, policy: expert, label: expert distilled draw 2 (validation 18), evader_policy: scripted, max_steps: 1000, seed_offset: 21000000}
  val18-reroll2:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-reroll2}
    params: {episodes: 200, policy: expert, label: expert distilled draw 3 (validation 18), evader_policy: scripted, max_steps: 1000, seed_offset: 21000000}
  summary:
    kind: summary
    inputs:
      evals: [val17-quick, val17-reroll1, val17-reroll2, val18-quick, val18-reroll1, val18-reroll2]
sweeps:
  seed: [0, 1, 2]
  stages.val17-quick.params.pursuers: [1, 2, 3, 4]
  stages.val17-reroll1.params.pursuers: [1, 2, 3, 4]
  stages.val17-reroll2.params.pursuers: [1, 2, 3, 4]
  stages.val18-quick.params.pursuers: [1, 2, 3, 4]
  stages.val18-reroll1.params.pursuers: [1, 2, 3, 4]
  stages.val18-reroll2.params.pursuers: [1, 2, 3, 4]
