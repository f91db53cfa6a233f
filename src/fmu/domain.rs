//! The fixed range of a parameter or input as its model description declares it (`min`,
//! `max`, and the vendor annotation's open bounds; build.rs writes one [`Domain`] per
//! variable into each model's `interface::domain`): the setters and the FMU-state readers check
//! values against it, so the rule and the description cannot disagree.

/// One end of a range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    pub value: f64,
    /// The bound itself is outside the range.
    pub open: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    pub name: &'static str,
    /// The unit as a message prints it after the value ("" for dimensionless).
    pub unit: &'static str,
    /// The display unit and its factor: a message shows the value in it too.
    pub display: Option<(&'static str, f64)>,
    pub integer: bool,
    pub min: Option<Bound>,
    pub max: Option<Bound>,
}

impl Domain {
    #[inline]
    pub fn contains(&self, x: f64) -> bool {
        let above = self
            .min
            .is_none_or(|b| if b.open { x > b.value } else { x >= b.value });
        let below = self
            .max
            .is_none_or(|b| if b.open { x < b.value } else { x <= b.value });
        x.is_finite() && above && below
    }

    /// `x` if it is in the range, else why not: the name, the value with its unit, the range.
    /// Inlined, so that a setter's check is the comparisons with the constant bounds.
    #[inline]
    pub fn check(&self, x: f64) -> Result<f64, String> {
        if self.contains(x) {
            Ok(x)
        } else {
            Err(self.refusal(x))
        }
    }

    #[cold]
    #[inline(never)]
    fn refusal(&self, x: f64) -> String {
        let mut said = format!("{} = {}", self.name, super::exact(x));
        if !self.unit.is_empty() {
            said = format!("{said} {}", self.unit);
        }
        if let Some((unit, factor)) = self.display {
            said = format!("{said} ({} {unit})", shown(x * factor));
        }
        let finite = if self.integer { "" } else { "finite and " };
        let rule = match (self.min, self.max) {
            (None, None) => "is not finite".to_string(),
            (Some(lo), None) => match (lo.value == 0.0, lo.open) {
                (true, true) => format!("must be {finite}positive"),
                (true, false) => format!("must be {finite}not negative"),
                (false, true) => format!("must be {finite}greater than {}", lo.value),
                (false, false) => format!("must be {finite}at least {}", lo.value),
            },
            (None, Some(hi)) if hi.open => format!("must be {finite}less than {}", hi.value),
            (None, Some(hi)) => format!("must be {finite}at most {}", hi.value),
            (Some(lo), Some(hi)) => {
                let (l, r) = (
                    if lo.open { "(" } else { "[" },
                    if hi.open { ")" } else { "]" },
                );
                match self.display {
                    Some((unit, factor)) => format!(
                        "must be in {l}{}, {}{r} {unit}",
                        shown(lo.value * factor),
                        shown(hi.value * factor)
                    ),
                    None => format!("must be in {l}{}, {}{r}", lo.value, hi.value),
                }
            }
        };
        format!("{said} {rule}")
    }
}

/// A value in a display unit, to 4 decimals without trailing zeros (60, not 60.0000).
/// A value in a display unit, to 4 decimals without trailing zeros (scientific where plain
/// digits would be too many or too few).
fn shown(x: f64) -> String {
    let s = super::readable(x, 4);
    if s.contains('e') {
        s
    } else {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const POSITIVE: Domain = Domain {
        name: "m_foot",
        unit: "kg",
        display: None,
        integer: false,
        min: Some(Bound {
            value: 0.0,
            open: true,
        }),
        max: None,
    };

    #[test]
    fn an_open_bound_is_refused_and_the_next_value_accepted() {
        assert_eq!(POSITIVE.check(f64::MIN_POSITIVE), Ok(f64::MIN_POSITIVE));
        assert_eq!(POSITIVE.check(5e-324), Ok(5e-324));
        for x in [0.0, -0.0, -1.0, f64::INFINITY, f64::NAN] {
            assert!(POSITIVE.check(x).is_err(), "{x}");
        }
        assert_eq!(
            POSITIVE.check(-1.0).unwrap_err(),
            "m_foot = -1 kg must be finite and positive"
        );
    }

    #[test]
    fn a_huge_or_tiny_value_is_printed_short() {
        assert_eq!(
            POSITIVE.check(-1e300).unwrap_err(),
            "m_foot = -1e300 kg must be finite and positive"
        );
        let pennation = Domain {
            name: "pennation_opt",
            unit: "rad",
            display: Some(("deg", 180.0 / std::f64::consts::PI)),
            integer: false,
            min: Some(Bound {
                value: 0.0,
                open: false,
            }),
            max: None,
        };
        let e = pennation.check(-1e300).unwrap_err();
        assert!(e.len() < 80, "{e}");
        assert!(
            e.starts_with("pennation_opt = -1e300 rad (-5.7296e301 deg)"),
            "{e}"
        );
    }

    #[test]
    fn a_closed_range_in_a_display_unit_says_both() {
        let pennation = Domain {
            name: "pennation_opt",
            unit: "rad",
            display: Some(("deg", 180.0 / std::f64::consts::PI)),
            integer: false,
            min: Some(Bound {
                value: 0.0,
                open: false,
            }),
            max: Some(Bound {
                value: std::f64::consts::FRAC_PI_3,
                open: false,
            }),
        };
        assert!(
            pennation.check(0.0).is_ok() && pennation.check(std::f64::consts::FRAC_PI_3).is_ok()
        );
        assert_eq!(
            pennation.check(1.1).unwrap_err(),
            "pennation_opt = 1.1 rad (63.0254 deg) must be in [0, 60] deg"
        );
        let legs = Domain {
            name: "n_legs",
            unit: "",
            display: None,
            integer: true,
            min: Some(Bound {
                value: 1.0,
                open: false,
            }),
            max: None,
        };
        assert_eq!(
            legs.check(0.0).unwrap_err(),
            "n_legs = 0 must be at least 1"
        );
    }
}
