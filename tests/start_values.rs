//! The model descriptions' start values are the thesis' tables, as the physics crate states
//! them: the muscle's are Table 2's default set, the leg's Table 3 with the Appendix's path.

use dropjump_fmu::fmu::musculotendon_unit::interface::start;
use dropjump_fmu::fmu::FootShank;
use dropjump_physics::foot_shank::{Leg, TorqueModel};
use dropjump_physics::muscle_sets::{find, DEFAULT};

#[test]
fn the_default_set_is_the_muscle_fmus_start_values() {
    let d = find(DEFAULT).unwrap();
    assert_eq!(
        (
            d.max_isometric_force,
            d.optimal_fiber_length,
            d.tendon_slack_length,
            d.v_max()
        ),
        (start::F_ISO, start::L_MOPT, start::L_T0, start::V_MAX)
    );
    assert_eq!(d.pennation_opt, 0.0);
}

#[test]
fn the_leg_fmus_start_values_are_the_thesis_leg() {
    assert_eq!(FootShank::start_leg(), Leg::thesis(TorqueModel::Thesis));
}
