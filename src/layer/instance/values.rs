//! The getters and setters of variable values: checked all first, then applied all or none.

use super::*;
use crate::layer::variables::Causality;

/// The Integer calls (FMI 2.0 for both kinds, FMI 3.0's Int32) or the Enumeration ones
/// (FMI 3.0's Int64).
fn integer_kind(call: Call) -> Kind {
    match call {
        Call::GetEnumeration | Call::SetEnumeration => Kind::Enumeration,
        _ => Kind::Integer,
    }
}

/// The answer to every refused value of a call that model exchange never discards.
pub(super) fn errors<M, T>(_: &M, _: u32, _: T) -> Status {
    Status::Error
}

/// The answer to a Real input `m` refused: Discard while a model-exchange master integrates
/// and the value lies inside its declared range (`Instance::integrating`), else Error.
fn input_refusal<M: Model>(integrating: bool, m: &M, r: u32, x: f64) -> Status {
    if integrating && m.refusal_is_out_of_domain(r, x) {
        Status::Discard
    } else {
        Status::Error
    }
}

impl<M: Model> Instance<M> {
    /// Sets values one by one after checking all of them, so a refused call changes nothing.
    /// `status_of` answers a value the model refuses.
    fn set_values<T: Copy + std::fmt::Debug>(
        &mut self,
        call: Call,
        kind: Kind,
        vr: &[u32],
        values: &[T],
        mut apply: impl FnMut(&mut M, u32, T) -> Result<(), String>,
        status_of: impl Fn(&M, u32, T) -> Status,
    ) -> Status {
        self.answer(|this| {
            this.allow(call)?;
            this.check_lengths(call, vr.len(), values.len())?;
            for &r in vr {
                let v = this.lookup(call, r, kind)?;
                this.check_settable(call, v)?;
            }
            this.apply_all(call, vr, values, &mut apply, status_of)
        })
    }

    /// Applies checked values one by one, all or none. `apply` refuses a single value without
    /// changing the model, so only several values need a copy to fall back to; `status_of`
    /// answers the refused one.
    pub(super) fn apply_all<T: Copy>(
        &mut self,
        call: Call,
        vr: &[u32],
        values: &[T],
        mut apply: impl FnMut(&mut M, u32, T) -> Result<(), String>,
        status_of: impl Fn(&M, u32, T) -> Status,
    ) -> Result<(), Status> {
        if let ([r], [x]) = (vr, values) {
            return apply(&mut self.model, *r, *x).map_err(|why| {
                let status = status_of(&self.model, *r, *x);
                self.report(status, call, &why)
            });
        }
        let mut candidate = self.model.clone();
        for (&r, &x) in vr.iter().zip(values) {
            if let Err(why) = apply(&mut candidate, r, x) {
                let status = status_of(&candidate, r, x);
                return Err(self.report(status, call, &why));
            }
        }
        self.model = candidate;
        Ok(())
    }

    /// Whether a model-exchange master is integrating (Continuous-Time Mode): a finite state
    /// or input it sets there that lies outside the model's domain (inside its declared
    /// range) is its integrator's trial, answered with Discard so that it retries with a
    /// shorter step (FMI 2.0 §2.1.3); everywhere else, and for a NaN or a value outside the
    /// declared range, a refusal is an Error.
    #[inline]
    pub(super) fn integrating(&self) -> bool {
        self.interface == Interface::ModelExchange && self.phase == Phase::ContinuousTimeMode
    }

    fn get_values<T>(
        &mut self,
        call: Call,
        kind: Kind,
        vr: &[u32],
        out: &mut [T],
        mut read: impl FnMut(&mut M, &Variable, f64) -> T,
    ) -> Status {
        self.answer(|this| {
            this.allow(call)?;
            this.check_lengths(call, vr.len(), out.len())?;
            for &r in vr {
                this.lookup(call, r, kind)?;
            }
            let time = this.time;
            let fmi2 = this.standard == Standard::Fmi2;
            for (&r, slot) in vr.iter().zip(out.iter_mut()) {
                let v = M::info()
                    .variable_of(r, kind, fmi2)
                    .expect("looked up above");
                *slot = read(&mut this.model, v, time);
            }
            Ok(())
        })
    }

