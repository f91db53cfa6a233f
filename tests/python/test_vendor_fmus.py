"""Our FMUs coupled with FMUs of another vendor: pythonfmu 0.7.0 exports of independent models.

FootShankPy.fmu is the leg of tests/python/leg_reference.py (thesis Eq. 19–23, the Appendix's
muscle path with 0.65, π/18, 1.07); MusculotendonUnitPy.fmu the MT unit of mtu_reference.py.
Neither shares code with the Rust FMUs. Each is coupled with our other FMU, in our Gauss–Seidel
master on fmpy and in libcosim (a small SystemStructure.ssd per mixed system), and the drop jump
must come out as with both Rust FMUs: lowest and final foot and ankle angles within 0.1°.

pythonfmu FMUs take no input derivatives and give no output derivatives, so the mixed
Gauss–Seidel runs hold their inputs over a step (mixed_master.gauss_seidel); libcosim holds
every input anyway, so there the mixed runs are compared with the all-Rust libcosim run, and
with the all-Rust Gauss–Seidel run too.
"""

import time

import numpy as np
import pytest

import leg_reference as leg_ref
from leg_master import Leg, drop_jump
from master import MTU
from mixed_master import gauss_seidel, run_libcosim, write_ssd

STEP, DURATION = 1e-4, 0.22
TOLERANCE_DEG = 0.1
CONNECTIONS = [("footShank", "l_MT", "muscle", "l_MT"), ("muscle", "F_MT", "footShank", "F_MT")]
MIXED = ("python leg + Rust muscle", "Rust leg + python muscle")


def poses(foot, ankle):
    foot, ankle = np.degrees(foot), np.degrees(ankle)
    k = int(np.argmin(foot))
    return {"lowest foot": foot[k], "lowest ankle": ankle[k], "final foot": foot[-1],
            "final ankle": ankle[-1]}


def pair(system, fmu, footshank, vendor_fmus):
    """(leg FMU, muscle FMU) of a mixed system."""
    if system == MIXED[0]:
        return vendor_fmus["leg"], fmu
    return footshank, vendor_fmus["muscle"]


@pytest.fixture(scope="module")
def all_rust(fmu, footshank, ssp_path):
    """Poses of the all-Rust drop jump: Gauss–Seidel (fmpy) and libcosim (DropJump.ssp)."""
    leg, muscle = Leg(footshank), MTU(fmu)
    try:
        _, s = drop_jump(leg, muscle, STEP, DURATION)
    finally:
        leg.free()
        muscle.free()
    _, lc = run_libcosim(ssp_path, STEP, DURATION)
    return {"gauss-seidel": poses(s["footAngle"], s["ankleAngle"]),
            "libcosim": poses(lc["footShank.footAngle"], lc["footShank.ankleAngle"])}


@pytest.fixture(scope="module")
def mixed_fmpy(fmu, footshank, vendor_fmus):
    out = {}
    for system in MIXED:
        leg_fmu, muscle_fmu = pair(system, fmu, footshank, vendor_fmus)
        leg, muscle = Leg(leg_fmu), MTU(muscle_fmu)
        try:
            started = time.perf_counter()
            _, s = gauss_seidel(leg, leg_fmu, muscle, muscle_fmu, STEP, DURATION)
            out[system] = poses(s["footAngle"], s["ankleAngle"]), time.perf_counter() - started
        finally:
            leg.free()
            muscle.free()
    return out


@pytest.fixture(scope="module")
def mixed_libcosim(fmu, footshank, vendor_fmus, tmp_path_factory):
    out = {}
    for system in MIXED:
        leg_fmu, muscle_fmu = pair(system, fmu, footshank, vendor_fmus)
        directory = write_ssd(tmp_path_factory.mktemp("mixed"),
                              {"footShank": leg_fmu, "muscle": muscle_fmu}, CONNECTIONS)
        started = time.perf_counter()
        _, s = run_libcosim(directory, STEP, DURATION)
        out[system] = (poses(s["footShank.footAngle"], s["footShank.ankleAngle"]),
                       time.perf_counter() - started)
    return out


def test_python_leg_starts_where_the_rust_leg_does(vendor_fmus, new_leg, measured):
    """Both legs in initialization mode: same start pose, from independent code."""
    names = ("l_MT", "v_MT", "footAngle", "ankleAngle")
    rust = new_leg()
    python = Leg(vendor_fmus["leg"])
    try:
        for s in (rust.slave, python.slave):
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
        a, b = rust.get_all(names), python.get_all(names)
    finally:
        python.free()
    measured(f"start l_MT: Rust {a['l_MT']:.12f} m, python {b['l_MT']:.12f} m")
    for name in names:
        assert a[name] == pytest.approx(b[name], rel=1e-10, abs=1e-13), name
    assert a["l_MT"] == pytest.approx(leg_ref.mt_length(leg_ref.P.theta1_start), rel=1e-12)


@pytest.mark.parametrize("system", MIXED)
def test_mixed_system_in_fmpy_matches_the_all_rust_drop_jump(mixed_fmpy, all_rust, system,
                                                             measured):
    got, seconds = mixed_fmpy[system]
    reference = all_rust["gauss-seidel"]
    diff = {k: got[k] - reference[k] for k in got}
    measured(f"{system}, fmpy Gauss–Seidel, h = {STEP:g} s, {seconds:.1f} s: "
             + ", ".join(f"{k} {got[k]:.4f}° ({diff[k]:+.4f}°)" for k in got))
    for k, d in diff.items():
        assert abs(d) <= TOLERANCE_DEG, k


@pytest.mark.parametrize("system", MIXED)
def test_mixed_system_in_libcosim_matches_the_all_rust_drop_jump(mixed_libcosim, all_rust,
                                                                 system, measured):
    got, seconds = mixed_libcosim[system]
    same_master = {k: got[k] - all_rust["libcosim"][k] for k in got}
    to_gauss_seidel = {k: got[k] - all_rust["gauss-seidel"][k] for k in got}
    measured(f"{system}, libcosim, h = {STEP:g} s, {seconds:.1f} s: "
             + ", ".join(f"{k} {got[k]:.4f}° ({same_master[k]:+.4f}° from all-Rust libcosim, "
                         f"{to_gauss_seidel[k]:+.4f}° from all-Rust Gauss–Seidel)" for k in got))
    for k in got:
        assert abs(same_master[k]) <= TOLERANCE_DEG, k
        assert abs(to_gauss_seidel[k]) <= TOLERANCE_DEG, k


def test_libcosim_sets_the_muscle_length_during_initialization(footshank, vendor_fmus,
                                                               tmp_path, measured):
    """The python MT unit reports where its start length came from: libcosim iterates the
    connections in initialization mode, so the muscle's equilibrium is solved at
    fmi2ExitInitializationMode from the leg's l_MT at contact, not from its own start value."""
    directory = write_ssd(tmp_path, {"footShank": footshank, "muscle": vendor_fmus["muscle"]},
                          CONNECTIONS)
    _, s = run_libcosim(directory, STEP, 3 * STEP, record=(("muscle", "l_MT_equilibrium"),),
                        integers=(("muscle", "equilibrium_source"),))
    source, length = s["muscle.equilibrium_source"][0], s["muscle.l_MT_equilibrium"][0]
    contact = leg_ref.mt_length(leg_ref.P.theta1_start)
    measured(f"libcosim: muscle equilibrium solved from l_MT = {length:.12f} m (the leg's "
             f"{contact:.12f} m; start value 0.3028 m), source {int(source)} "
             f"(1 = set in initialization mode)")
    assert source == 1
    assert length == pytest.approx(contact, rel=1e-12)
