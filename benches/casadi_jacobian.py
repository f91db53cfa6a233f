"""CasADi's Jacobian of each FMU's model-exchange right-hand side: with the FMU's directional
derivatives against CasADi's own finite differences, timed in the same run.

`casadi.DaeBuilder(name, unzipped_fmu)` reads the model description; `dae.create("f", ["x",
"u"], ["ode"], opts)` makes a function of the FMU's model exchange, and `f.jacobian()` its
Jacobian with respect to the states and inputs. With `uses_directional_derivatives` false CasADi
perturbs the FMU (its FmuFunction's own finite differences); with it true CasADi calls
fmi2GetDirectionalDerivative / fmi3GetDirectionalDerivative, which it refuses to set up ("FMU
does not provide support for analytic derivatives") unless the model description declares them.
Each row also gives the largest difference of the Jacobian to the exact one of the symbolic model
(tests/python/symbolic_models.py), relative to each row's largest entry: finite differences
show their truncation error there, the FMU's derivatives rounding.

    python benches/casadi_jacobian.py [--repeat 7] [--calls 200] [--require-speedup 5]

prints, per FMU and standard, the median time per Jacobian over the repetitions (each the mean
of --calls calls after a warm-up) and the speed-up; with --require-speedup it exits 1 where the
FMU provides derivatives and the speed-up falls short (issue: at least 5×).
"""

import argparse
import statistics
import sys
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


def time_jacobian(jac, args, calls, repeat):
    """Median over `repeat` runs of the mean time of one Jacobian over `calls` calls [s]."""
    jac(*args)  # warm-up: CasADi instantiates the FMU at the first call
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(calls):
            jac(*args)
        runs.append((time.perf_counter() - start) / calls)
    return statistics.median(runs)


def relative_error(J, exact):
    scale = np.maximum(np.max(np.abs(exact), axis=1, keepdims=True), 1e-300)
    return float(np.max(np.abs(J - exact) / scale))


def bench(model, fmi, path, workdir, calls, repeat):
    unzipdir = fmpy.extract(str(path), unzipdir=str(workdir / f"{model}{fmi}"))
    dae = casadi.DaeBuilder(f"{model}{fmi}", str(unzipdir))
    x_values, u_values = POINTS[model]
    x = casadi.DM([x_values[n] for n in dae.x()])
    u = casadi.DM([u_values.get(n, 0.0) for n in dae.u()])
    exact = exact_jacobian(model, dae)
    row = {"fmu": f"{path.name} FMI {fmi}.0"}
    paths = {"fd": {"uses_directional_derivatives": False}}
    if provides_directional_derivatives(unzipdir, fmi):
        paths["ad"] = {"uses_directional_derivatives": True}
    for label, opts in paths.items():
        f = dae.create(f"f_{label}", ["x", "u"], ["ode"], opts)
        jac = f.jacobian()
        args = (x, u, casadi.DM.zeros(f.size_out(0)))
        J = np.hstack([np.array(block) for block in jac(*args)])
        row[label] = time_jacobian(jac, args, calls, repeat)
        row[f"{label}_error"] = relative_error(J, exact)
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--require-speedup", type=float, default=None)
    args = parser.parse_args()
    assert args.repeat >= 5, "medians of at least 5 repetitions"
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for (model, fmi), path in FMUS.items():
            rows.append(bench(model, fmi, path, Path(tmp), args.calls, args.repeat))
    print(f"CasADi {casadi.__version__}, Jacobian of each FMU's ode w.r.t. (x, u): median of "
          f"{args.repeat} runs of {args.calls} calls; error: max |J - exact| / row's largest entry")
    print(f"{'FMU':34} {'finite differences':>24} {'FMU derivatives':>24} {'speed-up':>9}")
    short = False
    for r in rows:
        fd = f"{r['fd'] * 1e6:8.1f} us (err {r['fd_error']:.0e})"
        if "ad" in r:
            ad = f"{r['ad'] * 1e6:8.1f} us (err {r['ad_error']:.0e})"
            speedup = r["fd"] / r["ad"]
            ratio = f"{speedup:8.1f}x"
            short |= args.require_speedup is not None and speedup < args.require_speedup
        else:
            ad, ratio = "not provided", "-"
        print(f"{r['fmu']:34} {fd:>24} {ad:>24} {ratio:>9}")
    if short:
        print(f"speed-up below {args.require_speedup}x")
        sys.exit(1)


if __name__ == "__main__":
    main()
