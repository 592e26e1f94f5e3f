//! `rst-sim inspect MODEL.ron --q-deg "q1,...,qn" [--json]`: an arm's kinematics at one pose.
//!
//! [`Inspection`] holds everything printed; its serde form is the `--json` output, whose field
//! names are stable and documented in `docs/cli.md`. Frames: everything is in the arm's `base`
//! frame; the Jacobian is linear rows first (see `docs/conventions.md`).

use crate::cli::InspectArgs;
use crate::error::UsageError;
use anyhow::Context;
use rst_kinematics::{
    rpy, ArmModel, JacobianSvd, Kinematics, KinematicsError, KinematicsStage, RANK_RTOL,
};
use serde::Serialize;
use std::io::Write;
use std::process::ExitCode;

/// Names of the Jacobian rows, in order: linear first.
pub const JACOBIAN_ROWS: [&str; 6] = ["vx", "vy", "vz", "wx", "wy", "wz"];

/// Decimal places of the text output (the JSON output carries full precision).
pub const TEXT_DECIMALS: usize = 6;

/// The arm's kinematics at one pose, as printed by `inspect` (`--json`: this struct as JSON).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Inspection {
    /// Model name (the file's `name`).
    pub model: String,
    /// The model file, as given on the command line.
    pub file: String,
    /// Number of joints.
    pub dof: usize,
    /// The pose \[deg\], base to tip, as given.
    pub q_deg: Vec<f64>,
    /// The pose \[rad\].
    pub q_rad: Vec<f64>,
    /// Pose of the POR in `base`.
    pub por: PorPose,
    /// Every joint frame, base to tip.
    pub joints: Vec<JointFrame>,
    /// Row names of `jacobian`: `vx, vy, vz, wx, wy, wz` (linear first).
    pub jacobian_rows: [&'static str; 6],
    /// The POR Jacobian in `base`, 6 rows of `dof` entries (row-major), linear rows first:
    /// maps joint rates [rad/s] to the POR twist `[v; w]` [m/s; rad/s].
    pub jacobian: Vec<Vec<f64>>,
    /// Singular values of the Jacobian, descending, min(6, dof) of them.
    pub singular_values: Vec<f64>,
    /// Number of singular values above `rank_rtol * singular_values[0]`.
    pub rank: usize,
    /// Relative rank tolerance used.
    pub rank_rtol: f64,
    /// Orthonormal basis of the Jacobian's null space: `dof - rank` vectors of `dof` joint
    /// rates [rad/s] that leave the POR still. Each vector's largest-magnitude entry is positive.
    pub null_space: Vec<Vec<f64>>,
    /// With `--twist`: the resolved joint rates and the resolver's diagnostics.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resolution: Option<Resolution>,
}

/// A twist resolved into joint rates by one formulation (`inspect --twist --resolver`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Resolution {
    /// The resolver configuration, as given (RON).
    pub resolver: String,
    /// The formulation id (`whitney`, `dls`, `nullspace`).
    pub formulation: String,
    /// The commanded POR twist in `base` as given: `[vx, vy, vz]` \[m/s\], `[wx, wy, wz]` \[deg/s\].
    pub twist_input: [f64; 6],
    /// The same twist in SI, linear first \[m/s, rad/s\].
    pub twist_si: [f64; 6],
    /// Joint rates \[rad/s\], base to tip.
    pub qd_rad_s: Vec<f64>,
    /// Joint rates \[deg/s\].
    pub qd_deg_s: Vec<f64>,
    /// The twist the rates produce, `J qd`, linear first \[m/s, rad/s\].
    pub achieved_twist_si: [f64; 6],
    /// Smallest singular value of the weighted Jacobian.
    pub sigma_min: f64,
    /// Its condition number.
    pub condition: f64,
    /// Manipulability `sqrt(det(J J^T))`.
    pub manipulability: f64,
    /// Residual `|J qd - x_dot|` (after all alterations).
    pub residual: f64,
    /// Scale applied to respect the rate limits (1 = none).
    pub rate_scale: f64,
    /// Damping used (0 = exact law).
    pub damping: f64,
    /// The diagonal of `A` used.
    pub weights: Vec<f64>,
    /// Per joint: at a hardstop and commanded into it.
    pub at_stop: Vec<bool>,
    /// Reason bits (see docs/recording.md).
    pub reasons: u32,
    /// Names of the reason bits set.
    pub reason_names: Vec<String>,
}

