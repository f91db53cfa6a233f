//! Issue 10's promise: with default parameters every output of the MusculotendonUnit stays
//! bit for bit what it was before excitation and activation dynamics, pennation and work
//! were added. This is the one test that compares against the code's own earlier output
//! (the issue asks for it); every other test of the additions compares against closed forms
//! and physics (tests/muscle_additions.rs).
//!
//! The baseline hashes below were produced by the code at commit 80b2e81 (before issue 10)
//! with this file and tests/common copied into it and `RECORD_BASELINE=1 cargo test
//! --release --test muscle_defaults -- --nocapture`, which prints them: FNV-1a 64 over the
//! little-endian bits of every output that existed then (`ORIGINAL_OUTPUTS`, in that order)
//! at every communication point. The drop jump's hash was recorded again the same way at
//! 80b2e81 when tests/common's drop jump became `dropjump_coupling`'s (the Rust
//! master's Gauss–Seidel recipe; issue 13), with src/coupling.rs copied in too.
//!
//! One deliberate change is left out of the random histories, which jump the length by up to
//! 5 cm between steps and so shorten the SE below its slack length at times: there E_SE is
//! now its floor force's potential (negative) where it was clipped to 0, so that stored energy
//! changes by exactly the work done (docs/thesis-notes.md). Those runs hash every original
//! output but E_SE; E_SE below slack is checked against its closed form in tests/extreme.rs.


use dropjump_testkit::*;

/// The Real outputs and locals of the model description at commit 80b2e81.
const ORIGINAL_OUTPUTS: [&str; 19] = [
    "l_MT",
    "activation",
    "F_MT",
    "lambda_MT",
    "lambda_M",
    "lambda_CE",
    "der(lambda_CE)",
    "lambda_SE",
    "lambda_T",
    "phi_T",
    "phi_SE",
    "phi_PE",
    "phi_CE",
    "v_CE",
    "epsilon_T",
    "l_CE",
    "E_T",
    "E_SE",
    "E_PE",
];

/// FNV-1a 64 of the original outputs at every communication point, and the point count.
struct Record {
    hash: u64,
    rows: usize,
    vrs: Vec<u32>,
}

impl Record {
    fn new(leave_out: &[&str]) -> Record {
        let vrs = ORIGINAL_OUTPUTS
            .iter()
            .filter(|n| !leave_out.contains(n))
            .map(|n| Which::Mtu.vr(n))
            .collect();
        Record {
            hash: 0xcbf2_9ce4_8422_2325,
            rows: 0,
            vrs,
        }
    }
    fn add(&mut self, f: &Fmu) {
        let (s, v) = f.get_real(&self.vrs);
        assert_eq!(s, OK);
        if let Some(path) = std::env::var_os("DUMP_OUTPUTS") {
            use std::io::Write;
            let mut file = std::fs::OpenOptions::new()
                .append(true)
                .create(true)
                .open(path)
                .unwrap();
            let row: Vec<String> = v.iter().map(|x| format!("{x:e}")).collect();
            writeln!(file, "{}", row.join(" ")).unwrap();
        }
        for x in v {
            for b in x.to_bits().to_le_bytes() {
                self.hash = (self.hash ^ b as u64).wrapping_mul(0x0100_0000_01b3);
            }
        }
        self.rows += 1;
    }
}

/// The thesis' drop jump (`dropjump_testkit::drop_jump`), 2200 steps of 1e-4 s.
fn drop_jump_record() -> Record {
    let mut record = Record::new(&[]);
    drop_jump(2200, 1e-4, |_| {}, |_, mus| record.add(mus));
    record
}

/// 2000 steps of random size (1e-5 to 2e-3 s) with random lengths in [0.27, 0.32] m and
/// random derivatives, the activation at 1 and at random values in [0.05, 1].
fn random_length_history(vary_activation: bool) -> Record {
    let mut f = Fmu::new(Which::Mtu);
    f.init();
    let (l, a) = (f.which.vr("l_MT"), f.which.vr("activation"));
    let mut rng = Rng(0x5eed_1e97_0000_0010);
    let mut record = Record::new(&["E_SE"]);
    record.add(&f);
    for k in 0..2000 {
        let length = 0.27 + 0.05 * rng.unit();
        let rate = 0.5 * (rng.unit() - 0.5);
        let h = 1e-5 + 2e-3 * rng.unit();
        assert_eq!(f.set_real(&[l], &[length]), OK, "{:?}", f.log());
        assert_eq!(f.set_derivative(l, rate), OK);
        if vary_activation && k % 10 == 0 {
            assert_eq!(f.set_real(&[a], &[0.05 + 0.95 * rng.unit()]), OK);
        }
        let s = f.do_step(h);
        assert!(s <= WARNING, "step {k}: {s} {:?}", f.log());
        f.clear_log();
        record.add(&f);
    }
    record
}

#[test]
fn default_outputs_are_bit_for_bit_those_before_issue_10() {
    let runs = [
        ("drop jump", drop_jump_record(), 0x65b3c1f491988941u64),
        (
            "random lengths",
            random_length_history(false),
            0x5154daa957af1373,
        ),
        (
            "random lengths and activations",
            random_length_history(true),
            0xef077c7b8a98bdc8,
        ),
    ];
    for (name, record, expected) in &runs {
        if std::env::var_os("RECORD_BASELINE").is_some() {
            println!("{name}: {:#018x} over {} points", record.hash, record.rows);
            continue;
        }
        assert_eq!(
            record.hash, *expected,
            "{name}: the default outputs changed ({} points)",
            record.rows
        );
    }
}
