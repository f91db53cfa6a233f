"""FootShank.fmu refuses invalid values with fmi2Error and steps out of reach with fmi2Discard."""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard, fmi2Error, fmi2LastSuccessfulTime
from scipy.integrate import solve_ivp

import leg_reference as R
from leg_master import LEG_OUTPUTS

STEP = 1e-3
NAN, INF = float("nan"), float("inf")


def assert_refused(call, *args, status=fmi2Error):
    """fmpy raises FMICallException for any status above fmi2Warning."""
    with pytest.raises(FMICallException) as refusal:
        call(*args)
    assert refusal.value.status == status, str(refusal.value)


def assert_logged(leg, status, *words):
    log = leg.log()
    assert any(s == status and all(w in message for w in words) for s, _, message in log), \
        f"no {status} naming {words} in the log of {leg.instance_name}: {log}"


def assert_unchanged(leg, before):
    after = leg.get_all(LEG_OUTPUTS + ("time", "F_MT"))
    assert all(math.isfinite(v) for v in after.values()), after
    assert after == before, (after, before)


def assert_still_usable(leg):
    leg.step(STEP)
    after = leg.get_all()
    assert all(math.isfinite(v) for v in after.values()), after


@pytest.fixture
def running(new_leg):
    """An instance one step into a simulation from the contact state, pulled by 3000 N."""
    leg = new_leg()
    leg.initialize(F_MT=3000.0)
    leg.step(STEP)
    return leg


def in_initialization_mode(new_leg):
    leg = new_leg()
    leg.slave.setupExperiment(startTime=0.0)
    leg.slave.enterInitializationMode()
    return leg


# --- the input --------------------------------------------------------------------------------

@pytest.mark.parametrize("F_MT", [NAN, INF, -INF], ids=["nan", "inf", "-inf"])
def test_non_finite_force_is_refused(running, F_MT):
    before = running.get_all(LEG_OUTPUTS + ("time", "F_MT"))
    assert_refused(lambda: running.set(F_MT=F_MT))
    assert_logged(running, "Error", "F_MT")
    assert_unchanged(running, before)
    assert_still_usable(running)


@pytest.mark.parametrize("rate", [NAN, INF], ids=["nan", "inf"])
def test_non_finite_force_derivative_is_refused(running, rate):
    before = running.get_all(LEG_OUTPUTS + ("time", "F_MT"))
    assert_refused(running.slave.setRealInputDerivatives, [running.vr["F_MT"]], [1], [rate])
    assert_unchanged(running, before)
    assert_still_usable(running)


# --- the start angle --------------------------------------------------------------------------

def acos_argument(p):
    """The argument of Eq. 21's acos at theta1_start."""
    return -p.l1 / p.l2 * math.cos(p.theta1_start)


@pytest.mark.parametrize("values", [
    dict(theta1_start=-0.1),       # ankle below the ground
    dict(theta1_start=0.0),        # ankle on the ground
    dict(theta1_start=3.3),        # past the toe: ankle below the ground again
    dict(l_foot=1.0),              # foot longer than shank: |l1/l2 cos 54°| = 1.35 > 1
], ids=["theta1_start_negative", "theta1_start_zero", "theta1_start_past_pi",
        "foot_longer_than_shank"])
def test_start_angle_outside_the_geometry_is_refused_at_exit(new_leg, values):
    leg = in_initialization_mode(new_leg)
    leg.set(**values)
    p = R.Params(theta1_start=values.get("theta1_start", R.P.theta1_start),
                 l1=values.get("l_foot", R.P.l1))
    ankle_height = p.l1 * math.sin(p.theta1_start)
    assert abs(acos_argument(p)) > 1 or ankle_height <= 0  # outside, indeed
    assert_refused(leg.slave.exitInitializationMode)
    assert_logged(leg, "Error", "theta1_start")


def test_start_angle_where_the_knee_cannot_move_down_is_refused(new_leg):
    # θ1 = 90°: foot and shank upright, the knee at its highest (l1 + l2), so dy_knee/dθ1 = 0
    # and no finite θ̇1 moves the knee down at v_knee_start. There is no contact state.
    theta1 = math.pi / 2
    assert abs(R.contact_state(R.Params(theta1_start=theta1))[1]) > 1e30  # the reference's ω1
    leg = in_initialization_mode(new_leg)
    leg.set(theta1_start=theta1)
    try:
        leg.slave.exitInitializationMode()
    except FMICallException as refusal:
        assert refusal.status == fmi2Error, str(refusal)
        return
    out = leg.get_all()
    pytest.fail(f"exitInitializationMode accepted theta1_start = π/2: omega1 = "
                f"{out['omega1']:.3g} rad/s, v_MT = {out['v_MT']:.3g} m/s, GRF = "
                f"{out['GRF']:.3g} N")


# --- parameters -------------------------------------------------------------------------------

POSITIVE = ["m_foot", "m_shank", "l_foot", "l_shank"]
NON_NEGATIVE = ["lc_foot", "J_foot", "lc_shank", "J_shank", "m_thigh", "m_HAT", "g",
                "v_knee_start"]


def check_refused_parameter(new_leg, name, value):
    clean = new_leg()
    clean.initialize()
    leg = in_initialization_mode(new_leg)
    default = leg.get(name)
    assert_refused(lambda: leg.set(**{name: value}))
    assert_logged(leg, "Error", name)
    assert leg.get(name) == default
    leg.set_force(0.0, 0.0)
    leg.slave.exitInitializationMode()
    leg.time = 0.0
    # As if the refused value had never been set.
    assert leg.get_all() == clean.get_all()
    assert_still_usable(leg)


