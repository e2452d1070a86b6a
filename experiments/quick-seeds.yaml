# The quick profile's MAISAC, MAIDT and BC (experiments/quick.yaml: the same scenarios, settings,
# selection, distillation and data sets) from three seeds: each seed's MAISAC expert (the
# distilled one, and the one before it as `expert (not distilled)`), suboptimal checkpoint
# and random pursuers, and MAIDT and BC trained on each seed's data sets, are evaluated in 50
# stage-2 games with each of 1 to 4 pursuers against the scripted evader. Seed 0's instances
# have the keys of quick.yaml's, so they come from the cache after a run of it. One summary
# per seed (`mmots outputs experiments/quick-seeds.yaml` lists them).
name: quick-seeds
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
  # As in quick.yaml: the same training stopped at its suboptimal checkpoint, so that what
  # reads that checkpoint runs beside the training.
  train-suboptimal:
    like: train
    params: {stop: suboptimal}
  # The expert's pursuer actors taught the safety filter by DAgger (docs/model.md, "Distilling
  # the safety filter into the expert"; experiments/studies/distillation/distill.yaml's rule chose it; the barrier
  # term at weight 1, "A barrier term in the fit", by experiments/studies/distillation/distill-draws.yaml's rule;
  # 12 DAgger rounds, "More DAgger rounds, with the barrier term", by
  # experiments/studies/distillation/distill-rounds8-draws.yaml's rule (8 against 5) and then
  # experiments/studies/distillation/distill-rounds12.yaml's (12 against 8)):
  # the expert that the data sets, the evaluations and the report call `expert` is this one.
  distill:
    kind: distill
    inputs: {model: train, scenario: scenario}
    params:
      {rounds: 12, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, steps: 3000, batch: 256, lr: 0.0003, corrected_weight: 10,
       near_teammates: {episodes: 20, min: 8, max: 25}, barrier_weight: 1}
  expert-data:
    kind: rollout
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 40, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 1000, dataset: quick-expert}
  suboptimal-data:
    kind: rollout
    inputs: {scenario: scenario, model: train-suboptimal}
    params: {episodes: 40, policy: suboptimal, evader_policy: scripted, pursuers: 2, max_steps: 1000, dataset: quick-suboptimal}
  maidt-expert:
    kind: offline
    inputs: {data: expert-data, selection: scenario}
    params:
      {algo: maidt, steps: 6000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, gelu: exact, roles: [pursuer],
       select: {every: 1000, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, score: capture}}
  maidt-suboptimal:
    kind: offline
    inputs: {data: suboptimal-data, selection: scenario}
    params:
      {algo: maidt, steps: 6000, batch: 32, lr: 0.001, context: 10, width: 64, layers: 2, gelu: exact, roles: [pursuer],
       select: {every: 1000, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000, score: capture}}
  bc-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: bc, steps: 1000, roles: [pursuer]}
  eval-maidt-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert}
    params: {episodes: 50, policy: maidt, label: maidt (expert data), evader_policy: scripted, max_steps: 1000}
  eval-maidt-suboptimal:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-suboptimal}
    params: {episodes: 50, policy: maidt, label: maidt (suboptimal data), evader_policy: scripted, max_steps: 1000}
  eval-bc-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: bc-expert}
    params: {episodes: 50, policy: bc, evader_policy: scripted, max_steps: 1000}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: distill}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-expert-undistilled:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, label: expert (not distilled), evader_policy: scripted, max_steps: 1000}
  eval-suboptimal:
    kind: evaluate
    inputs: {scenario: scenario, model: train-suboptimal}
    params: {episodes: 50, policy: suboptimal, evader_policy: scripted, max_steps: 1000}
  eval-random:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 50, policy: random, evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-expert-undistilled, eval-suboptimal, eval-random, eval-maidt-expert, eval-maidt-suboptimal, eval-bc-expert]
sweeps:
  seed: [0, 1, 2]
  stages.eval-maidt-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-suboptimal.params.pursuers: [1, 2, 3, 4]
  stages.eval-bc-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-expert-undistilled.params.pursuers: [1, 2, 3, 4]
  stages.eval-suboptimal.params.pursuers: [1, 2, 3, 4]
  stages.eval-random.params.pursuers: [1, 2, 3, 4]
