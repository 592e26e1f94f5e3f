//! The runs: the paper's Run 5 (`scenarios/dual_arm.ron`, open loop between the arms) and its
//! cooperative version (`scenarios/dual_arm_cooperative.ron`, the loop closed by the
//! coordinator) with the plant of both arms replaced, and the cooperative run at other gains.
//! Each variant is written as a scenario file to the work folder (model paths absolute, so
//! `rst-sim` can rerun it; [`rst_report::jobs::variant_base`]) and run in-process through
//! [`rst_sim::run::run`], several at a time ([`rst_report::jobs::run_parallel`]).

use anyhow::{anyhow, bail, Context};
use rst_report::jobs::{run_parallel, scenario_text, variant_base};
use rst_scenario::coordination::GainsFile;
use rst_scenario::{CoordinationFile, PlantConfig, Scenario};
use rst_sim::run::{self, Output, RunOptions, RunSummary};
use std::path::{Path, PathBuf};

/// The open-loop Run 5, relative to the repository root.
pub const OPEN: &str = "scenarios/dual_arm.ron";
/// Its cooperative version, relative to the repository root.
pub const CLOSED: &str = "scenarios/dual_arm_cooperative.ron";

/// The gains of the sweep \[1/s\], position and attitude alike (at 12.5 Hz the coordinator
/// accepts up to 12.5 /s: one period corrects at most the whole error).
pub const GAINS_PER_S: [f64; 9] = [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0];

/// A plant given to both arms: a key (for file names and results.json), a label, and each
/// arm's `plant` as a scenario writes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plant {
    /// Short key: `ideal`, `lag`, `full`, `bias`.
    pub key: &'static str,
    /// Label for tables and legends.
    pub label: &'static str,
    /// The `plant` of arm 1 and of arm 2, scenario text.
    pub ron: [&'static str; 2],
}

/// The plants compared. `full` is Run 5's (the model file's motor lag, limits, 0.005 deg
/// sensor noise and 1e-4 rad encoder steps, the scenario's seed); `bias` has exact but biased
/// sensing, a different bias on each joint of each arm.
pub const PLANTS: [Plant; 4] = [
    Plant {
        key: "ideal",
        label: "ideal",
        ron: ["Ideal", "Ideal"],
    },
    Plant {
        key: "lag",
        label: "lag only",
        ron: [
            "Simulated(noise_deg: 0.0, quantize: false)",
            "Simulated(noise_deg: 0.0, quantize: false)",
        ],
    },
    Plant {
        key: "full",
        label: "Run 5's full plant",
        ron: ["Simulated()", "Simulated()"],
    },
    Plant {
        key: "bias",
        label: "bias only",
        ron: [
            "Simulated(noise_deg: 0.0, quantize: false, \
             joint_bias_deg: [0.02, -0.01, 0.015, -0.02, 0.01, -0.015, 0.02])",
            "Simulated(noise_deg: 0.0, quantize: false, \
             joint_bias_deg: [-0.015, 0.02, -0.01, 0.015, -0.02, 0.01, -0.015])",
        ],
    },
];

/// Which scenario a run starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loop {
    /// Run 5: each arm its own copy of the command, open loop between them.
    Open,
    /// The cooperative version: one object, the loop closed between the arms.
    Closed,
}

/// One run to make.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// Run name: `<name>.ron` and `<name>.mcap` in the work folder.
    pub name: String,
    /// Open or closed loop.
    pub mode: Loop,
    /// Index into [`PLANTS`].
    pub plant: usize,
    /// Both coordinator gains \[1/s\] (closed loop only; `None`: the scenario's).
    pub gain_per_s: Option<f64>,
    /// Record to MCAP (otherwise summary only).
    pub record: bool,
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct Finished {
    /// What was run.
    pub spec: Spec,
    /// The scenario file written and run.
    pub scenario_path: PathBuf,
    /// The recording, if recorded.
    pub mcap: Option<PathBuf>,
    /// The run summary.
    pub summary: RunSummary,
    /// Why the run did not end well (`rst_sim::run::failure`: not arrived, a bound exceeded),
    /// `None` when it did.
    pub failure: Option<String>,
}