@pytest.mark.parametrize("name", POSITIVE)
@pytest.mark.parametrize("value", [0.0, -1.0, NAN, INF], ids=["zero", "negative", "nan", "inf"])
def test_non_positive_mass_or_length_is_refused_when_set(new_leg, name, value):
    check_refused_parameter(new_leg, name, value)


@pytest.mark.parametrize("name", NON_NEGATIVE)
@pytest.mark.parametrize("value", [-1.0, NAN, INF], ids=["negative", "nan", "inf"])
def test_negative_parameter_is_refused_when_set(new_leg, name, value):
    check_refused_parameter(new_leg, name, value)


@pytest.mark.parametrize("value", [0, 3, -1])
def test_torque_model_outside_the_enumeration_is_refused(new_leg, value):
    leg = in_initialization_mode(new_leg)
    assert_refused(lambda: leg.set_integer(torqueModel=value))
    assert_logged(leg, "Error", "torqueModel")
    assert leg.get_integer("torqueModel") == 1


@pytest.mark.parametrize("value", [0, -2])
def test_fewer_than_one_leg_is_refused(new_leg, value):
    leg = in_initialization_mode(new_leg)
    assert_refused(lambda: leg.set_integer(n_legs=value))
    assert leg.get_integer("n_legs") == 2


def test_fixed_parameter_cannot_change_after_initialization(running):
    before = running.get_all(LEG_OUTPUTS + ("time", "F_MT"))
    assert_refused(lambda: running.set(m_HAT=40.0))
    assert_refused(lambda: running.set_integer(torqueModel=2))
    assert running.get("m_HAT") == 51.22 and running.get_integer("torqueModel") == 1
    assert_unchanged(running, before)
    assert_still_usable(running)


# --- steps that leave the reach of the knee constraint ----------------------------------------

def reference_from(theta1, omega1, F, duration):
    """The reference's θ1 from (θ1, θ̇1) under F, to duration or until the ankle reaches the
    ground (θ1 = 0) or passes the toe (θ1 = π)."""
    def ground(_t, y):
        return y[0]

    def past_toe(_t, y):
        return y[0] - math.pi

    ground.terminal = past_toe.terminal = True
    return solve_ivp(lambda _t, y: [y[1], R.acceleration(y[0], y[1], F)], (0.0, duration),
                     [theta1, omega1], method="DOP853", rtol=1e-11, atol=1e-12,
                     events=[ground, past_toe], dense_output=True)


def test_step_past_the_reach_is_discarded_and_changes_nothing(running, measured):
    # No muscle force for half a second: the leg collapses and the ankle reaches the ground.
    F, h = 0.0, 0.5
    theta1, omega1 = running.get("theta1"), running.get("omega1")
    ref = reference_from(theta1, omega1, F, h)
    assert ref.status == 1 and ref.t_events[0].size == 1  # the ground, within the step
    measured(f"F_MT = {F:g} N, step {h:g} s from t = {running.time:g} s: the reference's "
             f"ankle reaches the ground {ref.t_events[0][0]:.4f} s into the step")

    saved = running.slave.getFMUstate()
    before = running.get_all(LEG_OUTPUTS + ("time", "F_MT"))
    running.set_force(F, 0.0)
    before["F_MT"] = F
    assert_refused(running.slave.doStep, running.time, h, status=fmi2Discard)
    assert_logged(running, "Discard", "reach")
    assert_unchanged(running, before)
    assert running.slave.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(running.time)
    # The master's way on: back to the saved state, smaller steps.
    running.slave.setFMUstate(saved)
    running.slave.freeFMUstate(saved)
    assert_still_usable(running)


@pytest.mark.parametrize("F", [1e5, 1e7], ids=["1e5_N", "1e7_N"])
def test_large_force_that_stays_in_reach_is_not_discarded(new_leg, F, measured):
    # r_MT (Eq. 23) changes sign at an ankle angle of 67.6°, so even a huge force only swings
    # the foot up and back: the reference stays well inside 0 < θ1 < π over the whole step.
    h = 0.05
    theta1, omega1 = R.contact_state()
    ref = reference_from(theta1, omega1, F, h)
    span = ref.sol(np.linspace(0.0, h, 20001))[0]
    assert ref.status == 0 and 0.5 < span.min() and span.max() < 2.5
    # The FMU agrees in 1 ms steps: it can integrate this motion, and finds it in reach.
    fine = new_leg()
    fine.initialize(F_MT=F)
    times, y = fine.run(h, 1e-3, names=("theta1",))
    d_fine = np.max(np.abs(y["theta1"] - ref.sol(times)[0]))
    measured(f"F_MT = {F:g} N, 50 steps of 1 ms: max |dtheta1| = {d_fine:.3g} rad, theta1 in "
             f"[{y['theta1'].min():.3f}, {y['theta1'].max():.3f}] rad")
    assert d_fine <= 1e-4
    leg = new_leg()
    leg.initialize(F_MT=F)
    try:
        leg.slave.doStep(0.0, h)
    except FMICallException as refusal:
        pytest.fail(f"F_MT = {F:g} N, one step of {h} s from the contact state: status "
                    f"{refusal.status}, though the reference's theta1 stays in "
                    f"[{span.min():.3f}, {span.max():.3f}] rad; FMU log: {leg.log()[-1]}")
    d_theta = abs(leg.get("theta1") - ref.y[0, -1])
    measured(f"F_MT = {F:g} N, one step of {h} s: |dtheta1| = {d_theta:.3g} rad")
    assert d_theta <= 1e-4
