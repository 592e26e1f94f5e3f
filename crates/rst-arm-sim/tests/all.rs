//! The integration tests of rst-arm-sim, one module per file, built as one test binary
//! (one link of the crate graph instead of one per file: `docs/performance.md`, "Build time").
//! Run one file's tests with `cargo test -p rst-arm-sim --test all <file>::`.

mod alloc;
mod hardstops;
mod motor;
mod sensor;
