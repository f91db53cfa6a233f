//! Error-controlled integration over one communication step.
//!
//! Embedded explicit Runge–Kutta pairs with first-same-as-last and an elementary step-size
//! controller: Bogacki–Shampine 3(2), three new stages a step, for the MT unit, whose
//! right-hand side has kinks (clamps) and whose steps at the thesis' tolerance span a
//! 1e-4 s communication step; for the smooth leg BS3 over the whole interval where that
//! meets the tolerance (1e-4 s steps), else Dormand–Prince 5(4), six new stages a step,
//! which at 1e-3 s takes one step where BS3 takes eight. Where the input is slow, the MT unit
//! takes one Heun step (two evaluations) if that meets the tolerance.
//! Why not a crate: the FMUs integrate over one communication interval per call, on a
//! budget of a few hundred nanoseconds, resuming with the last internal step size and the
//! last derivative; `ode_solvers` integrates whole trajectories into allocated output
//! vectors and restarts its step-size search each call. Both models have 1–2 states and
//! are non-stiff at the thesis' speeds (|∂f/∂y| ≲ 10³ s⁻¹).

/// The right-hand side: dy/dt at (t, y), or the reason it cannot be evaluated there.
pub trait Rhs<const N: usize> {
    type Error;
    /// The states whose error estimate chooses the step size: the first `CONTROLLED`. The
    /// rest (quadratures such as work integrals) are integrated on the same stages.
    const CONTROLLED: usize = N;
    fn eval(&mut self, t: f64, y: &[f64; N]) -> Result<[f64; N], Self::Error>;
    /// The longest internal step: where a clamped rate is the same at every stage, the
    /// error estimate is zero however far a step goes, so a model bounds how far it may.
    fn max_step(&self) -> f64 {
        f64::INFINITY
    }
    /// Called on every accepted step, so a model can pull states back into their domain
    /// (e.g. a length held at its minimum).
    fn project(&mut self, _y: &mut [f64; N]) {}
}

/// An embedded pair with first-same-as-last: the last stage is evaluated at the solution.
#[derive(Debug, PartialEq)]
pub struct Pair {
    /// Number of stages, the first and last included.
    stages: usize,
    /// c_i: stage i at t + c_i·step.
    c: [f64; 7],
    /// a_ij, j < i; row `stages − 1` holds the weights b of the solution.
    a: [[f64; 7]; 7],
    /// Weights of the error estimate, b − b̂.
    e: [f64; 7],
    /// Order of the embedded (lower-order) solution, which fixes the controller's exponent.
    lower_order: i32,
}

/// Heun's method with Euler's as the embedded one, 2(1): two new stages a step. Only ever
/// tried as the quick pair of [`Integrator::advance_quick_first`], where inputs are slow.
pub const HE21: Pair = Pair {
    stages: 3,
    c: [0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
    a: [
        [0.0; 7],
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0; 7],
        [0.0; 7],
        [0.0; 7],
        [0.0; 7],
    ],
    e: [-0.5, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
    lower_order: 1,
};

/// Bogacki & Shampine (1989), 3(2).
pub const BS32: Pair = Pair {
    stages: 4,
    c: [0.0, 0.5, 0.75, 1.0, 0.0, 0.0, 0.0],
    a: [
        [0.0; 7],
        [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.75, 0.0, 0.0, 0.0, 0.0, 0.0],
        [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
        [0.0; 7],
        [0.0; 7],
        [0.0; 7],
    ],
    e: [
        -5.0 / 72.0,
        1.0 / 12.0,
        1.0 / 9.0,
        -1.0 / 8.0,
        0.0,
        0.0,
        0.0,
    ],
    lower_order: 2,
};

/// Dormand & Prince (1980), 5(4).
pub const DP54: Pair = Pair {
    stages: 7,
    c: [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0],
    a: [
        [0.0; 7],
        [0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
            0.0,
        ],
        [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
            0.0,
        ],
    ],
    e: [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ],
    lower_order: 4,
};

/// What the integrator keeps between calls; the model names its pair on every call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integrator {
    /// Relative and absolute tolerance on every state.
    pub tolerance: f64,
    /// Internal step size to try first, carried from the last accepted step.
    pub step_hint: f64,
    /// Whether the last call ran out of trials and took the rest of its interval in one step
    /// that did not meet the tolerance (the model reports a warning). Not part of any state.
    pub missed_tolerance: bool,
}

/// When [`Integrator::advance_quick_first`] next tries its quick pair.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuickTrials {
    /// Failed trials in a row, up to `MAX_BACKOFF`.
    pub failures: u32,
    /// Calls to go without a trial: 2^failures − 1 after a failure.
    pub wait: u32,
}

