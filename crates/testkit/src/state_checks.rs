//! The FMU-state checks that are the same for both standards: `CoSimFmu` is what they need of
//! a co-simulation instance (implemented by `fmi2::Fmu` for FMI 2.0 and by `fmi3::Fmu3` for
//! FMI 3.0), and each check runs for both models; tests/fmu_state.rs and tests/fmi3_state.rs
//! call them with their type.

use crate::{Entry, Which, BOTH, ERROR, OK};
use std::ffi::c_void;
use std::ptr::null_mut;

/// An FMU state of either standard (fmi2FMUstate, fmi3FMUState).
pub type FmuState = *mut c_void;

/// A co-simulation instance of FMI 2.0 or FMI 3.0, as the shared checks drive it.
pub trait CoSimFmu: Sized {
    /// The C names of the standard's get- and free-state functions, for the messages.
    const GET_FMU_STATE: &'static str;
    const FREE_FMU_STATE: &'static str;

    /// A new co-simulation instance, not initialized.
    fn new_cs(which: Which) -> Self;
    /// Initialization at the default start values, then step mode at t = 0.
    fn init(&mut self);
    /// The sine input of `common` at the instance's time, then one step; every Real after it.
    fn run_sine(&mut self, steps: usize, h: f64) -> Vec<Vec<u64>>;
    /// Every Real variable, as bits (None where the get is refused).
    fn reals_bits(&self) -> Option<Vec<u64>>;
    /// One step of `h` from the instance's time as the test keeps it: the status.
    fn step_status(&mut self, h: f64) -> i32;
    /// The instance's time, as the test keeps it.
    fn time(&self) -> f64;
    fn time_mut(&mut self) -> &mut f64;
    fn log(&self) -> Vec<Entry>;

    fn get_state(&self) -> (i32, FmuState);
    fn set_state(&self, st: FmuState) -> i32;
    fn free_state(&self, st: FmuState) -> i32;
    fn serialize(&self, st: FmuState) -> Result<Vec<u8>, i32>;
    fn deserialize(&self, bytes: &[u8]) -> (i32, FmuState);

    /// The get-state function on `st` as it is (a state already there is overwritten).
    ///
    /// # Safety
    /// `st` points to NULL or to a state of this instance's FMU.
    unsafe fn raw_get_state(&self, st: *mut FmuState) -> i32;
    /// The free-state function on `st` as it is (NULL, or a pointer to NULL, allowed).
    ///
    /// # Safety
    /// `st` is NULL, or points to NULL or to a state of this instance's FMU.
    unsafe fn raw_free_state(&self, st: *mut FmuState) -> i32;

    /// The whole instance as bytes: its serialized FMU state (None where it cannot be taken).
    fn snapshot_bytes(&self) -> Option<Vec<u8>> {
        let (s, st) = self.get_state();
        if s != OK {
            return None;
        }
        let b = self.serialize(st).ok();
        self.free_state(st);
        b
    }

    /// Asserts an Error message containing every word was logged since the last clear.
    fn assert_logged(&self, words: &[&str]) {
        self.assert_logged_with(ERROR, words);
    }

    /// Asserts a message of `status` containing every word was logged since the last clear.
    fn assert_logged_with(&self, status: i32, words: &[&str]) {
        let log = self.log();
        assert!(
            log.iter()
                .any(|(s, _, m)| *s == status && words.iter().all(|w| m.contains(w))),
            "no message of status {status} naming {words:?} in the log {log:?}"
        );
    }
}

const H: f64 = 1e-3;

/// Initialized and 40 steps into the sine run.
pub fn started<F: CoSimFmu>(which: Which) -> F {
    let mut f = F::new_cs(which);
    f.init();
    f.run_sine(40, H);
    f
}

pub fn a_restored_state_replays_the_rest_of_the_run_bit_for_bit<F: CoSimFmu>() {
    for which in BOTH {
        let mut f = started::<F>(which);
        let (s, st) = f.get_state();
        assert_eq!(s, OK);
        let t = f.time();
        let original = f.run_sine(80, H);
        assert_eq!(f.set_state(st), OK);
        *f.time_mut() = t;
        assert!(f.run_sine(80, H) == original, "{which:?}: replay differs");
        // Once more from the same state: restoring does not consume it.
        assert_eq!(f.set_state(st), OK);
        *f.time_mut() = t;
        assert!(
            f.run_sine(80, H) == original,
            "{which:?}: second replay differs"
        );
        assert_eq!(f.free_state(st), OK);
    }
}

pub fn a_deserialized_state_replays_in_the_same_and_in_a_new_instance<F: CoSimFmu>() {
    for which in BOTH {
        let mut f = started::<F>(which);
        let blob = f.snapshot_bytes().unwrap();
        let t = f.time();
        let original = f.run_sine(80, H);
        // The same instance.
        let (s, st) = f.deserialize(&blob);
        assert_eq!(s, OK, "{:?}", f.log());
        assert_eq!(f.set_state(st), OK);
        f.free_state(st);
        *f.time_mut() = t;
        assert!(
            f.run_sine(80, H) == original,
            "{which:?}: replay after deserialize differs"
        );
        // A new instance, never initialized: the state carries the phase and the time.
        let mut g = F::new_cs(which);
        let (s, st) = g.deserialize(&blob);
        assert_eq!(s, OK, "{:?}", g.log());
        assert_eq!(g.set_state(st), OK);
        g.free_state(st);
        *g.time_mut() = t;
        assert!(
            g.run_sine(80, H) == original,
            "{which:?}: replay in a new instance differs"
        );
        // Serializing the restored state gives the same bytes.
        let (_, st) = g.deserialize(&blob);
        assert_eq!(
            g.serialize(st).unwrap(),
            blob,
            "{which:?}: serialization is not stable"
        );
        g.free_state(st);
    }
}

pub fn a_state_taken_from_one_instance_replays_in_another<F: CoSimFmu>() {
    for which in BOTH {
        let mut f = started::<F>(which);
        let (_, st) = f.get_state();
        let t = f.time();
        let original = f.run_sine(80, H);
        let mut g = F::new_cs(which);
        g.init();
        g.run_sine(7, H);
        assert_eq!(g.set_state(st), OK);
        *g.time_mut() = t;
        assert!(
            g.run_sine(80, H) == original,
            "{which:?}: replay in another instance differs"
        );
        assert_eq!(f.free_state(st), OK);
    }
}

/// `clause`: where the standard says that getting a state into one already there overwrites
/// it (FMI 2.0, 2.1.8; FMI 3.0, 2.2.6.4).
pub fn a_state_can_be_updated_in_place_and_freed_once<F: CoSimFmu>(clause: &str) {
    for which in BOTH {
        let mut f = started::<F>(which);
        let (_, mut st) = f.get_state();
        f.run_sine(10, H);
        let now = f.snapshot_bytes().unwrap();
        // The get-state function with a state already there overwrites it (`clause`).
        assert_eq!(
            unsafe { f.raw_get_state(&mut st) },
            OK,
            "{} with a state already there overwrites it ({clause})",
            F::GET_FMU_STATE
        );
        assert_eq!(f.serialize(st).unwrap(), now);
        assert_eq!(unsafe { f.raw_free_state(&mut st) }, OK);
        assert!(
            st.is_null(),
            "{} leaves the pointer NULL",
            F::FREE_FMU_STATE
        );
        // Freeing NULL, or a pointer to NULL, is harmless.
        assert_eq!(unsafe { f.raw_free_state(&mut st) }, OK);
        assert_eq!(unsafe { f.raw_free_state(null_mut()) }, OK);
    }
}
