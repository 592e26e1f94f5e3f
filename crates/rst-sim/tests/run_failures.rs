//! Failures stop a run cleanly (issue 5, acceptance 4; issue 19): a module that returns an
//! error, one that panics, one that outputs NaN, SIGINT, SIGTERM and SIGHUP, an unwritable
//! output, a writer that fails after N bytes, and SIGKILL. Each gives its documented exit code
//! (`docs/cli.md`: 4 module failure, 5 write failure, 130 SIGINT, 143 SIGTERM, 129 SIGHUP) and a
//! message that says what happened, and leaves an MCAP file that holds the cycles before the
//! failure: closed with its summary where the process survives, readable after `rst-sim
//! recover` otherwise (under its partial name, `OUT.mcap.partial`, with an earlier `OUT.mcap`
//! untouched). The cycles kept are always a prefix of the full run's, bit for bit.

// The helpers below are test code too (clippy's allow-unwrap-in-tests covers only #[test] fns).
#![allow(clippy::unwrap_used)]

use crate::run_support;

use run_support::*;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

const DUAL_ARM: &str = "scenarios/dual_arm.ron";
const RATE_HZ: f64 = 12.5;
/// Cycles in one chunk at 12.5 Hz with the default 1 s chunk period: the chunk that starts at
/// tick k ends before the first tick at least 1 s later, k + 13.
const TICKS_PER_CHUNK: u64 = 13;

