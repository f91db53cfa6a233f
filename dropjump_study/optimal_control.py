"""The drop jump's excitation by optimal control: direct collocation over both FMUs' model
exchange interfaces, imported into CasADi, solved with IPOPT.

    python -m dropjump_study optimal-control --scenario physical --nodes 50 --out out/oc

The system: FootShank (states theta1, omega1; input F_MT) and MusculotendonUnit (states
lambda_CE, activationState, W_CE; inputs l_MT and the excitation), coupled as the drop jump
couples them (the leg's l_MT into the muscle, the muscle's F_MT into the leg). Each FMU is a
CasADi function of its states and inputs (`casadi.DaeBuilder` over the unzipped FMU); the
problem evaluates the models only through them.

The control is the excitation u(t), linear between N nodes evenly spread over the contact
phase [0, t_f], in [0.01, 1]. The states are collocated by Hermite–Simpson (separated form;
Betts 2010, §4.6; Kelly 2017, SIAM Review 59:849–904) on `substeps` intervals per control
interval. Free t_f, ending at lift-off (GRF(t_f) = 0); path constraints footAngle ≥ 0 (with
a 0.01° margin), GRF ≥ 0, F_MT ≤ the scenario's peak force (6 kN per leg for `physical`) and,
for `physical`, the tendon strain ≤ 8 % and t_f inside the contact-time range, as
`dropjump-fmu optimize` constrains its schedules. Objective: the rebound height v²/(2g) of the
centre of mass's vertical take-off velocity, as the leg's `rebound_height` defines it, less an
optional small penalty on u's steps between nodes (`smoothing`).

The centre of mass: the leg has no continuous output of its vertical velocity, but its
potential energy `E_pot` is g · M · y_com (M the sum of its masses), so
v_com = (dE_pot/dθ1) · ω1 / (g M), with dE_pot/dθ1 the central difference of the FMU's
`E_pot` over ±1e-5 rad (E_pot is smooth in θ1: its error is below 1e-9 relative).

Start: the leg's states from its own initialization (theta1_start, v_knee_start), read
through fmpy; the muscle at its isometric start as the FMU places it, stated as constraints
on the FMU itself: activationState(0) = u(0), dλ_CE/dt(0) = 0 (v_CE = 0), W_CE(0) = 0.
"""

import csv
import io
import json
import math
import subprocess
import tempfile
import time
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import scenario as scenarios

STATES = ["theta1", "omega1", "lambda_CE", "activationState", "W_CE"]
# Typical magnitudes: the decision variables are the states divided by them.
STATE_SCALE = np.array([1.0, 10.0, 1.0, 1.0, 50.0])
# What the problem reads at each point, after the state derivatives.
SIGNALS = ["F_MT", "GRF", "footAngle", "epsilon_T", "l_MT", "E_pot"]
U_MIN, U_MAX = 0.01, 1.0
# The excitation's upper bound in the problem: a hair below 1, so that the activation, which
# follows it, never reaches the FMU's clamp at 1 (a kink, and a second active bound beside u's
# where the optimum is full excitation).
U_TOP = 1.0 - 1e-6
# The heel's margin [rad]: footAngle ≥ 0.01° at the collocation points, so that the
# co-simulation of the optimum, which differs from the collocation by 1e-5° or so and sees the
# foot between the points too, does not touch the ground (heel contact ends its run).
HEEL_MARGIN = math.radians(0.01)
THETA_STEP = 1e-5  # [rad], the central difference of E_pot
GRF_PROBE = 1000.0  # [N], the second F_MT the ground reaction is evaluated at
COMPONENTS = {"leg": "FootShank.fmu", "muscle": "MusculotendonUnit.fmu"}
# t_f's range [s] where the scenario states none: the thesis' jump lifts off after 0.065 s.
THESIS_CONTACT_TIME = (0.01, 1.0)
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


class BadSetting(ValueError):
    """A --set the FMUs do not have, or a value of the wrong type."""


@dataclass
class Config:
    fmus: Path
    binary: Path
    scenario: str = "physical"
    nodes: int = 50
    substeps: int = 2
    settings: list = field(default_factory=list)  # the user's --set, [(NAME, VALUE)]
    jacobian: str = "auto"  # auto | fmu | fd
    validate_derivatives: bool = False  # CasADi compares the FMU's with finite differences
    guess: str | None = None  # an excitation in --excitation form
    max_iter: int = 3000
    tol: float = 1e-8
    max_force: float | None = None  # None: the scenario's
    smoothing: float = 0.01  # weight [cm] of Σ (u_{i+1} − u_i)² in the objective
    verbose: bool = False


