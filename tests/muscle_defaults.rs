//! With default parameters every output of the MusculotendonUnit that the thesis' model has
//! stays bit for bit what the thesis' model computed before excitation and activation
//! dynamics, pennation and the work outputs were added. This is the one test that compares
//! against the code's own earlier output; every other test of those additions compares
//! against closed forms and physics (tests/muscle_activation_pennation_energy.rs).
//!
//! The reference files `tests/data/muscle_defaults/*.csv` hold every original output
//! (`ORIGINAL_OUTPUTS`) at every communication point, at 17 significant digits: the thesis'
//! drop jump, and random length histories. They were written by `RECORD_REFERENCE=1 cargo
//! test --release --test muscle_defaults`; the FNV-1a 64 hash of each file's outputs (their
//! little-endian bits, row by row, time left out) is the one recorded from the code before
//! those additions: drop jump 0x65b3c1f491988941, random lengths 0x5154daa957af1373, random
//! lengths and activations 0xef077c7b8a98bdc8.
//!
//! One deliberate change is left out of the random histories, which jump the length by up to
//! 5 cm between steps and so shorten the SE below its slack length at times: there E_SE is
//! its floor force's potential (negative) where it was clipped to 0, so that stored energy
//! changes by exactly the work done (docs/thesis-notes.md). Those runs compare every original
//! output but E_SE; E_SE below slack is checked against its closed form in tests/extreme.rs.

use dropjump_testkit::*;

/// The Real outputs and locals of the thesis' model, before the additions.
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

/// The original outputs at every communication point, with its time.
struct Record {
    vrs: Vec<u32>,
    names: Vec<&'static str>,
    rows: Vec<(f64, Vec<f64>)>,
}

impl Record {
    fn new(leave_out: &[&str]) -> Record {
        let names: Vec<&str> = ORIGINAL_OUTPUTS
            .into_iter()
            .filter(|n| !leave_out.contains(n))
            .collect();
        Record {
            vrs: names.iter().map(|n| Which::Mtu.vr(n)).collect(),
            names,
            rows: Vec::new(),
        }
    }

    fn add(&mut self, t: f64, f: &Fmu) {
        let (s, v) = f.get_real(&self.vrs);
        assert_eq!(s, OK);
        self.rows.push((t, v));
    }

    /// As CSV: `time` and the outputs, each value at 17 significant digits (which round-trip).
    fn to_csv(&self) -> String {
        let mut out = format!("time,{}\n", self.names.join(","));
        for (t, v) in &self.rows {
            let row: Vec<String> = std::iter::once(t)
                .chain(v)
                .map(|x| format!("{x:.16e}"))
                .collect();
            out += &row.join(",");
            out.push('\n');
        }
        out
    }

    /// Every value against the reference file `tests/data/muscle_defaults/NAME.csv`; the
    /// failure names each variable that differs, where first and by how much.
    fn assert_matches_reference(&self, name: &str) {
        let path = format!(
            "{}/tests/data/muscle_defaults/{name}.csv",
            env!("CARGO_MANIFEST_DIR")
        );
        if std::env::var_os("RECORD_REFERENCE").is_some() {
            std::fs::write(&path, self.to_csv()).unwrap();
            return;
        }
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header[1..], self.names[..], "{path}: columns");
        let reference: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(
            reference.len(),
            self.rows.len(),
            "{name}: communication points"
        );
        let mut differences = Vec::new();
        for (j, variable) in header.iter().enumerate() {
            let got = |i: usize| {
                if j == 0 {
                    self.rows[i].0
                } else {
                    self.rows[i].1[j - 1]
                }
            };
            let differs = |i: usize| got(i).to_bits() != reference[i][j].to_bits();
            if let Some(i) = (0..reference.len()).find(|&i| differs(i)) {
                let count = (0..reference.len()).filter(|&i| differs(i)).count();
                differences.push(format!(
                    "{variable}: {count} of {} points differ, first at t = {} s (point {i}): {:e} where the reference has {:e} (difference {:e})",
                    reference.len(),
                    reference[i][0],
                    got(i),
                    reference[i][j],
                    got(i) - reference[i][j]
                ));
            }
        }
        assert!(
            differences.is_empty(),
            "{name}: the default outputs changed:\n{}",
            differences.join("\n")
        );
    }
}

/// The thesis' drop jump (`dropjump_testkit::drop_jump`), 2200 steps of 1e-4 s.
fn drop_jump_record() -> Record {
    let mut record = Record::new(&[]);
    let mut t = 0.0;
    drop_jump(
        2200,
        1e-4,
        |_| {},
        |_, mus| {
            record.add(t, mus);
            t += 1e-4;
        },
    );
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
    let mut t = 0.0;
    record.add(t, &f);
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
        t += h;
        record.add(t, &f);
    }
    record
}

#[test]
fn default_outputs_are_bit_for_bit_the_reference() {
    drop_jump_record().assert_matches_reference("drop_jump");
    random_length_history(false).assert_matches_reference("random_lengths");
    random_length_history(true).assert_matches_reference("random_lengths_and_activations");
}
