//! `/coordination/error` (runs of two or more arms): the POR of every arm relative to arm 0's,
//! its drift from the first cycle, and the running RMS of the worst pair; in a cooperative run
//! also the relative grasp errors of the holding arms (from [`Cooperation`]).

use crate::arm::{nan3, ArmState};
use crate::cooperation::Cooperation;
use crate::msg::{CoordinationMsg, GraspErrors, PairError, Pairs, Time, V3};
use crate::writer::Out;
use crate::RecordError;
use nalgebra::{UnitQuaternion, Vector3};
use rst_kinematics::rotation_vector;
use std::io::{Seek, Write};

/// The coordination state of a multi-arm run.
pub(crate) struct Coordination {
    pub channel: u16,
    ids: Vec<String>,
    pairs: Vec<PairError>,
    /// Relative pose of each arm to arm 0 at the first cycle: (p_k - p_0, R_k R_0^T).
    initial: Vec<Option<(Vector3<f64>, UnitQuaternion<f64>)>>,
    sum_sq_position: f64,
    sum_sq_attitude: f64,
    samples: u64,
}

impl Coordination {
    /// The state before the first cycle of `arms`, writing on `channel`.
    pub fn new(channel: u16, arms: &[ArmState]) -> Self {
        Self {
            channel,
            ids: arms.iter().map(|a| a.id.clone()).collect(),
            pairs: Vec::with_capacity(arms.len().saturating_sub(1)),
            initial: vec![None; arms.len()],
            sum_sq_position: 0.0,
            sum_sq_attitude: 0.0,
            samples: 0,
        }
    }

    /// Write `/coordination/error` of the cycle whose arm states are `arms` (setup order, after
    /// their update); with `cooperation` (updated with the same cycle), in the cooperative
    /// schema with the grasp errors.
    pub fn write<W: Write + Seek>(
        &mut self,
        out: &mut Out<'_, W>,
        arms: &[ArmState],
        cooperation: Option<&Cooperation>,
        t: Time,
        tick: u64,
        t_s: f64,
    ) -> Result<(), RecordError> {
        let reference = &arms[0];
        let p0 = reference.world_from_por.translation.vector;
        let r0 = reference.world_from_por.rotation;
        self.pairs.clear();
        let (mut worst_p, mut worst_a, mut worst_dp, mut worst_da) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut any_invalid = !reference.valid;
        for (k, arm) in arms.iter().enumerate().skip(1) {
            let valid = reference.valid && arm.valid;
            any_invalid |= !arm.valid;
            let (delta, rel) = if valid {
                (
                    arm.world_from_por.translation.vector - p0,
                    arm.world_from_por.rotation * r0.inverse(),
                )
            } else {
                (nan3(), UnitQuaternion::identity())
            };
            if valid && self.initial[k].is_none() {
                self.initial[k] = Some((delta, rel));
            }
            let (position_drift_m, attitude_drift_rad) = match (&self.initial[k], valid) {
                (Some((d0, r_init)), true) => (
                    (delta - d0).norm(),
                    rotation_vector(&(rel * r_init.inverse())).norm(),
                ),
                _ => (f64::NAN, f64::NAN),
            };
            let position_m = delta.norm();
            let attitude_rad = if valid {
                rotation_vector(&rel).norm()
            } else {
                f64::NAN
            };
            worst_p = worst_p.max(position_m);
            worst_a = worst_a.max(attitude_rad);
            worst_dp = worst_dp.max(position_drift_m);
            worst_da = worst_da.max(attitude_drift_rad);
            self.pairs.push(PairError {
                arm: k,
                position_m,
                attitude_rad,
                delta: V3::from(delta),
                position_drift_m,
                attitude_drift_rad,
                grasp: cooperation.map_or(GraspErrors::NAN, |c| c.grasp_of(k)),
            });
        }
        if any_invalid {
            worst_p = f64::NAN;
            worst_a = f64::NAN;
            worst_dp = f64::NAN;
            worst_da = f64::NAN;
        } else {
            self.sum_sq_position += worst_p * worst_p;
            self.sum_sq_attitude += worst_a * worst_a;
            self.samples += 1;
        }
        let (rms_p, rms_a) = if self.samples > 0 {
            let n = self.samples as f64;
            (
                (self.sum_sq_position / n).sqrt(),
                (self.sum_sq_attitude / n).sqrt(),
            )
        } else {
            (f64::NAN, f64::NAN)
        };
        let msg = CoordinationMsg {
            timestamp: t,
            tick,
            t_s,
            reference_arm: &reference.id,
            position_m: worst_p,
            attitude_rad: worst_a,
            position_rms_m: rms_p,
            attitude_rms_rad: rms_a,
            position_drift_m: worst_dp,
            attitude_drift_rad: worst_da,
            pairs: Pairs {
                pairs: &self.pairs,
                ids: &self.ids,
                cooperative: cooperation.is_some(),
            },
            grasp: cooperation.map(|c| (c.reference_id(), c.worst)),
        };
        out.emit_as(self.channel, &msg, |b| msg.proto(b))
    }
}
