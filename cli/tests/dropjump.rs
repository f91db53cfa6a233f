//! The coupled drop jump through the packaged FMUs and the Rust master (the CLI binary),
//! against the thesis' Figure 18.

use std::path::{Path, PathBuf};
use std::process::Command;

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_dropjump-fmu")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dropjump-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A test's own folder with freshly packaged FMUs in its `fmus/`: (folder, FMU folder).
fn packaged(name: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let fmus = dir.join("fmus");
    let ok = Command::new(exe())
        .args(["package", "--out"])
        .arg(&fmus)
        .status()
        .unwrap();
    assert!(ok.success(), "packaging into {} failed", fmus.display());
    (dir, fmus)
}

/// `dropjump-fmu SUBCOMMAND --fmus FMUS --out OUT ARGS...`
fn command(subcommand: &str, fmus: &Path, out: &Path, args: &[&str]) -> std::process::Output {
    Command::new(exe())
        .arg(subcommand)
        .arg("--fmus")
        .arg(fmus)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .unwrap()
}

/// Packages fresh FMUs once per test into its own folder and runs the drop jump: the
/// command's output and the recorded (time, foot°, ankle°) rows.
fn run_raw(name: &str, args: &[&str]) -> (std::process::Output, Vec<(f64, f64, f64)>) {
    let (dir, fmus) = packaged(name);
    let out = command("dropjump", &fmus, &dir, args);
    let csv = std::fs::read_to_string(dir.join("dropjump.csv")).unwrap_or_default();
    let mut lines = csv.lines();
    let Some(header) = lines.next() else {
        return (out, Vec::new());
    };
    let header: Vec<&str> = header.split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, f, a) = (col("time"), col("footAngle"), col("ankleAngle"));
    let rows = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[t], v[f].to_degrees(), v[a].to_degrees())
        })
        .collect();
    (out, rows)
}

