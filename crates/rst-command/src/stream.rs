//! A POR twist stream read from a CSV file at construction, played back by zero-order hold.

use crate::spec::invalid;
use crate::CommandError;
use rst_core::{
    CommandSource, CommandStatus, JointState, Module, ModuleError, PoseJacobian, TaskCommand,
    TaskMask, Tick, Twist,
};
use serde::{Deserialize, Serialize};

/// The header line every stream file starts with (after comments and blank lines).
pub const HEADER: &str = "t_s,vx,vy,vz,wx,wy,wz";

/// Row times are compared with tick times with this tolerance \[s\].
const TIME_EPS_S: f64 = 1e-9;

/// Parameters of the twist-stream source.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Path of the CSV file (the scenario loader resolves it relative to the scenario file).
    pub path: String,
}

impl Params {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ModuleError> {
        if self.path.trim().is_empty() {
            return Err(invalid("path", "empty path"));
        }
        Ok(())
    }
}

/// One row: from `t_s` on, this twist (until the next row).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Start time of the row \[s\].
    pub t_s: f64,
    /// POR twist in `base`, linear first \[m/s, rad/s\].
    pub twist: Twist,
}

/// Twist-stream source.
///
/// File format: optional `#` comment lines and blank lines, then the header
/// `t_s,vx,vy,vz,wx,wy,wz`, then at least two rows of seven numbers: time \[s\] (>= 0, strictly
/// increasing), POR linear velocity \[m/s\] and angular velocity \[rad/s\] in `base`.
///
/// Playback (zero-order hold): at tick time `t` the source outputs the last row with
/// `t_s <= t` (1 ns tolerance), status `Streaming`. Before the first row: zero twist, `Idle`.
/// A stream sampled at a fixed period plays each sample for one period, so the last row holds
/// for the interval before it: the stream ends at `t_end = t_last + (t_last - t_prev)`. From
/// `t_end` on the twist is zero and the status `Arrived` (the stream is complete; a terminal
/// status, so a run ends), never an error.
#[derive(Clone, Debug)]
pub struct TwistStream {
    rows: Vec<Row>,
    t_end_s: f64,
    dof: usize,
}

impl TwistStream {
    /// Read the file of `params.path` for an arm of `dof` joints.
    pub fn new(dof: usize, params: &Params) -> Result<Self, ModuleError> {
        params.validate()?;
        let text =
            rst_core::source::read_text(std::path::Path::new(&params.path)).map_err(|e| {
                ModuleError::Other(Box::new(CommandError::Io {
                    file: params.path.clone(),
                    message: e.kind.to_string(),
                }))
            })?;
        Self::from_csv_str(dof, &params.path, &text)
    }

    /// Parse stream text; `file` names it in errors (`file:line: message`).
    pub fn from_csv_str(dof: usize, file: &str, text: &str) -> Result<Self, ModuleError> {
        let rows = parse(file, text).map_err(|e| ModuleError::Other(Box::new(e)))?;
        let n = rows.len();
        let t_end_s = rows[n - 1].t_s + (rows[n - 1].t_s - rows[n - 2].t_s);
        Ok(Self { rows, t_end_s, dof })
    }

    /// The rows, in time order.
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// End time of the stream \[s\].
    pub fn end_s(&self) -> f64 {
        self.t_end_s
    }
}

fn parse(file: &str, text: &str) -> Result<Vec<Row>, CommandError> {
    let err = |line: usize, message: String| CommandError::Stream {
        file: file.to_string(),
        line,
        message,
    };
    let mut rows: Vec<Row> = Vec::new();
    let mut header_seen = false;
    let mut last_line = 0;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        last_line = line;
        let s = raw.trim();
        if s.is_empty() || s.starts_with('#') {
            continue;
        }
        if !header_seen {
            let h: String = s.chars().filter(|c| !c.is_whitespace()).collect();
            if h != HEADER {
                return Err(err(
                    line,
                    format!("expected the header `{HEADER}`, found `{s}`"),
                ));
            }
            header_seen = true;
            continue;
        }
        let fields: Vec<&str> = s.split(',').map(str::trim).collect();
        if fields.len() != 7 {
            return Err(err(
                line,
                format!("expected 7 columns ({HEADER}), found {}", fields.len()),
            ));
        }
        let mut v = [0.0; 7];
        for (i, f) in fields.iter().enumerate() {
            let name = HEADER.split(',').nth(i).unwrap_or("?");
            v[i] = f
                .parse::<f64>()
                .map_err(|_| err(line, format!("column `{name}`: not a number: `{f}`")))?;
            if !v[i].is_finite() {
                return Err(err(line, format!("column `{name}`: not finite: `{f}`")));
            }
        }
        if v[0] < 0.0 {
            return Err(err(line, format!("column `t_s`: negative time {}", v[0])));
        }
        if let Some(prev) = rows.last() {
            if v[0] <= prev.t_s {
                return Err(err(
                    line,
                    format!(
                        "column `t_s`: time {} is not after the previous row's {}",
                        v[0], prev.t_s
                    ),
                ));
            }
        }
        rows.push(Row {
            t_s: v[0],
            twist: Twist::new(v[1], v[2], v[3], v[4], v[5], v[6]),
        });
    }
    if !header_seen {
        return Err(err(last_line.max(1), format!("missing header `{HEADER}`")));
    }
    if rows.len() < 2 {
        return Err(err(
            last_line.max(1),
            format!("a stream needs at least two rows, found {}", rows.len()),
        ));
    }
    Ok(rows)
}