impl Resolution {
    /// Resolve `twist` (m/s and deg/s, in `base`) with `resolver_ron` at `q_rad`.
    pub fn new(
        model: &ArmModel,
        q_rad: &[f64],
        twist: [f64; 6],
        resolver_ron: &str,
    ) -> anyhow::Result<Self> {
        let config = rst_scenario::ResolverConfig::from_ron(resolver_ron)
            .map_err(|e| UsageError(format!("--resolver: {e}")))?;
        let mut resolver = config
            .build(model)
            .map_err(|e| UsageError(format!("--resolver `{resolver_ron}`: {e}")))?;
        let si = [
            twist[0],
            twist[1],
            twist[2],
            twist[3].to_radians(),
            twist[4].to_radians(),
            twist[5].to_radians(),
        ];
        let cmd = rst_core::TaskCommand {
            twist_por_in_base: rst_core::Twist::from_row_slice(&si),
            status: rst_core::CommandStatus::Streaming,
            ..rst_core::TaskCommand::default()
        };
        let state = rst_core::JointState::at_rest(rst_core::JointVec::from_row_slice(q_rad));
        let mut out = rst_core::JointCommand::zeros(model.dof());
        let tick = rst_core::Tick::new(0, 0.08);
        let mut kinematics = rst_core::PoseJacobian::zeros(model.dof());
        rst_core::StateKinematics::step(
            &mut KinematicsStage::new(model),
            &tick,
            &state,
            &mut kinematics,
        )
        .context("the kinematics of the pose")?;
        // what a recorder would show: the exact extreme singular values
        resolver.set_diagnostics(rst_core::Diagnostics::Exact);
        resolver.start(&tick).context("starting the resolver")?;
        let input = rst_core::ResolverInput {
            command: &cmd,
            sensed: &state,
            kinematics: &kinematics,
        };
        resolver
            .step(&tick, &input, &mut out)
            .context("resolving the twist")?;
        let achieved = &kinematics.jac_por_in_base * &out.qd;
        let d = &out.diagnostics;
        Ok(Self {
            resolver: resolver_ron.to_string(),
            formulation: config.id().to_string(),
            twist_input: twist,
            twist_si: si,
            qd_rad_s: out.qd.iter().copied().collect(),
            qd_deg_s: out.qd.iter().map(|v| v.to_degrees()).collect(),
            achieved_twist_si: [0, 1, 2, 3, 4, 5].map(|i| achieved[i]),
            sigma_min: d.sigma_min,
            condition: d.condition,
            manipulability: d.manipulability,
            residual: d.residual,
            rate_scale: d.rate_scale,
            damping: d.damping,
            weights: d.weights.iter().copied().collect(),
            at_stop: d.at_stop.clone(),
            reasons: d.reasons.bits(),
            reason_names: d.reasons.names().map(str::to_string).collect(),
        })
    }

    fn write_text(
        &self,
        out: &mut dyn Write,
        row: &dyn Fn(&[f64]) -> String,
    ) -> std::io::Result<()> {
        writeln!(out)?;
        writeln!(
            out,
            "resolved with {} ({})",
            self.resolver, self.formulation
        )?;
        writeln!(
            out,
            "  {:<22}{}",
            "twist v [m/s]",
            row(&self.twist_input[..3])
        )?;
        writeln!(
            out,
            "  {:<22}{}",
            "twist w [deg/s]",
            row(&self.twist_input[3..])
        )?;
        writeln!(out, "  {:<22}{}", "qd [rad/s]", row(&self.qd_rad_s))?;
        writeln!(out, "  {:<22}{}", "qd [deg/s]", row(&self.qd_deg_s))?;
        writeln!(
            out,
            "  {:<22}{}",
            "J qd [m/s, rad/s]",
            row(&self.achieved_twist_si)
        )?;
        writeln!(out, "  {:<22}{}", "weights A", row(&self.weights))?;
        writeln!(
            out,
            "  sigma_min {}  condition {}  manipulability {}  residual {:e}  rate scale {}  damping {}",
            num(self.sigma_min),
            num(self.condition),
            num(self.manipulability),
            self.residual,
            num(self.rate_scale),
            num(self.damping)
        )?;
        let stops: Vec<String> = self
            .at_stop
            .iter()
            .enumerate()
            .filter(|(_, b)| **b)
            .map(|(i, _)| (i + 1).to_string())
            .collect();
        writeln!(
            out,
            "  reasons {} [{}]  joints at a stop: {}",
            self.reasons,
            self.reason_names.join(", "),
            if stops.is_empty() {
                "none".to_string()
            } else {
                stops.join(", ")
            }
        )
    }
}

