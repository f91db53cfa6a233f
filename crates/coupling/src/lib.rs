//! The coupled drop jump's master algorithm, once: the Rust master (`cli`), the benchmarks
//! and the tests all run it, each through its own way of calling an FMU (the `fmi` crate's
//! import, or the FMU library's exported C functions in-process) behind [`Port`], and each
//! with its own [`Wiring`] (the value references, read from the model descriptions). It
//! depends on nothing and knows no model: the wiring is the caller's.
//!
//! The recipe (docs/thesis-notes.md, "Coupling"): Gauss–Seidel, leg first. Each step the
//! leg advances under the muscle force and its rate, then the muscle advances with l_MT
//! interpolated linearly to the leg's new length, then both exchange the values at the end
//! of the step with their first derivatives (FMI 2.0's input derivatives).

/// What the loop needs of one FMU instance; the value references are the wiring's.
pub trait Port {
    type Error;
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), Self::Error>;
    fn get_real(&mut self, vr: u32) -> Result<f64, Self::Error>;
    /// Several values in one call where the port can (one pass through the FMI layer).
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Self::Error> {
        for (&vr, x) in vrs.iter().zip(out.iter_mut()) {
            *x = self.get_real(vr)?;
        }
        Ok(())
    }
    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), Self::Error>;
    fn output_derivative(&mut self, vr: u32) -> Result<f64, Self::Error>;
    fn exit_initialization(&mut self) -> Result<(), Self::Error>;
    /// One step from `t` over `h`; `Some(end)` if the instance ended the simulation inside
    /// it at `end` (FMI 2.0: fmi2Discard with fmi2Terminated, at fmi2LastSuccessfulTime).
    fn do_step(&mut self, t: f64, h: f64) -> Result<Option<f64>, Self::Error>;
}

/// The value references that connect the two FMUs.
#[derive(Debug, Clone, Copy)]
pub struct Wiring {
    /// The leg's outputs l_MT and v_MT and its input F_MT.
    pub leg_length: u32,
    pub leg_velocity: u32,
    pub leg_force: u32,
    /// The muscle's input l_MT, its output F_MT and, if the master feeds it, its input
    /// excitation.
    pub muscle_length: u32,
    pub muscle_force: u32,
    pub muscle_excitation: Option<u32>,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// All steps taken; the time reached.
    Completed(f64),
    /// The leg ended the contact phase (lift-off) at this time, inside a step; the muscle
    /// followed it there.
    Ended(f64),
}

/// A failure at time `at` (the communication point the failing step started from, or 0
/// during initialization), with the port's error.
#[derive(Debug, Clone, PartialEq)]
pub struct Failed<E> {
    pub at: f64,
    pub error: E,
}

/// A running coupled drop jump: the master's own state between steps.
#[derive(Debug, Clone, Copy)]
pub struct Coupling {
    wiring: Wiring,
    h: f64,
    /// The leg's length at the last communication point (the muscle's interpolation).
    l_prev: f64,
    /// The number of steps taken.
    taken: usize,
    /// The constant excitation last set, if it was constant: not set again (the muscle holds
    /// an input of rate 0 at its value, the same bits), which saves two calls a step.
    held: Option<f64>,
}

/// u and du/dt of the muscle's excitation at time t, fed with `wiring.muscle_excitation`;
/// `held` is the constant value set last, if any.
fn excite<M: Port + ?Sized>(
    wiring: &Wiring,
    muscle: &mut M,
    excitation: &mut impl FnMut(f64) -> (f64, f64),
    held: &mut Option<f64>,
    t: f64,
) -> Result<(), M::Error> {
    if let Some(vr) = wiring.muscle_excitation {
        let (u, du) = excitation(t);
        if du == 0.0 && *held == Some(u) {
            return Ok(());
        }
        muscle.set_real(vr, u)?;
        muscle.set_input_derivative(vr, du)?;
        *held = (du == 0.0).then_some(u);
    }
    Ok(())
}

fn at<E>(t: f64) -> impl Fn(E) -> Failed<E> {
    move |error| Failed { at: t, error }
}

