"""CasADi's Jacobian of each FMU's model-exchange right-hand side: with the FMU's directional
derivatives against CasADi's own finite differences, timed in the same run.

`casadi.DaeBuilder(name, unzipped_fmu)` reads the model description; `dae.create("f", ["x",
"u"], ["ode"], opts)` makes a function of the FMU's model exchange, and `f.jacobian()` its
Jacobian with respect to the states and inputs. With `uses_directional_derivatives` true CasADi
calls fmi2GetDirectionalDerivative / fmi3GetDirectionalDerivative, which it refuses to set up
("FMU does not provide support for analytic derivatives") unless the model description declares
them. Once declared, CasADi 3.8.2 uses them for f.jacobian() even with the option false, so its
own finite differences (FmuFunction's) are timed on a copy of the unzipped FMU whose description
declares no derivatives: the same binary.
Each row also gives the largest difference of the Jacobian to the exact one of the symbolic model
(tests/python/symbolic_models.py), relative to each row's largest entry: finite differences
show their truncation error there, the FMU's derivatives rounding.

    python benches/casadi_jacobian.py [--repeat 7] [--points 500] [--require-speedup 5]

prints, per FMU and standard, the time of one evaluation of the ode and of one Jacobian per
point of a map over --points states (median of --repeat runs) and the speed-up. It exits 1 where
a Jacobian fails, and with --require-speedup where the FMU provides derivatives and the
speed-up falls short (issue: at least 5×).
"""

import argparse
import statistics
import sys
import shutil
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import casadi
import fmpy
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "python"))
import symbolic_models as sm  # noqa: E402

FMUS = {("muscle", 2): REPO / "fmus" / "MusculotendonUnit.fmu",
        ("muscle", 3): REPO / "fmus" / "fmi3" / "MusculotendonUnit.fmu",
        ("leg", 2): REPO / "fmus" / "FootShank.fmu",
        ("leg", 3): REPO / "fmus" / "fmi3" / "FootShank.fmu"}
# A state and inputs inside each model's domain, the activations below their maximum 1 so that a
# central difference stays inside the declared range.
POINTS = {"muscle": ({"lambda_CE": 0.70, "activationState": 0.9, "W_CE": 1.0},
                     {"l_MT": 0.3028, "activation": 0.9, "excitation": 0.9}),
          "leg": ({"theta1": 1.2, "omega1": -2.0}, {"F_MT": 3000.0})}
SYMBOLIC = {"muscle": (sm.Muscle, sm.MUSCLE_STATES, sm.MUSCLE_INPUTS),
            "leg": (sm.Leg, sm.LEG_STATES, sm.LEG_INPUTS)}


def provides_directional_derivatives(unzipdir, fmi):
    """From the XML: fmpy 0.3.32 reads FMI 2.0's providesDirectionalDerivative but not FMI
    3.0's plural providesDirectionalDerivatives."""
    me = ET.parse(Path(unzipdir) / "modelDescription.xml").getroot().find("ModelExchange")
    name = "providesDirectionalDerivative" + ("" if fmi == 2 else "s")
    return me.get(name) in ("true", "1")


def exact_jacobian(model, dae):
    """The symbolic model's d ode/d(x, u) in CasADi's order of dae.x() and dae.u()."""
    cls, states, inputs = SYMBOLIC[model]
    x_values, u_values = POINTS[model]
    dode, _ = cls().jacobian([x_values[n] for n in states], [u_values[n] for n in inputs])
    knowns = list(states) + list(inputs)
    rows = [states.index(n) for n in dae.x()]
    J = np.zeros((len(dae.x()), len(dae.x()) + len(dae.u())))
    for j, name in enumerate(list(dae.x()) + list(dae.u())):
        if name in knowns:  # FMI 3.0's der(l_MT), der(F_MT): no equation uses them
            J[:, j] = dode[rows, knowns.index(name)]
    return J


def without_derivatives(unzipdir, fmi):
    """A copy of the unzipped FMU whose model description does not declare its directional (and
    adjoint) derivatives: the same binary, for CasADi's finite differences. CasADi 3.8.2 uses an
    FMU's declared derivatives for f.jacobian() even with uses_directional_derivatives false."""
    copy = Path(str(unzipdir) + "-fd")
    shutil.copytree(unzipdir, copy)
    xml = copy / "modelDescription.xml"
    text = xml.read_text()
    for name in ("providesDirectionalDerivative" + ("" if fmi == 2 else "s"),
                 "providesAdjointDerivatives"):
        text = text.replace(f'{name}="true"', f'{name}="false"')
    xml.write_text(text)
    return copy


