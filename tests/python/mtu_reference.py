"""An independent Python model of Stålbom's (2008) musculotendon unit, to check the FMU against.

Curves as in docs/thesis-notes.md (which wins where it differs from the thesis text). The curve
constants are fitted here from the thesis' / Appendix 1's data points wherever the thesis gives
points, so that a wrong constant in the Rust code cannot be copied into its own reference.
All lengths λ are in optimal fibre lengths l_Mopt, all forces φ in F_iso.
"""

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, fsolve

# --- Curves -----------------------------------------------------------------------------------

# PE, Eq. 6: the quadratic through the Appendix's PEEpoints; no force up to the optimal length.
PE_POINTS = [(1.0, 0.0), (1.2, 0.5), (1.3, 1.0)]
PE_COEFFS = np.polyfit(*zip(*PE_POINTS), 2)


def phi_PE(lam_M):
    return float(np.polyval(PE_COEFFS, lam_M)) if lam_M > 1.0 else 0.0


# SE, Eq. 9-10: φ = -0.1 + Q1 e^{100 λ}, with φ = 1 at the isometric length 0.284546.
SE_ISOMETRIC_LENGTH = 0.284546
Q1 = 1.1 * np.exp(-100.0 * SE_ISOMETRIC_LENGTH)
SE_SLACK = np.log(0.1 / Q1) / 100.0  # λ_SE0, where the exponential crosses zero
SE_FLOOR = 1e-3


def phi_SE(lam_SE):
    return max(-0.1 + Q1 * np.exp(100.0 * lam_SE), SE_FLOOR)


def lambda_SE_of_force(phi):
    """Inverse of the SE curve above its floor."""
    return np.log((phi + 0.1) / Q1) / 100.0


# CE force-length, Eq. 12-13: the Appendix's CEL1, floored at 1e-3 (Eq. 13's max form).
CEL_COEFFS = (-0.418806, 3.9661733996344957, -2.7717883853211207)  # c0, c1, c2
CEL_FLOOR = 1e-3
LAMBDA_CE_MIN, LAMBDA_CE_MAX = sorted(np.roots(CEL_COEFFS[::-1]).real)


def phi_CEL(lam_CE):
    c0, c1, c2 = CEL_COEFFS
    return max(c0 + c1 * lam_CE + c2 * lam_CE**2, CEL_FLOOR)


# CE force-velocity, Eq. 14: a + atan(b + c v)/d through the Appendix's datavel points.
CEV_POINTS = [(-2.0, 0.0), (0.0, 1.0), (2.5, 1.4), (-0.2, 0.5)]
V_MIN, V_MAX = -2.0, 2.5  # the Appendix's velocity domain; v_CE is clamped to it


def _fit_force_velocity():
    def residuals(k):
        a, b, c, d = k
        return [a + np.arctan(b + c * v) / d - phi for v, phi in CEV_POINTS]

    thesis_text_constants = (0.672, 0.796, 5.808, 2.046)
    k = fsolve(residuals, thesis_text_constants, xtol=1e-13)
    assert max(map(abs, residuals(k))) < 1e-14, "the force-velocity fit does not interpolate"
    return tuple(k)


CEV_A, CEV_B, CEV_C, CEV_D = _fit_force_velocity()


def phi_CEV(v):
    return CEV_A + np.arctan(CEV_B + CEV_C * v) / CEV_D


def v_of_phi_CEV(phi):
    """Inverse force-velocity (Eq. 14 solved for v), clamped to [V_MIN, V_MAX]."""
    if phi >= phi_CEV(V_MAX):
        return V_MAX
    if phi <= phi_CEV(V_MIN):
        return V_MIN
    return (np.tan(CEV_D * (phi - CEV_A)) - CEV_B) / CEV_C


# Tendon, Eq. 15-16: the quadratic through (0, 0), (0.02, 0.5), (0.03, 1), floored at 1e-5.
T_POINTS = [(0.0, 0.0), (0.02, 0.5), (0.03, 1.0)]
T_COEFFS = np.polyfit(*zip(*T_POINTS), 2)
T_FLOOR = 1e-5


def phi_T(lam_T, lam_T0):
    strain = (lam_T - lam_T0) / lam_T0
    return max(float(np.polyval(T_COEFFS, strain)), T_FLOOR) if strain > 0 else T_FLOOR


# --- The MT unit ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Parameters:
    F_iso: float = 7000.0
    l_Mopt: float = 0.08
    l_T0: float = 0.22
    v_max: float = 1.0
    activation: float = 1.0

    @property
    def lam_T0(self):
        return self.l_T0 / self.l_Mopt


def force_balance_residual(lam_SE, lam_MT, lam_CE, p):
    """Tendon force minus muscle force (SE + PE); strictly decreasing in λ_SE near its root."""
    return phi_T(lam_MT - lam_SE - lam_CE, p.lam_T0) - phi_SE(lam_SE) - phi_PE(lam_SE + lam_CE)


def solve_lambda_SE(lam_MT, lam_CE, p):
    return brentq(force_balance_residual, 0.0, lam_MT - lam_CE, args=(lam_MT, lam_CE, p),
                  xtol=1e-15, rtol=4 * np.finfo(float).eps)


