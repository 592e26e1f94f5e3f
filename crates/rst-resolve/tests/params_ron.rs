//! The RON forms of `Params` as a scenario writes them (the scenario's `ResolverConfig` wraps
//! them in a `Whitney(..)` variant; the loader enables `UNWRAP_VARIANT_NEWTYPES`).

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use rst_core::source::from_ron_str;
use rst_resolve::{Params, Weighting, Whitney};
use serde::Deserialize;

/// Stand-in for rst-scenario's `ResolverConfig`.
#[derive(Debug, Deserialize)]
enum ResolverConfig {
    Whitney(Params),
}

fn parse(text: &str) -> Params {
    match from_ron_str::<ResolverConfig>("test.ron", text) {
        Ok(ResolverConfig::Whitney(p)) => p,
        Err(e) => panic!("{text}: {e}"),
    }
}

#[test]
fn issue_example_parses_to_run2_weights_with_defaults() {
    let p = parse("Whitney(weights: Constant([1,1,1,1,1,100,1]))");
    assert_eq!(
        p,
        Params {
            weights: Weighting::Constant(vec![1.0, 1.0, 1.0, 1.0, 1.0, 100.0, 1.0]),
            ..Params::default()
        }
    );
}

#[test]
fn every_weighting_form_parses() {
    assert_eq!(parse("Whitney()"), Params::default());
    assert_eq!(parse("Whitney(weights: Unity)").weights, Weighting::Unity);
    assert_eq!(
        parse("Whitney(weights: Dynamic())").weights,
        Weighting::Dynamic { max_ratio: 100.0 }
    );
    assert_eq!(
        parse("Whitney(weights: Dynamic(max_ratio: 50))").weights,
        Weighting::Dynamic { max_ratio: 50.0 }
    );
    assert_eq!(
        parse("Whitney(weights: JointLimit())").weights,
        Weighting::JointLimit { max_weight: 1e8 }
    );
    assert_eq!(
        parse("Whitney(weights: JointLimit(max_weight: 1e6))").weights,
        Weighting::JointLimit { max_weight: 1e6 }
    );
    assert_eq!(
        parse("Whitney(weights: Inertia)").weights,
        Weighting::Inertia
    );
    let p = parse(
        "Whitney(weights: Unity, damping_threshold: 0.1, max_damping: 0.02, condition_warning: 500, \
         residual_tolerance: 1e-8, limit_rates: false, stop_tolerance_rad: 0.0, lock_at_stop: true)",
    );
    assert_eq!(p.damping_threshold, 0.1);
    assert_eq!(p.max_damping, 0.02);
    assert_eq!(p.condition_warning, 500.0);
    assert_eq!(p.residual_tolerance, 1e-8);
    assert!(!p.limit_rates && p.lock_at_stop);
    assert_eq!(p.stop_tolerance_rad, 0.0);
}

#[test]
fn serialised_params_parse_back() {
    for weights in [
        Weighting::Unity,
        Weighting::Constant(vec![1.0, 2.5]),
        Weighting::Dynamic { max_ratio: 30.0 },
        Weighting::JointLimit { max_weight: 1e5 },
        Weighting::Inertia,
    ] {
        let p = Params {
            weights,
            lock_at_stop: true,
            ..Params::default()
        };
        let text = format!(
            "Whitney({})",
            ron::to_string(&p)
                .unwrap()
                .trim_start_matches('(')
                .trim_end_matches(')')
        );
        assert_eq!(parse(&text), p, "{text}");
    }
}

#[test]
fn typos_fail_with_position_and_the_valid_names() {
    let e = from_ron_str::<ResolverConfig>("s.ron", "Whitney(wieghts: Unity)")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("s.ron:1:9:"), "{e}");
    assert!(
        e.contains("wieghts") && e.contains("weights") && e.contains("damping_threshold"),
        "{e}"
    );
    let e = from_ron_str::<ResolverConfig>("s.ron", "Whitney(weights: Dinamic())")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("Dinamic") && e.contains("Dynamic") && e.contains("JointLimit"),
        "{e}"
    );
}

