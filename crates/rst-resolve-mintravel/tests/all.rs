//! The integration tests of rst-resolve-mintravel, one module per file, built as one test binary.

mod alloc;
mod suite;
