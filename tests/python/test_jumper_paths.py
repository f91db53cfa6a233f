"""The planar jumper's muscle paths (crates/physics/src/jumper/paths.rs) against a computation
of its own, written from OpenSim's gait10dof18musc.osim (opensim-models
Models/Gait10dof18musc/gait10dof18musc.osim, the right leg) and the simplifications
docs/jumper.md states, not from the Rust code: every point and joint offset below is the
file's, as it prints them, with the z coordinate dropped (every joint of the file turns about
z, and no offset frame is rotated).

The Rust side is the example `jumper_paths` (crates/physics/examples), which `cargo test
--release` builds with the rest (scripts/test.sh runs it before pytest).
"""

import csv
import io
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
EXAMPLE = TARGET / "release" / "examples" / "jumper_paths"
DEG = math.pi / 180

# --- Joints (the file's JointSet) --------------------------------------------------------------
# hip_r: pelvis_offset; ankle_r: tibia_r_offset; subtalar_r (welded): talus_r_offset.
HIP_IN_PELVIS = (-0.070699999999999999, -0.066100000000000006)
ANKLE_IN_TIBIA = (0.0, -0.42999999999999999)
CALCN_IN_TALUS = (-0.048770000000000001, -0.041950000000000001)
# knee_r, a CustomJoint: rotation knee_angle_r about z, its centre in the femur frame on two
# SimmSplines of knee_angle_r (translation1 along x, translation2 along y): the knots.
KNEE_X_SPLINE = ([-2.0944, -1.74533, -1.39626, -1.0472, -0.698132, -0.349066, -0.174533,
                  0.197344, 0.337395, 0.490178, 1.52146, 2.0944],
                 [-0.0032, 0.00179, 0.00411, 0.0041, 0.00212, -0.001, -0.0031, -0.005227,
                  -0.005435, -0.005574, -0.005435, -0.00525])
KNEE_Y_SPLINE = ([-2.0944, -1.22173, -0.523599, -0.349066, -0.174533, 0.159149, 2.0944],
                 [-0.4226, -0.4082, -0.399, -0.3976, -0.3966, -0.395264, -0.396])
# docs/jumper.md: the knee is a pin at the splines' value at knee_angle = 0, to 0.1 mm.
KNEE_PIN = (-0.0045, -0.3958)

# --- Muscles (the file's ForceSet, right leg) --------------------------------------------------
# A point: (body, x, y); a ConditionalPathPoint adds (coordinate, lo, hi) [rad]; a
# MovingPathPoint is ("tibia_r", x knots, y knots), splines of knee_angle_r.
# (x, y) knots of the two patellar insertions: knee_angle_r values, then each location's.
PATELLA_KNOTS = [-2.0944, -1.99997, -1.5708, -1.45752, -1.39626, -1.0472, -0.698132, -0.526391,
                 -0.349066, -0.174533, 0, 0.00017453, 0.00034907, 0.0279253, 0.0872665,
                 0.174533, 2.0944]
RECT_FEM_P3 = (
    [0.0155805, 0.0179938, 0.0275081, 0.0296564, 0.0307615, 0.0365695, 0.0422074, 0.0450902,
     0.048391, 0.0534299, 0.0617576, 0.0617669, 0.0617762, 0.0633083, 0.066994, 0.0733035,
     0.0573481],
    [0.0234116, 0.0237613, 0.0251141, 0.0252795, 0.0253146, 0.0249184, 0.0242373, 0.0238447,
     0.0234197, 0.0227644, 0.020984, 0.0209814, 0.0209788, 0.0205225, 0.0191754, 0.0159554,
     -0.0673774])
VASTI_P4 = (
    [0.0082733, 0.0106866, 0.0202042, 0.022353, 0.0234583, 0.0292715, 0.0349465, 0.037871,
     0.0412569, 0.0465287, 0.0554632, 0.0554735, 0.0554837, 0.0571717, 0.061272, 0.0684368,
     0.0648818],
    [0.025599, 0.0259487, 0.0273124, 0.0274796, 0.0275151, 0.0271363, 0.0265737, 0.0263073,
     0.0261187, 0.0260129, 0.0252923, 0.0252911, 0.0252898, 0.0250526, 0.0242191, 0.0218288,
     -0.0685706])

