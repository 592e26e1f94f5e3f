//! Reproducible random numbers without a generator crate ([`SplitMix64`]), and start poses
//! around a given one ([`starts_around`]), for tests and comparisons that must draw the same
//! values on every machine.

use rst_kinematics::ArmModel;

/// Vigna's SplitMix64: a 64-bit state, one addition and two multiply-xor-shifts per draw.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in `[-1, 1]`.
    pub fn symmetric(&mut self) -> f64 {
        (self.next_u64() as f64 / u64::MAX as f64) * 2.0 - 1.0
    }

    /// An index below `n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// An element of `xs` (not empty).
    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

/// `n` start poses \[deg\] of `arm`, each joint uniform within `spread_deg` of `center_deg` and
/// at least `margin_rad` inside its stops (draws outside are skipped), from `seed`.
pub fn starts_around(
    arm: &ArmModel,
    center_deg: &[f64],
    spread_deg: f64,
    margin_rad: f64,
    n: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let q: Vec<f64> = center_deg
            .iter()
            .map(|v| v + spread_deg * rng.symmetric())
            .collect();
        if q.iter().zip(arm.joints()).all(|(v, j)| {
            let r = v.to_radians();
            r > j.low_rad + margin_rad && r < j.high_rad - margin_rad
        }) {
            out.push(q);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_lie_within_the_spread_and_inside_the_stops() {
        let arm = crate::k1607();
        let center = [78.0, 63.0, 59.0, -117.0, 99.0, -64.0, 123.0];
        let starts = starts_around(&arm, &center, 20.0, 0.1, 50, 3);
        assert_eq!(starts.len(), 50);
        for q in &starts {
            for ((v, c), j) in q.iter().zip(&center).zip(arm.joints()) {
                assert!((v - c).abs() <= 20.0);
                assert!(v.to_radians() > j.low_rad + 0.1 && v.to_radians() < j.high_rad - 0.1);
            }
        }
        assert_eq!(starts, starts_around(&arm, &center, 20.0, 0.1, 50, 3));
        assert_ne!(starts, starts_around(&arm, &center, 20.0, 0.1, 50, 4));
    }
}
