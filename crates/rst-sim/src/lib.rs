#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod cli;
mod error;
pub mod inspect;
pub mod run;
pub mod validate;

pub use cli::{Cli, Command};
pub use error::UsageError;

/// `rst-sim export-urdf MODEL -o ARM.urdf`: write a URDF of any rst model.
fn export_urdf(args: &cli::ExportUrdfArgs, out: &mut dyn Write) -> anyhow::Result<ExitCode> {
    use anyhow::Context;
    let arm = rst_urdf::load_arm(&args.model, &args.urdf.options())
        .with_context(|| format!("cannot load the arm model {}", args.model.display()))?;
    std::fs::write(&args.output, rst_urdf::to_urdf(arm.model()))
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    writeln!(
        out,
        "wrote {} ({} joints)",
        args.output.display(),
        arm.model().dof()
    )
    .context("writing to stdout")?;
    Ok(ExitCode::SUCCESS)
}

/// `rst-sim recover IN.mcap OUT.mcap`: rewrite a cut-short recording with summary and index.
fn recover(args: &cli::RecoverArgs, out: &mut dyn Write) -> anyhow::Result<ExitCode> {
    use anyhow::Context;
    let report = rst_record::recover_file(&args.input, &args.output).with_context(|| {
        format!(
            "recovering {} into {}",
            args.input.display(),
            args.output.display()
        )
    })?;
    let how = if report.input_complete {
        "the input was complete".to_string()
    } else {
        format!(
            "the input stops after {} valid bytes{}",
            report.valid_bytes,
            report
                .stopped_because
                .as_deref()
                .map(|w| format!(" ({w})"))
                .unwrap_or_default()
        )
    };
    writeln!(
        out,
        "recovered {} into {}: {} messages in {} chunks, {} metadata records, {} attachments; {how}",
        args.input.display(),
        args.output.display(),
        report.messages,
        report.chunks,
        report.metadata,
        report.attachments
    )
    .context("writing to stdout")?;
    Ok(ExitCode::SUCCESS)
}

use std::io::Write;
use std::process::ExitCode;

/// The process exit code for an error returned by [`execute`]: the code of a
/// [`run::RunFailure`] (3 not arrived, 4 module failure, 5 write failure, 6 overrun; 129, 130
/// and 143 ended by SIGHUP, SIGINT, SIGTERM), 2 for a [`UsageError`] anywhere in its chain, 1
/// otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    if let Some(f) = e.chain().find_map(|c| c.downcast_ref::<run::RunFailure>()) {
        f.kind.code()
    } else if e.chain().any(|c| c.is::<UsageError>()) {
        2
    } else {
        1
    }
}

/// Run the parsed command line, writing results to `out` and per-file diagnostics to `err`.
/// Returns the exit code for outcomes that are reported rather than raised (a file that does
/// not validate); errors that stop the command are returned.
pub fn execute(cli: &Cli, out: &mut dyn Write, err: &mut dyn Write) -> anyhow::Result<ExitCode> {
    match (&cli.command, &cli.run.scenario) {
        (Some(Command::Validate(args)), _) => validate::command(args, out, err),
        (Some(Command::Inspect(args)), _) => inspect::command(args, out),
        (Some(Command::Recover(args)), _) => recover(args, out),
        (Some(Command::ExportUrdf(args)), _) => export_urdf(args, out),
        (None, Some(_)) => run::command(&cli.run, out),
        (None, None) => Err(UsageError(
            "give a scenario file to run, or a subcommand (see `rst-sim --help`)".into(),
        )
        .into()),
    }
}
