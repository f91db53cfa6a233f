//! The dimensionless element curves of the MT unit (thesis §4.1, Appendix 1).
//!
//! Each curve is a value with `value`, `derivative` and `integral`. Lengths are divided by
//! the optimal fibre length, forces by the maximum isometric force. Where the thesis puts a
//! small floor force instead of zero ("because of the numerics"), the floor is applied as a
//! `max`, so every curve is continuous and monotone on each limb (docs/thesis-notes.md).

/// A dimensionless force curve of one variable.
pub trait Curve {
    fn value(&self, x: f64) -> f64;
    fn derivative(&self, x: f64) -> f64;
    /// ∫ value from the curve's reference point (its slack length, or 0) to `x`: for the
    /// elastic elements, the stored strain energy in units of F_iso · l_Mopt.
    fn integral(&self, x: f64) -> f64;
}

/// Parallel elastic element, Eq. 6: the quadratic through the Appendix's `PEEpoints`
/// (1, 0), (1.2, 0.5), (1.3, 1); zero at or below the optimal length.
#[derive(Debug, Clone, Copy, Default)]
pub struct ParallelElastic;

impl ParallelElastic {
    const C0: f64 = 7.5;
    const C1: f64 = -95.0 / 6.0;
    const C2: f64 = 25.0 / 3.0;
    /// λ_PE at which the element starts to carry force.
    pub const SLACK: f64 = 1.0;

    fn antiderivative(x: f64) -> f64 {
        x * (Self::C0 + x * (Self::C1 / 2.0 + x * Self::C2 / 3.0))
    }
}

impl Curve for ParallelElastic {
    fn value(&self, x: f64) -> f64 {
        if x > Self::SLACK {
            Self::C0 + x * (Self::C1 + x * Self::C2)
        } else {
            0.0
        }
    }
    fn derivative(&self, x: f64) -> f64 {
        if x > Self::SLACK {
            Self::C1 + 2.0 * Self::C2 * x
        } else {
            0.0
        }
    }
    fn integral(&self, x: f64) -> f64 {
        if x > Self::SLACK {
            Self::antiderivative(x) - Self::antiderivative(Self::SLACK)
        } else {
            0.0
        }
    }
}

/// Series elastic element (cross-bridge stiffness), Eq. 9–10:
/// φ_SE = −1/10 + Q1·e^{100 λ}, Q1 fixed by φ_SE(λ_SE,ISO) = 1; floor 1e-3.
#[derive(Debug, Clone, Copy, Default)]
pub struct SeriesElastic;

impl SeriesElastic {
    /// λ_SE,ISO, the SE length at maximum isometric force (Eq. 9).
    pub const ISOMETRIC_LENGTH: f64 = 0.284546;
    const RATE: f64 = 100.0;
    const OFFSET: f64 = -0.1;
    /// Force below slack (thesis: 1e-3 "because of the numerics").
    pub const FLOOR: f64 = 1e-3;

    /// Q1 of Eq. 9 (≈ 4.83e-13), as the Appendix solves it.
    pub fn q1() -> f64 {
        (1.0 - Self::OFFSET) * (-Self::RATE * Self::ISOMETRIC_LENGTH).exp()
    }
    /// λ_SE0 of Eq. 10, where the exponential crosses zero (0.260567):
    /// λ_SE,ISO − ln(11)/100, as a literal so energies need no logarithm (checked in `tests`).
    const SLACK_LENGTH: f64 = 0.2605670472720163;
    /// Length below which the floor force applies, `inverse_exponential(FLOOR)`, and the
    /// exponential there (1e-3 to rounding); literals checked in `tests`.
    const FLOOR_LENGTH: f64 = 0.260666550580548;
    const EXPONENTIAL_AT_FLOOR: f64 = 0.0009999999999999593;

