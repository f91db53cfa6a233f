"""FootShank.fmu against the thesis' equations, re-derived in numpy (leg_reference.py)."""

import dataclasses
import math

import numpy as np
import pytest

import leg_reference as R
from leg_master import LEG_OUTPUTS

DEG = R.DEG
TORQUE_MODELS = {"thesis": 1, "virtualWork": 2}


# --- the reference itself ---------------------------------------------------------------------

@pytest.mark.parametrize("theta1", np.radians([10.0, 40.0, 54.0, 75.0, 120.0]))
def test_reference_derivatives_match_finite_differences(theta1):
    e = 1e-5

    def d(f):
        return (f(theta1 + e) - f(theta1 - e)) / (2 * e)

    theta2, d2, dd2 = R.kinematics(theta1)
    assert d2 == pytest.approx(d(lambda x: R.kinematics(x)[0]), rel=1e-8)
    assert dd2 == pytest.approx(d(lambda x: R.kinematics(x)[1]), rel=1e-7)
    assert R.mass(theta1)[1] == pytest.approx(d(lambda x: R.mass(x)[0]), rel=1e-7)
    assert R.potential(theta1)[1] == pytest.approx(d(lambda x: R.potential(x)[0]), rel=1e-8)
    assert R.mt_length_rate(theta1) == pytest.approx(d(R.mt_length), rel=1e-8)
    # The knee stays above the toe (Eq. 21 is that constraint).
    assert R.P.l1 * math.cos(theta1) + R.P.l2 * math.cos(theta2) == pytest.approx(0, abs=1e-15)


def test_reference_conserves_energy_without_muscle():
    # Gravity alone: T + V of the hand-derived Lagrangian is constant along solve_ivp's solution.
    sol = R.simulate(0.0, 0.1)
    ts = np.linspace(0.0, 0.1, 11)
    theta1, omega1 = sol.sol(ts)
    energy = 0.5 * R.mass(theta1)[0] * omega1**2 + R.potential(theta1)[0]
    assert np.ptp(energy) <= 1e-9 * np.max(np.abs(energy))


def test_reference_contact_state_matches_the_thesis():
    # §5.2: the drop from 50 cm starts with foot and ankle angle rates of −353 °/s and 471 °/s.
    theta1, omega1 = R.contact_state()
    d2 = R.kinematics(theta1)[1]
    assert omega1 / DEG == pytest.approx(-353.0, abs=0.5)
    assert abs(omega1 * (1.0 - d2) / DEG) == pytest.approx(471.0, abs=0.5)


# --- the FMU at ground contact ----------------------------------------------------------------

def test_contact_pose(new_leg, measured):
    leg = new_leg()
    leg.slave.setupExperiment(startTime=0.0)
    leg.slave.enterInitializationMode()
    # The master reads l_MT and v_MT in initialization mode to start the muscle from them.
    in_init = leg.get_all(("l_MT", "v_MT"))
    leg.set_force(0.0, 0.0)
    leg.slave.exitInitializationMode()
    out = leg.get_all()

    theta1, omega1 = R.contact_state()
    foot, ankle = R.joint_angles_deg(theta1)
    v_MT = R.mt_length_rate(theta1) * omega1
    measured(f"t = 0: footAngle {np.degrees(out['footAngle']):.6f}°, ankleAngle "
             f"{np.degrees(out['ankleAngle']):.6f}°, l_MT {out['l_MT']:.6f} m, omega1 "
             f"{np.degrees(out['omega1']):.3f} °/s, v_MT {out['v_MT']:.6f} m/s")
    assert np.degrees(out["footAngle"]) == pytest.approx(20.0, abs=1e-12)
    assert np.degrees(out["ankleAngle"]) == pytest.approx(6.32, abs=0.005)
    assert out["l_MT"] == pytest.approx(0.30277, abs=5e-6)
    assert np.degrees(out["omega1"]) == pytest.approx(-353.0, abs=0.5)
    # And to rounding against the reference.
    assert out["theta1"] == pytest.approx(theta1, abs=1e-15)
    assert out["omega1"] == pytest.approx(omega1, rel=1e-12)
    assert np.degrees(out["ankleAngle"]) == pytest.approx(ankle, abs=1e-12)
    assert out["theta2"] == pytest.approx(R.kinematics(theta1)[0], abs=1e-14)
    assert out["r_MT"] == pytest.approx(R.moment_arm(theta1), rel=1e-12)
    assert out["kneeHeight"] == pytest.approx(R.knee_height(theta1), rel=1e-12)
    assert out["l_MT"] == pytest.approx(R.mt_length(theta1), rel=1e-12)
    assert out["v_MT"] == pytest.approx(v_MT, rel=1e-12)
    assert in_init["l_MT"] == out["l_MT"] and in_init["v_MT"] == out["v_MT"]


# --- the FMU under a constant soleus force ----------------------------------------------------

F_CONSTANT = 5000.0
STOP_TIME = 0.05

