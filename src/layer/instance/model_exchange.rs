//! Model exchange: the master sets time and states and reads derivatives, event indicators
//! and nominals; events update the discrete state.

use super::*;

impl<M: Model> Instance<M> {
    /// Reports a state or value outside the model's domain: Discard while the master
    /// integrates (`integrating`), else Error.
    #[cold]
    #[inline(never)]
    pub(super) fn report_outside(&mut self, call: Call, why: &str) -> Status {
        let status = if self.integrating() {
            Status::Discard
        } else {
            Status::Error
        };
        self.report(status, call, why)
    }

    /// Reads a vector of the model (states, derivatives, ...) after the phase and length checks.
    fn read_vector(
        &mut self,
        call: Call,
        out: &mut [f64],
        expected: usize,
        read: impl FnOnce(&mut M, &mut [f64]) -> Result<(), String>,
    ) -> Status {
        self.answer(|this| {
            this.allow(call)?;
            this.check_count(call, out.len(), expected)?;
            // Outside the model's domain a function has no value to give: while the master
            // integrates, fmi2Discard, so that its integrator retries with a shorter step (FMI
            // 2.0 §2.1.3); in any other phase there is no step to shorten: fmi2Error.
            read(&mut this.model, out).map_err(|why| this.report_outside(call, &why))?;
            match out.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(this.report_outside(
                    call,
                    &format!(
                        "entry {i} is {}: the state has left the model's domain",
                        out[i]
                    ),
                )),
                None => Ok(()),
            }
        })
    }
}

impl<M: Model> ModelExchange for Instance<M> {
    fn number_of_states(&self) -> usize {
        M::info().states.len()
    }

    fn number_of_event_indicators(&self) -> usize {
        M::info().event_indicators.len()
    }

    fn set_time(&mut self, t: f64) -> Status {
        const C: Call = Call::SetTime;
        if let Err(s) = self.allow(C) {
            return s;
        }
        if !t.is_finite() {
            return self.refuse_with(C, format_args!("time = {t} is not finite"));
        }
        if self.standard == Standard::Fmi3 && t < self.event_time {
            let since = self.event_time;
            return self.refuse_with(
                C,
                format_args!("time = {t} is before the start or the last event, t = {since}"),
            );
        }
        self.time = t;
        self.last_successful_time = t;
        Status::Ok
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        const C: Call = Call::SetContinuousStates;
        self.answer(|this| {
            this.allow(C)?;
            this.check_count(C, x.len(), M::info().states.len())?;
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                let name = M::info()
                    .variable(M::info().states[i], Kind::Real)
                    .map_or("?", |v| v.name);
                return Err(this.refuse_with(
                    C,
                    format_args!("{name} = {} is not finite; the state is kept", x[i]),
                ));
            }
            // A finite state the model has no configuration for is outside its domain: a
            // variable-step integrator's trial overshot, and retries with a shorter step.
            this.model.set_continuous_states(x).map_err(|why| {
                this.report_outside(
                    C,
                    &format!("{why}; the state is kept (outside the model's domain: retry with a shorter step)"),
                )
            })
        })
    }

    fn get_continuous_states(&mut self, x: &mut [f64]) -> Status {
        let n = M::info().states.len();
        self.read_vector(Call::GetContinuousStates, x, n, |m, x| {
            m.continuous_states(x);
            Ok(())
        })
    }

    fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        let n = M::info().states.len();
        self.read_vector(Call::GetDerivatives, dx, n, |m, dx| m.derivatives(dx))
    }

    fn get_event_indicators(&mut self, z: &mut [f64]) -> Status {
        let n = M::info().event_indicators.len();
        self.read_vector(Call::GetEventIndicators, z, n, |m, z| {
            m.event_indicators(z);
            Ok(())
        })
    }

    fn get_nominals(&mut self, x: &mut [f64]) -> Status {
        let n = M::info().states.len();
        self.read_vector(Call::GetNominals, x, n, |m, x| {
            m.nominals(x);
            Ok(())
        })
    }

    fn enter_event_mode(&mut self) -> Status {
        match self.allow(Call::EnterEventMode) {
            Ok(()) => {
                self.phase = Phase::EventMode;
                self.event_time = self.time;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    fn new_discrete_states(&mut self) -> (Status, EventInfo) {
        const C: Call = Call::NewDiscreteStates;
        if let Err(s) = self.allow(C) {
            return (s, EventInfo::default());
        }
        let was_terminated = self.model.terminated();
        match self.model.update_discrete_states() {
            Ok(outcome) => {
                let info = EventInfo {
                    terminate_simulation: outcome.terminate.is_some() || self.model.terminated(),
                    values_of_continuous_states_changed: false,
                };
                if let Some(why) = outcome.terminate.filter(|_| !was_terminated) {
                    self.event(&format!("t = {}: {why}", self.time));
                }
                let status = match outcome.warning {
                    Some(w) => self.report(Status::Warning, C, &w),
                    None => Status::Ok,
                };
                (status, info)
            }
            Err(why) => (self.report(Status::Error, C, &why), EventInfo::default()),
        }
    }

    fn enter_continuous_time_mode(&mut self) -> Status {
        match self.allow(Call::EnterContinuousTimeMode) {
            Ok(()) => {
                self.phase = Phase::ContinuousTimeMode;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    fn completed_integrator_step(&mut self) -> (Status, bool, bool) {
        match self.allow(Call::CompletedIntegratorStep) {
            Ok(()) => (Status::Ok, false, self.model.terminated()),
            Err(s) => (s, false, false),
        }
    }
}
