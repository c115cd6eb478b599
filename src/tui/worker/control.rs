//! The worker's controlled path: switching a control law on and off at the current state,
//! integrating one section period of the controlled system, and the control as the snapshot
//! reports it.

use super::Worker;
use crate::analysis::Benettin;
use crate::control::ControlSpec;
use crate::error::Result;
use crate::integrate::{Rk4, Trajectory};
use crate::model::Model;
use crate::tui::control_run::ControlledRun;
use crate::tui::protocol::ControlStatus;

impl Worker {
    /// Switch to the control `spec` at the current state (scheme `none`: back to the
    /// uncontrolled path).
    pub(super) fn switch_control(&mut self, spec: &ControlSpec) -> Result<()> {
        let (tau, x) = self.tau_state();
        if spec.is_active() {
            match &mut self.control {
                Some(c) => c.traj_mut().set_control(spec)?,
                None => {
                    let rk = Rk4::new(
                        Model::new(self.params)?,
                        self.preset.run.section,
                        self.preset.run.steps_per_period,
                        tau,
                    );
                    self.control = Some(ControlledRun::new(rk, self.preset.run.section, x, spec)?);
                }
            }
        } else if self.control.is_some() {
            self.control = None;
            let rk = Rk4::new(
                Model::new(self.params)?,
                self.preset.run.section,
                self.preset.run.steps_per_period,
                tau,
            );
            self.benettin = Benettin::new(Trajectory::new(rk, x));
        }
        self.control_on = self
            .control
            .as_ref()
            .filter(|c| c.traj().is_on())
            .map(|_| (self.periods_total, tau));
        self.divergence = None;
        Ok(())
    }

    /// Integrate one section period of the controlled system (the state, the samples, the
    /// section point and the exponents all from the controlled run).
    pub(super) fn step_period_controlled(&mut self, record: bool) {
        let Worker {
            control: Some(run),
            pending,
            window,
            config,
            ..
        } = self
        else {
            return;
        };
        if self.settling == 0 && !run.accumulating() && run.running.is_empty() {
            run.restart_accumulation(true);
            self.accumulation_start_total = self.periods_total;
        }
        if run.running.len() >= config.lyapunov_cap {
            run.stop_accumulating();
        }
        let accumulate = run.accumulating();
        let was_on = run.traj().is_on();
        let cap = config.sample_capacity;
        let record = record || window.is_some();
        let result = run.step_period(self.stride, record, |tau, x| {
            pending.samples.push_back([tau, x[0], x[1]]);
            if pending.samples.len() > cap {
                pending.samples.pop_front();
            }
            if let Some(w) = window {
                w.beta.push(x[0]);
                w.v.push(x[1]);
            }
        });
        pending.changed = true;
        let section = match result {
            Ok(x) => x,
            Err(e) => {
                self.divergence = Some(e);
                return;
            }
        };
        if !was_on && run.traj().is_on() {
            self.control_on = Some((self.periods_total, run.traj().spec().start));
        }
        let n = run.traj().rk.steps_per_period;
        let last = run.running.last().copied();
        let averaged = run.running.len() as u64;
        self.periods_total += 1;
        self.steps_total += n as u64;
        if self.settling > 0 {
            self.settling -= 1;
            return;
        }
        self.pending.section.push_back(section);
        if self.pending.section.len() > self.config.section_capacity {
            self.pending.section.pop_front();
        }
        if let (true, Some(last)) = (accumulate, last) {
            self.pending.lyapunov.push((averaged, last));
        }
        self.spectrum_step();
    }

    /// Whether a control is on at the current τ.
    pub(super) fn control_status_on(&self) -> bool {
        self.control.as_ref().is_some_and(|c| c.traj().is_on())
    }

    /// The control as the snapshot reports it.
    pub(super) fn control_status(&self) -> Option<ControlStatus> {
        let run = self.control.as_ref()?;
        let on = run.traj().is_on();
        let on_at = self
            .control_on
            .filter(|(total, _)| on && *total >= self.epoch_start_total);
        Some(ControlStatus {
            scheme: run.scheme(),
            on,
            effort: run.effort(),
            mu: run.traj().mu(),
            mean_divergence: run.mean_divergence(),
            on_at_period: on_at
                .map(|(total, _)| total.saturating_sub(self.accumulation_start_total))
                .filter(|_| self.settling == 0),
            on_at_tau: on_at.map(|(_, tau)| tau),
            spectrum: run.delay_spectrum(),
        })
    }
}
