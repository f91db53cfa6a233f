//! Co-simulation: the step, input and output derivatives, and the step status.

use super::*;
use crate::layer::variables::Causality;

impl<M: Model> Instance<M> {
    #[inline]
    fn check_order(&mut self, call: Call, order: &[i32]) -> Result<(), Status> {
        match order.iter().find(|&&o| o != 1) {
            Some(o) => Err(self.refuse_with(
                call,
                format_args!("derivative order {o} is not supported (only 1)"),
            )),
            None => Ok(()),
        }
    }

    /// Says why a step from `t` over `h` is refused (its checks pass in every working master).
    #[cold]
    #[inline(never)]
    fn refuse_step(&mut self, t: f64, h: f64) -> Status {
        let why = if !(h > 0.0) || !h.is_finite() {
            format!("communicationStepSize = {h} must be positive and finite")
        } else if !((t - self.time).abs() <= 1e-9 * (1.0 + self.time.abs())) {
            format!(
                "currentCommunicationPoint = {t} is not the current time {}",
                self.time
            )
        } else {
            format!(
                "communicationStepSize = {h:e} is below the resolution of the time {:e}: t + h == t",
                self.time
            )
        };
        self.report(Status::Error, Call::DoStep, &why)
    }
}

impl<M: Model> CoSimulation for Instance<M> {
    fn set_real_input_derivatives(&mut self, vr: &[u32], order: &[i32], values: &[f64]) -> Status {
        const C: Call = Call::SetInputDerivatives;
        self.answer(|this| {
            this.allow(C)?;
            this.check_lengths(C, vr.len(), values.len())?;
            this.check_lengths(C, vr.len(), order.len())?;
            this.check_order(C, order)?;
            for &r in vr {
                let v = this.lookup(C, r, Kind::Real)?;
                if v.causality != Causality::Input {
                    return Err(this.refuse_with(C, format_args!("{} is not an input", v.name)));
                }
            }
            this.apply_all(
                C,
                vr,
                values,
                |m, r, x| m.set_input_derivative(r, x),
                values::errors,
            )
        })
    }

    fn get_real_output_derivatives(
        &mut self,
        vr: &[u32],
        order: &[i32],
        out: &mut [f64],
    ) -> Status {
        const C: Call = Call::GetOutputDerivatives;
        self.answer(|this| {
            this.allow(C)?;
            this.check_lengths(C, vr.len(), out.len())?;
            this.check_lengths(C, vr.len(), order.len())?;
            this.check_order(C, order)?;
            for &r in vr {
                this.lookup(C, r, Kind::Real)?;
            }
            for (&r, slot) in vr.iter().zip(out.iter_mut()) {
                match this.model.output_derivative(r) {
                    Ok(d) if d.is_finite() => *slot = d,
                    Ok(d) => {
                        return Err(this.refuse_with(
                            C,
                            format_args!(
                                "the derivative of value reference {r} is {d}: an input derivative is too large"
                            ),
                        ))
                    }
                    Err(why) => return Err(this.report(Status::Error, C, &why)),
                }
            }
            Ok(())
        })
    }

    fn do_step(&mut self, t: f64, h: f64) -> Status {
        const C: Call = Call::DoStep;
        if let Err(s) = self.allow(C) {
            return s;
        }
        // The master's time is the instance's (to rounding), the step positive, finite and
        // large enough to move the time.
        let positive = h > 0.0 && h.is_finite();
        let now = (t - self.time).abs() <= 1e-9 * (1.0 + self.time.abs());
        if !(positive && now && self.time + h != self.time) {
            return self.refuse_step(t, h);
        }
        // A model is unchanged by a step that fails and discards one that would end with a
        // non-finite output (the contract of Model::do_step).
        self.returned_early = false;
        let fmi3 = self.standard == Standard::Fmi3;
        match self.model.do_step(self.time, h) {
            Ok(warning) => {
                // The model stepped from the layer's time, not the master's (they agree to
                // the tolerance of the check above), so both clocks stay the same.
                self.time += h;
                self.last_successful_time = self.time;
                match warning {
                    Some(w) => self.report(Status::Warning, C, &w),
                    None => Status::Ok,
                }
            }
            // FMI 2.0 enters "step failed"; after fmi3Discard the state is as before the
            // call and the master may go on, e.g. with a shorter step (FMI 3.0 §4.2.1).
            Err(StepError::Discard(why)) => {
                let way = if fmi3 {
                    format!(
                        "the instance stays in Step Mode as it was before the step: a shorter \
                         step or other inputs may follow, as may {} or {}",
                        Call::SetFmuState.name(self.standard),
                        Call::Reset.name(self.standard),
                    )
                } else {
                    self.phase = Phase::StepDiscarded;
                    Phase::StepDiscarded
                        .way_out(self.standard)
                        .unwrap_or_default()
                };
                self.report(Status::Discard, C, &format!("{why}; {way}"))
            }
            Err(StepError::Error(why)) => self.report(Status::Error, C, &why),
            // The model ended the simulation inside the step, at `at`. FMI 2.0: fmi2Discard
            // with fmi2Terminated (§4.2.3); FMI 3.0: fmi3OK with terminateSimulation, and an
            // early return where the master allows it (§4.2.1).
            Err(StepError::Ended { at, why }) => {
                self.time = at;
                self.last_successful_time = at;
                if fmi3 {
                    self.returned_early = self.early_return_allowed;
                    self.event(&format!("{}: {why}", self.name(C)));
                    Status::Ok
                } else {
                    self.phase = Phase::StepDiscarded;
                    self.report(Status::Discard, C, &why)
                }
            }
        }
    }

    fn last_successful_time(&mut self) -> (Status, f64) {
        match self.allow_status(Call::GetRealStatus) {
            Status::Ok => (Status::Ok, self.last_successful_time),
            s => (s, f64::NAN),
        }
    }

    fn terminated(&mut self) -> (Status, bool) {
        match self.allow_status(Call::GetBooleanStatus) {
            Status::Ok => (Status::Ok, self.model.terminated()),
            s => (s, false),
        }
    }

    fn step_result(&self) -> (bool, bool, f64) {
        (
            self.model.terminated(),
            self.returned_early,
            self.last_successful_time,
        )
    }

    fn allow_early_return(&mut self, allowed: bool) {
        self.early_return_allowed = allowed;
    }

    fn allow_status(&mut self, call: Call) -> Status {
        self.answer(|this| this.allow(call))
    }
}
