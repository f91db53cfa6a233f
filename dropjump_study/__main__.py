"""python -m dropjump_study sensitivity (--local-workers N | --scheduler ADDRESS) --out DIR
python -m dropjump_study optimal-control [--scenario physical|thesis] [--nodes N] --out DIR"""

import argparse
import json
import sys
import time
from pathlib import Path

from . import cluster

REPO = Path(__file__).resolve().parents[1]


def _common(s):
    s.add_argument("--binary", type=Path, default=REPO / "target/release/dropjump-fmu")
    s.add_argument("--fmus", type=Path, default=REPO / "fmus")
    s.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter, as dropjump --set takes it")


def _check_paths(p, a):
    for path, what in [(a.binary, "the dropjump-fmu binary (cargo build --release)"),
                       (a.fmus / "FootShank.fmu", "the FMUs (cargo run --release -- package)")]:
        if not path.exists():
            p.error(f"{path} does not exist: {what}")


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m dropjump_study",
                                description="The drop-jump studies in Python: sensitivity as "
                                            "Dask tasks, optimal control with CasADi/IPOPT.")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("sensitivity", help="every physical parameter of both FMUs ±10 %%")
    cluster.add_arguments(s, required=True)
    s.add_argument("--out", type=Path, required=True, help="folder for sensitivity.csv")
    s.add_argument("--fraction", type=float, default=0.1)
    s.add_argument("--duration", type=float, help="simulated time [s] of each run")
    _common(s)

    o = sub.add_parser("optimal-control",
                       help="the excitation u(t) that maximises the rebound, by direct "
                            "collocation over both FMUs (CasADi, IPOPT); docs/optimal-control.md")
    o.add_argument("--scenario", choices=["physical", "thesis"], default="physical")
    o.add_argument("--nodes", type=int, default=50, metavar="N",
                   help="nodes of the piecewise linear excitation (default 50)")
    o.add_argument("--substeps", type=int, default=2, metavar="M",
                   help="collocation intervals per control interval (default 2)")
    o.add_argument("--guess", metavar="T:U,...",
                   help="the initial guess's excitation (default: the scenario's, "
                        "0:0.3,0.12:0.3,0.125:1 for physical, 0:1 for thesis)")
    o.add_argument("--jacobian", choices=["auto", "fmu", "fd"], default="auto",
                   help="the FMUs' Jacobians: their directional derivatives (fmu), CasADi's "
                        "finite differences (fd), or fmu where the model description declares "
                        "providesDirectionalDerivative (auto, the default)")
    o.add_argument("--validate-derivatives", action="store_true",
                   help="CasADi compares the FMUs' directional derivatives with its finite "
                        "differences (validate_forward; with fmu Jacobians)")
    o.add_argument("--smoothing", type=float, default=0.01, metavar="W",
                   help="subtract W · Σ (u[i+1] - u[i])² [cm] from the rebound in the objective "
                        "(default 0.01; 0: the rebound alone)")
    o.add_argument("--max-force", type=float, metavar="N",
                   help="bound on F_MT per leg [N] (default: the scenario's, 6000 for physical; "
                        "none for thesis)")
    o.add_argument("--starts", type=int, default=1, metavar="K",
                   help="multi-start: the guess and K-1 random schedules of optimize's form; "
                        "as Dask tasks with --local-workers/--scheduler, else one after another")
    o.add_argument("--seed", type=int, default=1, help="seed of the random starts")
    cluster.add_arguments(o, required=False)
    o.add_argument("--max-iter", type=int, default=3000, help="IPOPT's max_iter")
    o.add_argument("--tol", type=float, default=1e-6, help="IPOPT's tol")
    o.add_argument("--no-check", action="store_true",
                   help="skip the run of the optimum through dropjump-fmu dropjump")
    o.add_argument("--verbose", action="store_true", help="IPOPT's iteration log")
    o.add_argument("--out", type=Path, required=True,
                   help="folder for optimum.json, controls.csv, trajectory.csv, optimum.png")
    _common(o)

    a = p.parse_args(argv)
    cluster.check_arguments(p, a)
    _check_paths(p, a)
    if a.command == "sensitivity":
        return sensitivity(p, a)
    return optimal_control(o, a)


def sensitivity(p, a):
    from .sensitivity import study, to_csv

    if not 0.0 < a.fraction < 1.0:
        p.error(f"--fraction {a.fraction}: must be in (0, 1)")
    base_args = [x for s_ in a.set for x in ("--set", s_)]
    if a.duration is not None:
        base_args += ["--duration", repr(a.duration)]
    started = time.perf_counter()
    with cluster.client(a.local_workers, a.scheduler) as client:
        cases, rows = study(client, a.binary.resolve(), a.fmus.resolve(), a.fraction, base_args)
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "sensitivity.csv").write_text(to_csv(cases, rows))
    print(f"wrote {a.out / 'sensitivity.csv'} ({len(cases)} runs in "
          f"{time.perf_counter() - started:.1f} s)")
    return 0


