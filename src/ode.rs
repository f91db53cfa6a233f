//! Error-controlled integration over one communication step.
//!
//! Bogacki–Shampine 3(2) with first-same-as-last and an elementary step-size controller.
//! Why not a crate: the FMUs integrate over one communication interval per call, on a
//! budget of a few hundred nanoseconds, resuming with the last internal step size and the
//! last derivative; `ode_solvers` integrates whole trajectories into allocated output
//! vectors and restarts its step-size search each call. Both models have 1–2 states, are
//! non-stiff at the thesis' speeds (|∂f/∂y| ≲ 10³ s⁻¹) and have kinks (clamps), where a
//! low-order method with error control is the better tool.

/// The right-hand side: dy/dt at (t, y), or the reason it cannot be evaluated there.
pub trait Rhs<const N: usize> {
    type Error;
    fn eval(&mut self, t: f64, y: &[f64; N]) -> Result<[f64; N], Self::Error>;
    /// Called on every accepted step, so a model can pull states back into their domain
    /// (e.g. a length held at its minimum).
    fn project(&mut self, _y: &mut [f64; N]) {}
}

/// What the integrator keeps between calls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integrator {
    /// Relative and absolute tolerance on every state.
    pub tolerance: f64,
    /// Internal step size to try first, carried from the last accepted step.
    pub step_hint: f64,
}

/// Smallest internal step, relative to the interval, before a step is accepted as it is.
const MIN_STEP_FRACTION: f64 = 1e-9;
const MAX_STEPS: usize = 100_000;

impl Integrator {
    pub fn new(tolerance: f64) -> Self {
        Integrator {
            tolerance,
            step_hint: f64::INFINITY,
        }
    }

    /// Integrates from `t0` over `h` starting at `y` with derivative `dy0` = f(t0, y).
    /// Returns the state and its derivative at t0 + h.
    pub fn advance<const N: usize, F: Rhs<N>>(
        &mut self,
        f: &mut F,
        t0: f64,
        h: f64,
        mut y: [f64; N],
        mut dy: [f64; N],
    ) -> Result<([f64; N], [f64; N]), F::Error> {
        let t_end = t0 + h;
        let mut t = t0;
        let min_step = h * MIN_STEP_FRACTION;
        let mut proposed = self.step_hint.min(h);
        for _ in 0..MAX_STEPS {
            let remaining = t_end - t;
            if remaining <= min_step * 0.5 {
                break;
            }
            let last = proposed >= remaining * (1.0 - 1e-12);
            let step = if last { remaining } else { proposed };
            let t_next = if last { t_end } else { t + step };
            let k1 = dy;
            // A trial point outside the model's domain rejects this internal step, not the
            // interval: only at the smallest step is the failure the model's answer.
            let (k2, k3, y_new, k4) = match Self::stages(f, t, step, t_next, &y, &k1) {
                Ok(stages) => stages,
                Err(e) if step <= min_step => return Err(e),
                Err(_) => {
                    proposed = (step * 0.25).max(min_step);
                    continue;
                }
            };
            let mut err: f64 = 0.0;
            for i in 0..N {
                let e = step
                    * (-5.0 / 72.0 * k1[i] + 1.0 / 12.0 * k2[i] + 1.0 / 9.0 * k3[i]
                        - 1.0 / 8.0 * k4[i]);
                let scale = self.tolerance * (1.0 + y[i].abs().max(y_new[i].abs()));
                err = err.max((e / scale).abs());
            }
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 / err.cbrt()).clamp(0.2, 5.0)
            };
            if err <= 1.0 || step <= min_step {
                t = t_next;
                y = y_new;
                f.project(&mut y);
                dy = if y == y_new { k4 } else { f.eval(t, &y)? };
                // A last step cut short to land on t_end says nothing against the proposal.
                proposed = if last {
                    proposed.max(step * factor)
                } else {
                    step * factor
                };
                if last {
                    break;
                }
            } else {
                proposed = (step * factor).max(min_step);
            }
        }
        self.step_hint = proposed;
        Ok((y, dy))
    }
}

