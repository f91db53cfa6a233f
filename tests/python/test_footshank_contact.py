"""FootShank.fmu's energies, lift-off and heel contact against the independent numpy
Lagrangian of leg_reference.py (scipy DOP853 at rtol 1e-12, its own event location)."""

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard, fmi2LastSuccessfulTime, fmi2Terminated
from scipy.integrate import solve_ivp

import leg_reference as R

TORQUE_MODELS = {"thesis": 1, "virtualWork": 2}


def reference_energy(theta1, omega1):
    """T = ½ M θ̇1² and V of gravity, feet, shanks and the knee mass of Table 3."""
    return 0.5 * R.mass(theta1)[0] * omega1**2, R.potential(theta1)[0]


def reference_contact_end(F, torque_model):
    """First time GRF reaches 0 and first time footAngle reaches 0 under a constant force,
    each from the contact state (None if not within 0.5 s), and the state at the first."""
    def rhs(_t, y):
        return [y[1], R.acceleration(y[0], y[1], F, torque_model=torque_model)]

    def grf(_t, y):
        return R.ground_reaction(y[0], y[1], R.acceleration(y[0], y[1], F, torque_model=torque_model))

    def heel(_t, y):
        return R.joint_angles_deg(y[0])[0]

    for event in (grf, heel):
        event.terminal, event.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 0.5), list(R.contact_state()), method="DOP853", rtol=1e-12,
                    atol=1e-13, events=[grf, heel])
    lift, heel_on = (e[0] if len(e) else None for e in sol.t_events)
    return lift, heel_on, sol.y[:, -1]


def started(new_leg, F, torque_model, contact_events=True):
    leg = new_leg()
    leg.slave.setupExperiment(startTime=0.0)
    leg.slave.enterInitializationMode()
    leg.set_integer(torqueModel=TORQUE_MODELS[torque_model])
    leg.slave.setBoolean([leg.vr["contactEvents"]], [contact_events])
    leg.set_force(F, 0.0)
    leg.slave.exitInitializationMode()
    leg.time = 0.0
    return leg


def run_to_refusal(leg, h, stop=0.5):
    """Steps until one is refused: the time before it and the fmi2Discard."""
    while leg.time < stop:
        try:
            leg.step(h)
        except FMICallException as refusal:
            assert refusal.status == fmi2Discard, str(refusal)
            return leg.time
    pytest.fail(f"no step refused by t = {leg.time}")


@pytest.mark.parametrize("torque_model", ["thesis", "virtualWork"])
def test_energies_match_the_reference_lagrangian(new_leg, torque_model, measured):
    leg = started(new_leg, 3000.0, torque_model, contact_events=False)
    worst = 0.0
    for _ in range(60):
        out = leg.get_all(("theta1", "omega1", "E_kin", "E_pot"))
        kinetic, potential = reference_energy(out["theta1"], out["omega1"])
        worst = max(worst, abs(out["E_kin"] / kinetic - 1), abs(out["E_pot"] / potential - 1))
        leg.step(1e-3)
    measured(f"{torque_model}: E_kin, E_pot against leg_reference.py at the FMU's states: "
             f"largest relative difference {worst:.1e}")
    assert worst < 1e-9


def test_energy_at_contact_is_the_drop(new_leg):
    # At contact the knee falls at v_knee_start and the rest turns with it: E_kin is the
    # Lagrangian's ½ M θ̇1², and E_pot the masses' heights of Table 3 times g.
    leg = started(new_leg, 0.0, "thesis", contact_events=False)
    theta1, omega1 = R.contact_state()
    kinetic, potential = reference_energy(theta1, omega1)
    assert leg.get("E_kin") == pytest.approx(kinetic, rel=1e-12)
    assert leg.get("E_pot") == pytest.approx(potential, rel=1e-12)
    p = R.P
    heights = (p.m1 * p.lc1 * np.sin(theta1)
               + p.m2 * (p.l1 * np.sin(theta1) + p.lc2 * np.sin(R.kinematics(theta1)[0]))
               + (p.m3 + p.m4) * R.knee_height(theta1))
    assert leg.get("E_pot") == pytest.approx(p.g * heights, rel=1e-12)


