//! `--scenario thesis|physical`: which drop jump a run starts from, before `--muscle`,
//! `--excitation` and `--set` change it.
//!
//! - `thesis` is Stålbom's (2008) run as the FMUs' start values give it: the Appendix's
//!   torque form, constant full activation, no contact events, 0.22 s.
//! - `physical` is a drop jump the 1-DoF stiff-knee leg can land and leave within the
//!   published ranges of [`RANGES`]; every value and its source is in docs/study.md
//!   ("The physical scenario"). In short: the virtual work of the muscle on the leg, contact
//!   events (the run ends at lift-off, heel contact is refused), activation dynamics fed by a
//!   pre-activation and stimulation schedule, one unit for the whole triceps surae with a
//!   maximal shortening velocity of 10 l_Mopt/s, and a 5 cm drop.

use dropjump_physics::muscle_sets;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Scenario {
    /// The thesis' drop jump (the FMUs' start values).
    #[default]
    Thesis,
    /// A drop jump inside the published ranges (docs/study.md).
    Physical,
}

/// Drop height of the physical scenario [m]: the highest of the heights tried (5, 7.5,
/// 10 cm) from which the thesis' landing posture (θ1 = 54°) keeps every range with a
/// margin; a 50 cm drop cannot be stopped before the heel touches with ≤ 6 kN per unit
/// (docs/study.md, "Why not 50 cm").
pub const DROP_HEIGHT: f64 = 0.05;

/// Gravity of the leg's start value [m/s²], for the landing velocity of a drop.
const GRAVITY: f64 = 9.81;

/// The physical scenario's excitation: pre-activation 0.3 from contact (excited before
/// touchdown, Santello & McDonagh 1998: more than 5 τ_act = 50 ms before it, the activation
/// has reached the pre-activation level at contact), full stimulation 0.12 s after contact,
/// reached in 5 ms (docs/study.md).
pub const PHYSICAL_EXCITATION: &str = "0:0.3,0.12:0.3,0.125:1";

/// Simulated time of the physical scenario [s]: past the longest contact of the ranges
/// (0.35 s) with room; the run ends at lift-off, and a schedule that has not lifted off by
/// then is outside the ranges anyway (the optimizer's slowest runs end here).
pub const PHYSICAL_DURATION: f64 = 0.5;

/// The published ranges a physical drop jump lands in (docs/study.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ranges {
    /// Contact time [s].
    pub contact_time: (f64, f64),
    /// Peak F_MT of one unit (one leg) [N].
    pub peak_force: (f64, f64),
    /// Largest tendon strain [1].
    pub max_tendon_strain: f64,
    /// The lowest foot angle [°]: the heel never on the ground.
    pub min_foot_deg: f64,
}

pub const RANGES: Ranges = Ranges {
    contact_time: (0.15, 0.35),
    peak_force: (1500.0, 6000.0),
    max_tendon_strain: 0.08,
    min_foot_deg: 0.0,
};

impl Scenario {
    /// The scenario's simulated time when `--duration` is not given [s].
    pub fn duration(self) -> f64 {
        match self {
            Scenario::Thesis => 0.22,
            Scenario::Physical => PHYSICAL_DURATION,
        }
    }

    /// The named muscle set the scenario starts from (`--muscle` replaces it).
    pub fn muscle(self) -> Option<&'static muscle_sets::MuscleSet> {
        match self {
            Scenario::Thesis => None,
            Scenario::Physical => {
                Some(muscle_sets::find(muscle_sets::TRICEPS_SURAE).expect("a named set"))
            }
        }
    }

    /// Parameter settings beside the muscle set, as `--set` takes them (`--set` goes after
    /// them, so it can change any).
    pub fn settings(self) -> Vec<(String, String)> {
        match self {
            Scenario::Thesis => Vec::new(),
            Scenario::Physical => [
                ("leg.torqueModel", "virtualWork".to_string()),
                ("leg.contactEvents", "true".to_string()),
                // A drop from DROP_HEIGHT lands at sqrt(2 g h).
                (
                    "leg.v_knee_start",
                    format!("{:?}", (2.0 * GRAVITY * DROP_HEIGHT).sqrt()),
                ),
                ("muscle.activationDynamics", "true".to_string()),
                // dλ_CE/dt = v_max · v_CE and the force–velocity curve is 0 at v_CE = −2: the
                // fastest shortening is 2 v_max l_Mopt/s, 10 l_Mopt/s at v_max = 5 (Zajac 1989).
                ("muscle.v_max", "5.0".to_string()),
            ]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
        }
    }

    /// The excitation the master feeds when `--excitation` is not given.
    pub fn excitation(self) -> Option<super::excitation::Schedule> {
        match self {
            Scenario::Thesis => None,
            Scenario::Physical => Some(
                super::excitation::Schedule::parse(PHYSICAL_EXCITATION).expect("a valid schedule"),
            ),
        }
    }

    /// The ranges a run of the scenario should land in (the optimizer's constraints).
    pub fn ranges(self) -> Option<Ranges> {
        match self {
            Scenario::Thesis => None,
            Scenario::Physical => Some(RANGES),
        }
    }
}

