//! `rst-sim validate FILE...`: check files and report every error of every file.
//!
//! A file's kind is decided by its name and content ([`classify`]): a `.urdf` or `.xml` file is
//! a URDF; a RON arm model has a top-level `geometry` field; a RON file with a top-level `urdf`
//! field points at a URDF; anything else is taken for a scenario. Each kind has its own checker.
//! URDF files and RON files pointing at one are imported with the command's URDF flags over the
//! file's options (`docs/urdf.md`).
//!
//! Scenario files are checked by `rst-scenario` (parse, convert, load the models, check every
//! value's range) and then as a run checks them before its first tick
//! ([`prepare`](crate::run::prepare): every module built, the period, the number of cycles, the
//! graph): the first error of a scenario stops its check, and a scenario that validates starts
//! when run.

use crate::cli::ValidateArgs;
use anyhow::Context;
use rst_kinematics::ArmModel;
use rst_urdf::UrdfOptions;
use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

/// What a RON file describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// An arm model (`scenarios/arms/*.ron`): has a top-level `geometry` field.
    Model,
    /// A RON file that points at a URDF: has a top-level `urdf` field.
    UrdfModel,
    /// A scenario: everything else.
    Scenario,
}

/// The kind of the RON `text`, from its top-level fields.
pub fn classify(text: &str) -> FileKind {
    if rst_core::source::locate(text, "geometry").is_some() {
        FileKind::Model
    } else if rst_core::source::locate(text, "urdf").is_some() {
        FileKind::UrdfModel
    } else {
        FileKind::Scenario
    }
}

/// Every error of the RON file `path` with contents `text`, one line each
/// (`file:line:col: ...`); empty when the file is valid. A RON file pointing at a URDF is
/// imported with `urdf` over its options.
pub fn validate_text(path: &Path, text: &str, urdf: &UrdfOptions) -> Vec<String> {
    // each loader refuses a text nested past the limit itself, and `classify`'s locator stops
    // there, so a 100,000-deep file costs no more than a shallow one
    match classify(text) {
        FileKind::Model => validate_model(path, text),
        FileKind::UrdfModel => validate_urdf(path, urdf),
        FileKind::Scenario => validate_scenario(path, text),
    }
}

/// Every error of an arm model file.
pub fn validate_model(path: &Path, text: &str) -> Vec<String> {
    match ArmModel::from_ron_str_all(&path.display().to_string(), text) {
        Ok(_) => Vec::new(),
        Err(errors) => errors.iter().map(|e| e.to_string()).collect(),
    }
}

/// The error of a scenario file (parse, unit conversion, model loading, and building every
/// module without running), or nothing when it is valid.
pub fn validate_scenario(path: &Path, text: &str) -> Vec<String> {
    let scenario = match rst_scenario::Scenario::from_str(path, text) {
        Ok(s) => s,
        Err(e) => return vec![e.to_string()],
    };
    // what a run checks before its first tick: the modules, the period, the number of cycles
    // and the graph
    match crate::run::prepare(
        &scenario,
        &crate::run::RunOptions::default(),
        rst_core::Diagnostics::Cheap,
    ) {
        Ok(_) => Vec::new(),
        Err(e) => vec![format!("{e:#}")],
    }
}

/// The error of a URDF arm file, or of a RON file pointing at one (the chain from the base link
/// to the tip link, `options` over the file's), or nothing.
pub fn validate_urdf(path: &Path, options: &UrdfOptions) -> Vec<String> {
    match rst_urdf::load_arm(path, options) {
        Ok(_) => Vec::new(),
        Err(e) => vec![e.to_string()],
    }
}

/// Run `rst-sim validate`: print `ok FILE` to `out` for each valid file and every error of the
/// others to `err`. Exit code 1 when any file fails.
pub fn command(
    args: &ValidateArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> anyhow::Result<ExitCode> {
    let urdf = args.urdf.options();
    let mut failed = 0;
    for path in &args.files {
        let errors = match rst_core::source::read_text(path) {
            Ok(_) if rst_urdf::is_urdf_path(path) => validate_urdf(path, &urdf),
            Ok(text) => validate_text(path, &text, &urdf),
            Err(e) => vec![format!("{}: cannot read: {}", e.file, e.kind)],
        };
        if errors.is_empty() {
            writeln!(out, "ok {}", path.display()).context("writing to stdout")?;
        } else {
            failed += 1;
            for e in &errors {
                writeln!(err, "{e}").context("writing to stderr")?;
            }
        }
    }
    if failed == 0 {
        Ok(ExitCode::SUCCESS)
    } else {
        writeln!(
            err,
            "error: {failed} of {} files failed validation",
            args.files.len()
        )
        .context("writing to stderr")?;
        Ok(ExitCode::FAILURE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_top_level_geometry_field_makes_a_model() {
        assert_eq!(
            classify("(name: \"a\", geometry: JointAxes([]))"),
            FileKind::Model
        );
        assert_eq!(
            classify("// geometry: in a comment\n(name: \"s\", arms: [(geometry: 1)])"),
            FileKind::Scenario
        );
    }

    #[test]
    fn a_top_level_urdf_field_points_at_a_urdf() {
        assert_eq!(
            classify("(urdf: \"arm.urdf\", options: (tip_link: \"ee\"))"),
            FileKind::UrdfModel
        );
        // a scenario whose arm imports a URDF is still a scenario
        assert_eq!(
            classify("(name: \"s\", arms: [(model: \"a.urdf\", urdf: (tip_link: \"ee\"))])"),
            FileKind::Scenario
        );
    }
}
