# Two more draws of quick's own distillation (issue 13, criterion 2's mean). Every lever of
# the distillation so far that raised seeds 0 and 1 lowered seed 2 (width 256 on four
# validation sets, the barrier term at weight 10; docs/model.md, "Wider students" and "A
# barrier term in the fit"), and the rules asked each seed not to fall. A distillation is one
# draw: its DAgger games after round 0 and its fits' minibatches follow its seeds, so another
# draw of the same setting from the same expert is another student. `reroll: k` (new) moves
# every seed of the distillation by k x 100 000 000; `distill-reroll1` and `distill-reroll2`
# are quick's distill otherwise. They play the seventeenth and eighteenth validation sets
# (`seed_offset: 20000000` and `21000000`, 200 games a cell), which quick's distilled expert
# has played in experiments/studies/distillation/distill-barrier.yaml (the same instances, from the cache).
# This is a measurement, not a choice: how far apart two draws of one setting are, seed by
# seed and in the units the rules use (`scripts/py experiments/studies/distillation/paired-diff.py
# experiments/studies/distillation/distill-reroll.yaml val17-quick val17-reroll1`, and so on), against the
# differences the levers made. Nothing is adopted from it. The evaluation seeds decide nothing.
# Result (summed means of the four cells, seeds 0 / 1 / 2; draw 1 is quick's):
#   set 17: draw 1 -116 / +64 / +1 946 (+1 894); draw 2 +1 623 / +1 005 / +854 (+3 481);
#           draw 3 +954 / +1 349 / +1 534 (+3 837);
#   set 18: draw 1 +1 208 / +1 084 / +2 136 (+4 428); draw 2 +1 677 / +1 226 / +1 517
#           (+4 421); draw 3 +1 310 / +976 / +1 693 (+3 979).
# Paired against draw 1 on set 17: draw 2 +1 587 (SE 1 172, z 1.4), by seed +1 738 (z 2.6) /
# +941 (z 1.2) / -1 092 (z -1.9); draw 3 +1 943 (SE 1 225, z 1.6), by seed +1 069 / +1 285 /
# -411. On set 18: draw 2 -7 (z 0.0), draw 3 -448 (z -0.4); seed 2 lower by 618 and 443.
# Draw 1, the one every lever was compared with, has the lowest seed-0 sum of the three on
# both sets and the highest seed-2 sum on both: another draw of quick's own setting is
# "higher with seeds 0 and 1 and lower with seed 2", the pattern that refused width 256 and
# the barrier term. 10 min 19 s.
# Then, written after that result and before its run, a measurement again: two more draws of
# distill-barrier.yaml's weight 10 (`distill-barrier10-reroll1`, `-reroll2`) on the
# seventeenth set, so that the barrier term's three draws can be set beside quick's three.
# Result: seeds 0 / 1 / 2 +2 255 / +2 468 / +659 (draw 1, distill-barrier.yaml's instances),
# +2 373 / +2 178 / -968, +2 358 / +1 577 / +1 629 (sums +5 382, +3 584, +5 563). Against
# quick's three draws, game by game on the means of the three (`python
# experiments/studies/distillation/paired-diff.py experiments/studies/distillation/distill-reroll.yaml
# val17-quick,val17-reroll1,val17-reroll2
# val17-barrier10,val17-barrier10-reroll1,val17-barrier10-reroll2`): +1 509 / +1 269 / -1 005
# (standard errors of the games 420 / 448 / 590), the sum +1 772 (SE 852, z 2.1). Seeds 0
# and 1 gain on every draw; seed 2 loses on average; every draw's capture rate with 1 pursuer
# is lower (0.71-0.815 against 0.82-0.875). 8 min 29 s.
# `mmots run experiments/studies/distillation/distill-reroll.yaml`, then `mmots outputs experiments/studies/distillation/distill-reroll.yaml`.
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
  distill-barrier10:
    like: distill
    params: {barrier_weight: 10}
  distill-barrier10-reroll1:
    like: distill
    params: {barrier_weight: 10, reroll: 1}
  distill-barrier10-reroll2:
    like: distill
    params: {barrier_weight: 10, reroll: 2}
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
  val17-barrier10:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier10}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 10 (validation 17), evader_policy: scripted, max_steps: 1000, seed_offset: 20000000}
  val17-barrier10-reroll1:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier10-reroll1}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 10 draw 2 (validation 17), evader_policy: scripted, max_steps: 1000, seed_offset: 20000000}
  val17-barrier10-reroll2:
    kind: evaluate
    inputs: {scenario: scenario, model: distill-barrier10-reroll2}
    params: {episodes: 200, policy: expert, label: expert distilled with a barrier term of weight 10 draw 3 (validation 17), evader_policy: scripted, max_steps: 1000, seed_offset: 20000000}
  summary:
    kind: summary
    inputs:
      evals: [val17-quick, val17-reroll1, val17-reroll2, val18-quick, val18-reroll1, val18-reroll2, val17-barrier10, val17-barrier10-reroll1, val17-barrier10-reroll2]
sweeps:
  seed: [0, 1, 2]
  stages.val17-quick.params.pursuers: [1, 2, 3, 4]
  stages.val17-reroll1.params.pursuers: [1, 2, 3, 4]
  stages.val17-reroll2.params.pursuers: [1, 2, 3, 4]
  stages.val18-quick.params.pursuers: [1, 2, 3, 4]
  stages.val18-reroll1.params.pursuers: [1, 2, 3, 4]
  stages.val18-reroll2.params.pursuers: [1, 2, 3, 4]
  stages.val17-barrier10.params.pursuers: [1, 2, 3, 4]
  stages.val17-barrier10-reroll1.params.pursuers: [1, 2, 3, 4]
  stages.val17-barrier10-reroll2.params.pursuers: [1, 2, 3, 4]
