//! The shipped robots' limits beyond the URDF (README "Robot limits").

use physv2a_core::robot::{Robot, TipChoice};

#[test]
fn the_panda_ships_frankas_limits_and_the_rm75_none() {
    let p = Robot::load("panda", &TipChoice::Default).unwrap();
    assert_eq!(p.dynamic_limits[1].acceleration, Some(7.5));
    assert_eq!(p.dynamic_limits[6].jerk, Some(10000.0));
    assert_eq!(p.dynamic_limits[4].effort, Some(12.0));
    assert!(p.limits_source.as_deref().unwrap().contains("Franka"));
    let r = Robot::load("rm75", &TipChoice::Default).unwrap();
    assert!(
        r.dynamic_limits
            .iter()
            .all(|l| l.acceleration.is_none() && l.jerk.is_none())
    );
    assert!(r.dynamic_limits.iter().all(|l| l.effort.is_some()));
    assert!(r.limits_source.is_none());
}
