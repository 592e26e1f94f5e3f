//! The shared resolver suite, with the default bounds (the model's rate limits, the stops less
//! 1 deg over the suite's 0.08 s period).

#![allow(clippy::unwrap_used)]

use rst_core::Resolver;
use rst_kinematics::ArmModel;
use rst_resolve_qp::{Params, Qp};
use rst_testkit::resolver_suite::{self as suite, SuiteOptions};

fn make(arm: &ArmModel) -> Box<dyn Resolver> {
    Box::new(Qp::new(arm, &Params::default()).unwrap())
}

#[test]
fn suite_default() {
    suite::run_all(&make, &SuiteOptions::exact());
}

#[test]
fn stress_poses_stay_finite() {
    // every pose with a 10 m/s twist runs the QP: 4000 poses, not the 1e5 of the others
    assert!(suite::stress_k1607(&make, 4_000) > 800);
}

#[test]
fn bad_parameters_are_refused_naming_the_field() {
    let arm = rst_testkit::k1607();
    for (p, field) in [
        (
            Params {
                margin_deg: -1.0,
                ..Params::default()
            },
            "margin_deg",
        ),
        (
            Params {
                max_damping: f64::NAN,
                ..Params::default()
            },
            "max_damping",
        ),
    ] {
        let e = Qp::new(&arm, &p).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}
