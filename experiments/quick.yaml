# The main job: the whole MMOTS chain at a 2-core machine's scale. Stage 1: MAISAC trains 2
# pursuers (8 games side by side, 3200 episodes of 500 steps); the expert is the candidate that
# plays best in 25 stage-2 games a cell, then taught the safety filter by DAgger (`distill`);
# the expert and a checkpoint 5 % into training each roll out a 40-game data set. Stage 2:
# MAIDT, BC and CQL learn from them. Everything is evaluated in 50 games with 1-4 pursuers in
# the simple and complex scenarios, alone and through the filter, and in 2000-step games; the
# report (reports/quick/) draws Figs 8-13 and the training curves. The settings that depart
# from the paper, each a switch, and the study that chose each: docs/model.md, "The quick
# profile's departures from the paper". The `paper` profile has Table I's scale and none of
# them.
name: quick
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
  complex:
    kind: scenario
    params: {base: complex, overrides: {observation: extended-vortex}}
  long:
    kind: scenario
    params: {base: simple, overrides: {name: simple-long, observation: extended-vortex, on_capture: respawn}}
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
  # The same training, stopped after the round that holds the suboptimal checkpoint (the same
  # weights, docs/pipeline.md "A stage like another"), so that the suboptimal data, its MAIDT
  # and their evaluations run while `train` goes on.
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
  cql-expert:
    kind: offline
    inputs: {data: expert-data}
    params: {algo: cql, steps: 4000, hidden: 64, batch: 64, cql_gap: 5, q_lr: 0.0001, policy_lr: 0.001, bc_start: 2000, bc_fit: mse, bc_lambda: 0.25, roles: [pursuer]}
  eval-maidt-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert}
    params: {episodes: 50, policy: maidt, label: maidt (expert data), evader_policy: scripted, max_steps: 1000}
  eval-maidt-suboptimal:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-suboptimal}
    params: {episodes: 50, policy: maidt, label: maidt (suboptimal data), evader_policy: scripted, max_steps: 1000}
  eval-maidt-expert-complex:
    kind: evaluate
    inputs: {scenario: complex, model: maidt-expert}
    params: {episodes: 10, policy: maidt, label: maidt (expert data), evader_policy: scripted, max_steps: 1000}
  eval-bc-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: bc-expert}
    params: {episodes: 50, policy: bc, evader_policy: scripted, max_steps: 1000}
  eval-cql-expert:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, evader_policy: scripted, max_steps: 1000}
  eval-maidt-expert-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: maidt-expert}
    params: {episodes: 50, policy: maidt, label: maidt (expert data), evader_policy: scripted, max_steps: 1000, filter: true}
  eval-bc-expert-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: bc-expert}
    params: {episodes: 50, policy: bc, evader_policy: scripted, max_steps: 1000, filter: true}
  eval-cql-expert-filter:
    kind: evaluate
    inputs: {scenario: scenario, model: cql-expert}
    params: {episodes: 50, policy: cql, evader_policy: scripted, max_steps: 1000, filter: true}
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
  eval-scripted:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 50, policy: scripted, max_steps: 1000}
  eval-random:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 50, policy: random, evader_policy: scripted, max_steps: 1000}
  eval-expert-training:
    kind: evaluate
    inputs: {scenario: training-scenario, model: distill}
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
  eval-maidt-expert-long:
    kind: evaluate
    inputs: {scenario: long, model: maidt-expert}
    params: {episodes: 10, policy: maidt, label: maidt (expert data), evader_policy: scripted, max_steps: 2000}
  eval-bc-expert-long:
    kind: evaluate
    inputs: {scenario: long, model: bc-expert}
    params: {episodes: 10, policy: bc, evader_policy: scripted, max_steps: 2000}
  eval-cql-expert-long:
    kind: evaluate
    inputs: {scenario: long, model: cql-expert}
    params: {episodes: 10, policy: cql, evader_policy: scripted, max_steps: 2000}
  # Fig 13's long games through the safety filter, as the filter's short games
  # (eval-*-filter) are: the offline learners alone pay contact and current there.
  eval-maidt-expert-long-filter:
    kind: evaluate
    inputs: {scenario: long, model: maidt-expert}
    params: {episodes: 10, policy: maidt, label: maidt (expert data), evader_policy: scripted, max_steps: 2000, filter: true}
  eval-bc-expert-long-filter:
    kind: evaluate
    inputs: {scenario: long, model: bc-expert}
    params: {episodes: 10, policy: bc, evader_policy: scripted, max_steps: 2000, filter: true}
  eval-cql-expert-long-filter:
    kind: evaluate
    inputs: {scenario: long, model: cql-expert}
    params: {episodes: 10, policy: cql, evader_policy: scripted, max_steps: 2000, filter: true}
  eval-expert-long:
    kind: evaluate
    inputs: {scenario: long, model: distill}
    params: {episodes: 10, policy: expert, evader_policy: scripted, max_steps: 2000}
  eval-scripted-long:
    kind: evaluate
    inputs: {scenario: long}
    params: {episodes: 10, policy: scripted, max_steps: 2000}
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
              eval-bc-expert-filter, eval-cql-expert-filter, eval-expert, eval-expert-undistilled, eval-suboptimal, eval-scripted, eval-random, eval-maidt-expert-complex, eval-scripted-complex,
              eval-expert-training, eval-random-training, eval-maidt-expert-long, eval-bc-expert-long, eval-cql-expert-long,
              eval-maidt-expert-long-filter, eval-bc-expert-long-filter, eval-cql-expert-long-filter, eval-expert-long, eval-scripted-long]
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
              eval-bc-expert-filter, eval-cql-expert-filter, eval-expert, eval-expert-undistilled, eval-suboptimal, eval-scripted, eval-random, eval-maidt-expert-complex, eval-scripted-complex,
              eval-expert-training, eval-random-training, eval-maidt-expert-long, eval-bc-expert-long, eval-cql-expert-long,
              eval-maidt-expert-long-filter, eval-bc-expert-long-filter, eval-cql-expert-long-filter, eval-expert-long, eval-scripted-long]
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
  stages.eval-expert-undistilled.params.pursuers: [1, 2, 3, 4]
  stages.eval-suboptimal.params.pursuers: [1, 2, 3, 4]
  stages.eval-scripted.params.pursuers: [1, 2, 3, 4]
  stages.eval-random.params.pursuers: [1, 2, 3, 4]
  stages.eval-scripted-complex.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-expert-long.params.pursuers: [1, 2, 3, 4]
  stages.eval-bc-expert-long.params.pursuers: [1, 2, 3, 4]
  stages.eval-cql-expert-long.params.pursuers: [1, 2, 3, 4]
  stages.eval-maidt-expert-long-filter.params.pursuers: [1, 2, 3, 4]
  stages.eval-bc-expert-long-filter.params.pursuers: [1, 2, 3, 4]
  stages.eval-cql-expert-long-filter.params.pursuers: [1, 2, 3, 4]
  stages.eval-expert-long.params.pursuers: [1, 2, 3, 4]
  stages.eval-scripted-long.params.pursuers: [1, 2, 3, 4]