impl Integrator {
    /// The three new stages of one Bogacki–Shampine step from `t` to `t_next` = t + `step`
    /// (exactly the end of the interval on the last step) and the 3rd-order solution.
    #[allow(clippy::type_complexity)]
    fn stages<const N: usize, F: Rhs<N>>(
        f: &mut F,
        t: f64,
        step: f64,
        t_next: f64,
        y: &[f64; N],
        k1: &[f64; N],
    ) -> Result<([f64; N], [f64; N], [f64; N], [f64; N]), F::Error> {
        let k2 = f.eval(t + 0.5 * step, &axpy(y, 0.5 * step, k1))?;
        let k3 = f.eval(t + 0.75 * step, &axpy(y, 0.75 * step, &k2))?;
        let mut y_new = [0.0; N];
        for i in 0..N {
            y_new[i] = y[i] + step * (2.0 / 9.0 * k1[i] + 1.0 / 3.0 * k2[i] + 4.0 / 9.0 * k3[i]);
        }
        let k4 = f.eval(t_next, &y_new)?;
        Ok((k2, k3, y_new, k4))
    }
}

#[inline]
fn axpy<const N: usize>(y: &[f64; N], a: f64, x: &[f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = y[i] + a * x[i];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Oscillator;
    impl Rhs<2> for Oscillator {
        type Error = ();
        fn eval(&mut self, _t: f64, y: &[f64; 2]) -> Result<[f64; 2], ()> {
            Ok([y[1], -y[0]])
        }
    }

    #[test]
    fn harmonic_oscillator_stays_within_tolerance_for_any_communication_step() {
        for &(h, tol) in &[(1e-3_f64, 1e-8_f64), (1e-1, 1e-8), (1.0, 1e-10)] {
            let mut integ = Integrator::new(tol);
            let (mut y, mut dy) = ([1.0, 0.0], [0.0, -1.0]);
            let n = (2.0_f64 / h).round() as usize;
            for k in 0..n {
                (y, dy) = integ
                    .advance(&mut Oscillator, k as f64 * h, h, y, dy)
                    .unwrap();
            }
            let t = n as f64 * h;
            let err = (y[0] - t.cos()).abs().max((y[1] + t.sin()).abs());
            assert!(err < 200.0 * tol, "h={h} tol={tol}: error {err}");
        }
    }

    struct Failing;
    impl Rhs<1> for Failing {
        type Error = &'static str;
        fn eval(&mut self, t: f64, _y: &[f64; 1]) -> Result<[f64; 1], &'static str> {
            if t > 0.5 {
                Err("out of domain")
            } else {
                Ok([1.0])
            }
        }
    }

    /// dy/dt = 1 − y approaches 1 but never reaches it; the domain is y < 1.05. A first
    /// trial step over the whole interval overshoots past 1.05 (explicit stages do).
    struct Approach;
    impl Rhs<1> for Approach {
        type Error = &'static str;
        fn eval(&mut self, _t: f64, y: &[f64; 1]) -> Result<[f64; 1], &'static str> {
            if y[0] >= 1.05 {
                Err("out of domain")
            } else {
                Ok([10.0 * (1.0 - y[0])])
            }
        }
    }

    #[test]
    fn a_trial_step_outside_the_domain_is_shortened_not_fatal() {
        let mut integ = Integrator::new(1e-8);
        let (y, _) = integ
            .advance(&mut Approach, 0.0, 1.0, [0.0], [10.0])
            .unwrap();
        assert!(
            (y[0] - (1.0 - (-10.0f64).exp())).abs() < 1e-6,
            "y(1) = {}",
            y[0]
        );
    }

    #[test]
    fn a_failing_right_hand_side_is_reported_not_hidden() {
        let mut integ = Integrator::new(1e-6);
        assert_eq!(
            integ.advance(&mut Failing, 0.0, 1.0, [0.0], [1.0]),
            Err("out of domain")
        );
    }
}