CASES = {
    "thesis": (R.P, "thesis"),
    "virtualWork": (R.P, "virtualWork"),
    "thesis_one_leg": (dataclasses.replace(R.P, n_legs=1), "thesis"),
    "thesis_other_body": (dataclasses.replace(R.P, theta1_start=60 * DEG, m4=40.0, l1=0.2,
                                              lc2=0.25, J2=0.05, v_knee_start=0.5), "thesis"),
}
FMU_NAMES = {"m1": "m_foot", "lc1": "lc_foot", "l1": "l_foot", "J1": "J_foot", "m2": "m_shank",
             "lc2": "lc_shank", "l2": "l_shank", "J2": "J_shank", "m3": "m_thigh", "m4": "m_HAT",
             "g": "g", "theta1_start": "theta1_start", "v_knee_start": "v_knee_start",
             "LMTL": "path_shank_fraction", "CMTA": "path_angle", "FMTF": "path_foot_factor"}


def run_constant_force(new_leg, p, torque_model, step, names=LEG_OUTPUTS + ("der(omega1)",)):
    leg = new_leg()
    reals = {FMU_NAMES[f.name]: getattr(p, f.name) for f in dataclasses.fields(p)
             if f.name in FMU_NAMES}
    leg.initialize(F_MT=F_CONSTANT, rate=0.0,
                   integers=dict(torqueModel=TORQUE_MODELS[torque_model], n_legs=p.n_legs),
                   **reals)
    times, samples = leg.run(STOP_TIME, step, names=names)
    return leg, times, samples


@pytest.mark.parametrize("case", CASES)
def test_theta1_matches_the_lagrangian(new_leg, case, measured):
    p, torque_model = CASES[case]
    sol = R.simulate(F_CONSTANT, STOP_TIME, p, torque_model)
    for step in (1e-3, 1e-4):
        _, times, y = run_constant_force(new_leg, p, torque_model, step,
                                         names=("theta1", "omega1"))
        theta1, omega1 = sol.sol(times)
        d_theta = np.max(np.abs(y["theta1"] - theta1))
        d_omega = np.max(np.abs(y["omega1"] - omega1))
        measured(f"{case}, F_MT = {F_CONSTANT:g} N, step {step:g} s: max |dtheta1| = "
                 f"{d_theta:.3g} rad, max |domega1| = {d_omega:.3g} rad/s; theta1 "
                 f"{theta1[0]:.4f} -> {theta1[-1]:.4f} rad")
        assert d_theta <= 1e-6
        assert d_omega <= 1e-4
    # The check means something only if the leg moved.
    assert abs(theta1[-1] - theta1[0]) > 0.05


@pytest.mark.parametrize("case", ["thesis", "virtualWork"])
def test_outputs_follow_the_geometry_at_every_step(new_leg, case, measured):
    p, torque_model = CASES[case]
    leg, _, y = run_constant_force(new_leg, p, torque_model, 1e-3)
    theta1, omega1 = y["theta1"], y["omega1"]
    foot, ankle = R.joint_angles_deg(theta1, p)
    dl = R.mt_length_rate(theta1, p)
    alpha1 = R.acceleration(theta1, omega1, F_CONSTANT, p, torque_model)
    grf = R.ground_reaction(theta1, omega1, alpha1, p)
    worst = {
        "theta2 - acos(-l1/l2 cos theta1) [rad]":
            np.max(np.abs(y["theta2"] - np.arccos(-p.l1 / p.l2 * np.cos(theta1)))),
        "footAngle [deg]": np.max(np.abs(np.degrees(y["footAngle"]) - foot)),
        "ankleAngle [deg]": np.max(np.abs(np.degrees(y["ankleAngle"]) - ankle)),
        "l_MT [m]": np.max(np.abs(y["l_MT"] - R.mt_length(theta1, p))),
        "r_MT [m]": np.max(np.abs(y["r_MT"] - R.moment_arm(theta1, p))),
        "kneeHeight [m]": np.max(np.abs(y["kneeHeight"] - R.knee_height(theta1, p))),
        "v_MT / (dl_MT/dtheta1 omega1) - 1": np.max(np.abs(y["v_MT"] / (dl * omega1) - 1)),
        "der(omega1) / reference - 1": np.max(np.abs(y["der(omega1)"] / alpha1 - 1)),
        "GRF / reference - 1": np.max(np.abs(y["GRF"] / grf - 1)),
    }
    for what, value in worst.items():
        measured(f"{case}: max |{what}| = {value:.3g}")
    assert worst["theta2 - acos(-l1/l2 cos theta1) [rad]"] <= 1e-14
    assert worst["footAngle [deg]"] <= 1e-12 and worst["ankleAngle [deg]"] <= 1e-12
    assert worst["l_MT [m]"] <= 1e-14 and worst["r_MT [m]"] <= 1e-15
    assert worst["kneeHeight [m]"] <= 1e-14
    assert worst["v_MT / (dl_MT/dtheta1 omega1) - 1"] <= 1e-12
    assert worst["der(omega1) / reference - 1"] <= 1e-9
    assert worst["GRF / reference - 1"] <= 1e-8
    # The output derivatives the FMU offers are the ones of its outputs.
    vr = [leg.vr[n] for n in ("l_MT", "theta1", "omega1")]
    d = leg.slave.getRealOutputDerivatives(vr, [1, 1, 1])
    assert d == [y["v_MT"][-1], y["omega1"][-1], y["der(omega1)"][-1]]