def isometric_equilibria(lam_MT, p, samples=4000):
    """All λ_CE with v_CE = 0 (φ_SE = a·φ_CEL(λ_CE), φ_CEV(0) = 1) and the force balance."""

    def residual(lam_CE):
        lam_SE = lambda_SE_of_force(p.activation * phi_CEL(lam_CE))
        return force_balance_residual(lam_SE, lam_MT, lam_CE, p)

    xs = np.linspace(LAMBDA_CE_MIN + 1e-9, LAMBDA_CE_MAX - 1e-9, samples)
    rs = [residual(x) for x in xs]
    return [brentq(residual, xs[i], xs[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps)
            for i in range(samples - 1) if rs[i] * rs[i + 1] < 0]


def contraction_velocity(lam_SE, lam_CE, p):
    """v_CE from the inverse force-velocity curve at φ_CEV = φ_SE / (a φ_CEL) (Eq. 18)."""
    v = v_of_phi_CEV(phi_SE(lam_SE) / (p.activation * phi_CEL(lam_CE)))
    if lam_CE <= LAMBDA_CE_MIN and v < 0.0:
        return 0.0  # the Appendix holds λ_CE at its minimum
    return v


def outputs(l_MT, lam_CE, p):
    """The FMU's outputs, from the MT length and the state."""
    lam_MT = l_MT / p.l_Mopt
    lam_SE = solve_lambda_SE(lam_MT, lam_CE, p)
    lam_M = lam_SE + lam_CE
    lam_T = lam_MT - lam_M
    phi_t = phi_T(lam_T, p.lam_T0)
    v_CE = contraction_velocity(lam_SE, lam_CE, p)
    return {
        "F_MT": phi_t * p.F_iso,
        "lambda_MT": lam_MT,
        "lambda_M": lam_M,
        "lambda_CE": lam_CE,
        "lambda_SE": lam_SE,
        "lambda_T": lam_T,
        "phi_T": phi_t,
        "phi_SE": phi_SE(lam_SE),
        "phi_PE": phi_PE(lam_M),
        "phi_CE": p.activation * phi_CEL(lam_CE) * phi_CEV(v_CE),  # Eq. 11
        "v_CE": v_CE,
        "epsilon_T": (lam_T - p.lam_T0) / p.lam_T0,
        "l_CE": lam_CE * p.l_Mopt,
    }


def simulate(l_MT, times, p, breakpoints=(), max_step=1e-3):
    """λ_CE at `times` for a prescribed l_MT(t) [m], from the isometric equilibrium at times[0].

    `breakpoints` are times where l_MT has a kink; the integration restarts there so the
    error-controlled solver never steps across one.
    """
    times = np.asarray(times, dtype=float)
    roots = isometric_equilibria(l_MT(times[0]) / p.l_Mopt, p)
    assert len(roots) == 1, f"expected one isometric equilibrium, found {roots}"

    def rhs(t, y):
        lam_SE = solve_lambda_SE(l_MT(t) / p.l_Mopt, y[0], p)
        return [p.v_max * contraction_velocity(lam_SE, y[0], p)]

    edges = [times[0], *[b for b in breakpoints if times[0] < b < times[-1]], times[-1]]
    lam_CE = np.empty_like(times)
    y0 = roots[0]
    for start, end in zip(edges[:-1], edges[1:]):
        inside = (times >= start) & ((times < end) | (end == edges[-1]))
        n = np.count_nonzero(inside)
        t_eval = np.unique(np.append(times[inside], end))  # this segment's end starts the next
        sol = solve_ivp(rhs, (start, end), [y0], method="LSODA", t_eval=t_eval,
                        rtol=1e-10, atol=1e-10, max_step=max_step)
        assert sol.success, sol.message
        lam_CE[inside] = sol.y[0, :n]
        y0 = sol.y[0, -1]
    return lam_CE


# --- Prescribed MT lengths [m] and their slopes [m/s] -------------------------------------------

L_MT_START = 0.3028  # the FMU's start value of l_MT


class RampLength:
    """0.3028 m stretched by 10 mm at 0.1 m/s, released at the same speed, then held."""

    speed, duration = 0.1, 0.1  # m/s, s each way
    kinks = (duration, 2 * duration)
    _eps = 1e-9  # communication points k·h land within rounding of the kinks

    def length(self, t):
        out = min(t, self.duration)
        back = min(max(t - self.duration, 0.0), self.duration)
        return L_MT_START + self.speed * (out - back)

    def rate(self, t):
        """The slope ahead of t, so a step starting at a kink is extrapolated correctly."""
        if t < self.kinks[0] - self._eps:
            return self.speed
        if t < self.kinks[1] - self._eps:
            return -self.speed
        return 0.0


class SineLength:
    """0.3028 + 0.004 sin(2π·5·t) m."""

    kinks = ()
    amplitude, frequency = 0.004, 5.0

    def length(self, t):
        return L_MT_START + self.amplitude * np.sin(2 * np.pi * self.frequency * t)

    def rate(self, t):
        omega = 2 * np.pi * self.frequency
        return self.amplitude * omega * np.cos(omega * t)


class InterpolatedSineLength(SineLength):
    """The sine sampled every `spacing` seconds and interpolated linearly in between.

    A master stepping at `spacing` or any divisor of it hands the FMU exactly this signal (value
    and slope ahead at every point), so runs at those steps all see the same l_MT(t).
    """

    def __init__(self, spacing=1e-3, duration=1.0):
        self.spacing = spacing
        self.kinks = tuple(spacing * np.arange(1, int(round(duration / spacing))))

    def _segment(self, t):
        k = np.floor(t / self.spacing + 1e-6)  # a point within rounding of a knot starts there
        return k * self.spacing, (k + 1) * self.spacing

    def length(self, t):
        start, _ = self._segment(t)
        return super().length(start) + self.rate(t) * (t - start)

    def rate(self, t):
        start, end = self._segment(t)
        return (super().length(end) - super().length(start)) / self.spacing
