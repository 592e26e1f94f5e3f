//! The evidence: the finished runs and their recordings, read back ([`Evidence::collect`]).

use crate::data::{ArmSeries, RunData};
use crate::jobs::{self, Finished, RunSpec};
use anyhow::anyhow;
use std::collections::BTreeMap;
use std::path::Path;

/// The runs and their recordings, read back.
pub struct Evidence {
    /// The finished runs, by name.
    pub runs: BTreeMap<String, Finished>,
    /// Their recordings, by name.
    pub data: BTreeMap<String, RunData>,
}

impl Evidence {
    /// Run `specs` (in parallel, `threads` at a time) into `work_dir` and read the recordings.
    pub fn collect(specs: &[RunSpec], work_dir: &Path, threads: usize) -> anyhow::Result<Self> {
        let finished = jobs::run_all(specs, work_dir, threads)?;
        let mut runs = BTreeMap::new();
        let mut data = BTreeMap::new();
        for f in finished {
            let ids: Vec<String> = f.scenario.arms.iter().map(|a| a.arm.id.clone()).collect();
            data.insert(f.spec.name.clone(), RunData::read(&f.mcap, &ids)?);
            runs.insert(f.spec.name.clone(), f);
        }
        Ok(Self { runs, data })
    }

    /// The first arm of run `name`.
    pub fn arm(&self, name: &str) -> anyhow::Result<&ArmSeries> {
        self.data
            .get(name)
            .ok_or_else(|| anyhow!("no run `{name}`"))?
            .arms
            .first()
            .ok_or_else(|| anyhow!("run `{name}` has no arm"))
    }

    /// Whether run `name` was made.
    pub fn has(&self, name: &str) -> bool {
        self.data.contains_key(name)
    }

    /// The model of the first arm of run `name`.
    pub fn model(&self, name: &str) -> anyhow::Result<&rst_kinematics::ArmModel> {
        Ok(&self
            .runs
            .get(name)
            .ok_or_else(|| anyhow!("no run `{name}`"))?
            .scenario
            .arms
            .first()
            .ok_or_else(|| anyhow!("run `{name}` has no arm"))?
            .arm
            .model)
    }
}
