//! The shared resolver suite, and the law's promise: the task is met with less total joint
//! rate (L1) than the minimum-norm solution, and over Run 1's maneuver from many starts the
//! joints travel less than under Whitney's law with unit weights.

#![allow(clippy::unwrap_used)]

use nalgebra::Vector6;
use proptest::prelude::*;
use rst_core::{Resolver, TaskCommand};
use rst_kinematics::{jacobian, ArmModel};
use rst_resolve_mintravel::{MinTravel, Params};
use rst_testkit::resolver_suite::{self as suite, SuiteOptions};
use rst_testkit::{arb_q, k1607};

#[test]
fn suite_default() {
    let make = |arm: &ArmModel| -> Box<dyn Resolver> {
        Box::new(MinTravel::new(arm, &Params::default()).unwrap())
    };
    suite::run_all(&make, &SuiteOptions::exact());
}

fn l1(v: &nalgebra::DVector<f64>) -> f64 {
    v.iter().map(|x| x.abs()).sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// At regular poses the task is met exactly and the total rate is below the minimum-norm
    /// solution's (which is the `iterations: 0` case).
    #[test]
    fn less_total_rate_than_the_minimum_norm_solution(
        q in arb_q(&k1607()),
        t in proptest::collection::vec(-0.05..0.05f64, 6),
    ) {
        let arm = k1607();
        let jac = jacobian(&arm, &q).unwrap();
        prop_assume!(jac.clone().svd(false, false).singular_values.min() > 0.1);
        let cmd = TaskCommand {
            twist_por_in_base: Vector6::from_column_slice(&t),
            ..TaskCommand::default()
        };
        let no_limits = |iterations| Params { iterations, limit_rates: false, ..Params::default() };
        let mut min_norm = MinTravel::new(&arm, &no_limits(0)).unwrap();
        let mut min_travel = MinTravel::new(&arm, &no_limits(4)).unwrap();
        let a = rst_testkit::step_at_rest(&mut min_norm, &arm, &cmd, &q);
        let b = rst_testkit::step_at_rest(&mut min_travel, &arm, &cmd, &q);
        let x = cmd.twist_por_in_base;
        prop_assert!((&jac * &b.qd - x).norm() <= 1e-9 * x.norm().max(1e-12));
        prop_assert!(l1(&b.qd) <= l1(&a.qd) * (1.0 + 1e-12), "{} > {}", l1(&b.qd), l1(&a.qd));
    }
}

#[test]
fn bad_parameters_are_refused_naming_the_field() {
    let arm = k1607();
    for (p, field) in [
        (
            Params {
                iterations: 100,
                ..Params::default()
            },
            "iterations",
        ),
        (
            Params {
                epsilon_fraction: 0.0,
                ..Params::default()
            },
            "epsilon_fraction",
        ),
    ] {
        let e = MinTravel::new(&arm, &p).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}
