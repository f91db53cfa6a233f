"""How masters initialize, and what the FMUs promise whichever way they do it.

Masters differ: ours and libcosim set the muscle's l_MT from the leg's output in initialization
mode; others set inputs only after fmi2ExitInitializationMode, or never propagate outputs during
initialization. The muscle must start at the isometric equilibrium of the first real length it
is given (the rule, marked `initialization_rule`):

- l_MT set during initialization: the equilibrium is solved at fmi2ExitInitializationMode from it;
- l_MT never set before exit: the first l_MT set after exit and before the first fmi2DoStep
  re-solves the equilibrium from that length (later sets before the step do not).

The expected λ_CE is the equilibrium of tests/python/mtu_reference.py, computed independently.
The leg's outputs must be valid as soon as a master may read them (initialization mode), equal to
the geometry at theta1_start. fmpy's own SSP simulator (fmpy.ssp.simulation.simulate_ssp) feeds
0.0 to every input at its first step; the muscle refuses l_MT = 0 with a message saying so.
"""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

import leg_reference as leg_ref
import mtu_reference as ref
from master import LOG

P = ref.Parameters()
FIRST, SECOND = 0.3050, 0.3070  # m: two lengths the muscle may be handed, both near the drop jump's
LAMBDA_TOLERANCE = 1e-8  # the FMU's own equilibrium solver and integration tolerance

def equilibrium(l_MT):
    (root,) = ref.isometric_equilibria(l_MT / P.l_Mopt, P)
    return root


def initialized_without_length(new_mtu):
    """An MTU through initialization with l_MT never set: a master that sets inputs only in
    step mode."""
    mtu = new_mtu()
    mtu.slave.setupExperiment(startTime=0.0)
    mtu.slave.enterInitializationMode()
    mtu.slave.exitInitializationMode()
    return mtu


def test_the_two_lengths_have_distinct_equilibria():
    # Otherwise the tests below could not tell which length the muscle started from.
    assert abs(equilibrium(FIRST) - equilibrium(SECOND)) > 1e3 * LAMBDA_TOLERANCE
    assert abs(equilibrium(FIRST) - equilibrium(ref.L_MT_START)) > 1e3 * LAMBDA_TOLERANCE


@pytest.mark.initialization_rule
def test_length_set_in_initialization_mode_is_solved_at_exit(new_mtu, measured):
    mtu = new_mtu()
    mtu.slave.setupExperiment(startTime=0.0)
    mtu.slave.enterInitializationMode()
    mtu.set(l_MT=FIRST)
    mtu.slave.exitInitializationMode()
    lam = mtu.get("lambda_CE")
    measured(f"l_MT = {FIRST} m set in initialization mode: λ_CE = {lam:.10f}, reference "
             f"{equilibrium(FIRST):.10f}")
    assert lam == pytest.approx(equilibrium(FIRST), abs=LAMBDA_TOLERANCE)
    assert abs(mtu.get("v_CE")) < 1e-6
    # A length set after exit does not undo an equilibrium solved from a real one.
    mtu.set(l_MT=SECOND)
    assert mtu.get("lambda_CE") == pytest.approx(equilibrium(FIRST), abs=LAMBDA_TOLERANCE)


@pytest.mark.initialization_rule
def test_no_length_at_all_starts_from_the_start_value(new_mtu):
    mtu = initialized_without_length(new_mtu)
    assert mtu.get("l_MT") == ref.L_MT_START
    assert mtu.get("lambda_CE") == pytest.approx(equilibrium(ref.L_MT_START), abs=LAMBDA_TOLERANCE)


@pytest.mark.initialization_rule
def test_first_length_after_exit_resolves_the_equilibrium(new_mtu, measured):
    mtu = initialized_without_length(new_mtu)
    mtu.set(l_MT=FIRST)
    lam = mtu.get("lambda_CE")
    measured(f"l_MT = {FIRST} m first set after exit: λ_CE = {lam:.10f}, reference "
             f"{equilibrium(FIRST):.10f} (start-value equilibrium "
             f"{equilibrium(ref.L_MT_START):.10f})")
    assert lam == pytest.approx(equilibrium(FIRST), abs=LAMBDA_TOLERANCE)
    # Only the first set re-solves; a second one before the step is an ordinary input change.
    mtu.set(l_MT=SECOND)
    assert mtu.get("lambda_CE") == pytest.approx(equilibrium(FIRST), abs=LAMBDA_TOLERANCE)
    # At the first length the CE is at rest: a step holding it changes λ_CE by ~nothing.
    mtu.set(l_MT=FIRST)
    mtu.slave.setRealInputDerivatives([mtu.vr["l_MT"]], [1], [0.0])
    mtu.slave.doStep(0.0, 1e-3)
    assert mtu.get("lambda_CE") == pytest.approx(equilibrium(FIRST), abs=1e-6)


