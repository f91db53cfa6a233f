"""The FMI 3.0 FMUs simulated: alone against their FMI 2.0 twins (co-simulation), alone in
Model Exchange (fmpy's CVODE) against their own co-simulation, and the drop jump through two
fmpy FMU3Slave instances against the thesis' Figure 18 and the FMI 2.0 run.
"""

import numpy as np
import pytest
from fmpy import simulate_fmu

from conftest import FMU3_PATH, FMU_PATH, FOOT_SHANK3_PATH, FOOT_SHANK_PATH
from fmi3_master import Leg3, MTU3, drop_jump as drop_jump3
from leg_master import Leg, drop_jump
from master import MTU
from test_dropjump_fmpy import THESIS_POSES, TOLERANCE_DEG, poses

DURATION = 0.22
STEP = 1e-4
ALONE = 0.05  # each FMU alone: 0.05 s of communication steps of 1e-4 s
# The muscle alone: l_MT lengthening at 0.1 m/s from the drop jump's start, fully activated.
L0, RATE = 0.3028, 0.1
# The leg alone: a constant muscle force.
FORCE = 3000.0


def _outputs(md, real_only=False):
    """The outputs' names; with real_only the Real ones (what our loops read with getReal)."""
    return [v.name for v in md.modelVariables if v.causality == "output"
            and (not real_only or v.type in ("Real", "Float64"))]


def _ramp():
    """fmpy's input signal for the muscle: l_MT a ramp, activation and excitation 1."""
    fields = [("time", float), ("l_MT", float), ("activation", float), ("excitation", float)]
    rows = [(0.0, L0, 1.0, 1.0), (ALONE, L0 + RATE * ALONE, 1.0, 1.0)]
    return np.array(rows, dtype=fields)


def _difference(a, b):
    """max |a - b| relative to the larger magnitude of the signal (0 for two zero signals)."""
    scale = max(np.max(np.abs(a)), np.max(np.abs(b)))
    return 0.0 if scale == 0.0 else float(np.max(np.abs(a - b)) / scale)


def _assert_same(r3, r2, names, rtol, measured, what):
    """Every output in names within rtol (see _difference); the largest difference measured."""
    worst = (names[0], 0.0)
    for name in names:
        d = _difference(r3[name], r2[name])
        worst = max(worst, (name, d), key=lambda x: x[1])
        assert d <= rtol, f"{name}: {what} differ by {d:.3e} (relative), limit {rtol:g}"
    measured(f"{what}: largest relative difference {worst[1]:.3e} ({worst[0]})")


# --- (a) each FMI 3.0 FMU alone, co-simulation, against its FMI 2.0 twin


def test_muscle_alone_in_fmpy_equals_the_fmi2_fmu(fmu, measured):
    # fmpy's co-simulation holds l_MT over each step in both versions (no input derivatives).
    names = _outputs(fmu.model_description)
    r2 = simulate_fmu(str(FMU_PATH), fmi_type="CoSimulation", stop_time=ALONE,
                      output_interval=STEP, input=_ramp(), output=names)
    r3 = simulate_fmu(str(FMU3_PATH), fmi_type="CoSimulation", stop_time=ALONE,
                      output_interval=STEP, input=_ramp(), output=names)
    np.testing.assert_array_equal(r3["time"], r2["time"])
    _assert_same(r3, r2, names, 1e-9, measured, "MusculotendonUnit FMI 3.0 vs 2.0, l_MT held")


