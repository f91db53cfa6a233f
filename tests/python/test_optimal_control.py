"""`python -m dropjump_study optimal-control`: the drop jump's excitation by direct collocation
over both FMUs in CasADi, solved by IPOPT (docs/optimal-control.md).

Each solve here is small (12 excitation nodes, 4 collocation intervals each: 2–10 s). What is
checked does not come from the collocation's own numbers:
- the scenario's settings in dropjump_study/scenario.py run the CLI's `--scenario physical`
  drop jump to the bit;
- the solution's states, put into both FMUs by fmpy (not CasADi), give a force, a foot angle
  and a ground reaction inside the constraints, and GRF = 0 at the end;
- the optimal excitation, run by `dropjump-fmu dropjump` in co-simulation (h = 1e-4 s, its own
  integrator and lift-off event), lifts off within 1 ms of the collocation's t_f and rebounds
  within 1 mm of its height, inside the published ranges, higher than the scenario's own
  schedule.
"""

import ctypes
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Model

from conftest import REPO
from master import CALLBACKS

sys.path.insert(0, str(REPO))
from dropjump_study import optimal_control as oc  # noqa: E402
from dropjump_study import scenario  # noqa: E402

BINARY = REPO / "target" / "release" / "dropjump-fmu"
FMUS = REPO / "fmus"
SMALL = ["--nodes", "12", "--substeps", "4"]
THESIS_LIFT_OFF = ["--set", "torqueModel=virtualWork", "--set", "contactEvents=1"]


@pytest.fixture(scope="module")
def binary():
    if not BINARY.is_file():
        pytest.fail(f"{BINARY} is missing: cargo build --release", pytrace=False)
    return BINARY


def study(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "dropjump_study", "optimal-control",
                           "--fmus", str(FMUS), "--binary", str(BINARY), *args],
                          cwd=REPO, capture_output=True, text=True, timeout=timeout)


def cli_dropjump(out, *args):
    done = subprocess.run([str(BINARY), "dropjump", "--fmus", str(FMUS), "--out", str(out),
                           *args], capture_output=True, text=True)
    summary = out / "summary.json"
    return done, (json.loads(summary.read_text()) if summary.is_file() else None)


def read_trajectory(out):
    data = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True)
    return {n: np.asarray(data[n]) for n in data.dtype.names}


@pytest.fixture(scope="module")
def physical(binary, tmp_path_factory):
    """The small physical solve, as the command writes it (no reproduction of its own)."""
    out = tmp_path_factory.mktemp("oc-physical")
    done = study(*SMALL, "--no-check", "--out", str(out))
    assert done.returncode == 0, done.stderr
    return out, json.loads((out / "optimum.json").read_text()), done


def test_the_scenarios_settings_run_the_clis_physical_drop_jump_to_the_bit(binary, tmp_path):
    """scenario.py is the CLI's --scenario physical: the thesis scenario with its settings and
    excitation records the same drop jump, every column and digit; its ranges are scenario.rs's."""
    _, expected = cli_dropjump(tmp_path / "physical", "--scenario", "physical")
    args = ["--scenario", "thesis", "--duration", "0.5",
            "--excitation", scenario.EXCITATION["physical"]]
    for name, value in scenario.settings("physical"):
        args += ["--set", f"{name}={value}"]
    _, got = cli_dropjump(tmp_path / "by-settings", *args)
    assert got == expected
    assert (tmp_path / "by-settings" / "dropjump.csv").read_bytes() == \
        (tmp_path / "physical" / "dropjump.csv").read_bytes()
    rust = (REPO / "cli" / "src" / "app" / "scenario.rs").read_text()
    block = re.search(r"pub const RANGES: Ranges = Ranges \{(.*?)\};", rust, re.S).group(1)
    numbers = [float(x) for x in re.findall(r"[-\d.]+(?:e-?\d+)?", block)]
    r = scenario.RANGES["physical"]
    assert numbers == [*r["contact_time"], *r["peak_force"], r["max_tendon_strain"],
                       r["min_foot_deg"]]


