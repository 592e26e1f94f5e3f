//! Files cut short: truncated at any byte, a writer that fails after N bytes, a process killed
//! mid-run. Recovery keeps every complete chunk and rebuilds summary and indexes.
// helpers of the tests below, outside #[test] functions
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{record, setup, RATE_HZ};
use rst_core::Tick;
use rst_record::read::{read_metadata, summary_counts};
use rst_record::testing::SharedWriter;
use rst_record::{
    read_messages, recover, recover_file, McapRecorder, RecordError, RecordedMessage,
    RecorderOptions,
};
use std::io::Cursor;

fn recover_bytes(input: &[u8]) -> (Vec<u8>, rst_record::RecoverReport) {
    let (out, report) = recover(input, Cursor::new(Vec::new())).unwrap();
    (out.into_inner(), report)
}

/// (end offset, messages) of every chunk of a complete file, in file order.
fn chunk_ends(bytes: &[u8]) -> Vec<(u64, u64)> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    summary
        .chunk_indexes
        .iter()
        .map(|c| {
            let n = summary.stream_chunk(bytes, c).unwrap().count() as u64;
            (c.chunk_start_offset + c.chunk_length, n)
        })
        .collect()
}

fn assert_prefix(recovered: &[RecordedMessage], original: &[RecordedMessage]) {
    assert!(recovered.len() <= original.len());
    for (i, (r, o)) in recovered.iter().zip(original).enumerate() {
        assert_eq!(r, o, "message {i} differs");
    }
}

#[test]
fn recovery_keeps_every_complete_chunk_wherever_the_file_is_cut() {
    let s = setup(2, RATE_HZ);
    let bytes = record(&s, 125, &RecorderOptions::default());
    let original = read_messages(&bytes).unwrap();
    let ends = chunk_ends(&bytes);
    assert!(ends.len() >= 9, "{} chunks", ends.len());
    let mut cuts: Vec<u64> = (1..40).map(|i| bytes.len() as u64 * i / 40).collect();
    for (end, _) in &ends {
        cuts.extend([end - 1, *end, end + 1]);
    }
    // magic, then the header record: opcode, u64 length, body
    let header_end = 8 + 9 + u64::from_le_bytes(bytes[9..17].try_into().unwrap());
    cuts.extend([
        0,
        7,
        8,
        20,
        header_end - 1,
        header_end,
        bytes.len() as u64 - 1,
    ]);
    for cut in cuts {
        let cut_bytes = &bytes[..cut as usize];
        let result = recover(cut_bytes, Cursor::new(Vec::new()));
        if cut < header_end {
            // not even a header record: nothing to recover, and said so
            assert!(
                matches!(result, Err(RecordError::NotMcap { .. })),
                "cut {cut}: {result:?}"
            );
            continue;
        }
        let (out, report) = result.unwrap();
        let out = out.into_inner();
        // a valid, indexed file
        assert!(mcap::read::footer(&out).is_ok(), "cut {cut}");
        let counts = summary_counts(&out).unwrap().expect("summary section");
        let recovered = read_messages(&out).unwrap();
        assert_eq!(counts.values().sum::<u64>(), recovered.len() as u64);
        assert_prefix(&recovered, &original);
        // exactly the messages of the chunks that end before the cut
        let complete: u64 = ends.iter().filter(|(e, _)| *e <= cut).map(|(_, n)| n).sum();
        assert_eq!(recovered.len() as u64, complete, "cut {cut}");
        assert_eq!(report.messages, complete);
        assert!(report.valid_bytes <= cut);
        if cut < bytes.len() as u64 - 1 && complete < original.len() as u64 {
            assert!(report.stopped_because.is_some() || report.valid_bytes == cut);
        }
        // metadata written at the start survives any cut past it
        if complete > 0 {
            let meta = read_metadata(&out).unwrap();
            assert_eq!(meta["rst.scenario"]["text"], s.scenario_text);
            assert_eq!(meta["rst.run"]["seed"], "7");
        }
    }
}

#[test]
fn recovering_a_complete_file_keeps_everything() {
    let s = setup(2, RATE_HZ);
    let bytes = record(&s, 60, &RecorderOptions::default());
    let (out, report) = recover_bytes(&bytes);
    assert!(report.input_complete);
    assert!(report.stopped_because.is_none());
    assert_eq!(read_messages(&out).unwrap(), read_messages(&bytes).unwrap());
    assert_eq!(read_metadata(&out).unwrap(), read_metadata(&bytes).unwrap());
    assert_eq!(report.attachments, 1);
    assert_eq!(report.chunks as usize, chunk_ends(&bytes).len());
    // and recovery is deterministic
    assert_eq!(recover_bytes(&bytes).0, out);
}

