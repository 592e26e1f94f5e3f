//! The events of an arm: what changed from one cycle to the next (stop contacts, rate and
//! acceleration limits, sensor dropouts, resolver reasons, command status), the counters of the
//! run summary, and the `/log` line of each event.

use crate::msg::Event;
use rst_core::{ArmCycle, CommandStatus, JointFlags, Reasons};

/// Per-arm counters of events seen so far (for run summaries).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ArmEventCounts {
    /// Per joint: stop contacts (`hit_stop` events).
    pub hit_stop: Vec<u64>,
    /// Per joint: cycles with the plant's rate limit active.
    pub rate_limited_cycles: Vec<u64>,
    /// Per joint: cycles resting on a stop.
    pub at_stop_cycles: Vec<u64>,
    /// Cycles where the resolver reported any reason bit.
    pub resolver_altered_cycles: u64,
}

/// The event state of one arm: the previous cycle's flags, reasons and status, the events of the
/// last cycle, and the counters so far.
pub(crate) struct EventLog {
    prev_flags: Vec<JointFlags>,
    prev_reasons: Reasons,
    prev_status: Option<CommandStatus>,
    /// The events of the last cycle, in the order they are written.
    pub events: Vec<Event>,
    /// Counters since the first cycle.
    pub counts: ArmEventCounts,
}

impl EventLog {
    /// No events yet, for an arm of `n` joints.
    pub fn new(n: usize) -> Self {
        Self {
            prev_flags: vec![JointFlags::default(); n],
            prev_reasons: Reasons::NONE,
            prev_status: None,
            events: Vec::with_capacity(4 * n + 16),
            counts: ArmEventCounts {
                hit_stop: vec![0; n],
                rate_limited_cycles: vec![0; n],
                at_stop_cycles: vec![0; n],
                resolver_altered_cycles: 0,
            },
        }
    }

    /// The events of cycle `c` (replacing the last cycle's), and the counters.
    pub fn update(&mut self, c: &ArmCycle) {
        self.events.clear();
        for j in 0..self.prev_flags.len() {
            let f = c.plant_flags[j];
            let p = self.prev_flags[j];
            let q = c.actual.q[j];
            let events = &mut self.events;
            let mut push = |kind, detail| {
                events.push(Event {
                    kind,
                    joint: j as i32,
                    detail,
                    value: q,
                })
            };
            if f.contains(JointFlags::HIT_STOP) {
                push("hit_stop", side(f));
                self.counts.hit_stop[j] += 1;
            }
            let (now_at, was_at) = (f.bits() & STOP_BITS != 0, p.bits() & STOP_BITS != 0);
            if now_at && !was_at {
                push("stop_begin", side(f));
            } else if !now_at && was_at {
                push("stop_end", side(p));
            }
            for (bit, begin, end) in [
                (
                    JointFlags::RATE_LIMITED,
                    "rate_limit_begin",
                    "rate_limit_end",
                ),
                (
                    JointFlags::ACCEL_LIMITED,
                    "accel_limit_begin",
                    "accel_limit_end",
                ),
                (
                    JointFlags::SENSOR_DROPOUT,
                    "sensor_dropout_begin",
                    "sensor_dropout_end",
                ),
            ] {
                match (f.contains(bit), p.contains(bit)) {
                    (true, false) => push(begin, ""),
                    (false, true) => push(end, ""),
                    _ => {}
                }
            }
            if now_at {
                self.counts.at_stop_cycles[j] += 1;
            }
            if f.contains(JointFlags::RATE_LIMITED) {
                self.counts.rate_limited_cycles[j] += 1;
            }
        }
        self.prev_flags.copy_from_slice(&c.plant_flags);

        let reasons = c.joint_command.diagnostics.reasons;
        for (r, name) in Reasons::ALL {
            match (reasons.contains(r), self.prev_reasons.contains(r)) {
                (true, false) => self.events.push(Event {
                    kind: "reason_begin",
                    joint: -1,
                    detail: name,
                    value: 0.0,
                }),
                (false, true) => self.events.push(Event {
                    kind: "reason_end",
                    joint: -1,
                    detail: name,
                    value: 0.0,
                }),
                _ => {}
            }
        }
        if !reasons.is_empty() {
            self.counts.resolver_altered_cycles += 1;
        }
        self.prev_reasons = reasons;
        let status = c.command.status;
        if self.prev_status != Some(status) {
            self.events.push(Event {
                kind: "status",
                joint: -1,
                detail: status.as_str(),
                value: 0.0,
            });
            self.prev_status = Some(status);
        }
    }
}

/// The plant flags of a joint resting on either stop.
pub(crate) const STOP_BITS: u8 = JointFlags::AT_LOW_STOP
    .union(JointFlags::AT_HIGH_STOP)
    .bits();

fn side(f: JointFlags) -> &'static str {
    if f.contains(JointFlags::AT_LOW_STOP) {
        "low"
    } else if f.contains(JointFlags::AT_HIGH_STOP) {
        "high"
    } else {
        ""
    }
}

/// One `/log` line for event `e`; returns the foxglove.Log level.
pub(crate) fn describe_event(out: &mut String, id: &str, joint_names: &[String], e: &Event) -> u8 {
    use std::fmt::Write as _;
    const INFO: u8 = 2;
    const WARNING: u8 = 3;
    const ERROR: u8 = 4;
    let joint = usize::try_from(e.joint).ok();
    let name = joint
        .and_then(|j| joint_names.get(j))
        .map(String::as_str)
        .unwrap_or("");
    let level = match e.kind {
        "hit_stop" | "stop_begin" => WARNING,
        "reason_begin" if e.detail == "non_finite_input" => ERROR,
        "reason_begin" if matches!(e.detail, "near_singular" | "at_stop" | "joint_locked") => {
            WARNING
        }
        "status" if e.detail == "stalled" => WARNING,
        _ => INFO,
    };
    let _ = match (e.kind, joint) {
        ("status", _) => write!(out, "{}: command status {}", id, e.detail),
        ("reason_begin", _) => write!(out, "{}: resolver {} begins", id, e.detail),
        ("reason_end", _) => write!(out, "{}: resolver {} ends", id, e.detail),
        (kind, Some(j)) => {
            let what = match kind {
                "hit_stop" => "hit its stop",
                "stop_begin" => "rests on its stop",
                "stop_end" => "left its stop",
                "rate_limit_begin" => "rate limited",
                "rate_limit_end" => "no longer rate limited",
                "accel_limit_begin" => "acceleration limited",
                "accel_limit_end" => "no longer acceleration limited",
                "sensor_dropout_begin" => "sensor dropout",
                "sensor_dropout_end" => "sensor back",
                other => other,
            };
            write!(
                out,
                "{}: joint {} ({}) {}{}{} at q = {:.6} rad",
                id,
                j + 1,
                name,
                what,
                if e.detail.is_empty() { "" } else { ", " },
                e.detail,
                e.value
            )
        }
        (kind, None) => write!(out, "{}: {} {}", id, kind, e.detail),
    };
    level
}