def fmpy_signals(trajectory, settings):
    """F_MT, footAngle and GRF at every point of `trajectory`, from both FMUs' model exchange
    through fmpy, coupled as the drop jump couples them (the leg's l_MT into the muscle, the
    muscle's F_MT into the leg)."""
    import fmpy

    params = oc.resolve(FMUS, settings)
    models, refs = {}, {}
    for c, fmu in oc.COMPONENTS.items():
        unzipdir = fmpy.extract(str(FMUS / fmu))
        md = fmpy.read_model_description(unzipdir)
        vr = {v.name: v for v in md.modelVariables}
        m = FMU2Model(guid=md.guid, modelIdentifier=md.modelExchange.modelIdentifier,
                      unzipDirectory=unzipdir, instanceName=c)
        m.instantiate(callbacks=CALLBACKS, loggingOn=False)
        m.setupExperiment(startTime=0.0)
        for name, value in params[c].items():
            v = vr[name]
            {"Real": m.setReal, "Boolean": m.setBoolean}.get(v.type, m.setInteger)(
                [v.valueReference], [value])
        m.enterInitializationMode()
        m.exitInitializationMode()
        m.newDiscreteStates()
        m.enterContinuousTimeMode()
        models[c] = m
        refs[c] = ({n: v.valueReference for n, v in vr.items()},
                   [d.variable.derivative.name for d in md.derivatives])

    def put_states(c, values):
        order = refs[c][1]
        x = (ctypes.c_double * len(order))(*[values[n] for n in order])
        models[c].setContinuousStates(x, len(order))

    out = {"F_MT": [], "footAngle": [], "GRF": []}
    leg, muscle = models["leg"], models["muscle"]
    lr, mr = refs["leg"][0], refs["muscle"][0]
    for k in range(len(trajectory["time"])):
        at = {n: float(trajectory[n][k]) for n in oc.STATES}
        put_states("leg", at)
        l_mt, foot = leg.getReal([lr["l_MT"], lr["footAngle"]])
        u = min(float(trajectory["u"][k]), 1.0)
        muscle.setReal([mr["l_MT"], mr["excitation"], mr["activation"]], [l_mt, u, u])
        put_states("muscle", at)
        force = muscle.getReal([mr["F_MT"]])[0]
        leg.setReal([lr["F_MT"]], [force])
        out["F_MT"].append(force)
        out["footAngle"].append(foot)
        out["GRF"].append(leg.getReal([lr["GRF"]])[0])
    for m in models.values():
        m.terminate()
        m.freeInstance()
    return {n: np.array(v) for n, v in out.items()}