impl Ranges {
    /// How far a run is outside the ranges, each range's excess relative to its width
    /// (0 inside all of them); a run without lift-off is outside by 1 for its contact time.
    pub fn violation(&self, s: &super::summary::Summary) -> f64 {
        let outside =
            |x: f64, (lo, hi): (f64, f64)| ((lo - x).max(0.0) + (x - hi).max(0.0)) / (hi - lo);
        let contact = s
            .contact_time_s
            .map_or(1.0, |t| outside(t, self.contact_time));
        contact
            + outside(s.peak_f_mt_n, self.peak_force)
            + (s.peak_tendon_strain - self.max_tendon_strain).max(0.0) / self.max_tendon_strain
            + (self.min_foot_deg - s.lowest_foot_deg).max(0.0) / 90.0
    }

    /// The ranges a summary is outside of, by name, for a message.
    pub fn failed(&self, s: &super::summary::Summary) -> Vec<String> {
        let mut out = Vec::new();
        let (t0, t1) = self.contact_time;
        match s.contact_time_s {
            Some(t) if (t0..=t1).contains(&t) => {}
            Some(t) => out.push(format!("contact time {t:.4} s outside {t0}–{t1} s")),
            None => out.push("no lift-off".to_string()),
        }
        let (f0, f1) = self.peak_force;
        if !(f0..=f1).contains(&s.peak_f_mt_n) {
            out.push(format!(
                "peak F_MT {:.0} N outside {f0}–{f1} N",
                s.peak_f_mt_n
            ));
        }
        if s.peak_tendon_strain > self.max_tendon_strain {
            out.push(format!(
                "tendon strain {:.4} above {}",
                s.peak_tendon_strain, self.max_tendon_strain
            ));
        }
        if s.lowest_foot_deg < self.min_foot_deg {
            out.push(format!("foot angle down to {:.2}°", s.lowest_foot_deg));
        }
        out
    }
}

/// What a command line chose for a run, on top of its scenario.
#[derive(Debug, Clone, Default)]
pub struct Choices {
    pub scenario: Scenario,
    pub step: f64,
    /// `--duration`, else the scenario's.
    pub duration: Option<f64>,
    /// `--muscle`, else the scenario's set.
    pub muscle: Option<&'static muscle_sets::MuscleSet>,
    /// `--excitation`, else the scenario's.
    pub excitation: Option<super::excitation::Schedule>,
    /// `--set`, applied last.
    pub settings: Vec<(String, String)>,
    /// `--fmi`: the FMI version of the FMUs.
    pub fmi: super::dropjump::FmiVersion,
}

impl Choices {
    /// The run's options: the scenario's settings first, then the muscle set's values, then
    /// (for an --excitation) the muscle's activation dynamics on, then every --set.
    pub fn options(&self) -> super::dropjump::Options {
        let scenario = self.scenario;
        let mut settings = scenario.settings();
        let muscle = self.muscle.or(scenario.muscle());
        for (name, value) in muscle.iter().flat_map(|m| m.parameters()) {
            settings.push((format!("muscle.{name}"), format!("{value:?}")));
        }
        // An excitation drives the muscle only through its activation dynamics.
        if self.excitation.is_some() {
            settings.push(("muscle.activationDynamics".into(), "true".into()));
        }
        settings.extend(self.settings.iter().cloned());
        super::dropjump::Options {
            step: self.step,
            duration: self.duration.unwrap_or(scenario.duration()),
            settings,
            excitation: self.excitation.clone().or(scenario.excitation()),
            record: super::dropjump::Record::Everything,
            fmi: self.fmi,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choices_go_in_after_the_scenario_and_replace_its_defaults() {
        let plain = Choices {
            step: 1e-4,
            ..Choices::default()
        }
        .options();
        assert!(plain.settings.is_empty() && plain.excitation.is_none());
        assert_eq!(plain.duration, 0.22);
        let physical = Choices {
            scenario: Scenario::Physical,
            step: 1e-4,
            settings: vec![("muscle.v_max".into(), "1".into())],
            ..Choices::default()
        }
        .options();
        assert_eq!(physical.duration, PHYSICAL_DURATION);
        assert_eq!(physical.excitation, Scenario::Physical.excitation());
        let names: Vec<&str> = physical.settings.iter().map(|(k, _)| k.as_str()).collect();
        let at = |n: &str| names.iter().rposition(|k| *k == n).unwrap();
        assert!(
            at("muscle.F_iso") > at("leg.torqueModel"),
            "the set after the scenario"
        );
        assert_eq!(physical.settings.last().unwrap().1, "1", "--set last");
        let excited = Choices {
            scenario: Scenario::Physical,
            excitation: Some(super::super::excitation::Schedule::parse("0:1").unwrap()),
            duration: Some(0.1),
            ..Choices::default()
        }
        .options();
        assert_eq!(excited.excitation.unwrap().points(), &[(0.0, 1.0)]);
        assert_eq!(excited.duration, 0.1);
    }

    #[test]
    fn the_thesis_scenario_changes_nothing() {
        let t = Scenario::Thesis;
        assert!(t.settings().is_empty() && t.muscle().is_none() && t.excitation().is_none());
        assert_eq!(t.duration(), 0.22);
        assert!(t.ranges().is_none());
    }

    #[test]
    fn a_5_cm_drop_lands_at_0_99_m_per_s() {
        let s = Scenario::Physical.settings();
        let v: f64 = s
            .iter()
            .find(|(k, _)| k == "leg.v_knee_start")
            .unwrap()
            .1
            .parse()
            .unwrap();
        // Free fall: v² = 2 g h.
        assert!((v * v / (2.0 * 9.81) - 0.05).abs() < 1e-12, "{v}");
        assert!((v - 0.9905).abs() < 1e-4);
    }
}
