//! `cargo run --release -p rst-cooperative`: the paper's Run 5 beside its cooperative version
//! on four plants (ideal, lag only, Run 5's full plant, bias only) and a sweep of the
//! coordinator's gain; writes `docs/cooperative.md` and `docs/cooperative/` (figures,
//! results.json). The recordings go to `runs/cooperative/`.

use rst_cooperative::{generate, repo_root, Paths};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let started = Instant::now();
    let root = repo_root();
    let paths = Paths::under(&root);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    eprintln!(
        "rst-cooperative: {} runs on {threads} threads into {}",
        rst_cooperative::runs::specs().len(),
        paths.work.display()
    );
    let (results, written) = generate(&paths, threads)?;
    for p in &written {
        println!("{}", p.strip_prefix(&root).unwrap_or(p).display());
    }
    eprintln!(
        "rst-cooperative: {} runs and {} files in {:.1} s",
        results.run_count,
        written.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
