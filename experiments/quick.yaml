# MMOTS stage 1 and the start of stage 2 at a scale for a 2-core machine: MAISAC trains one SAC
# per vehicle in the stage-1 game (2 pursuers, each chasing its own slow evader); its expert
# and suboptimal checkpoints roll out data sets with 2 pursuers; the checkpoints are evaluated
# with 1 to 4 pursuers against one evader in the simple and complex scenarios, beside the
# scripted (and, in simple, random) pursuers. (MAIDT, BC and CQL trained on the data sets come
# next.)
# The `paper` profile has Table I's scale.
name: quick
seed: 0
scenario: {base: simple}
stages:
  scenario: {kind: scenario}
  train:
    kind: maisac
    inputs: {scenario: scenario}
    params: {episodes: 40, max_steps: 1000, hidden: 128, batch: 128, warmup: 2000, replay: 100000}
  expert-data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 10, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 1500, dataset: quick-expert}
  suboptimal-data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 10, policy: suboptimal, evader_policy: scripted, pursuers: 2, max_steps: 1500, dataset: quick-suboptimal}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 10, policy: expert, evader_policy: scripted, max_steps: 1500}
  eval-suboptimal:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 10, policy: suboptimal, evader_policy: scripted, max_steps: 1500}
  complex:
    kind: scenario
    params: {base: complex}
  eval-expert-complex:
    kind: evaluate
    inputs: {scenario: complex, model: train}
    params: {episodes: 10, policy: expert, evader_policy: scripted, max_steps: 1500}
  eval-scripted-complex:
    kind: evaluate
    inputs: {scenario: complex}
    params: {episodes: 10, policy: scripted, max_steps: 1500}
  eval-scripted:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 10, policy: scripted, max_steps: 1500}
  eval-random:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 10, policy: random, evader_policy: scripted, max_steps: 1500}
  summary:
    kind: summary
    inputs: {evals: [eval-expert, eval-suboptimal, eval-scripted, eval-random, eval-expert-complex, eval-scripted-complex]}
sweeps:
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-suboptimal.params.pursuers: [1, 2, 3, 4]
  stages.eval-scripted.params.pursuers: [1, 2, 3, 4]
  stages.eval-random.params.pursuers: [1, 2, 3, 4]
  stages.eval-expert-complex.params.pursuers: [1, 2, 3, 4]
  stages.eval-scripted-complex.params.pursuers: [1, 2, 3, 4]
profiles:
  paper:
    stages.train.params.episodes: 140
    stages.train.params.max_steps: 6000
    stages.train.params.hidden: 256
    stages.train.params.batch: 256
    stages.train.params.replay: 500000
    stages.eval-expert.params.episodes: 140
    stages.eval-suboptimal.params.episodes: 140
    stages.eval-scripted.params.episodes: 140
    stages.eval-random.params.episodes: 140
    stages.eval-expert-complex.params.episodes: 140
    stages.eval-scripted-complex.params.episodes: 140
