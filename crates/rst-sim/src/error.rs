//! The error of a command line mistake that clap cannot see.

/// A mistake in the command line that clap cannot see (it needs the model or the scenario):
/// exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);
