//! Shared helpers of the `run_*` tests: run the `rst-sim` binary, read MCAP files with the
//! `mcap` crate's reader, compare recordings cycle by cycle.

// Test code (clippy's allow-unwrap-in-tests covers only #[test] functions).
#![allow(clippy::unwrap_used, dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// A finished `rst-sim` process.
pub struct Output {
    /// Exit code (`None`: killed by a signal).
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

/// The `rst-sim` binary as a command, run in the workspace root (paths as in the README).
pub fn command(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rst-sim"));
    c.args(args)
        .current_dir(rst_testkit::workspace_root())
        .env_remove("RST_SIM_TICK_LOG")
        // no backtraces in the messages under test
        .env("RUST_BACKTRACE", "0");
    c
}

/// Run `rst-sim` to the end.
pub fn rst_sim(args: &[&str]) -> Output {
    let out = command(args).output().expect("rst-sim runs");
    Output {
        code: out.status.code(),
        stdout: String::from_utf8(out.stdout).expect("utf-8 stdout"),
        stderr: String::from_utf8(out.stderr).expect("utf-8 stderr"),
    }
}

/// Start `rst-sim` with piped output, `RST_SIM_TICK_LOG` set to `tick_log` if given.
pub fn spawn(args: &[&str], tick_log: Option<&Path>) -> Child {
    let mut c = command(args);
    if let Some(log) = tick_log {
        c.env("RST_SIM_TICK_LOG", log);
    }
    c.stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("rst-sim starts")
}

/// Wait for a spawned process and collect its output.
pub fn finish(child: Child) -> Output {
    let out = child.wait_with_output().expect("rst-sim ends");
    Output {
        code: out.status.code(),
        stdout: String::from_utf8(out.stdout).expect("utf-8 stdout"),
        stderr: String::from_utf8(out.stderr).expect("utf-8 stderr"),
    }
}

/// Send `signal` (`"INT"`, `"KILL"`) to a process with the system's `kill`.
pub fn signal(child: &Child, signal: &str) {
    let status = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .expect("kill runs");
    assert!(status.success(), "kill -{signal} {} failed", child.id());
}

/// A fresh temporary folder.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary folder")
}

/// A path as a `&str` argument.
pub fn arg(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// The workspace-relative path of a fixture scenario.
pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from("crates/rst-sim/tests/fixtures/scenarios").join(name)
}

/// One recorded message, as the `mcap` crate reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct Msg {
    pub topic: String,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// Every message of an MCAP file in file order, read with the `mcap` crate's reader (chunk
/// CRCs checked). Panics when the file is not readable to its end.
pub fn messages(bytes: &[u8]) -> Vec<Msg> {
    mcap::MessageStream::new_with_options(bytes, mcap::read::Options::ValidateChunkCrcs.into())
        .expect("an MCAP file")
        .map(|m| {
            let m = m.expect("a readable message");
            Msg {
                topic: m.channel.topic.clone(),
                log_time: m.log_time,
                publish_time: m.publish_time,
                data: m.data.into_owned(),
            }
        })
        .collect()
}

/// Messages grouped by topic, each list in file order.
pub fn by_topic(msgs: &[Msg]) -> BTreeMap<String, Vec<Msg>> {
    let mut out: BTreeMap<String, Vec<Msg>> = BTreeMap::new();
    for m in msgs {
        out.entry(m.topic.clone()).or_default().push(m.clone());
    }
    out
}

/// The JSON payload of a message.
pub fn json(m: &Msg) -> serde_json::Value {
    serde_json::from_slice(&m.data).expect("a JSON payload")
}

/// The MCAP period of a rate \[ns\], as the recorder computes it.
pub fn dt_ns(rate_hz: f64) -> u64 {
    (1e9 / rate_hz).round() as u64
}

/// Check that `msgs` (one topic) holds exactly one message per cycle `0..ticks`, in order, with
/// log time and publish time `tick * dt_ns` and, where the payload has them, the same `tick`
/// and `timestamp`.
pub fn assert_every_cycle(topic: &str, msgs: &[Msg], ticks: u64, dt_ns: u64) {
    assert_eq!(
        msgs.len() as u64,
        ticks,
        "{topic}: {} messages for {ticks} cycles",
        msgs.len()
    );
    for (k, m) in msgs.iter().enumerate() {
        let t = k as u64 * dt_ns;
        assert_eq!(m.log_time, t, "{topic}: message {k} log time");
        assert_eq!(m.publish_time, t, "{topic}: message {k} publish time");
        let v = json(m);
        if let Some(tick) = v.get("tick") {
            assert_eq!(tick.as_u64(), Some(k as u64), "{topic}: message {k} tick");
        }
        let stamp = v
            .get("timestamp")
            .or_else(|| v.pointer("/transforms/0/timestamp"));
        if let Some(s) = stamp {
            let ns = s["sec"].as_u64().unwrap() * 1_000_000_000 + s["nsec"].as_u64().unwrap();
            assert_eq!(ns, t, "{topic}: message {k} timestamp");
        }
    }
}

/// The per-arm topics recorded every cycle.
pub fn arm_topics(arm: &str) -> [String; 3] {
    [
        format!("/{arm}/joint_state"),
        format!("/{arm}/por"),
        format!("/{arm}/resolver"),
    ]
}

/// The number of cycles in a recording: the messages on the arm's joint-state topic.
pub fn cycles_of(msgs: &[Msg], arm: &str) -> u64 {
    msgs.iter()
        .filter(|m| m.topic == format!("/{arm}/joint_state"))
        .count() as u64
}

/// The run summary `rst-sim` writes at close (metadata `rst.summary`), read with the
/// `rst-record` reader (which also reads recovered files).
pub fn run_summary(bytes: &[u8]) -> Option<serde_json::Value> {
    rst_record::read::run_summary(bytes).expect("readable metadata")
}

/// The first line of stderr that starts with `error:`.
pub fn error_line(stderr: &str) -> &str {
    stderr
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_else(|| panic!("no error line in stderr:\n{stderr}"))
}

/// `text` with each `(from, to)` replaced; each `from` must occur exactly once.
pub fn edit(text: &str, edits: &[(&str, &str)]) -> String {
    let mut out = text.to_string();
    for (from, to) in edits {
        assert_eq!(out.matches(from).count(), 1, "`{from}` in\n{out}");
        out = out.replacen(from, to, 1);
    }
    out
}

/// Write `text` as `name` in `dir`; return its path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}
