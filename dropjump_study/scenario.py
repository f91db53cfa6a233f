"""The CLI's `--scenario thesis|physical` as parameter settings, for the Python studies that
drive the FMUs themselves (optimal_control.py) rather than through `dropjump-fmu`.

This is the one Python home of these values. They are the settings `cli/src/app/scenario.rs`
(`Scenario::settings`, the `triceps-surae` set of `crates/physics/src/muscle_sets.rs`,
`PHYSICAL_EXCITATION`, `RANGES`) gives a run, in the order `Choices::options` applies them;
`tests/python/test_optimal_control.py` checks that `dropjump-fmu dropjump --scenario thesis`
with these settings and this excitation runs the same drop jump, to the bit, as
`--scenario physical`, and that the ranges are the ones scenario.rs states.
"""

import math

DROP_HEIGHT = 0.05  # [m], scenario.rs DROP_HEIGHT
GRAVITY = 9.81  # [m/s²], the leg's start value of g, as scenario.rs uses it

# triceps-surae (muscle_sets.rs): F_iso as the sum of Rajagopal et al. (2016)'s soleus,
# gastrocnemius medialis and lateralis, summed in the same order; v_max is half the fastest
# shortening of 10 l_Mopt/s.
TRICEPS_SURAE = [
    ("muscle.F_iso", 6194.8426229508204 + 3115.5147540983598 + 1575.0590163934401),
    ("muscle.l_Mopt", 0.08),
    ("muscle.l_T0", 0.22),
    ("muscle.pennation_opt", 0.0),
    ("muscle.v_max", 10.0 / 2.0),
]

SETTINGS = {
    "thesis": [],
    "physical": [
        ("leg.torqueModel", "virtualWork"),
        ("leg.contactEvents", "true"),
        ("leg.v_knee_start", repr(math.sqrt(2.0 * GRAVITY * DROP_HEIGHT))),
        ("muscle.activationDynamics", "true"),
        ("muscle.v_max", "5.0"),
        *[(name, repr(value)) for name, value in TRICEPS_SURAE],
    ],
}

# The excitation a scenario's run gets without --excitation (None: the muscle's constant
# `activation` input).
EXCITATION = {"thesis": None, "physical": "0:0.3,0.12:0.3,0.125:1"}

# The simulated time [s] of a scenario's run without --duration (scenario.rs `duration`).
DURATION = {"thesis": 0.22, "physical": 0.5}

# The published ranges (scenario.rs RANGES) the physical scenario's runs must land in.
RANGES = {
    "physical": {"contact_time": (0.15, 0.35), "peak_force": (1500.0, 6000.0),
                 "max_tendon_strain": 0.08, "min_foot_deg": 0.0},
}


def settings(scenario):
    """[(NAME, VALUE)] as `--set` takes them, before any of the user's."""
    return list(SETTINGS[scenario])


def parse_schedule(text):
    """[(t, u)] of an excitation in `--excitation` form, "t:u,t:u,..."."""
    points = []
    for item in text.split(","):
        t, u = item.split(":")
        points.append((float(t), float(u)))
    return points


def format_schedule(points):
    """The `--excitation` form of [(t, u)], every number in Python's shortest round-trip
    form (which Rust's f64 parser reads back to the same double)."""
    return ",".join(f"{t!r}:{u!r}" for t, u in points)
