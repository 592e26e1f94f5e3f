//! The shared resolver suite against every criterion, the gradients against central
//! differences, and the law's promises: the POR twist is met, and the null-space step lowers
//! the criterion without moving the POR.

#![allow(clippy::unwrap_used)]

use nalgebra::{DVector, Matrix6xX, Vector6};
use proptest::prelude::*;
use rst_core::{Resolver, TaskCommand};
use rst_kinematics::{jacobian, ArmModel};
use rst_resolve_gradient::{
    manipulability, manipulability_gradient, stops_cost, stops_gradient, Criterion,
    GradientProjection, Params, Term,
};
use rst_testkit::resolver_suite::{self as suite, SuiteOptions};
use rst_testkit::{arb_q, k1607};

fn with(criteria: &[(Criterion, f64)]) -> Params {
    Params {
        criteria: criteria
            .iter()
            .map(|&(criterion, weight)| Term { criterion, weight })
            .collect(),
        ..Params::default()
    }
}

fn factory(criteria: &'static [(Criterion, f64)]) -> impl Fn(&ArmModel) -> Box<dyn Resolver> {
    move |arm| Box::new(GradientProjection::new(arm, &with(criteria)).unwrap())
}

#[test]
fn suite_centers() {
    suite::run_all(
        &factory(&[(Criterion::Centers, 1.0)]),
        &SuiteOptions::exact(),
    );
}

#[test]
fn suite_stops() {
    suite::run_all(
        &factory(&[(Criterion::Stops, 1.0)]),
        &SuiteOptions {
            exact_when_regular: true,
            cases: 60,
        },
    );
}

#[test]
fn suite_manipulability_and_a_weighted_sum() {
    for criteria in [
        &[(Criterion::Manipulability, 1.0)][..],
        &[
            (Criterion::Centers, 0.5),
            (Criterion::Stops, 0.2),
            (Criterion::Manipulability, 2.0),
        ][..],
    ] {
        let make = move |arm: &ArmModel| -> Box<dyn Resolver> {
            Box::new(GradientProjection::new(arm, &with(criteria)).unwrap())
        };
        suite::run_all(
            &make,
            &SuiteOptions {
                exact_when_regular: true,
                cases: 40,
            },
        );
    }
}

/// Central differences of `f` at `q`, step `h`.
fn numeric_gradient(f: impl Fn(&[f64]) -> f64, q: &[f64], h: f64) -> Vec<f64> {
    (0..q.len())
        .map(|k| {
            let (mut a, mut b) = (q.to_vec(), q.to_vec());
            a[k] += h;
            b[k] -= h;
            (f(&a) - f(&b)) / (2.0 * h)
        })
        .collect()
}

/// Poses away from the stops and from singularities, where the criteria are smooth.
fn regular(arm: &ArmModel, q: &[f64]) -> bool {
    let inside = q.iter().zip(arm.joints()).all(|(v, j)| {
        let r = j.high_rad - j.low_rad;
        *v > j.low_rad + 0.05 * r && *v < j.high_rad - 0.05 * r
    });
    let svd = jacobian(arm, q).unwrap().svd(false, false);
    inside && svd.singular_values.min() > 0.05
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn the_manipulability_gradient_matches_central_differences(q in arb_q(&k1607())) {
        let arm = k1607();
        prop_assume!(regular(&arm, &q));
        let jac = jacobian(&arm, &q).unwrap();
        let mut scratch = Matrix6xX::zeros(7);
        let mut g = vec![0.0; 7];
        let w = manipulability_gradient(&jac, &mut scratch, &mut g);
        prop_assert!((w - manipulability(&jac)).abs() <= 1e-12 * w);
        let num = numeric_gradient(|x| manipulability(&jacobian(&arm, x).unwrap()), &q, 1e-6);
        for k in 0..7 {
            prop_assert!((g[k] - num[k]).abs() <= 1e-6 * (1.0 + num[k].abs()),
                "joint {}: analytic {} numeric {}", k + 1, g[k], num[k]);
        }
    }

    #[test]
    fn the_stops_gradient_matches_central_differences(q in arb_q(&k1607())) {
        let arm = k1607();
        prop_assume!(regular(&arm, &q));
        let mut g = vec![0.0; 7];
        stops_gradient(arm.joints(), &q, &mut g);
        let num = numeric_gradient(|x| stops_cost(arm.joints(), x), &q, 1e-6);
        for k in 0..7 {
            prop_assert!((g[k] - num[k]).abs() <= 1e-6 * (1.0 + num[k].abs()),
                "joint {}: analytic {} numeric {}", k + 1, g[k], num[k]);
        }
    }

    /// With no task twist the whole command is the projected step: the POR does not move
    /// (`J qd = 0` to 1e-9) and the criterion falls (`grad H . qd < 0`), for each criterion.
    #[test]
    fn the_step_lowers_the_criterion_without_moving_the_por(q in arb_q(&k1607())) {
        let arm = k1607();
        prop_assume!(regular(&arm, &q));
        let jac = jacobian(&arm, &q).unwrap();
        for criterion in [Criterion::Centers, Criterion::Stops, Criterion::Manipulability] {
            let params = Params { limit_rates: false, ..with(&[(criterion, 1.0)]) };
            let mut r = GradientProjection::new(&arm, &params).unwrap();
            let out = rst_testkit::step_at_rest(&mut r, &arm, &TaskCommand::default(), &q);
            let grad = DVector::from_column_slice(r.gradient(&q, &jac));
            if grad.norm() < 1e-9 {
                continue;
            }
            let por: Vector6<f64> = &jac * &out.qd;
            prop_assert!(por.norm() <= 1e-9, "{criterion:?}: the POR moves at {por:?}");
            prop_assert!(grad.dot(&out.qd) < 0.0, "{criterion:?}: dH/dt = {}", grad.dot(&out.qd));
        }
    }
}

/// A task twist is met exactly alongside the step, and a manipulability step raises `w`
/// over a short self-motion.
#[test]
fn the_task_is_met_and_manipulability_rises() {
    let arm = k1607();
    let mut q: Vec<f64> = [10.0, 60.0, 20.0, -80.0, 30.0, -70.0, 10.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let twist = Vector6::new(0.01, -0.02, 0.005, 0.0, 0.01, 0.0);
    let cmd = TaskCommand {
        twist_por_in_base: twist,
        ..TaskCommand::default()
    };
    let params = with(&[(Criterion::Manipulability, 1.0)]);
    let mut r = GradientProjection::new(&arm, &params).unwrap();
    let out = rst_testkit::step_at_rest(&mut r, &arm, &cmd, &q);
    let jac = jacobian(&arm, &q).unwrap();
    assert!((&jac * &out.qd - twist).norm() <= 1e-9 * twist.norm());
    // self-motion alone, 50 small steps: w climbs
    let w0 = manipulability(&jac);
    for _ in 0..50 {
        let out = rst_testkit::step_at_rest(&mut r, &arm, &TaskCommand::default(), &q);
        for (qi, v) in q.iter_mut().zip(out.qd.iter()) {
            *qi += 0.02 * v;
        }
    }
    let w1 = manipulability(&jacobian(&arm, &q).unwrap());
    assert!(w1 > w0, "manipulability {w0} -> {w1}");
}

#[test]
fn bad_weights_are_refused_naming_the_term() {
    let arm = k1607();
    let e = GradientProjection::new(&arm, &with(&[(Criterion::Stops, -1.0)]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("criteria[0].weight"), "{e}");
    let e = GradientProjection::new(
        &arm,
        &Params {
            gain_per_s: f64::NAN,
            ..Params::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("gain_per_s"), "{e}");
}
