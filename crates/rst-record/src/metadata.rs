//! The run's metadata records: the MCAP profile, the record names, and the records written at the
//! start of every file (run facts, scenario, SI parameters, one record per arm).

use crate::RecorderSetup;
use mcap::records::Metadata;
use std::collections::BTreeMap;

/// MCAP profile string of the files this crate writes.
pub const PROFILE: &str = "rst";
/// Metadata record names.
pub mod metadata_names {
    /// Run facts: name, seed, rate, dt_ns, arm ids, recorder version.
    pub const RUN: &str = "rst.run";
    /// The scenario: `file` and `text`.
    pub const SCENARIO: &str = "rst.scenario";
    /// Resolved SI parameters: `format` and `text`.
    pub const PARAMETERS: &str = "rst.parameters";
    /// Prefix of one record per arm: `rst.arm.<id>`.
    pub const ARM_PREFIX: &str = "rst.arm.";
    /// The cooperation of a cooperative run: `arms`, `reference_arm`, `size_m`, and per holding
    /// arm `grasp.<id>.xyz_m` and `grasp.<id>.quat_wxyz` (written only in cooperative runs).
    pub const COOPERATION: &str = "rst.cooperation";
    /// The run summary given to `finish`: `json`, `ticks`, `last_tick`.
    pub const SUMMARY: &str = "rst.summary";
    /// Name of the run-summary attachment.
    pub const SUMMARY_ATTACHMENT: &str = "summary.json";
}

/// The metadata records written before the first chunk, in file order.
pub(crate) fn run_metadata(setup: &RecorderSetup) -> Vec<Metadata> {
    let mut out = Vec::new();
    let mut run = BTreeMap::new();
    run.insert("name".to_string(), setup.name.clone());
    run.insert("seed".to_string(), setup.seed.to_string());
    run.insert("rate_hz".to_string(), format!("{}", setup.rate_hz));
    run.insert("dt_ns".to_string(), setup.dt_ns().to_string());
    run.insert(
        "arms".to_string(),
        setup
            .arms
            .iter()
            .map(|a| a.id.as_str())
            .collect::<Vec<_>>()
            .join(","),
    );
    run.insert(
        "clock".to_string(),
        "sim time: log_time = tick * dt_ns".to_string(),
    );
    run.insert(
        "recorder".to_string(),
        concat!("rst-record ", env!("CARGO_PKG_VERSION")).to_string(),
    );
    out.push(Metadata {
        name: metadata_names::RUN.to_string(),
        metadata: run,
    });
    let mut sc = BTreeMap::new();
    sc.insert("file".to_string(), setup.scenario_file.clone());
    sc.insert("text".to_string(), setup.scenario_text.clone());
    out.push(Metadata {
        name: metadata_names::SCENARIO.to_string(),
        metadata: sc,
    });
    let mut p = BTreeMap::new();
    p.insert("format".to_string(), setup.parameters_format.clone());
    p.insert("text".to_string(), setup.parameters_si.clone());
    out.push(Metadata {
        name: metadata_names::PARAMETERS.to_string(),
        metadata: p,
    });
    for a in &setup.arms {
        let mut m = BTreeMap::new();
        let t = a.world_from_base.translation.vector;
        let q = a.world_from_base.rotation;
        let por = a.model.por_offset_m();
        m.insert("model".to_string(), a.model.name().to_string());
        m.insert("dof".to_string(), a.model.dof().to_string());
        m.insert(
            "joint_names".to_string(),
            a.model
                .joints()
                .iter()
                .map(|j| j.name.as_str())
                .collect::<Vec<_>>()
                .join(","),
        );
        m.insert(
            "world_from_base_xyz_m".to_string(),
            format!("{},{},{}", t.x, t.y, t.z),
        );
        m.insert(
            "world_from_base_quat_wxyz".to_string(),
            format!("{},{},{},{}", q.w, q.i, q.j, q.k),
        );
        m.insert(
            "por_offset_m".to_string(),
            format!("{},{},{}", por.x, por.y, por.z),
        );
        m.insert(
            "frames".to_string(),
            format!(
                "{0}/base,{0}/link1..{0}/link{1},{0}/por,{0}/goal",
                a.id,
                a.model.dof()
            ),
        );
        out.push(Metadata {
            name: format!("{}{}", metadata_names::ARM_PREFIX, a.id),
            metadata: m,
        });
    }
    if let Some(c) = &setup.cooperation {
        let id = |i: usize| setup.arms.get(i).map_or("", |a| a.id.as_str());
        let mut m = BTreeMap::new();
        m.insert(
            "arms".to_string(),
            c.arms.iter().map(|&i| id(i)).collect::<Vec<_>>().join(","),
        );
        m.insert(
            "reference_arm".to_string(),
            c.arms.first().map_or("", |&i| id(i)).to_string(),
        );
        let [x, y, z] = c.size_m;
        m.insert("size_m".to_string(), format!("{x},{y},{z}"));
        for (&i, g) in c.arms.iter().zip(&c.object_from_grasp) {
            let t = g.translation.vector;
            let q = g.rotation;
            m.insert(
                format!("grasp.{}.xyz_m", id(i)),
                format!("{},{},{}", t.x, t.y, t.z),
            );
            m.insert(
                format!("grasp.{}.quat_wxyz", id(i)),
                format!("{},{},{},{}", q.w, q.i, q.j, q.k),
            );
        }
        out.push(Metadata {
            name: metadata_names::COOPERATION.to_string(),
            metadata: m,
        });
    }
    out
}
