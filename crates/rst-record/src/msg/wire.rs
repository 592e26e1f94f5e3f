//! The messages of `crate::msg` in the protobuf wire format of `crate::proto`'s definitions
//! (field numbers in the order of the JSON fields).

use super::*;

use crate::proto::{
    bool_field, double, int_field, nested, packed_doubles, packed_u8, quaternion, string,
    timestamp, varint_field, vector3,
};

impl V3 {
    fn proto(&self, b: &mut Vec<u8>, number: u32) {
        vector3(b, number, self.x, self.y, self.z);
    }
}

impl Q4 {
    fn proto(&self, b: &mut Vec<u8>, number: u32) {
        quaternion(b, number, self.x, self.y, self.z, self.w);
    }
}

impl Rpy {
    fn proto(&self, b: &mut Vec<u8>, number: u32) {
        vector3(b, number, self.roll, self.pitch, self.yaw);
    }
}

/// The header every custom message starts with: `timestamp`, `tick`, `t_s` (fields 1 to 3).
fn header(b: &mut Vec<u8>, t: Time, tick: u64, t_s: f64) {
    timestamp(b, 1, t.sec, t.nsec);
    varint_field(b, 2, tick);
    double(b, 3, t_s);
}

impl JointStateMsg<'_> {
    /// `rst.JointState`.
    pub fn proto(&self, b: &mut Vec<u8>) {
        header(b, self.timestamp, self.tick, self.t_s);
        packed_doubles(b, 4, self.position);
        packed_doubles(b, 5, self.velocity);
        packed_doubles(b, 6, self.commanded_velocity);
        packed_doubles(b, 7, self.sensed_position);
        packed_doubles(b, 8, self.sensed_velocity);
        packed_u8(b, 9, self.flags.0.iter().map(|f| f.bits()));
        packed_u8(
            b,
            10,
            self.at_stop
                .0
                .iter()
                .map(|f| u8::from(f.bits() & self.at_stop.1 != 0)),
        );
        packed_u8(
            b,
            11,
            self.rate_limited
                .0
                .iter()
                .map(|f| u8::from(f.bits() & self.rate_limited.1 != 0)),
        );
    }
}

impl PorMsg<'_> {
    /// `rst.PorState`.
    pub fn proto(&self, b: &mut Vec<u8>) {
        header(b, self.timestamp, self.tick, self.t_s);
        string(b, 4, self.frame_id);
        bool_field(b, 5, self.valid);
        self.position.proto(b, 6);
        self.orientation.proto(b, 7);
        self.rpy_rad.proto(b, 8);
        self.velocity.proto(b, 9);
        self.angular_velocity.proto(b, 10);
        double(b, 11, self.speed_m_s);
        double(b, 12, self.angular_speed_rad_s);
        self.commanded_velocity.proto(b, 13);
        self.commanded_angular_velocity.proto(b, 14);
        packed_u8(b, 15, self.mask.iter().map(|m| u8::from(*m)));
        string(b, 16, self.status);
        varint_field(b, 17, u64::from(self.status_code));
        bool_field(b, 18, self.has_goal);
        varint_field(b, 19, u64::from(self.goal_index));
        nested(b, 20, |b| {
            self.goal.position.proto(b, 1);
            self.goal.orientation.proto(b, 2);
            self.goal.rpy_rad.proto(b, 3);
        });
        double(b, 21, self.position_error_m);
        double(b, 22, self.angle_error_rad);
        double(b, 23, self.actual_position_error_m);
        double(b, 24, self.actual_angle_error_rad);
    }
}

impl ResolverMsg<'_> {
    /// `rst.ResolverDiagnostics`.
    pub fn proto(&self, b: &mut Vec<u8>) {
        header(b, self.timestamp, self.tick, self.t_s);
        packed_doubles(b, 4, self.weights);
        double(b, 5, self.sigma_min);
        double(b, 6, self.condition);
        double(b, 7, self.manipulability);
        double(b, 8, self.residual);
        double(b, 9, self.rate_scale);
        double(b, 10, self.damping);
        packed_u8(b, 11, self.at_stop.iter().map(|s| u8::from(*s)));
        varint_field(b, 12, u64::from(self.reasons));
        for name in self.reason_names.0.names() {
            string(b, 13, name);
        }
    }
}

