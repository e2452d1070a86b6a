# The safety levers of the competent-learner work (issue 13; docs/model.md, "Training
# levers", second table): the quick profile's MAISAC as it was before them (`train`: eq 14 and
# the extended entries, current potential 300, 1600 episodes at utd 0.125) beside trainings
# that add the nearest vortex's danger region to the observation (`extended-vortex`) and then
# one more change each; `train-vc-long` is what quick.yaml now trains. Every expert is
# evaluated in 50 stage-2 games with 1 to 4 pursuers on the evaluation seeds. About 11 minutes
# a training with two at once in the reproducible mode. `mmots run experiments/studies/training-levers/safety.yaml`, then
# `mmots outputs experiments/studies/training-levers/safety.yaml` for the summary.
name: safety
seed: 0
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {observation: extended}}}
  training-scenario:
    kind: scenario
    params:
      base: simple
      overrides:
        observation: extended
        spawn: {min_separation: 40}
        reward: {w_approach: 20, w_collision: 0.1, w_vortex: 0.1}
  scenario-vortex:
    kind: scenario
    params: {base: simple, overrides: {observation: extended-vortex}}
  ts-vortex:
    kind: scenario
    params:
      base: simple
      overrides:
        observation: extended-vortex
        spawn: {min_separation: 40}
        reward: {w_approach: 20, w_collision: 0.1, w_vortex: 0.1}
  ts-vortex-p025:
    kind: scenario
    params:
      base: simple
      overrides:
        observation: extended-vortex
        spawn: {min_separation: 40}
        reward: {w_approach: 20, w_collision: 0.25, w_vortex: 0.25}
  train:
    kind: maisac
    inputs: {scenario: training-scenario, selection: scenario}
    params:
      episodes: 1600
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.125
      stage2_games: 2
      shaping: {safety: 400, safety_range: 30, current: 300}
      select: {every: 80, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-vortex:
    kind: maisac
    inputs: {scenario: ts-vortex, selection: scenario-vortex}
    params:
      episodes: 1600
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.125
      stage2_games: 2
      shaping: {safety: 400, safety_range: 30, current: 300}
      select: {every: 80, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-vortex-p025:
    kind: maisac
    inputs: {scenario: ts-vortex-p025, selection: scenario-vortex}
    params:
      episodes: 1600
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.125
      stage2_games: 2
      shaping: {safety: 400, safety_range: 30, current: 300}
      select: {every: 80, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-vortex-current1000:
    kind: maisac
    inputs: {scenario: ts-vortex, selection: scenario-vortex}
    params:
      episodes: 1600
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.125
      stage2_games: 2
      shaping: {safety: 400, safety_range: 30, current: 1000}
      select: {every: 80, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-vc-safety1000:
    kind: maisac
    inputs: {scenario: ts-vortex, selection: scenario-vortex}
    params:
      episodes: 1600
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.125
      stage2_games: 2
      shaping: {safety: 1000, safety_range: 30, current: 1000}
      select: {every: 80, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-vc-stage2x4:
    kind: maisac
    inputs: {scenario: ts-vortex, selection: scenario-vortex}
    params:
      episodes: 1600
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.125
      stage2_games: 4
      shaping: {safety: 400, safety_range: 30, current: 1000}
      select: {every: 80, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-vc-long:
    kind: maisac
    inputs: {scenario: ts-vortex, selection: scenario-vortex}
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
      select: {every: 160, episodes: 10, pursuers: [1, 2, 3, 4], max_steps: 1000}
  train-vc-select:
    kind: maisac
    inputs: {scenario: ts-vortex, selection: scenario-vortex}
    params:
      episodes: 1600
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.125
      stage2_games: 2
      shaping: {safety: 400, safety_range: 30, current: 1000}
      select: {every: 80, episodes: 25, pursuers: [1, 2, 3, 4], max_steps: 1000}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 50, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-vortex:
    kind: evaluate
    inputs: {scenario: scenario-vortex, model: train-vortex}
    params: {episodes: 50, policy: expert, label: expert (vortex), evader_policy: scripted, max_steps: 1000}
  eval-vortex-p025:
    kind: evaluate
    inputs: {scenario: scenario-vortex, model: train-vortex-p025}
    params: {episodes: 50, policy: expert, label: expert (vortex; penalties 0.25), evader_policy: scripted, max_steps: 1000}
  eval-vortex-current1000:
    kind: evaluate
    inputs: {scenario: scenario-vortex, model: train-vortex-current1000}
    params: {episodes: 50, policy: expert, label: expert (vortex; current 1000), evader_policy: scripted, max_steps: 1000}
  eval-vc-safety1000:
    kind: evaluate
    inputs: {scenario: scenario-vortex, model: train-vc-safety1000}
    params: {episodes: 50, policy: expert, label: expert (vortex; current 1000; safety 1000), evader_policy: scripted, max_steps: 1000}
  eval-vc-stage2x4:
    kind: evaluate
    inputs: {scenario: scenario-vortex, model: train-vc-stage2x4}
    params: {episodes: 50, policy: expert, label: expert (vortex; current 1000; 4 stage-2 games), evader_policy: scripted, max_steps: 1000}
  eval-vc-long:
    kind: evaluate
    inputs: {scenario: scenario-vortex, model: train-vc-long}
    params: {episodes: 50, policy: expert, label: expert (vortex; current 1000; 3200 episodes at utd 0.0625), evader_policy: scripted, max_steps: 1000}
  eval-vc-select:
    kind: evaluate
    inputs: {scenario: scenario-vortex, model: train-vc-select}
    params: {episodes: 50, policy: expert, label: expert (vortex; current 1000; selection of 25 games a cell), evader_policy: scripted, max_steps: 1000}
  summary:
    kind: summary
    inputs:
      evals: [eval-expert, eval-vortex, eval-vortex-p025, eval-vortex-current1000, eval-vc-safety1000, eval-vc-stage2x4, eval-vc-long,
              eval-vc-select]
sweeps:
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-vortex.params.pursuers: [1, 2, 3, 4]
  stages.eval-vortex-p025.params.pursuers: [1, 2, 3, 4]
  stages.eval-vortex-current1000.params.pursuers: [1, 2, 3, 4]
  stages.eval-vc-safety1000.params.pursuers: [1, 2, 3, 4]
  stages.eval-vc-stage2x4.params.pursuers: [1, 2, 3, 4]
  stages.eval-vc-long.params.pursuers: [1, 2, 3, 4]
  stages.eval-vc-select.params.pursuers: [1, 2, 3, 4]
