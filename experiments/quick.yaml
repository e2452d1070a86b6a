# The whole MMOTS chain at a scale for a 2-core machine (up to about 40 minutes cold in the
# reproducible numeric mode, the default; about 11 with `--numeric fast`):
#   stage 1: MAISAC trains one SAC per pursuer (2 pursuers, each chasing its own slow scripted
#   evader; the `paper` profile trains the evaders too, as the paper does); the expert is the
#   candidate checkpoint that scores best in stage-2 games, 10 with each of 1 to 4 pursuers
#   (`select`; the `paper` profile keeps the paper's rule, the best training episode), the
#   suboptimal one the checkpoint 20 % into training; each rolls out a data set of 40 games
#   with 2 pursuers and 1 evader;
#   stage 2: MAIDT (a Decision Transformer per pursuer), BC and CQL learn from each data set;
#   everything is evaluated with 1 to 4 pursuers (pursuer k uses the model of trained pursuer
#   k mod 2) against the scripted evader, in the simple and the complex scenario, beside the
#   scripted and random pursuers.
# Training scenario: `simple`, with the evader spawned 40 m (not 100 m) from the pursuers and
# the approach weight dE1 at 0.2 (the top of the paper's range), so that stage 1 meets
# captures within its short budget. MAIDT trains 600 steps at lr 1e-3 (the paper: 5000 at
# 1e-4, which the `paper` profile keeps). docs/model.md says why for each.
# The `report` stage draws Figs 8 (MAIDT losses), 9-12 (trajectories of MAIDT with 4 pursuers
# in simple and complex, expert and suboptimal data) and 13 (1 to 4 pursuers) and the training
# curve; `mmots run` copies it to reports/quick/. The `paper` profile has Table I's scale.
name: quick
seed: 0
scenario: {base: simple}
stages:
  scenario: {kind: scenario}
  training-scenario:
    kind: scenario
    params: {base: simple, overrides: {spawn: {min_separation: 40}, reward: {w_approach: 0.2}}}
  complex:
    kind: scenario
    params: {base: complex}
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
  expert-data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 40, policy: expert, evader_policy: scripted, pursuers: 2, max_steps: 1000, dataset: quick-expert}
  suboptimal-data:
    kind: rollout
    inputs: {scenario: scenario, model: train}
    params: {episodes: 40, policy: suboptimal, evader_policy: scripted, pursuers: 2, max_steps: 1000, dataset: quick-suboptimal}
  maidt-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: maidt, steps: 600, batch: 32, lr: 0.001, roles: [pursuer]}
  maidt-suboptimal:
    kind: offline
    inputs: {data: suboptimal-data}
    params: {algo: maidt, steps: 600, batch: 32, lr: 0.001, roles: [pursuer]}
  bc-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: bc, steps: 1000, roles: [pursuer]}
  cql-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 300, hidden: 128, batch: 128, roles: [pursuer]}
  eval-maidt-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert}
    params: {episodes: 20, policy: maidt, label: maidt (expert data), evader_policy: scripted, max_steps: 1000}
  eval-maidt-suboptimal:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-suboptimal}
    params: {episodes: 20, policy: maidt, label: maidt (suboptimal data), evader_policy: scripted, max_steps: 1000}
  eval-maidt-expert-complex:
    kind: evaluate
    inputs: {scenario: complex, model: maidt-expert}
    params: {episodes: 10, policy: maidt, label: maidt (expert data), evader_policy: scripted, max_steps: 1000}
  eval-bc-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: bc-expert}
    params: {episodes: 10, policy: bc, evader_policy: scripted, max_steps: 1000}
  eval-cql-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 10, policy: cql, evader_policy: scripted, max_steps: 1000}
  eval-maidt-expert-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert}
    params: {episodes: 10, policy: maidt, label: maidt (expert data), evader_policy: scripted, max_steps: 1000, filter: true}
  eval-bc-expert-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: bc-expert}
    params: {episodes: 10, policy: bc, evader_policy: scripted, max_steps: 1000, filter: true}
  eval-cql-expert-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 10, policy: cql, evader_policy: scripted, max_steps: 1000, filter: true}
  eval-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 20, policy: expert, evader_policy: scripted, max_steps: 1000}
  eval-suboptimal:
    kind: evaluate
    inputs: {scenario: scenario, model: train}
    params: {episodes: 20, policy: suboptimal, evader_policy: scripted, max_steps: 1000}
  eval-scripted:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 20, policy: scripted, max_steps: 1000}
  eval-random:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 20, policy: random, evader_policy: scripted, max_steps: 1000}
  eval-expert-training:
    kind: evaluate
    inputs: {scenario: training-scenario, model: train}
    params:
      {episodes: 20, policy: expert, label: expert (training game), evader_policy: scripted, stage: 1, pursuers: 2,
       evader_v_max: 1.0, max_steps: 500}
  eval-random-training:
    kind: evaluate
    inputs: {scenario: training-scenario}
    params:
      {episodes: 20, policy: random, label: random (training game), evader_policy: scripted, stage: 1, pursuers: 2,
       evader_v_max: 1.0, max_steps: 500}
  eval-scripted-complex:
    kind: evaluate
    inputs: {scenario: complex}
    params: {episodes: 10, policy: scripted, max_steps: 1000}
  tracks-expert:
    kind: rollout
    inputs: {scenario: scenario, model: maidt-expert}
    params: {episodes: 1, policy: maidt, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  tracks-suboptimal:
    kind: rollout
    inputs: {scenario: scenario, model: maidt-suboptimal}
    params: {episodes: 1, policy: maidt, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  tracks-expert-complex:
    kind: rollout
    inputs: {scenario: complex, model: maidt-expert}
    params: {episodes: 1, policy: maidt, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  tracks-suboptimal-complex:
    kind: rollout
    inputs: {scenario: complex, model: maidt-suboptimal}
    params: {episodes: 1, policy: maidt, evader_policy: scripted, pursuers: 4, max_steps: 1000}
  report:
    kind: report
    inputs:
      histories: [train]
      losses: [maidt-expert, maidt-suboptimal, bc-expert, cql-expert]
      evals: [eval-maidt-expert, eval-maidt-suboptimal, eval-bc-expert, eval-cql-expert, eval-maidt-expert-filter,
              eval-bc-expert-filter, eval-cql-expert-filter, eval-expert, eval-suboptimal, eval-scripted, eval-random, eval-maidt-expert-complex, eval-scripted-complex,
              eval-expert-training, eval-random-training]
      tracks: [tracks-expert, tracks-suboptimal, tracks-expert-complex, tracks-suboptimal-complex]
    params:
      title: "Quick profile: the MMOTS chain"
      about: >-
        MAISAC in stage 1, its expert and suboptimal checkpoints as data sets, MAIDT, BC and CQL
        trained on them, and evaluations with 1 to 4 pursuers against the scripted evader
        (Figs 3, 8, 9-12 and 13 at a scale for a 2-core machine).
  summary:
    kind: summary
    inputs:
      evals: [eval-maidt-expert, eval-maidt-suboptimal, eval-bc-expert, eval-cql-expert, eval-maidt-expert-filter,
              eval-bc-expert-filter, eval-cql-expert-filter, eval-expert, eval-suboptimal, eval-scripted, eval-random, eval-maidt-expert-complex, eval-scripted-complex,
              eval-expert-training, eval-random-training]
sweeps:
  stages.eval-maidt-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-suboptimal.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-expert-complex.params.pursuers: [1, 2, 3, 4]
  stages.eval-bc-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-cql-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-expert-filter.params.pursuers: [1, 2, 3, 4]
  stages.eval-bc-expert-filter.params.pursuers: [1, 2, 3, 4]
  stages.eval-cql-expert-filter.params.pursuers: [1, 2, 3, 4]
  stages.eval-expert.params.pursuers: [1, 2, 3, 4]
  stages.eval-suboptimal.params.pursuers: [1, 2, 3, 4]
  stages.eval-scripted.params.pursuers: [1, 2, 3, 4]
  stages.eval-random.params.pursuers: [1, 2, 3, 4]
  stages.eval-scripted-complex.params.pursuers: [1, 2, 3, 4]
profiles:
  paper:
    stages.training-scenario.params.overrides: {}
    stages.train.params.episodes: 140
    stages.train.params.max_steps: 6000
    stages.train.params.hidden: 256
    stages.train.params.batch: 256
    stages.train.params.warmup: 1000
    stages.train.params.replay: 500000
    stages.train.params.learn_evaders: true
    stages.train.params.select: null
    stages.expert-data.params.episodes: 140
    stages.expert-data.params.max_steps: 6000
    stages.suboptimal-data.params.episodes: 140
    stages.suboptimal-data.params.max_steps: 6000
    stages.maidt-expert.params.steps: 5000
    stages.maidt-expert.params.batch: 64
    stages.maidt-expert.params.lr: 0.0001
    stages.maidt-suboptimal.params.steps: 5000
    stages.maidt-suboptimal.params.batch: 64
    stages.maidt-suboptimal.params.lr: 0.0001
    stages.bc-expert.params.steps: 5000
    stages.cql-expert.params.steps: 5000
    stages.cql-expert.params.hidden: 256
    stages.cql-expert.params.batch: 256
    stages.maidt-expert.params.roles: [pursuer, evader]
    stages.maidt-suboptimal.params.roles: [pursuer, evader]
    stages.bc-expert.params.roles: [pursuer, evader]
    stages.cql-expert.params.roles: [pursuer, evader]
    stages.eval-maidt-expert.params.episodes: 140
    stages.eval-maidt-expert.params.max_steps: 6000
    stages.eval-maidt-suboptimal.params.episodes: 140
    stages.eval-maidt-suboptimal.params.max_steps: 6000
    stages.eval-maidt-expert-complex.params.episodes: 140
    stages.eval-maidt-expert-complex.params.max_steps: 6000
    stages.eval-bc-expert.params.episodes: 140
    stages.eval-bc-expert.params.max_steps: 6000
    stages.eval-cql-expert.params.episodes: 140
    stages.eval-cql-expert.params.max_steps: 6000
    stages.eval-bc-expert-filter.params.episodes: 140
    stages.eval-bc-expert-filter.params.max_steps: 6000
    stages.eval-cql-expert-filter.params.episodes: 140
    stages.eval-cql-expert-filter.params.max_steps: 6000
    stages.eval-maidt-expert-filter.params.episodes: 140
    stages.eval-maidt-expert-filter.params.max_steps: 6000
    stages.eval-expert.params.episodes: 140
    stages.eval-expert.params.max_steps: 6000
    stages.eval-suboptimal.params.episodes: 140
    stages.eval-suboptimal.params.max_steps: 6000
    stages.eval-scripted.params.episodes: 140
    stages.eval-scripted.params.max_steps: 6000
    stages.eval-random.params.episodes: 140
    stages.eval-random.params.max_steps: 6000
    stages.eval-scripted-complex.params.episodes: 140
    stages.eval-scripted-complex.params.max_steps: 6000
    stages.eval-expert-training.params.episodes: 140
    stages.eval-expert-training.params.max_steps: 6000
    stages.eval-random-training.params.episodes: 140
    stages.eval-random-training.params.max_steps: 6000
