//! The integration tests of rst-scenario, one module per file, built as one test binary
//! (one link of the crate graph instead of one per file: `docs/performance.md`, "Build time").
//! Run one file's tests with `cargo test -p rst-scenario --test all <file>::`.

mod coordination;
mod error_fields;
mod urdf_arm;