def test_muscle_alone_with_the_length_rate_equals_the_fmi2_input_derivative(fmu, fmu3, measured):
    # der(l_MT) (FMI 3.0) against fmi2SetRealInputDerivatives (FMI 2.0): the same extrapolation
    # inside each step. fmpy 0.3.32's simulate_fmu cannot set FMI 2.0 input derivatives of a
    # single input (its derivative buffer has 9 entries), so both run in a loop of our own.
    names = _outputs(fmu.model_description, real_only=True)
    m2, m3 = MTU(fmu), MTU3(fmu3)
    try:
        m2.initialize(L0)
        m3.slave.enterInitializationMode(startTime=0.0)
        m3.set(l_MT=L0)
        m3.slave.exitInitializationMode()
        n = int(round(ALONE / STEP))
        r2 = {name: np.empty(n + 1) for name in names}
        r3 = {name: np.empty(n + 1) for name in names}
        for k in range(n + 1):
            t = k * STEP
            m2.set_length(L0 + RATE * t, RATE)
            m3.set(l_MT=L0 + RATE * t, **{"der(l_MT)": RATE})
            for name, x in m2.get_all(names).items():
                r2[name][k] = x
            for name, x in zip(names, m3.slave.getFloat64([m3.vr[v] for v in names])):
                r3[name][k] = x
            if k < n:
                m2.slave.doStep(t, STEP)
                m3.slave.doStep(t, STEP)
    finally:
        m2.free()
        m3.free()
    _assert_same(r3, r2, names, 1e-9, measured,
                 "MusculotendonUnit der(l_MT) vs fmi2SetRealInputDerivatives")


def test_leg_alone_in_fmpy_equals_the_fmi2_fmu(footshank, measured):
    names = _outputs(footshank.model_description)
    runs = [simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=ALONE,
                         output_interval=STEP, start_values={"F_MT": FORCE}, output=names)
            for path in (FOOT_SHANK_PATH, FOOT_SHANK3_PATH)]
    _assert_same(runs[1], runs[0], names, 1e-9, measured,
                 f"FootShank FMI 3.0 vs 2.0, F_MT = {FORCE:g} N")


def test_leg_alone_with_the_force_rate_equals_the_fmi2_input_derivative(footshank, footshank3,
                                                                       measured):
    names = _outputs(footshank.model_description, real_only=True)
    rate = 2e4  # N/s: F_MT from FORCE to 4000 N over the 0.05 s
    l2, l3 = Leg(footshank), Leg3(footshank3)
    try:
        l2.initialize(F_MT=FORCE, rate=rate)
        l3.slave.enterInitializationMode(startTime=0.0)
        l3.set(F_MT=FORCE, **{"der(F_MT)": rate})
        l3.slave.exitInitializationMode()
        n = int(round(ALONE / STEP))
        r2 = {name: np.empty(n + 1) for name in names}
        r3 = {name: np.empty(n + 1) for name in names}
        for k in range(n + 1):
            t = k * STEP
            l2.set_force(FORCE + rate * t, rate)
            l3.set(F_MT=FORCE + rate * t, **{"der(F_MT)": rate})
            for name, x in l2.get_all(names).items():
                r2[name][k] = x
            for name, x in zip(names, l3.slave.getFloat64([l3.vr[v] for v in names])):
                r3[name][k] = x
            if k < n:
                l2.slave.doStep(t, STEP)
                l3.slave.doStep(t, STEP)
    finally:
        l2.free()
        l3.free()
    _assert_same(r3, r2, names, 1e-9, measured, "FootShank der(F_MT) vs fmi2SetRealInputDerivatives")


# --- (b) the drop jump through two FMU3Slave instances


@pytest.fixture(scope="module")
def jumps(fmu, footshank, fmu3, footshank3):
    """The drop jump at STEP through the FMI 3.0 FMUs and through the FMI 2.0 ones, the same
    loop (coupling.gauss_seidel): {3: (times, samples), 2: (times, samples)}."""
    out = {}
    for version, (leg, muscle, run) in {
            3: (Leg3(footshank3), MTU3(fmu3), drop_jump3),
            2: (Leg(footshank), MTU(fmu), drop_jump)}.items():
        try:
            out[version] = run(leg, muscle, STEP, DURATION)
        finally:
            leg.free()
            muscle.free()
    return out