#[test]
fn a_writer_that_fails_after_n_bytes_gives_an_error_and_a_recoverable_prefix() {
    let s = setup(2, RATE_HZ);
    let full = record(&s, 125, &RecorderOptions::default());
    let original = read_messages(&full).unwrap();
    let ends = chunk_ends(&full);
    for limit in [
        10u64,
        500,
        20_000,
        60_000,
        full.len() as u64 / 2,
        full.len() as u64 - 5,
    ] {
        let out = SharedWriter::failing_after(limit);
        let err = common::record_shared(&s, 125, out.clone())
            .expect_err("the writer fails before the end");
        match &err {
            RecordError::Io { path, source } => {
                assert_eq!(path, "<writer>");
                assert!(
                    source.to_string().contains("simulated write failure"),
                    "{err}"
                );
            }
            other => panic!("limit {limit}: {other:?}"),
        }
        let written = out.contents();
        assert!(written.len() as u64 <= limit);
        assert!(out.failures() >= 1);
        match recover(&written[..], Cursor::new(Vec::new())) {
            Ok((rec, report)) => {
                let rec = rec.into_inner();
                let msgs = read_messages(&rec).unwrap();
                assert_prefix(&msgs, &original);
                let complete: u64 = ends
                    .iter()
                    .filter(|(e, _)| *e <= written.len() as u64)
                    .map(|(_, n)| n)
                    .sum();
                assert_eq!(msgs.len() as u64, complete, "limit {limit}");
                assert_eq!(report.messages, complete);
                if limit >= 60_000 {
                    assert!(complete > 0, "limit {limit}: something was kept");
                }
            }
            Err(RecordError::NotMcap { .. }) => assert!(limit < 100, "limit {limit}"),
            Err(other) => panic!("limit {limit}: {other:?}"),
        }
    }
}

#[test]
fn a_killed_run_loses_at_most_one_chunk_period() {
    // Snapshot what is "on disk" after every cycle, as if the process were killed there.
    let s = setup(2, RATE_HZ);
    let out = SharedWriter::new();
    let mut rec = McapRecorder::new(out.clone(), &s, &RecorderOptions::default()).unwrap();
    let mut m = common::motion(&s, 10.0);
    let mut c = common::cycles(&s);
    let period_ticks = (1.0 * RATE_HZ).ceil() as u64;
    let mut worst_loss = 0;
    for k in 0..125u64 {
        let tick = Tick::new(k, 1.0 / RATE_HZ);
        m.fill(&tick, &mut c);
        rec.record(&tick, &c).unwrap();
        let snapshot = out.contents();
        let (recovered, _) = recover_bytes(&snapshot);
        let msgs = read_messages(&recovered).unwrap();
        let last_tick = msgs
            .iter()
            .filter(|m| m.topic == "/right/joint_state")
            .map(|m| m.value["tick"].as_u64().unwrap())
            .max();
        // ticks recorded but lost: last_tick + 1 ..= k
        let lost = match last_tick {
            Some(t) => k - t,
            None => k + 1,
        };
        // every recovered tick is whole: all per-cycle topics of both arms
        if let Some(t) = last_tick {
            for topic in ["/left/joint_state", "/left/por", "/right/resolver", "/tf"] {
                let n = msgs.iter().filter(|m| m.topic == topic).count() as u64;
                assert_eq!(n, t + 1, "{topic} after kill at tick {k}");
            }
        }
        assert!(
            lost <= period_ticks,
            "kill at tick {k} loses {lost} ticks (more than {period_ticks}, 1 s)"
        );
        worst_loss = worst_loss.max(lost);
    }
    assert!(
        worst_loss >= period_ticks - 1,
        "the bound is reached: {worst_loss}"
    );
    drop(rec);
}

#[test]
fn recover_file_writes_a_new_file_and_refuses_to_overwrite_its_input() {
    let dir = tempfile::tempdir().unwrap();
    let s = setup(1, RATE_HZ);
    let bytes = record(&s, 60, &RecorderOptions::default());
    let data_end = mcap::read::footer(&bytes).unwrap().summary_start as usize;
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..data_end * 2 / 3]).unwrap();
    let fixed = dir.path().join("fixed.mcap");
    let report = recover_file(&cut, &fixed).unwrap();
    assert!(report.messages > 0);
    assert!(!report.input_complete);
    let line = report.to_string();
    assert!(
        line.starts_with(&format!(
            "kept {} messages in {} chunks",
            report.messages, report.chunks
        )),
        "{line}"
    );
    assert!(line.contains("input cut short: at byte"), "{line}");
    let out = std::fs::read(&fixed).unwrap();
    assert_eq!(read_messages(&out).unwrap().len() as u64, report.messages);
    assert!(matches!(
        recover_file(&cut, &cut),
        Err(RecordError::Io { .. })
    ));
    match recover_file(dir.path().join("missing.mcap"), &fixed) {
        Err(e @ RecordError::Io { .. }) => assert!(e.to_string().contains("missing.mcap")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn recover_rejects_input_that_is_not_mcap() {
    let junk = b"this is not an mcap file at all, just text".repeat(10);
    assert!(matches!(
        recover(&junk[..], Cursor::new(Vec::new())),
        Err(RecordError::NotMcap { .. })
    ));
}