MUSCLES = {
    "hamstrings": [("pelvis", -0.12595999999999999, -0.10256999999999999),
                   ("tibia_r", -0.030099999999999998, -0.035999999999999997),
                   ("tibia_r", -0.023400000000000001, -0.056300000000000003)],
    "biceps-femoris-short-head": [("femur_r", 0.0050000000000000001, -0.21110000000000001),
                                  ("tibia_r", -0.030099999999999998, -0.035999999999999997),
                                  ("tibia_r", -0.023400000000000001, -0.056300000000000003)],
    "gluteus-maximus": [("pelvis", -0.13489999999999999, 0.017600000000000001),
                        ("pelvis", -0.1376, -0.051999999999999998),
                        ("femur_r", -0.042599999999999999, -0.052999999999999999),
                        ("femur_r", -0.015599999999999999, -0.1016)],
    "iliopsoas": [("pelvis", -0.064699999999999994, 0.088700000000000001),
                  ("pelvis", -0.023800000000000002, -0.057000000000000002),
                  ("pelvis", -0.028799999999999999, -0.080500000000000002,
                   ("hip", -1.5708, 0.78539800000000004)),
                  ("femur_r", 0.0016000000000000001, -0.050700000000000002),
                  ("femur_r", -0.018800000000000001, -0.059700000000000003)],
    "rectus-femoris": [("pelvis", -0.029499999999999998, -0.031099999999999999),
                       ("femur_r", 0.033399999999999999, -0.40300000000000002,
                        ("knee", -2.6179899999999998, -1.45997)),
                       ("tibia_r", RECT_FEM_P3)],
    "vasti": [("femur_r", 0.029000000000000001, -0.19239999999999999),
              ("femur_r", 0.033500000000000002, -0.2084),
              ("femur_r", 0.034299999999999997, -0.40300000000000002,
               ("knee", -2.6179899999999998, -1.4199999999999999)),
              ("tibia_r", VASTI_P4)],
    "gastrocnemius": [("femur_r", -0.019, -0.39290000000000003),
                      ("femur_r", -0.029999999999999999, -0.4022,
                       ("knee", -0.78539800000000004, 0.17453299999999999)),
                      ("calcn_r", 0.0, 0.031)],
    "soleus": [("tibia_r", -0.0023999999999999998, -0.15329999999999999),
               ("calcn_r", 0.0, 0.031)],
    "tibialis-anterior": [("tibia_r", 0.017899999999999999, -0.16239999999999999),
                          ("tibia_r", 0.032899999999999999, -0.39510000000000001),
                          ("calcn_r", 0.1166, 0.0178)],
}
# Which joints each muscle's points lie on both sides of (from the bodies above).
SPANS = {"hamstrings": {"hip", "knee"}, "biceps-femoris-short-head": {"knee"},
         "gluteus-maximus": {"hip"}, "iliopsoas": {"hip"}, "rectus-femoris": {"hip", "knee"},
         "vasti": {"knee"}, "gastrocnemius": {"knee", "ankle"}, "soleus": {"ankle"},
         "tibialis-anterior": {"ankle"}}
JOINTS = ("hip", "knee", "ankle")

# Postures (hip_flexion, knee_angle, ankle_angle) [°], inside the file's ranges: standing, a
# landing, a deep crouch, hyperextension and plantarflexion, and the ranges' corners.
POSTURES = [(0, 0, 0), (30, -60, 10), (70, -100, 20), (-15, 5, -30), (100, -120, -40),
            (-30, 10, 40), (45, -45, -15), (120, -10, 60), (-90, -90, -90)]


