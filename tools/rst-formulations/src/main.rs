//! `cargo run --release -p rst-formulations [-- STARTS]`: every formulation on the same start
//! poses of Run 1's maneuver and of a closed path (out and back), with the metrics users of
//! redundant arms compare (joint travel, nearest approach to a stop, smallest singular value,
//! arrival time, joint drift after the closed path); writes `docs/formulations.md` and its
//! figure `docs/formulations/travel_drift.svg`.

use anyhow::Context;
use rst_formulations::{compare, write_page, FORMULATIONS};

fn main() -> anyhow::Result<()> {
    let starts: usize = match std::env::args().nth(1) {
        Some(s) => s.parse().context("STARTS: a number of start poses")?,
        None => 200,
    };
    let root = rst_testkit::workspace_root();
    let rows = compare(&root, FORMULATIONS, starts)?;
    write_page(&root.join("docs"), &rows, starts)?;
    println!(
        "wrote docs/formulations.md: {} formulations, {starts} starts, 2 paths",
        FORMULATIONS.len()
    );
    Ok(())
}
