//! The integration tests of rst-exec, one module per file, built as one test binary
//! (one link of the crate graph instead of one per file: `docs/performance.md`, "Build time").
//! Run one file's tests with `cargo test -p rst-exec --test all <file>::`.

mod common;

mod alloc;
mod coordinated;
mod exec;
mod failures;
mod graph;
mod joint_coordinated;
