r"""The FMU Compliance Checker of modelica-tools on both FMI 2.0 FMUs, in co-simulation and in model
exchange: the checker reports no error and no warning, and neither FMU logs one.

The checker (FMUComplianceChecker, with FMI Library 2.0.3) is not part of this repository and CI
does not build it: docs/masters.md ("FMU Compliance Checker") says how to build it from its
public sources. Point FMUCHK at its executable to run these tests; without it they are skipped:

    FMUCHK=/path/to/fmuCheck.linux64 \
        .venv/bin/python -m pytest tests/python/test_compliance_checker.py -q

Each run is the checker's own loop: its XML checks, then fmi2DoStep at h = 1e-4 s (the
DefaultExperiment's step) to 0.4 s, or forward Euler at the same step in model exchange, with
the inputs of a table set before every step and held over it (the checker gives no input
derivatives). The inputs (tests/data/compliance_checker/):

- the muscle at its start values (l_MT = 0.3028 m held), and fed the drop jump's l_MT every
  10 ms (`muscle_l_MT_dropjump.csv`: out/dropjump.csv of `cargo run --release -- dropjump`,
  to 1 µm), linearly interpolated by the checker;
- the leg under F_MT = 8000 N (`leg_F_MT_8000.csv`). At its start value F_MT = 0 nothing holds
  the leg up: it falls through the reach of the knee constraint at t = 0.117 s, which it answers
  with fmi2Discard, and the checker counts that discard against the FMU
  (test_leg_without_force_falls_through_the_knee_constraint).

Nothing the checker or FMI Library says is tolerated. FMI Library's known complaint "Start
attribute is required for this causality, variability and initial combination", which it logs
for a variable `time` of causality independent, cannot arise: neither FMU declares an
independent variable (the checker counts "0 independent variables").
"""

import csv
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import FMU_PATH, FOOT_SHANK_PATH

DATA = Path(__file__).resolve().parents[1] / "data" / "compliance_checker"
STEP_S = 1e-4
STOP_S = 0.4
TIMEOUT_S = 120

# (FMU, input table or None): every run, each in co-simulation and in model exchange.
RUNS = {
    "muscle-start-values": (FMU_PATH, None),
    "muscle-dropjump-length": (FMU_PATH, DATA / "muscle_l_MT_dropjump.csv"),
    "leg-8000N": (FOOT_SHANK_PATH, DATA / "leg_F_MT_8000.csv"),
}

SUMMARY = re.compile(
    r"FMU check summary:\s*FMU reported:\s*(\d+) warning\(s\) and error\(s\)\s*"
    r"Checker reported:\s*(\d+) Warning\(s\)\s*(\d+) Error\(s\)(.*)", re.S)
# The checker's own complaints, and the FMU's log lines whose status is not OK.
COMPLAINT = re.compile(r"^\[(WARNING|ERROR|FATAL)\]|\[FMU status:(Warning|Discard|Error|Fatal)\]")


def checker():
    """The checker's executable, from FMUCHK, or the test is skipped saying how to get it."""
    path = os.environ.get("FMUCHK")
    if not path:
        pytest.skip("FMUCHK is not set: build the FMU Compliance Checker from its sources "
                    "(docs/masters.md, \"FMU Compliance Checker\") and set "
                    "FMUCHK=/path/to/fmuCheck.linux64")
    if not os.access(path, os.X_OK):
        pytest.fail(f"FMUCHK={path} is not an executable", pytrace=False)
    return path


