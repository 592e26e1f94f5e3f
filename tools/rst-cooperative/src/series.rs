//! The inter-arm error of a run, read back from its recording (`/coordination/error`,
//! `docs/recording.md`): every number of the page's table and figures comes from the files.

use anyhow::{bail, Context};
use rst_report::data::{next_cycle, number};
use std::path::Path;

/// The topic read.
pub const TOPIC: &str = "/coordination/error";

/// The relative grasp errors of a cooperative run, one entry per cycle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GraspSeries {
    /// `grasp_position_error_m`: from the actual POR poses \[m\].
    pub position_m: Vec<f64>,
    /// `grasp_attitude_error_rad`: actual \[rad\].
    pub attitude_rad: Vec<f64>,
    /// `sensed_grasp_position_error_m`: from the sensed POR poses, what the coordinator sees
    /// \[m\].
    pub sensed_position_m: Vec<f64>,
    /// `sensed_grasp_attitude_error_rad` \[rad\].
    pub sensed_attitude_rad: Vec<f64>,
}

/// `/coordination/error` of a two-arm run, one entry per cycle (tick 0, 1, ...).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ErrorSeries {
    /// Sim time \[s\].
    pub t_s: Vec<f64>,
    /// `position_m`: the distance between the two PORs (actual) \[m\]. Run 5's PORs coincide
    /// at the start, and the cooperative run's held relative grasp pose is the identity, so in
    /// both runs this is the relative grasp error's position part.
    pub position_m: Vec<f64>,
    /// `attitude_rad`: the angle of `R_2 R_1^T` (actual) \[rad\].
    pub attitude_rad: Vec<f64>,
    /// The grasp errors (cooperative runs only).
    pub grasp: Option<GraspSeries>,
}

impl ErrorSeries {
    /// Read the series from the recording `path`.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let bytes = rst_record::read::read_file(path)?;
        Self::from_bytes(&bytes).with_context(|| format!("reading {}", path.display()))
    }

    /// [`ErrorSeries::read`] from the bytes of a recording.
    pub fn from_bytes(bytes: &[u8]) -> anyhow::Result<Self> {
        let mut s = Self::default();
        let mut grasp = GraspSeries::default();
        let mut cooperative = None;
        for m in rst_record::read::messages(bytes)? {
            let m = m?;
            if m.topic != TOPIC {
                continue;
            }
            let v = &m.value;
            (|| -> anyhow::Result<()> {
                s.t_s.push(next_cycle(v, s.t_s.len())?);
                s.position_m.push(number(v, "position_m")?);
                s.attitude_rad.push(number(v, "attitude_rad")?);
                let has_grasp = v.get("grasp_position_error_m").is_some();
                if *cooperative.get_or_insert(has_grasp) != has_grasp {
                    bail!("grasp errors in some cycles only");
                }
                if has_grasp {
                    for (key, values) in [
                        ("grasp_position_error_m", &mut grasp.position_m),
                        ("grasp_attitude_error_rad", &mut grasp.attitude_rad),
                        (
                            "sensed_grasp_position_error_m",
                            &mut grasp.sensed_position_m,
                        ),
                        (
                            "sensed_grasp_attitude_error_rad",
                            &mut grasp.sensed_attitude_rad,
                        ),
                    ] {
                        values.push(number(v, key)?);
                    }
                }
                Ok(())
            })()
            .with_context(|| format!("{TOPIC} sequence {}", m.sequence))?;
        }
        if s.t_s.is_empty() {
            bail!("no {TOPIC} messages");
        }
        if cooperative == Some(true) {
            s.grasp = Some(grasp);
        }
        Ok(s)
    }
}

/// Largest and RMS of a series (RMS over every cycle).
pub fn max_rms(v: &[f64]) -> (f64, f64) {
    let max = v.iter().copied().fold(0.0, f64::max);
    let rms = if v.is_empty() {
        0.0
    } else {
        (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
    };
    (max, rms)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_and_rms_of_a_series() {
        let (max, rms) = max_rms(&[3.0, -4.0, 0.0]);
        assert!((max - 3.0).abs() < 1e-15);
        assert!((rms - (25.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(max_rms(&[]), (0.0, 0.0));
    }
}