# --- parameters -----------------------------------------------------------------------------


def _variables(fmu):
    """{name: (causality, type, {enumeration item: value} or None)} of an FMI 2.0 FMU."""
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    enums = {}
    for t in root.iter("SimpleType"):
        e = t.find("Enumeration")
        if e is not None:
            enums[t.get("name")] = {i.get("name"): int(i.get("value")) for i in e.iter("Item")}
    out = {}
    for v in root.iter("ScalarVariable"):
        typed = next(iter(v))
        items = enums.get(typed.get("declaredType")) if typed.tag == "Enumeration" else None
        out[v.get("name")] = (v.get("causality"), typed.tag, items)
    return out


def provides_directional_derivative(fmu):
    """Whether the FMI 2.0 FMU's model exchange declares fmi2GetDirectionalDerivative."""
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    me = root.find("ModelExchange")
    return me is not None and me.get("providesDirectionalDerivative") == "true"


def resolve(fmus, settings):
    """{"leg": {name: value}, "muscle": {name: value}} of [(NAME, VALUE)] as --set takes them
    (plain where one FMU has the name, else leg.NAME / muscle.NAME), values typed as the FMU
    declares them; later settings win. BadSetting names what is wrong."""
    variables = {c: _variables(Path(fmus) / f) for c, f in COMPONENTS.items()}
    out = {c: {} for c in COMPONENTS}
    for name, text in settings:
        owner, _, plain = name.rpartition(".")
        if owner:
            if owner not in variables:
                raise BadSetting(f"--set {name}={text}: {owner!r} is neither leg nor muscle")
            owners = [owner] if plain in variables[owner] else []
        else:
            owners = [c for c in COMPONENTS if plain in variables[c]]
        if not owners:
            raise BadSetting(f"--set {name}={text}: no parameter {plain!r} in "
                             + (COMPONENTS[owner] if owner else "either FMU"))
        if len(owners) > 1:
            raise BadSetting(f"--set {name}={text}: both FMUs have {plain!r}: say leg.{plain} "
                             f"or muscle.{plain}")
        causality, kind, items = variables[owners[0]][plain]
        if causality != "parameter":
            raise BadSetting(f"--set {name}={text}: {plain!r} is not a parameter ({causality})")
        try:
            if kind == "Real":
                value = float(text)
                if not math.isfinite(value):
                    raise ValueError
            elif kind == "Boolean":
                value = {"true": True, "1": True, "false": False, "0": False}[text.lower()]
            elif kind == "Enumeration":
                value = items[text] if text in items else int(text)
                if value not in items.values():
                    raise ValueError
            else:
                value = int(text)
        except (ValueError, KeyError):
            expected = (f"one of {', '.join(items)}" if items else kind)
            raise BadSetting(f"--set {name}={text}: not a valid value ({expected})") from None
        out[owners[0]][plain] = value
    return out


def check_jacobian_choice(config):
    """{"leg": bool, "muscle": bool}: whether CasADi uses the FMU's directional derivatives
    (else its own finite differences), by --jacobian; BadSetting for `fmu` where an FMU
    declares none."""
    declared = {c: provides_directional_derivative(Path(config.fmus) / f)
                for c, f in COMPONENTS.items()}
    if config.jacobian == "auto":
        return declared
    use = {c: config.jacobian == "fmu" for c in COMPONENTS}
    for c in COMPONENTS:
        if use[c] and not declared[c]:
            raise BadSetting(f"--jacobian fmu: {COMPONENTS[c]} declares no "
                             "providesDirectionalDerivative (its ModelExchange element)")
    return use


def run_settings(config):
    """Every setting of a run, in the CLI's order: the scenario's, the muscle's activation
    dynamics on (an excitation drives the muscle only through them), then the user's."""
    return [*scenarios.settings(config.scenario), ("muscle.activationDynamics", "true"),
            *config.settings]


# --- the FMUs as CasADi functions ------------------------------------------------------------


