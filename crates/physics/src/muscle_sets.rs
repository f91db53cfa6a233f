//! Named parameter sets for the MusculotendonUnit. Of m. soleus: the thesis' Table 2, the
//! drop jump's own set, two published sets with pennation from OpenSim's models, and one
//! unit for the whole triceps surae (the physical drop jump's). And the nine muscle groups of
//! OpenSim's gait10dof18musc, the planar jumper's (`gait10dof18musc-GROUP`), whose values are
//! those of the jumper's own table (`jumper::paths::GROUPS`), so that a group's unit and its
//! path come from one place.
//!
//! A set is the values its source states for the FMU's parameters (`F_iso`, `l_Mopt`,
//! `l_T0`, `pennation_opt`, `v_max`); the command line applies one with `--muscle NAME`, and
//! the SSP package carries each as its own SSV parameter set. What a set cannot carry is its
//! source's curves: every set runs on the thesis' force–length, force–velocity and tendon
//! curves (Eqs. 10–15). So the tendon's strain at F_iso is the thesis' 3.0 % (Eq. 15) for
//! every set, where OpenSim's Millard (2012) muscle has 4.9 % by default and Thelen (2003)
//! 3.3 %: the curve has no stiffness parameter to move it (`tendon_strain_at_f_iso` records
//! what the source states). The sets of OpenSim's models were fitted to OpenSim's curves, so
//! they give a soleus of the published size, architecture and speed, not OpenSim's muscle.

use crate::jumper::paths::GROUPS;

/// One named set of the muscle-specific parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleSet {
    /// What `--muscle` takes.
    pub name: &'static str,
    /// Where the values come from.
    pub source: &'static str,
    /// F_iso [N]
    pub max_isometric_force: f64,
    /// l_Mopt [m]
    pub optimal_fiber_length: f64,
    /// l_T0 [m]
    pub tendon_slack_length: f64,
    /// φ_opt [rad], the pennation angle at the optimal fibre length.
    pub pennation_opt: f64,
    /// The fastest shortening of the fibre, as the source states it [l_Mopt/s]; the thesis'
    /// force–velocity curve reaches 0 at v_CE = −2, so the FMU's `v_max` is half of it
    /// (Eq. 17: dλ_CE/dt = v_max · v_CE). 2 where the source states none (the thesis' v_max 1).
    pub max_contraction_velocity: f64,
    /// The tendon's strain at F_iso, where the source states one (see the module's words:
    /// this model's is its curve's 3.0 %).
    pub tendon_strain_at_f_iso: Option<f64>,
    /// Whether `--scenario physical` runs with this set to lift-off (the heel kept off the
    /// ground): a single soleus lets the heel down.
    pub physical: bool,
}

