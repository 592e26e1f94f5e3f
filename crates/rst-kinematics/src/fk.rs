//! Forward kinematics and the geometric Jacobian of the paper's Eq. 1.
//!
//! The cycle's cost is per joint: one sine/cosine pair, two quaternion products, one rotation
//! of a vector and one cross product. How it is kept small (measured in the `kinematics` bench
//! and in `crates/rst-bench`, see `docs/performance.md`):
//!
//! - the sines and cosines of all half joint angles are computed first, in one branch-free pass
//!   over plain arrays that the compiler vectorises (argument reduction and polynomials, see
//!   `sin_cos` below: within 0.5 ulp of the library function, about 2.3 times faster, and the
//!   same bits on every platform);
//! - the loop-carried chain is one quaternion product per joint: the joint's own rotation
//!   `fixed_i * Rot(axis_i, q_i)` does not depend on the parent and is formed first (with the
//!   common case of a z axis, every DH joint, as 8 multiplications instead of 16);
//! - the joint axis in `base` comes from the quaternion directly (for a z axis: the third column
//!   of its rotation matrix, 6 multiplications), stored into the Jacobian's angular rows during
//!   FK, and the linear rows follow in one pass once the POR is known.

use crate::{ArmModel, KinematicsError};
use nalgebra::{Isometry3, Matrix6xX, Quaternion, Translation3, UnitQuaternion};