    pub fn slack_length() -> f64 {
        Self::SLACK_LENGTH
    }
    fn exponential(x: f64) -> f64 {
        Self::OFFSET + (Self::RATE * (x - Self::ISOMETRIC_LENGTH)).exp() * (1.0 - Self::OFFSET)
    }
    fn inverse_exponential(force: f64) -> f64 {
        Self::ISOMETRIC_LENGTH + ((force - Self::OFFSET) / (1.0 - Self::OFFSET)).ln() / Self::RATE
    }
    /// The length at which the SE carries `force` (≥ the floor).
    pub fn length_at(&self, force: f64) -> f64 {
        Self::inverse_exponential(force.max(Self::FLOOR))
    }
    /// Value and derivative in one evaluation of the exponential (the hot path).
    #[inline]
    pub fn value_and_derivative(&self, x: f64) -> (f64, f64) {
        self.from_exponential(Self::exponential_part(x))
    }
    /// Q1·e^{100 λ}, the exponential part of Eq. 9.
    #[inline]
    pub fn exponential_part(x: f64) -> f64 {
        (Self::RATE * (x - Self::ISOMETRIC_LENGTH)).exp() * (1.0 - Self::OFFSET)
    }
    /// The exponential part at x + dx from the one at x, for |dx| ≲ 1e-9: its Taylor series
    /// to second order in 100·dx, exact to rounding, without another exponential.
    #[inline]
    pub fn shift_exponential_part(e: f64, dx: f64) -> f64 {
        let u = Self::RATE * dx;
        e + e * (u + 0.5 * u * u)
    }
    /// Value and derivative from the exponential part `e` at the length.
    #[inline]
    pub fn from_exponential(&self, e: f64) -> (f64, f64) {
        let v = Self::OFFSET + e;
        if v > Self::FLOOR {
            (v, Self::RATE * e)
        } else {
            (Self::FLOOR, 0.0)
        }
    }
}

impl Curve for SeriesElastic {
    fn value(&self, x: f64) -> f64 {
        self.value_and_derivative(x).0
    }
    fn derivative(&self, x: f64) -> f64 {
        self.value_and_derivative(x).1
    }
    fn integral(&self, x: f64) -> f64 {
        let (slack, knee) = (Self::SLACK_LENGTH, Self::FLOOR_LENGTH);
        let anti = |x: f64, e: f64| Self::OFFSET * x + (e - Self::OFFSET) / Self::RATE;
        if x <= knee {
            Self::FLOOR * (x - slack)
        } else {
            Self::FLOOR * (knee - slack) + anti(x, Self::exponential(x))
                - anti(knee, Self::EXPONENTIAL_AT_FLOOR)
        }
    }
}

/// Contractile element force–length, Eq. 13 / Appendix `CEL1`, floored at 1e-3.
#[derive(Debug, Clone, Copy, Default)]
pub struct ForceLength;

impl ForceLength {
    const C0: f64 = -0.418806;
    const C1: f64 = 3.9661733996344957;
    const C2: f64 = -2.7717883853211207;
    pub const FLOOR: f64 = 1e-3;

    fn quadratic(x: f64) -> f64 {
        Self::C0 + x * (Self::C1 + x * Self::C2)
    }
    fn roots_at(level: f64) -> (f64, f64) {
        let c0 = Self::C0 - level;
        let disc = (Self::C1 * Self::C1 - 4.0 * Self::C2 * c0).sqrt();
        let a = (-Self::C1 + disc) / (2.0 * Self::C2);
        let b = (-Self::C1 - disc) / (2.0 * Self::C2);
        (a.min(b), a.max(b))
    }
    /// λ_CEmin and λ_CEmax: the roots of `CEL1` (Appendix `FindRoot`), 0.114806 and 1.316102.
    pub fn roots() -> (f64, f64) {
        Self::roots_at(0.0)
    }
    /// The length on the ascending limb where the force is `force` (in (1e-3, 1]).
    pub fn ascending_length_at(force: f64) -> f64 {
        Self::roots_at(force).0
    }
    /// The length of peak force, 0.71545.
    pub fn optimal_length() -> f64 {
        -Self::C1 / (2.0 * Self::C2)
    }
    fn antiderivative(x: f64) -> f64 {
        x * (Self::C0 + x * (Self::C1 / 2.0 + x * Self::C2 / 3.0))
    }
}

