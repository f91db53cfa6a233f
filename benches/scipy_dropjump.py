"""The 0.22 s drop jump as one plain scipy ODE, timed: the yardstick for the FMU benchmarks.

The same equations as the FMUs, written independently in tests/python (mtu_reference.py for
the MT unit, leg_reference.py for the foot-shank model), coupled directly: the state is
(θ1, θ̇1, λ_CE); every right-hand side evaluation puts l_MT(θ1) into the MT unit, solves its
force balance for λ_SE (brentq), and feeds F_MT = φ_T F_iso to the leg's equation of motion.
solve_ivp integrates it with RK45 at rtol = atol = 1e-8, the FMUs' tolerance. The timed run
includes the isometric start-up equilibrium, as the FMU benchmark includes initialization.

    python benches/scipy_dropjump.py [--repeat N]

prints the median wall time and the pose at the start, the lowest point and the end
(Figure 18: foot 20.0°, 7.8°, 19.7°; ankle 6.3°, −9.7°, 6.0°).
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
import leg_reference as leg  # noqa: E402
import mtu_reference as mtu  # noqa: E402

STOP_TIME = 0.22
TOLERANCE = 1e-8
MTU = mtu.Parameters()


def muscle_force(theta1, lam_CE):
    """F_MT [N] and λ_SE at θ1 and λ_CE."""
    lam_MT = leg.mt_length(theta1) / MTU.l_Mopt
    lam_SE = mtu.solve_lambda_SE(lam_MT, lam_CE, MTU)
    return mtu.phi_T(lam_MT - lam_SE - lam_CE, MTU.lam_T0) * MTU.F_iso, lam_SE


def rhs(_t, y):
    theta1, omega1, lam_CE = y
    force, lam_SE = muscle_force(theta1, lam_CE)
    return [omega1, leg.acceleration(theta1, omega1, force),
            MTU.v_max * mtu.contraction_velocity(lam_SE, lam_CE, MTU)]


def start_state():
    theta1, omega1 = leg.contact_state()
    [lam_CE] = mtu.isometric_equilibria(leg.mt_length(theta1) / MTU.l_Mopt, MTU)
    return theta1, omega1, lam_CE


def drop_jump(t_eval=None):
    theta1, omega1, lam_CE = start_state()
    sol = solve_ivp(rhs, (0.0, STOP_TIME), [theta1, omega1, lam_CE], method="RK45",
                    rtol=TOLERANCE, atol=TOLERANCE, t_eval=t_eval)
    assert sol.success, sol.message
    return sol


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()

    times, start_times = [], []
    for _ in range(args.repeat):
        start = time.perf_counter()
        sol = drop_jump()
        times.append(time.perf_counter() - start)
        start = time.perf_counter()
        start_state()
        start_times.append(time.perf_counter() - start)
    print(f"scipy drop jump (solve_ivp RK45, rtol = atol = {TOLERANCE:g}, {sol.nfev} RHS "
          f"evaluations): median {statistics.median(times) * 1e3:.1f} ms over {args.repeat} "
          f"runs (min {min(times) * 1e3:.1f} ms), of which the start-up equilibrium "
          f"{statistics.median(start_times) * 1e3:.1f} ms")

    dense = drop_jump(t_eval=np.linspace(0.0, STOP_TIME, 2201))
    foot, ankle = leg.joint_angles_deg(dense.y[0])
    low = int(np.argmin(foot))
    for name, i in (("start", 0), ("lowest", low), ("final", -1)):
        print(f"  {name:6s} t = {dense.t[i]:.4f} s: foot {foot[i]:.4f}°, ankle {ankle[i]:.4f}°")


if __name__ == "__main__":
    main()
