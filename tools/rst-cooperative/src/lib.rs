#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod figures;
pub mod plots;
pub mod results;
pub mod runs;
pub mod series;
pub mod text;
pub mod write;

pub use rst_report::repo_root;
use std::path::{Path, PathBuf};

/// The template of `docs/cooperative.md`, built into the binary.
pub const TEMPLATE: &str = include_str!("cooperative.md");

/// Where [`generate`] works and writes.
#[derive(Clone, Debug)]
pub struct Paths {
    /// The repository root (scenarios/ and docs/reproduction/ are read there).
    pub root: PathBuf,
    /// The runs' scenario files and recordings (`runs/cooperative/`).
    pub work: PathBuf,
    /// Figures and results.json (`docs/cooperative/`).
    pub out: PathBuf,
    /// The page (`docs/cooperative.md`).
    pub doc: PathBuf,
}

impl Paths {
    /// The default places under `root`.
    pub fn under(root: &Path) -> Self {
        Self {
            root: root.to_path_buf(),
            work: root.join("runs/cooperative"),
            out: root.join("docs/cooperative"),
            doc: root.join("docs/cooperative.md"),
        }
    }
}

/// Make every run, read the recordings back, and write the figures, results.json and the page;
/// the results and the files written.
pub fn generate(paths: &Paths, threads: usize) -> anyhow::Result<(results::Results, Vec<PathBuf>)> {
    use anyhow::Context;
    let setup = setup(&paths.root)?;
    let specs = runs::specs();
    let finished = runs::run_all(&paths.root, &specs, &paths.work, threads)?;
    let mut recorded = std::collections::BTreeMap::new();
    for f in &finished {
        if let Some(mcap) = &f.mcap {
            let s = series::ErrorSeries::read(mcap)
                .with_context(|| format!("run `{}`", f.spec.name))?;
            recorded.insert(f.spec.name.clone(), s);
        }
    }
    let results = results::analyse(&finished, &recorded, &setup)?;
    let written = write::write(&results, &recorded, &paths.out, &paths.doc, TEMPLATE)?;
    Ok((results, written))
}

/// What the results need of the two scenarios (rate, seed, the cooperative scenario's gain, the
/// command's tolerances) and Run 5's numbers from `docs/reproduction/results.json`, if there.
/// The two scenarios must share rate and seed.
pub fn setup(root: &Path) -> anyhow::Result<results::Setup> {
    use anyhow::{anyhow, bail, Context};
    let load = |rel: &str| {
        rst_scenario::Scenario::load(root.join(rel))
            .with_context(|| format!("loading {}", root.join(rel).display()))
    };
    let open = load(runs::OPEN)?;
    let closed = load(runs::CLOSED)?;
    if open.dt_s != closed.dt_s || open.seed != closed.seed {
        bail!(
            "{} and {} differ in period ({} s, {} s) or seed ({}, {})",
            runs::OPEN,
            runs::CLOSED,
            open.dt_s,
            closed.dt_s,
            open.seed,
            closed.seed
        );
    }
    let c = closed
        .coordination
        .as_ref()
        .ok_or_else(|| anyhow!("{} has no cooperative coordination", runs::CLOSED))?;
    let (kp, kr) = (c.params.position_gain_per_s, c.params.attitude_gain_per_s);
    if kp != kr {
        bail!(
            "{}: position gain {kp} /s and attitude gain {kr} /s differ; the sweep sets both",
            runs::CLOSED
        );
    }
    let tolerance = match &c.command {
        rst_scenario::CommandConfig::GoalOriented(g) => results::Tolerance {
            position_m: g
                .position_tol_m
                .ok_or_else(|| anyhow!("{}: no position_tol_m", runs::CLOSED))?,
            angle_deg: g
                .angle_tol_deg
                .ok_or_else(|| anyhow!("{}: no angle_tol_deg", runs::CLOSED))?,
        },
        other => bail!(
            "{}: the object's command is {}, not GoalOriented",
            runs::CLOSED,
            other.name()
        ),
    };
    let reproduction = std::fs::read_to_string(root.join("docs/reproduction/results.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| {
            Some((
                v.pointer("/g/max_position_mm")?.as_f64()?,
                v.pointer("/g/max_attitude_deg")?.as_f64()?,
            ))
        });
    Ok(results::Setup {
        rate_hz: 1.0 / closed.dt_s,
        seed: closed.seed,
        chosen_gain_per_s: kp,
        tolerance,
        reproduction,
    })
}
