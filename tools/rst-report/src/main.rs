//! `rst-report`: run the paper's Runs 1 to 5 and their variants, read the recordings back and
//! write docs/reproduction/ (figures, Table 1, results.json) and docs/reproduction.md.

use anyhow::Context;
use clap::Parser;
use rst_report::evidence::Evidence;
use rst_report::write::Outputs;
use rst_report::{claims, specs, write};
use std::path::PathBuf;
use std::time::Instant;

/// Reproduce the paper's Runs 1 to 5, Table 1 and Figures 6 to 9 from rst's own runs.
#[derive(Debug, Parser)]
#[command(name = "rst-report", version)]
struct Args {
    /// Repository root (scenarios/ and docs/ are found there).
    #[arg(long, value_name = "DIR")]
    root: Option<PathBuf>,
    /// Where the runs' scenarios and MCAP recordings go (default ROOT/runs/reproduction).
    #[arg(long, value_name = "DIR")]
    runs: Option<PathBuf>,
    /// Where figures and tables go (default ROOT/docs/reproduction).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// The document filled from the template (default ROOT/docs/reproduction.md).
    #[arg(long, value_name = "FILE")]
    doc: Option<PathBuf>,
    /// Runs at a time (default: the number of cores).
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let started = Instant::now();
    let root = args.root.unwrap_or_else(rst_report::repo_root);
    let runs_dir = args.runs.unwrap_or_else(|| root.join("runs/reproduction"));
    let threads = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let specs = specs::specs(&root, true);
    eprintln!(
        "rst-report: {} runs on {threads} threads into {}",
        specs.len(),
        runs_dir.display()
    );
    let ev = Evidence::collect(&specs, &runs_dir, threads)?;
    eprintln!(
        "rst-report: runs done in {:.1} s, analysing",
        started.elapsed().as_secs_f64()
    );
    let results = claims::analyse(&ev)?;
    let out = Outputs {
        dir: args.out.unwrap_or_else(|| root.join("docs/reproduction")),
        doc: Some(
            args.doc
                .unwrap_or_else(|| root.join("docs/reproduction.md")),
        ),
        template: rst_report::TEMPLATE.to_string(),
    };
    let written = write::write(&ev, &results, &out).context("writing the report")?;
    for p in &written {
        println!("{}", p.display());
    }
    eprintln!(
        "rst-report: {} files in {:.1} s",
        written.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
