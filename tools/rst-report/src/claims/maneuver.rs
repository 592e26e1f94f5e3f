//! The maneuver of the paper's runs and why it was chosen: its self-motion direction and the
//! joints' margins to their stops.

use super::common::deg;
use crate::evidence::Evidence;
use crate::specs::PAPER_RUNS;
use anyhow::{anyhow, bail};
use nalgebra::DMatrix;
use serde::Serialize;

/// The maneuver and why it was chosen (the planar center pose of `shared/K1607.md`).
#[derive(Clone, Debug, Serialize)]
pub struct Maneuver {
    /// Initial joint angles \[deg\].
    pub q0_deg: Vec<f64>,
    /// POR displacement start to goal, world \[m\].
    pub displacement_m: [f64; 3],
    /// Its length \[m\].
    pub distance_m: f64,
    /// Rotation angle start to goal \[deg\].
    pub rotation_deg: f64,
    /// Unit self-motion (null-space) direction of the 6 x 7 Jacobian at q0 (sign: largest
    /// component positive).
    pub null_space_q0: Vec<f64>,
    /// The same at the paper's center pose (zero on joints 2, 4, 6).
    pub null_space_center: Vec<f64>,
    /// Largest |component| of the null-space direction on the pitch joints 2, 4, 6 over the
    /// run (Run 1).
    pub min_pitch_null_share: f64,
    /// Smallest |component| on the pitch joints at q0.
    pub pitch_null_share_q0: f64,
    /// Smallest distance of any joint from its hardstops over Runs 1 to 5 \[deg\].
    pub min_stop_margin_deg: f64,
    /// Percent deviation of each joint from its center at q0 (the Run 4 measure).
    pub deviation_pct_q0: Vec<f64>,
    /// Smallest and largest of them.
    pub deviation_pct_q0_range: [f64; 2],
}

/// Unit null vector of a 6 x 7 matrix by cofactors: `n_i = (-1)^i det(J without column i)`.
fn null_vector(j: &DMatrix<f64>) -> Vec<f64> {
    let n = j.ncols();
    let mut v: Vec<f64> = (0..n)
        .map(|i| {
            let m = j.clone().remove_column(i);
            let d = m.determinant();
            if i % 2 == 0 {
                d
            } else {
                -d
            }
        })
        .collect();
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    // exact zeros of the planar pose come out as +-1e-17: make them zeros
    for x in &mut v {
        if x.abs() < 1e-12 * norm {
            *x = 0.0;
        }
    }
    let big = v
        .iter()
        .copied()
        .fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
    let s = if big < 0.0 { -1.0 } else { 1.0 } / norm.max(f64::MIN_POSITIVE);
    for x in &mut v {
        *x = if *x == 0.0 { 0.0 } else { *x * s };
    }
    v
}

/// The unit self-motion direction of a 7-joint model's Jacobian at `q` \[rad\].
pub fn null_at(model: &rst_kinematics::ArmModel, q: &[f64]) -> anyhow::Result<Vec<f64>> {
    let mut kin = rst_kinematics::Kinematics::new(model);
    kin.update(model, q)
        .map_err(|e| anyhow!("kinematics at {q:?}: {e}"))?;
    let jac = kin.jacobian();
    let m = DMatrix::from_fn(jac.nrows(), jac.ncols(), |r, c| jac[(r, c)]);
    if m.nrows() != 6 || m.ncols() != 7 {
        bail!("the null-space check expects a 7-joint arm");
    }
    Ok(null_vector(&m))
}

/// Smallest |component| of a self-motion direction on the pitch joints 2, 4, 6.
pub fn pitch_share(n: &[f64]) -> f64 {
    [1usize, 3, 5]
        .iter()
        .map(|&i| n[i].abs())
        .fold(f64::INFINITY, f64::min)
}

/// The maneuver of Run 1 and the margins of Runs 1 to 5.
pub(crate) fn maneuver(ev: &Evidence) -> anyhow::Result<Maneuver> {
    let model = ev.model("run1")?;
    let a1 = ev.arm("run1")?;
    let null_q0 = null_at(model, &a1.q[0])?;
    let null_center = null_at(model, model.centers().as_slice())?;
    let mut min_share = f64::INFINITY;
    for q in &a1.q {
        min_share = min_share.min(pitch_share(&null_at(model, q)?));
    }
    let mut margin = f64::INFINITY;
    for (name, _) in PAPER_RUNS {
        for a in &ev.data[name].arms {
            for q in &a.q {
                for (x, j) in q.iter().zip(model.joints()) {
                    margin = margin.min((x - j.low_rad).min(j.high_rad - x));
                }
            }
        }
    }
    let p0 = a1.por_position[0];
    let p1 = *a1.por_position.last().unwrap_or(&p0);
    let r0 = a1.por_orientation[0];
    let r1 = *a1.por_orientation.last().unwrap_or(&r0);
    let dev_q0: Vec<f64> = model
        .joints()
        .iter()
        .zip(&a1.q[0])
        .map(|(j, q)| 100.0 * rst_resolve::weighting::percent_deviation(j, *q))
        .collect();
    Ok(Maneuver {
        deviation_pct_q0_range: [
            dev_q0.iter().copied().fold(f64::INFINITY, f64::min),
            dev_q0.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ],
        deviation_pct_q0: dev_q0,
        q0_deg: deg(&a1.q[0]),
        displacement_m: [p1.x - p0.x, p1.y - p0.y, p1.z - p0.z],
        distance_m: (p1 - p0).norm(),
        rotation_deg: (r1 * r0.inverse()).angle().to_degrees(),
        pitch_null_share_q0: pitch_share(&null_q0),
        null_space_q0: null_q0,
        null_space_center: null_center,
        min_pitch_null_share: min_share,
        min_stop_margin_deg: margin.to_degrees(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_vector_is_in_the_kernel_and_unit() {
        // a well-conditioned 6 x 7 matrix: identity plus a smooth perturbation, one extra column
        let j = DMatrix::from_fn(6, 7, |r, c| {
            f64::from(u8::from(r == c)) + 0.3 * ((r * 7 + c) as f64 * 1.3).sin()
        });
        let n = null_vector(&j);
        let v = nalgebra::DVector::from_vec(n.clone());
        assert!((&j * &v).norm() < 1e-12, "{}", (&j * &v).norm());
        assert!((v.norm() - 1.0).abs() < 1e-12);
    }
}