/// The full, undisturbed recording of the dual-arm scenario (the reference for prefixes).
fn full_run(dir: &Path) -> Vec<Msg> {
    let out = dir.join("full.mcap");
    let run = rst_sim(&[DUAL_ARM, "-o", arg(&out), "--quiet"]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    messages(&std::fs::read(out).unwrap())
}

/// Check that `msgs` holds exactly cycles `0..ticks` of every arm and that they, and every
/// other message logged in that time, equal the full run's, byte for byte and in order.
fn assert_prefix_of_full_run(msgs: &[Msg], full: &[Msg], ticks: u64) {
    let dt = dt_ns(RATE_HZ);
    let topics = by_topic(msgs);
    for arm in ["arm1", "arm2"] {
        for topic in arm_topics(arm) {
            let m = topics.get(&topic).map(Vec::as_slice).unwrap_or(&[]);
            assert_every_cycle(&topic, m, ticks, dt);
        }
    }
    let expected: Vec<&Msg> = full.iter().filter(|m| m.log_time < ticks * dt).collect();
    let got: Vec<&Msg> = msgs.iter().collect();
    assert_eq!(
        got.len(),
        expected.len(),
        "messages in the first {ticks} cycles"
    );
    for (g, e) in got.iter().zip(&expected) {
        assert!(
            g == e,
            "{} at {} ns differs from the full run's",
            g.topic,
            g.log_time
        );
    }
}

/// A fault injected at tick 20 of the first arm's resolver: exit 4, the message names the
/// module, the tick and the cause, and the file holds cycles 0..20 with its summary.
fn module_fault(kind: &str, expect_in_message: &str) {
    let dir = tempdir();
    let full = full_run(dir.path());
    let out = dir.path().join("fault.mcap");
    let fault = format!("{kind}@20");
    let run = rst_sim(&[DUAL_ARM, "-o", arg(&out), "--inject-fault", &fault]);
    assert_eq!(run.code, Some(4), "stderr:\n{}", run.stderr);
    let line = error_line(&run.stderr);
    for part in [
        "arm1/resolver",
        "at tick 20",
        expect_in_message,
        arg(&out),
        "holds 20 cycles, closed with its summary",
    ] {
        assert!(line.contains(part), "`{part}` not in `{line}`");
    }
    // the summary table is printed for the cycles that ran
    assert!(run.stdout.contains("20 cycles"), "{}", run.stdout);
    let bytes = std::fs::read(&out).unwrap();
    let msgs = messages(&bytes);
    assert_prefix_of_full_run(&msgs, &full, 20);
    let summary = run_summary(&bytes).expect("closed with the run summary");
    assert_eq!(summary["ticks"].as_u64(), Some(20));
    assert!(
        summary["end"].as_str().unwrap().contains("arm1/resolver"),
        "{summary}"
    );
    assert!(mcap::Summary::read(&bytes).unwrap().is_some());
}

#[test]
fn a_module_error_exits_4_and_closes_the_file_with_its_summary() {
    module_fault("error", "injected error at tick 20");
}

#[test]
fn a_module_panic_exits_4_and_closes_the_file_with_its_summary() {
    module_fault("panic", "panicked at tick 20: injected panic at tick 20");
}

#[test]
fn a_nan_output_exits_4_and_closes_the_file_with_its_summary() {
    module_fault("nan", "output `qd` is not finite");
}

/// Interrupt a real-time run of the dual-arm scenario with `sig` after about 1 s: exit `code`,
/// a message naming the signal, and the file closed with its summary under its final name,
/// holding a prefix of the full run.
fn signal_closes_the_file_with_its_summary(sig: &str, code: i32) {
    let dir = tempdir();
    let full = full_run(dir.path());
    let out = dir.path().join(format!("{sig}.mcap"));
    let log = dir.path().join("ticks.log");
    // real time: the 40 s scenario would take 17 s to arrive; interrupt it after about 1 s
    let child = spawn(&[DUAL_ARM, "-o", arg(&out), "--realtime"], Some(&log));
    wait_for_ticks(&log, 12);
    signal(&child, sig);
    let run = finish(child);
    assert_eq!(run.code, Some(code), "stderr:\n{}", run.stderr);
    let line = error_line(&run.stderr);
    assert!(line.contains(&format!("SIG{sig}: ")), "{line}");
    assert!(line.contains("run cancelled before tick"), "{line}");
    assert!(line.contains("closed with its summary"), "{line}");
    assert!(!rst_sim::run::partial_path(&out).exists());
    let bytes = std::fs::read(&out).unwrap();
    let summary = run_summary(&bytes).expect("closed with the run summary");
    assert!(mcap::Summary::read(&bytes).unwrap().is_some());
    let ticks = summary["ticks"].as_u64().unwrap();
    // about a second of real time at 12.5 Hz, far from the 210 cycles of the whole run
    assert!(
        (12..=100).contains(&ticks),
        "{ticks} cycles before SIG{sig}"
    );
    assert!(line.contains(&format!("before tick {ticks}")), "{line}");
    assert!(line.contains(&format!("holds {ticks} cycles")), "{line}");
    assert_prefix_of_full_run(&messages(&bytes), &full, ticks);
}

#[test]
fn sigint_exits_130_and_closes_the_file_with_its_summary() {
    signal_closes_the_file_with_its_summary("INT", 130);
}

#[test]
fn sigterm_exits_143_and_closes_the_file_with_its_summary() {
    // what `kill`, `timeout`, systemd and Slurm send
    signal_closes_the_file_with_its_summary("TERM", 143);
}

#[test]
fn sighup_exits_129_and_closes_the_file_with_its_summary() {
    signal_closes_the_file_with_its_summary("HUP", 129);
}

#[test]
fn sighup_is_left_alone_under_nohup() {
    // `nohup` starts rst-sim with SIGHUP ignored: a hang-up then does not end the run
    if Command::new("nohup").arg("true").status().is_err() {
        eprintln!("no `nohup` here: skipped");
        return;
    }
    let dir = tempdir();
    let out = dir.path().join("nohup.mcap");
    let log = dir.path().join("ticks.log");
    let mut c = Command::new("nohup");
    c.arg(env!("CARGO_BIN_EXE_rst-sim"))
        .args([DUAL_ARM, "-o", arg(&out), "--realtime"])
        .current_dir(rst_testkit::workspace_root())
        .env("RST_SIM_TICK_LOG", &log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let child = c.spawn().unwrap();
    wait_for_ticks(&log, 5);
    signal(&child, "HUP");
    // still running half a second later, then SIGINT ends it as usual
    let before = tick_log(&log).len();
    std::thread::sleep(Duration::from_millis(500));
    assert!(tick_log(&log).len() > before, "the run stopped on SIGHUP");
    signal(&child, "INT");
    let run = finish(child);
    assert_eq!(run.code, Some(130), "stderr:\n{}", run.stderr);
}

/// The run cannot create its output: exit 5, a message naming the path and why, nothing
/// written, no module started.
fn assert_unwritable(out: &Path, expect: &str) {
    let run = rst_sim(&[DUAL_ARM, "-o", arg(out)]);
    assert_eq!(
        run.code,
        Some(5),
        "{}: stderr:\n{}",
        out.display(),
        run.stderr
    );
    let line = error_line(&run.stderr);
    assert!(line.contains("cannot create the output"), "{line}");
    assert!(line.contains(expect), "`{expect}` not in `{line}`");
    assert!(run.stdout.is_empty(), "{}", run.stdout);
    assert!(!out.exists(), "{} was created", out.display());
}

#[test]
fn an_unwritable_output_folder_exits_5_naming_the_path() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempdir();
    // a read-only folder: refuses new files unless we are privileged (root ignores the mode)
    let ro = dir.path().join("read_only");
    std::fs::create_dir(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    let probe = ro.join("probe");
    let privileged = std::fs::File::create(&probe).is_ok();
    if privileged {
        std::fs::remove_file(&probe).unwrap();
        eprintln!("running privileged: a 0o555 folder is writable; testing the other targets");
    } else {
        assert_unwritable(&ro.join("out.mcap"), "Permission denied");
    }
    // a folder that is a regular file: unwritable for root as well
    let file = dir.path().join("file.txt");
    std::fs::write(&file, "not a folder").unwrap();
    assert_unwritable(&file.join("out.mcap"), "file.txt is a file");
    assert_unwritable(&file.join("deeper/out.mcap"), "file.txt is a file");
    // /proc refuses new files whatever the privileges
    assert_unwritable(
        Path::new("/proc/rst-sim-test.mcap"),
        "/proc/rst-sim-test.mcap",
    );
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
}

#[test]
fn a_full_device_exits_5_with_the_os_error() {
    // /dev/full accepts the open and fails every write with ENOSPC
    let run = rst_sim(&[DUAL_ARM, "-o", "/dev/full"]);
    assert_eq!(run.code, Some(5), "stderr:\n{}", run.stderr);
    let line = error_line(&run.stderr);
    assert!(line.contains("/dev/full"), "{line}");
    assert!(line.contains("No space left on device"), "{line}");
}

/// Recover `damaged` into `recovered` with `rst-sim recover`; return the recovered bytes.
fn recover(damaged: &Path, recovered: &Path) -> Vec<u8> {
    let run = rst_sim(&["recover", arg(damaged), arg(recovered)]);
    assert_eq!(run.code, Some(0), "recover: {}", run.stderr);
    let bytes = std::fs::read(recovered).unwrap();
    // recovered files are complete: summary section and footer
    assert!(mcap::Summary::read(&bytes).unwrap().is_some());
    bytes
}

#[test]
fn a_writer_failing_after_n_bytes_exits_5_and_recovers_to_a_prefix() {
    let dir = tempdir();
    let full = full_run(dir.path());
    let full_bytes = std::fs::metadata(dir.path().join("full.mcap"))
        .unwrap()
        .len();
    let out = dir.path().join("write.mcap");
    // fail about a fifth into the file: a few chunks written, then the writer gives up
    let limit = full_bytes / 5;
    let fault = format!("write@{limit}");
    let run = rst_sim(&[DUAL_ARM, "-o", arg(&out), "--inject-fault", &fault]);
    assert_eq!(run.code, Some(5), "stderr:\n{}", run.stderr);
    let line = error_line(&run.stderr);
    for part in [
        "recording failed at tick",
        &format!("cannot write {}", arg(&out)),
        "injected write failure",
        "is incomplete",
        "rst-sim recover",
    ] {
        assert!(line.contains(part), "`{part}` not in `{line}`");
    }
    // the file ends where the writer failed, under its partial name: no summary, not
    // readable to its end
    assert!(!out.exists(), "an unclosed file keeps its partial name");
    let out = rst_sim::run::partial_path(&out);
    let damaged = std::fs::read(&out).unwrap();
    assert_eq!(damaged.len() as u64, limit);
    assert!(!matches!(mcap::Summary::read(&damaged), Ok(Some(_))));
    assert!(rst_record::read_messages(&damaged).is_err());
    let bytes = recover(&out, &dir.path().join("recovered.mcap"));
    let msgs = messages(&bytes);
    let ticks = cycles_of(&msgs, "arm1");
    // whole chunks only, and at least one of them
    assert!(ticks >= TICKS_PER_CHUNK, "{ticks} cycles recovered");
    assert_eq!(
        ticks % TICKS_PER_CHUNK,
        0,
        "{ticks} cycles: not whole chunks"
    );
    assert_prefix_of_full_run(&msgs, &full, ticks);
    // the recovered metadata still carries the scenario
    let meta = rst_record::read::read_metadata(&bytes).unwrap();
    assert!(meta.contains_key("rst.scenario"), "{:?}", meta.keys());
}

/// The tick indices a run wrote to its tick log (`RST_SIM_TICK_LOG`): each line a cycle handed
/// to the recorder, in order.
fn tick_log(path: &Path) -> Vec<u64> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect()
}

/// Wait until the tick log of a running process lists `n` cycles (at most 60 s).
fn wait_for_ticks(log: &Path, n: usize) {
    let start = std::time::Instant::now();
    while std::fs::read_to_string(log).map_or(0, |t| t.lines().count()) < n {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run did not reach {n} cycles"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn sigkill_loses_at_most_the_open_chunk_and_recovers_to_a_prefix() {
    let dir = tempdir();
    let full = full_run(dir.path());
    let out = dir.path().join("killed.mcap");
    // an earlier recording under the same name survives the killed run
    std::fs::copy(dir.path().join("full.mcap"), &out).unwrap();
    let log = dir.path().join("ticks.log");
    let child = spawn(&[DUAL_ARM, "-o", arg(&out), "--realtime"], Some(&log));
    // about 2 s into the run: the first chunk is complete, the second open
    wait_for_ticks(&log, 25);
    signal(&child, "KILL");
    let run = finish(child);
    assert_eq!(run.code, None, "killed by the signal");
    // what the process had handed to the recorder when it died
    let done = tick_log(&log);
    assert_eq!(done, (0..done.len() as u64).collect::<Vec<_>>());
    let last = *done.last().expect("some cycles ran in 2 s");
    assert!(last >= TICKS_PER_CHUNK, "only {} cycles in 2 s", done.len());
    // the earlier file is untouched; the killed run's is `killed.mcap.partial`, with no
    // summary; recover it
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(dir.path().join("full.mcap")).unwrap(),
        "the earlier recording changed"
    );
    let out = rst_sim::run::partial_path(&out);
    let damaged = std::fs::read(&out).unwrap();
    assert!(!matches!(mcap::Summary::read(&damaged), Ok(Some(_))));
    assert!(!matches!(
        rst_record::read::run_summary(&damaged),
        Ok(Some(_))
    ));
    let bytes = recover(&out, &dir.path().join("recovered.mcap"));
    let msgs = messages(&bytes);
    let kept = cycles_of(&msgs, "arm1");
    assert_prefix_of_full_run(&msgs, &full, kept);
    // lost: cycles kept..=last, all in the chunk that was open (its log times span < 1 s);
    // a chunk held back in a user-space buffer would lose 13 cycles more
    assert!(kept <= last + 1, "kept {kept} cycles of {}", last + 1);
    let lost = last + 1 - kept;
    eprintln!(
        "completed {} cycles, recovered {kept}, lost {lost}",
        last + 1
    );
    assert!(
        lost <= TICKS_PER_CHUNK,
        "lost {lost} cycles (kept {kept}, completed {})",
        last + 1
    );
    assert!(
        (lost.saturating_sub(1)) * dt_ns(RATE_HZ) < 1_000_000_000,
        "lost more than one second of sim time"
    );
}