def natural_spline(knots, values, t):
    """The natural cubic spline through (knots, values) at t (zero curvature at both ends)."""
    x, y = np.asarray(knots, float), np.asarray(values, float)
    n, h = len(x), np.diff(x)
    a, b = np.zeros((n, n)), np.zeros(n)
    a[0, 0] = a[-1, -1] = 1.0
    for i in range(1, n - 1):
        a[i, i - 1:i + 2] = h[i - 1], 2 * (h[i - 1] + h[i]), h[i]
        b[i] = 3 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1])
    c = np.linalg.solve(a, b)
    i = int(np.clip(np.searchsorted(x, t) - 1, 0, n - 2))
    s = t - x[i]
    slope = (y[i + 1] - y[i]) / h[i] - h[i] * (2 * c[i] + c[i + 1]) / 3
    return y[i] + s * (slope + s * (c[i] + s * (c[i + 1] - c[i]) / (3 * h[i])))


def turned(angle, v):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def frames(hip, knee, ankle, knee_centre):
    """{body: (origin, angle)} in the ground, the pelvis at the origin and untilted."""
    pelvis = (np.zeros(2), 0.0)
    femur = (pelvis[0] + turned(pelvis[1], HIP_IN_PELVIS), hip)
    tibia = (femur[0] + turned(femur[1], knee_centre), hip + knee)
    talus = (tibia[0] + turned(tibia[1], ANKLE_IN_TIBIA), hip + knee + ankle)
    calcn = (talus[0] + turned(talus[1], CALCN_IN_TALUS), talus[1])
    return {"pelvis": pelvis, "femur_r": femur, "tibia_r": tibia, "calcn_r": calcn}


def path_length(muscle, angles, file_model=False):
    """l_MT [m] of `muscle` at angles (hip, knee, ankle) [rad]: as docs/jumper.md simplifies
    the file (knee pinned at KNEE_PIN, moving points at knee_angle = 0, conditional points
    kept where their range holds at the default pose), or with `file_model` as the file has
    it (knee centre and moving points on the splines at the posture, natural splines standing
    in for SimmSpline; conditional points by the posture)."""
    joint = dict(zip(JOINTS, angles))
    at = joint["knee"] if file_model else 0.0
    knee_centre = ((natural_spline(*KNEE_X_SPLINE, at), natural_spline(*KNEE_Y_SPLINE, at))
                   if file_model else KNEE_PIN)
    f = frames(*angles, knee_centre)
    points = []
    for point in MUSCLES[muscle]:
        body = point[0]
        if isinstance(point[1], tuple):  # MovingPathPoint
            local = [natural_spline(PATELLA_KNOTS, v, at) for v in point[1]]
        else:
            local = point[1:3]
            if len(point) == 4:  # ConditionalPathPoint
                coordinate, lo, hi = point[3]
                value = joint[coordinate] if file_model else 0.0
                if not lo <= value <= hi:
                    continue
        origin, angle = f[body]
        points.append(origin + turned(angle, local))
    return sum(float(np.linalg.norm(b - a)) for a, b in zip(points, points[1:]))


def moment_arm(muscle, angles, j, eps=1e-6):
    """r = −∂l_MT/∂θ_j by central differences of path_length."""
    up, down = list(angles), list(angles)
    up[j] += eps
    down[j] -= eps
    return -(path_length(muscle, up) - path_length(muscle, down)) / (2 * eps)


@pytest.fixture(scope="module")
def rust_paths():
    """{(posture index, group): (l_MT, r_hip, r_knee, r_ankle)} from the example."""
    if not EXAMPLE.is_file():
        pytest.fail(f"{EXAMPLE} does not exist: build it with `cargo build --release -p "
                    f"dropjump-physics --example jumper_paths` (or `cargo test --release`)",
                    pytrace=False)
    args = [",".join(repr(a * DEG) for a in p) for p in POSTURES]
    out = subprocess.run([str(EXAMPLE), *args], check=True, capture_output=True, text=True)
    rows = list(csv.DictReader(io.StringIO(out.stdout)))
    assert len(rows) == len(POSTURES) * len(MUSCLES)
    result = {}
    for k, row in enumerate(rows):
        i = k // len(MUSCLES)
        assert [float(row[j]) for j in JOINTS] == [a * DEG for a in POSTURES[i]]
        result[i, row["group"]] = tuple(float(row[c]) for c in
                                        ("l_MT", "r_hip", "r_knee", "r_ankle"))
    assert {g for _, g in result} == set(MUSCLES)
    return result