def optimal_control(p, a):
    from . import optimal_control as oc
    from . import scenario

    if a.nodes < 2:
        p.error(f"--nodes {a.nodes}: at least 2 (the excitation's two ends)")
    if a.substeps < 1:
        p.error(f"--substeps {a.substeps}: at least 1")
    if a.starts < 1:
        p.error(f"--starts {a.starts}: at least 1")
    if a.max_iter < 1 or not a.tol > 0:
        p.error("--max-iter must be at least 1 and --tol positive")
    if not a.smoothing >= 0:
        p.error(f"--smoothing {a.smoothing}: must be 0 or more")
    if a.out.exists() and not a.out.is_dir():
        p.error(f"--out {a.out}: exists and is not a folder")
    if a.max_force is not None and not a.max_force > 0:
        p.error(f"--max-force {a.max_force}: must be positive")
    settings = []
    for text in a.set:
        name, eq, value = text.partition("=")
        if not eq or not name or not value:
            p.error(f"--set {text}: not NAME=VALUE")
        settings.append((name, value))
    if a.guess is not None:
        try:
            points = scenario.parse_schedule(a.guess)
        except ValueError:
            p.error(f"--guess {a.guess}: not T:U,T:U,...")
        times = [t for t, _ in points]
        if any(not 0 <= u <= 1 for _, u in points) or times != sorted(set(times)):
            p.error(f"--guess {a.guess}: u must be in [0, 1] and times increasing")
    config = oc.Config(fmus=a.fmus.resolve(), binary=a.binary.resolve(), scenario=a.scenario,
                       nodes=a.nodes, substeps=a.substeps, settings=settings,
                       jacobian=a.jacobian, validate_derivatives=a.validate_derivatives,
                       guess=a.guess, max_iter=a.max_iter, tol=a.tol,
                       max_force=a.max_force, smoothing=a.smoothing, verbose=a.verbose)
    try:
        oc.resolve(config.fmus, oc.run_settings(config))
        oc.check_jacobian_choice(config)
    except oc.BadSetting as e:
        p.error(str(e))

    guesses = [a.guess or oc.default_guess(a.scenario)]
    guesses += oc.random_guesses(a.starts - 1, a.seed)
    started = time.perf_counter()
    if a.local_workers or a.scheduler:
        with cluster.client(a.local_workers, a.scheduler) as client:
            futures = client.map(oc.solve_task, [config] * len(guesses), guesses, pure=False)
            results = client.gather(futures)
    else:
        results = [oc.solve_task(config, g) for g in guesses]
    result = oc.best(results)
    if len(results) > 1:
        result["starts"] = [{k: r.get(k) for k in ("initial_guess", "ipopt_status", "iterations",
                                                   "rebound_height_m", "contact_time_s")}
                            for r in results]
    if "trajectory" not in result:  # no start could even be set up
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "optimum.json").write_text(json.dumps(result, indent=2) + "\n")
        print(f"optimal-control: {result['ipopt_status']}", file=sys.stderr)
        return 1
    check = None if a.no_check or not result["success"] else oc.check(config, result)
    figure = oc.write(result, a.out, check)
    total = time.perf_counter() - started
    if not result["success"]:
        print(f"optimal-control: IPOPT ended with {result['ipopt_status']} after "
              f"{result['iterations']} iterations: no optimum"
              + (" (the problem looks infeasible: no excitation keeps the heel up, F_MT in its "
                 "bound and the contact ending at lift-off)"
                 if "Infeasible" in result["ipopt_status"] else "")
              + f"; the last iterate is in {a.out}", file=sys.stderr)
        return 1
    print(f"{result['ipopt_status']} in {result['iterations']} iterations, "
          f"{result['solve_time_s']:.1f} s (all {total:.1f} s): rebound "
          f"{100 * result['rebound_height_m']:.3f} cm, contact {result['contact_time_s']:.4f} s, "
          f"peak F_MT {result['peak_F_MT_N']:.0f} N; Jacobians: "
          + ", ".join(f"{k} {v}" for k, v in result["jacobians"].items()))
    if check is not None:
        if check.get("rebound_height_m") is None:
            print("the optimum does not reproduce: through dropjump-fmu dropjump it does not "
                  f"lift off: {check.get('stopped') or check.get('error')}", file=sys.stderr)
            return 1
        else:
            print(f"through dropjump-fmu dropjump (h = 1e-4 s): rebound "
                  f"{100 * check['rebound_height_m']:.3f} cm, contact "
                  f"{check['contact_time_s']:.4f} s (differences "
                  f"{1000 * check['rebound_difference_m']:+.3f} mm, "
                  f"{1000 * check['contact_time_difference_s']:+.3f} ms)")
    if not figure:
        print("optimum.png not drawn (matplotlib is not installed): optimum.svg is the figure",
              file=sys.stderr)
    print(f"wrote {', '.join(str(a.out / f) for f in oc.FILES if (a.out / f).exists())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