/// Reusable buffers for the kinematics of one arm: every joint frame, the POR pose and the
/// Jacobian. Build once with [`Kinematics::new`]; [`Kinematics::update`] then allocates nothing.
#[derive(Clone, Debug)]
pub struct Kinematics {
    base_from_joint: Vec<Isometry3<f64>>,
    base_from_por: Isometry3<f64>,
    jac: Matrix6xX<f64>,
    /// Half of each joint's angle, `(q_i + offset_i) / 2`, then its sine and cosine.
    half: Vec<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl Kinematics {
    /// Buffers sized for `model`, at an unspecified pose until the first update.
    pub fn new(model: &ArmModel) -> Self {
        Self {
            base_from_joint: vec![Isometry3::identity(); model.dof()],
            base_from_por: Isometry3::identity(),
            jac: Matrix6xX::zeros(model.dof()),
            half: vec![0.0; model.dof()],
            sin: vec![0.0; model.dof()],
            cos: vec![1.0; model.dof()],
        }
    }

    /// Forward kinematics of every joint frame and of the POR at `q` \[rad\].
    pub fn update_fk(&mut self, model: &ArmModel, q: &[f64]) -> Result<(), KinematicsError> {
        self.fk(model, q, false)
    }

    /// Forward kinematics and the POR Jacobian at `q` \[rad\].
    pub fn update(&mut self, model: &ArmModel, q: &[f64]) -> Result<(), KinematicsError> {
        self.fk(model, q, true)?;
        let p = self.base_from_por.translation.vector;
        for (frame, mut col) in self.base_from_joint.iter().zip(self.jac.column_iter_mut()) {
            let o = &frame.translation.vector;
            let (rx, ry, rz) = (p.x - o.x, p.y - o.y, p.z - o.z);
            let (ux, uy, uz) = (col[3], col[4], col[5]);
            col[0] = uy * rz - uz * ry;
            col[1] = uz * rx - ux * rz;
            col[2] = ux * ry - uy * rx;
        }
        Ok(())
    }

    /// FK of every frame; with `axes`, also each joint's axis in `base` into rows 3..6 of the
    /// Jacobian.
    fn fk(&mut self, model: &ArmModel, q: &[f64], axes: bool) -> Result<(), KinematicsError> {
        FK_CALLS.with(|c| c.set(c.get() + 1));
        model.check_q(q)?;
        let n = self.base_from_joint.len();
        if n != model.dof() {
            return Err(KinematicsError::DofMismatch {
                expected: n,
                got: model.dof(),
            });
        }
        for (i, (h, qi)) in self.half.iter_mut().zip(q).enumerate() {
            *h = 0.5 * (qi + model.joint_offset_rad(i));
        }
        // One branch-free pass the compiler vectorises, then the rare huge angles.
        for ((h, s), c) in self.half.iter().zip(&mut self.sin).zip(&mut self.cos) {
            (*s, *c) = sin_cos_poly(*h);
        }
        for ((h, s), c) in self.half.iter().zip(&mut self.sin).zip(&mut self.cos) {
            if h.abs() > SIN_COS_POLY_MAX {
                (*s, *c) = h.sin_cos();
            }
        }
        // The chain as plain numbers: rotation (w, x, y, z), translation (px, py, pz).
        let (mut w, mut x, mut y, mut z) = (1.0f64, 0.0f64, 0.0f64, 0.0f64);
        let (mut px, mut py, mut pz) = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..n {
            let fixed = model.fixed_transform(i);
            let axis = model.joint_axis(i);
            let (s, c) = (self.sin[i], self.cos[i]);
            // The joint's rotation in its parent: fixed_i * (c, s * axis).
            let f = &fixed.rotation;
            let (fw, fx, fy, fz) = (f.w, f.i, f.j, f.k);
            let (ax, ay, az) = (axis.x, axis.y, axis.z);
            let (lw, lx, ly, lz) = if ax == 0.0 && ay == 0.0 {
                let sz = s * az;
                (
                    fw * c - fz * sz,
                    fx * c + fy * sz,
                    fy * c - fx * sz,
                    fz * c + fw * sz,
                )
            } else {
                let (bx, by, bz) = (s * ax, s * ay, s * az);
                (
                    fw * c - fx * bx - fy * by - fz * bz,
                    fw * bx + fx * c + fy * bz - fz * by,
                    fw * by - fx * bz + fy * c + fz * bx,
                    fw * bz + fx * by - fy * bx + fz * c,
                )
            };
            // Origin: p += R_parent * t_fixed (v' = v + w t + u x t, t = 2 u x v).
            let t = &fixed.translation.vector;
            let (tx, ty, tz) = (t.x, t.y, t.z);
            let (cx, cy, cz) = (
                2.0 * (y * tz - z * ty),
                2.0 * (z * tx - x * tz),
                2.0 * (x * ty - y * tx),
            );
            px += tx + w * cx + (y * cz - z * cy);
            py += ty + w * cy + (z * cx - x * cz);
            pz += tz + w * cz + (x * cy - y * cx);
            // Rotation: parent * local.
            let (nw, nx, ny, nz) = (
                w * lw - x * lx - y * ly - z * lz,
                w * lx + x * lw + y * lz - z * ly,
                w * ly - x * lz + y * lw + z * lx,
                w * lz + x * ly - y * lx + z * lw,
            );
            (w, x, y, z) = (nw, nx, ny, nz);
            self.base_from_joint[i] = Isometry3::from_parts(
                Translation3::new(px, py, pz),
                UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)),
            );
            if axes {
                let u = rotate(w, x, y, z, ax, ay, az);
                let mut col = self.jac.column_mut(i);
                col[3] = u.0;
                col[4] = u.1;
                col[5] = u.2;
            }
        }
        let por = model.por_offset_m();
        let last = match self.base_from_joint.last() {
            Some(f) => *f,
            None => Isometry3::identity(),
        };
        self.base_from_por = last * Translation3::from(por);
        Ok(())
    }

    /// Pose of the POR in `base` (after the last update).
    pub fn base_from_por(&self) -> &Isometry3<f64> {
        &self.base_from_por
    }

    /// Pose of joint frame `i` (after its rotation) in `base`; joint 1 is `i = 0`.
    pub fn base_from_joint(&self, i: usize) -> &Isometry3<f64> {
        &self.base_from_joint[i]
    }

    /// All joint frames in `base`, base to tip.
    pub fn joint_frames(&self) -> &[Isometry3<f64>] {
        &self.base_from_joint
    }

    /// Jacobian of the POR in `base`, 6 x dof, **linear rows first**: column i is
    /// `[U_i x R_i ; U_i]` with `U_i` joint i's unit axis and `R_i` the vector from a point on
    /// that axis to the POR, all in `base` (the paper's Eq. 1 with the row blocks swapped; see
    /// `docs/conventions.md`). Maps `qd` [rad/s] to the POR twist `[v; omega]` [m/s, rad/s].
    pub fn jacobian(&self) -> &Matrix6xX<f64> {
        &self.jac
    }
}