impl QuickTrials {
    /// The longest wait is 2^6 − 1 = 63 calls.
    pub const MAX_BACKOFF: u32 = 6;
}

/// Smallest internal step, relative to the interval, before a step is accepted as it is.
const MIN_STEP_FRACTION: f64 = 1e-9;
/// Trials per interval (a normal one takes one to ten). When they run out, the rest of the
/// interval is taken in one step whatever its error, so every call ends at t + h in bounded
/// time, and `missed_tolerance` says so.
const MAX_TRIALS: usize = 100_000;

impl Integrator {
    pub fn new(tolerance: f64) -> Self {
        Integrator {
            tolerance,
            step_hint: f64::INFINITY,
            missed_tolerance: false,
        }
    }

    /// Integrates from `t0` over `h` with `pair`, starting at `y` with derivative `dy0` =
    /// f(t0, y). Returns the state and its derivative at t0 + h. Inlined, so the pair's
    /// coefficients are constants in each model's copy.
    #[inline(always)]
    pub fn advance<const N: usize, F: Rhs<N>>(
        &mut self,
        pair: &Pair,
        f: &mut F,
        t0: f64,
        h: f64,
        mut y: [f64; N],
        mut dy: [f64; N],
    ) -> Result<([f64; N], [f64; N]), F::Error> {
        let exponent = -1.0 / (pair.lower_order + 1) as f64;
        let (smallest, largest) = (
            (0.9f64 / 5.0).powi(pair.lower_order + 1),
            (0.9f64 / 0.2).powi(pair.lower_order + 1),
        );
        let t_end = t0 + h;
        let mut t = t0;
        let min_step = h * MIN_STEP_FRACTION;
        let mut proposed = self.step_hint.min(h).max(min_step);
        let max_step = f.max_step();
        self.missed_tolerance = false;
        let mut trials = 0;
        loop {
            let remaining = t_end - t;
            if remaining <= min_step * 0.5 {
                break;
            }
            trials += 1;
            let forced = trials > MAX_TRIALS;
            if forced {
                proposed = remaining;
            }
            // Capped only here, so an interval no longer than max_step runs as without it; a
            // forced step takes the rest of the interval whatever its length.
            let capped = if forced {
                proposed
            } else {
                proposed.min(max_step)
            };
            let last = capped >= remaining * (1.0 - 1e-12);
            let step = if last { remaining } else { capped };
            let t_next = if last { t_end } else { t + step };
            // A trial point outside the model's domain rejects this internal step, not the
            // interval: only at the smallest step is the failure the model's answer.
            let (k, y_new) = match Self::stages(pair, f, t, step, t_next, &y, &dy) {
                Ok(stages) => stages,
                Err(e) if step <= min_step || forced => return Err(e),
                Err(_) => {
                    proposed = (step * 0.25).max(min_step);
                    continue;
                }
            };
            let err = self.error(pair, step, &k, &y, &y_new, F::CONTROLLED);
            // 0.9 err^(−1/(q+1)) clamped to [0.2, 5]; the clamps tested first spare the powf.
            let factor = if err <= smallest {
                5.0
            } else if err >= largest {
                0.2
            } else {
                0.9 * err.powf(exponent)
            };
            if err <= 1.0 || step <= min_step || forced {
                self.missed_tolerance |= forced && err > 1.0;
                t = t_next;
                y = y_new;
                f.project(&mut y);
                let k_last = k[pair.stages - 1];
                dy = if y == y_new { k_last } else { f.eval(t, &y)? };
                // A last step cut short to land on t_end says nothing against the proposal.
                proposed = if last {
                    proposed.max(step * factor)
                } else {
                    (step * factor).max(min_step)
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

    /// The largest error estimate of a step, relative to the tolerance on each state.
    #[inline(always)]
    fn error<const N: usize>(
        &self,
        pair: &Pair,
        step: f64,
        k: &[[f64; N]; 7],
        y: &[f64; N],
        y_new: &[f64; N],
        controlled: usize,
    ) -> f64 {
        let mut err: f64 = 0.0;
        for i in 0..controlled.min(N) {
            let mut e = 0.0;
            for (j, kj) in k.iter().enumerate().take(pair.stages) {
                e += pair.e[j] * kj[i];
            }
            if e == 0.0 {
                // A state at rest (a held activation) adds nothing; spare its division.
                continue;
            }
            let scale = self.tolerance * (1.0 + y[i].abs().max(y_new[i].abs()));
            err = err.max((step * e / scale).abs());
        }
        err
    }

    /// Like [`Integrator::advance`] with `pair`, but first tries one step of the cheaper
    /// `quick` pair over the whole interval: where it meets the tolerance it is the answer
    /// (BS3's 3 evaluations where DP5 needs 6). A failed trial costs its evaluations, so
    /// after failures the trials back off exponentially (`trials`). Both pairs control
    /// their error, so the choice changes cost, not accuracy.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn advance_quick_first<const N: usize, F: Rhs<N>>(
        &mut self,
        trials: &mut QuickTrials,
        quick: &Pair,
        pair: &Pair,
        f: &mut F,
        t0: f64,
        h: f64,
        y: [f64; N],
        dy: [f64; N],
    ) -> Result<([f64; N], [f64; N]), F::Error> {
        self.missed_tolerance = false;
        if trials.wait > 0 {
            trials.wait -= 1;
        } else if h <= f.max_step() {
            let t_end = t0 + h;
            if let Ok((k, y_new)) = Self::stages(quick, f, t0, h, t_end, &y, &dy) {
                if self.error(quick, h, &k, &y, &y_new, F::CONTROLLED) <= 1.0 {
                    let mut y1 = y_new;
                    f.project(&mut y1);
                    let dy1 = if y1 == y_new {
                        k[quick.stages - 1]
                    } else {
                        f.eval(t_end, &y1)?
                    };
                    trials.failures = 0;
                    return Ok((y1, dy1));
                }
            }
            trials.failures = (trials.failures + 1).min(QuickTrials::MAX_BACKOFF);
            trials.wait = (1 << trials.failures) - 1;
        }
        self.advance(pair, f, t0, h, y, dy)
    }

    /// The stages of one step from `t` to `t_next` = t + `step` (exactly the end of the
    /// interval on the last step) and the solution, at which the last stage is evaluated.
    #[allow(clippy::type_complexity)]
    #[inline(always)]
    fn stages<const N: usize, F: Rhs<N>>(
        pair: &Pair,
        f: &mut F,
        t: f64,
        step: f64,
        t_next: f64,
        y: &[f64; N],
        k1: &[f64; N],
    ) -> Result<([[f64; N]; 7], [f64; N]), F::Error> {
        let mut k = [[0.0; N]; 7];
        k[0] = *k1;
        let last = pair.stages - 1;
        let mut y_new = *y;
        for i in 1..pair.stages {
            let mut yi = *y;
            for (n, yin) in yi.iter_mut().enumerate() {
                let mut sum = 0.0;
                for (j, kj) in k.iter().enumerate().take(i) {
                    sum += pair.a[i][j] * kj[n];
                }
                *yin += step * sum;
            }
            let ti = if i == last {
                y_new = yi;
                t_next
            } else {
                t + pair.c[i] * step
            };
            k[i] = f.eval(ti, &yi)?;
        }
        Ok((k, y_new))
    }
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
        for (pair, name) in [(&BS32, "BS3"), (&DP54, "DP5")] {
            for &(h, tol) in &[(1e-3_f64, 1e-8_f64), (1e-1, 1e-8), (1.0, 1e-10)] {
                let mut integ = Integrator::new(tol);
                let (mut y, mut dy) = ([1.0, 0.0], [0.0, -1.0]);
                let n = (2.0_f64 / h).round() as usize;
                for k in 0..n {
                    (y, dy) = integ
                        .advance(pair, &mut Oscillator, k as f64 * h, h, y, dy)
                        .unwrap();
                }
                let t = n as f64 * h;
                let err = (y[0] - t.cos()).abs().max((y[1] + t.sin()).abs());
                assert!(err < 200.0 * tol, "{name} h={h} tol={tol}: error {err}");
            }
        }
    }

    #[test]
    fn both_pairs_have_their_order_on_a_fixed_step() {
        // One step of size h on y' = y from y = 1: the local error is O(h^(p+1)).
        struct Growth;
        impl Rhs<1> for Growth {
            type Error = ();
            fn eval(&mut self, _t: f64, y: &[f64; 1]) -> Result<[f64; 1], ()> {
                Ok([y[0]])
            }
        }
        for (pair, order) in [(&HE21, 2), (&BS32, 3), (&DP54, 5)] {
            let error = |h: f64| {
                let (k, y) =
                    Integrator::stages(pair, &mut Growth, 0.0, h, h, &[1.0], &[1.0]).unwrap();
                assert_eq!(k[pair.stages - 1], y, "first same as last");
                (y[0] - h.exp()).abs()
            };
            let ratio = error(0.1) / error(0.05);
            let expected = 2f64.powi(order + 1);
            assert!(
                (ratio / expected - 1.0).abs() < 0.2,
                "order {order}: ratio {ratio}"
            );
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
            .advance(&BS32, &mut Approach, 0.0, 1.0, [0.0], [10.0])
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
            integ.advance(&BS32, &mut Failing, 0.0, 1.0, [0.0], [1.0]),
            Err("out of domain")
        );
    }

    /// dy/dt = 1: the state at the end of the interval tells whether it was reached.
    struct Ramp;
    impl Rhs<1> for Ramp {
        type Error = &'static str;
        fn eval(&mut self, _t: f64, _y: &[f64; 1]) -> Result<[f64; 1], &'static str> {
            Ok([1.0])
        }
    }

    /// dy/dt = 1 with internal steps of at most 1e-9: a 1 s interval needs 10⁹ of them.
    struct Capped;
    impl Rhs<1> for Capped {
        type Error = &'static str;
        fn eval(&mut self, _t: f64, _y: &[f64; 1]) -> Result<[f64; 1], &'static str> {
            Ok([1.0])
        }
        fn max_step(&self) -> f64 {
            1e-9
        }
    }