@pytest.mark.parametrize("h", [1e-4, 1e-3, 1e-2])
def test_lift_off_time_and_take_off_match_the_reference(new_leg, h, measured):
    lift, heel_on, (theta1, omega1) = reference_contact_end(6000.0, "virtualWork")
    assert lift is not None and heel_on is None
    leg = started(new_leg, 6000.0, "virtualWork")
    before = run_to_refusal(leg, h)
    assert leg.slave.getBooleanStatus(fmi2Terminated)
    at = leg.slave.getRealStatus(fmi2LastSuccessfulTime)
    assert before < at <= before + h
    assert leg.slave.getBoolean([leg.vr["liftOff"]]) == [1]
    out = leg.get_all(("theta1", "omega1", "GRF", "v_takeoff", "v_takeoff_com", "rebound_height"))
    (_, _), (ys1, _), (yk1, _), _ = R._points(theta1)
    p = R.P
    v_knee = yk1 * omega1
    v_com = (p.m1 * p.lc1 * np.cos(theta1) + p.m2 * ys1 + (p.m3 + p.m4) * yk1) * omega1 / (
        p.m1 + p.m2 + p.m3 + p.m4)
    measured(f"lift-off at F = 6000 N, virtualWork, h = {h:g} s: t = {at:.10f} s (reference "
             f"{lift:.10f} s), v_takeoff {out['v_takeoff']:.6f} m/s (reference {v_knee:.6f}), "
             f"rebound {100 * out['rebound_height']:.4f} cm")
    assert at == pytest.approx(lift, abs=1e-7)
    assert abs(out["GRF"]) < 1e-3
    assert out["theta1"] == pytest.approx(theta1, abs=1e-7)
    assert out["v_takeoff"] == pytest.approx(v_knee, rel=1e-6)
    assert out["v_takeoff_com"] == pytest.approx(v_com, rel=1e-6)
    assert out["rebound_height"] == pytest.approx(v_com**2 / (2 * p.g), rel=2e-6)


def test_heel_contact_is_discarded_at_the_reference_time(new_leg, measured):
    lift, heel_on, _ = reference_contact_end(2000.0, "thesis")
    assert heel_on is not None and lift is None
    leg = started(new_leg, 2000.0, "thesis")
    saved = leg.get_state()
    while True:
        try:
            leg.step(1e-3)
        except FMICallException as refusal:
            assert refusal.status == fmi2Discard, str(refusal)
            break
        saved = leg.get_state()
    before = leg.time
    assert not leg.slave.getBooleanStatus(fmi2Terminated)
    assert leg.slave.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(before, abs=0)
    assert any(s == "Discard" and "heel contact" in m for s, _, m in leg.log())
    # The time of heel contact from the FMU's answers alone: a step from the last good state
    # that ends before it is taken, one that ends after it is discarded.
    taken, discarded = 0.0, 1e-3
    while discarded - taken > 1e-11:
        h = 0.5 * (taken + discarded)
        leg.set_state(saved)
        try:
            leg.step(h)
            taken = h
        except FMICallException as refusal:
            assert refusal.status == fmi2Discard, str(refusal)
            discarded = h
    leg.set_state(saved)
    at = before + taken
    measured(f"heel contact at F = 2000 N, thesis torque: t = {at:.10f} s (reference "
             f"{heel_on:.10f} s)")
    assert before < at < before + 1e-3
    assert at == pytest.approx(heel_on, abs=1e-7)
    # The state is the last communication point's.
    assert leg.get("time") == pytest.approx(before, abs=0)
    assert leg.get("footAngle") > 0


def test_default_lets_grf_go_negative_as_the_thesis_model_does(new_leg):
    leg = started(new_leg, 6000.0, "virtualWork", contact_events=False)
    lift, _, _ = reference_contact_end(6000.0, "virtualWork")
    while leg.time < lift + 0.01:
        leg.step(1e-3)
    assert leg.get("GRF") < 0
    assert leg.slave.getBoolean([leg.vr["liftOff"]]) == [0]
    assert leg.get("v_takeoff") == 0.0


def test_fmpy_simulate_fmu_ends_at_lift_off(footshank_path, measured):
    # A third-party master: fmpy's own loop asks fmi2Terminated after fmi2Discard and stops
    # at fmi2LastSuccessfulTime (FMI 2.0 section 4.2.3).
    from fmpy import simulate_fmu
    lift, _, _ = reference_contact_end(6000.0, "virtualWork")
    r = simulate_fmu(str(footshank_path), stop_time=0.5, output_interval=1e-3,
                     start_values={"torqueModel": 2, "contactEvents": True, "F_MT": 6000.0},
                     output=["GRF", "liftOff", "v_takeoff", "rebound_height"])
    measured(f"fmpy.simulate_fmu: ends at t = {r['time'][-1]:.10f} s (reference lift-off "
             f"{lift:.10f} s), GRF {r['GRF'][-1]:.2e} N, rebound {100 * r['rebound_height'][-1]:.3f} cm")
    assert r["time"][-1] == pytest.approx(lift, abs=1e-7)
    assert r["liftOff"][-1] and not r["liftOff"][0]
    assert np.all(r["GRF"] >= 0)
