//! The integration tests of rst-urdf, one module per file, built as one test binary
//! (one link of the crate graph instead of one per file: `docs/performance.md`, "Build time").
//! Run one file's tests with `cargo test -p rst-urdf --test all <file>::`.

mod oracle;

mod errors;
mod export;
mod general_urdf;
mod models;
mod round_trip;
mod versions;