fn run(name: &str, args: &[&str]) -> Vec<(f64, f64, f64)> {
    let (out, rows) = run_raw(name, args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    rows
}

/// (start, lowest, final) as (foot°, ankle°).
fn key_positions(rows: &[(f64, f64, f64)]) -> [(f64, f64); 3] {
    let low = rows.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    let (first, last) = (rows[0], rows[rows.len() - 1]);
    [(first.1, first.2), (low.1, low.2), (last.1, last.2)]
}

#[test]
fn coupled_fmus_reproduce_figure_18_within_a_tenth_of_a_degree() {
    let rows = run("thesis", &[]);
    assert!(
        (rows.last().unwrap().0 - 0.22).abs() < 1e-9,
        "runs the 0.22 s contact"
    );
    let thesis = [(20.0, 6.3), (7.8, -9.7), (19.7, 6.0)];
    for ((foot, ankle), (tf, ta)) in key_positions(&rows).into_iter().zip(thesis) {
        assert!((foot - tf).abs() <= 0.1, "foot {foot:.3}° vs thesis {tf}°");
        assert!(
            (ankle - ta).abs() <= 0.1,
            "ankle {ankle:.3}° vs thesis {ta}°"
        );
    }
}

#[test]
fn the_fmi3_fmus_give_the_fmi2_drop_jump_to_a_billionth_of_a_degree() {
    // Both runs through the Rust master and the one coupling loop: the FMI 2.0 FMUs with
    // fmi2SetRealInputDerivatives, the FMI 3.0 ones (fmus/fmi3) with their der(...) inputs.
    let (dir, fmus) = packaged("fmi3");
    let read = |name: &str, args: &[&str]| {
        let out_dir = dir.join(name);
        let out = command("dropjump", &fmus, &out_dir, args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let csv = std::fs::read_to_string(out_dir.join("dropjump.csv")).unwrap();
        let mut lines = csv.lines();
        let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        (header, rows)
    };
    // The thesis' jump, and the physical one (the enumeration torqueModel, contact events:
    // FMI 2.0 ends the contact with fmi2Discard and fmi2Terminated, FMI 3.0 with fmi3OK and
    // terminateSimulation).
    for (name, args) in [
        ("thesis", &[][..]),
        ("physical", &["--scenario", "physical"][..]),
    ] {
        let (h2, two) = read(&format!("{name}2"), args);
        let three_args: Vec<&str> = args.iter().copied().chain(["--fmi", "3"]).collect();
        let (h3, three) = read(&format!("{name}3"), &three_args);
        assert_eq!(h2, h3);
        assert!(two.len() > 2000, "{name}: {} rows", two.len());
        assert_eq!(two.len(), three.len(), "{name}");
        let angles: Vec<usize> = ["theta1", "theta2", "footAngle", "ankleAngle"]
            .iter()
            .map(|n| h2.iter().position(|h| h == n).unwrap())
            .collect();
        let worst = two
            .iter()
            .zip(&three)
            .flat_map(|(a, b)| {
                angles
                    .iter()
                    .map(move |&i| (a[i] - b[i]).abs().to_degrees())
            })
            .fold(0.0, f64::max);
        println!("{name}: FMI 3.0 vs FMI 2.0 drop jump, largest angle difference {worst:e}°");
        assert!(worst <= 1e-9, "{name}: {worst}°");
        let time = h2.iter().position(|h| h == "time").unwrap();
        assert_eq!(
            two.last().unwrap()[time],
            three.last().unwrap()[time],
            "{name}: the end"
        );
    }
}

#[test]
fn ten_times_coarser_communication_step_stays_within_a_tenth_of_a_degree() {
    let fine = key_positions(&run("fine", &["--step", "1e-5"]));
    let coarse = key_positions(&run("coarse", &["--step", "1e-3"]));
    for (i, (a, b)) in fine.iter().zip(coarse.iter()).enumerate().skip(1) {
        assert!(
            (a.0 - b.0).abs() <= 0.1 && (a.1 - b.1).abs() <= 0.1,
            "position {i}: h=1e-5 {a:?} vs h=1e-3 {b:?}"
        );
        println!(
            "position {i}: |Δfoot| = {:.2e}°, |Δankle| = {:.2e}°",
            (a.0 - b.0).abs(),
            (a.1 - b.1).abs()
        );
    }
}

#[test]
fn a_step_an_fmu_refuses_ends_the_run_with_its_reason_and_keeps_the_record() {
    // A muscle of 100 N cannot stop the fall: the foot reaches the ground at 0.1175 s and the
    // leg discards the step past the reach of its knee constraint.
    let (out, rows) = run_raw("weak-muscle", &["--set", "muscle.F_iso=100"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the run must fail: {stderr}");
    assert!(
        stderr.contains("footShank [discard]") && stderr.contains("knee constraint"),
        "the leg's own reason reaches the user: {stderr}"
    );
    assert!(stderr.contains("stopped at t = "), "{stderr}");
    let last = rows
        .last()
        .expect("the record up to the refused step is written")
        .0;
    assert!(last > 0.0 && last < 0.22, "stopped at {last} s");
    let steps = rows
        .windows(2)
        .all(|w| ((w[1].0 - w[0].0) - 1e-4).abs() < 1e-9);
    assert!(
        steps,
        "every communication point before the stop is recorded"
    );
    assert!(rows.iter().all(|r| r.1.is_finite() && r.2.is_finite()));
}

#[test]
fn muscle_list_names_every_set_with_its_source() {
    let out = Command::new(exe())
        .args(["dropjump", "--muscle", "list"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for (name, source) in [
        ("dropjump", "Stålbom (2008)"),
        ("opensim-generic", "Table 2"),
        ("thelen2003", "Thelen (2003)"),
        ("pandy1990", "Pandy, Zajac"),
        ("gait2392", "gait2392"),
        ("rajagopal2016", "Rajagopal et al. (2016)"),
    ] {
        // The set's row, and its source on the line below.
        let lines: Vec<&str> = text.lines().collect();
        let i = lines
            .iter()
            .position(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("{name} missing from {text}"));
        let entry = lines[i..(i + 2).min(lines.len())].join(" ");
        assert!(entry.contains(source), "{entry}");
    }
    assert!(text.contains("25.00"), "gait2392's 25° pennation: {text}");
    // The jumper's nine groups, each with its muscle in gait10dof18musc.osim and the file's
    // max_isometric_force and optimal_fiber_length.
    for (group, muscle, f_iso, l_mopt) in [
        ("hamstrings", "hamstrings_r", "2700.0", "0.1090"),
        ("biceps-femoris-short-head", "bifemsh_r", "804.0", "0.1730"),
        ("gluteus-maximus", "glut_max_r", "1944.0", "0.1470"),
        ("iliopsoas", "iliopsoas_r", "2342.0", "0.1000"),
        ("rectus-femoris", "rect_fem_r", "1169.0", "0.1140"),
        ("vasti", "vasti_r", "5000.0", "0.0870"),
        ("gastrocnemius", "gastroc_r", "2500.0", "0.0600"),
        ("soleus", "soleus_r", "5137.0", "0.0500"),
        ("tibialis-anterior", "tib_ant_r", "3000.0", "0.0980"),
    ] {
        let name = format!("gait10dof18musc-{group}");
        let lines: Vec<&str> = text.lines().collect();
        let i = lines
            .iter()
            .position(|l| l.split_whitespace().next() == Some(name.as_str()))
            .unwrap_or_else(|| panic!("{name} missing from {text}"));
        let row: Vec<&str> = lines[i].split_whitespace().collect();
        assert_eq!(row[1..3], [f_iso, l_mopt], "{}", lines[i]);
        assert!(
            lines[i + 1].contains(&format!("{muscle} in opensim-models")),
            "{}",
            lines[i + 1]
        );
    }
}

#[test]
fn an_unknown_muscle_set_is_refused_before_anything_runs() {
    let dir = scratch("unknown-muscle");
    let out = Command::new(exe())
        .args(["dropjump", "--muscle", "soleus-of-a-giant", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("soleus-of-a-giant") && stderr.contains("gait2392"),
        "{stderr}"
    );
    assert!(!dir.join("dropjump.csv").exists(), "nothing ran");
}

#[test]
fn a_named_muscle_set_reaches_the_muscle_and_a_later_set_overrides_it() {
    // The thesis' own set by name equals the default run; Thelen's weaker soleus sinks lower.
    let default = key_positions(&run("muscle-default", &["--duration", "0.1"]));
    let named = key_positions(&run(
        "muscle-named",
        &["--duration", "0.1", "--muscle", "dropjump"],
    ));
    assert_eq!(default, named);
    let overridden = key_positions(&run(
        "muscle-override",
        &[
            "--duration",
            "0.1",
            "--muscle",
            "opensim-generic",
            "--set",
            "muscle.F_iso=7000",
        ],
    ));
    assert_eq!(
        default, overridden,
        "same values as the thesis' set once F_iso is 7000 N"
    );
    let weaker = key_positions(&run(
        "muscle-weaker",
        &["--duration", "0.1", "--muscle", "opensim-generic"],
    ));
    assert!(
        weaker[1].0 < default[1].0 - 0.5,
        "4000 N instead of 7000 N: the foot sinks lower ({:?} vs {:?})",
        weaker[1],
        default[1]
    );
}

#[test]
fn a_plain_set_of_a_name_both_fmus_have_is_refused_as_ambiguous() {
    let (out, _) = run_raw("ambiguous", &["--set", "tolerance=1e-6"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("tolerance") && stderr.contains("leg.tolerance or muscle.tolerance"),
        "{stderr}"
    );
    let (out, _) = run_raw("unknown-parameter", &["--set", "no_such_thing=1"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("neither FMU has no_such_thing"));
    // Prefixed, the same value is taken.
    run(
        "prefixed",
        &["--duration", "0.01", "--set", "muscle.tolerance=1e-6"],
    );
}

#[test]
fn help_is_help_and_a_bad_flag_or_value_is_refused_naming_it() {
    for args in [
        &["--help"][..],
        &["dropjump", "--help"],
        &["package", "--help"],
    ] {
        let out = Command::new(exe()).args(args).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{args:?}");
        assert!(text.contains("Usage: dropjump-fmu"), "{args:?}: {text}");
    }
    let dir = scratch("bad-flags");
    for (args, named) in [
        (&["dropjump", "--bogus"][..], "--bogus"),
        (&["dropjump", "--step", "abc"], "abc"),
        (&["dropjump", "--step", "-1e-4"], "-1e-4"),
        (&["dropjump", "--duration", "nan"], "nan"),
        (&["dropjump", "--set", "F_iso"], "F_iso"),
        (
            &["dropjump", "--muscle", "soleus-of-a-giant"],
            "soleus-of-a-giant",
        ),
        (&["jump"], "jump"),
        (&["dropjump", "--scenario", "olympic"], "olympic"),
        (&["sensitivity", "--scenario", "olympic"], "olympic"),
        (&["optimize", "--scenario", "olympic"], "olympic"),
    ] {
        let out = Command::new(exe())
            .args(args)
            .arg("--out")
            .arg(&dir)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} must be refused");
        assert!(stderr.contains(named), "{args:?}: {stderr}");
    }
    assert!(!dir.join("dropjump.csv").exists(), "nothing ran");
}

/// `"name": value` of a summary.json, as written (numbers exactly, `null`, strings quoted).
fn summary_fields(dir: &std::path::Path) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    text.lines()
        .filter_map(|l| l.trim().strip_prefix('"'))
        .map(|l| {
            let (k, v) = l.split_once("\": ").unwrap();
            (k.to_string(), v.trim_end_matches(',').to_string())
        })
        .collect()
}

/// A CSV line split into cells (RFC 4180 quoting).
fn csv_cells(line: &str) -> Vec<String> {
    let (mut cells, mut cell, mut quoted, mut chars) =
        (Vec::new(), String::new(), false, line.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(std::mem::take(&mut cell)),
            (c, _) => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

/// `dropjump-fmu sensitivity` on `fmus` into `out` with `args`, which must succeed: the
/// header and the rows of its sensitivity.csv.
fn sensitivity(fmus: &Path, out: &Path, args: &[&str]) -> (Vec<String>, Vec<Vec<String>>) {
    let done = command("sensitivity", fmus, out, args);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let csv = std::fs::read_to_string(out.join("sensitivity.csv")).unwrap();
    let mut lines = csv.lines();
    let header = csv_cells(lines.next().unwrap());
    (header, lines.map(csv_cells).collect())
}

#[test]
fn sensitivity_rows_are_what_dropjump_set_gives_and_the_tornado_is_their_swings() {
    let (dir, fmus) = packaged("sensitivity");
    let args = ["--duration", "0.1", "--metric", "lowest_foot_deg"];
    let (header, rows) = sensitivity(&fmus, &dir, &args);
    assert_eq!(header[..2], ["parameter", "value"]);
    assert_eq!(rows[0][0], "baseline");
    // Two rows per varied parameter, 10 % below and above the start value.
    let l_t0: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == "muscle.l_T0").collect();
    assert_eq!(l_t0.len(), 2);
    assert_eq!(l_t0[0][1].parse::<f64>().unwrap(), 0.22 * 0.9);
    assert_eq!(l_t0[1][1].parse::<f64>().unwrap(), 0.22 * 1.1);
    // With a named set, each parameter is varied around the set's value.
    let thelen = dir.join("thelen");
    let (_, thelen_rows) = sensitivity(
        &fmus,
        &thelen,
        &["--duration", "0.02", "--muscle", "thelen2003"],
    );
    let f_iso: Vec<f64> = thelen_rows
        .iter()
        .filter(|r| r[0] == "muscle.F_iso")
        .map(|r| r[1].parse().unwrap())
        .collect();
    assert_eq!(f_iso, vec![3150.0 * 0.9, 3150.0 * 1.1]);
    // Three rows again through `dropjump --set`: every summary field the same, to the digit.
    for row in [
        &rows[0],
        l_t0[1],
        rows.iter().find(|r| r[0] == "leg.m_HAT").unwrap(),
    ] {
        let one = dir.join(format!("again-{}", row[0]));
        let setting = format!("{}={}", row[0], row[1]);
        let mut args = vec!["--duration", "0.1"];
        if row[0] != "baseline" {
            args.extend(["--set", &setting]);
        }
        let status = command("dropjump", &fmus, &one, &args);
        assert!(status.status.success(), "{args:?}");
        for (k, v) in summary_fields(&one) {
            let col = header.iter().position(|h| *h == k).unwrap();
            let expected = if row[col].is_empty() {
                "null".to_string()
            } else {
                row[col].clone()
            };
            let v = v.trim_matches('"').to_string();
            assert_eq!(v, expected, "{}: {k}", row[0]);
        }
    }
    // The tornado's data: each parameter's change of lowest_foot_deg from the baseline,
    // largest swing first.
    let col = header.iter().position(|h| h == "lowest_foot_deg").unwrap();
    let base: f64 = rows[0][col].parse().unwrap();
    let tornado = std::fs::read_to_string(dir.join("tornado.csv")).unwrap();
    let bars: Vec<Vec<String>> = tornado.lines().skip(1).map(csv_cells).collect();
    assert_eq!(bars.len(), (rows.len() - 1) / 2);
    let mut last_swing = f64::INFINITY;
    for bar in &bars {
        let runs: Vec<f64> = rows
            .iter()
            .filter(|r| r[0] == bar[0])
            .map(|r| r[col].parse::<f64>().unwrap() - base)
            .collect();
        let drawn = [
            bar[1].parse::<f64>().unwrap(),
            bar[2].parse::<f64>().unwrap(),
        ];
        assert_eq!(runs, drawn, "{}", bar[0]);
        let swing = drawn[0].abs().max(drawn[1].abs());
        assert!(swing <= last_swing, "sorted by swing");
        last_swing = swing;
    }
    assert!(dir.join("tornado.png").is_file());
}

#[test]
fn a_physical_study_says_why_a_run_stopped_and_its_tornado_leaves_the_run_out() {
    // With contact events the leg refuses a step in which the heel touches the ground; a
    // tendon 10 % longer lets the foot down that far (docs/study.md).
    let (dir, fmus) = packaged("sensitivity-physical");
    let done = command(
        "sensitivity",
        &fmus,
        &dir,
        &["--scenario", "physical", "--metric", "peak_F_MT_N"],
    );
    let stdout = String::from_utf8_lossy(&done.stdout);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("sensitivity.csv")).unwrap();
    let mut lines = csv.lines();
    let header = csv_cells(lines.next().unwrap());
    let rows: Vec<Vec<String>> = lines.map(csv_cells).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let stopped: Vec<&Vec<String>> = rows
        .iter()
        .filter(|r| !r[col("stopped")].is_empty())
        .collect();
    assert!(!stopped.is_empty(), "some physical runs stop early");
    for row in &stopped {
        let why = &row[col("stopped")];
        // The FMU's own reason, not only a status number.
        assert!(
            why.contains("heel contact at t = ") || why.contains("knee constraint"),
            "{}: {why}",
            row[0]
        );
        assert!(!why.contains("status 2"), "{why}");
    }
    let tendon = rows
        .iter()
        .find(|r| r[0] == "muscle.l_T0" && r[1].parse::<f64>().unwrap() > 0.22)
        .unwrap();
    assert!(
        tendon[col("stopped")].contains("heel contact"),
        "{tendon:?}"
    );
    // The tornado leaves each stopped run out (NaN) and says so.
    let tornado = std::fs::read_to_string(dir.join("tornado.csv")).unwrap();
    for row in &stopped {
        let bar = tornado
            .lines()
            .map(csv_cells)
            .find(|b| b[0] == row[0])
            .unwrap();
        let below = row[1].parse::<f64>().unwrap()
            < rows
                .iter()
                .filter(|r| r[0] == row[0])
                .map(|r| r[1].parse::<f64>().unwrap())
                .fold(f64::NEG_INFINITY, f64::max);
        let drawn = if below { &bar[1] } else { &bar[2] };
        assert_eq!(drawn, "NaN", "{}: {bar:?}", row[0]);
    }
    assert!(stdout.contains("leaves out"), "{stdout}");
    // The elastic share is left empty below 1 J of positive work, and given above it.
    for row in &rows {
        let work: f64 = match row[col("positive_work_J")].parse() {
            Ok(w) => w,
            Err(_) => continue,
        };
        let share = &row[col("elastic_share")];
        assert_eq!(
            share.is_empty(),
            work < 1.0,
            "{}: {work} J, share {share:?}",
            row[0]
        );
    }
}

#[test]
fn a_study_records_a_run_that_stops_in_its_row_and_goes_on() {
    // A muscle of 100 N cannot stop the fall: the leg refuses the step past the reach of its
    // knee at about 0.12 s, in (nearly) every run.
    let (dir, fmus) = packaged("sensitivity-stops");
    let (_, rows) = sensitivity(&fmus, &dir, &["--set", "muscle.F_iso=100", "--jobs", "1"]);
    assert!(rows.len() > 30);
    assert!(
        rows[0].last().unwrap().starts_with("stopped at t = "),
        "{:?}",
        rows[0]
    );
    let stopped = rows
        .iter()
        .filter(|r| r.last().unwrap().starts_with("stopped at t = "))
        .count();
    assert!(
        stopped > rows.len() / 2,
        "{stopped} of {} runs stopped",
        rows.len()
    );
    for row in &rows {
        assert!(
            !row[4].is_empty(),
            "the summary up to the stop is kept: {row:?}"
        );
    }
}

/// Every row of a CSV the run wrote, as numbers, with its header.
fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn the_figures_draw_the_recorded_angles_and_the_leg_the_fmu_computed() {
    run("figures", &[]);
    let dir = scratch("figures");
    let (h, rec) = read_csv(&dir.join("dropjump.csv"));
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-8 * a.abs().max(1.0);
    // Figure 16 is the recorded foot and ankle angles in degrees, point by point.
    let (fh, fig16) = read_csv(&dir.join("fig16_angles.csv"));
    assert_eq!(fh[0], "time");
    assert_eq!(fig16.len(), rec.len());
    for (drawn, r) in fig16.iter().zip(&rec) {
        assert!(close(drawn[0], r[col("time")]));
        assert!(
            close(drawn[1], r[col("footAngle")].to_degrees()),
            "{drawn:?}"
        );
        assert!(
            close(drawn[2], r[col("ankleAngle")].to_degrees()),
            "{drawn:?}"
        );
    }
    // The stick figures: five instants from start to end through the lowest foot angle; the
    // toe at the origin, the ankle l_foot from it along θ1, the knee at the height the leg
    // FMU reports (kneeHeight), l_shank from the ankle.
    let (l_foot, l_shank) = (0.175, 0.435);
    let (_, frames) = read_csv(&dir.join("fig18_stick_figures.csv"));
    assert_eq!(frames.len(), 5);
    let lowest = rec
        .iter()
        .min_by(|a, b| a[col("footAngle")].total_cmp(&b[col("footAngle")]))
        .unwrap()[col("time")];
    assert!(
        frames.iter().any(|f| f[0] == lowest),
        "the lowest instant is drawn"
    );
    assert_eq!(frames[0][0], 0.0);
    assert!(close(frames[4][0], 0.22));
    for f in &frames {
        let r = rec.iter().find(|r| r[col("time")] == f[0]).unwrap();
        let theta1 = r[col("theta1")];
        assert_eq!((f[1], f[2]), (0.0, 0.0));
        assert!(close(f[3], l_foot * theta1.cos()) && close(f[4], l_foot * theta1.sin()));
        assert!(
            close(f[6], r[col("kneeHeight")]),
            "knee {} vs {}",
            f[6],
            r[col("kneeHeight")]
        );
        let shank = ((f[5] - f[3]).powi(2) + (f[6] - f[4]).powi(2)).sqrt();
        assert!(close(shank, l_shank), "{shank}");
    }
}

#[test]
fn lift_off_ends_the_run_there_as_a_normal_end_with_contact_time_and_rebound() {
    // With virtualWork the leg pushes off; with contactEvents it says when the toes leave.
    let (out, rows) = run_raw(
        "lift-off",
        &[
            "--set",
            "torqueModel=virtualWork",
            "--set",
            "contactEvents=1",
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "lift-off is a normal end: {stderr}");
    assert!(stderr.contains("footShank [discard]") && stderr.contains("lift-off"));
    assert!(
        stdout.contains("lift-off at 0.0645") && stdout.contains("contact time 0.0645 s"),
        "{stdout}"
    );
    assert!(stdout.contains("rebound height 4.66 cm"), "{stdout}");
    // The last row is the lift-off, inside the last communication step.
    let (t, before) = (rows[rows.len() - 1].0, rows[rows.len() - 2].0);
    assert!(before < t && t < before + 1e-4, "{before} {t}");
}

#[test]
fn heel_contact_stops_the_run_with_its_time() {
    let (out, rows) = run_raw(
        "heel",
        &["--set", "activation=0.3", "--set", "contactEvents=1"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "heel contact is refused: {stderr}");
    assert!(stderr.contains("heel contact at t = 0.0600"), "{stderr}");
    let last = rows.last().unwrap();
    assert!(
        last.1 > 0.0 && last.1 < 0.1,
        "foot {}° just above the ground",
        last.1
    );
}

#[test]
fn the_optimum_reproduces_through_dropjump_excitation_and_no_random_neighbour_is_better() {
    let (dir, fmus) = packaged("optimize");
    let scenario = [
        "--duration",
        "0.5",
        "--set",
        "torqueModel=virtualWork",
        "--set",
        "contactEvents=1",
        "--set",
        "muscle.activationDynamics=1",
    ];
    let out = command(
        "optimize",
        &fmus,
        &dir,
        &[&scenario[..], &["--evaluations", "600"]].concat(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = std::fs::read_to_string(dir.join("optimum.json")).unwrap();
    let field = |name: &str| {
        let at = json.find(&format!("\"{name}\": ")).unwrap() + name.len() + 4;
        let rest = &json[at..];
        match rest.strip_prefix('"') {
            Some(quoted) => quoted.split('"').next().unwrap().to_string(),
            None => rest.split([',', '\n']).next().unwrap().to_string(),
        }
    };
    let (excitation, rebound) = (field("excitation"), field("rebound_height_m"));
    let height = |dir: &std::path::Path, excitation: &str| -> (f64, f64) {
        let out = command(
            "dropjump",
            &fmus,
            dir,
            &[&scenario[..], &["--excitation", excitation]].concat(),
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s = summary_fields(dir);
        let get = |k: &str| {
            s.iter()
                .find(|(n, _)| n == k)
                .unwrap()
                .1
                .parse::<f64>()
                .unwrap()
        };
        (get("rebound_height_m"), get("lowest_foot_deg"))
    };
    // The optimum again, through dropjump: the same height, to the digit.
    let (again, _) = height(&dir.join("again"), &excitation);
    assert_eq!(format!("{again}"), rebound);
    // Random feasible neighbours within the bounds are not higher beyond 1e-6 m.
    let points: Vec<(f64, f64)> = excitation
        .split(',')
        .map(|p| {
            let (t, u) = p.split_once(':').unwrap();
            (t.parse().unwrap(), u.parse().unwrap())
        })
        .collect();
    let (u_pre, t_on, u_stim) = (points[0].1, points[1].0, points[2].1);
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for k in 0..8 {
        let u0 = (u_pre + 0.1 * next()).clamp(0.01, 1.0);
        let t0 = (t_on + 0.02 * next()).clamp(1e-9, 0.15);
        let u1 = (u_stim + 0.1 * next()).clamp(0.01, 1.0);
        let schedule = format!("0:{u0},{t0}:{u0},{}:{u1}", t0 + 0.005);
        let (h, low) = height(&dir.join(format!("neighbour-{k}")), &schedule);
        if low >= 0.0 {
            assert!(
                h <= rebound.parse::<f64>().unwrap() + 1e-6,
                "{schedule}: {h} m"
            );
        }
    }
    assert!(dir.join("convergence.png").is_file() && dir.join("convergence.csv").is_file());
}

#[test]
fn an_excitation_drives_the_activation_and_optimize_needs_a_lift_off() {
    // --excitation turns the muscle's activation dynamics on: with u = 0 from contact the
    // activation starts at its equilibrium, the floor 0.01, where without the dynamics the
    // muscle would run at its activation input 1.
    let (dir, fmus) = packaged("excitation");
    let out = command(
        "dropjump",
        &fmus,
        &dir,
        &["--duration", "0.05", "--excitation", "0:0"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (h, rows) = read_csv(&dir.join("dropjump.csv"));
    let alpha = h.iter().position(|c| c == "alpha").unwrap();
    let last = rows.last().unwrap()[alpha];
    assert_eq!(last, 0.01, "alpha after 50 ms without excitation");
    // Where no schedule lifts off (too short a run), optimize says so and writes no optimum.
    let none = dir.join("optimize");
    let out = command(
        "optimize",
        &fmus,
        &none,
        &["--duration", "0.02", "--evaluations", "10"],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("none of the"));
    assert!(!none.join("optimum.json").exists() && none.join("convergence.csv").exists());
}

/// A summary.json field as a number (`null` is None).
fn summary_number(fields: &[(String, String)], name: &str) -> Option<f64> {
    let (_, v) = fields.iter().find(|(k, _)| k == name).unwrap();
    (v != "null").then(|| v.parse().unwrap())
}

#[test]
fn the_physical_scenario_lands_inside_every_published_range() {
    let (dir, fmus) = packaged("physical");
    let out = command("dropjump", &fmus, &dir, &["--scenario", "physical"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = summary_fields(&dir);
    let get = |n: &str| summary_number(&s, n);
    // The published ranges (docs/study.md): contact 0.15–0.35 s, 1.5–6 kN per leg, tendon strain ≤ 8 %,
    // the heel never on the ground.
    let contact = get("contact_time_s").expect("the leg lifts off");
    assert!((0.15..=0.35).contains(&contact), "contact time {contact} s");
    let force = get("peak_F_MT_N").unwrap();
    assert!((1500.0..=6000.0).contains(&force), "peak F_MT {force} N");
    let strain = get("peak_tendon_strain").unwrap();
    assert!(strain > 0.0 && strain <= 0.08, "tendon strain {strain}");
    let lowest = get("lowest_foot_deg").unwrap();
    assert!(lowest >= 0.0, "lowest foot angle {lowest}°");
    assert!(get("rebound_height_m").unwrap() > 0.0, "it rebounds");
    assert_eq!(s.iter().find(|(k, _)| k == "stopped").unwrap().1, "null");
    assert!(stdout.contains("inside the published ranges"), "{stdout}");
    // The record: the heel above the ground at every point, the run ending at the lift-off
    // (ground reaction 0), and the landing at the speed of a 5 cm fall, v² = 2 g h.
    let (h, rows) = read_csv(&dir.join("dropjump.csv"));
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    assert!(rows.iter().all(|r| r[col("footAngle")] >= 0.0));
    let (first, last) = (&rows[0], rows.last().unwrap());
    assert_eq!(last[col("liftOff")], 1.0);
    assert!(
        last[col("GRF")].abs() < 1e-6 * force,
        "GRF {}",
        last[col("GRF")]
    );
    // (The record has 11 significant digits.)
    assert!((last[col("time")] - contact).abs() < 1e-9);
    // The first row's knee speed: kneeHeight falls at sqrt(2 g · 0.05) m/s.
    let (t0, t1) = (rows[0][col("time")], rows[1][col("time")]);
    let knee_speed = (rows[1][col("kneeHeight")] - first[col("kneeHeight")]) / (t1 - t0);
    assert!(
        (knee_speed + (2.0f64 * 9.81 * 0.05).sqrt()).abs() < 0.01,
        "knee speed at contact {knee_speed} m/s"
    );
    // Pre-activation: the activation at contact is the schedule's pre-activation level.
    assert!((first[col("alpha")] - 0.3).abs() < 1e-12);
}

#[test]
fn the_thesis_scenario_is_the_default_run_and_prints_the_thesis_table() {
    let (dir, fmus) = packaged("scenario-thesis");
    let named = dir.join("named");
    let out = command("dropjump", &fmus, &named, &["--scenario", "thesis"]);
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    for line in [
        "start     0.0000     20.00 ( 20.0)         6.32 (  6.3)",
        "lowest    0.0852      7.76 (  7.8)        -9.70 ( -9.7)",
        "final     0.2200     19.71 ( 19.7)         5.93 (  6.0)",
        "peak F_MT = 9699 N",
    ] {
        assert!(stdout.contains(line), "{line:?} missing from\n{stdout}");
    }
    assert!(!stdout.contains("published ranges"), "{stdout}");
    let plain = dir.join("plain");
    assert!(command("dropjump", &fmus, &plain, &[]).status.success());
    let read = |d: &Path| std::fs::read(d.join("dropjump.csv")).unwrap();
    assert!(
        read(&named) == read(&plain),
        "--scenario thesis is the default run, every recorded value the same bits"
    );
}

#[test]
fn a_50_cm_drop_needs_more_than_6_kn_per_unit_before_the_heel_touches() {
    // Why the physical scenario drops from 5 cm: the leg comes to rest (θ̇1 = 0) before the
    // heel touches only if the two units absorb its kinetic energy and the fall of its mass
    // over the MT excursion that the foot's 20° leave, W = n ∫ F dl_MT ≤ n F_peak Δl_MT.
    use dropjump_physics::foot_shank::{Leg, TorqueModel, SOLE_OFFSET};
    // Table 3 of the thesis, both legs (the FMU's start values), with the virtual work.
    let leg = Leg::thesis(TorqueModel::VirtualWork);
    let contact = leg.kinematics(54f64.to_radians()).unwrap();
    let heel = leg.kinematics(SOLE_OFFSET + 1e-9).unwrap();
    let excursion = leg.mt_length(&heel).0 - leg.mt_length(&contact).0;
    let fall = leg.energy_at(&contact, 0.0).1 - leg.energy_at(&heel, 0.0).1;
    // θ̇1 of a knee speed v at contact, and the mean force per unit it takes to stop.
    let mean_force = |drop: f64| {
        let omega = -(2.0f64 * 9.81 * drop).sqrt() / leg.knee_rate(&contact);
        let energy = leg.energy_at(&contact, omega).0 + fall;
        energy / (2.0 * excursion)
    };
    println!(
        "MT excursion to heel contact {:.2} mm; mean force per unit to stop before it: \
         50 cm {:.0} N, 10 cm {:.0} N, 5 cm {:.0} N",
        1e3 * excursion,
        mean_force(0.5),
        mean_force(0.1),
        mean_force(0.05)
    );
    assert!(excursion > 0.0 && excursion < 0.011, "{excursion} m");
    assert!(
        mean_force(0.5) > 3.0 * 6000.0,
        "even a constant 6 kN could not stop it"
    );
    assert!(
        mean_force(0.05) < 6000.0,
        "a 5 cm drop can be stopped within 6 kN"
    );

    // And the FMUs agree: the physical scenario from 50 cm does not stay in the ranges.
    let (dir, fmus) = packaged("physical-50cm");
    let v = format!("leg.v_knee_start={}", (2.0f64 * 9.81 * 0.5).sqrt());
    let out = command(
        "dropjump",
        &fmus,
        &dir,
        &["--scenario", "physical", "--set", &v],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("outside the published ranges"), "{stdout}");
}

#[test]
fn the_studies_take_the_scenario_and_draw_no_progress_bar_on_a_redirected_stderr() {
    let (dir, fmus) = packaged("studies-physical");
    // The physical scenario's baseline in a sensitivity study is the physical drop jump.
    let jump = dir.join("jump");
    assert!(
        command("dropjump", &fmus, &jump, &["--scenario", "physical"])
            .status
            .success()
    );
    let contact = summary_number(&summary_fields(&jump), "contact_time_s").unwrap();
    let study = dir.join("sensitivity");
    let out = command("sensitivity", &fmus, &study, &["--scenario", "physical"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(study.join("sensitivity.csv")).unwrap();
    let mut lines = csv.lines();
    let header = csv_cells(lines.next().unwrap());
    let rows: Vec<Vec<String>> = lines.map(csv_cells).collect();
    let k = header.iter().position(|h| h == "contact_time_s").unwrap();
    assert_eq!(rows[0][0], "baseline");
    assert_eq!(rows[0][k].parse::<f64>().unwrap(), contact);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(&format!("({} runs on", rows.len())),
        "{stdout}"
    );
    // The optimizer under the physical scenario: a short search.
    let opt = dir.join("optimize");
    let optimized = command(
        "optimize",
        &fmus,
        &opt,
        &["--scenario", "physical", "--evaluations", "14"],
    );
    // stderr is a pipe here, not a terminal: no bar, no cursor movement, no carriage return.
    for (name, o) in [("sensitivity", &out), ("optimize", &optimized)] {
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            !stderr.contains('\u{1b}') && !stderr.contains('\r'),
            "{name} wrote terminal control to a redirected stderr: {stderr:?}"
        );
    }
}

#[test]
fn the_sets_marked_physical_are_those_the_physical_scenario_runs_inside_its_ranges() {
    use dropjump_physics::muscle_sets::SETS;
    let (dir, fmus) = packaged("physical-sets");
    let list = command("dropjump", &fmus, &dir, &["--muscle", "list"]);
    let list = String::from_utf8_lossy(&list.stdout).to_string();
    for set in &SETS {
        let out = dir.join(set.name);
        let run = command(
            "dropjump",
            &fmus,
            &out,
            &["--scenario", "physical", "--muscle", set.name],
        );
        let stdout = String::from_utf8_lossy(&run.stdout);
        let inside = run.status.success() && stdout.contains("inside the published ranges");
        assert_eq!(inside, set.physical, "{}: {stdout}", set.name);
        // `--muscle list` says so, with the set's speed.
        let row = list
            .lines()
            .find(|l| l.split_whitespace().next() == Some(set.name))
            .unwrap_or_else(|| panic!("{} not listed: {list}", set.name));
        assert!(
            row.trim_end()
                .ends_with(if set.physical { "yes" } else { "no" }),
            "{row}"
        );
        let speed = format!("{} ({:>4})", set.v_max(), set.max_contraction_velocity);
        assert!(row.contains(&speed), "{row} lacks {speed}");
    }
}