    #[cold]
    #[inline(never)]
    fn refuse_non_finite(&mut self, vr: &[u32], out: &[f64]) -> Status {
        let (r, x) = vr
            .iter()
            .zip(out)
            .find(|(_, x)| !x.is_finite())
            .expect("a non-finite value was read");
        let name = M::info().variable(*r, Kind::Real).map_or("?", |v| v.name);
        self.report(
            Status::Error,
            Call::GetReal,
            &format!("{name} = {x} is not finite at the inputs as set: set them back inside the model's domain"),
        )
    }

    /// Whether an FMI 3.0 call names an input-derivative variable (`der(l_MT)`, ...).
    #[inline]
    fn names_input_derivative(&self, vr: &[u32]) -> bool {
        self.standard == Standard::Fmi3
            && !M::info().input_derivatives.is_empty()
            && vr.iter().any(|&r| M::info().derivative_of(r).is_some())
    }

    /// fmi3GetFloat64 with input derivatives among the value references.
    #[cold]
    fn get_reals_with_input_derivatives(&mut self, vr: &[u32], out: &mut [f64]) -> Status {
        const C: Call = Call::GetReal;
        self.answer(|this| {
            this.allow(C)?;
            this.check_lengths(C, vr.len(), out.len())?;
            for &r in vr {
                if M::info().derivative_of(r).is_none() {
                    this.lookup(C, r, Kind::Real)?;
                }
            }
            let time = this.time;
            for (&r, slot) in vr.iter().zip(out.iter_mut()) {
                *slot = match M::info().derivative_of(r) {
                    Some(input) => this.model.input_derivative(input),
                    None => match M::info().variable(r, Kind::Real) {
                        Some(v) if v.causality == Causality::Independent => time,
                        _ => this.model.get_real(r),
                    },
                };
            }
            Ok(())
        })
    }

    /// fmi3SetFloat64 with input derivatives among the value references, or a setter naming
    /// continuous states in continuous-time mode (FMI 2.0 §3.2.3 condition 5, FMI 3.0 §3.2.1
    /// allow it), or both in one call, as CasADi's FMU import sets every input and state.
    /// Each derivative is set where its input may be set, as fmi2SetRealInputDerivatives
    /// would set it; each state as fmi*SetContinuousStates would, a NaN refused, the other
    /// states kept; the rest like any input; all or none.
    #[cold]
    fn set_reals_with_derivatives_or_states(&mut self, vr: &[u32], values: &[f64]) -> Status {
        const C: Call = Call::SetReal;
        self.answer(|this| {
            this.allow(C)?;
            this.check_lengths(C, vr.len(), values.len())?;
            let info = M::info();
            let states = this.phase == Phase::ContinuousTimeMode;
            for (&r, &x) in vr.iter().zip(values) {
                let target = info.derivative_of(r).unwrap_or(r);
                let v = this.lookup(C, target, Kind::Real)?;
                if !(states && info.states.contains(&r)) {
                    this.check_settable(C, v)?;
                }
                // While the master integrates a NaN is its mistake, not its integrator's trial.
                if states && !x.is_finite() {
                    return Err(this.refuse_with(
                        C,
                        format_args!("{} = {x} is not finite; nothing is set", v.name),
                    ));
                }
            }
            let integrating = this.integrating();
            let is_state = |r: u32| states && info.states.contains(&r);
            // The inputs and their derivatives first, then every state named in one
            // set_continuous_states: the point set is the one the call names, whatever its
            // order.
            let mut candidate = this.model.clone();
            for (&r, &x) in vr.iter().zip(values) {
                let set = match info.derivative_of(r) {
                    Some(input) => candidate.set_input_derivative(input, x),
                    None if is_state(r) => continue,
                    None => candidate.set_real(r, x),
                };
                if let Err(why) = set {
                    let status = input_refusal(integrating, &candidate, r, x);
                    return Err(this.report(status, C, &why));
                }
            }
            if vr.iter().any(|&r| is_state(r)) {
                let mut all = vec![0.0; info.states.len()];
                candidate.continuous_states(&mut all);
                for (&r, &x) in vr.iter().zip(values) {
                    if let Some(i) = info.states.iter().position(|&s| s == r) {
                        all[i] = x;
                    }
                }
                if let Err(why) = candidate.set_continuous_states(&all) {
                    return Err(this.report_outside(C, &format!("{why}; the state is kept")));
                }
            }
            this.model = candidate;
            Ok(())
        })
    }
}

