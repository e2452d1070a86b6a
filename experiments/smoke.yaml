# The whole chain on a small scale, in seconds: the scenario, a scripted rollout registered
# as the data set `smoke-scripted`, evaluations of scripted pursuers with 1 to 4 pursuers, of
# random ones with 2, the same two through the CBF-QP safety filter, and one summary table.
name: smoke
seed: 0
stages:
  scenario:
    kind: scenario
    params: {base: simple, overrides: {max_steps: 600}}
  data:
    kind: rollout
    inputs: {scenario: scenario}
    params: {episodes: 4, pursuers: 2, policy: scripted, dataset: smoke-scripted}
  eval:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 6, policy: scripted}
  eval-random:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 6, policy: random, evader_policy: scripted, pursuers: 2}
  eval-filter:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 6, policy: scripted, pursuers: 2, filter: true}
  eval-random-filter:
    kind: evaluate
    inputs: {scenario: scenario}
    params: {episodes: 6, policy: random, evader_policy: scripted, pursuers: 2, filter: true}
  summary:
    kind: summary
    inputs: {evals: [eval, eval-random, eval-filter, eval-random-filter]}
sweeps:
  stages.eval.params.pursuers: [1, 2, 3, 4]
profiles:
  tiny:
    stages.data.params.episodes: 1
    stages.eval.params.episodes: 2
