//! The integration tests of rst-resolve, one module per file, built as one test binary
//! (one link of the crate graph instead of one per file: `docs/performance.md`, "Build time").
//! Run one file's tests with `cargo test -p rst-resolve --test all <file>::`.

mod alloc;
mod params_ron;
mod properties;
mod run4;
mod singular;
mod suite;
