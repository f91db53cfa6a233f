"""The thesis' drop jump (§5.2), FootShank.fmu and MusculotendonUnit.fmu coupled through fmpy.

A Gauss–Seidel master of our own (leg_master.drop_jump), with the Rust master's recipe: leg first,
both inputs passed with their first derivatives. The thesis quotes three poses (Figure 18); the
run must reproduce them to the 0.1° they are given to, and not depend on the step to 0.1°.
"""

import time

import numpy as np
import pytest

from leg_master import Leg, drop_jump
from master import MTU

DURATION = 0.22  # the contact time, Appendix 1
STEPS = (1e-3, 1e-4, 1e-5)

# Figure 18: (footAngle, ankleAngle) in degrees.
THESIS_POSES = {"start": (20.0, 6.3), "lowest": (7.8, -9.7), "final": (19.7, 6.0)}
TOLERANCE_DEG = 0.1


def poses(times, samples):
    """(time, footAngle, ankleAngle) in degrees at the start, the lowest foot angle and the end."""
    foot, ankle = np.degrees(samples["footAngle"]), np.degrees(samples["ankleAngle"])
    k = int(np.argmin(foot))
    return {"start": (times[0], foot[0], ankle[0]), "lowest": (times[k], foot[k], ankle[k]),
            "final": (times[-1], foot[-1], ankle[-1])}


@pytest.fixture(scope="module")
def runs(fmu, footshank):
    """One coupled run per step size, with default parameters: {step: (poses, seconds)}."""
    result = {}
    for step in STEPS:
        leg, muscle = Leg(footshank), MTU(fmu)
        try:
            started = time.perf_counter()
            times, samples = drop_jump(leg, muscle, step, DURATION)
            seconds = time.perf_counter() - started
        finally:
            leg.free()
            muscle.free()
        assert times[-1] == pytest.approx(DURATION, abs=1e-12)
        result[step] = poses(times, samples), seconds, samples
    return result


def test_runtime_is_reasonable(runs, measured):
    for step, (_, seconds, _) in runs.items():
        n = int(round(DURATION / step))
        measured(f"step {step:g} s: {n} coupled steps in {seconds:.3f} s "
                 f"({1e6 * seconds / n:.1f} µs per step)")
    assert runs[1e-5][1] < 10.0


@pytest.mark.parametrize("pose", THESIS_POSES)
def test_pose_matches_figure_18(runs, pose, measured):
    t, foot, ankle = runs[1e-4][0][pose]
    thesis_foot, thesis_ankle = THESIS_POSES[pose]
    measured(f"{pose} at t = {t:.4f} s: footAngle {foot:.4f}° (thesis {thesis_foot}°, "
             f"{foot - thesis_foot:+.4f}°), ankleAngle {ankle:.4f}° (thesis {thesis_ankle}°, "
             f"{ankle - thesis_ankle:+.4f}°), step 1e-4 s")
    assert abs(foot - thesis_foot) <= TOLERANCE_DEG
    assert abs(ankle - thesis_ankle) <= TOLERANCE_DEG


def test_lowest_position_is_between_start_and_end(runs):
    # The downward movement is faster than the upward one (§5.2.1): the lowest pose comes before
    # half the contact time.
    t_lowest = runs[1e-4][0]["lowest"][0]
    assert 0.0 < t_lowest < DURATION / 2


@pytest.mark.parametrize("pose", ["lowest", "final"])
def test_pose_does_not_depend_on_the_step(runs, pose, measured):
    _, foot_fine, ankle_fine = runs[1e-5][0][pose]
    for step in (1e-3, 1e-4):
        _, foot, ankle = runs[step][0][pose]
        measured(f"{pose}: step {step:g} s vs 1e-5 s: dfootAngle = {foot - foot_fine:+.3e}°, "
                 f"dankleAngle = {ankle - ankle_fine:+.3e}°")
    _, foot, ankle = runs[1e-3][0][pose]
    assert abs(foot - foot_fine) <= TOLERANCE_DEG
    assert abs(ankle - ankle_fine) <= TOLERANCE_DEG


def test_muscle_force_stays_finite_and_pulling(runs, measured):
    force = runs[1e-4][2]["F_MT"]
    measured(f"F_MT: {force.min():.1f} N to {force.max():.1f} N, step 1e-4 s")
    assert np.all(np.isfinite(force)) and np.all(force > 0.0)