impl<M: Model> Values for Instance<M> {
    fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> Status {
        let status = if self.names_input_derivative(vr) {
            self.get_reals_with_input_derivatives(vr, out)
        } else {
            self.get_values(Call::GetReal, Kind::Real, vr, out, |m, v, time| {
                if v.causality == Causality::Independent {
                    time
                } else {
                    m.get_real(v.vr)
                }
            })
        };
        // A set input is solved when it is read (a model checks its steps' ends, not each
        // set): a master never gets a non-finite number with fmi2OK.
        if status == Status::Ok && !out.iter().all(|x| x.is_finite()) {
            return self.refuse_non_finite(vr, out);
        }
        status
    }

    fn get_integer(&mut self, call: Call, vr: &[u32], out: &mut [i32]) -> Status {
        let kind = integer_kind(call);
        self.get_values(call, kind, vr, out, |m, v, _| m.get_integer(v.vr))
    }

    fn get_boolean(&mut self, vr: &[u32], out: &mut [i32]) -> Status {
        self.get_values(Call::GetBoolean, Kind::Boolean, vr, out, |m, v, _| {
            m.get_boolean(v.vr) as i32
        })
    }

    fn get_string_count(&mut self, vr: &[u32]) -> Status {
        let mut none: Vec<()> = vr.iter().map(|_| ()).collect();
        self.get_values(Call::GetString, Kind::String, vr, &mut none, |_, _, _| ())
    }

    fn set_real(&mut self, vr: &[u32], values: &[f64]) -> Status {
        // In Continuous-Time Mode a call naming a state, or carrying a NaN, goes the way that
        // refuses a NaN before the model sees it.
        if self.names_input_derivative(vr)
            || (self.phase == Phase::ContinuousTimeMode
                && vr
                    .iter()
                    .zip(values)
                    .any(|(r, x)| M::info().states.contains(r) || !x.is_finite()))
        {
            return self.set_reals_with_derivatives_or_states(vr, values);
        }
        let integrating = self.integrating();
        self.set_values(
            Call::SetReal,
            Kind::Real,
            vr,
            values,
            |m, r, x| m.set_real(r, x),
            move |m, r, x| input_refusal(integrating, m, r, x),
        )
    }

    fn set_integer(&mut self, call: Call, vr: &[u32], values: &[i32]) -> Status {
        let kind = integer_kind(call);
        self.set_values(
            call,
            kind,
            vr,
            values,
            |m, r, x| m.set_integer(r, x),
            errors,
        )
    }

    fn no_variables(&mut self, call: Call, vr: &[u32]) -> Status {
        self.answer(|this| {
            this.allow(call)?;
            match vr.first() {
                Some(r) => Err(this.refuse_with(
                    call,
                    format_args!(
                        "unknown value reference {r}: the model has no variable of this type"
                    ),
                )),
                None => Ok(()),
            }
        })
    }

    fn set_boolean(&mut self, vr: &[u32], values: &[i32]) -> Status {
        let (no, yes) = match self.standard {
            Standard::Fmi2 => ("fmi2False", "fmi2True"),
            Standard::Fmi3 => ("fmi3False", "fmi3True"),
        };
        self.set_values(
            Call::SetBoolean,
            Kind::Boolean,
            vr,
            values,
            |m, r, x| match x {
                0 | 1 => m.set_boolean(r, x == 1),
                _ => Err(format!(
                    "{} = {x} is neither {no} (0) nor {yes} (1)",
                    M::info().variable(r, Kind::Boolean).map_or("?", |v| v.name)
                )),
            },
            errors,
        )
    }

    fn set_string_count(&mut self, vr: &[u32]) -> Status {
        let none: Vec<()> = vr.iter().map(|_| ()).collect();
        self.set_values(
            Call::SetString,
            Kind::String,
            vr,
            &none,
            |_, r, _| Err(format!("no String {r}")),
            errors,
        )
    }
}
