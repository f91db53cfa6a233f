"""Wall time of the optimal-control study's full solve (python -m dropjump_study
optimal-control, 50 excitation nodes, 2 collocation intervals each) from the physical
scenario's default schedule, with each Jacobian the FMUs allow: CasADi's finite differences
always, the FMUs' directional derivatives where both model descriptions declare them.
Target: Solve_Succeeded in ≤ 60 s on this 2-core machine.

    .venv/bin/python benches/optimal_control.py [--nodes N] [--substeps M] [--fmus DIR]
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from dropjump_study import optimal_control as oc  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nodes", type=int, default=50)
    p.add_argument("--substeps", type=int, default=2)
    p.add_argument("--fmus", type=Path, default=REPO / "fmus", help="the FMI 2.0 FMUs")
    a = p.parse_args()
    nodes, substeps, fmus = a.nodes, a.substeps, a.fmus.resolve()
    binary = REPO / "target/release/dropjump-fmu"
    modes = ["fd"]
    if all(oc.provides_directional_derivative(fmus / f) for f in oc.COMPONENTS.values()):
        modes.append("fmu")
    for mode in modes:
        config = oc.Config(fmus=fmus, binary=binary, nodes=nodes, substeps=substeps,
                           jacobian=mode, tol=1e-6)
        with tempfile.TemporaryDirectory() as work:
            started = time.perf_counter()
            system = oc.System(config, work)
            loaded = time.perf_counter() - started
            result = oc.solve(config, system=system)
        check = oc.check(config, result)
        print(f"N = {nodes}, {substeps} substeps, Jacobians {mode} "
              f"({', '.join(f'{k}: {v}' for k, v in result['jacobians'].items())}): "
              f"{result['ipopt_status']} in {result['iterations']} iterations, IPOPT "
              f"{result['solve_time_s']:.1f} s (FMUs loaded in {loaded:.1f} s); rebound "
              f"{100 * result['rebound_height_m']:.3f} cm, contact "
              f"{result['contact_time_s']:.4f} s; through dropjump-fmu dropjump "
              f"{1000 * check['rebound_difference_m']:+.3f} mm, "
              f"{1000 * check['contact_time_difference_s']:+.3f} ms")


if __name__ == "__main__":
    main()