class System:
    """Both FMUs loaded into CasADi, with the scenario's parameters, and the coupled system's
    right-hand side `rhs(x[5], u) -> (dx/dt[5], signals[6])`."""

    def __init__(self, config, workdir):
        import casadi
        import fmpy

        self.config = config
        params = resolve(config.fmus, run_settings(config))
        self.params = params
        use = check_jacobian_choice(config)
        self.jacobians = {c: "FMU directional derivatives" if use[c] else
                          "CasADi finite differences" for c in COMPONENTS}
        dirs = {c: str(fmpy.extract(str(Path(config.fmus) / f), unzipdir=str(Path(workdir) / c)))
                for c, f in COMPONENTS.items()}
        self.dirs = dirs
        # CasADi 3.8.2 takes an FMU's directional derivatives wherever the model description
        # declares them, `uses_directional_derivatives` False or not (its Jacobian function is
        # built without that option), so its finite differences are forced by the declaration.
        for c in COMPONENTS:
            if not use[c]:
                md = Path(dirs[c]) / "modelDescription.xml"
                md.write_text(md.read_text().replace('providesDirectionalDerivative="true"',
                                                     'providesDirectionalDerivative="false"'))
        leg = casadi.DaeBuilder("leg", dirs["leg"])
        muscle = casadi.DaeBuilder("muscle", dirs["muscle"])
        leg.set_causality("liftOff", "local")  # a Boolean CasADi would read as a Real
        # The leg's take-off outputs are discrete (set at lift-off): not functions the problem
        # differentiates, so not among CasADi's outputs either.
        for name in ("v_takeoff", "v_takeoff_com", "rebound_height"):
            leg.set_causality(name, "local")
        for dae, c in ((leg, "leg"), (muscle, "muscle")):
            for name, value in params[c].items():
                dae.set(name, value)
        # Without the FMU's derivatives, CasADi's FmuFunction takes its own finite differences.
        opts = {c: {"uses_directional_derivatives": use[c],
                    "validate_forward": bool(use[c] and config.validate_derivatives)}
                for c in COMPONENTS}
        self.leg_ode = leg.create("leg_ode", ["x", "u"], ["ode"], opts["leg"])
        self.leg_out = leg.create("leg_y", ["x", "u"], ["y"], opts["leg"])
        self.muscle_f = muscle.create("muscle", ["x", "u"], ["ode", "y"], opts["muscle"])
        self.leg_x, self.leg_u, self.leg_y = leg.x(), leg.u(), leg.y()
        self.muscle_x, self.muscle_u, self.muscle_y = muscle.x(), muscle.u(), muscle.y()
        assert sorted(self.leg_x + self.muscle_x) == sorted(STATES), (self.leg_x, self.muscle_x)
        self.g = float(leg.get("g"))
        self.mass = sum(float(leg.get(m)) for m in ("m_foot", "m_shank", "m_thigh", "m_HAT"))
        self.x0_leg = self._leg_start(dirs["leg"], params["leg"])
        self._build(casadi)

    def _leg_start(self, unzipdir, params):
        """theta1, omega1 as the leg's model exchange initializes them from its parameters."""
        import fmpy
        from fmpy.fmi2 import FMU2Model

        md = fmpy.read_model_description(unzipdir)
        vr = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
        m = FMU2Model(guid=md.guid, modelIdentifier=md.modelExchange.modelIdentifier,
                      unzipDirectory=unzipdir, instanceName="start")
        m.instantiate(loggingOn=False)
        try:
            m.setupExperiment(startTime=0.0)
            for name, value in params.items():
                ref, kind = vr[name]
                if kind == "Real":
                    m.setReal([ref], [value])
                elif kind == "Boolean":
                    m.setBoolean([ref], [value])
                else:
                    m.setInteger([ref], [value])
            m.enterInitializationMode()
            m.exitInitializationMode()
            values = dict(zip(["theta1", "omega1"],
                              m.getReal([vr["theta1"][0], vr["omega1"][0]])))
            m.terminate()
        finally:
            m.freeInstance()
        return values

    def _build(self, casadi):
        x = casadi.MX.sym("x", len(STATES))
        u = casadi.MX.sym("u")
        at = {name: x[i] for i, name in enumerate(STATES)}
        xl = casadi.vertcat(*[at[n] for n in self.leg_x])
        xm = casadi.vertcat(*[at[n] for n in self.muscle_x])
        y_leg = lambda f: dict(zip(self.leg_y, casadi.vertsplit(self.leg_out(xl, f))))  # noqa: E731
        # l_MT, footAngle and E_pot are functions of θ1 alone, so any F_MT gives them.
        free = y_leg(0.0)
        l_mt = free["l_MT"]
        # The interpolated u can exceed 1 by rounding (1 + 2e-12), which the FMU refuses.
        u_in = casadi.fmin(u, U_MAX)
        inputs = {"l_MT": l_mt, "activation": u_in, "excitation": u_in}
        ode_m, y_m = self.muscle_f(xm, casadi.vertcat(*[inputs[n] for n in self.muscle_u]))
        ym = dict(zip(self.muscle_y, casadi.vertsplit(y_m)))
        force = ym["F_MT"]
        ode_l = self.leg_ode(xl, force)
        # The ground reaction is affine in F_MT (θ̈1 is, and GRF is linear in θ̈1). It is
        # evaluated at F_MT = 0 and 1 kN and interpolated, so that its derivative in F_MT does
        # not rest on FootShank's ModelStructure: CasADi takes the declared dependencies as the
        # Jacobian's sparsity, and a list without F_MT (right at a co-simulation communication
        # point, not in model exchange) makes ∂GRF/∂F_MT a structural 0.
        grf = free["GRF"] + force / GRF_PROBE * (y_leg(GRF_PROBE)["GRF"] - free["GRF"])
        dx = dict(zip(self.leg_x, casadi.vertsplit(ode_l)))
        dx.update(zip(self.muscle_x, casadi.vertsplit(ode_m)))
        signals = {"F_MT": force, "GRF": grf, "footAngle": free["footAngle"],
                   "epsilon_T": ym["epsilon_T"], "l_MT": l_mt, "E_pot": free["E_pot"]}
        self.rhs = casadi.Function("rhs", [x, u],
                                   [casadi.vertcat(*[dx[n] for n in STATES]),
                                    casadi.vertcat(*[signals[n] for n in SIGNALS])],
                                   ["x", "u"], ["dx", "signals"])
        # The centre of mass's vertical velocity from E_pot = g M y_com.
        up = self.leg_out(casadi.vertcat(at["theta1"] + THETA_STEP, at["omega1"]), 0.0)
        down = self.leg_out(casadi.vertcat(at["theta1"] - THETA_STEP, at["omega1"]), 0.0)
        e_pot = self.leg_y.index("E_pot")
        slope = (up[e_pot] - down[e_pot]) / (2 * THETA_STEP) / (self.g * self.mass)
        self.v_com = casadi.Function("v_com", [x], [slope * at["omega1"]])


