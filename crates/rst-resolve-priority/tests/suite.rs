//! The shared resolver suite, and the promise of the priorities: a lower level never disturbs
//! a higher one.

#![allow(clippy::unwrap_used)]

use nalgebra::{DVector, Matrix6xX, Vector6};
use proptest::prelude::*;
use rst_core::{Resolver, TaskCommand};
use rst_kinematics::{jacobian, ArmModel};
use rst_resolve_priority::{Params, PriorityTask as T, TaskPriority};
use rst_testkit::resolver_suite::{self as suite, SuiteOptions};
use rst_testkit::{arb_q, k1607};

fn stack(tasks: &[T]) -> Params {
    Params {
        tasks: tasks.to_vec(),
        limit_rates: false,
        ..Params::default()
    }
}

#[test]
fn suite_default_stack() {
    let make = |arm: &ArmModel| -> Box<dyn Resolver> {
        Box::new(TaskPriority::new(arm, &Params::default()).unwrap())
    };
    suite::run_all(&make, &SuiteOptions::exact());
}

#[test]
fn suite_pose_then_centres() {
    let make = |arm: &ArmModel| -> Box<dyn Resolver> {
        let p = Params {
            tasks: vec![T::Pose, T::Centers],
            ..Params::default()
        };
        Box::new(TaskPriority::new(arm, &p).unwrap())
    };
    suite::run_all(
        &make,
        &SuiteOptions {
            exact_when_regular: true,
            cases: 60,
        },
    );
}

fn rates(arm: &ArmModel, p: &Params, q: &[f64], twist: Vector6<f64>) -> DVector<f64> {
    let mut r = TaskPriority::new(arm, p).unwrap();
    let cmd = TaskCommand {
        twist_por_in_base: twist,
        ..TaskCommand::default()
    };
    rst_testkit::step_at_rest(&mut r, arm, &cmd, q).qd
}

fn regular(jac: &Matrix6xX<f64>) -> bool {
    jac.clone().svd(false, false).singular_values.min() > 0.05
}

fn arb_twist() -> impl Strategy<Value = Vector6<f64>> {
    proptest::collection::vec(-0.05..0.05f64, 6).prop_map(|v| Vector6::from_column_slice(&v))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Adding lower levels changes nothing of a higher level's velocity, to 1e-9: the POR
    /// position of `[Position]` is that of `[Position, Orientation]` and of `[Position,
    /// Orientation, Centers]`; the whole twist of `[Position, Orientation]` is that of
    /// `[Position, Orientation, Centers]`; and each meets its own velocity where it can.
    #[test]
    fn a_lower_level_never_disturbs_a_higher_one(q in arb_q(&k1607()), twist in arb_twist(), gain in 0.0..5.0f64) {
        let arm = k1607();
        let jac = jacobian(&arm, &q).unwrap();
        prop_assume!(regular(&jac));
        let pos = rates(&arm, &stack(&[T::Position]), &q, twist);
        let pos_ori = rates(&arm, &stack(&[T::Position, T::Orientation]), &q, twist);
        let all = rates(&arm, &Params { gain_per_s: gain, ..stack(&[T::Position, T::Orientation, T::Centers]) }, &q, twist);
        let v = |qd: &DVector<f64>| (&jac * qd).fixed_rows::<3>(0).into_owned();
        let x = |qd: &DVector<f64>| &jac * qd;
        let lin = twist.fixed_rows::<3>(0).into_owned();
        for qd in [&pos, &pos_ori, &all] {
            prop_assert!((v(qd) - lin).norm() <= 1e-9, "POR velocity {:?} for {:?}", v(qd), lin);
        }
        prop_assert!((x(&all) - x(&pos_ori)).norm() <= 1e-9);
        prop_assert!((x(&pos_ori) - twist).norm() <= 1e-9, "the whole twist is met");
        // the centring level moved the joints (in the self-motion) unless its gain is zero
        if gain > 0.1 {
            prop_assert!((&all - &pos_ori).norm() > 0.0);
        }
    }

    /// Orientation first: the angular velocity is met exactly, the position as far as it can.
    #[test]
    fn the_order_of_the_levels_decides(q in arb_q(&k1607()), twist in arb_twist()) {
        let arm = k1607();
        let jac = jacobian(&arm, &q).unwrap();
        prop_assume!(regular(&jac));
        let ori = rates(&arm, &stack(&[T::Orientation]), &q, twist);
        let w = (&jac * &ori).fixed_rows::<3>(3).into_owned();
        prop_assert!((w - twist.fixed_rows::<3>(3)).norm() <= 1e-9);
        // the minimum-norm solution of the orientation rows alone: orthogonal to their null space
        let n = jac.fixed_rows::<3>(3).into_owned().svd(true, true);
        let v_t = n.v_t.unwrap();
        let row_space_part = v_t.transpose() * (&v_t * &ori);
        prop_assert!((row_space_part - &ori).norm() <= 1e-9 * (1.0 + ori.norm()));
    }
}

#[test]
fn bad_parameters_are_refused_naming_the_field() {
    let arm = k1607();
    for (p, field) in [
        (
            Params {
                gain_per_s: -1.0,
                ..Params::default()
            },
            "gain_per_s",
        ),
        (
            Params {
                condition_warning: 0.5,
                ..Params::default()
            },
            "condition_warning",
        ),
    ] {
        let e = TaskPriority::new(&arm, &p).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}