impl Module for TwistStream {
    fn kind(&self) -> &'static str {
        "twist_stream"
    }
}

impl CommandSource for TwistStream {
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
        let t = tick.t_s + TIME_EPS_S;
        out.mask = TaskMask::FULL;
        out.goal_in_base = None;
        out.position_error_m = 0.0;
        out.angle_error_rad = 0.0;
        let after = self.rows.partition_point(|r| r.t_s <= t);
        if after == 0 {
            out.twist_por_in_base = Twist::zeros();
            out.status = CommandStatus::Idle;
            out.goal_index = 0;
        } else if t >= self.t_end_s {
            out.twist_por_in_base = Twist::zeros();
            out.status = CommandStatus::Arrived;
            out.goal_index = (self.rows.len() - 1) as u32;
        } else {
            out.twist_por_in_base = self.rows[after - 1].twist;
            out.status = CommandStatus::Streaming;
            out.goal_index = (after - 1) as u32;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "# a test stream\n\
        t_s, vx, vy, vz, wx, wy, wz\n\
        0.0, 0.01, 0, 0, 0, 0, 0\n\
        0.24, 0, 0.02, 0, 0, 0, 0.1\n\
        0.40, 0, 0, 0, 0, 0, 0\n";

    fn play(stream: &mut TwistStream, index: u64) -> TaskCommand {
        let mut out = TaskCommand::default();
        stream
            .step(
                &Tick::new(index, 0.08),
                &JointState::zeros(7),
                &PoseJacobian::zeros(7),
                &mut out,
            )
            .unwrap();
        out
    }

    #[test]
    fn stream_holds_each_row_until_the_next_and_ends_arrived() {
        let mut s = TwistStream::from_csv_str(7, "s.csv", TEXT).unwrap();
        assert_eq!(s.rows().len(), 3);
        approx::assert_relative_eq!(s.end_s(), 0.56, epsilon = 1e-12);
        for k in 0..3 {
            // t = 0, 0.08, 0.16
            let out = play(&mut s, k);
            assert_eq!(out.status, CommandStatus::Streaming);
            assert_eq!(out.twist_por_in_base[0], 0.01);
        }
        // t = 0.24 (3 * 0.08 rounds to 0.24000000000000002) and 0.32
        for k in 3..5 {
            let out = play(&mut s, k);
            assert_eq!(out.twist_por_in_base[1], 0.02, "tick {k}");
            assert_eq!(out.twist_por_in_base[5], 0.1);
        }
        // t = 0.40, 0.48: last row
        for k in 5..7 {
            let out = play(&mut s, k);
            assert_eq!(out.status, CommandStatus::Streaming);
            assert_eq!(out.twist_por_in_base, Twist::zeros());
        }
        // t = 0.56 and later: ended
        for k in 7..10 {
            let out = play(&mut s, k);
            assert_eq!(out.status, CommandStatus::Arrived);
            assert_eq!(out.twist_por_in_base, Twist::zeros());
        }
    }

    #[test]
    fn stream_is_idle_before_its_first_row() {
        let text = "t_s,vx,vy,vz,wx,wy,wz\n1.0,1,0,0,0,0,0\n2.0,0,0,0,0,0,0\n";
        let mut s = TwistStream::from_csv_str(7, "s.csv", text).unwrap();
        let out = play(&mut s, 0);
        assert_eq!(out.status, CommandStatus::Idle);
        assert_eq!(out.twist_por_in_base, Twist::zeros());
    }

    #[test]
    fn stream_errors_name_file_line_and_column() {
        let cases = [
            ("t_s,vx,vy,vz,wx,wy\n", "s.csv:1: expected the header"),
            (
                "t_s,vx,vy,vz,wx,wy,wz\n0,0,0,0,0,0,0\n0.1,0,abc,0,0,0,0\n",
                "s.csv:3: column `vy`: not a number: `abc`",
            ),
            (
                "t_s,vx,vy,vz,wx,wy,wz\n0.2,0,0,0,0,0,0\n0.1,0,0,0,0,0,0\n",
                "s.csv:3: column `t_s`: time 0.1 is not after",
            ),
            (
                "t_s,vx,vy,vz,wx,wy,wz\n0,0,0,0,0,0\n",
                "s.csv:2: expected 7 columns",
            ),
            (
                "t_s,vx,vy,vz,wx,wy,wz\n0,0,0,0,0,0,NaN\n0.1,0,0,0,0,0,0\n",
                "s.csv:2: column `wz`: not finite",
            ),
            (
                "# only a comment\nt_s,vx,vy,vz,wx,wy,wz\n0,0,0,0,0,0,0\n",
                "s.csv:3: a stream needs at least two rows",
            ),
            ("", "s.csv:1: missing header"),
        ];
        for (text, want) in cases {
            let e = TwistStream::from_csv_str(7, "s.csv", text)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "got `{e}`, want `{want}`");
        }
    }

    #[test]
    fn stream_reads_its_file_at_construction() {
        let dir = std::env::temp_dir().join(format!("rst-command-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("s.csv");
        std::fs::write(&path, TEXT).unwrap();
        let p = Params {
            path: path.display().to_string(),
        };
        let s = TwistStream::new(7, &p).unwrap();
        assert_eq!(s.rows().len(), 3);
        std::fs::remove_dir_all(&dir).unwrap();
        let e = TwistStream::new(7, &p).unwrap_err().to_string();
        assert!(e.contains("cannot read twist stream"), "{e}");
        let e = TwistStream::new(7, &Params { path: " ".into() }).unwrap_err();
        assert!(e.to_string().contains("`path`"), "{e}");
    }
}