def run_checker(fmu, interface, table, tmp_path):
    """(summary numbers, complaint lines, log text, result rows) of one checker run at log
    level info, where the checker counts warnings (below level 3 it ignores them)."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    log, result = tmp_path / f"{interface}.log", tmp_path / f"{interface}.csv"
    command = [checker(), "-k", interface, "-h", str(STEP_S), "-s", str(STOP_S), "-l", "4",
               "-t", str(tmp_path), "-e", str(log), "-o", str(result)]
    if table is not None:
        command += ["-i", str(table)]
    run = subprocess.run([*command, str(fmu)], capture_output=True, text=True,
                         timeout=TIMEOUT_S)
    text = log.read_text(encoding="utf-8")
    summary = SUMMARY.search(text)
    assert summary, f"no summary in the checker's log (exit {run.returncode}):\n{text}"
    fmu_reported, warnings, errors, rest = summary.groups()
    complaints = [line.strip() for line in text.splitlines() if COMPLAINT.search(line.strip())]
    with result.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return {"fmu reported": int(fmu_reported), "warnings": int(warnings),
            "errors": int(errors), "fatal": "Fatal" in rest,
            "exit": run.returncode}, complaints, text, rows


@pytest.mark.parametrize("interface", ["cs", "me"])
@pytest.mark.parametrize("run", RUNS)
def test_checker_reports_no_error_and_no_warning(run, interface, tmp_path, measured):
    fmu, table = RUNS[run]
    summary, complaints, text, rows = run_checker(fmu, interface, table, tmp_path)
    measured(f"{fmu.name} -k {interface}"
             + (f" -i {table.name}" if table else "")
             + f": FMU reported {summary['fmu reported']} warning(s) and error(s); checker "
               f"reported {summary['warnings']} Warning(s), {summary['errors']} Error(s)")
    assert complaints == [], "\n".join(complaints)
    assert summary == {"fmu reported": 0, "warnings": 0, "errors": 0, "fatal": False,
                       "exit": 0}, text
    assert f"Simulation finished successfully at time {STOP_S:g}" in text, text
    assert float(rows[-1]["time"]) == pytest.approx(STOP_S)


@pytest.mark.parametrize("run", RUNS)
def test_checker_runs_in_both_interfaces_agree(run, tmp_path, measured):
    """The checker really drives the model, inputs included: its co-simulation (error-controlled
    steps inside fmi2DoStep) and its forward-Euler model exchange give the same force and angles
    to 1 % of their largest value (measured: F_MT 0.35 % with the drop jump's length, 0 at the
    start values; the foot and ankle angles 0.19 % and 0.23 % under 8000 N: forward Euler's
    first-order error at 1e-4 s)."""
    fmu, table = RUNS[run]
    headline = ["footAngle", "ankleAngle"] if fmu == FOOT_SHANK_PATH else ["F_MT"]
    results = {}
    for interface in ("cs", "me"):
        _, _, _, rows = run_checker(fmu, interface, table, tmp_path / interface)
        results[interface] = {name: np.array([float(row[name]) for row in rows])
                              for name in ["time", *headline]}
    np.testing.assert_array_equal(results["cs"]["time"], results["me"]["time"])
    for name in headline:
        cs, me = results["cs"][name], results["me"][name]
        difference = np.abs(cs - me).max() / np.abs(cs).max()
        measured(f"{fmu.name}{' with ' + table.name if table else ''}: {name} in co-simulation "
                 f"and model exchange differs by at most {difference:.1e} of its largest value")
        assert difference < 1e-2, name


@pytest.mark.parametrize("interface", ["cs", "me"])
def test_leg_without_force_falls_through_the_knee_constraint(interface, tmp_path):
    """F_MT = 0 (its start value): the leg's only complaint is the discard at the knee
    constraint, 0.117 s in, and the checker stops there (a fatal error in co-simulation, a
    warning in model exchange, whose loop gives up on a discarded state)."""
    summary, complaints, text, _ = run_checker(FOOT_SHANK_PATH, interface, None, tmp_path)
    fmu_lines = [line for line in complaints if "[FMU status:" in line]
    assert len(fmu_lines) == 1 and "knee constraint" in fmu_lines[0], text
    stopped = re.search(r"Simulation loop terminated at time ([0-9.]+) since FMU returned "
                        r"(status: Discard|fmiDiscard)", text)
    assert stopped and float(stopped.group(1)) == pytest.approx(0.117, abs=1e-3), text
    assert summary["fmu reported"] == 1
