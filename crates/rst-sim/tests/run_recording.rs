//! The main command, `rst-sim scenarios/dual_arm.ron`, run as a process: the MCAP file it
//! writes holds every cycle of every arm on the sim-time clock, chunks bounded to one second
//! of sim time, and the same scenario gives byte-identical files whatever the thread mapping
//! (issue 5, acceptance 1 and 3).

// The helpers below are test code too (clippy's allow-unwrap-in-tests covers only #[test] fns).
#![allow(clippy::unwrap_used)]

use crate::run_support;

use run_support::*;

/// The dual-arm scenario's rate \[Hz\] (scenarios/dual_arm.ron).
const DUAL_ARM_RATE_HZ: f64 = 12.5;

#[test]
fn dual_arm_records_every_cycle_of_every_arm_on_the_sim_clock() {
    let dir = tempdir();
    let out = dir.path().join("dual_arm.mcap");
    let run = rst_sim(&["scenarios/dual_arm.ron", "-o", arg(&out)]);
    assert_eq!(run.code, Some(0), "stderr:\n{}", run.stderr);
    assert!(run.stderr.is_empty(), "stderr:\n{}", run.stderr);

    // the summary table states the cycles run and that both arms arrived
    let first = run.stdout.lines().next().unwrap();
    let ticks: u64 = first
        .split_whitespace()
        .collect::<Vec<_>>()
        .windows(2)
        .find(|w| w[1] == "cycles")
        .map(|w| w[0].parse().unwrap())
        .unwrap_or_else(|| panic!("no cycle count in `{first}`"));
    let arm_lines: Vec<&str> = run
        .stdout
        .lines()
        .filter(|l| l.starts_with("arm1 ") || l.starts_with("arm2 "))
        .take(2)
        .collect();
    assert_eq!(arm_lines.len(), 2, "{}", run.stdout);
    for l in &arm_lines {
        assert!(l.contains("arrived"), "{l}");
    }

    let bytes = std::fs::read(&out).unwrap();
    let msgs = messages(&bytes);
    let topics = by_topic(&msgs);
    let dt = dt_ns(DUAL_ARM_RATE_HZ);
    assert_eq!(dt, 80_000_000);
    // the scenario runs until both arms arrived: well over a few cycles, under its 40 s
    assert!(ticks > 100 && ticks < 500, "{ticks} cycles");
    for arm in ["arm1", "arm2"] {
        for topic in arm_topics(arm) {
            let m = topics
                .get(&topic)
                .unwrap_or_else(|| panic!("no topic {topic}"));
            assert_every_cycle(&topic, m, ticks, dt);
        }
        // the last cycle's command status is `arrived`
        let last = json(topics[&format!("/{arm}/por")].last().unwrap());
        assert_eq!(last["status"], "arrived", "{arm}: {last}");
    }
    for topic in ["/tf", "/coordination/error"] {
        assert_every_cycle(topic, &topics[topic], ticks, dt);
    }
    // the scene is re-sent about once a second of sim time: cycle 0, then every 13th cycle
    let scene = &topics["/scene"];
    assert_eq!(scene[0].log_time, 0);
    for w in scene.windows(2) {
        let gap = w[1].log_time - w[0].log_time;
        assert!(gap <= 1_040_000_000, "scene gap {gap} ns");
    }
    // every message of the file lies on the tick grid, inside the run
    for m in &msgs {
        assert_eq!(m.log_time % dt, 0, "{}: log time {}", m.topic, m.log_time);
        assert!(
            m.log_time < ticks * dt,
            "{}: log time {}",
            m.topic,
            m.log_time
        );
    }

    // the summary written at close agrees, and counts what is in the file
    let summary = run_summary(&bytes).expect("a run summary");
    assert_eq!(summary["ticks"].as_u64(), Some(ticks));
    assert_eq!(summary["arms"][0]["status"], "arrived");
    assert_eq!(summary["arms"][1]["status"], "arrived");
    let counted = rst_record::topic_counts(&bytes).unwrap();
    let indexed = rst_record::read::summary_counts(&bytes).unwrap().unwrap();
    assert_eq!(counted, indexed);
    for (topic, list) in &topics {
        assert_eq!(counted[topic], list.len() as u64, "{topic}");
    }

    // chunks are bounded in sim time: none spans a second or more
    let index = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    assert!(index.chunk_indexes.len() >= 2);
    for c in &index.chunk_indexes {
        let span = c.message_end_time - c.message_start_time;
        assert!(span < 1_000_000_000, "a chunk spans {span} ns");
    }
}