def test_a_small_solve_succeeds_inside_its_constraints_by_fmpys_evaluation(physical, measured):
    out, result, done = physical
    assert result["success"] and result["ipopt_status"] == "Solve_Succeeded", result
    trajectory = read_trajectory(out)
    settings = oc.run_settings(oc.Config(fmus=FMUS, binary=BINARY))
    got = fmpy_signals(trajectory, settings)
    assert got["footAngle"].min() >= -1e-9
    assert got["F_MT"].max() <= 6000.0 * (1 + 1e-7)
    assert got["GRF"].min() >= -1e-3
    assert got["GRF"][-1] == pytest.approx(0.0, abs=1e-3), "lift-off: GRF = 0 at t_f"
    assert abs(got["GRF"][len(got["GRF"]) // 2]) > 100, "not a run without ground contact"
    u = np.array([float(p.split(":")[1]) for p in result["excitation"].split(",")])
    assert len(u) == 12 and u.min() >= 0.01 and u.max() <= 1.0
    assert 0.15 <= result["contact_time_s"] <= 0.35
    measured(f"optimal-control N = 12 (4 substeps): {result['ipopt_status']}, "
             f"{result['iterations']} iterations, {result['solve_time_s']:.1f} s; rebound "
             f"{100 * result['rebound_height_m']:.3f} cm, "
             f"contact {result['contact_time_s']:.4f} s; "
             f"by fmpy: lowest foot {math.degrees(got['footAngle'].min()):.3f}°, peak F_MT "
             f"{got['F_MT'].max():.1f} N, GRF(t_f) {got['GRF'][-1]:.1e} N")


def test_the_optimum_reproduces_through_the_cli_and_beats_the_default_schedule(
        physical, tmp_path, measured):
    _, result, _ = physical
    done, cli = cli_dropjump(tmp_path / "optimum", "--scenario", "physical",
                             "--excitation", result["excitation"])
    assert done.returncode == 0, done.stderr
    assert cli["stopped"] is None and cli["contact_time_s"] is not None, cli
    dh = cli["rebound_height_m"] - result["rebound_height_m"]
    dt = cli["contact_time_s"] - result["contact_time_s"]
    assert abs(dh) <= 1e-3, dh
    assert abs(dt) <= 1e-3, dt
    # Between the collocation points the co-simulation may pass the bound by a little.
    assert cli["peak_F_MT_N"] <= 6000.0 * 1.001 and cli["lowest_foot_deg"] >= 0.0
    _, default = cli_dropjump(tmp_path / "default", "--scenario", "physical")
    assert cli["rebound_height_m"] > default["rebound_height_m"]
    measured(f"through dropjump-fmu dropjump (h = 1e-4 s): rebound "
             f"{100 * cli['rebound_height_m']:.3f} cm ({1000 * dh:+.3f} mm), contact "
             f"{cli['contact_time_s']:.4f} s ({1000 * dt:+.3f} ms), peak F_MT "
             f"{cli['peak_F_MT_N']:.1f} N; the default schedule rebounds "
             f"{100 * default['rebound_height_m']:.2f} cm")


def test_optimum_json_names_the_jacobians_the_model_descriptions_allow(physical):
    _, result, _ = physical
    for c, fmu in oc.COMPONENTS.items():
        declared = oc.provides_directional_derivative(FMUS / fmu)
        assert result["jacobians"][c] == ("FMU directional derivatives" if declared
                                          else "CasADi finite differences"), c
    assert {"optimum.json", "controls.csv", "trajectory.csv", "optimum.svg"} <= \
        {p.name for p in physical[0].iterdir()}


def test_the_figure_draws_u_the_activation_and_f_mt_over_the_contact(physical):
    import xml.etree.ElementTree as ET

    out, result, _ = physical
    svg = ET.parse(out / "optimum.svg").getroot()
    lines = [e for e in svg.iter() if e.tag.endswith("polyline")]
    assert len(lines) == 4, "u, activation, F_MT and its bound"
    u_line = [tuple(map(float, p.split(","))) for p in lines[0].get("points").split()]
    assert len(u_line) == result["nodes"]
    text = " ".join(e.text or "" for e in svg.iter() if e.tag.endswith("text"))
    assert "F_MT" in text and "activation" in text
    assert f"{100 * result['rebound_height_m']:.2f} cm" in text


def test_the_thesis_scenario_with_lift_off_reproduces_and_is_no_worse_than_full_excitation(
        binary, tmp_path, measured):
    done = study("--scenario", "thesis", *THESIS_LIFT_OFF, *SMALL, "--no-check",
                 "--out", str(tmp_path / "oc"))
    assert done.returncode == 0, done.stderr
    result = json.loads((tmp_path / "oc" / "optimum.json").read_text())
    assert result["ipopt_status"] == "Solve_Succeeded"
    _, cli = cli_dropjump(tmp_path / "cli", *THESIS_LIFT_OFF, "--excitation", result["excitation"])
    assert abs(cli["rebound_height_m"] - result["rebound_height_m"]) <= 1e-3
    assert abs(cli["contact_time_s"] - result["contact_time_s"]) <= 1e-3
    _, full = cli_dropjump(tmp_path / "full", *THESIS_LIFT_OFF, "--excitation", "0:1")
    assert cli["rebound_height_m"] >= full["rebound_height_m"] - 1e-4
    measured(f"thesis scenario with lift-off, N = 12: rebound "
             f"{100 * result['rebound_height_m']:.3f} cm, CLI {100 * cli['rebound_height_m']:.3f}"
             f" cm; full excitation from contact {100 * full['rebound_height_m']:.3f} cm")


def test_an_infeasible_problem_ends_with_ipopts_status_and_leaves_other_files(binary, tmp_path):
    """F_iso = 100 N cannot keep the heel up: IPOPT's status in optimum.json, a message,
    exit 1, and a file that was in --out before stays as it was."""
    out = tmp_path / "weak"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    done = study(*SMALL, "--set", "F_iso=100", "--max-iter", "600", "--out", str(out))
    assert done.returncode == 1, done.stderr
    result = json.loads((out / "optimum.json").read_text())
    assert result["success"] is False and result["ipopt_status"] not in oc.SUCCESS
    assert result["ipopt_status"] in done.stderr and "no optimum" in done.stderr
    assert (out / "notes.txt").read_text() == "mine"
    assert {p.name for p in out.iterdir()} <= {"notes.txt", *oc.FILES}


@pytest.mark.parametrize("args, named", [
    (["--nodes", "1"], "--nodes"),
    (["--substeps", "0"], "--substeps"),
    (["--set", "F_isometric=100"], "F_isometric"),
    (["--set", "F_iso=many"], "F_iso=many"),
    (["--set", "torqueModel=lagrange"], "torqueModel=lagrange"),
    (["--set", "muscle.theta1_start=1"], "theta1_start"),
    (["--set", "leg.F_MT=1"], "not a parameter"),
    (["--set", "F_iso"], "NAME=VALUE"),
    (["--guess", "0:2"], "--guess"),
    (["--scenario", "olympic"], "--scenario"),
    (["--local-workers", "0"], "--local-workers"),
])
def test_bad_arguments_are_refused_naming_them_before_anything_runs(args, named, tmp_path):
    done = study(*args, "--out", str(tmp_path / "x"))
    assert done.returncode == 2 and named in done.stderr, (args, done.stderr)
    assert not (tmp_path / "x").exists()


def test_forcing_fmu_derivatives_where_none_are_declared_is_refused(tmp_path):
    if all(oc.provides_directional_derivative(FMUS / f) for f in oc.COMPONENTS.values()):
        pytest.skip("both FMUs declare directional derivatives")
    done = study("--jacobian", "fmu", "--out", str(tmp_path / "x"))
    assert done.returncode == 2 and "providesDirectionalDerivative" in done.stderr


def test_a_multi_start_runs_its_starts_as_dask_tasks(binary, tmp_path):
    done = study("--nodes", "8", "--substeps", "4", "--starts", "2", "--local-workers", "2",
                 "--max-iter", "300", "--no-check", "--out", str(tmp_path / "ms"), timeout=600)
    result = json.loads((tmp_path / "ms" / "optimum.json").read_text())
    assert len(result["starts"]) == 2, result
    assert result["starts"][0]["initial_guess"] == scenario.EXCITATION["physical"]
    best = max((s for s in result["starts"] if s["ipopt_status"] in oc.SUCCESS),
               key=lambda s: s["rebound_height_m"])
    assert result["rebound_height_m"] == best["rebound_height_m"]
    assert done.returncode == 0, done.stderr


def test_the_centre_of_mass_velocity_from_e_pot_is_the_legs_own_at_lift_off(binary, tmp_path):
    """v_com = (dE_pot/dθ1) ω1 / (g M), which the problem's objective uses, equals the leg's
    own v_takeoff_com (Leg::vertical_velocities) at the lift-off state the CLI recorded."""
    import tempfile

    done, summary = cli_dropjump(tmp_path, "--scenario", "physical")
    assert summary["contact_time_s"] is not None, done.stderr
    record = np.genfromtxt(tmp_path / "dropjump.csv", delimiter=",", names=True)
    last = record[-1]
    assert last["liftOff"] == 1 and last["v_takeoff_com"] > 0.5
    with tempfile.TemporaryDirectory() as work:
        system = oc.System(oc.Config(fmus=FMUS, binary=BINARY), work)
        x = [last[n] if n in ("theta1", "omega1") else 0.0 for n in oc.STATES]
        v = float(system.v_com(x))
    # The record keeps 11 significant digits of θ1, ω1 and v_takeoff_com.
    assert v == pytest.approx(last["v_takeoff_com"], rel=1e-9)
    assert v * v / (2 * 9.81) == pytest.approx(summary["rebound_height_m"], rel=1e-8)


def test_fd_and_fmu_jacobians_are_what_they_say(tmp_path):
    """With FMUs that declare directional derivatives, --jacobian fmu gives the coupled
    right-hand side's Jacobian to 1e-6 of a central difference of our own, and --jacobian fd
    gives CasADi's finite differences: not the same numbers (CasADi would otherwise use the
    declared derivatives either way)."""
    import casadi

    if not all(oc.provides_directional_derivative(FMUS / f) for f in oc.COMPONENTS.values()):
        pytest.skip("the FMUs declare no directional derivatives")
    x = np.array([0.9, -3.0, 0.75, 0.4, 1.0])
    u = 0.5
    jac = {}
    for mode in ("fd", "fmu"):
        system = oc.System(oc.Config(fmus=FMUS, binary=BINARY, jacobian=mode), tmp_path / mode)
        dx, sig = system.rhs(x, u)
        jac[mode] = np.array(casadi.densify(system.rhs.jacobian()(x, u, dx, sig)[0]))
        if mode == "fmu":
            for j, step in enumerate(1e-6 * oc.STATE_SCALE):
                e = np.zeros(5)
                e[j] = step
                central = (np.array(system.rhs(x + e, u)[0]) - np.array(system.rhs(x - e, u)[0]))
                central = central.ravel() / (2 * step)
                assert np.allclose(jac["fmu"][:, j], central, rtol=1e-6, atol=1e-6), j
    assert not np.array_equal(jac["fd"], jac["fmu"])
