//! A run's histories, read back from its MCAP recording (`rst_record::read`): the figures and
//! every number of the report come from the recordings, not from the runs' memory.
//!
//! Topics and fields: `docs/recording.md`. Everything is SI; POR quantities are in `world`.

use anyhow::{anyhow, bail, Context};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde_json::Value;
use std::path::Path;

/// The histories of one arm, one entry per cycle (tick 0, 1, ...).
#[derive(Clone, Debug, Default)]
pub struct ArmSeries {
    /// Arm id.
    pub id: String,
    /// Sim time of each cycle \[s\].
    pub t_s: Vec<f64>,
    /// Actual joint angles \[rad\], per cycle one entry per joint (base to tip).
    pub q: Vec<Vec<f64>>,
    /// Actual joint rates \[rad/s\].
    pub qd: Vec<Vec<f64>>,
    /// Actual POR position in world \[m\].
    pub por_position: Vec<Vector3<f64>>,
    /// Actual POR orientation in world.
    pub por_orientation: Vec<UnitQuaternion<f64>>,
    /// Actual POR linear velocity in world \[m/s\].
    pub por_velocity: Vec<Vector3<f64>>,
    /// Actual POR angular velocity in world \[rad/s\].
    pub por_angular_velocity: Vec<Vector3<f64>>,
    /// Commanded POR linear velocity in world \[m/s\].
    pub commanded_velocity: Vec<Vector3<f64>>,
    /// Commanded POR angular velocity in world \[rad/s\].
    pub commanded_angular_velocity: Vec<Vector3<f64>>,
    /// Diagonal of the weighting matrix A used each cycle (dimensionless).
    pub weights: Vec<Vec<f64>>,
    /// The resolver's rate scale factor, (0, 1] (1: no scaling).
    pub rate_scale: Vec<f64>,
}

impl ArmSeries {
    /// Number of cycles.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// True without cycles.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q.first().map_or(0, Vec::len)
    }

    /// The history of joint `j` (0-based) \[rad\].
    pub fn joint(&self, j: usize) -> Vec<f64> {
        self.q.iter().map(|q| q[j]).collect()
    }
}

/// The inter-arm POR error of a multi-arm run (`/coordination/error`), one entry per cycle.
#[derive(Clone, Debug, Default)]
pub struct CoordinationSeries {
    /// Sim time \[s\].
    pub t_s: Vec<f64>,
    /// Largest `|p_arm - p_ref|` over the other arms \[m\].
    pub position_m: Vec<f64>,
    /// Largest rotation angle of `R_arm R_ref^T` \[rad\].
    pub attitude_rad: Vec<f64>,
    /// RMS of `position_m` over the cycles so far \[m\].
    pub position_rms_m: Vec<f64>,
    /// RMS of `attitude_rad` over the cycles so far \[rad\].
    pub attitude_rms_rad: Vec<f64>,
}

/// Everything the report reads from one recording.
#[derive(Clone, Debug, Default)]
pub struct RunData {
    /// The arms, in scenario order.
    pub arms: Vec<ArmSeries>,
    /// Present for runs of two or more arms.
    pub coordination: Option<CoordinationSeries>,
}

fn field<'a>(v: &'a Value, key: &str) -> anyhow::Result<&'a Value> {
    v.get(key).ok_or_else(|| anyhow!("no field `{key}`"))
}

/// The number `key` of a decoded message (`null`, a non-finite value, is an error).
pub fn number(v: &Value, key: &str) -> anyhow::Result<f64> {
    field(v, key)?
        .as_f64()
        .ok_or_else(|| anyhow!("field `{key}` is not a number (null: not finite)"))
}

fn numbers(v: &Value, key: &str) -> anyhow::Result<Vec<f64>> {
    field(v, key)?
        .as_array()
        .ok_or_else(|| anyhow!("field `{key}` is not an array"))?
        .iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .ok_or_else(|| anyhow!("field `{key}[{i}]` is not a number"))
        })
        .collect()
}

fn vec3(v: &Value, key: &str) -> anyhow::Result<Vector3<f64>> {
    let o = field(v, key)?;
    Ok(Vector3::new(
        number(o, "x").with_context(|| key.to_string())?,
        number(o, "y").with_context(|| key.to_string())?,
        number(o, "z").with_context(|| key.to_string())?,
    ))
}

fn quat(v: &Value, key: &str) -> anyhow::Result<UnitQuaternion<f64>> {
    let o = field(v, key)?;
    let q = Quaternion::new(
        number(o, "w")?,
        number(o, "x")?,
        number(o, "y")?,
        number(o, "z")?,
    );
    Ok(UnitQuaternion::from_quaternion(q))
}

