//! Cooperative runs: the object the arms hold. Each cycle, from the POR poses of the holding
//! arms (actual, and sensed), the object pose (`rst_coordinate::CooperativeSpace::absolute_pose`)
//! and the relative grasp errors (`rst_coordinate::grasp_error`: each grasp seen from the
//! reference grasp against the held relative pose), for `/object/pose`, the `object` frame of
//! `/tf`, the object's box on `/scene` and the grasp fields of `/coordination/error`.

use crate::arm::{status_code, ArmState};
use crate::msg::{GoalMsg, GraspErrors, ObjectPoseMsg, Rpy, Time, Q4, V3};
use crate::setup::CooperationSetup;
use crate::writer::Out;
use crate::RecordError;
use nalgebra::Isometry3;
use rst_coordinate::{grasp_error, CooperativeSpace};
use rst_core::TaskCommand;
use rst_kinematics::pose_error;
use std::io::{Seek, Write};

/// The cooperation's state: the task space, the poses of the last cycle and their errors.
pub(crate) struct Cooperation {
    /// Channel of `/object/pose`.
    pub channel: u16,
    space: CooperativeSpace,
    /// Setup indices of the holding arms, in the space's order (index 0: the grasp reference).
    arms: Vec<usize>,
    /// Edge lengths of the object's box \[m\].
    pub size_m: [f64; 3],
    /// Ids of the holding arms, comma-separated (the scene entity's metadata).
    pub arm_ids: String,
    /// Id of the grasp reference arm.
    reference_id: String,
    /// Scratch: the actual and the sensed POR poses of the holding arms, in `world`.
    por: Vec<Isometry3<f64>>,
    sensed_por: Vec<Isometry3<f64>>,
    /// Every holding arm's actual joint angles were finite in the last cycle.
    pub valid: bool,
    /// Every holding arm's sensed joint angles were finite in the last cycle.
    pub sensed_valid: bool,
    /// Object pose in `world` from the actual POR poses (meaningful with `valid`).
    pub world_from_object: Isometry3<f64>,
    /// Object pose in `world` from the sensed POR poses (meaningful with `sensed_valid`).
    pub world_from_sensed_object: Isometry3<f64>,
    /// The object command's goal in `world` in the last cycle.
    pub world_from_goal: Option<Isometry3<f64>>,
    /// Grasp errors of each holding arm against the reference (index 0, the reference: NaN).
    per_arm: Vec<GraspErrors>,
    /// The largest grasp errors over the holding arms.
    pub worst: GraspErrors,
}

impl Cooperation {
    /// The state of the validated cooperation `c` of `arms` (setup order), writing
    /// `/object/pose` on `channel`; tells the holding arms to track their sensed pose.
    pub fn new(
        channel: u16,
        c: &CooperationSetup,
        arms: &mut [ArmState],
    ) -> Result<Self, RecordError> {
        let dofs: Vec<usize> = c.arms.iter().map(|&a| arms[a].model.dof()).collect();
        let space = CooperativeSpace::new(c.object_from_grasp.clone(), &dofs)
            .map_err(|e| RecordError::setup("cooperation", e.to_string()))?;
        for &a in &c.arms {
            arms[a].track_sensed_pose();
        }
        let n = c.arms.len();
        Ok(Self {
            channel,
            space,
            arms: c.arms.clone(),
            size_m: c.size_m,
            arm_ids: c
                .arms
                .iter()
                .map(|&a| arms[a].id.as_str())
                .collect::<Vec<_>>()
                .join(","),
            reference_id: arms[c.arms[0]].id.clone(),
            por: vec![Isometry3::identity(); n],
            sensed_por: vec![Isometry3::identity(); n],
            valid: false,
            sensed_valid: false,
            world_from_object: Isometry3::identity(),
            world_from_sensed_object: Isometry3::identity(),
            world_from_goal: None,
            per_arm: vec![GraspErrors::NAN; n],
            worst: GraspErrors::NAN,
        })
    }

    /// Id of the reference arm of the grasp errors.
    pub fn reference_id(&self) -> &str {
        &self.reference_id
    }

    /// The grasp errors of the setup's arm `arm` against the grasp reference: NaN for the
    /// reference itself and for an arm that holds nothing.
    pub fn grasp_of(&self, arm: usize) -> GraspErrors {
        match self.arms.iter().position(|&a| a == arm) {
            Some(i) => self.per_arm[i],
            None => GraspErrors::NAN,
        }
    }

