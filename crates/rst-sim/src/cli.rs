//! The command line (clap derive). Two forms:
//!
//! - `rst-sim SCENARIO.ron [options]`: run a scenario (the main job; arguments in
//!   [`crate::run::RunArgs`]);
//! - `rst-sim <SUBCOMMAND> ...`: `validate` and `inspect`.
//!
//! `args_conflicts_with_subcommands` keeps the two apart: a subcommand name is never taken as a
//! scenario file, and run options are rejected after a subcommand.

use crate::run::RunArgs;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Testbed for kinematically redundant robot arms (after Bailey, Quiocho and Cleghorn).
#[derive(Debug, Parser)]
#[command(
    name = "rst-sim",
    version,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    arg_required_else_help = true
)]
pub struct Cli {
    /// A subcommand; without one, a scenario is run.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Running a scenario (the form without a subcommand).
    #[command(flatten)]
    pub run: RunArgs,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check model and scenario files (parse, convert, build every module) and report every
    /// error.
    Validate(ValidateArgs),
    /// Print an arm's kinematics at one pose: POR pose, joint frames, Jacobian, its singular
    /// values, rank and null space.
    Inspect(InspectArgs),
    /// Write a URDF of an arm model (cylinder visuals along each link), for other tools.
    ExportUrdf(ExportUrdfArgs),
    /// Rewrite a cut-short MCAP recording (a killed run) into a valid file with its summary and
    /// index, keeping every complete chunk.
    Recover(RecoverArgs),
}

/// How to import a URDF (for URDF arm files and RON files pointing at one, over the file's
/// options; ignored for RON models and scenarios).
#[derive(Debug, Args, Clone, Default)]
pub struct UrdfArgs {
    /// URDF: the chain's base link (default: the URDF's root link).
    #[arg(long, value_name = "LINK")]
    pub base_link: Option<String>,
    /// URDF: the chain's tip link (default: the only leaf below the base).
    #[arg(long, value_name = "LINK")]
    pub tip_link: Option<String>,
    /// URDF: rate limit (deg/s) of joints whose velocity limit is missing, 0 or infinite
    /// (default: none, such a joint is an error).
    #[arg(long, value_name = "DEG_S")]
    pub default_rate_limit_deg_s: Option<f64>,
    /// URDF: stops of continuous joints, -X..+X deg (default 1080).
    #[arg(long, value_name = "DEG")]
    pub continuous_stops_deg: Option<f64>,
}

impl UrdfArgs {
    /// The import options these flags ask for.
    pub fn options(&self) -> rst_urdf::UrdfOptions {
        rst_urdf::UrdfOptions {
            base_link: self.base_link.clone(),
            tip_link: self.tip_link.clone(),
            default_rate_limit_deg_s: self.default_rate_limit_deg_s,
            continuous_stops_deg: self.continuous_stops_deg,
            ..rst_urdf::UrdfOptions::default()
        }
    }
}

/// Arguments of `rst-sim export-urdf`.
#[derive(Debug, Args)]
pub struct ExportUrdfArgs {
    /// The arm model (RON, or a URDF to normalise).
    #[arg(value_name = "MODEL.ron")]
    pub model: PathBuf,
    /// Output URDF file.
    #[arg(short = 'o', long = "output", value_name = "ARM.urdf")]
    pub output: PathBuf,
    /// URDF input options.
    #[command(flatten)]
    pub urdf: UrdfArgs,
}

/// Arguments of `rst-sim recover`.
#[derive(Debug, Args)]
pub struct RecoverArgs {
    /// The damaged recording.
    #[arg(value_name = "IN.mcap")]
    pub input: PathBuf,
    /// Where to write the repaired file.
    #[arg(value_name = "OUT.mcap")]
    pub output: PathBuf,
}

/// Arguments of `rst-sim validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Files to check: arm models (RON with a top-level `geometry` field), URDF files (`.urdf`,
    /// `.xml`), RON files pointing at a URDF (a top-level `urdf` field) and scenarios.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// URDF input options (for URDF files and RON files pointing at one).
    #[command(flatten)]
    pub urdf: UrdfArgs,
}

/// Arguments of `rst-sim inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The arm model file (RON, or URDF with `--base-link` / `--tip-link` where needed).
    #[arg(value_name = "MODEL.ron")]
    pub model: PathBuf,
    /// Joint angles in degrees, base to tip, comma separated: one per joint of the model.
    #[arg(
        long = "q-deg",
        value_name = "Q1,...,QN",
        allow_hyphen_values = true,
        value_parser = parse_q_deg
    )]
    pub q_deg: QDeg,
    /// Print one JSON object (field names in docs/cli.md) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Resolve this POR twist in `base`, `vx,vy,vz,wx,wy,wz` [m/s and deg/s], and print the
    /// joint rates and the resolver's diagnostics.
    #[arg(long, value_name = "VX,VY,VZ,WX,WY,WZ", allow_hyphen_values = true, value_parser = parse_twist)]
    pub twist: Option<TwistArg>,
    /// The resolver for `--twist`, as in a scenario (RON), e.g.
    /// `Whitney(weights: Constant([1,1,1,1,1,100,1]))`; default `Whitney()`.
    #[arg(long, value_name = "RON", requires = "twist")]
    pub resolver: Option<String>,
    /// URDF input options.
    #[command(flatten)]
    pub urdf: UrdfArgs,
}

/// A twist from `--twist`: linear [m/s] then angular [deg/s], in the arm's base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwistArg(pub [f64; 6]);

/// Parse `"vx,vy,vz,wx,wy,wz"` (m/s, deg/s) into six finite numbers.
pub fn parse_twist(text: &str) -> Result<TwistArg, String> {
    let q = parse_q_deg(text)?;
    <[f64; 6]>::try_from(q.0.as_slice())
        .map(TwistArg)
        .map_err(|_| {
            format!(
                "a twist has 6 numbers (vx,vy,vz in m/s, wx,wy,wz in deg/s), got {}",
                q.0.len()
            )
        })
}

/// Joint angles from `--q-deg` \[deg\], base to tip.
#[derive(Clone, Debug, PartialEq)]
pub struct QDeg(pub Vec<f64>);

/// Parse `"q1,...,qn"` (degrees; spaces allowed) into finite numbers.
pub fn parse_q_deg(text: &str) -> Result<QDeg, String> {
    text.split(',')
        .enumerate()
        .map(|(i, part)| {
            let part = part.trim();
            match part.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(format!("angle {} `{part}` is not a finite number", i + 1)),
                Err(_) => Err(format!("angle {} `{part}` is not a number", i + 1)),
            }
        })
        .collect::<Result<Vec<_>, _>>()
        .map(QDeg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn q_deg_parses_numbers_and_rejects_the_rest() {
        assert_eq!(
            parse_q_deg("0, 45,-90 ,1e1"),
            Ok(QDeg(vec![0.0, 45.0, -90.0, 10.0]))
        );
        assert_eq!(
            parse_q_deg("0,x,1"),
            Err("angle 2 `x` is not a number".to_string())
        );
        assert_eq!(
            parse_q_deg("0,,1"),
            Err("angle 2 `` is not a number".to_string())
        );
        assert_eq!(
            parse_q_deg("inf,0"),
            Err("angle 1 `inf` is not a finite number".to_string())
        );
    }
}
