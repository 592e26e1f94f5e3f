# Developer commands; `just ci` is exactly what CI runs (.ci/run).

# list the recipes
default:
    @just --list

# format every crate
fmt:
    cargo fmt --all

# clippy on everything, warnings are errors
lint:
    cargo fmt --all --check
    cargo clippy --workspace --all-targets --all-features -- -D warnings

# the workspace tests (the README's test command)
test:
    cargo test --workspace --all-features

# API docs, warnings are errors
doc:
    RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps

# check every model and scenario file under scenarios/
scenarios:
    find scenarios -name '*.ron' -print0 | sort -z | xargs -0 cargo run -q -p rst-sim -- validate

# run the criterion benches (release)
bench:
    cargo bench --workspace --all-features

# rst beside the `k` crate: the agreement test and compare_k with k's side (a package outside
# the workspace, so that no workspace build compiles k)
compare-k:
    cargo test --manifest-path crates/rst-bench/compare-k/Cargo.toml --target-dir target
    cargo bench --manifest-path crates/rst-bench/compare-k/Cargo.toml --target-dir target

# what CI runs
ci:
    bash .ci/run

# regenerate docs/reproduction/ and docs/reproduction.md from the paper's runs (tools/rst-report)
reproduce:
    cargo run --release -p rst-report
