//! The integration tests of rst-resolve-gradient, one module per file, built as one test binary.

mod alloc;
mod suite;
