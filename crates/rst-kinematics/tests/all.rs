//! The integration tests of rst-kinematics, one module per file, built as one test binary
//! (one link of the crate graph instead of one per file: `docs/performance.md`, "Build time").
//! Run one file's tests with `cargo test -p rst-kinematics --test all <file>::`.

mod bad_models;
mod dh_vs_axes;
mod jacobian_fd;
mod k1607;
mod no_alloc;