/// The runs of the page: per plant the two recorded runs, then the unrecorded sweep.
pub fn specs() -> Vec<Spec> {
    let mut out = Vec::new();
    for (p, plant) in PLANTS.iter().enumerate() {
        for (mode, prefix) in [(Loop::Open, "open"), (Loop::Closed, "closed")] {
            out.push(Spec {
                name: format!("{prefix}_{}", plant.key),
                mode,
                plant: p,
                gain_per_s: None,
                record: true,
            });
        }
    }
    for (p, plant) in PLANTS.iter().enumerate() {
        for k in GAINS_PER_S {
            out.push(Spec {
                name: format!("sweep_{}_k{}", plant.key, gain_name(k)),
                mode: Loop::Closed,
                plant: p,
                gain_per_s: Some(k),
                record: false,
            });
        }
    }
    out
}

/// A gain in a file name: `0_5` for 0.5.
fn gain_name(k: f64) -> String {
    format!("{k}").replace('.', "_")
}

/// Parse a plant as a scenario writes it.
pub fn parse_plant(ron: &str) -> anyhow::Result<PlantConfig> {
    rst_core::source::from_ron_str("plant", ron).with_context(|| format!("the plant `{ron}`"))
}

/// The text of the scenario of `spec`: the base scenario with the plant of every arm
/// replaced, the gains set, the name changed and the model paths made absolute.
pub fn variant_text(root: &Path, spec: &Spec) -> anyhow::Result<String> {
    let rel = match spec.mode {
        Loop::Open => OPEN,
        Loop::Closed => CLOSED,
    };
    let base = root.join(rel);
    let mut file = variant_base(&base, &spec.name)?;
    let plant = PLANTS
        .get(spec.plant)
        .ok_or_else(|| anyhow!("no plant {}", spec.plant))?;
    if file.arms.len() != plant.ron.len() {
        bail!(
            "{}: {} arms, where the plants are given for {}",
            base.display(),
            file.arms.len(),
            plant.ron.len()
        );
    }
    for (arm, ron) in file.arms.iter_mut().zip(plant.ron) {
        arm.plant = parse_plant(ron)?;
    }
    if let Some(k) = spec.gain_per_s {
        match &mut file.coordination {
            CoordinationFile::Cooperative(c) => {
                c.gains = GainsFile {
                    position_per_s: Some(k),
                    attitude_per_s: Some(k),
                }
            }
            CoordinationFile::None => bail!("{}: gains need a cooperative run", base.display()),
        }
    }
    let body = scenario_text(&file)?;
    Ok(format!(
        "// Generated by rst-cooperative: {rel} with the plants {:?}{}.\n{body}\n",
        plant.ron,
        spec.gain_per_s
            .map_or(String::new(), |k| format!(" and gains of {k} /s"))
    ))
}

/// Run one spec in `work_dir`.
pub fn run_one(root: &Path, spec: &Spec, work_dir: &Path) -> anyhow::Result<Finished> {
    let scenario_path = work_dir.join(format!("{}.ron", spec.name));
    std::fs::write(&scenario_path, variant_text(root, spec)?)
        .with_context(|| format!("writing {}", scenario_path.display()))?;
    let context = || format!("run `{}` ({})", spec.name, scenario_path.display());
    let scenario = Scenario::load(&scenario_path).with_context(context)?;
    let mcap = spec
        .record
        .then(|| work_dir.join(format!("{}.mcap", spec.name)));
    let options = RunOptions {
        output: mcap.clone().map_or(Output::None, Output::File),
        threads: rst_exec::Threads::Single,
        ..RunOptions::default()
    };
    let result = run::run(scenario, &options).with_context(context)?;
    if let Some(e) = &result.record_error {
        bail!("{}: recording failed: {e}", context());
    }
    let failure = run::failure(&result).map(|f| f.message);
    Ok(Finished {
        spec: spec.clone(),
        scenario_path,
        mcap,
        summary: result.summary,
        failure,
    })
}

/// Run every spec, `threads` at a time (each run single-threaded); results in spec order.
pub fn run_all(
    root: &Path,
    specs: &[Spec],
    work_dir: &Path,
    threads: usize,
) -> anyhow::Result<Vec<Finished>> {
    std::fs::create_dir_all(work_dir)
        .with_context(|| format!("creating {}", work_dir.display()))?;
    run_parallel(
        specs,
        threads,
        |spec| run_one(root, spec, work_dir),
        |spec| spec.name.clone(),
    )
}
