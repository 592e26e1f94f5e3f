//! The shared resolver test suite (rst_testkit::resolver_suite) against Whitney's law with each
//! weighting scheme (issue 3, acceptance 5).

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use rst_core::Resolver;
use rst_kinematics::ArmModel;
use rst_resolve::{Params, Weighting, Whitney};
use rst_testkit::resolver_suite::{self as suite, SuiteOptions};

fn with(weights: Weighting) -> impl Fn(&ArmModel) -> Box<dyn Resolver> {
    move |arm: &ArmModel| {
        let weights = match &weights {
            // sized to the arm: joint 2 (index 1) heavy, as in the paper's Run 3 pattern
            Weighting::Constant(_) => {
                let mut w = vec![1.0; arm.dof()];
                w[1] = 100.0;
                w[arm.dof() - 2] = 100.0;
                Weighting::Constant(w)
            }
            other => other.clone(),
        };
        Box::new(
            Whitney::new(
                arm,
                &Params {
                    weights,
                    ..Params::default()
                },
            )
            .unwrap(),
        )
    }
}

fn unity(arm: &ArmModel) -> Box<dyn Resolver> {
    Box::new(Whitney::new(arm, &Params::default()).unwrap())
}

#[test]
fn suite_constraint_met() {
    suite::constraint_met(&unity, &SuiteOptions::exact());
}

#[test]
fn suite_finite_everywhere() {
    suite::finite_everywhere(&unity, &SuiteOptions::exact());
}

#[test]
fn suite_rate_limits_respected() {
    suite::rate_limits_respected(&unity, &SuiteOptions::exact());
}

#[test]
fn suite_diagnostics_filled() {
    suite::diagnostics_filled(&unity, &SuiteOptions::exact());
}

#[test]
fn suite_stops_reported() {
    suite::stops_reported(&unity, &SuiteOptions::exact());
}

#[test]
fn suite_mask_respected() {
    suite::mask_respected(&unity, &SuiteOptions::exact());
}

#[test]
fn suite_non_finite_dof_and_determinism() {
    let o = SuiteOptions::exact();
    suite::non_finite_input(&unity, &o);
    suite::dof_mismatch_is_an_error(&unity, &o);
    suite::deterministic(&unity, &o);
}

/// Cheap and exact diagnostics give the same command bit for bit (the weighting schemes and
/// the locking at stops run the same check within `run_all` below).
#[test]
fn suite_cheap_matches_exact() {
    suite::cheap_matches_exact(&unity, &SuiteOptions::exact());
}

/// Every weighting scheme passes the whole suite. Weighted schemes are not "exact when
/// regular" in the unweighted sense (heavy weights can make `J A^-1/2` ill-conditioned and
/// damped), so they are held to the generic promises.
#[test]
fn suite_every_weighting_scheme() {
    let o = SuiteOptions {
        exact_when_regular: false,
        cases: 60,
    };
    for w in [
        Weighting::Constant(vec![]),
        Weighting::Dynamic { max_ratio: 100.0 },
        Weighting::JointLimit { max_weight: 1e8 },
    ] {
        suite::run_all(&with(w), &o);
    }
}

/// Locking joints at a stop keeps every promise of the suite.
#[test]
fn suite_lock_at_stop() {
    let make = |arm: &ArmModel| -> Box<dyn Resolver> {
        Box::new(
            Whitney::new(
                arm,
                &Params {
                    lock_at_stop: true,
                    ..Params::default()
                },
            )
            .unwrap(),
        )
    };
    suite::run_all(
        &make,
        &SuiteOptions {
            exact_when_regular: false,
            cases: 60,
        },
    );
}
