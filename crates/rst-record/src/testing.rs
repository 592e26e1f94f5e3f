//! Test helpers: an in-memory output that can be inspected while the recorder owns it, and
//! that can be told to fail after a number of bytes (a full disk, a dead network share); an
//! output that discards and counts (benchmarks); a smooth joint motion to record.

use nalgebra::{Isometry3, Vector6};
use rst_core::{ArmCycle, CommandStatus, Tick};
use rst_kinematics::{pose_error, ArmModel, Kinematics};
use std::io::{self, Cursor, Seek, SeekFrom, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

/// A `Write + Seek` output that discards its bytes and counts them: the recorder's `/dev/null`,
/// so that a benchmark times the recording and not a disk. [`Discard::counter`] shares the count
/// with the caller, who can read it after the recorder has taken the output. Seeking reports the
/// position only: a seek anywhere else is an error, so that a writer which went back to patch
/// bytes would be noticed instead of silently measured.
#[derive(Debug, Default)]
pub struct Discard {
    pos: u64,
    written: Arc<AtomicU64>,
}

impl Discard {
    /// An output at position 0 with nothing written.
    pub fn new() -> Self {
        Self::default()
    }

    /// The shared count of bytes written, for reading after the output was handed over.
    pub fn counter(&self) -> Arc<AtomicU64> {
        Arc::clone(&self.written)
    }

    /// Bytes written so far.
    pub fn written(&self) -> u64 {
        self.written.load(Ordering::Relaxed)
    }
}

impl Write for Discard {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.written.fetch_add(buf.len() as u64, Ordering::Relaxed);
        self.pos += buf.len() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Seek for Discard {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        match pos {
            SeekFrom::Current(0) | SeekFrom::End(0) => Ok(self.pos),
            SeekFrom::Start(p) if p == self.pos => Ok(p),
            other => Err(io::Error::other(format!(
                "the discarding output cannot seek to {other:?}"
            ))),
        }
    }
}

/// An in-memory `Write + Seek` output shared with the test: clone it, give one clone to the
/// recorder, and read [`SharedWriter::contents`] from the other at any time (what a killed
/// process would have left on disk). Optionally fails once `limit` bytes have been written.
#[derive(Clone, Debug, Default)]
pub struct SharedWriter {
    inner: Arc<Mutex<State>>,
}

#[derive(Debug, Default)]
struct State {
    data: Cursor<Vec<u8>>,
    written: u64,
    limit: Option<u64>,
    failures: u64,
}

impl SharedWriter {
    /// An output that never fails.
    pub fn new() -> Self {
        Self::default()
    }

    /// An output that accepts `limit` bytes in total and then fails every write with an
    /// `io::Error` ("simulated write failure after N bytes"), keeping the bytes before.
    pub fn failing_after(limit: u64) -> Self {
        let w = Self::default();
        w.state().limit = Some(limit);
        w
    }

    fn state(&self) -> MutexGuard<'_, State> {
        // a panic while holding the lock cannot leave the buffer inconsistent: recover it
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A copy of everything written so far.
    pub fn contents(&self) -> Vec<u8> {
        self.state().data.get_ref().clone()
    }

    /// Bytes accepted so far.
    pub fn written(&self) -> u64 {
        self.state().written
    }

    /// Writes refused so far.
    pub fn failures(&self) -> u64 {
        self.state().failures
    }
}

impl Write for SharedWriter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let mut s = self.state();
        let allowed = match s.limit {
            Some(limit) => {
                let left = limit.saturating_sub(s.written);
                if left == 0 && !buf.is_empty() {
                    s.failures += 1;
                    return Err(io::Error::other(format!(
                        "simulated write failure after {limit} bytes"
                    )));
                }
                buf.len().min(usize::try_from(left).unwrap_or(usize::MAX))
            }
            None => buf.len(),
        };
        let n = s.data.write(&buf[..allowed])?;
        s.written += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Seek for SharedWriter {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.state().data.seek(pos)
    }
}

/// A consistent, smooth joint-space motion of any number of arms, for recordings in tests,
/// examples and benches without the executive: joint `j` of arm `a` follows
/// `q = q0 + A/2 (sin(w_j t + phi_{a,j}) - sin(phi_{a,j}))` (`A` clamped so the joint stays
/// inside its stops), and
/// every other field of the [`ArmCycle`] is derived from it: the command is the twist
/// `J(q) qd` in `base` with the final pose as goal, the resolver diagnostics come from the
/// singular values of `J`.
#[derive(Clone, Debug)]
pub struct SineMotion {
    models: Vec<ArmModel>,
    kin: Vec<Kinematics>,
    q0: Vec<Vec<f64>>,
    /// Amplitude \[rad\].
    pub amplitude_rad: f64,
    /// Duration of the motion \[s\]; the goal is the pose at this time.
    pub duration_s: f64,
    goals: Vec<Isometry3<f64>>,
}

