"""An independent numpy model of Stålbom's (2008) foot–shank leg (§5.1, Appendix 1), to check
the FootShank FMU against.

Written from the thesis, not from the Rust code. One degree of freedom, θ1 (the toe–ankle line
against the ground, the toe fixed at the origin); the knee is held above the toe, so
θ2 = acos(−l1/l2 cos θ1) (Eq. 21). The Lagrangian is the Appendix's:

    T = ½ (J1 + m1 lc1²) θ̇1² + ½ J2 θ̇2² + ½ m2 (ẋ_shank² + ẏ_shank²) + ½ (m3 + m4) ẏ_knee²
    V = m1 g lc1 sin θ1 + m2 g y_shank + (m3 + m4) g y_knee
    x_shank = l1 cos θ1 + lc2 cos θ2,  y_shank = l1 sin θ1 + lc2 sin θ2,
    y_knee = l1 sin θ1 + l2 sin θ2,

and the muscle enters as the Appendix's potential n_legs·F·r_MT·θ2 (F·r_MT held fixed in the
derivative), a generalized force Q = −n_legs F r_MT dθ2/dθ1. With T = ½ M(θ1) θ̇1² the equation
of motion is M θ̈1 + ½ M′ θ̇1² + V′ = Q, primes d/dθ1 (derived here by hand; the tests check the
hand derivatives against finite differences).

Masses and inertias are of both legs together (Table 3); F is the force of one soleus.
"""

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

DEG = np.pi / 180.0

# r_MT of the ankle angle in degrees: the Appendix's fit (−func), Eq. 23 rounded.
R_MT_COEFFS = (0.0413893, -0.000236548, -5.55314e-6)


@dataclass(frozen=True)
class Params:
    """Table 3 and the Appendix's drop-jump input values."""
    m1: float = 2.2       # feet
    lc1: float = 0.095
    l1: float = 0.175
    J1: float = 0.008
    m2: float = 7.5       # shanks
    lc2: float = 0.274
    l2: float = 0.435
    J2: float = 0.065
    m3: float = 15.15     # thighs, at the knee
    m4: float = 51.22     # HAT, at the knee
    g: float = 9.81
    n_legs: int = 2
    theta1_start: float = 54.0 * DEG
    v_knee_start: float = 0.27 * np.sqrt(9.81)   # StartV, downward
    LMTL: float = 0.65    # soleus origin, fraction of l2 above the ankle
    CMTA: float = np.pi / 18
    FMTF: float = 1.07


P = Params()


def kinematics(theta1, p=P):
    """θ2 and its first two derivatives by θ1 (Eq. 21)."""
    c2 = -p.l1 / p.l2 * np.cos(theta1)
    theta2 = np.arccos(c2)
    s2 = np.sin(theta2)
    d2 = -p.l1 * np.sin(theta1) / (p.l2 * s2)
    dd2 = -p.l1 * (np.cos(theta1) * s2 - np.sin(theta1) * np.cos(theta2) * d2) / (p.l2 * s2**2)
    return theta2, d2, dd2


def joint_angles_deg(theta1, p=P):
    """Foot and ankle angles in degrees (Eq. 19, 20)."""
    theta2 = kinematics(theta1, p)[0]
    foot = theta1 / DEG - 34.0
    return foot, foot + 90.0 - theta2 / DEG


def moment_arm(theta1, p=P):
    a = joint_angles_deg(theta1, p)[1]
    c0, c1, c2 = R_MT_COEFFS
    return c0 + c1 * a + c2 * a**2


def mt_length(theta1, p=P):
    """The Appendix's l_MT: from the heel insertion FMTF·l1 from the toe, CMTA below the
    toe–ankle line, to the origin LMTL·l2 up the shank from the ankle."""
    theta2 = kinematics(theta1, p)[0]
    dx = p.l1 * np.cos(theta1) + p.LMTL * p.l2 * np.cos(theta2) \
        - p.FMTF * p.l1 * np.cos(theta1 - p.CMTA)
    dy = p.l1 * np.sin(theta1) + p.LMTL * p.l2 * np.sin(theta2) \
        - p.FMTF * p.l1 * np.sin(theta1 - p.CMTA)
    return np.hypot(dx, dy)


def mt_length_rate(theta1, p=P):
    """dl_MT/dθ1 of mt_length."""
    theta2, d2, _ = kinematics(theta1, p)
    dx = p.l1 * np.cos(theta1) + p.LMTL * p.l2 * np.cos(theta2) \
        - p.FMTF * p.l1 * np.cos(theta1 - p.CMTA)
    dy = p.l1 * np.sin(theta1) + p.LMTL * p.l2 * np.sin(theta2) \
        - p.FMTF * p.l1 * np.sin(theta1 - p.CMTA)
    dx1 = -p.l1 * np.sin(theta1) - p.LMTL * p.l2 * np.sin(theta2) * d2 \
        + p.FMTF * p.l1 * np.sin(theta1 - p.CMTA)
    dy1 = p.l1 * np.cos(theta1) + p.LMTL * p.l2 * np.cos(theta2) * d2 \
        - p.FMTF * p.l1 * np.cos(theta1 - p.CMTA)
    return (dx * dx1 + dy * dy1) / np.hypot(dx, dy)