impl Coupling {
    /// Starts from two instances in initialization mode (with their parameters set): the
    /// muscle at equilibrium with the leg's initial length, the leg under the muscle's
    /// initial force. Steps will be `h` long.
    pub fn start<L, M, E>(
        leg: &mut L,
        muscle: &mut M,
        wiring: &Wiring,
        h: f64,
        mut excitation: impl FnMut(f64) -> (f64, f64),
    ) -> Result<Coupling, Failed<E>>
    where
        L: Port<Error = E> + ?Sized,
        M: Port<Error = E> + ?Sized,
    {
        let w = *wiring;
        let mut held = None;
        (|| {
            let (l0, v0) = (leg.get_real(w.leg_length)?, leg.get_real(w.leg_velocity)?);
            muscle.set_real(w.muscle_length, l0)?;
            muscle.set_input_derivative(w.muscle_length, v0)?;
            excite(&w, muscle, &mut excitation, &mut held, 0.0)?;
            muscle.exit_initialization()?;
            let (f0, df0) = (
                muscle.get_real(w.muscle_force)?,
                muscle.output_derivative(w.muscle_force)?,
            );
            leg.set_real(w.leg_force, f0)?;
            leg.set_input_derivative(w.leg_force, df0)?;
            leg.exit_initialization()?;
            Ok(Coupling {
                wiring: w,
                h,
                l_prev: l0,
                taken: 0,
                held,
            })
        })()
        .map_err(at(0.0))
    }

    /// The time reached.
    pub fn time(&self) -> f64 {
        self.taken as f64 * self.h
    }

    /// `steps` more steps. `excitation(t)` gives u and du/dt at the start of each step;
    /// `record(t, leg, muscle)` sees both at every communication point, the first and the
    /// last included. Ends early where the leg ends the contact phase.
    pub fn run<L, M, E>(
        &mut self,
        leg: &mut L,
        muscle: &mut M,
        steps: usize,
        mut excitation: impl FnMut(f64) -> (f64, f64),
        mut record: impl FnMut(f64, &mut L, &mut M) -> Result<(), E>,
    ) -> Result<End, Failed<E>>
    where
        L: Port<Error = E> + ?Sized,
        M: Port<Error = E> + ?Sized,
    {
        let (w, h) = (self.wiring, self.h);
        for _ in 0..steps {
            let t = self.time();
            record(t, leg, muscle).map_err(at(t))?;
            let l_prev = self.l_prev;
            let held = &mut self.held;
            let mut step = || -> Result<(Option<f64>, f64), E> {
                if let Some(end) = leg.do_step(t, h)? {
                    // The muscle follows the leg to the end, so the last row is one instant.
                    let l1 = leg.get_real(w.leg_length)?;
                    if end > t {
                        muscle.set_input_derivative(w.muscle_length, (l1 - l_prev) / (end - t))?;
                        excite(&w, muscle, &mut excitation, held, t)?;
                        muscle.do_step(t, end - t)?;
                    }
                    return Ok((Some(end), l1));
                }
                // Length and rate in one call.
                let mut lv = [0.0; 2];
                leg.get_reals(&[w.leg_length, w.leg_velocity], &mut lv)?;
                let [l1, v1] = lv;
                // Gauss–Seidel: the muscle sees the leg's new length by linear interpolation.
                muscle.set_input_derivative(w.muscle_length, (l1 - l_prev) / h)?;
                excite(&w, muscle, &mut excitation, held, t)?;
                muscle.do_step(t, h)?;
                muscle.set_real(w.muscle_length, l1)?;
                muscle.set_input_derivative(w.muscle_length, v1)?;
                let (f, df) = (
                    muscle.get_real(w.muscle_force)?,
                    muscle.output_derivative(w.muscle_force)?,
                );
                leg.set_real(w.leg_force, f)?;
                leg.set_input_derivative(w.leg_force, df)?;
                Ok((None, l1))
            };
            let (ended, l1) = step().map_err(at(t))?;
            self.l_prev = l1;
            self.taken += 1;
            if let Some(end) = ended {
                record(end, leg, muscle).map_err(at(end))?;
                return Ok(End::Ended(end));
            }
        }
        let end = self.time();
        record(end, leg, muscle).map_err(at(end))?;
        Ok(End::Completed(end))
    }
}

/// The whole drop jump: [`Coupling::start`], then `steps` steps of `h` ([`Coupling::run`]).
#[allow(clippy::too_many_arguments)]
pub fn drop_jump<L, M, E>(
    leg: &mut L,
    muscle: &mut M,
    wiring: &Wiring,
    steps: usize,
    h: f64,
    mut excitation: impl FnMut(f64) -> (f64, f64),
    record: impl FnMut(f64, &mut L, &mut M) -> Result<(), E>,
) -> Result<End, Failed<E>>
where
    L: Port<Error = E> + ?Sized,
    M: Port<Error = E> + ?Sized,
{
    let mut coupling = Coupling::start(leg, muscle, wiring, h, &mut excitation)?;
    coupling.run(leg, muscle, steps, excitation, record)
}