def test_the_knee_pin_is_the_files_knee_splines_at_zero_to_a_tenth_of_a_millimetre(measured):
    x = natural_spline(*KNEE_X_SPLINE, 0.0)
    y = natural_spline(*KNEE_Y_SPLINE, 0.0)
    measured(f"knee centre at knee_angle 0 (natural splines): ({x:.7f}, {y:.7f}) m, "
             f"the pin {KNEE_PIN}: off by {abs(x - KNEE_PIN[0]):.1e}, {abs(y - KNEE_PIN[1]):.1e} m")
    assert abs(x - KNEE_PIN[0]) < 5e-5 and abs(y - KNEE_PIN[1]) < 5e-5


def test_each_path_length_equals_the_one_computed_from_the_files_points(rust_paths, measured):
    worst = 0.0
    for i, posture in enumerate(POSTURES):
        angles = [a * DEG for a in posture]
        for muscle in MUSCLES:
            ours = path_length(muscle, angles)
            theirs = rust_paths[i, muscle][0]
            worst = max(worst, abs(ours - theirs))
            assert abs(ours - theirs) <= 1e-9, f"{muscle} at {posture}°: {theirs} vs {ours} m"
            # Not a number both sides got wrong alike: a plausible muscle's length.
            assert 0.1 < ours < 0.7, f"{muscle} at {posture}°: {ours} m"
    measured(f"9 paths x {len(POSTURES)} postures: largest |l_MT(Rust) - l_MT(file's points)| "
             f"{worst:.1e} m")


def test_the_default_pose_lengths_are_the_ones_docs_jumper_md_tabulates(rust_paths):
    documented = {"hamstrings": 0.4172, "biceps-femoris-short-head": 0.2456,
                  "gluteus-maximus": 0.1966, "iliopsoas": 0.2519, "rectus-femoris": 0.4101,
                  "vasti": 0.1797, "gastrocnemius": 0.4496, "soleus": 0.2914,
                  "tibialis-anterior": 0.3018}
    for muscle, length in documented.items():
        assert abs(path_length(muscle, [0, 0, 0]) - length) < 5e-5, muscle
        assert abs(rust_paths[0, muscle][0] - length) < 5e-5, muscle


def test_each_moment_arm_is_minus_the_length_change_with_the_angle_zero_off_its_span(
        rust_paths, measured):
    worst = 0.0
    for i, posture in enumerate(POSTURES):
        angles = [a * DEG for a in posture]
        for muscle in MUSCLES:
            for j, joint in enumerate(JOINTS):
                theirs = rust_paths[i, muscle][1 + j]
                if joint in SPANS[muscle]:
                    ours = moment_arm(muscle, angles, j)
                    worst = max(worst, abs(ours - theirs))
                    assert abs(ours - theirs) <= 1e-7, f"{muscle} {joint} at {posture}°"
                    assert abs(theirs) > 1e-3, f"{muscle} {joint} at {posture}°: {theirs} m"
                else:
                    assert abs(theirs) < 1e-12, f"{muscle} {joint} at {posture}°: {theirs} m"
    measured(f"moment arms vs central differences of the file's paths (eps 1e-6 rad): largest "
             f"difference {worst:.1e} m")


