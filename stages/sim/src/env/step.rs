//! One step of the game: dynamics, rewards (eq 22), then the events.

use super::*;

impl Env {
    /// One step of the game (PettingZoo-style, allocating the result).
    pub fn step(&mut self, actions: &[Action]) -> Result<StepResult> {
        self.step_in_place(actions)?;
        Ok(StepResult {
            observations: (0..self.n_agents()).map(|i| self.obs(i).to_vec()).collect(),
            rewards: self.rewards.clone(),
            terminated: self.terminated.clone(),
            truncated: self.truncated.clone(),
            infos: self.infos.clone(),
        })
    }

    /// One step of the game without allocating; read the results with the accessors.
    /// Actions of agents that have left the game are ignored.
    pub fn step_in_place(&mut self, actions: &[Action]) -> Result<()> {
        if !self.running {
            return Err(Error::NotRunning(if self.t == 0 { "not reset" } else { "finished" }));
        }
        let n = self.n_agents();
        if actions.len() != n {
            return Err(Error::Action {
                agent: actions.len(),
                message: format!("expected {n} actions, found {}", actions.len()),
            });
        }
        let dt = self.cfg.dt;
        for (i, act) in actions.iter().enumerate() {
            if !self.agents[i].active {
                continue;
            }
            if !(act.v.is_finite() && act.w.is_finite()) {
                return Err(Error::Action { agent: i, message: format!("not finite: v={} w={}", act.v, act.w) });
            }
            let limits = *self.limits(self.agents[i].role);
            let a = &mut self.agents[i];
            let cmd = act.clamped(&limits);
            a.last_action = cmd;
            // The current is held at its value at the start of the step.
            self.dynamics.step(&mut a.state, cmd.v, cmd.w, a.current_true, dt);
        }
        self.t += 1;
        let safe_current = self.cfg.reward.safe_current;
        for i in 0..n {
            self.rewards[i] = 0.0;
            self.infos[i] = AgentInfo::default();
            let a = &mut self.agents[i];
            if !a.active {
                continue;
            }
            let p = a.state.position();
            a.current_true = self.field.velocity(p);
            a.current_measured = self.cfg.hadcp.measure(a.current_true, &mut self.rng);
            let danger = a.current_true.norm() >= safe_current;
            self.infos[i].entered_vortex = danger && !a.in_danger;
            a.in_danger = danger;
        }
        // Geometry, termination causes and rewards, all from the positions after the move.
        for i in 0..n {
            if !self.agents[i].active {
                continue;
            }
            let (clearance, end) = self.clearance_and_contact(i);
            let p = self.agents[i].state.position();
            let goal_distance = (self.goal_position(i) - p).norm();
            let a = &self.agents[i];
            let inputs = RewardInputs {
                clearance,
                goal_distance,
                prev_goal_distance: a.prev_goal_distance,
                measured_current: a.current_measured.norm(),
            };
            let terms = self.cfg.reward.terms(&inputs);
            self.rewards[i] = self.cfg.reward.total(&terms);
            let info = &mut self.infos[i];
            info.terms = terms;
            info.clearance = clearance;
            info.goal_distance = goal_distance;
            info.end = end;
        }
        for i in 0..n {
            if self.agents[i].active {
                self.agents[i].prev_goal_distance = self.infos[i].goal_distance;
            }
        }
        self.resolve_events()?;
        // Truncation and the end of the episode.
        let pursuers_left = (0..self.cfg.pursuers).any(|i| self.agents[i].active);
        let evaders_left = (self.cfg.pursuers..n).any(|i| self.agents[i].active);
        let cut = if self.t >= self.cfg.max_steps {
            Some(EndReason::StepLimit)
        } else if !pursuers_left || !evaders_left {
            Some(EndReason::NoOpponent)
        } else {
            None
        };
        if let Some(reason) = cut {
            for i in 0..n {
                if self.agents[i].active {
                    self.agents[i].active = false;
                    self.truncated[i] = true;
                    self.infos[i].end = Some(reason);
                }
            }
        }
        self.running = self.agents.iter().any(|a| a.active);
        for i in 0..n {
            if self.infos[i].end.is_some() || self.agents[i].active {
                self.observe(i);
            }
        }
        Ok(())
    }
}
