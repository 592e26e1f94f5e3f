//! The ranges of the physical quantities rst takes (`docs/cli.md`, "Ranges"): a value outside
//! is refused where it is read, by `rst-sim validate` and a run alike, instead of overflowing
//! at the first tick. The bounds are far beyond any arm (a 1 km link, a 1 km/s tool speed) and
//! far inside what double precision handles in the kinematics and the solvers.
//!
//! Each check returns a message that ends `got VALUE` (the value in short form), as every
//! module's parameter check does.

use crate::fmt::short;

/// The largest length \[m\]: link lengths, offsets, positions, goals.
pub const MAX_LENGTH_M: f64 = 1e3;
/// The largest linear speed \[m/s\]: speed limits, jog speeds.
pub const MAX_SPEED_M_S: f64 = 1e3;
/// The largest linear acceleration \[m/s^2\].
pub const MAX_ACCEL_M_S2: f64 = 1e5;
/// The largest angle \[deg\] (ten turns): hardstops, offsets, sensor noise, bias and
/// quantization.
pub const MAX_ANGLE_DEG: f64 = 3600.0;
/// The largest angular speed \[deg/s\]: joint rate limits, angular speed limits, jog rates.
pub const MAX_ANGULAR_SPEED_DEG_S: f64 = 1e5;
/// The largest angular acceleration \[deg/s^2\].
pub const MAX_ANGULAR_ACCEL_DEG_S2: f64 = 1e7;

fn within(v: f64, max: f64, range: &str) -> Result<(), String> {
    if v.is_finite() && v.abs() <= max {
        Ok(())
    } else {
        Err(format!(
            "must be a finite number within {range}, got {}",
            short(v)
        ))
    }
}

/// A length \[m\], within +-[`MAX_LENGTH_M`].
pub fn length_m(v: f64) -> Result<(), String> {
    within(v, MAX_LENGTH_M, "+-1000 m")
}

/// A linear speed \[m/s\], within +-[`MAX_SPEED_M_S`].
pub fn speed_m_s(v: f64) -> Result<(), String> {
    within(v, MAX_SPEED_M_S, "+-1000 m/s")
}

/// A linear acceleration \[m/s^2\], within +-[`MAX_ACCEL_M_S2`].
pub fn accel_m_s2(v: f64) -> Result<(), String> {
    within(v, MAX_ACCEL_M_S2, "+-1e5 m/s^2")
}

/// An angle \[deg\], within +-[`MAX_ANGLE_DEG`].
pub fn angle_deg(v: f64) -> Result<(), String> {
    within(v, MAX_ANGLE_DEG, "+-3600 deg")
}

/// An angle \[rad\], within +-[`MAX_ANGLE_DEG`] in radians.
pub fn angle_rad(v: f64) -> Result<(), String> {
    within(v, MAX_ANGLE_DEG.to_radians(), "+-3600 deg (+-62.8 rad)")
}

/// An angular speed \[deg/s\], within +-[`MAX_ANGULAR_SPEED_DEG_S`].
pub fn angular_speed_deg_s(v: f64) -> Result<(), String> {
    within(v, MAX_ANGULAR_SPEED_DEG_S, "+-1e5 deg/s")
}

/// An angular speed \[rad/s\], within +-[`MAX_ANGULAR_SPEED_DEG_S`] in radians.
pub fn angular_speed_rad_s(v: f64) -> Result<(), String> {
    within(
        v,
        MAX_ANGULAR_SPEED_DEG_S.to_radians(),
        "+-1e5 deg/s (+-1745 rad/s)",
    )
}

/// An angular acceleration \[rad/s^2\], within +-[`MAX_ANGULAR_ACCEL_DEG_S2`] in radians.
pub fn angular_accel_rad_s2(v: f64) -> Result<(), String> {
    within(
        v,
        MAX_ANGULAR_ACCEL_DEG_S2.to_radians(),
        "+-1e7 deg/s^2 (+-1.7e5 rad/s^2)",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_hold_and_messages_end_with_the_value() {
        assert_eq!(length_m(1e3), Ok(()));
        assert_eq!(length_m(-1e3), Ok(()));
        assert_eq!(
            length_m(1e308),
            Err("must be a finite number within +-1000 m, got 1e308".into())
        );
        assert!(length_m(f64::NAN).unwrap_err().ends_with("got NaN"));
        assert!(speed_m_s(1000.5).is_err());
        assert!(angle_rad(63.0).is_err() && angle_rad(62.8).is_ok());
        assert!(angular_speed_rad_s(1746.0).is_err() && angular_speed_rad_s(1745.0).is_ok());
        assert!(angle_deg(-3600.0).is_ok() && angle_deg(-3600.1).is_err());
        assert!(accel_m_s2(1e5).is_ok() && accel_m_s2(1.1e5).is_err());
        assert!(angular_accel_rad_s2(1.7e5).is_ok() && angular_accel_rad_s2(1.8e5).is_err());
        assert!(angular_speed_deg_s(1e5).is_ok() && angular_speed_deg_s(2e5).is_err());
    }
}