def knee_height(theta1, p=P):
    return p.l1 * np.sin(theta1) + p.l2 * np.sin(kinematics(theta1, p)[0])


def _points(theta1, p=P):
    """First and second θ1-derivatives of x_shank, y_shank, y_knee and θ2."""
    theta2, d2, dd2 = kinematics(theta1, p)
    s1, c1, s2, c2 = np.sin(theta1), np.cos(theta1), np.sin(theta2), np.cos(theta2)
    xs1 = -p.l1 * s1 - p.lc2 * s2 * d2
    xs2 = -p.l1 * c1 - p.lc2 * (c2 * d2**2 + s2 * dd2)
    ys1 = p.l1 * c1 + p.lc2 * c2 * d2
    ys2 = -p.l1 * s1 + p.lc2 * (-s2 * d2**2 + c2 * dd2)
    yk1 = p.l1 * c1 + p.l2 * c2 * d2
    yk2 = -p.l1 * s1 + p.l2 * (-s2 * d2**2 + c2 * dd2)
    return (xs1, xs2), (ys1, ys2), (yk1, yk2), (d2, dd2)


def mass(theta1, p=P):
    """M(θ1) of T = ½ M θ̇1², and M′ = dM/dθ1."""
    (xs1, xs2), (ys1, ys2), (yk1, yk2), (d2, dd2) = _points(theta1, p)
    mk = p.m3 + p.m4
    M = p.J1 + p.m1 * p.lc1**2 + p.J2 * d2**2 + p.m2 * (xs1**2 + ys1**2) + mk * yk1**2
    dM = 2 * (p.J2 * d2 * dd2 + p.m2 * (xs1 * xs2 + ys1 * ys2) + mk * yk1 * yk2)
    return M, dM


def potential(theta1, p=P):
    """V(θ1) of gravity alone, and V′."""
    (_, _), (ys1, _), (yk1, _), _ = _points(theta1, p)
    theta2 = kinematics(theta1, p)[0]
    mk = p.m3 + p.m4
    V = p.g * (p.m1 * p.lc1 * np.sin(theta1)
               + p.m2 * (p.l1 * np.sin(theta1) + p.lc2 * np.sin(theta2))
               + mk * (p.l1 * np.sin(theta1) + p.l2 * np.sin(theta2)))
    dV = p.g * (p.m1 * p.lc1 * np.cos(theta1) + p.m2 * ys1 + mk * yk1)
    return V, dV


def generalized_force(theta1, F, p=P, torque_model="thesis"):
    """The muscle's generalized force on θ1.

    thesis: Q = −n_legs F r_MT dθ2/dθ1 (Appendix 1, potential n·Moment·θ2).
    virtualWork: Q = −n_legs F dl_MT/dθ1 (the work of F along the Appendix path).
    """
    if torque_model == "thesis":
        return -p.n_legs * F * moment_arm(theta1, p) * kinematics(theta1, p)[1]
    if torque_model == "virtualWork":
        return -p.n_legs * F * mt_length_rate(theta1, p)
    raise ValueError(torque_model)


def acceleration(theta1, omega1, F, p=P, torque_model="thesis"):
    """θ̈1 from M θ̈1 + ½ M′ θ̇1² + V′ = Q."""
    M, dM = mass(theta1, p)
    _, dV = potential(theta1, p)
    return (generalized_force(theta1, F, p, torque_model) - dV - 0.5 * dM * omega1**2) / M


def contact_state(p=P):
    """θ1, θ̇1 at ground contact: the knee moves straight down at v_knee_start."""
    (_, _), (_, _), (yk1, _), _ = _points(p.theta1_start, p)
    return p.theta1_start, -p.v_knee_start / yk1


def ground_reaction(theta1, omega1, alpha1, p=P):
    """Vertical force at the toe: Σ m (ÿ + g) of feet, shanks and knee mass (the knee's
    horizontal restraint and the muscle are horizontal or internal)."""
    (_, _), (ys1, ys2), (yk1, yk2), _ = _points(theta1, p)
    yf1, yf2 = p.lc1 * np.cos(theta1), -p.lc1 * np.sin(theta1)
    acc = lambda d1, d2: d1 * alpha1 + d2 * omega1**2  # noqa: E731
    return (p.m1 * (acc(yf1, yf2) + p.g) + p.m2 * (acc(ys1, ys2) + p.g)
            + (p.m3 + p.m4) * (acc(yk1, yk2) + p.g))


def simulate(F, stop_time, p=P, torque_model="thesis", rtol=1e-12, atol=1e-13):
    """θ1(t), θ̇1(t) under a constant soleus force F from the contact state, dense."""
    def rhs(_t, y):
        return [y[1], acceleration(y[0], y[1], F, p, torque_model)]

    sol = solve_ivp(rhs, (0.0, stop_time), list(contact_state(p)), method="DOP853",
                    rtol=rtol, atol=atol, dense_output=True)
    assert sol.success, sol.message
    return sol