impl SineMotion {
    /// Motion of `models` about `q0` (one start pose per arm) over `duration_s`.
    pub fn new(
        models: Vec<ArmModel>,
        q0: Vec<Vec<f64>>,
        amplitude_rad: f64,
        duration_s: f64,
    ) -> Self {
        let kin = models.iter().map(Kinematics::new).collect();
        let mut m = Self {
            models,
            kin,
            q0,
            amplitude_rad,
            duration_s,
            goals: Vec::new(),
        };
        m.goals = (0..m.models.len())
            .map(|a| {
                let (q, _) = m.joint_motion(a, duration_s);
                m.kin[a]
                    .update_fk(&m.models[a], &q)
                    .expect("sine motion is finite");
                *m.kin[a].base_from_por()
            })
            .collect();
        m
    }

    /// Motion of every arm of `setup` about the same start pose `q0` over `duration_s`.
    pub fn for_setup(
        setup: &crate::RecorderSetup,
        q0: &[f64],
        amplitude_rad: f64,
        duration_s: f64,
    ) -> Self {
        let models = setup.arms.iter().map(|a| a.model.clone()).collect();
        let q0 = setup.arms.iter().map(|_| q0.to_vec()).collect();
        Self::new(models, q0, amplitude_rad, duration_s)
    }

    /// Joint angles \[rad\] and rates [rad/s] of arm `a` at time `t_s`.
    pub fn joint_motion(&self, a: usize, t_s: f64) -> (Vec<f64>, Vec<f64>) {
        let model = &self.models[a];
        let mut q = Vec::with_capacity(model.dof());
        let mut qd = Vec::with_capacity(model.dof());
        for (j, joint) in model.joints().iter().enumerate() {
            let q0 = self.q0[a][j];
            let room = (joint.high_rad - q0).min(q0 - joint.low_rad).max(0.0);
            let amp = self.amplitude_rad.min(0.9 * room);
            let w = 2.0 * std::f64::consts::PI / self.duration_s * (0.5 + 0.25 * j as f64);
            let phase = 0.6 * j as f64 + 1.3 * a as f64;
            // q(0) = q0, and |q - q0| <= amp for all t
            let s = (w * t_s + phase).sin() - phase.sin();
            let c = w * (w * t_s + phase).cos();
            q.push(q0 + amp * 0.5 * s);
            qd.push(amp * 0.5 * c);
        }
        (q, qd)
    }

    /// Fill one cycle record per arm for `tick`.
    pub fn fill(&mut self, tick: &Tick, out: &mut [ArmCycle]) {
        for (a, c) in out.iter_mut().enumerate() {
            let (q, qd) = self.joint_motion(a, tick.t_s);
            let n = q.len();
            for j in 0..n {
                c.actual.q[j] = q[j];
                c.actual.qd[j] = qd[j];
                c.sensed.q[j] = q[j] + 1e-5 * ((j + 1) as f64);
                c.sensed.qd[j] = qd[j];
                c.joint_command.qd[j] = qd[j];
            }
            let model = &self.models[a];
            let kin = &mut self.kin[a];
            kin.update(model, &q).expect("sine motion is finite");
            let twist: Vector6<f64> = kin.jacobian() * &c.actual.qd;
            c.command.twist_por_in_base = twist;
            c.command.goal_in_base = Some(self.goals[a]);
            let e = pose_error(&self.goals[a], kin.base_from_por());
            c.command.position_error_m = e.fixed_rows::<3>(0).norm();
            c.command.angle_error_rad = e.fixed_rows::<3>(3).norm();
            c.command.status = if tick.t_s >= self.duration_s {
                CommandStatus::Arrived
            } else if tick.t_s < 0.1 * self.duration_s {
                CommandStatus::Accelerating
            } else {
                CommandStatus::Cruise
            };
            let sv = kin.jacobian().clone().svd(false, false).singular_values;
            let (smax, smin) = (sv.max(), sv.min());
            let d = &mut c.joint_command.diagnostics;
            d.sigma_min = smin;
            d.condition = if smin > 0.0 {
                smax / smin
            } else {
                f64::INFINITY
            };
            d.manipulability = sv.iter().product();
            d.residual = 0.0;
            d.rate_scale = 1.0;
            d.damping = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failing_writer_keeps_the_bytes_before_the_limit() {
        let w = SharedWriter::failing_after(5);
        let mut out = w.clone();
        let err = out.write_all(b"abcdefgh").unwrap_err();
        assert!(err.to_string().contains("after 5 bytes"), "{err}");
        assert_eq!(w.contents(), b"abcde");
        assert_eq!(w.written(), 5);
        assert_eq!(w.failures(), 1);
        assert!(out.write(b"x").is_err());
    }

    #[test]
    fn shared_writer_is_seen_from_the_clone() {
        let w = SharedWriter::new();
        let mut out = w.clone();
        out.write_all(b"hello").unwrap();
        out.seek(SeekFrom::Start(0)).unwrap();
        out.write_all(b"J").unwrap();
        assert_eq!(w.contents(), b"Jello");
    }
}