impl Curve for ForceLength {
    fn value(&self, x: f64) -> f64 {
        Self::quadratic(x).max(Self::FLOOR)
    }
    fn derivative(&self, x: f64) -> f64 {
        if Self::quadratic(x) > Self::FLOOR {
            Self::C1 + 2.0 * Self::C2 * x
        } else {
            0.0
        }
    }
    /// ∫ from 0 to `x`.
    fn integral(&self, x: f64) -> f64 {
        let (lo, hi) = Self::roots_at(Self::FLOOR);
        let clamp = |y: f64| y.clamp(lo, hi);
        let floor_part = Self::FLOOR * (x - (clamp(x) - lo));
        floor_part + Self::antiderivative(clamp(x)) - Self::antiderivative(lo)
    }
}

/// Contractile element force–velocity, Eq. 14: φ_CEV = a + atan(b + c·v)/d, with a..d the
/// exact fit to the Appendix's `datavel` points (−2, 0), (0, 1), (2.5, 1.4), (−0.2, 0.5).
#[derive(Debug, Clone, Copy, Default)]
pub struct ForceVelocity;

impl ForceVelocity {
    pub const A: f64 = 0.694_083_188_868_496_85;
    pub const B: f64 = 0.765_570_305_796_517_64;
    pub const C: f64 = 6.028_002_804_647_996_1;
    pub const D: f64 = 2.135_848_161_388_739;
    /// Fastest shortening, v_CE = −2 (Appendix domain of `F_CEV`).
    pub const V_MIN: f64 = -2.0;
    /// Fastest lengthening, v_CE = 2.5; beyond it the thesis speaks of rupture.
    pub const V_MAX: f64 = 2.5;

    /// The velocity at which the CE produces `force_ratio` = φ_CEV, clamped to
    /// [V_MIN, V_MAX]: exactly V_MAX where the force asks for more than the fastest
    /// lengthening (the thesis' rupture), and below it everywhere else.
    #[inline]
    pub fn inverse(&self, force_ratio: f64) -> f64 {
        let angle = Self::D * (force_ratio - Self::A);
        let half_pi = std::f64::consts::FRAC_PI_2;
        if angle >= half_pi {
            return Self::V_MAX;
        }
        if angle <= -half_pi {
            return Self::V_MIN;
        }
        let v = (angle.tan() - Self::B) * (1.0 / Self::C);
        // Not clamp: a NaN ratio gives V_MIN, as the angle tests above let it through.
        if v >= Self::V_MAX {
            Self::V_MAX
        } else {
            v.max(Self::V_MIN)
        }
    }
    /// dv/dφ_CEV of the inverse, 0 where it is clamped.
    pub fn inverse_derivative(&self, force_ratio: f64) -> f64 {
        let v = self.inverse(force_ratio);
        if v <= Self::V_MIN || v >= Self::V_MAX {
            0.0
        } else {
            1.0 / self.derivative(v)
        }
    }
}

impl Curve for ForceVelocity {
    fn value(&self, v: f64) -> f64 {
        Self::A + (Self::B + Self::C * v).atan() / Self::D
    }
    fn derivative(&self, v: f64) -> f64 {
        let u = Self::B + Self::C * v;
        Self::C / (Self::D * (1.0 + u * u))
    }
    /// ∫ from 0 to `v`.
    fn integral(&self, v: f64) -> f64 {
        let anti = |u: f64| u * u.atan() - 0.5 * (1.0 + u * u).ln();
        Self::A * v + (anti(Self::B + Self::C * v) - anti(Self::B)) / (Self::C * Self::D)
    }
}

/// Tendon force–strain, Eq. 15–16: φ_T = 25/3·ε + 2500/3·ε² for ε > 0, floored at 1e-5.
/// The argument is the strain ε_T, not a length.
#[derive(Debug, Clone, Copy, Default)]
pub struct Tendon;

impl Tendon {
    const C1: f64 = 25.0 / 3.0;
    const C2: f64 = 2500.0 / 3.0;
    pub const FLOOR: f64 = 1e-5;

    /// Strain at which the quadratic reaches the floor.
    fn floor_strain() -> f64 {
        (-Self::C1 + (Self::C1 * Self::C1 + 4.0 * Self::C2 * Self::FLOOR).sqrt()) / (2.0 * Self::C2)
    }
    /// Value and derivative with respect to strain.
    #[inline]
    pub fn value_and_derivative(&self, strain: f64) -> (f64, f64) {
        let v = strain * (Self::C1 + Self::C2 * strain);
        if strain > 0.0 && v > Self::FLOOR {
            (v, Self::C1 + 2.0 * Self::C2 * strain)
        } else {
            (Self::FLOOR, 0.0)
        }
    }
    /// The strain at which the tendon carries `force` (≥ the floor).
    pub fn strain_at(&self, force: f64) -> f64 {
        let f = force.max(Self::FLOOR);
        (-Self::C1 + (Self::C1 * Self::C1 + 4.0 * Self::C2 * f).sqrt()) / (2.0 * Self::C2)
    }
}

