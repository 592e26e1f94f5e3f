//! Builds rst-bench's `compare_k` bench with the `k` crate's side (`#[cfg(rst_compare_k)]`).
fn main() {
    println!("cargo::rustc-check-cfg=cfg(rst_compare_k)");
    println!("cargo::rustc-cfg=rst_compare_k");
}