impl EventsMsg<'_> {
    /// `rst.ArmEvents`.
    pub fn proto(&self, b: &mut Vec<u8>) {
        header(b, self.timestamp, self.tick, self.t_s);
        for e in self.events.events {
            let joint_name = usize::try_from(e.joint)
                .ok()
                .and_then(|j| self.events.joint_names.get(j))
                .map(String::as_str)
                .unwrap_or("");
            nested(b, 4, |b| {
                string(b, 1, e.kind);
                int_field(b, 2, i64::from(e.joint));
                string(b, 3, joint_name);
                string(b, 4, e.detail);
                double(b, 5, e.value);
            });
        }
    }
}

impl CoordinationMsg<'_> {
    /// `rst.CoordinationError`, or `rst.CooperativeCoordinationError` with `grasp`.
    pub fn proto(&self, b: &mut Vec<u8>) {
        header(b, self.timestamp, self.tick, self.t_s);
        string(b, 4, self.reference_arm);
        double(b, 5, self.position_m);
        double(b, 6, self.attitude_rad);
        double(b, 7, self.position_rms_m);
        double(b, 8, self.attitude_rms_rad);
        double(b, 9, self.position_drift_m);
        double(b, 10, self.attitude_drift_rad);
        for p in self.pairs.pairs {
            let arm = self.pairs.ids.get(p.arm).map(String::as_str).unwrap_or("");
            nested(b, 11, |b| {
                string(b, 1, arm);
                double(b, 2, p.position_m);
                double(b, 3, p.attitude_rad);
                p.delta.proto(b, 4);
                double(b, 5, p.position_drift_m);
                double(b, 6, p.attitude_drift_rad);
                if self.pairs.cooperative {
                    double(b, 7, p.grasp.position_m);
                    double(b, 8, p.grasp.attitude_rad);
                    double(b, 9, p.grasp.sensed_position_m);
                    double(b, 10, p.grasp.sensed_attitude_rad);
                }
            });
        }
        if let Some((reference, g)) = &self.grasp {
            string(b, 12, reference);
            double(b, 13, g.position_m);
            double(b, 14, g.attitude_rad);
            double(b, 15, g.sensed_position_m);
            double(b, 16, g.sensed_attitude_rad);
        }
    }
}

impl ObjectPoseMsg<'_> {
    /// `rst.ObjectPose`.
    pub fn proto(&self, b: &mut Vec<u8>) {
        header(b, self.timestamp, self.tick, self.t_s);
        string(b, 4, self.frame_id);
        bool_field(b, 5, self.valid);
        self.position.proto(b, 6);
        self.orientation.proto(b, 7);
        self.rpy_rad.proto(b, 8);
        bool_field(b, 9, self.sensed_valid);
        self.sensed_position.proto(b, 10);
        self.sensed_orientation.proto(b, 11);
        self.sensed_rpy_rad.proto(b, 12);
        bool_field(b, 13, self.has_command);
        self.commanded_velocity.proto(b, 14);
        self.commanded_angular_velocity.proto(b, 15);
        string(b, 16, self.status);
        int_field(b, 17, i64::from(self.status_code));
        bool_field(b, 18, self.has_goal);
        varint_field(b, 19, u64::from(self.goal_index));
        nested(b, 20, |b| {
            self.goal.position.proto(b, 1);
            self.goal.orientation.proto(b, 2);
            self.goal.rpy_rad.proto(b, 3);
        });
        double(b, 21, self.position_error_m);
        double(b, 22, self.angle_error_rad);
        double(b, 23, self.actual_position_error_m);
        double(b, 24, self.actual_angle_error_rad);
    }
}

impl FrameTransformMsg<'_> {
    /// One `foxglove.FrameTransform` as field `number` of the enclosing message.
    pub fn proto(&self, b: &mut Vec<u8>, number: u32) {
        nested(b, number, |b| {
            timestamp(b, 1, self.timestamp.sec, self.timestamp.nsec);
            string(b, 2, self.parent_frame_id);
            string(b, 3, self.child_frame_id);
            self.translation.proto(b, 4);
            self.rotation.proto(b, 5);
        });
    }
}
