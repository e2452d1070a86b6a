# Figs 4-5: the pursuers' largest speed V_max from 1.8 to 4.2 m/s; one MAISAC training per
# value, its learning curve and its final reward per pursuer against V_max.
name: fig4-5
seed: 0
stages:
  scenario: {kind: scenario, params: {base: simple, overrides: {spawn: {min_separation: 40}, reward: {w_approach: 0.2}}}}
  maisac:
    kind: maisac
    inputs: {scenario: scenario}
    params: {episodes: 25, max_steps: 400, hidden: 64, batch: 64, warmup: 1000, replay: 50000}
  report:
    kind: report
    inputs: {histories: [maisac]}
    params:
      title: "Figs 4-5: reward against V_max"
      about: "Stage 1, one MAISAC run per largest pursuer speed."
      smooth: 5
sweeps:
  stages.scenario.params.overrides.pursuer.v_max: [1.8, 2.4, 3.0, 3.6, 4.2]
profiles:
  paper:
    # Slurm requests (experiments/paper/README.md: a training is at most 23.5 h here).
    resources.kinds.maisac.time: 36h
    stages.scenario.params.overrides.spawn.min_separation: 100
    stages.scenario.params.overrides.reward.w_approach: 0.1
    stages.maisac.params.episodes: 140
    stages.maisac.params.max_steps: 6000
    stages.maisac.params.hidden: 256
    stages.maisac.params.batch: 256
    stages.maisac.params.replay: 500000
