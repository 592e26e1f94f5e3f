//! The integration tests of rst-sim, one module per file, built as one test binary
//! (one link of the crate graph instead of one per file: `docs/performance.md`, "Build time").
//! Run one file's tests with `cargo test -p rst-sim --test all <file>::`.

mod run_support;

mod bundled_arms;
mod cli;
mod cooperative;
mod cycle_counts;
mod exit_codes;
mod fuzz;
mod golden;
mod inspect_twist;
mod issue_19_hostile_input;
mod run_bad_scenarios;
mod run_failures;
mod run_formulations;
mod run_recording;