    #[test]
    fn an_interval_longer_than_its_trials_of_the_longest_step_still_ends() {
        let mut integ = Integrator::new(1e-8);
        let (y, _) = integ
            .advance(&BS32, &mut Capped, 0.0, 1.0, [0.0], [1.0])
            .unwrap();
        assert!((y[0] - 1.0).abs() < 1e-12, "y = {}", y[0]);
    }

    #[test]
    fn an_interval_always_ends_even_with_an_impossible_tolerance_or_step_hint() {
        // A restored state may hold any tolerance and hint; neither may stop a step short.
        for (tolerance, hint) in [
            (0.0, f64::INFINITY),
            (1e-8, 0.0),
            (0.0, 0.0),
            (f64::NAN, 1.0),
        ] {
            let mut integ = Integrator {
                tolerance,
                step_hint: hint,
                missed_tolerance: false,
            };
            let (y, _) = integ
                .advance(&BS32, &mut Ramp, 0.0, 1e-3, [0.0], [1.0])
                .unwrap();
            if tolerance == 0.0 {
                assert!(
                    integ.missed_tolerance,
                    "an impossible tolerance is reported"
                );
            }
            assert!(
                (y[0] - 1e-3).abs() < 1e-15,
                "tolerance {tolerance}, hint {hint}: y = {}",
                y[0]
            );
        }
    }
}
