//! The integration tests of rst-resolve-qp, one module per file, built as one test binary.

mod alloc;
mod qp;
mod suite;