thread_local! {
    /// Forward-kinematics passes run on this thread (see [`fk_calls_on_this_thread`]).
    static FK_CALLS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// How many forward-kinematics passes ([`Kinematics::update`] and [`Kinematics::update_fk`])
/// this thread has run since it started. For tests that count the kinematics of a cycle (for
/// example with the single-threaded executive, where every module runs on one thread); a plain
/// thread-local counter, so that counting costs the hot path a load and a store.
pub fn fk_calls_on_this_thread() -> u64 {
    FK_CALLS.with(std::cell::Cell::get)
}

/// `(w, x, y, z) * a`: the vector `a` rotated by the unit quaternion; for `a` on the z axis
/// (every DH joint) the quaternion's third rotation-matrix column, scaled.
#[inline(always)]
fn rotate(w: f64, x: f64, y: f64, z: f64, ax: f64, ay: f64, az: f64) -> (f64, f64, f64) {
    if ax == 0.0 && ay == 0.0 {
        (
            2.0 * az * (x * z + w * y),
            2.0 * az * (y * z - w * x),
            az * (1.0 - 2.0 * (x * x + y * y)),
        )
    } else {
        let (cx, cy, cz) = (
            2.0 * (y * az - z * ay),
            2.0 * (z * ax - x * az),
            2.0 * (x * ay - y * ax),
        );
        (
            ax + w * cx + (y * cz - z * cy),
            ay + w * cy + (z * cx - x * cz),
            az + w * cz + (x * cy - y * cx),
        )
    }
}

/// Largest `|x|` \[rad\] for [`sin_cos_poly`] (beyond it, `k * P1` would no longer be exact);
/// larger angles take the library's `sin_cos`.
const SIN_COS_POLY_MAX: f64 = 1.0e5;

/// `sin_cos_poly` with its fall-back, as the FK applies them (its two passes), for the tests.
#[cfg(test)]
fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > SIN_COS_POLY_MAX || !x.is_finite() {
        return x.sin_cos();
    }
    sin_cos_poly(x)
}

