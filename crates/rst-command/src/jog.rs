//! A constant POR twist (jog), forever or for a duration.

use crate::spec::{in_range, positive, twist};
use rst_core::limits;
use rst_core::{
    CommandSource, CommandStatus, JointState, Module, ModuleError, PoseJacobian, TaskCommand,
    TaskMask, Tick, Twist,
};
use serde::{Deserialize, Serialize};

/// Parameters of the jog source. SI units, `base` frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Linear POR velocity in `base` \[m/s\]. Default zero.
    #[serde(default)]
    pub v_m_s: (f64, f64, f64),
    /// Angular POR velocity in `base` \[rad/s\]. Default zero.
    #[serde(default)]
    pub omega_rad_s: (f64, f64, f64),
    /// How long to jog \[s\], > 0, counted from the first step; `None` (default) = for ever.
    /// Afterwards the twist is zero and the status `Arrived` (the jog is complete).
    #[serde(default)]
    pub duration_s: Option<f64>,
}

impl Params {
    /// Check every field; the error names the first bad one (`v_m_s[1]`).
    pub fn validate(&self) -> Result<(), ModuleError> {
        let (a, b, c) = self.v_m_s;
        for (i, v) in [a, b, c].into_iter().enumerate() {
            in_range(&format!("v_m_s[{i}]"), limits::speed_m_s(v))?;
        }
        let (a, b, c) = self.omega_rad_s;
        for (i, v) in [a, b, c].into_iter().enumerate() {
            in_range(&format!("omega_rad_s[{i}]"), limits::angular_speed_rad_s(v))?;
        }
        if let Some(d) = self.duration_s {
            positive("duration_s", d)?;
        }
        Ok(())
    }
}

/// Time comparisons allow this much rounding of `tick.t_s` \[s\].
const TIME_EPS_S: f64 = 1e-9;

/// Constant-twist source: status `Streaming` while jogging, then zero twist and `Arrived`.
/// Needs no arm model. The twist is applied on every tick `t` with `t - t_first < duration_s`.
#[derive(Clone, Debug)]
pub struct Jog {
    twist: Twist,
    duration_s: Option<f64>,
    t_first_s: Option<f64>,
    dof: usize,
}

impl Jog {
    /// A jog for an arm of `dof` joints. Validates `params`.
    pub fn new(dof: usize, params: &Params) -> Result<Self, ModuleError> {
        params.validate()?;
        Ok(Self {
            twist: twist(params.v_m_s, params.omega_rad_s),
            duration_s: params.duration_s,
            t_first_s: None,
            dof,
        })
    }

    /// The jog twist in `base`, linear first \[m/s, rad/s\].
    pub fn twist(&self) -> &Twist {
        &self.twist
    }
}

impl Module for Jog {
    fn kind(&self) -> &'static str {
        "jog"
    }

    fn start(&mut self, _tick: &Tick) -> Result<(), ModuleError> {
        self.t_first_s = None;
        Ok(())
    }
}

impl CommandSource for Jog {
    fn step(
        &mut self,
        tick: &Tick,
        sensed: &JointState,
        kinematics: &PoseJacobian,
        out: &mut TaskCommand,
    ) -> Result<(), ModuleError> {
        for got in [sensed.q.len(), kinematics.dof()] {
            if got != self.dof {
                return Err(ModuleError::DofMismatch {
                    expected: self.dof,
                    got,
                });
            }
        }
        let t0 = *self.t_first_s.get_or_insert(tick.t_s);
        let active = match self.duration_s {
            None => true,
            Some(d) => tick.t_s - t0 < d - TIME_EPS_S,
        };
        out.mask = TaskMask::FULL;
        out.goal_in_base = None;
        out.position_error_m = 0.0;
        out.angle_error_rad = 0.0;
        out.goal_index = 0;
        if active {
            out.twist_por_in_base = self.twist;
            out.status = CommandStatus::Streaming;
        } else {
            out.twist_por_in_base = Twist::zeros();
            out.status = CommandStatus::Arrived;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jog_runs_for_its_duration_then_arrives() {
        let p = Params {
            v_m_s: (0.01, 0.0, -0.02),
            omega_rad_s: (0.0, 0.03, 0.0),
            duration_s: Some(0.4),
        };
        let mut jog = Jog::new(7, &p).unwrap();
        let sensed = JointState::zeros(7);
        let mut out = TaskCommand::default();
        let mut tick = Tick::new(0, 0.08);
        let mut active = 0;
        for _ in 0..10 {
            jog.step(&tick, &sensed, &PoseJacobian::zeros(7), &mut out)
                .unwrap();
            if out.status == CommandStatus::Streaming {
                assert_eq!(
                    out.twist_por_in_base,
                    Twist::new(0.01, 0.0, -0.02, 0.0, 0.03, 0.0)
                );
                active += 1;
            } else {
                assert_eq!(out.status, CommandStatus::Arrived);
                assert_eq!(out.twist_por_in_base, Twist::zeros());
            }
            tick = tick.next();
        }
        assert_eq!(active, 5, "0.4 s at 12.5 Hz is 5 ticks");
    }

    #[test]
    fn jog_without_duration_never_ends() {
        let p = Params {
            v_m_s: (0.0, 0.0, 0.01),
            omega_rad_s: (0.0, 0.0, 0.0),
            duration_s: None,
        };
        let mut jog = Jog::new(7, &p).unwrap();
        let mut out = TaskCommand::default();
        jog.step(
            &Tick::new(1_000_000, 0.001),
            &JointState::zeros(7),
            &PoseJacobian::zeros(7),
            &mut out,
        )
        .unwrap();
        assert_eq!(out.status, CommandStatus::Streaming);
    }

    #[test]
    fn jog_rejects_bad_params() {
        let p = Params {
            v_m_s: (0.0, f64::NAN, 0.0),
            omega_rad_s: (0.0, 0.0, 0.0),
            duration_s: None,
        };
        let e = Jog::new(7, &p).unwrap_err().to_string();
        assert!(e.contains("v_m_s[1]"), "{e}");
        let p = Params {
            v_m_s: (0.0, 0.0, 0.0),
            omega_rad_s: (0.0, 0.0, 0.0),
            duration_s: Some(0.0),
        };
        let e = Jog::new(7, &p).unwrap_err().to_string();
        assert!(e.contains("duration_s"), "{e}");
        let mut jog = Jog::new(
            7,
            &Params {
                duration_s: None,
                ..p
            },
        )
        .unwrap();
        let e = jog
            .step(
                &Tick::new(0, 0.08),
                &JointState::zeros(6),
                &PoseJacobian::zeros(7),
                &mut TaskCommand::default(),
            )
            .unwrap_err();
        assert!(matches!(
            e,
            ModuleError::DofMismatch {
                expected: 7,
                got: 6
            }
        ));
    }
}