/// Pose of the POR in `base`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PorPose {
    /// Position \[m\].
    pub position_m: [f64; 3],
    /// Rotation matrix `R_base_from_por`, row-major (`rotation[r][c]`); its columns are the
    /// POR frame's axes in `base`.
    pub rotation: [[f64; 3]; 3],
    /// Roll, pitch, yaw \[deg\], fixed axes X then Y then Z (`R = Rz Ry Rx`); roll and yaw in
    /// (-180, 180], pitch in [-90, 90].
    pub rpy_deg: [f64; 3],
    /// The same rotation as a unit quaternion `(w, x, y, z)`.
    pub quat_wxyz: [f64; 4],
}

/// One joint frame (after the joint's rotation) in `base`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointFrame {
    /// Joint number, from 1 (base) to dof (tip).
    pub index: usize,
    /// Joint name.
    pub name: String,
    /// Joint angle \[deg\].
    pub q_deg: f64,
    /// Origin of the joint frame \[m\] (a point on the joint axis).
    pub origin_m: [f64; 3],
    /// Unit joint axis in `base`, the model's sign folded in (positive rate turns right-handed
    /// about it): the paper's `U_i`.
    pub axis: [f64; 3],
    /// Low hardstop \[deg\].
    pub low_deg: f64,
    /// High hardstop \[deg\].
    pub high_deg: f64,
    /// True when `low_deg <= q_deg <= high_deg`.
    pub within_hardstops: bool,
}

impl Inspection {
    /// The kinematics of `model` (read from `file`) at `q_deg` \[deg\].
    pub fn new(model: &ArmModel, file: &str, q_deg: &[f64]) -> Result<Self, KinematicsError> {
        let q_rad: Vec<f64> = q_deg.iter().map(|d| d.to_radians()).collect();
        let mut kin = Kinematics::new(model);
        kin.update(model, &q_rad)?;
        let por = kin.base_from_por();
        let p = por.translation.vector;
        let r = por.rotation.to_rotation_matrix().into_inner();
        let a = rpy(&por.rotation);
        let quat = por.rotation.into_inner();
        let jac = kin.jacobian();
        let svd = JacobianSvd::new(jac, RANK_RTOL);
        let joints = model
            .joints()
            .iter()
            .zip(kin.joint_frames())
            .enumerate()
            .map(|(i, (joint, frame))| {
                let o = frame.translation.vector;
                let u = frame.rotation * model.joint_axis(i).into_inner();
                let (low_deg, high_deg) = (joint.low_rad.to_degrees(), joint.high_rad.to_degrees());
                // compare in radians, as the model stores the stops
                let within = q_rad[i] >= joint.low_rad && q_rad[i] <= joint.high_rad;
                JointFrame {
                    index: i + 1,
                    name: joint.name.clone(),
                    q_deg: q_deg[i],
                    origin_m: [o.x, o.y, o.z],
                    axis: [u.x, u.y, u.z],
                    low_deg,
                    high_deg,
                    within_hardstops: within,
                }
            })
            .collect();
        Ok(Self {
            model: model.name().to_string(),
            file: file.to_string(),
            dof: model.dof(),
            q_deg: q_deg.to_vec(),
            q_rad,
            por: PorPose {
                position_m: [p.x, p.y, p.z],
                rotation: [0, 1, 2].map(|row| [r[(row, 0)], r[(row, 1)], r[(row, 2)]]),
                rpy_deg: [a.x, a.y, a.z].map(|r| half_open_deg(r.to_degrees())),
                quat_wxyz: [quat.w, quat.i, quat.j, quat.k],
            },
            joints,
            jacobian_rows: JACOBIAN_ROWS,
            jacobian: jac
                .row_iter()
                .map(|row| row.iter().copied().collect())
                .collect(),
            singular_values: svd.singular_values.clone(),
            rank: svd.rank,
            rank_rtol: svd.rtol,
            null_space: svd
                .null_space
                .column_iter()
                .map(|c| c.iter().copied().collect())
                .collect(),
            resolution: None,
        })
    }

