//! The integration tests of rst-record, one module per file, built as one test binary
//! (one link of the crate graph instead of one per file: `docs/performance.md`, "Build time").
//! Run one file's tests with `cargo test -p rst-record --test all <file>::`.

mod common;

mod alloc;
mod cooperation;
mod record;
mod recover;