impl Curve for Tendon {
    fn value(&self, strain: f64) -> f64 {
        self.value_and_derivative(strain).0
    }
    fn derivative(&self, strain: f64) -> f64 {
        self.value_and_derivative(strain).1
    }
    /// ∫ φ_T dε from slack (ε = 0); multiply by λ_T0 for the energy in F_iso · l_Mopt.
    fn integral(&self, strain: f64) -> f64 {
        let knee = Self::floor_strain();
        let anti = |e: f64| e * e * (Self::C1 / 2.0 + Self::C2 * e / 3.0);
        if strain <= knee {
            Self::FLOOR * strain
        } else {
            Self::FLOOR * knee + anti(strain) - anti(knee)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// Central difference against the analytic derivative, away from the kinks.
    fn check_derivative(curve: &dyn Curve, xs: &[f64], tol: f64) {
        for &x in xs {
            let h = 1e-6;
            let fd = (curve.value(x + h) - curve.value(x - h)) / (2.0 * h);
            let d = curve.derivative(x);
            assert!(close(fd, d, tol * (1.0 + d.abs())), "x={x}: fd {fd} vs {d}");
        }
    }

    /// Composite Simpson from the reference point to x, against the analytic integral.
    fn check_integral(curve: &dyn Curve, reference: f64, xs: &[f64], tol: f64) {
        for &x in xs {
            let n = 200_000;
            let h = (x - reference) / n as f64;
            let mut s = curve.value(reference) + curve.value(x);
            for i in 1..n {
                let w = if i % 2 == 1 { 4.0 } else { 2.0 };
                s += w * curve.value(reference + i as f64 * h);
            }
            let q = s * h / 3.0;
            let i = curve.integral(x);
            assert!(close(q, i, tol), "x={x}: quadrature {q} vs {i}");
        }
    }

    #[test]
    fn parallel_elastic_passes_through_the_thesis_points() {
        let pe = ParallelElastic;
        assert!(close(pe.value(1.0), 0.0, 1e-15));
        assert!(close(pe.value(1.2), 0.5, 1e-12));
        assert!(close(pe.value(1.3), 1.0, 1e-12));
        assert_eq!(pe.value(0.8), 0.0, "no passive force below optimal length");
        check_derivative(&pe, &[1.05, 1.2, 1.4], 1e-6);
        check_integral(&pe, 0.5, &[0.9, 1.1, 1.3, 1.5], 1e-9);
    }

    #[test]
    fn series_elastic_literals_are_their_formulas() {
        type S = SeriesElastic;
        let slack = S::ISOMETRIC_LENGTH - ((1.0 - S::OFFSET) / -S::OFFSET).ln() / S::RATE;
        assert_eq!(S::SLACK_LENGTH, slack, "Eq. 10");
        assert_eq!(S::FLOOR_LENGTH, S::inverse_exponential(S::FLOOR));
        assert_eq!(S::EXPONENTIAL_AT_FLOOR, S::exponential(S::FLOOR_LENGTH));
    }

    #[test]
    fn series_elastic_is_one_at_isometric_length_and_zero_at_slack() {
        let se = SeriesElastic;
        assert!(
            close(SeriesElastic::q1(), 4.83e-13, 0.005e-13),
            "Q1 = {}",
            SeriesElastic::q1()
        );
        assert!(close(se.value(0.284546), 1.0, 1e-12));
        assert!(close(SeriesElastic::slack_length(), 0.260567, 5e-7));
        assert!(close(
            SeriesElastic::exponential(SeriesElastic::slack_length()),
            0.0,
            1e-12
        ));
        assert_eq!(
            se.value(0.25),
            SeriesElastic::FLOOR,
            "1e-3 below slack (Eq. 10)"
        );
        assert!(close(se.length_at(1.0), 0.284546, 1e-12));
        check_derivative(&se, &[0.265, 0.28, 0.29], 1e-6);
        for (x, dx) in [(0.27, 1e-9), (0.29, -1e-9), (0.3, 3e-10)] {
            let shifted =
                SeriesElastic::shift_exponential_part(SeriesElastic::exponential_part(x), dx);
            let direct = SeriesElastic::exponential_part(x + dx);
            // The direct one rounds x + dx, which the rate 100 turns into ~1e-14 relative.
            assert!(
                ((shifted - direct) / direct).abs() < 2e-14,
                "x={x}: {shifted} vs {direct}"
            );
        }
        check_integral(
            &se,
            SeriesElastic::slack_length(),
            &[0.25, 0.2606, 0.27, 0.29],
            1e-9,
        );
    }

    #[test]
    fn force_length_peaks_at_one_and_vanishes_at_its_roots() {
        let fl = ForceLength;
        let opt = ForceLength::optimal_length();
        assert!(close(opt, 0.7155, 1e-4), "peak at {opt}");
        assert!(close(fl.value(opt), 1.0, 1e-5), "peak {}", fl.value(opt));
        let (lo, hi) = ForceLength::roots();
        assert!(
            close(lo, 0.114806, 1e-6) && close(hi, 1.316102, 1e-6),
            "roots {lo} {hi}"
        );
        assert!(close(ForceLength::quadratic(lo), 0.0, 1e-12));
        assert_eq!(fl.value(lo), ForceLength::FLOOR);
        assert_eq!(fl.value(1.5), ForceLength::FLOOR);
        check_derivative(&fl, &[0.3, 0.7, 1.1], 1e-6);
        check_integral(&fl, 0.0, &[0.05, 0.5, 1.0, 1.5], 1e-9);
    }

    #[test]
    fn force_velocity_passes_through_the_appendix_fit_points() {
        let fv = ForceVelocity;
        for (v, f) in [(-2.0, 0.0), (0.0, 1.0), (2.5, 1.4), (-0.2, 0.5)] {
            assert!(close(fv.value(v), f, 1e-12), "φ_CEV({v}) = {}", fv.value(v));
            if v > ForceVelocity::V_MIN && v < ForceVelocity::V_MAX {
                assert!(close(fv.inverse(f), v, 1e-8));
            }
        }
        assert_eq!(fv.inverse(1.5), ForceVelocity::V_MAX, "rupture clamps");
        assert_eq!(fv.inverse(-0.5), ForceVelocity::V_MIN);
        // The inverse reaches the fastest lengthening (what Configuration::rupture tests for)
        // where the force asks for at least φ_CEV(V_MAX) = 1.4, and only there; the two sides
        // of the clamp are told apart to within rounding of the curve's value there.
        let at_max = fv.value(ForceVelocity::V_MAX);
        for k in 0..=20_000 {
            let force = -0.5 + 2.5 * k as f64 / 20_000.0;
            let v = fv.inverse(force);
            assert!(v <= ForceVelocity::V_MAX, "at φ = {force}");
            if (force - at_max).abs() > 1e-12 {
                assert_eq!(v >= ForceVelocity::V_MAX, force > at_max, "at φ = {force}");
            }
        }
        check_derivative(&fv, &[-1.5, -0.1, 0.0, 0.5, 2.0], 1e-6);
        check_integral(&fv, 0.0, &[-2.0, -0.5, 1.0, 2.5], 1e-9);
        let h = 1e-6;
        let fd = (fv.inverse(0.8 + h) - fv.inverse(0.8 - h)) / (2.0 * h);
        assert!(close(fd, fv.inverse_derivative(0.8), 1e-6));
    }

    #[test]
    fn tendon_force_is_one_at_three_percent_strain() {
        let t = Tendon;
        assert!(close(t.value(0.03), 1.0, 1e-12));
        assert!(close(t.value(0.02), 0.5, 1e-12));
        assert_eq!(t.value(-0.01), Tendon::FLOOR, "1e-5 when slack (Eq. 16)");
        assert!(close(t.strain_at(1.0), 0.03, 1e-12));
        check_derivative(&t, &[0.005, 0.03, 0.05], 1e-6);
        check_integral(&t, 0.0, &[-0.01, 0.0005, 0.03, 0.05], 1e-9);
    }
}
