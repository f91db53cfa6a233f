"""The FMU against an independent solution of the same equations (mtu_reference.py)."""

import numpy as np
import pytest

import mtu_reference as ref
from master import MTU, OUTPUTS

STEP = 1e-3
DEFAULTS = ref.Parameters()
PROFILES = {"ramp_length": (ref.RampLength(), 0.25), "sine_length": (ref.SineLength(), 0.3),
            # what a master at STEP hands the FMU exactly, unlike the sine itself
            "interpolated_sine_length": (ref.InterpolatedSineLength(STEP), 0.3)}


@pytest.fixture(scope="module")
def solve(fmu):
    """The FMU's and the reference's solution for a named l_MT(t), each computed once."""
    cache = {}

    def solve(profile_name):
        if profile_name not in cache:
            profile, stop_time = PROFILES[profile_name]
            mtu = MTU(fmu)
            try:
                mtu.initialize(profile.length(0.0))
                times, run = mtu.run(profile.length, profile.rate, stop_time, STEP, OUTPUTS)
            finally:
                mtu.free()
            lam_CE = ref.simulate(profile.length, times, DEFAULTS, breakpoints=profile.kinks)
            reference = [ref.outputs(profile.length(t), lam, DEFAULTS)
                         for t, lam in zip(times, lam_CE)]
            cache[profile_name] = (times, run, {k: np.array([r[k] for r in reference])
                                                for k in reference[0]})
        return cache[profile_name]

    return solve


def test_reference_curves_reproduce_the_constants_of_the_notes():
    # Fitted here from the thesis' points; docs/thesis-notes.md quotes the results.
    assert np.allclose((ref.CEV_A, ref.CEV_B, ref.CEV_C, ref.CEV_D),
                       (0.694083188, 0.765570310, 6.02800280, 2.13584816), rtol=0, atol=1e-8)
    assert np.allclose(ref.PE_COEFFS, (25 / 3, -95 / 6, 7.5), rtol=0, atol=1e-12)
    assert np.allclose(ref.T_COEFFS, (2500 / 3, 25 / 3, 0.0), rtol=0, atol=1e-12)
    assert ref.SE_SLACK == pytest.approx(0.284546 - np.log(11) / 100, abs=1e-15)
    assert (round(ref.LAMBDA_CE_MIN, 6), round(ref.LAMBDA_CE_MAX, 6)) == (0.114806, 1.316102)
    peak = -ref.CEL_COEFFS[1] / (2 * ref.CEL_COEFFS[2])
    assert (round(peak, 5), round(ref.phi_CEL(peak), 4)) == (0.71545, 1.0)


@pytest.mark.parametrize("l_MT, activation", [(0.3028, 1.0), (0.29, 0.5), (0.31, 0.2)])
def test_start_is_the_isometric_equilibrium(new_mtu, l_MT, activation):
    mtu = new_mtu()
    mtu.initialize(l_MT, activation=activation)
    y = mtu.get_all(OUTPUTS)
    p = ref.Parameters(activation=activation)

    assert abs(y["v_CE"]) <= 1e-9
    # v_CE = 0 means φ_SE = a·φ_CEL(λ_CE), since φ_CEV(0) = 1 ...
    assert ref.phi_SE(y["lambda_SE"]) == pytest.approx(activation * ref.phi_CEL(y["lambda_CE"]),
                                                       rel=0, abs=1e-10)
    # ... and the tendon carries the muscle's force, φ_T = φ_SE + φ_PE.
    assert ref.phi_T(y["lambda_T"], p.lam_T0) == pytest.approx(
        ref.phi_SE(y["lambda_SE"]) + ref.phi_PE(y["lambda_M"]), rel=0, abs=1e-10)
    [expected] = ref.isometric_equilibria(l_MT / p.l_Mopt, p)
    assert y["lambda_CE"] == pytest.approx(expected, rel=0, abs=1e-8)