    /// The object poses and grasp errors of the cycle whose arm states are `arms` (setup order,
    /// after their update), and the object command's goal. Allocates nothing.
    pub fn update(&mut self, arms: &[ArmState], object: Option<&TaskCommand>) {
        self.valid = true;
        self.sensed_valid = true;
        for (i, &a) in self.arms.iter().enumerate() {
            let arm = &arms[a];
            self.valid &= arm.pose_ok;
            self.sensed_valid &= arm.sensed_pose_ok;
            self.por[i] = arm.world_from_por;
            self.sensed_por[i] = arm.world_from_sensed_por;
        }
        for e in &mut self.per_arm {
            *e = GraspErrors::NAN;
        }
        self.worst = GraspErrors::NAN;
        if self.valid {
            self.world_from_object = self.space.absolute_pose(&self.por);
            let worst = grasp_error(&self.space, &self.por);
            self.worst.position_m = worst.position_m;
            self.worst.attitude_rad = worst.attitude_rad;
            for i in 1..self.arms.len() {
                let (p, a) = relative_grasp_error(&self.space, &self.por, i);
                self.per_arm[i].position_m = p;
                self.per_arm[i].attitude_rad = a;
            }
        }
        if self.sensed_valid {
            self.world_from_sensed_object = self.space.absolute_pose(&self.sensed_por);
            let worst = grasp_error(&self.space, &self.sensed_por);
            self.worst.sensed_position_m = worst.position_m;
            self.worst.sensed_attitude_rad = worst.attitude_rad;
            for i in 1..self.arms.len() {
                let (p, a) = relative_grasp_error(&self.space, &self.sensed_por, i);
                self.per_arm[i].sensed_position_m = p;
                self.per_arm[i].sensed_attitude_rad = a;
            }
        }
        self.world_from_goal = object.and_then(|o| o.goal_in_base);
    }

    /// The actual object pose of the last cycle, when every holding arm's angles were finite.
    pub fn object_pose(&self) -> Option<Isometry3<f64>> {
        self.valid.then_some(self.world_from_object)
    }

    /// Write `/object/pose` of the cycle (after [`Self::update`] with the same `object`).
    pub fn write<W: Write + Seek>(
        &self,
        out: &mut Out<'_, W>,
        object: Option<&TaskCommand>,
        t: Time,
        tick: u64,
        t_s: f64,
    ) -> Result<(), RecordError> {
        let (position, orientation, rpy_rad) = pose_fields(self.valid, &self.world_from_object);
        let (sensed_position, sensed_orientation, sensed_rpy_rad) =
            pose_fields(self.sensed_valid, &self.world_from_sensed_object);
        let goal = self.world_from_goal.as_ref();
        let (actual_position_error_m, actual_angle_error_rad) = match goal {
            Some(g) if self.valid => {
                let e = pose_error(g, &self.world_from_object);
                (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
            }
            _ => (f64::NAN, f64::NAN),
        };
        // without an object command: its fields are absent (NaN, no status, no goal)
        let mut msg = ObjectPoseMsg {
            timestamp: t,
            tick,
            t_s,
            frame_id: "world",
            valid: self.valid,
            position,
            orientation,
            rpy_rad,
            sensed_valid: self.sensed_valid,
            sensed_position,
            sensed_orientation,
            sensed_rpy_rad,
            has_command: false,
            commanded_velocity: V3::NAN,
            commanded_angular_velocity: V3::NAN,
            status: "",
            status_code: -1,
            has_goal: false,
            goal_index: 0,
            goal: GoalMsg::NAN,
            position_error_m: f64::NAN,
            angle_error_rad: f64::NAN,
            actual_position_error_m,
            actual_angle_error_rad,
        };
        if let Some(o) = object {
            let tw = &o.twist_por_in_base;
            msg.has_command = true;
            msg.commanded_velocity = V3 {
                x: tw[0],
                y: tw[1],
                z: tw[2],
            };
            msg.commanded_angular_velocity = V3 {
                x: tw[3],
                y: tw[4],
                z: tw[5],
            };
            msg.status = o.status.as_str();
            msg.status_code = i32::from(status_code(o.status));
            msg.has_goal = goal.is_some();
            msg.goal_index = o.goal_index;
            msg.goal = goal.map_or(GoalMsg::NAN, GoalMsg::new);
            msg.position_error_m = o.position_error_m;
            msg.angle_error_rad = o.angle_error_rad;
        }
        out.emit_as(self.channel, &msg, |b| msg.proto(b))
    }
}

/// The position, orientation and roll-pitch-yaw of a pose, NaN when not `valid`.
fn pose_fields(valid: bool, pose: &Isometry3<f64>) -> (V3, Q4, Rpy) {
    if valid {
        (
            V3::from(pose.translation.vector),
            Q4::from(&pose.rotation),
            Rpy::from(&pose.rotation),
        )
    } else {
        (V3::NAN, Q4::NAN, Rpy::NAN)
    }
}

/// Position \[m\] and attitude \[rad\] error of arm `i`'s grasp (`i >= 1`) seen from the
/// reference grasp against the held relative pose: the per-arm terms whose largest
/// `rst_coordinate::grasp_error` returns (the same `pose_error` of the same poses).
fn relative_grasp_error(space: &CooperativeSpace, por: &[Isometry3<f64>], i: usize) -> (f64, f64) {
    let e = pose_error(&space.held_relative(i), &space.relative_pose(por, i));
    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
}
