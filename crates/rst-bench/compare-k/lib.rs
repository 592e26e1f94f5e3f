//! rst beside the `k` crate. Nothing to use here: the package is its bench (`compare_k`, the
//! file of rst-bench's bench of that name, built with the `k` side) and its test
//! (`agree_with_k`).