@pytest.mark.parametrize("profile", PROFILES)
def test_force_matches_independent_solution(solve, measured, profile):
    times, run, expected = solve(profile)
    peak = np.max(np.abs(expected["F_MT"]))
    worst = np.argmax(np.abs(run["F_MT"] - expected["F_MT"]))
    difference = abs(run["F_MT"][worst] - expected["F_MT"][worst])
    measured(f"{profile}: max |F_MT - reference| = {difference:.4g} N at t = {times[worst]:.3f} s "
             f"({difference / peak:.3g} of the peak force {peak:.1f} N), step {STEP:g} s")
    assert difference <= 5e-3 * peak


@pytest.mark.parametrize("profile", PROFILES)
def test_fibre_length_matches_independent_solution(solve, measured, profile):
    times, run, expected = solve(profile)
    difference = np.max(np.abs(run["lambda_CE"] - expected["lambda_CE"]))
    measured(f"{profile}: max |lambda_CE - reference| = {difference:.3g}")
    assert difference <= 2e-4  # in optimal fibre lengths: 0.016 mm of 80 mm


@pytest.mark.parametrize("profile", PROFILES)
def test_reported_lengths_and_forces_obey_the_model(solve, profile):
    """Every output, at every communication point, against the curves at the FMU's own lengths."""
    times, y, _ = solve(profile)
    p, close = DEFAULTS, dict(rtol=1e-12, atol=1e-12)
    length = PROFILES[profile][0].length

    assert np.allclose(y["lambda_MT"], [length(t) / p.l_Mopt for t in times], **close)
    assert np.allclose(y["lambda_M"], y["lambda_SE"] + y["lambda_CE"], **close)  # Eq. 2
    assert np.allclose(y["lambda_T"], y["lambda_MT"] - y["lambda_M"], **close)
    assert np.allclose(y["epsilon_T"], (y["lambda_T"] - p.lam_T0) / p.lam_T0, **close)  # Eq. 15
    assert np.allclose(y["l_CE"], y["lambda_CE"] * p.l_Mopt, **close)
    assert np.allclose(y["F_MT"], y["phi_T"] * p.F_iso, **close)

    curves = dict(rtol=1e-9, atol=1e-12)
    assert np.allclose(y["phi_T"], [ref.phi_T(x, p.lam_T0) for x in y["lambda_T"]], **curves)
    assert np.allclose(y["phi_SE"], [ref.phi_SE(x) for x in y["lambda_SE"]], **curves)
    assert np.allclose(y["phi_PE"], [ref.phi_PE(x) for x in y["lambda_M"]], **curves)
    assert np.allclose(y["phi_CE"], y["phi_SE"], **curves)  # Eq. 3
    assert np.allclose(y["phi_T"], y["phi_SE"] + y["phi_PE"], rtol=0, atol=1e-9)  # balance
    velocity = [ref.contraction_velocity(s, c, p) for s, c in zip(y["lambda_SE"], y["lambda_CE"])]
    assert np.allclose(y["v_CE"], velocity, rtol=1e-7, atol=1e-9)  # Eq. 14, 18


def test_force_rate_output_is_the_slope_of_the_force(new_mtu, measured):
    # Fine steps, so that the central difference is accurate to about 5e-5 of the peak rate.
    sine, step = ref.SineLength(), 1e-4
    mtu = new_mtu()
    mtu.initialize(sine.length(0.0))
    times, y = mtu.run(sine.length, sine.rate, 0.2, step, with_force_rate=True)
    slope = (y["F_MT"][2:] - y["F_MT"][:-2]) / (2 * step)
    rate = y["dF_MT/dt"][1:-1]
    peak = np.max(np.abs(slope))
    difference = np.max(np.abs(rate - slope))
    measured(f"sine_length: max |dF_MT/dt - central difference of F_MT| = {difference:.4g} N/s "
             f"({difference / peak:.3g} of the peak rate {peak:.4g} N/s), step {step:g} s")
    assert difference <= 1e-3 * peak
