//! The integration tests of rst-command, one module per file, built as one test binary
//! (one link of the crate graph instead of one per file: `docs/performance.md`, "Build time").
//! Run one file's tests with `cargo test -p rst-command --test all <file>::`.

mod common;

mod alloc;
mod closed_loop;
mod goal_source;
