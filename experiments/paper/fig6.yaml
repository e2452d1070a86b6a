# Fig 6: the reward weights and the safe distance, one at a time: dC (w_collision) 0.25-2.5,
# dE1 (w_approach) 0.05-0.2, dE2 (w_capture) 0.5-2.0 and the safe distance 10-20 m. One
# MAISAC training per value; the report draws the final reward against each.
name: fig6
seed: 0
stages:
  dc-scenario:
    kind: scenario
    params: {base: simple, overrides: {spawn: {min_separation: 40}, reward: {w_collision: 1.0}}}
  de1-scenario:
    kind: scenario
    params: {base: simple, overrides: {spawn: {min_separation: 40}, reward: {w_approach: 0.1}}}
  de2-scenario:
    kind: scenario
    params: {base: simple, overrides: {spawn: {min_separation: 40}, reward: {w_capture: 1.0}}}
  safe-scenario:
    kind: scenario
    params: {base: simple, overrides: {spawn: {min_separation: 40}, reward: {safe_distance: 15}}}
  dc:
    kind: maisac
    inputs: {scenario: dc-scenario}
    params: {episodes: 15, max_steps: 300, hidden: 64, batch: 64, warmup: 600, replay: 50000}
  de1:
    kind: maisac
    inputs: {scenario: de1-scenario}
    params: {episodes: 15, max_steps: 300, hidden: 64, batch: 64, warmup: 600, replay: 50000}
  de2:
    kind: maisac
    inputs: {scenario: de2-scenario}
    params: {episodes: 15, max_steps: 300, hidden: 64, batch: 64, warmup: 600, replay: 50000}
  safe:
    kind: maisac
    inputs: {scenario: safe-scenario}
    params: {episodes: 15, max_steps: 300, hidden: 64, batch: 64, warmup: 600, replay: 50000}
  report:
    kind: report
    inputs: {histories: [dc, de1, de2, safe]}
    params:
      title: "Fig 6: reward weights and safe distance"
      about: "Stage 1, one MAISAC run per value of each swept setting, the others at their defaults."
      smooth: 5
sweeps:
  stages.dc-scenario.params.overrides.reward.w_collision: [0.25, 1.0, 2.5]
  stages.de1-scenario.params.overrides.reward.w_approach: [0.05, 0.1, 0.2]
  stages.de2-scenario.params.overrides.reward.w_capture: [0.5, 1.0, 2.0]
  stages.safe-scenario.params.overrides.reward.safe_distance: [10, 15, 20]
profiles:
  paper:
    # Slurm requests (experiments/paper/README.md: a training is at most 23.5 h here).
    resources.kinds.maisac.time: 36h
    stages.dc.params.episodes: 140
    stages.dc.params.max_steps: 6000
    stages.de1.params.episodes: 140
    stages.de1.params.max_steps: 6000
    stages.de2.params.episodes: 140
    stages.de2.params.max_steps: 6000
    stages.safe.params.episodes: 140
    stages.safe.params.max_steps: 6000