# --- the initial guess -----------------------------------------------------------------------


def cli_run(config, excitation, out, extra=()):
    """`dropjump-fmu dropjump` of this scenario, settings and excitation into `out`: (its
    summary or None, its record as {column: array} or None, the completed process)."""
    args = [str(config.binary), "dropjump", "--fmus", str(config.fmus), "--out", str(out),
            "--scenario", config.scenario, "--excitation", excitation, *extra]
    # Past the longest contact the problem allows (the physical scenario's 0.5 s already is).
    if bounds(config)[0][1] >= scenarios.DURATION.get(config.scenario, 0.0):
        args += ["--duration", repr(bounds(config)[0][1] + 0.05)]
    for name, value in config.settings:
        args += ["--set", f"{name}={value}"]
    done = subprocess.run(args, capture_output=True, text=True)
    summary = record = None
    if (Path(out) / "summary.json").is_file():
        summary = json.loads((Path(out) / "summary.json").read_text())
    if (Path(out) / "dropjump.csv").is_file():
        data = np.genfromtxt(Path(out) / "dropjump.csv", delimiter=",", names=True)
        record = {n: np.asarray(data[n]) for n in data.dtype.names}
    return summary, record, done


def default_guess(scenario):
    return scenarios.EXCITATION.get(scenario) or "0:1"


def bounds(config):
    """(t_f range, the peak force bound or None, the tendon strain bound or None)."""
    ranges = scenarios.RANGES.get(config.scenario)
    force = config.max_force
    if ranges:
        return (ranges["contact_time"], force if force is not None else ranges["peak_force"][1],
                ranges["max_tendon_strain"])
    return THESIS_CONTACT_TIME, force, None


# --- the problem -----------------------------------------------------------------------------


def solve(config, guess=None, system=None):
    """One collocation solve from the excitation `guess` (--excitation form; default: the
    scenario's). Returns a JSON-able dict: status, iterations, times, the optimum."""
    import casadi

    guess = guess or config.guess or default_guess(config.scenario)
    with tempfile.TemporaryDirectory(prefix="optimal-control-") as work:
        if system is None:
            system = System(config, work)
        summary, record, _ = cli_run(config, guess, Path(work) / "guess")
        return _solve(casadi, config, system, guess, summary, record)


