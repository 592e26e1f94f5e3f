//! Claim h: the POR moves along straight lines at trapezoidal speeds ([`StraightLineMotion`]),
//! in Run 1 and with a rotation added.

use crate::data::ArmSeries;
use crate::evidence::Evidence;
use crate::metrics;
use crate::specs::CLAIM_H_ROTATION_DEG;
use nalgebra::Vector3;
use serde::Serialize;

/// Linearity of one run's POR histories (claim h).
#[derive(Clone, Debug, Serialize)]
pub struct Linearity {
    /// Largest residual of straight-line fits to each linear velocity component over the
    /// acceleration, cruise and deceleration regions (in that order), in percent of the peak
    /// speed.
    pub velocity_residual_pct: [f64; 3],
    /// The same for the angular velocity, percent of the peak angular speed.
    pub angular_velocity_residual_pct: [f64; 3],
    /// Largest residual of straight-line fits to each POR position component over the
    /// translational cruise, percent of the distance covered in it.
    pub position_cruise_residual_pct: f64,
    /// Largest residual of straight-line fits to each pitch-yaw-roll angle over the rotational
    /// cruise \[deg\].
    pub pyr_cruise_residual_deg: f64,
    /// The same in percent of the rotation in the cruise.
    pub pyr_cruise_residual_pct: f64,
    /// The same for the components of the rotation vector from the start (which a rotation
    /// about a fixed axis at constant rate keeps linear), percent.
    pub rotvec_cruise_residual_pct: f64,
    /// Rotation during the rotational cruise \[deg\].
    pub cruise_rotation_deg: f64,
}

/// Claim h.
#[derive(Clone, Debug, Serialize)]
pub struct StraightLineMotion {
    /// Run 1 (its maneuver holds the orientation: the rotational parts are noise).
    pub run1: Linearity,
    /// Run 1's maneuver with an added rotation.
    pub rotation: Option<Linearity>,
    /// The added rotation, roll, pitch, yaw about world \[deg\].
    pub rotation_rpy_deg: [f64; 3],
}

fn linearity(a: &ArmSeries) -> Linearity {
    let t = &a.t_s;
    let speed: Vec<f64> = a.commanded_velocity.iter().map(|v| v.norm()).collect();
    let wspeed: Vec<f64> = a
        .commanded_angular_velocity
        .iter()
        .map(|v| v.norm())
        .collect();
    let region_residual = |regions: &[std::ops::Range<usize>; 3], v: &[Vector3<f64>], peak: f64| {
        regions.clone().map(|r| {
            if r.len() < 3 || peak <= 0.0 {
                return f64::NAN;
            }
            let worst = (0..3)
                .map(|c| {
                    let y: Vec<f64> = v[r.clone()].iter().map(|x| x[c]).collect();
                    metrics::line_fit_residual(&t[r.clone()], &y)
                })
                .fold(0.0, f64::max);
            100.0 * worst / peak
        })
    };
    let peak = |v: &[Vector3<f64>]| v.iter().map(|x| x.norm()).fold(0.0, f64::max);
    // Regions from the commanded speed; the first and last cycle of each are left out (the
    // actual speed follows the command one motor lag later).
    let trim = |r: std::ops::Range<usize>| (r.start + 1)..r.end.saturating_sub(1).max(r.start + 1);
    let (v_res, p_res) = match metrics::speed_regions(&speed, 1e-3, 0.05) {
        Some([acc, cru, dec]) => {
            let regions = [trim(acc), trim(cru.clone()), trim(dec)];
            let cr = trim(cru);
            let dist = (a.por_position[cr.end - 1] - a.por_position[cr.start]).norm();
            let mut worst: f64 = 0.0;
            for c in 0..3 {
                let y: Vec<f64> = a.por_position[cr.clone()].iter().map(|x| x[c]).collect();
                worst = worst.max(metrics::line_fit_residual(&t[cr.clone()], &y));
            }
            (
                region_residual(&regions, &a.por_velocity, peak(&a.por_velocity)),
                100.0 * worst / dist,
            )
        }
        None => ([f64::NAN; 3], f64::NAN),
    };
    let mut out = Linearity {
        velocity_residual_pct: v_res,
        angular_velocity_residual_pct: [f64::NAN; 3],
        position_cruise_residual_pct: p_res,
        pyr_cruise_residual_deg: f64::NAN,
        pyr_cruise_residual_pct: f64::NAN,
        rotvec_cruise_residual_pct: f64::NAN,
        cruise_rotation_deg: 0.0,
    };
    if let Some([acc, cru, dec]) = metrics::speed_regions(&wspeed, 1e-3, 0.05) {
        let regions = [trim(acc), trim(cru.clone()), trim(dec)];
        out.angular_velocity_residual_pct = region_residual(
            &regions,
            &a.por_angular_velocity,
            peak(&a.por_angular_velocity),
        );
        let cr = trim(cru);
        let r0 = a.por_orientation[0];
        let rot = (a.por_orientation[cr.end - 1] * a.por_orientation[cr.start].inverse()).angle();
        out.cruise_rotation_deg = rot.to_degrees();
        let mut pyr: [Vec<f64>; 3] = Default::default();
        for q in &a.por_orientation[cr.clone()] {
            let (p, y, r) = metrics::pitch_yaw_roll(q);
            pyr[0].push(p);
            pyr[1].push(y);
            pyr[2].push(r);
        }
        let mut worst: f64 = 0.0;
        for angles in &mut pyr {
            metrics::unwrap_angles(angles);
            worst = worst.max(metrics::line_fit_residual(&t[cr.clone()], angles));
        }
        out.pyr_cruise_residual_deg = worst.to_degrees();
        out.pyr_cruise_residual_pct = 100.0 * worst / rot;
        let mut worst_rv: f64 = 0.0;
        for c in 0..3 {
            let y: Vec<f64> = a.por_orientation[cr.clone()]
                .iter()
                .map(|q| rst_kinematics::rotation_vector(&(q * r0.inverse()))[c])
                .collect();
            worst_rv = worst_rv.max(metrics::line_fit_residual(&t[cr.clone()], &y));
        }
        out.rotvec_cruise_residual_pct = 100.0 * worst_rv / rot;
    }
    out
}

/// Pitch-yaw-roll angles of an orientation history \[deg\], unwrapped.
pub fn pyr_history_deg(a: &ArmSeries) -> [Vec<f64>; 3] {
    let mut out: [Vec<f64>; 3] = Default::default();
    for q in &a.por_orientation {
        let (p, y, r) = metrics::pitch_yaw_roll(q);
        out[0].push(p);
        out[1].push(y);
        out[2].push(r);
    }
    for v in &mut out {
        metrics::unwrap_angles(v);
        for x in v.iter_mut() {
            *x = x.to_degrees();
        }
    }
    out
}

/// Claim h: Run 1, and the rotation variant where it exists.
pub(crate) fn straight_line_motion(ev: &Evidence) -> anyhow::Result<StraightLineMotion> {
    let a1 = ev.arm("run1")?;
    Ok(StraightLineMotion {
        run1: linearity(a1),
        rotation: if ev.has("h_rotation") {
            Some(linearity(ev.arm("h_rotation")?))
        } else {
            None
        },
        rotation_rpy_deg: [
            CLAIM_H_ROTATION_DEG.0,
            CLAIM_H_ROTATION_DEG.1,
            CLAIM_H_ROTATION_DEG.2,
        ],
    })
}