profiles:
  paper:
    # The paper's game and learner: eq 14's observation, eq 22's weights, no shaping, one
    # game at a time with one update per step, the expert by training reward.
    # Slurm requests (experiments/paper/README.md: a training is at most 23.5 h here).
    resources.kinds.maisac.time: 36h
    resources.kinds.evaluate.time: 8h
    stages.scenario.params.overrides: {}
    stages.training-scenario.params.overrides: {}
    stages.complex.params.overrides: {}
    stages.long.params.overrides: {name: simple-long, on_capture: respawn}
    stages.train.params.games: 1
    stages.train.params.utd: 1.0
    stages.train.params.shaping: {}
    stages.train.params.shield: null
    stages.train.params.episodes: 140
    stages.train.params.stage2_games: 0
    stages.train.params.max_steps: 6000
    stages.train.params.hidden: 256
    stages.train.params.batch: 256
    stages.train.params.warmup: 1000
    stages.train.params.replay: 500000
    stages.train.params.learn_evaders: true
    stages.train.params.select: null
    stages.train.params.suboptimal_at: 0.2
    stages.distill.params.rounds: 0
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
    stages.maidt-expert.params.select: null
    stages.maidt-suboptimal.params.select: null
    stages.maidt-expert.params.gelu: tanh
    stages.maidt-suboptimal.params.gelu: tanh
    stages.cql-expert.params.cql_gap: null
    stages.cql-expert.params.q_lr: 0.0003
    stages.cql-expert.params.policy_lr: 0.00003
    stages.cql-expert.params.bc_start: null
    stages.cql-expert.params.bc_fit: likelihood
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
    stages.maidt-expert.params.context: 20
    stages.maidt-expert.params.width: 128
    stages.maidt-expert.params.layers: 3
    stages.maidt-suboptimal.params.context: 20
    stages.maidt-suboptimal.params.width: 128
    stages.maidt-suboptimal.params.layers: 3
    stages.eval-maidt-expert-long.params.episodes: 140
    stages.eval-maidt-expert-long.params.max_steps: 6000
    stages.eval-bc-expert-long.params.episodes: 140
    stages.eval-bc-expert-long.params.max_steps: 6000
    stages.eval-cql-expert-long.params.episodes: 140
    stages.eval-cql-expert-long.params.max_steps: 6000
    stages.eval-maidt-expert-long-filter.params.episodes: 140
    stages.eval-maidt-expert-long-filter.params.max_steps: 6000
    stages.eval-bc-expert-long-filter.params.episodes: 140
    stages.eval-bc-expert-long-filter.params.max_steps: 6000
    stages.eval-cql-expert-long-filter.params.episodes: 140
    stages.eval-cql-expert-long-filter.params.max_steps: 6000
    stages.eval-expert-long.params.episodes: 140
    stages.eval-expert-long.params.max_steps: 6000
    stages.eval-scripted-long.params.episodes: 140
    stages.eval-scripted-long.params.max_steps: 6000