def _interp_matrix(src, dst):
    """The matrix A with A @ values(src) = the linear interpolation at dst."""
    a = np.zeros((len(dst), len(src)))
    for i, t in enumerate(dst):
        j = min(max(np.searchsorted(src, t, side="right") - 1, 0), len(src) - 2)
        w = (t - src[j]) / (src[j + 1] - src[j])
        a[i, j], a[i, j + 1] = 1 - w, w
    return a


def _solve(casadi, config, system, guess, summary, record):
    n, m = config.nodes, config.substeps
    k = (n - 1) * m  # collocation intervals
    tau_nodes = np.linspace(0.0, 1.0, n)
    tau_mesh = np.linspace(0.0, 1.0, k + 1)
    tau_mid = (tau_mesh[:-1] + tau_mesh[1:]) / 2
    tf_range, max_force, max_strain = bounds(config)

    opti = casadi.Opti()
    z = opti.variable(len(STATES), k + 1)  # scaled states at the mesh points
    zc = opti.variable(len(STATES), k)  # and at the interval midpoints
    u = opti.variable(n)  # the excitation at the control nodes
    tf = opti.variable()
    scale = casadi.DM(STATE_SCALE)
    x = casadi.repmat(scale, 1, k + 1) * z
    xc = casadi.repmat(scale, 1, k) * zc
    # Sparse, so that each point's u depends on its two nodes only (a dense matrix would make
    # every point depend on every node, and the Jacobian's colouring N times as costly).
    u_mesh = casadi.sparsify(casadi.DM(_interp_matrix(tau_nodes, tau_mesh))) @ u
    u_mid = casadi.sparsify(casadi.DM(_interp_matrix(tau_nodes, tau_mid))) @ u

    rhs = system.rhs.map(2 * k + 1)
    dx_all, sig_all = rhs(casadi.horzcat(x, xc), casadi.horzcat(u_mesh.T, u_mid.T))
    f, fc = dx_all[:, :k + 1], dx_all[:, k + 1:]
    h = tf / k
    # Hermite–Simpson, separated: the midpoint interpolates, Simpson's rule integrates.
    for name, residual in (
        ("midpoint", xc - (x[:, :-1] + x[:, 1:]) / 2 - h / 8 * (f[:, :-1] - f[:, 1:])),
        ("interval", x[:, 1:] - x[:, :-1] - h / 6 * (f[:, :-1] + 4 * fc + f[:, 1:])),
    ):
        opti.subject_to(casadi.vec(residual / casadi.repmat(scale, 1, k)) == 0)

    sig = {s: sig_all[i, :] for i, s in enumerate(SIGNALS)}
    # Start: the leg's initialization; the muscle at its isometric start for u(0).
    i = {s: j for j, s in enumerate(STATES)}
    opti.subject_to(x[i["theta1"], 0] == system.x0_leg["theta1"])
    opti.subject_to(x[i["omega1"], 0] == system.x0_leg["omega1"])
    opti.subject_to(x[i["activationState"], 0] == u[0])
    opti.subject_to(x[i["W_CE"], 0] == 0)
    opti.subject_to(f[i["lambda_CE"], 0] == 0)
    # Path constraints at every point; lift-off at t_f.
    opti.subject_to(sig["footAngle"] >= HEEL_MARGIN)
    opti.subject_to(sig["GRF"][:k] / 1000 >= 0)
    opti.subject_to(sig["GRF"][k + 1:] / 1000 >= 0)
    opti.subject_to(sig["GRF"][k] / 1000 == 0)
    if max_force is not None:
        opti.subject_to(sig["F_MT"] / 1000 <= max_force / 1000)
    if max_strain is not None:
        opti.subject_to(sig["epsilon_T"] <= max_strain)
    opti.subject_to(opti.bounded(U_MIN, u, U_TOP))
    # The activation stays in [0.01, 1] with u there; the FMU clamps it (a kink at 1, where the
    # optimum drives it), so the iterates are kept inside too.
    for var in (z, zc):
        opti.subject_to(opti.bounded(U_MIN, var[i["activationState"], :], U_MAX))
    opti.subject_to(opti.bounded(tf_range[0], tf, tf_range[1]))
    v_com = system.v_com(x[:, k])
    opti.subject_to(v_com >= 0)
    height = v_com ** 2 / (2 * system.g)
    # In cm, less an optional penalty on the excitation's steps between nodes: the rebound
    # hardly depends on u's fast wiggles, which the 10 ms activation filters out.
    opti.minimize(-100 * height + config.smoothing * casadi.sumsqr(casadi.diff(u)))

    # The initial guess: the CLI's run of the guess schedule.
    points = scenarios.parse_schedule(guess)
    if summary and summary.get("contact_time_s"):
        tf0 = summary["contact_time_s"]
    elif record is not None:
        tf0 = float(record["time"][-1])
    else:
        tf0 = sum(tf_range) / 2
    tf0 = min(max(tf0, tf_range[0]), tf_range[1])
    opti.set_initial(tf, tf0)
    ts, tu = np.array([p[0] for p in points]), np.array([p[1] for p in points])
    opti.set_initial(u, np.clip(np.interp(tau_nodes * tf0, ts, tu), U_MIN, U_TOP))
    if record is not None:
        columns = {"theta1": "theta1", "omega1": "omega1", "lambda_CE": "lambda_CE",
                   "activationState": "alpha", "W_CE": "W_CE"}
        t_rec = record["time"]
        for grid, var in ((tau_mesh, z), (tau_mid, zc)):
            values = np.vstack([np.interp(grid * tf0, t_rec, record[columns[s]])
                                for s in STATES]) / STATE_SCALE[:, None]
            opti.set_initial(var, values)
    else:
        start = [system.x0_leg["theta1"], system.x0_leg["omega1"], 0.7, tu[0], 0.0]
        opti.set_initial(z, np.tile(np.array(start)[:, None] / STATE_SCALE[:, None], k + 1))
        opti.set_initial(zc, np.tile(np.array(start)[:, None] / STATE_SCALE[:, None], k))

    opts = {"ipopt.hessian_approximation": "limited-memory", "ipopt.max_iter": config.max_iter,
            "ipopt.tol": config.tol, "ipopt.print_level": 5 if config.verbose else 0,
            "print_time": False, "ipopt.sb": "yes",
            # Bounds on single variables go to IPOPT as bounds, which no iterate leaves.
            "detect_simple_bounds": True,
            # Iterates strictly inside the bounds: the FMUs refuse an excitation above 1.
            "ipopt.bound_relax_factor": 0.0}
    opti.solver("ipopt", opts)
    started = time.perf_counter()
    try:
        sol = opti.solve()
        value = sol.value
    except RuntimeError:
        value = opti.debug.value
    elapsed = time.perf_counter() - started
    stats = opti.stats()

    tf_v = float(value(tf))
    u_v = np.atleast_1d(np.array(value(u))).ravel()
    x_v = np.array(value(x))
    xc_v = np.array(value(xc))
    sig_v = np.array(value(sig_all))
    v = float(value(v_com))
    nodes_t = tau_nodes * tf_v
    # Every point in time order: mesh point, midpoint, mesh point, ...
    order = np.argsort(np.concatenate([tau_mesh, tau_mid]), kind="stable")
    t_all = np.concatenate([tau_mesh, tau_mid])[order] * tf_v
    states_all = np.hstack([x_v, xc_v])[:, order]
    u_all = np.concatenate([np.array(value(u_mesh)).ravel(),
                            np.array(value(u_mid)).ravel()])[order]
    status = stats["return_status"]
    return {
        "success": status in SUCCESS,
        "ipopt_status": status,
        "iterations": int(stats["iter_count"]),
        "solve_time_s": elapsed,
        "excitation": scenarios.format_schedule(zip(nodes_t.tolist(), u_v.tolist())),
        "rebound_height_m": v * v / (2 * system.g) if v > 0 else 0.0,
        "v_takeoff_com_m_s": v,
        "contact_time_s": tf_v,
        "peak_F_MT_N": float(sig_v[SIGNALS.index("F_MT")].max()),
        "lowest_foot_deg": math.degrees(float(sig_v[SIGNALS.index("footAngle")].min())),
        "GRF_at_liftoff_N": float(sig_v[SIGNALS.index("GRF"), k]),
        "scenario": config.scenario,
        "settings": [f"{a}={b}" for a, b in config.settings],
        "nodes": n,
        "smoothing": config.smoothing,
        "substeps": m,
        "collocation": "Hermite-Simpson (separated)",
        "jacobians": system.jacobians,
        "initial_guess": guess,
        "constraints": {"contact_time_s": list(tf_range), "max_F_MT_N": max_force,
                        "max_tendon_strain": max_strain, "min_footAngle_rad": HEEL_MARGIN,
                        "min_GRF_N": 0.0},
        "trajectory": {
            "time": t_all.tolist(), "u": u_all.tolist(),
            **{s: states_all[j].tolist() for j, s in enumerate(STATES)},
            **{s: sig_v[j, order].tolist() for j, s in enumerate(SIGNALS)},
        },
    }


