//! Commands at the extremes: a twist far beyond what the arm can do is still resolved in its
//! direction, at the joint rate limits (issue 19: a jog at 1e308 m/s once gave zero rates).

#![allow(clippy::unwrap_used)]

use rst_core::TaskCommand;
use rst_resolve::{Params, Whitney};

#[test]
fn a_huge_twist_is_resolved_at_the_rate_limits_in_its_direction() {
    let arm = rst_testkit::k1607();
    let q: Vec<f64> = [10.0, 60.0, 20.0, -80.0, 30.0, -70.0, 10.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let jac = rst_kinematics::jacobian(&arm, &q).unwrap();
    let direction = nalgebra::Vector6::new(0.6, -0.8, 0.0, 0.0, 0.0, 0.0);
    let limits: Vec<f64> = arm.joints().iter().map(|j| j.rate_limit_rad_s).collect();
    for speed in [1e3, 1e150, 1e300, 1e308] {
        let mut r = Whitney::new(&arm, &Params::default()).unwrap();
        let cmd = TaskCommand {
            twist_por_in_base: direction * speed,
            ..TaskCommand::default()
        };
        let out = rst_testkit::step_at_rest(&mut r, &arm, &cmd, &q);
        assert!(
            out.qd.iter().all(|v| v.is_finite()),
            "{speed:e}: {:?}",
            out.qd
        );
        let fastest = out
            .qd
            .iter()
            .zip(&limits)
            .map(|(v, l)| v.abs() / l)
            .fold(0.0, f64::max);
        assert!(
            (fastest - 1.0).abs() < 1e-9,
            "{speed:e}: the fastest joint at {fastest} of its limit"
        );
        let v = &jac * &out.qd;
        let cos = v.dot(&direction) / v.norm();
        assert!(
            cos > 1.0 - 1e-9,
            "{speed:e}: J qd = {v:?} is not along the command"
        );
        assert!(out.diagnostics.rate_scale <= 1.0, "{speed:e}");
    }
}