/// Run `scenario` with `extra` options into `out`; return the file's bytes.
fn run_into(scenario: &str, out: &std::path::Path, extra: &[&str]) -> Vec<u8> {
    let mut args = vec![scenario, "-o", arg(out), "--quiet"];
    args.extend_from_slice(extra);
    let run = rst_sim(&args);
    assert!(
        matches!(run.code, Some(0) | Some(3)),
        "{scenario} {extra:?}: exit {:?}\n{}",
        run.code,
        run.stderr
    );
    std::fs::read(out).unwrap()
}

#[test]
fn the_same_scenario_twice_gives_byte_identical_files_whatever_the_threads() {
    let dir = tempdir();
    let a = run_into("scenarios/dual_arm.ron", &dir.path().join("a.mcap"), &[]);
    let b = run_into("scenarios/dual_arm.ron", &dir.path().join("b.mcap"), &[]);
    let single = run_into(
        "scenarios/dual_arm.ron",
        &dir.path().join("single.mcap"),
        &["--threads", "single"],
    );
    assert!(a.len() > 10_000);
    assert!(a == b, "two per-stage runs differ");
    assert!(a == single, "per-stage and single-threaded runs differ");
    // and the seed matters: another seed changes the sensor noise, hence the file
    let other = run_into(
        "scenarios/dual_arm.ron",
        &dir.path().join("seed.mcap"),
        &["--seed", "6"],
    );
    assert!(a != other, "the seed does not change the recording");
}

/// Every shipped scenario, shortened to one second of sim time, twice.
#[test]
fn every_shipped_scenario_shortened_is_byte_identical_run_to_run() {
    let root = rst_testkit::workspace_root();
    let mut scenarios: Vec<String> = std::fs::read_dir(root.join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .map(|p| format!("scenarios/{}", p.file_name().unwrap().to_str().unwrap()))
        .collect();
    scenarios.sort();
    assert!(scenarios.iter().any(|s| s == "scenarios/dual_arm.ron"));
    let dir = tempdir();
    for s in &scenarios {
        let name = s.trim_start_matches("scenarios/");
        let short = ["--duration", "1"];
        let a = run_into(s, &dir.path().join(format!("{name}.a.mcap")), &short);
        let b = run_into(
            s,
            &dir.path().join(format!("{name}.b.mcap")),
            &[short[0], short[1], "--threads", "single"],
        );
        assert!(!a.is_empty());
        assert!(a == b, "{s}: two runs differ");
    }
}

/// `--encoding` and `--compression` change how the file is written, never what it holds: every
/// message of the main job read back from a protobuf file (zstd, LZ4 or uncompressed chunks)
/// has the topic, times, sequence and values of the JSON file's.
#[test]
fn encoding_and_compression_options_record_the_same_messages() {
    let dir = tempdir();
    let json = run_into("scenarios/dual_arm.ron", &dir.path().join("json.mcap"), &[]);
    let reference = rst_record::read_messages(&json).unwrap();
    assert!(reference.len() > 1000);
    let mut sizes = Vec::new();
    for (encoding, compression) in [("protobuf", "zstd"), ("protobuf", "none"), ("json", "lz4")] {
        let name = format!("{encoding}_{compression}.mcap");
        let bytes = run_into(
            "scenarios/dual_arm.ron",
            &dir.path().join(&name),
            &["--encoding", encoding, "--compression", compression],
        );
        assert!(bytes != json, "{name} is the JSON file");
        let protobuf_channels = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .filter(|m| m.channel.message_encoding == "protobuf")
            .count();
        if encoding == "protobuf" {
            assert!(protobuf_channels > 1000, "{name}: {protobuf_channels}");
        } else {
            assert_eq!(protobuf_channels, 0, "{name}");
        }
        let got = rst_record::read_messages(&bytes).unwrap();
        assert_eq!(got.len(), reference.len(), "{name}");
        for (a, b) in got.iter().zip(&reference) {
            assert_eq!(
                (&a.topic, a.log_time, a.publish_time, a.sequence),
                (&b.topic, b.log_time, b.publish_time, b.sequence),
                "{name}"
            );
            assert_eq!(a.value, b.value, "{name}: {} at {}", a.topic, a.log_time);
        }
        sizes.push((name, bytes.len()));
    }
    // protobuf + zstd is the smallest, uncompressed protobuf is larger than it
    assert!(sizes[0].1 < json.len(), "{sizes:?} json {}", json.len());
    assert!(sizes[1].1 > sizes[0].1, "{sizes:?}");
}