    /// The human-readable form (numbers to [`TEXT_DECIMALS`] places, each after a space and
    /// right-aligned in 11 characters).
    pub fn write_text(&self, out: &mut dyn Write) -> std::io::Result<()> {
        let row = |v: &[f64]| {
            v.iter()
                .map(|x| format!(" {:>11}", num(*x)))
                .collect::<String>()
        };
        writeln!(
            out,
            "model {} ({}), {} joints",
            self.model, self.file, self.dof
        )?;
        writeln!(out, "{:<15}{}", "q [deg]", row(&self.q_deg))?;
        writeln!(out)?;
        writeln!(out, "POR in base")?;
        writeln!(out, "  {:<13}{}", "position [m]", row(&self.por.position_m))?;
        for (i, r) in self.por.rotation.iter().enumerate() {
            writeln!(
                out,
                "  {:<13}{}",
                if i == 0 { "rotation" } else { "" },
                row(r)
            )?;
        }
        writeln!(out, "  {:<13}{}", "rpy [deg]", row(&self.por.rpy_deg))?;
        writeln!(
            out,
            "  {:<13}{}",
            "quat (w,x,y,z)",
            row(&self.por.quat_wxyz)
        )?;
        writeln!(out)?;
        let width = self.joints.iter().map(|j| j.name.len()).max().unwrap_or(0);
        writeln!(
            out,
            "joint frames in base: origin x, y, z [m] | axis x, y, z | q, low, high [deg]"
        )?;
        for j in &self.joints {
            writeln!(
                out,
                "  {:>3} {:<width$}{} |{} |{}{}",
                j.index,
                j.name,
                row(&j.origin_m),
                row(&j.axis),
                row(&[j.q_deg, j.low_deg, j.high_deg]),
                if j.within_hardstops {
                    ""
                } else {
                    "  OUTSIDE HARDSTOPS"
                }
            )?;
        }
        writeln!(out)?;
        writeln!(
            out,
            "Jacobian of the POR in base, 6 x {}: rows v [m/s], w [rad/s] per joint rate [rad/s]",
            self.dof
        )?;
        for (name, r) in self.jacobian_rows.iter().zip(&self.jacobian) {
            writeln!(out, "  {name:<3}{}", row(r))?;
        }
        writeln!(out)?;
        writeln!(
            out,
            "{:<15}{}",
            "singular values",
            row(&self.singular_values)
        )?;
        writeln!(
            out,
            "rank {} of {} (singular values above {:e} times the largest)",
            self.rank,
            self.singular_values.len(),
            self.rank_rtol
        )?;
        writeln!(
            out,
            "null space: {} orthonormal basis vector(s) of joint rates [rad/s]",
            self.null_space.len()
        )?;
        for (k, v) in self.null_space.iter().enumerate() {
            writeln!(out, "  {:<3}{}", format!("n{}", k + 1), row(v))?;
        }
        if let Some(r) = &self.resolution {
            r.write_text(out, &row)?;
        }
        Ok(())
    }
}

/// An angle in [-180, 180] deg put in (-180, 180]: within 1e-9 deg of +/-180, where rounding
/// noise decides the sign (and can step just past 180), it is 180 exactly, so that a printed
/// pose does not flip between the two.
fn half_open_deg(deg: f64) -> f64 {
    if (deg.abs() - 180.0).abs() <= 1e-9 {
        180.0
    } else {
        deg
    }
}

/// `x` to [`TEXT_DECIMALS`] places, without a negative zero.
pub fn num(x: f64) -> String {
    let s = format!("{x:.TEXT_DECIMALS$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// Run `rst-sim inspect`.
pub fn command(args: &InspectArgs, out: &mut dyn Write) -> anyhow::Result<ExitCode> {
    let file = args.model.display().to_string();
    let arm = rst_urdf::load_arm(&args.model, &args.urdf.options())
        .context("cannot load the arm model")?;
    let model = arm.model();
    let q_deg = &args.q_deg.0;
    if q_deg.len() != model.dof() {
        return Err(UsageError(format!(
            "--q-deg has {} angle(s), but the model `{}` ({file}) has {} joints",
            q_deg.len(),
            model.name(),
            model.dof()
        ))
        .into());
    }
    let mut inspection =
        Inspection::new(model, &file, q_deg).with_context(|| format!("kinematics of {file}"))?;
    if let Some(twist) = &args.twist {
        let ron = args.resolver.as_deref().unwrap_or("Whitney()");
        inspection.resolution = Some(Resolution::new(model, &inspection.q_rad, twist.0, ron)?);
    }
    if args.json {
        serde_json::to_writer_pretty(&mut *out, &inspection).context("writing JSON")?;
        writeln!(out).context("writing to stdout")?;
    } else {
        inspection.write_text(out).context("writing to stdout")?;
    }
    Ok(ExitCode::SUCCESS)
}
