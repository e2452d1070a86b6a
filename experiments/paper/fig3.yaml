# Fig 3: MAISAC against IPPO in the stage-1 game, 3 independent runs each (`replicate`), the
# smoothed mean total reward per pursuer with a band of one standard deviation.
# Default profile: small enough for a 2-core machine (a few minutes); `paper`: Table I scale.
# Training scenario as in experiments/quick.yaml (evader spawned 40 m away, dE1 = 0.2).
name: fig3
seed: 0
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {spawn: {min_separation: 40}, reward: {w_approach: 0.2}}}}
  maisac:
    kind: maisac
    inputs: {scenario: scenario}
    params: {episodes: 30, max_steps: 400, hidden: 64, batch: 64, warmup: 1000, replay: 50000}
  ippo:
    kind: ippo
    inputs: {scenario: scenario}
    params: {episodes: 30, max_steps: 400, hidden: 64, horizon: 1024}
  report:
    kind: report
    inputs: {histories: [maisac, ippo]}
    params:
      title: "Fig 3: MAISAC against IPPO"
      about: "Stage 1 (2 pursuers, each chasing its own slow evader), 3 runs of each learner."
      smooth: 5
sweeps:
  stages.maisac.params.replicate: [0, 1, 2]
  stages.ippo.params.replicate: [0, 1, 2]
profiles:
  paper:
    # Slurm requests (experiments/paper/README.md: a training is at most 23.5 h here).
    resources.kinds.maisac.time: 36h
    stages.scenario.params.overrides: {}
    stages.maisac.params.episodes: 140
    stages.maisac.params.max_steps: 6000
    stages.maisac.params.hidden: 256
    stages.maisac.params.batch: 256
    stages.maisac.params.replay: 500000
    stages.ippo.params.episodes: 140
    stages.ippo.params.max_steps: 6000
    stages.ippo.params.hidden: 256
    stages.ippo.params.horizon: 2048
    stages.report.params.smooth: 10
