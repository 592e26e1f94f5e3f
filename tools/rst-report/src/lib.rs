#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod claims;
pub mod data;
pub mod evidence;
pub mod figures;
pub mod jobs;
pub mod metrics;
pub mod plots;
pub mod specs;
pub mod template;
pub mod write;

use std::path::{Path, PathBuf};

/// The repository root this crate was built in (`tools/rst-report/../..`).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The template of `docs/reproduction.md`, built into the binary.
pub const TEMPLATE: &str = include_str!("../templates/reproduction.md");
