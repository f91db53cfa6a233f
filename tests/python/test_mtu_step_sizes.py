"""The force does not depend on the communication step size (input derivatives passed)."""

import numpy as np

from mtu_reference import InterpolatedSineLength, SineLength

STOP_TIME = 0.2
STEPS = (1e-5, 1e-4, 1e-3)


def force_at_common_times(new_mtu, profile):
    """F_MT of one run per step size, at the coarsest step's communication points."""
    force = {}
    for step in STEPS:
        mtu = new_mtu()
        mtu.initialize(profile.length(0.0))
        _, y = mtu.run(profile.length, profile.rate, STOP_TIME, step)
        force[step] = y["F_MT"][::int(round(max(STEPS) / step))]
    return force


def max_differences(force, measured, profile_name):
    peak = max(np.max(np.abs(f)) for f in force.values())
    differences = {}
    for i, a in enumerate(STEPS):
        for b in STEPS[i + 1:]:
            differences[a, b] = np.max(np.abs(force[a] - force[b]))
            measured(f"{profile_name}, steps {a:g} s vs {b:g} s: max |dF_MT| = "
                     f"{differences[a, b]:.4g} N ({differences[a, b] / peak:.3g} of the peak "
                     f"force {peak:.1f} N)")
    return differences, peak


def test_force_is_independent_of_the_step_for_the_same_length_signal(new_mtu, measured):
    # Every step size is handed the identical l_MT(t): what remains is the FMU's own integration.
    force = force_at_common_times(new_mtu, InterpolatedSineLength(spacing=max(STEPS)))
    differences, peak = max_differences(force, measured, "sine interpolated over 1 ms")
    assert max(differences.values()) <= 1e-4 * peak


def test_force_for_sine_length_converges_with_the_square_of_the_step(new_mtu, measured):
    # Inside a step the FMU extrapolates l_MT linearly from the value and slope the master set,
    # which misses the sine by A ω² τ²/2: the one step-size effect left, second order in the step.
    force = force_at_common_times(new_mtu, SineLength())
    differences, peak = max_differences(force, measured, "sine")
    assert differences[1e-5, 1e-4] <= 1e-4 * peak
    assert differences[1e-5, 1e-3] >= 50 * differences[1e-5, 1e-4]