def time_per_point(function, args, points, repeat):
    """Median over `repeat` runs of the time of `function` per point [s], evaluated by one call
    of function.map(points) at `points` states each moved by up to 1e-6 (relative) from the
    given one, so that no cache answers and Python's cost per call is shared by all points (as
    in a collocation NLP, where CasADi evaluates the FMU at every grid point in one call)."""
    x, *rest = args
    rng = np.random.default_rng(5)
    X = casadi.repmat(x, 1, points) * (1 + 1e-6 * rng.uniform(-1, 1, (x.shape[0], points)))
    mapped_args = [X] + [casadi.repmat(a, 1, points) for a in rest]
    mapped = function.map(points)
    mapped(*mapped_args)  # warm-up: CasADi instantiates the FMU at the first call
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        mapped(*mapped_args)
        runs.append((time.perf_counter() - start) / points)
    return statistics.median(runs)


def relative_error(J, exact):
    scale = np.maximum(np.max(np.abs(exact), axis=1, keepdims=True), 1e-300)
    return float(np.max(np.abs(J - exact) / scale))


def bench(model, fmi, path, workdir, points, repeat):
    unzipdir = fmpy.extract(str(path), unzipdir=str(workdir / f"{model}{fmi}"))
    row = {"fmu": f"{path.name} FMI {fmi}.0"}
    paths = {"fd": (without_derivatives(unzipdir, fmi), {"uses_directional_derivatives": False})}
    if provides_directional_derivatives(unzipdir, fmi):
        paths["ad"] = (unzipdir, {"uses_directional_derivatives": True})
    x_values, u_values = POINTS[model]
    for label, (directory, opts) in paths.items():
        dae = casadi.DaeBuilder(f"{model}{fmi}{label}", str(directory))
        x = casadi.DM([x_values[n] for n in dae.x()])
        u = casadi.DM([u_values.get(n, 0.0) for n in dae.u()])
        f = dae.create(f"f_{label}", ["x", "u"], ["ode"], opts)
        jac = f.jacobian()
        args = (x, u, casadi.DM.zeros(f.size_out(0)))
        try:
            J = np.hstack([np.array(block) for block in jac(*args)])
        except RuntimeError as error:  # CasADi says only "Evaluation failed"
            row[label], row[f"{label}_error"] = None, str(error).splitlines()[-1]
            continue
        row[label] = time_per_point(jac, args, points, repeat)
        row[f"{label}_error"] = relative_error(J, exact_jacobian(model, dae))
        if label == "fd":  # one evaluation of the ode, for scale
            row["ode"] = time_per_point(f, (x, u), points, repeat)
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--points", type=int, default=500)
    parser.add_argument("--require-speedup", type=float, default=None)
    args = parser.parse_args()
    assert args.repeat >= 5, "medians of at least 5 repetitions"
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for (model, fmi), path in FMUS.items():
            rows.append(bench(model, fmi, path, Path(tmp), args.points, args.repeat))
    print(f"CasADi {casadi.__version__}, Jacobian of each FMU's ode w.r.t. (x, u), per point of "
          f"one map over {args.points} points, median of {args.repeat} runs; error: "
          f"max |J - exact| / row's largest entry")
    print(f"{'FMU':34} {'ode':>9} {'finite differences':>24} {'FMU derivatives':>24} "
          f"{'speed-up':>9}")
    short = False
    failures = []
    for r in rows:
        cells = []
        for label in ("fd", "ad"):
            if label not in r:
                cells.append("not provided")
            elif r[label] is None:
                cells.append("failed")
                failures.append(f"{r['fmu']} ({label}): {r[label + '_error']}")
            else:
                cells.append(f"{r[label] * 1e6:8.1f} us (err {r[label + '_error']:.0e})")
        ratio = "-"
        if r.get("ad") and r.get("fd"):
            speedup = r["fd"] / r["ad"]
            ratio = f"{speedup:8.1f}x"
            short |= args.require_speedup is not None and speedup < args.require_speedup
        ode = f"{r['ode'] * 1e6:6.1f} us"
        print(f"{r['fmu']:34} {ode:>9} {cells[0]:>24} {cells[1]:>24} {ratio:>9}")
    for failure in failures:
        print("failed:", failure)
    if short:
        print(f"speed-up below {args.require_speedup}x")
    if short or failures:
        sys.exit(1)


if __name__ == "__main__":
    main()
