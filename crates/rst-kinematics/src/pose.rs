//! Pose error, rotation vectors and roll-pitch-yaw: the one place later crates take them from.

use nalgebra::{Isometry3, UnitQuaternion, Vector3, Vector6};

/// Rotation vector (axis times angle, angle in [0, pi]) of a rotation \[rad\].
/// Robust at 0 and at pi (computed through the unit quaternion with `w >= 0`).
pub fn rotation_vector(r: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = if r.w < 0.0 {
        UnitQuaternion::new_unchecked(-r.into_inner())
    } else {
        *r
    };
    let v = q.imag();
    let s = v.norm();
    if s < 1e-300 {
        return Vector3::zeros();
    }
    // angle = 2 atan2(|v|, w), exact for all angles
    let angle = 2.0 * s.atan2(q.w);
    v * (angle / s)
}

/// Pose error, desired minus actual, linear first, in the frame both poses are given in
/// (normally `base`): `[p_target - p_actual ; rotvec(R_target * R_actual^T)]` [m, rad].
///
/// The angular part is the rotation that takes the actual orientation to the target's, as a
/// rotation vector in the common frame: the eigen-axis of the paper's Eq. 9 times the angle.
pub fn pose_error(target: &Isometry3<f64>, actual: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - actual.translation.vector;
    let dr = rotation_vector(&(target.rotation * actual.rotation.inverse()));
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Roll, pitch, yaw \[rad\] of a rotation, fixed axes X then Y then Z (`R = Rz * Ry * Rx`), as
/// nalgebra's `euler_angles`.
pub fn rpy(r: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (roll, pitch, yaw) = r.euler_angles();
    Vector3::new(roll, pitch, yaw)
}

/// Rotation from roll, pitch, yaw \[rad\], fixed axes X then Y then Z (`R = Rz * Ry * Rx`).
pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(roll, pitch, yaw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rotation_vector_round_trips_including_near_pi() {
        for angle in [
            0.0,
            1e-9,
            0.3,
            2.0,
            std::f64::consts::PI - 1e-9,
            std::f64::consts::PI,
        ] {
            let axis = Vector3::new(0.2, -0.5, 0.7).normalize();
            let r = UnitQuaternion::from_scaled_axis(axis * angle);
            let v = rotation_vector(&r);
            assert_relative_eq!(v.norm(), angle, epsilon = 1e-12);
            let back = UnitQuaternion::from_scaled_axis(v);
            assert!(back.angle_to(&r) < 1e-9);
        }
    }

    #[test]
    fn pose_error_is_target_minus_actual() {
        let actual = Isometry3::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.1, 0.0, 0.0));
        let target = Isometry3::new(Vector3::new(1.5, 2.0, 2.0), Vector3::new(0.4, 0.0, 0.0));
        let e = pose_error(&target, &actual);
        assert_relative_eq!(
            e,
            Vector6::new(0.5, 0.0, -1.0, 0.3, 0.0, 0.0),
            epsilon = 1e-12
        );
        assert_relative_eq!(pose_error(&actual, &actual).norm(), 0.0, epsilon = 1e-15);
    }

    #[test]
    fn rpy_round_trips() {
        let r = from_rpy(0.3, -0.4, 1.2);
        assert_relative_eq!(rpy(&r), Vector3::new(0.3, -0.4, 1.2), epsilon = 1e-12);
    }
}