#[test]
fn invalid_values_are_rejected_naming_the_field() {
    let arm = rst_testkit::k1607();
    let bad = |p: Params, field: &str| match Whitney::new(&arm, &p) {
        Err(rst_core::ModuleError::InvalidParam { field: f, reason }) => {
            assert_eq!(f, field, "{reason}")
        }
        other => panic!("expected an invalid `{field}`, got {:?}", other.map(|_| ())),
    };
    bad(
        Params {
            weights: Weighting::Constant(vec![1.0; 6]),
            ..Params::default()
        },
        "weights",
    );
    bad(
        Params {
            weights: Weighting::Constant(vec![1.0, 1.0, -1.0, 1.0, 1.0, 1.0, 1.0]),
            ..Params::default()
        },
        "weights[2]",
    );
    bad(
        Params {
            weights: Weighting::Dynamic { max_ratio: 0.5 },
            ..Params::default()
        },
        "weights.max_ratio",
    );
    bad(
        Params {
            damping_threshold: f64::NAN,
            ..Params::default()
        },
        "damping_threshold",
    );
    bad(
        Params {
            max_damping: -1.0,
            ..Params::default()
        },
        "max_damping",
    );
    bad(
        Params {
            condition_warning: 1.0,
            ..Params::default()
        },
        "condition_warning",
    );
    bad(
        Params {
            stop_tolerance_rad: -1e-3,
            ..Params::default()
        },
        "stop_tolerance_rad",
    );
    // Inertia weighting on a model without inertias.
    match Whitney::new(
        &rst_testkit::chain(7),
        &Params {
            weights: Weighting::Inertia,
            ..Params::default()
        },
    ) {
        Err(rst_core::ModuleError::InvalidParam { field, reason }) => {
            assert_eq!(field, "weights");
            assert!(
                reason.contains("inertia_kg_m2") && reason.contains("joint 1"),
                "{reason}"
            );
        }
        other => panic!("expected an invalid `weights`, got {:?}", other.map(|_| ())),
    }
}

/// `Inertia` weighting takes the model's `inertia_kg_m2` (the shipped K-1607 estimates),
/// normalised to a largest weight of 1, and still meets the task.
#[test]
fn inertia_weighting_uses_the_model_inertias() {
    use rst_core::TaskCommand;
    let arm = rst_testkit::k1607();
    let inertias: Vec<f64> = arm
        .joints()
        .iter()
        .map(|j| j.inertia_kg_m2.unwrap())
        .collect();
    let axes: Vec<f64> = rst_testkit::k1607_axes()
        .joints()
        .iter()
        .map(|j| j.inertia_kg_m2.unwrap())
        .collect();
    assert_eq!(
        inertias, axes,
        "both K-1607 model files carry the same inertias"
    );
    let max = inertias.iter().copied().fold(0.0, f64::max);
    // Default parameters: with the weights normalised to a largest weight of 1, a weight ratio
    // of 3300 does not trigger the damping at this regular pose.
    let params = Params {
        weights: Weighting::Inertia,
        ..Params::default()
    };
    let mut r = Whitney::new(&arm, &params).unwrap();
    let q: Vec<f64> = [10.0, 60.0, 20.0, -80.0, 30.0, -70.0, 10.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let cmd = TaskCommand {
        twist_por_in_base: nalgebra::Vector6::new(0.01, 0.02, -0.01, 0.0, 0.01, 0.0),
        ..TaskCommand::default()
    };
    let out = rst_testkit::step_at_rest(&mut r, &arm, &cmd, &q);
    for (w, inertia) in out.diagnostics.weights.iter().zip(&inertias) {
        approx::assert_relative_eq!(*w, inertia / max, max_relative = 1e-15);
    }
    assert!(
        out.diagnostics.reasons.is_empty(),
        "{:?}",
        out.diagnostics.reasons
    );
    let jac = rst_kinematics::jacobian(&arm, &q).unwrap();
    assert!((jac * &out.qd - cmd.twist_por_in_base).norm() < 1e-9 * cmd.twist_por_in_base.norm());
}
