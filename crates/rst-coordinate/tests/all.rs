//! The integration tests of rst-coordinate, one module per file, built as one test binary.

mod coordinator;
mod joint;
mod space;
