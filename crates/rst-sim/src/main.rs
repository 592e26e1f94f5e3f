//! The `rst-sim` binary: parses the command line and hands it to [`rst_sim::execute`].
//!
//! Exit codes (`docs/cli.md`): 0 success; 1 a failure (a file that does not validate, a model
//! that does not load); 2 invalid input (bad arguments, an invalid scenario); 3 a run in which
//! some arm stalled or did not arrive; 4 a module failure; 5 a write failure; 6 a real-time
//! overrun with the `Abort` policy; 129 SIGHUP, 130 SIGINT, 143 SIGTERM.
//!
//! Logs: `RUST_LOG` selects tracing output on stderr by target and level, comma separated
//! (`RUST_LOG=debug`, `RUST_LOG=rst_exec=debug,warn`); the default shows warnings and errors.
//! Span and field filters (`[span{field}]`) are not taken: the simple target filter keeps the
//! regular-expression engine out of the build.

use clap::Parser;
use std::process::ExitCode;
use tracing_subscriber::filter::{LevelFilter, Targets};
use tracing_subscriber::prelude::*;

fn main() -> ExitCode {
    let cli = rst_sim::Cli::parse();
    let filter = match std::env::var("RUST_LOG") {
        Ok(spec) if !spec.trim().is_empty() => spec.parse::<Targets>().unwrap_or_else(|e| {
            eprintln!("warning: RUST_LOG={spec:?} is not a target filter ({e}); showing warnings");
            Targets::new().with_default(LevelFilter::WARN)
        }),
        _ => Targets::new().with_default(LevelFilter::WARN),
    };
    tracing_subscriber::registry()
        .with(
            tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                // no colour codes in a file or a pipe
                .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
                .without_time()
                .with_filter(filter),
        )
        .init();
    // Unlocked handles: the run's threads (progress bar, tracing) write to stderr too, and a
    // lock held here for the whole command would freeze them.
    let mut out = std::io::stdout();
    let mut err = std::io::stderr();
    match rst_sim::execute(&cli, &mut out, &mut err) {
        Ok(code) => code,
        Err(e) if closed_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(rst_sim::exit_code(&e))
        }
    }
}

/// True when the error is a write to a closed pipe (`rst-sim inspect ... | head`): the reader
/// has what it wanted, so this is not a failure.
fn closed_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