# The anatomy's sign of r = −∂l_MT/∂θ in the file's coordinates (hip flexion +, knee_angle −
# in flexion, ankle dorsiflexion +): a hip flexor has r_hip > 0, a knee flexor r_knee < 0, a
# plantarflexor r_ankle < 0.
ANATOMY = {"hamstrings": {"hip": -1, "knee": -1}, "biceps-femoris-short-head": {"knee": -1},
           "gluteus-maximus": {"hip": -1}, "iliopsoas": {"hip": +1},
           "rectus-femoris": {"hip": +1, "knee": +1}, "vasti": {"knee": +1},
           "gastrocnemius": {"knee": -1, "ankle": -1}, "soleus": {"ankle": -1},
           "tibialis-anterior": {"ankle": +1}}


def file_moment_arm(muscle, angles, j, eps=1e-6):
    """r of the file's own path (moving knee and patella, conditional points by posture)."""
    up, down = list(angles), list(angles)
    up[j] += eps
    down[j] -= eps
    return -(path_length(muscle, up, file_model=True)
             - path_length(muscle, down, file_model=True)) / (2 * eps)


def conditionals_agree(muscle, angles):
    """Whether each of `muscle`'s ConditionalPathPoints is in its path at `angles` as it is at
    the default pose, so that the simplified path has the file's points there."""
    joint = dict(zip(JOINTS, angles))
    return all(point[3][1] <= joint[point[3][0]] <= point[3][2]
               if point[3][1] <= 0.0 <= point[3][2] else
               not point[3][1] <= joint[point[3][0]] <= point[3][2]
               for point in MUSCLES[muscle] if len(point) == 4)


def test_moment_arms_have_the_anatomys_signs_where_the_paths_are_the_files(rust_paths,
                                                                           measured):
    # Standing, a landing, a deep crouch and a half squat with the ankle plantarflexed.
    crouches = (0, 1, 2, 6)
    flipped, checked = [], 0
    for i in crouches:
        angles = [a * DEG for a in POSTURES[i]]
        for muscle, signs in ANATOMY.items():
            assert set(signs) == SPANS[muscle]
            for joint, sign in signs.items():
                j = JOINTS.index(joint)
                # The file's paths, with their conditional points, have the anatomy's signs.
                assert sign * file_moment_arm(muscle, angles, j) > 0, (muscle, joint, i)
                r = rust_paths[i, muscle][1 + j]
                if conditionals_agree(muscle, angles):
                    checked += 1
                    assert sign * r > 0, f"{muscle} {joint} at {POSTURES[i]}°: r = {r} m"
                elif sign * r <= 0:
                    flipped.append(f"{muscle} {joint} {1e3 * r:+.1f} mm at {POSTURES[i]}°")
    # At least three quarters of the cases are checked against the Rust paths.
    assert checked >= 36 and not conditionals_agree("gastrocnemius", [0, -100 * DEG, 0])
    measured(f"anatomy's signs of the moment arms in {checked} of {12 * len(crouches)} cases "
             "(those whose conditional points are the file's there; the file's own paths in "
             "all); beyond, the fixed points flip: " + (", ".join(flipped) or "none"))


def test_the_simplified_paths_against_the_files_moving_and_conditional_points(measured):
    """How far fixing the knee, the patella and the conditional points moves each path over
    the postures: nothing at the default pose but the pin's rounding, and a figure for the
    docs elsewhere (not a limit the model claims)."""
    for muscle in MUSCLES:
        assert abs(path_length(muscle, [0, 0, 0], file_model=True)
                   - path_length(muscle, [0, 0, 0])) < 5e-5, muscle
    worst = {}
    for posture in POSTURES:
        angles = [a * DEG for a in posture]
        for muscle in MUSCLES:
            d = abs(path_length(muscle, angles, file_model=True) - path_length(muscle, angles))
            if d >= worst.get(muscle, (0.0, None))[0]:
                worst[muscle] = (d, posture)
    measured("simplified vs the file's moving knee, patella and conditional points, largest "
             "over the postures: " + ", ".join(f"{m} {1e3 * d:.1f} mm at {p}°"
                                               for m, (d, p) in worst.items()))