/// Check that a decoded message is cycle `count` of its topic (its `tick`), and return its
/// time `t_s` \[s\].
pub fn next_cycle(v: &Value, count: usize) -> anyhow::Result<f64> {
    let tick = field(v, "tick")?
        .as_u64()
        .ok_or_else(|| anyhow!("field `tick` is not an integer"))?;
    if tick != count as u64 {
        bail!("cycle {tick} where cycle {count} was expected");
    }
    number(v, "t_s")
}

impl RunData {
    /// Read the arms `arm_ids` (and the coordination error, if recorded) from an MCAP file.
    pub fn read(path: &Path, arm_ids: &[String]) -> anyhow::Result<Self> {
        let bytes = rst_record::read::read_file(path)?;
        Self::from_bytes(&bytes, arm_ids).with_context(|| format!("reading {}", path.display()))
    }

    /// [`RunData::read`] from the bytes of a recording.
    pub fn from_bytes(bytes: &[u8], arm_ids: &[String]) -> anyhow::Result<Self> {
        let mut arms: Vec<ArmSeries> = arm_ids
            .iter()
            .map(|id| ArmSeries {
                id: id.clone(),
                ..ArmSeries::default()
            })
            .collect();
        let topics: Vec<[String; 3]> = arm_ids
            .iter()
            .map(|id| {
                [
                    format!("/{id}/joint_state"),
                    format!("/{id}/por"),
                    format!("/{id}/resolver"),
                ]
            })
            .collect();
        let mut coordination = CoordinationSeries::default();
        let mut resolver_count = vec![0usize; arms.len()];
        let mut por_count = vec![0usize; arms.len()];
        for m in rst_record::read::messages(bytes)? {
            let m = m?;
            let v = &m.value;
            let ctx = || format!("topic {} sequence {}", m.topic, m.sequence);
            if m.topic == "/coordination/error" {
                let t = next_cycle(v, coordination.t_s.len()).with_context(ctx)?;
                (|| -> anyhow::Result<()> {
                    coordination.position_m.push(number(v, "position_m")?);
                    coordination.attitude_rad.push(number(v, "attitude_rad")?);
                    coordination
                        .position_rms_m
                        .push(number(v, "position_rms_m")?);
                    coordination
                        .attitude_rms_rad
                        .push(number(v, "attitude_rms_rad")?);
                    Ok(())
                })()
                .with_context(ctx)?;
                coordination.t_s.push(t);
                continue;
            }
            let Some((k, which)) = topics
                .iter()
                .enumerate()
                .find_map(|(k, t)| t.iter().position(|x| *x == m.topic).map(|w| (k, w)))
            else {
                continue;
            };
            let a = &mut arms[k];
            (|| -> anyhow::Result<()> {
                match which {
                    0 => {
                        let t = next_cycle(v, a.t_s.len())?;
                        a.t_s.push(t);
                        a.q.push(numbers(v, "position")?);
                        a.qd.push(numbers(v, "velocity")?);
                    }
                    1 => {
                        next_cycle(v, por_count[k])?;
                        por_count[k] += 1;
                        if field(v, "valid")?.as_bool() != Some(true) {
                            bail!("the POR pose is not valid (non-finite joints)");
                        }
                        a.por_position.push(vec3(v, "position")?);
                        a.por_orientation.push(quat(v, "orientation")?);
                        a.por_velocity.push(vec3(v, "velocity")?);
                        a.por_angular_velocity.push(vec3(v, "angular_velocity")?);
                        a.commanded_velocity.push(vec3(v, "commanded_velocity")?);
                        a.commanded_angular_velocity
                            .push(vec3(v, "commanded_angular_velocity")?);
                    }
                    _ => {
                        next_cycle(v, resolver_count[k])?;
                        resolver_count[k] += 1;
                        a.weights.push(numbers(v, "weights")?);
                        a.rate_scale.push(number(v, "rate_scale")?);
                    }
                }
                Ok(())
            })()
            .with_context(ctx)?;
        }
        for a in &arms {
            let n = a.t_s.len();
            if n == 0 {
                bail!("no cycles of arm `{}`", a.id);
            }
            if a.por_position.len() != n || a.weights.len() != n {
                bail!(
                    "arm `{}`: {n} joint states, {} POR states, {} resolver messages",
                    a.id,
                    a.por_position.len(),
                    a.weights.len()
                );
            }
        }
        let coordination = (!coordination.t_s.is_empty()).then_some(coordination);
        Ok(Self { arms, coordination })
    }

    /// The arm with id `id`.
    pub fn arm(&self, id: &str) -> anyhow::Result<&ArmSeries> {
        self.arms
            .iter()
            .find(|a| a.id == id)
            .ok_or_else(|| anyhow!("no arm `{id}` in the run"))
    }
}
