# MAISAC of the quick profile (experiments/quick.yaml: the same training scenario, settings and
# selection) trained from three seeds, each expert, suboptimal checkpoint and random pursuers
# evaluated with 1 to 4 pursuers against the scripted evader. Seed 0's instances have the keys
# of quick.yaml's, so they come from the cache after a run of it. One summary per seed
# (`mmots outputs experiments/quick-seeds.yaml` lists them). About 3 minutes on a 2-core
# machine after quick.yaml (176 s here).
name: quick-seeds
seed: 0
scenario: {base: simple}
stages:
  scenario: {kind: scenario}
  training-scenario:
    kind: scenario
    params: {base: simple, overrides: {spawn: {min_separation: 40}, reward: {w_approach: 0.2}}}
  train:
    kind: maisac
    inputs: {scenario: training-scenario, selection: scenario}
    params:
      episodes: 200
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      select: {every: 10, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 20, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-suboptimal:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 20, policy: suboptimal, evader_policy: scripted, max_steps: 1000}
  eval-random:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 20, policy: random, evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-suboptimal, eval-random]
sweeps:
  seed: [0, 1, 2]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-suboptimal.params.pursuers: [1, 2, 3, 4]
  stages.eval-random.params.pursuers: [1, 2, 3, 4]
