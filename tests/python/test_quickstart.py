"""The README's quick start, examples/fmpy_dropjump.py, run as a newcomer runs it: its printed
table is Figure 18 of the thesis, and to the printed digit what the Rust master prints for the
same drop jump (`cargo run --release -- dropjump`, cli/src/app/dropjump.rs, a loop of its own on
the `fmi` crate)."""

import re
import subprocess
import sys

import pytest

from conftest import REPO

EXAMPLE = REPO / "examples" / "fmpy_dropjump.py"

# Figure 18: (footAngle, ankleAngle) in degrees, given to 0.1°.
THESIS = {"start": (20.0, 6.3), "lowest": (7.8, -9.7), "final": (19.7, 6.0)}
# The Rust master's table: (t [s], footAngle [°], ankleAngle [°]) as printed, and the peak force.
RUST_MASTER = {"start": ("0.0000", "20.00", "6.32"), "lowest": ("0.0852", "7.76", "-9.70"),
               "final": ("0.2200", "19.71", "5.93")}
RUST_PEAK_F_MT = "9699"

ROW = re.compile(r"^(start|lowest|final)\s+(\S+)\s+(\S+)\s+(\S+)\s*$")


@pytest.fixture(scope="module")
def printed(fmu_path, footshank_path):
    """The example's table as {position: (t, foot, ankle)} strings, and its peak F_MT string."""
    run = subprocess.run([sys.executable, str(EXAMPLE), str(fmu_path.parent)], cwd=REPO,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    rows = {m.group(1): m.groups()[1:] for m in map(ROW.match, run.stdout.splitlines()) if m}
    peak = re.search(r"^peak F_MT = (\d+) N$", run.stdout, re.MULTILINE)
    assert set(rows) == set(THESIS) and peak, run.stdout
    return rows, peak.group(1)


@pytest.mark.parametrize("position", THESIS)
def test_the_quick_start_reproduces_figure_18(printed, position):
    _, foot, ankle = map(float, printed[0][position])
    thesis_foot, thesis_ankle = THESIS[position]
    assert abs(foot - thesis_foot) <= 0.1
    assert abs(ankle - thesis_ankle) <= 0.1


@pytest.mark.parametrize("position", THESIS)
def test_the_quick_start_prints_the_rust_masters_pose(printed, position):
    assert printed[0][position] == RUST_MASTER[position]


def test_the_quick_start_prints_the_rust_masters_peak_force(printed):
    assert printed[1] == RUST_PEAK_F_MT


def test_the_lowest_pose_comes_in_the_first_half_of_the_contact(printed):
    # §5.2.1: the leg goes down faster than it comes up.
    assert 0.0 < float(printed[0]["lowest"][0]) < 0.22 / 2