impl MuscleSet {
    /// The set as (FMU parameter name, value), in the order the FMU takes them.
    pub fn parameters(&self) -> [(&'static str, f64); 5] {
        [
            ("F_iso", self.max_isometric_force),
            ("l_Mopt", self.optimal_fiber_length),
            ("l_T0", self.tendon_slack_length),
            ("pennation_opt", self.pennation_opt),
            ("v_max", self.v_max()),
        ]
    }

    /// The FMU's `v_max` for the set's fastest shortening.
    pub fn v_max(&self) -> f64 {
        self.max_contraction_velocity / 2.0
    }
}

/// The name of the set the FMU's start values are: the thesis' drop jump.
pub const DEFAULT: &str = "dropjump";

/// The set of one of the jumper's muscle groups, its values those of `jumper::paths`: `$name`
/// is `gait10dof18musc-` and the group's name, `$muscle` the file's muscle (both checked
/// against the group in the tests), `$physical` as `MuscleSet::physical` (measured by
/// `cli/tests/dropjump.rs`).
macro_rules! gait10dof18musc {
    ($group:expr, $name:literal, $muscle:literal, $physical:literal) => {
        MuscleSet {
            name: concat!("gait10dof18musc-", $name),
            source: concat!(
                "OpenSim gait10dof18musc (Seth; Delp et al. 1990; Anderson & Pandy 1999), ",
                $muscle,
                " in opensim-models Models/Gait10dof18musc/gait10dof18musc.osim, the planar \
                 jumper's group (docs/jumper.md); the Millard (2012) tendon's 4.9 % at F_iso"
            ),
            max_isometric_force: GROUPS[$group].max_isometric_force,
            optimal_fiber_length: GROUPS[$group].optimal_fiber_length,
            tendon_slack_length: GROUPS[$group].tendon_slack_length,
            pennation_opt: GROUPS[$group].pennation_opt,
            max_contraction_velocity: GROUPS[$group].max_contraction_velocity,
            tendon_strain_at_f_iso: Some(0.049),
            physical: $physical,
        }
    };
}

/// Every named set; the first is the FMU's default.
pub const SETS: [MuscleSet; 16] = [
    MuscleSet {
        name: DEFAULT,
        source: "Stålbom (2008) §5.2: OpenSim's generic soleus with F_iso raised to 7000 N \
                 for the other plantar flexors in the drop jump (the FMU's start values)",
        max_isometric_force: 7000.0,
        optimal_fiber_length: 0.08,
        tendon_slack_length: 0.22,
        pennation_opt: 0.0,
        max_contraction_velocity: 2.0,
        tendon_strain_at_f_iso: None,
        physical: false,
    },
    MuscleSet {
        name: "opensim-generic",
        source: "Stålbom (2008) Table 2, column OpenSim (generic values of a model)",
        max_isometric_force: 4000.0,
        optimal_fiber_length: 0.08,
        tendon_slack_length: 0.22,
        pennation_opt: 0.0,
        max_contraction_velocity: 2.0,
        tendon_strain_at_f_iso: None,
        physical: false,
    },
    MuscleSet {
        name: "thelen2003",
        source: "Stålbom (2008) Table 2, Article 1: Thelen (2003), J Biomech Eng 125:70-77, \
                 with its young adults' fastest shortening 10 l_Mopt/s and tendon strain \
                 3.3 % at F_iso",
        max_isometric_force: 3150.0,
        optimal_fiber_length: 0.030,
        tendon_slack_length: 0.264,
        pennation_opt: 0.0,
        max_contraction_velocity: 10.0,
        tendon_strain_at_f_iso: Some(0.033),
        physical: false,
    },
    MuscleSet {
        name: "pandy1990",
        source: "Stålbom (2008) Table 2, Article 2: Pandy, Zajac, Sim & Levine (1990), \
                 J Biomech 23:1185-1198",
        max_isometric_force: 4235.0,
        optimal_fiber_length: 0.034,
        tendon_slack_length: 0.360,
        pennation_opt: 0.0,
        max_contraction_velocity: 2.0,
        tendon_strain_at_f_iso: None,
        physical: false,
    },
    MuscleSet {
        name: "gait2392",
        source: "OpenSim gait2392 (Delp et al. 1990; Anderson & Pandy 1999), soleus_r in \
                 opensim-models Models/Gait2392_Simbody/gait2392_millard2012muscle.osim; \
                 max_contraction_velocity 10 l_Mopt/s, the Millard (2012) tendon's 4.9 % at \
                 F_iso",
        max_isometric_force: 3549.0,
        optimal_fiber_length: 0.050,
        tendon_slack_length: 0.25,
        pennation_opt: 0.43633231,
        max_contraction_velocity: 10.0,
        tendon_strain_at_f_iso: Some(0.049),
        physical: false,
    },
    MuscleSet {
        name: "rajagopal2016",
        source: "Rajagopal et al. (2016), IEEE Trans Biomed Eng 63:2068-2079, soleus_r in \
                 opensim-models Models/Rajagopal/Rajagopal2016.osim; max_contraction_velocity \
                 10 l_Mopt/s, the Millard (2012) tendon's 4.9 % at F_iso",
        max_isometric_force: 6194.8426229508204,
        optimal_fiber_length: 0.044,
        tendon_slack_length: 0.27675587237597599,
        pennation_opt: 0.38142888,
        max_contraction_velocity: 10.0,
        tendon_strain_at_f_iso: Some(0.049),
        physical: false,
    },
    MuscleSet {
        name: TRICEPS_SURAE,
        source: "one unit for the triceps surae: F_iso the sum of Rajagopal et al. (2016)'s \
                 soleus, gastrocnemius medialis and lateralis (6194.8 + 3115.5 + 1575.1 N, from \
                 PCSA; opensim-models Models/Rajagopal/Rajagopal2016.osim); fibre and tendon \
                 lengths of Stålbom (2008) Table 2's OpenSim soleus, which fit the leg's path; \
                 the fastest shortening of Rajagopal et al.'s muscles, 10 l_Mopt/s",
        max_isometric_force: 6194.8426229508204 + 3115.5147540983598 + 1575.0590163934401,
        optimal_fiber_length: 0.08,
        tendon_slack_length: 0.22,
        pennation_opt: 0.0,
        max_contraction_velocity: 10.0,
        tendon_strain_at_f_iso: None,
        physical: true,
    },
    gait10dof18musc!(0, "hamstrings", "hamstrings_r", false),
    gait10dof18musc!(1, "biceps-femoris-short-head", "bifemsh_r", false),
    gait10dof18musc!(2, "gluteus-maximus", "glut_max_r", false),
    // On the thesis' leg in place of the soleus its sizes (2342 N, 0.10 m fibres on a 0.16 m
    // tendon) happen to land `--scenario physical` inside the published ranges.
    gait10dof18musc!(3, "iliopsoas", "iliopsoas_r", true),
    gait10dof18musc!(4, "rectus-femoris", "rect_fem_r", false),
    gait10dof18musc!(5, "vasti", "vasti_r", false),
    gait10dof18musc!(6, "gastrocnemius", "gastroc_r", false),
    gait10dof18musc!(7, "soleus", "soleus_r", false),
    gait10dof18musc!(8, "tibialis-anterior", "tib_ant_r", false),
];

/// The prefix of the jumper's groups' sets.
pub const GAIT10DOF18MUSC: &str = "gait10dof18musc-";

/// The set of `--scenario physical`: every plantar flexor of the triceps surae in one unit,
/// as the thesis raised F_iso to 7000 N for the other plantar flexors (§5.2).
pub const TRICEPS_SURAE: &str = "triceps-surae";

/// The set called `name`, or an error naming it and the sets there are.
pub fn find(name: &str) -> Result<&'static MuscleSet, String> {
    SETS.iter().find(|s| s.name == name).ok_or_else(|| {
        let names: Vec<&str> = SETS.iter().map(|s| s.name).collect();
        format!(
            "unknown muscle set {name:?}: the sets are {}",
            names.join(", ")
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/jumper.md's table of the file's muscles: (group, file's muscle, F_iso, l_Mopt,
    /// l_T0, φ_opt, fastest shortening) as the docs print them.
    fn documented_groups() -> Vec<(String, String, [f64; 5])> {
        let doc = include_str!("../../../docs/jumper.md");
        let start = doc
            .find("| group (`paths::GROUPS`) | file's muscle |")
            .expect("the muscle table in docs/jumper.md");
        doc[start..]
            .lines()
            .skip(2)
            .take_while(|l| l.starts_with('|'))
            .map(|l| {
                let cells: Vec<&str> = l.split('|').map(str::trim).collect();
                let value = |i: usize| cells[i].parse::<f64>().expect(l);
                (
                    cells[1].to_string(),
                    cells[2].to_string(),
                    [value(4), value(5), value(6), value(7), value(8)],
                )
            })
            .collect()
    }

    #[test]
    fn each_gait10dof18musc_group_is_a_set_of_the_values_docs_jumper_md_gives_from_the_file() {
        let documented = documented_groups();
        assert_eq!(documented.len(), 9);
        let sets: Vec<&MuscleSet> = SETS
            .iter()
            .filter(|s| s.name.starts_with(GAIT10DOF18MUSC))
            .collect();
        assert_eq!(sets.len(), documented.len());
        for (set, (group, muscle, values)) in sets.iter().zip(&documented) {
            assert_eq!(set.name, format!("{GAIT10DOF18MUSC}{group}"));
            assert!(
                set.source.contains(&format!(" {muscle} ")),
                "{}",
                set.source
            );
            let stated = [
                set.max_isometric_force,
                set.optimal_fiber_length,
                set.tendon_slack_length,
                set.pennation_opt,
                set.max_contraction_velocity,
            ];
            assert_eq!(stated, *values, "{}", set.name);
            // v_max 5: the file's 10 l_Mopt/s on the thesis' curve (ending at v_CE = −2).
            assert_eq!(set.v_max(), 5.0);
            assert_eq!(set.physical, group == "iliopsoas", "{}", set.name);
            // The jumper's group is the same record: one home for path and unit.
            let g = crate::jumper::paths::find(group).unwrap();
            assert_eq!(g.opensim_name, muscle);
            assert_eq!(g.max_isometric_force, set.max_isometric_force);
        }
        assert_eq!(
            find("gait10dof18musc-vasti").unwrap().max_isometric_force,
            5000.0
        );
    }

    #[test]
    fn names_are_unique_and_an_unknown_name_is_refused_naming_it() {
        for (i, a) in SETS.iter().enumerate() {
            assert!(SETS[i + 1..].iter().all(|b| b.name != a.name), "{}", a.name);
            assert!(a.max_isometric_force > 0.0 && a.optimal_fiber_length > 0.0);
            assert!(a.tendon_slack_length > 0.0);
            assert!((0.0..=60f64.to_radians()).contains(&a.pennation_opt));
        }
        let e = find("soleus-of-a-giant").unwrap_err();
        assert!(
            e.contains("soleus-of-a-giant") && e.contains("rajagopal2016"),
            "{e}"
        );
    }
}