# --- writing ---------------------------------------------------------------------------------

FILES = ("optimum.json", "controls.csv", "trajectory.csv", "optimum.svg", "optimum.png")


def write(result, out, check=None):
    """optimum.json, controls.csv (the excitation's nodes), trajectory.csv (every collocation
    point), the figure optimum.svg and, where matplotlib is installed, optimum.png into
    `out`; nothing else there is touched. Whether the PNG was drawn."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    traj = result["trajectory"]
    summary = {k: v for k, v in result.items() if k != "trajectory"}
    if check is not None:
        summary["cli_check"] = check
    (out / "optimum.json").write_text(json.dumps(summary, indent=2) + "\n")
    text = io.StringIO()
    w = csv.writer(text, lineterminator="\n")
    w.writerow(["time", "u"])
    for item in result["excitation"].split(","):
        w.writerow(item.split(":"))
    (out / "controls.csv").write_text(text.getvalue())
    text = io.StringIO()
    w = csv.writer(text, lineterminator="\n")
    names = ["time", "u", *STATES, *SIGNALS]
    w.writerow(names)
    for row in zip(*(traj[n] for n in names)):
        w.writerow([repr(float(v)) for v in row])
    (out / "trajectory.csv").write_text(text.getvalue())
    (out / "optimum.svg").write_text(svg_figure(result))
    return _figure(result, out / "optimum.png")


def _title(result):
    state = "" if result["success"] else f" (NOT optimal: {result['ipopt_status']})"
    return (f"Optimal excitation, {result['scenario']} scenario, N = {result['nodes']}: rebound "
            f"{result['rebound_height_m'] * 100:.2f} cm, contact {result['contact_time_s']:.4f} s"
            f"{state}")


def svg_figure(result):
    """The figure of u(t), the activation and F_MT as SVG text: two panels over the contact
    time, with axes, ticks and labels (no plotting package needed)."""
    from xml.sax.saxutils import escape

    traj = result["trajectory"]
    t = np.array(traj["time"]) * 1000
    nodes = [tuple(map(float, p.split(":"))) for p in result["excitation"].split(",")]
    force = np.array(traj["F_MT"]) / 1000
    bound = result["constraints"]["max_F_MT_N"]
    width, height, left, right = 720, 560, 70, 20
    t_max = max(t[-1], 1e-9)
    f_max = max(force.max(), (bound or 0) / 1000) * 1.1 or 1.0
    panels = [(50, 270, 0.0, 1.05, "excitation, activation [1]"),
              (310, 510, 0.0, f_max, "F_MT, one leg [kN]")]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'font-family="DejaVu Sans, sans-serif" font-size="12">',
           f'<rect width="{width}" height="{height}" fill="white"/>',
           f'<text x="{width / 2}" y="25" text-anchor="middle" font-size="13">'
           f'{escape(_title(result))}</text>']

    def xy(panel, x, y):
        top, bottom, lo, hi, _ = panel
        px = left + (x / t_max) * (width - left - right)
        py = bottom - (y - lo) / (hi - lo) * (bottom - top)
        return f"{px:.2f},{py:.2f}"

    def line(panel, xs, ys, colour, dash=""):
        points = " ".join(xy(panel, x, y) for x, y in zip(xs, ys))
        style = f' stroke-dasharray="{dash}"' if dash else ""
        out.append(f'<polyline points="{points}" fill="none" stroke="{colour}" '
                   f'stroke-width="1.5"{style}/>')

    for panel in panels:
        top, bottom, lo, hi, label = panel
        out.append(f'<rect x="{left}" y="{top}" width="{width - left - right}" '
                   f'height="{bottom - top}" fill="none" stroke="black"/>')
        out.append(f'<text transform="translate(18,{(top + bottom) / 2}) rotate(-90)" '
                   f'text-anchor="middle">{escape(label)}</text>')
        for y in np.linspace(lo, hi, 6):
            px, py = xy(panel, 0, y).split(",")
            out.append(f'<text x="{float(px) - 6}" y="{float(py) + 4}" '
                       f'text-anchor="end">{y:.2g}</text>')
        for x in np.linspace(0, t_max, 6):
            px, py = xy(panel, x, lo).split(",")
            out.append(f'<line x1="{px}" y1="{py}" x2="{px}" y2="{float(py) + 4}" '
                       f'stroke="black"/>')
            out.append(f'<text x="{px}" y="{float(py) + 17}" text-anchor="middle">'
                       f'{x:.0f}</text>')
    line(panels[0], [p[0] * 1000 for p in nodes], [p[1] for p in nodes], "#1f77b4")
    line(panels[0], t, traj["activationState"], "#ff7f0e")
    line(panels[1], t, force, "#d62728")
    if bound:
        line(panels[1], [0, t_max], [bound / 1000] * 2, "grey", "5,4")
    for i, (text, colour) in enumerate([("excitation u (nodes)", "#1f77b4"),
                                        ("activation", "#ff7f0e")]):
        out.append(f'<text x="{left + 10}" y="{68 + 16 * i}" fill="{colour}">{text}</text>')
    out.append(f'<text x="{left + 10}" y="328" fill="#d62728">F_MT'
               + (' (dashed: the bound)' if bound else '') + '</text>')
    out.append(f'<text x="{left + (width - left - right) / 2}" y="545" '
               f'text-anchor="middle">time from contact [ms]</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def _figure(result, path):
    try:
        import matplotlib
    except ImportError:
        return False
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    traj = result["trajectory"]
    t = np.array(traj["time"]) * 1000
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    nodes = [tuple(map(float, p.split(":"))) for p in result["excitation"].split(",")]
    a.plot([p[0] * 1000 for p in nodes], [p[1] for p in nodes], "o-", ms=3,
           label="excitation u")
    a.plot(t, traj["activationState"], label="activation")
    a.set_ylabel("[1]")
    a.set_ylim(0, 1.05)
    a.legend(loc="best")
    b.plot(t, np.array(traj["F_MT"]) / 1000, color="C3", label="F_MT (one leg)")
    if result["constraints"]["max_F_MT_N"]:
        b.axhline(result["constraints"]["max_F_MT_N"] / 1000, color="grey", ls="--", lw=0.8,
                  label="bound")
    b.set_ylabel("F_MT [kN]")
    b.set_xlabel("time from contact [ms]")
    b.legend(loc="best")
    a.set_title(_title(result), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def check(config, result):
    """The optimum run through `dropjump-fmu dropjump` (co-simulation, h = 1e-4 s): its
    rebound height and contact time and their differences to the collocation's."""
    with tempfile.TemporaryDirectory(prefix="optimal-control-check-") as out:
        summary, _, done = cli_run(config, result["excitation"], out)
    if summary is None:
        return {"error": done.stderr.strip().splitlines()[-1:] or [f"exit {done.returncode}"]}
    h, tc = summary.get("rebound_height_m"), summary.get("contact_time_s")
    return {"rebound_height_m": h, "contact_time_s": tc, "peak_F_MT_N": summary["peak_F_MT_N"],
            "lowest_foot_deg": summary["lowest_foot_deg"], "stopped": summary["stopped"],
            "rebound_difference_m": None if h is None else h - result["rebound_height_m"],
            "contact_time_difference_s": None if tc is None else tc - result["contact_time_s"]}


def random_guesses(count, seed):
    """`count` excitations of optimize's form (u_pre, onset in [0, 0.15] s, u_stim after 5 ms),
    uniformly drawn: the starts of a multi-start after the first."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        pre, on, stim = rng.uniform(U_MIN, U_MAX), rng.uniform(0.0, 0.15), rng.uniform(U_MIN, U_MAX)
        on = max(on, 1e-9)
        out.append(scenarios.format_schedule([(0.0, pre), (on, pre), (on + 0.005, stim)]))
    return out


def solve_task(config, guess):
    """One start as a Dask task (or a plain call): the result without raising."""
    try:
        return solve(config, guess)
    except Exception as e:  # a start that cannot even be set up is a result too
        return {"success": False, "ipopt_status": f"error: {e}", "initial_guess": guess}


def best(results):
    """The successful result with the highest rebound, else the first."""
    ok = [r for r in results if r.get("success")]
    return max(ok, key=lambda r: r["rebound_height_m"]) if ok else results[0]