@pytest.mark.initialization_rule
def test_first_length_after_exit_is_not_resolved_once_stepped(new_mtu):
    """After the first fmi2DoStep a new length is an input change, never a new start."""
    mtu = initialized_without_length(new_mtu)
    mtu.set(l_MT=FIRST)
    mtu.slave.doStep(0.0, 1e-4)
    before = mtu.get("lambda_CE")
    mtu.set(l_MT=SECOND)
    assert mtu.get("lambda_CE") == before
    assert before == pytest.approx(equilibrium(FIRST), abs=1e-6)


# --- The leg: outputs valid as soon as they may be read


def geometry(theta1, omega1, F_MT=0.0):
    alpha = leg_ref.acceleration(theta1, omega1, F_MT)
    foot, ankle = leg_ref.joint_angles_deg(theta1)
    return {
        "theta1": theta1,
        "omega1": omega1,
        "theta2": leg_ref.kinematics(theta1)[0],
        "footAngle": math.radians(foot),
        "ankleAngle": math.radians(ankle),
        "l_MT": leg_ref.mt_length(theta1),
        "v_MT": leg_ref.mt_length_rate(theta1) * omega1,
        "r_MT": leg_ref.moment_arm(theta1),
        "kneeHeight": leg_ref.knee_height(theta1),
        "GRF": leg_ref.ground_reaction(theta1, omega1, alpha),
    }


def test_leg_outputs_are_the_start_geometry_in_initialization_mode(new_leg, measured):
    leg = new_leg()  # instantiated
    leg.slave.setupExperiment(startTime=0.0)
    leg.slave.enterInitializationMode()
    got = leg.get_all(tuple(geometry(0.0, 0.0)))
    expected = geometry(*leg_ref.contact_state())
    measured(f"FootShank in initialization mode: l_MT = {got['l_MT']:.9f} m (reference "
             f"{expected['l_MT']:.9f}), footAngle = {math.degrees(got['footAngle']):.4f}°, "
             f"ankleAngle = {math.degrees(got['ankleAngle']):.4f}°")
    for name, value in got.items():
        assert np.isfinite(value), name
        assert value == pytest.approx(expected[name], rel=1e-9, abs=1e-12), name
    # The thesis' start pose (Figure 18: foot 20.0°, ankle 6.3°).
    assert math.degrees(got["footAngle"]) == pytest.approx(20.0, abs=0.05)
    assert math.degrees(got["ankleAngle"]) == pytest.approx(6.3, abs=0.05)


def test_leg_outputs_follow_a_start_angle_set_in_initialization_mode(new_leg):
    leg = new_leg()
    leg.slave.setupExperiment(startTime=0.0)
    leg.slave.enterInitializationMode()
    theta1 = math.radians(50.0)
    leg.set(theta1_start=theta1)
    p = leg_ref.Params(theta1_start=theta1)
    got = leg.get_all(("theta1", "l_MT", "footAngle"))
    assert got["theta1"] == theta1
    assert got["l_MT"] == pytest.approx(leg_ref.mt_length(theta1, p), rel=1e-12)
    assert got["footAngle"] == pytest.approx(math.radians(50.0 - 34.0), rel=1e-12)


# --- fmpy's basic SSP simulator


def test_fmpy_simulate_ssp_is_refused_with_a_clear_message(ssp_path, capfd, measured,
                                                          monkeypatch, tmp_path):
    """simulate_ssp starts every connector at 0.0 and sets inputs before each step, so the
    muscle's first length is 0 m. Not supported: the muscle refuses it and says why."""
    import tempfile

    import fmpy
    from fmpy.ssp import simulation
    from fmpy.ssp.simulation import simulate_ssp

    # simulate_ssp leaves its unzipped copies behind when a call fails: unzip into tmp_path.
    monkeypatch.setattr(simulation, "extract",
                        lambda filename: fmpy.extract(filename, tempfile.mkdtemp(dir=tmp_path)))
    logged = len(LOG)
    with pytest.raises(FMICallException, match="fmi2SetReal"):
        simulate_ssp(str(ssp_path), stop_time=0.22, step_size=1e-4)
    said = capfd.readouterr().out + "\n".join(m[3] for m in LOG[logged:])
    measured(f"fmpy.ssp.simulation.simulate_ssp: {said.strip().splitlines()[-1]}")
    assert "l_MT = 0 m must be finite and positive" in said