@pytest.mark.parametrize("pose", THESIS_POSES)
def test_drop_jump_through_fmu3slave_matches_figure_18(jumps, pose, measured):
    times, samples = jumps[3]
    assert times[-1] == pytest.approx(DURATION, abs=1e-12)
    t, foot, ankle = poses(times, samples)[pose]
    thesis_foot, thesis_ankle = THESIS_POSES[pose]
    measured(f"FMI 3.0 {pose} at t = {t:.4f} s: footAngle {foot:.4f}° (thesis {thesis_foot}°), "
             f"ankleAngle {ankle:.4f}° (thesis {thesis_ankle}°), step 1e-4 s")
    assert abs(foot - thesis_foot) <= TOLERANCE_DEG
    assert abs(ankle - thesis_ankle) <= TOLERANCE_DEG
    if pose == "lowest":
        assert t == pytest.approx(0.0852, abs=5e-4)


def test_drop_jump_through_fmu3slave_equals_the_fmi2_run(jumps, measured):
    (t3, s3), (t2, s2) = jumps[3], jumps[2]
    np.testing.assert_array_equal(t3, t2)
    worst = max(float(np.max(np.abs(np.degrees(s3[n]) - np.degrees(s2[n]))))
                for n in ("footAngle", "ankleAngle"))
    measured(f"drop jump FMI 3.0 vs FMI 2.0, same coupling: largest angle difference {worst:.3e}°")
    assert worst <= 1e-9


# --- (c) each FMI 3.0 FMU alone in Model Exchange (CVODE) against its co-simulation

# fmpy 0.3.32's CVODE right-hand side does not apply the inputs (only its root function and the
# loop at each output point do), so a ramp in l_MT reaches its Model Exchange run late, as
# CVODE steps past the output points; a step in l_MT at an output point is an input event both
# runs stop at. So the muscle sees l_MT jump by 1 mm at JUMP_TIME (short of the rupture), the
# leg a constant F_MT. Every output is compared, the works too (Model Exchange integrates W_CE
# as a state and has W_MT from the energy balance), but at JUMP_TIME itself, where the
# co-simulation records the step's end before the jump and Model Exchange after it.
JUMP_TIME, JUMP = 0.01, 1e-3
# Both integrators at 1e-12 (CVODE's relative tolerance, the FMU's `tolerance`): the difference
# is their integration error (the muscle's W_CE 7e-6 at 1e-8, 1e-6 at 1e-10, 9e-8 at 1e-12).
INTEGRATION_TOLERANCE = 1e-12
ME_RTOL = 1e-6


def _step():
    fields = [("time", float), ("l_MT", float), ("activation", float), ("excitation", float)]
    rows = [(0.0, L0, 1.0, 1.0), (JUMP_TIME, L0, 1.0, 1.0), (JUMP_TIME, L0 + JUMP, 1.0, 1.0),
            (ALONE, L0 + JUMP, 1.0, 1.0)]
    return np.array(rows, dtype=fields)


@pytest.mark.parametrize("model", ["MusculotendonUnit", "FootShank"])
def test_model_exchange_with_cvode_matches_co_simulation(model, fmu3, footshank3, measured):
    extracted, path = {"MusculotendonUnit": (fmu3, FMU3_PATH),
                       "FootShank": (footshank3, FOOT_SHANK3_PATH)}[model]
    names = _outputs(extracted.model_description)
    if model == "MusculotendonUnit":
        inputs, starts = {"input": _step()}, {}
    else:
        inputs, starts = {}, {"F_MT": FORCE}
    common = dict(stop_time=ALONE, output_interval=STEP, output=names,
                  start_values={**starts, "tolerance": INTEGRATION_TOLERANCE}, **inputs)
    cs = simulate_fmu(str(path), fmi_type="CoSimulation", **common)
    me = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode",
                      relative_tolerance=INTEGRATION_TOLERANCE, record_events=False, **common)
    np.testing.assert_allclose(me["time"], cs["time"], rtol=0, atol=1e-12)
    compared = ~np.isclose(cs["time"], JUMP_TIME) if model == "MusculotendonUnit" else \
        np.ones(len(cs), dtype=bool)
    _assert_same(me[compared], cs[compared], names, ME_RTOL, measured,
                 f"{model} ME (CVODE) vs CS")