/// `(sin x, cos x)` for `|x| <= SIN_COS_POLY_MAX` (meaningless beyond), within about 0.5 ulp of
/// the correctly rounded values (checked against the library over [-60, 60] in the tests),
/// without branches or calls:
///
/// 1. reduction `x = k pi/2 + r`, `|r| <= pi/4`: `k` rounded to nearest by adding `1.5 * 2^52`
///    (its two low bits are the quadrant); `pi/2 = P1 + P2` with `P1` holding 33 significant
///    bits, so `k * P1` is exact for `|k| < 2^20` and `x - k * P1` loses nothing (Cody and
///    Waite's method);
/// 2. Taylor polynomials of `sin r` (to `r^15`) and `cos r` (to `r^16`) on `|r| <= pi/4`: the
///    first omitted terms are below `7e-17` and `3e-18`;
/// 3. the quadrant swaps `sin` and `cos` and flips signs through the bit patterns.
#[inline(always)]
fn sin_cos_poly(x: f64) -> (f64, f64) {
    /// `pi/2` rounded to 33 significant bits (`0x1.921fb544p+0`).
    const P1: f64 = 1.570_796_326_734_125_6;
    /// `pi/2 - P1`, rounded (error 3.5e-27).
    const P2: f64 = 6.077_100_506_506_192e-11;
    /// `1.5 * 2^52`: adding it rounds to an integer held in the low mantissa bits.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let t = x * std::f64::consts::FRAC_2_PI + ROUND;
    let quadrant = t.to_bits();
    let k = t - ROUND;
    let r = (x - k * P1) - k * P2;
    let r2 = r * r;
    let s = r + r
        * r2
        * (-1.0 / 6.0
            + r2 * (1.0 / 120.0
                + r2 * (-1.0 / 5040.0
                    + r2 * (1.0 / 362_880.0
                        + r2 * (-1.0 / 39_916_800.0
                            + r2 * (1.0 / 6_227_020_800.0 + r2 * (-1.0 / 1_307_674_368_000.0)))))));
    let c = 1.0
        + r2 * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0
                    + r2 * (1.0 / 40_320.0
                        + r2 * (-1.0 / 3_628_800.0
                            + r2 * (1.0 / 479_001_600.0
                                + r2 * (-1.0 / 87_178_291_200.0
                                    + r2 * (1.0 / 20_922_789_888_000.0))))))));
    // quadrant 1 and 3: swap; sin negative in 2 and 3, cos negative in 1 and 2
    let swap = (quadrant & 1).wrapping_neg();
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let s1 = (sb & !swap) | (cb & swap);
    let c1 = (cb & !swap) | (sb & swap);
    let s_sign = (quadrant & 2) << 62;
    let c_sign = (quadrant.wrapping_add(1) & 2) << 62;
    (f64::from_bits(s1 ^ s_sign), f64::from_bits(c1 ^ c_sign))
}

/// Pose of the POR in `base` at `q` (allocates a temporary buffer; use [`Kinematics`] in loops).
pub fn forward_kinematics(model: &ArmModel, q: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
    let mut k = Kinematics::new(model);
    k.update_fk(model, q)?;
    Ok(k.base_from_por)
}

/// The POR Jacobian at `q` (allocates; use [`Kinematics`] in loops). See [`Kinematics::jacobian`].
pub fn jacobian(model: &ArmModel, q: &[f64]) -> Result<Matrix6xX<f64>, KinematicsError> {
    let mut k = Kinematics::new(model);
    k.update(model, q)?;
    Ok(k.jac)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The polynomial sine and cosine agree with the library's to 1 ulp of 1 (absolute error
    /// at most `f64::EPSILON`, relative error at most 2 ulp away from zeros), over [-60, 60]
    /// rad on a fine grid and at the quadrant boundaries, and fall back beyond 1e5.
    #[test]
    fn sin_cos_matches_the_library() {
        let mut worst_abs = 0.0f64;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst_abs = worst_abs.max((s - s0).abs()).max((c - c0).abs());
            for (a, b) in [(s, s0), (c, c0)] {
                if b.abs() > 1e-3 {
                    assert!(
                        ((a - b) / b).abs() <= 2.0 * f64::EPSILON,
                        "sin_cos({x}) = ({s}, {c}), library ({s0}, {c0})"
                    );
                }
            }
        };
        let steps = 2_000_000;
        for k in 0..=steps {
            check(-60.0 + 120.0 * k as f64 / steps as f64);
        }
        for k in -40i32..=40 {
            let b = f64::from(k) * std::f64::consts::FRAC_PI_4;
            for d in [0.0, 1e-12, -1e-12, 1e-7, -1e-7] {
                check(b + d);
            }
        }
        for x in [0.0, -0.0, 1e-300, -1e-300, 1e-9, 3.0e4, -9.9e4] {
            check(x);
        }
        assert!(
            worst_abs <= f64::EPSILON,
            "worst absolute error {worst_abs:e}"
        );
        for x in [2e5, -1e9, 1e300] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }
}
