# The levers of the competent-learner work, one training each (docs/model.md, "Training
# levers"): the quick profile's MAISAC (2 pursuers of the stage-1 game, hidden 64, batch 64,
# the expert picked by playing 10 stage-2 games with each of 1 to 4 pursuers) with one change
# at a time, each expert evaluated in 50 stage-2 games with 1 to 4 pursuers on the evaluation
# seeds. `today` is the quick profile before this work (eq 14's observation, approach weight
# 0.2). The figures quoted in docs/model.md come from `mmots run experiments/studies/training-levers/levers.yaml
# --numeric fast` on an Intel Xeon with AVX-512 (about 4 minutes a training with two at once);
# in the reproducible mode each takes about twice as long and gives other bytes.
name: levers
seed: 0
stages:
  scenario:
    kind: scenario
    params:
      base: simple
      overrides:
        observation: extended
  scenario-paper:
    kind: scenario
    params:
      base: simple
  ts-paper:
    kind: scenario
    params:
      base: simple
      overrides:
        spawn:
          min_separation: 40
        reward:
          w_approach: 0.2
  ts-extended:
    kind: scenario
    params:
      base: simple
      overrides:
        spawn:
          min_separation: 40
        reward:
          w_approach: 0.2
        observation: extended
  ts-nopenalty:
    kind: scenario
    params:
      base: simple
      overrides:
        spawn:
          min_separation: 40
        reward:
          w_approach: 0.2
          w_collision: 0
          w_vortex: 0
        observation: extended
  ts-approach:
    kind: scenario
    params:
      base: simple
      overrides:
        spawn:
          min_separation: 40
        reward:
          w_approach: 20
          w_collision: 0.1
          w_vortex: 0.1
        observation: extended
  ts-approach-vortex025:
    kind: scenario
    params:
      base: simple
      overrides:
        spawn:
          min_separation: 40
        reward:
          w_approach: 20
          w_collision: 0.1
          w_vortex: 0.25
        observation: extended
  ts-approach-025:
    kind: scenario
    params:
      base: simple
      overrides:
        spawn:
          min_separation: 40
        reward:
          w_approach: 20
          w_collision: 0.25
          w_vortex: 0.25
        observation: extended
  train-today:
    kind: maisac
    inputs:
      scenario: ts-paper
      selection: scenario-paper
    params:
      episodes: 200
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      select:
        every: 10
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
  eval-today:
    kind: evaluate
    inputs:
      scenario: scenario-paper
      model: train-today
    params:
      episodes: 50
      policy: expert
      label: expert (today)
      evader_policy: scripted
      max_steps: 1000
  train-approach:
    kind: maisac
    inputs:
      scenario: ts-approach
      selection: scenario
    params:
      episodes: 400
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 4
      utd: 0.5
      select:
        every: 20
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
  eval-approach:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-approach
    params:
      episodes: 50
      policy: expert
      label: expert (approach)
      evader_policy: scripted
      max_steps: 1000
  train-approach-safety:
    kind: maisac
    inputs:
      scenario: ts-approach
      selection: scenario
    params:
      episodes: 400
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 4
      utd: 0.5
      select:
        every: 20
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      shaping:
        safety: 400
        safety_range: 30
  eval-approach-safety:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-approach-safety
    params:
      episodes: 50
      policy: expert
      label: expert (approach-safety)
      evader_policy: scripted
      max_steps: 1000
  train-approach-strong-safety:
    kind: maisac
    inputs:
      scenario: ts-approach-025
      selection: scenario
    params:
      episodes: 400
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 4
      utd: 0.5
      select:
        every: 20
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      shaping:
        safety: 1000
        safety_range: 30
  eval-approach-strong-safety:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-approach-strong-safety
    params:
      episodes: 50
      policy: expert
      label: expert (approach-strong-safety)
      evader_policy: scripted
      max_steps: 1000
  train-pursuit-potential:
    kind: maisac
    inputs:
      scenario: ts-nopenalty
      selection: scenario
    params:
      episodes: 400
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 4
      utd: 0.5
      select:
        every: 20
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      shaping:
        pursuit: 2000
        pursuit_range: 200
  eval-pursuit-potential:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-pursuit-potential
    params:
      episodes: 50
      policy: expert
      label: expert (pursuit-potential)
      evader_policy: scripted
      max_steps: 1000
  train-pursuit-potential-large:
    kind: maisac
    inputs:
      scenario: ts-nopenalty
      selection: scenario
    params:
      episodes: 400
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 4
      utd: 0.5
      select:
        every: 20
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      shaping:
        pursuit: 20000
        pursuit_range: 200
  eval-pursuit-potential-large:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-pursuit-potential-large
    params:
      episodes: 50
      policy: expert
      label: expert (pursuit-potential-large)
      evader_policy: scripted
      max_steps: 1000
  train-pursuit-potential-penalties:
    kind: maisac
    inputs:
      scenario: ts-extended
      selection: scenario
    params:
      episodes: 400
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 4
      utd: 0.5
      select:
        every: 20
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      shaping:
        pursuit: 2000
        pursuit_range: 200
        safety: 400
        safety_range: 30
        contact: 20000
  eval-pursuit-potential-penalties:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-pursuit-potential-penalties
    params:
      episodes: 50
      policy: expert
      label: expert (pursuit-potential-penalties)
      evader_policy: scripted
      max_steps: 1000
  train-pursuit-contact:
    kind: maisac
    inputs:
      scenario: ts-nopenalty
      selection: scenario
    params:
      episodes: 400
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 4
      utd: 0.5
      select:
        every: 20
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      shaping:
        pursuit: 2000
        pursuit_range: 200
        contact: 20000
  eval-pursuit-contact:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-pursuit-contact
    params:
      episodes: 50
      policy: expert
      label: expert (pursuit-contact)
      evader_policy: scripted
      max_steps: 1000
  train-pursuit-ramp:
    kind: maisac
    inputs:
      scenario: ts-extended
      selection: scenario
    params:
      episodes: 400
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 4
      utd: 0.5
      select:
        every: 20
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      shaping:
        pursuit: 2000
        pursuit_range: 200
        penalty_ramp: 300
  eval-pursuit-ramp:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-pursuit-ramp
    params:
      episodes: 50
      policy: expert
      label: expert (pursuit-ramp)
      evader_policy: scripted
      max_steps: 1000
  train-approach-safety-stage2:
    kind: maisac
    inputs:
      scenario: ts-approach
      selection: scenario
    params:
      episodes: 400
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 4
      utd: 0.5
      select:
        every: 20
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      stage2_games: 2
      shaping:
        safety: 400
        safety_range: 30
  eval-approach-safety-stage2:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-approach-safety-stage2
    params:
      episodes: 50
      policy: expert
      label: expert (approach-safety-stage2)
      evader_policy: scripted
      max_steps: 1000
  train-approach-safety-stage2-current:
    kind: maisac
    inputs:
      scenario: ts-approach
      selection: scenario
    params:
      episodes: 400
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 4
      utd: 0.5
      select:
        every: 20
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      stage2_games: 2
      shaping:
        safety: 400
        safety_range: 30
        current: 300
  eval-approach-safety-stage2-current:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-approach-safety-stage2-current
    params:
      episodes: 50
      policy: expert
      label: expert (approach-safety-stage2-current)
      evader_policy: scripted
      max_steps: 1000
  train-approach-safety-8games:
    kind: maisac
    inputs:
      scenario: ts-approach
      selection: scenario
    params:
      episodes: 800
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.25
      select:
        every: 40
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      shaping:
        safety: 400
        safety_range: 30
  eval-approach-safety-8games:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-approach-safety-8games
    params:
      episodes: 50
      policy: expert
      label: expert (approach-safety-8games)
      evader_policy: scripted
      max_steps: 1000
  train-approach-safety-8games-stage2-current:
    kind: maisac
    inputs:
      scenario: ts-approach
      selection: scenario
    params:
      episodes: 800
      max_steps: 500
      hidden: 64
      batch: 64
      warmup: 2000
      replay: 100000
      learn_evaders: false
      games: 8
      utd: 0.25
      select:
        every: 40
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      stage2_games: 2
      shaping:
        safety: 400
        safety_range: 30
        current: 300
  eval-approach-safety-8games-stage2-current:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-approach-safety-8games-stage2-current
    params:
      episodes: 50
      policy: expert
      label: expert (approach-safety-8games-stage2-current)
      evader_policy: scripted
      max_steps: 1000
  train-approach-safety-8games-utd0125:
    kind: maisac
    inputs:
      scenario: ts-approach
      selection: scenario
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
      select:
        every: 80
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      shaping:
        safety: 400
        safety_range: 30
  eval-approach-safety-8games-utd0125:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-approach-safety-8games-utd0125
    params:
      episodes: 50
      policy: expert
      label: expert (approach-safety-8games-utd0125)
      evader_policy: scripted
      max_steps: 1000
  train-approach-safety-8games-utd0125-stage2-current:
    kind: maisac
    inputs:
      scenario: ts-approach
      selection: scenario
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
      select:
        every: 80
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      stage2_games: 2
      shaping:
        safety: 400
        safety_range: 30
        current: 300
  eval-approach-safety-8games-utd0125-stage2-current:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-approach-safety-8games-utd0125-stage2-current
    params:
      episodes: 50
      policy: expert
      label: expert (approach-safety-8games-utd0125-stage2-current)
      evader_policy: scripted
      max_steps: 1000
  train-approach-safety-8games-utd0125-stage2-current1000-vortex025:
    kind: maisac
    inputs:
      scenario: ts-approach-vortex025
      selection: scenario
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
      select:
        every: 80
        episodes: 10
        pursuers:
        - 1
        - 2
        - 3
        - 4
        max_steps: 1000
      stage2_games: 2
      shaping:
        safety: 400
        safety_range: 30
        current: 1000
  eval-approach-safety-8games-utd0125-stage2-current1000-vortex025:
    kind: evaluate
    inputs:
      scenario: scenario
      model: train-approach-safety-8games-utd0125-stage2-current1000-vortex025
    params:
      episodes: 50
      policy: expert
      label: expert (approach-safety-8games-utd0125-stage2-current1000-vortex025)
      evader_policy: scripted
      max_steps: 1000
  summary:
    kind: summary
    inputs:
      evals:
      - eval-today
      - eval-approach
      - eval-approach-safety
      - eval-approach-strong-safety
      - eval-pursuit-potential
      - eval-pursuit-potential-large
      - eval-pursuit-potential-penalties
      - eval-pursuit-contact
      - eval-pursuit-ramp
      - eval-approach-safety-stage2
      - eval-approach-safety-stage2-current
      - eval-approach-safety-8games
      - eval-approach-safety-8games-stage2-current
      - eval-approach-safety-8games-utd0125
      - eval-approach-safety-8games-utd0125-stage2-current
      - eval-approach-safety-8games-utd0125-stage2-current1000-vortex025
sweeps:
  stages.eval-today.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-approach.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-approach-safety.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-approach-strong-safety.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-pursuit-potential.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-pursuit-potential-large.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-pursuit-potential-penalties.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-pursuit-contact.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-pursuit-ramp.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-approach-safety-stage2.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-approach-safety-stage2-current.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-approach-safety-8games.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-approach-safety-8games-stage2-current.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-approach-safety-8games-utd0125.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-approach-safety-8games-utd0125-stage2-current.params.pursuers:
  - 1
  - 2
  - 3
  - 4
  stages.eval-approach-safety-8games-utd0125-stage2-current1000-vortex025.params.pursuers:
  - 1
  - 2
  - 3
  - 4
