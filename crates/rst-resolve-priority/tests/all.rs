//! The integration tests of rst-resolve-priority, one module per file, built as one test binary.

mod alloc;
mod suite;
