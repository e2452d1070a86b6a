# Fig 7: stage-1 trajectories of one successful pursuit: MAISAC trains in stage 1, and its
# expert rolls out stage-1 episodes (2 pursuers, each with its own evader, which respawns on
# capture); the report draws the first episode with a capture.
name: fig7
seed: 0
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {spawn: {min_separation: 40}, reward: {w_approach: 0.2}}}}
  maisac:
    kind: maisac
    inputs: {scenario: scenario}
    params: {episodes: 30, max_steps: 400, hidden: 64, batch: 64, warmup: 1000, replay: 50000}
  stage1:
    kind: rollout
    inputs: {scenario: scenario, model: maisac}
    params: {episodes: 5, policy: expert, stage: 1, pursuers: 2, max_steps: 1000, evader_v_max: 1.0}
  report:
    kind: report
    inputs: {tracks: [stage1], histories: [maisac]}
    params:
      title: "Fig 7: a stage-1 pursuit"
      about: "The expert MAISAC pursuers in stage 1; the trajectory is the first rolled-out episode with a capture."
      smooth: 5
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
