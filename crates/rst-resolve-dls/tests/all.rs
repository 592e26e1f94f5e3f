//! The integration tests of rst-resolve-dls, one module per file, built as one test binary
//! (one link of the crate graph instead of one per file: `docs/performance.md`, "Build time").
//! Run one file's tests with `cargo test -p rst-resolve-dls --test all <file>::`.

mod alloc;
mod suite;
