//! The URDF's own kinematics from urdf-rs's parse (an independent parser), for the tests to
//! check the import against.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// Pose of `tip` in `base` at `q`, straight from the URDF definition: the product of every
/// joint's `Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll)` origin and, for moving joints,
/// `Rot(axis, q)`, from `base` down to `tip`.
pub fn urdf_fk(robot: &urdf_rs::Robot, base: &str, tip: &str, q: &[f64]) -> Isometry3<f64> {
    let mut chain = Vec::new();
    let mut cur = tip.to_string();
    while cur != base {
        let j = robot
            .joints
            .iter()
            .find(|j| j.child.link == cur)
            .expect("tip is below base");
        chain.push(j);
        cur = j.parent.link.clone();
    }
    chain.reverse();
    let mut t = Isometry3::identity();
    let mut k = 0;
    for j in chain {
        let [x, y, z] = j.origin.xyz.0;
        let [r, p, yaw] = j.origin.rpy.0;
        t *= Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(r, p, yaw),
        );
        if j.joint_type != urdf_rs::JointType::Fixed {
            let axis = Unit::new_normalize(Vector3::from(j.axis.xyz.0));
            t *= UnitQuaternion::from_axis_angle(&axis, q[k]);
            k += 1;
        }
    }
    t
}
