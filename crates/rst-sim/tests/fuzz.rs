//! Fuzzing that stays (issue 19): mutated bundled files through `rst-sim validate`'s checks and,
//! where a scenario validates, through the start of a run. The oracle: no panic, no hang
//! (a watchdog), bounded memory, and **validate accepts => the run starts** and runs its first
//! cycles without a module error.
//!
//! Three mutators over the bundled scenarios and arm models (`scenarios/*.ron`,
//! `scenarios/arms/*.ron`):
//! - typed: the file is read into its Rust type (`ScenarioFile`, `ArmSpec`) and a part of it
//!   (the rate and duration, an arm's command, resolver, plant, pose, angles or URDF options,
//!   the recording, a model's geometry, joints, motor or sensor, or the whole file) is replaced
//!   by an `arbitrary` value of its type (every f64 bit pattern, any string, any length), then
//!   written back as RON;
//! - structure-aware text: the RON text is split into tokens (numbers, names, strings, brackets) and
//!   one to four tokens are replaced by values of the same kind chosen to hurt (1e308, -0, NaN,
//!   inf, 1e-308, 2^64, a name from elsewhere in the file, a path to a folder or `/dev/zero`),
//!   or a field or element is dropped or doubled: inputs that still parse and reach the checks;
//! - byte-level: bytes flipped, inserted, deleted, or a run of brackets inserted.
//!
//! `fuzz::a_few_hundred_cases` runs in every `cargo test` (a fixed seed). The long run is its
//! own `.ci/run` step, and a documented command runs it as long as wanted:
//! `RST_FUZZ_SECS=600 cargo test --release -p rst-sim --test all fuzz::for_a_while -- --ignored`
//! (`RST_FUZZ_SEED=N` repeats a run; a failing case is written to
//! `target/fuzz-failures/` and named in the panic).

#![allow(clippy::unwrap_used)]

use rst_testkit::starts::SplitMix64 as Rng;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Numbers that hurt: extremes, signed zero, non-finite, integer edges, tiny and negative.
const NUMBERS: &[&str] = &[
    "0",
    "-0.0",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e-308",
    "5e-324",
    "NaN",
    "inf",
    "-inf",
    "1e9",
    "-1",
    "-1e-13",
    "4294967296",
    "18446744073709551616",
    "1e15",
    "0.5",
    "360.0",
    "-360.0",
    "1e20",
    "2",
    "100000",
    "1e-9",
];

/// Strings that hurt: missing, a folder, a device, empty, a URDF, odd names.
const STRINGS: &[&str] = &[
    "\"\"",
    "\"arms\"",
    "\"/dev/zero\"",
    "\"arms/nope.ron\"",
    "\"/\"",
    "\"arms/rrc_k1607.ron\"",
    "\"a/b\"",
    "\" \"",
    "\"\\u{0}\"",
    "\"arm1\"",
];

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Number,
    Name,
    Str,
    Open,
    Close,
    Other,
}

/// The tokens of a RON text, as (start, end, kind) byte ranges; comments and white space are
/// not tokens.
fn tokens(text: &str) -> Vec<(usize, usize, Kind)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        let kind = if c.is_ascii_whitespace() {
            i += 1;
            continue;
        } else if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i = (i + 1).min(b.len());
            Kind::Str
        } else if c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            i += 1;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b"._+-".contains(&b[i])) {
                i += 1;
            }
            Kind::Number
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            Kind::Name
        } else {
            i += 1;
            match c {
                b'(' | b'[' | b'{' => Kind::Open,
                b')' | b']' | b'}' => Kind::Close,
                _ => Kind::Other,
            }
        };
        out.push((start, i, kind));
    }
    out
}

/// One structure-aware mutation of `text`.
fn mutate_tokens(rng: &mut Rng, text: &str) -> String {
    let toks = tokens(text);
    let names: Vec<&str> = toks
        .iter()
        .filter(|t| t.2 == Kind::Name)
        .map(|t| &text[t.0..t.1])
        .collect();
    let mut out = text.to_string();
    for _ in 0..1 + rng.below(4) {
        let toks = tokens(&out);
        if toks.is_empty() {
            break;
        }
        let (s, e, kind) = *rng.pick(&toks);
        let replacement = match (kind, rng.below(10)) {
            // drop a `name: value` entry or an element: from a name or an opening bracket to
            // the next comma at the same depth
            (_, 0) => {
                let mut depth = 0i32;
                let mut end = e;
                for &(_, te, tk) in toks.iter().filter(|t| t.0 >= e) {
                    end = te;
                    match tk {
                        Kind::Open => depth += 1,
                        Kind::Close if depth == 0 => {
                            end = te - 1;
                            break;
                        }
                        Kind::Close => depth -= 1,
                        Kind::Other if depth == 0 && &out[te - 1..te] == "," => break,
                        _ => {}
                    }
                }
                out.replace_range(s..end.max(s), "");
                continue;
            }
            // double a token (an element, a field name, a bracket)
            (_, 1) => format!("{0} {0}", &out[s..e]),
            (Kind::Number, _) => rng.pick(NUMBERS).to_string(),
            (Kind::Str, _) => rng.pick(STRINGS).to_string(),
            (Kind::Name, _) => rng.pick(&names).to_string(),
            (Kind::Open | Kind::Close, _) => rng.pick(&["(", ")", "[", "]", ""]).to_string(),
            (Kind::Other, _) => rng.pick(&[",", ":", "", ",,"]).to_string(),
        };
        out.replace_range(s..e, &replacement);
    }
    out
}

/// One byte-level mutation of `text` (lossy back to UTF-8: the loaders take text).
fn mutate_bytes(rng: &mut Rng, text: &str) -> String {
    let mut b = text.as_bytes().to_vec();
    for _ in 0..1 + rng.below(8) {
        let at = rng.below(b.len() + 1);
        match rng.below(5) {
            0 if at < b.len() => b[at] ^= 1 << rng.below(8),
            1 => b.insert(at, rng.next_u64() as u8),
            2 if at < b.len() => {
                b.remove(at);
            }
            3 => {
                let open = *rng.pick(b"([{");
                let n = *rng.pick(&[10, 63, 64, 65, 200, 5000]);
                b.splice(at..at, std::iter::repeat_n(open, n));
            }
            _ => b.truncate(at),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// Random bytes for `arbitrary`.
fn entropy(rng: &mut Rng) -> Vec<u8> {
    let n = *rng.pick(&[8, 64, 512, 4096]);
    (0..n).map(|_| rng.next_u64() as u8).collect()
}

/// RON as the loaders read it (newtype variants unwrapped, `Some` implicit).
fn to_ron<T: serde::Serialize>(value: &T) -> String {
    rst_core::source::ron_options()
        .to_string_pretty(value, ron::ser::PrettyConfig::default())
        .unwrap()
}

/// One typed mutation: `text` read as its file type, a part replaced by an arbitrary value.
/// `None` when `text` is not a scenario or model (the caller falls back to the text mutators).
fn mutate_typed(rng: &mut Rng, path: &Path, text: &str) -> Option<String> {
    use arbitrary::Arbitrary;
    use rst_scenario::ScenarioFile;
    let bytes = entropy(rng);
    let mut u = arbitrary::Unstructured::new(&bytes);
    if rst_sim::validate::classify(text) == rst_sim::validate::FileKind::Model {
        let mut spec: rst_kinematics::ArmSpec = rst_core::source::from_ron_str("m", text).ok()?;
        match rng.below(6) {
            0 => spec.geometry = Arbitrary::arbitrary(&mut u).ok()?,
            1 => spec.joints = Arbitrary::arbitrary(&mut u).ok()?,
            2 => spec.motor = Arbitrary::arbitrary(&mut u).ok()?,
            3 => spec.sensor = Arbitrary::arbitrary(&mut u).ok()?,
            4 => spec.por_offset_m = Arbitrary::arbitrary(&mut u).ok()?,
            _ => spec = Arbitrary::arbitrary(&mut u).ok()?,
        }
        return Some(to_ron(&spec));
    }
    let mut s: ScenarioFile =
        rst_core::source::from_ron_str(&path.display().to_string(), text).ok()?;
    let i = rng.below(s.arms.len());
    let arm = &mut s.arms[i];
    match rng.below(11) {
        0 => {
            s.rate_hz = Arbitrary::arbitrary(&mut u).ok()?;
            s.duration_s = Arbitrary::arbitrary(&mut u).ok()?;
        }
        1 => arm.command = Arbitrary::arbitrary(&mut u).ok()?,
        2 => arm.resolver = Arbitrary::arbitrary(&mut u).ok()?,
        3 => arm.plant = Arbitrary::arbitrary(&mut u).ok()?,
        4 => arm.world_from_base = Arbitrary::arbitrary(&mut u).ok()?,
        5 => arm.q0_deg = Arbitrary::arbitrary(&mut u).ok()?,
        6 => arm.por_offset_m = Arbitrary::arbitrary(&mut u).ok()?,
        7 => arm.urdf = Arbitrary::arbitrary(&mut u).ok()?,
        8 => s.record = Arbitrary::arbitrary(&mut u).ok()?,
        9 => s.max_cycles = Arbitrary::arbitrary(&mut u).ok()?,
        _ => s = Arbitrary::arbitrary(&mut u).ok()?,
    }
    Some(to_ron(&s))
}

/// What one case found wrong, if anything; else whether it ran (a scenario that validated).
fn check_case(path: &Path, text: &str) -> Result<bool, String> {
    let urdf = rst_urdf::UrdfOptions::default();
    let errors = rst_sim::validate::validate_text(path, text, &urdf);
    for e in &errors {
        if e.contains(":?:") {
            return Err(format!("an error without a position: {e}"));
        }
    }
    if !errors.is_empty()
        || rst_sim::validate::classify(text) != rst_sim::validate::FileKind::Scenario
    {
        return Ok(false);
    }
    // validate accepted a scenario: the run starts and its first cycles run
    let scenario = rst_scenario::Scenario::from_str(path, text)
        .map_err(|e| format!("validate accepted, the loader refused: {e}"))?;
    let options = rst_sim::run::RunOptions {
        output: rst_sim::run::Output::None,
        duration_s: Some(scenario.dt_s * 3.0),
        ..Default::default()
    };
    let result = rst_sim::run::run(scenario, &options)
        .map_err(|e| format!("validate accepted, the run did not start: {e:#}"))?;
    match result.error {
        Some(e) => Err(format!("validate accepted, the run failed: {e}")),
        None => Ok(true),
    }
}

/// The bundled RON files: scenarios and arm models.
fn corpus() -> Vec<(PathBuf, String)> {
    let root = rst_testkit::workspace_root().join("scenarios");
    let mut files = Vec::new();
    for dir in [root.clone(), root.join("arms")] {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().is_some_and(|x| x == "ron") {
                let text = std::fs::read_to_string(&p).unwrap();
                files.push((p, text));
            }
        }
    }
    files.sort();
    assert!(files.len() >= 10, "{} bundled files", files.len());
    files
}

/// The peak memory of this process \[bytes\] (`VmHWM`), where `/proc` tells it.
fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

/// Fuzz from `seed` until `cases` cases or `budget` have passed, whichever is first; a case
/// that takes longer than `STALL` counts as a hang. Returns the number of cases, and of those
/// that validated and ran.
fn fuzz(seed: u64, cases: u64, budget: Duration) -> (u64, u64) {
    const STALL: Duration = Duration::from_secs(60);
    let files = Arc::new(corpus());
    let done = Arc::new(AtomicU64::new(0));
    let ran = Arc::new(AtomicU64::new(0));
    let current: Arc<Mutex<(PathBuf, String)>> = Arc::default();
    let worker = {
        let (files, done, ran, current) =
            (files.clone(), done.clone(), ran.clone(), current.clone());
        std::thread::spawn(move || -> Result<(), String> {
            let mut rng = Rng(seed);
            let started = Instant::now();
            for k in 0..cases {
                if started.elapsed() > budget {
                    break;
                }
                let (path, original) = rng.pick(&files[..]);
                let text = match rng.below(3) {
                    0 => mutate_bytes(&mut rng, original),
                    1 => mutate_typed(&mut rng, path, original)
                        .unwrap_or_else(|| mutate_tokens(&mut rng, original)),
                    _ => mutate_tokens(&mut rng, original),
                };
                *current.lock().unwrap() = (path.clone(), text.clone());
                let outcome =
                    std::panic::catch_unwind(|| check_case(path, &text)).unwrap_or_else(|p| {
                        Err(format!(
                            "panicked: {}",
                            p.downcast_ref::<String>()
                                .cloned()
                                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                                .unwrap_or_default()
                        ))
                    });
                match outcome {
                    Err(what) => return Err(format!("case {k} of seed {seed}: {what}")),
                    Ok(true) => {
                        ran.fetch_add(1, Ordering::SeqCst);
                    }
                    Ok(false) => {}
                }
                done.fetch_add(1, Ordering::SeqCst);
            }
            Ok(())
        })
    };
    let mut last = (0, Instant::now());
    while !worker.is_finished() {
        std::thread::sleep(Duration::from_millis(50));
        let n = done.load(Ordering::SeqCst);
        if n != last.0 {
            last = (n, Instant::now());
        } else if last.1.elapsed() > STALL {
            let (path, text) = current.lock().unwrap().clone();
            let saved = save_failure(&text);
            panic!(
                "a case on {} ran for more than {STALL:?} (seed {seed}, saved as {})",
                path.display(),
                saved.display()
            );
        }
    }
    if let Err(what) = worker.join().unwrap() {
        let (path, text) = current.lock().unwrap().clone();
        let saved = save_failure(&text);
        panic!(
            "{what}\nmutated from {}, saved as {}",
            path.display(),
            saved.display()
        );
    }
    if let Some(peak) = peak_memory() {
        // the largest input is 16 MiB plus one byte; everything else is small
        assert!(peak < 2 << 30, "peak memory {peak} bytes");
    }
    (done.load(Ordering::SeqCst), ran.load(Ordering::SeqCst))
}

/// Write a failing input under `target/fuzz-failures/`; return its path.
fn save_failure(text: &str) -> PathBuf {
    let dir = rst_testkit::workspace_root().join("target/fuzz-failures");
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("case-{}.ron", std::process::id()));
    let _ = std::fs::write(&path, text);
    path
}

#[test]
fn the_mutators_produce_what_they_promise() {
    let text = "(a: 1.5, b: [\"x\", 2], c: Some((d: 3)))";
    let kinds: Vec<_> = tokens(text).iter().map(|t| t.2).collect();
    assert_eq!(kinds.iter().filter(|k| **k == Kind::Number).count(), 3);
    assert_eq!(kinds.iter().filter(|k| **k == Kind::Str).count(), 1);
    let mut rng = Rng(1);
    let mut changed = 0;
    for _ in 0..100 {
        changed += usize::from(mutate_tokens(&mut rng, text) != text);
        changed += usize::from(mutate_bytes(&mut rng, text) != text);
    }
    assert!(changed > 150, "{changed} of 200 mutations changed the text");
}

#[test]
fn the_typed_mutator_writes_what_the_loaders_read() {
    // every bundled file written back from its type reads back as the same value
    for (path, text) in corpus() {
        if rst_sim::validate::classify(&text) == rst_sim::validate::FileKind::Model {
            let spec: rst_kinematics::ArmSpec = rst_core::source::from_ron_str("m", &text).unwrap();
            let again: rst_kinematics::ArmSpec =
                rst_core::source::from_ron_str("m", &to_ron(&spec)).unwrap();
            assert_eq!(spec, again, "{}", path.display());
        } else {
            let s: rst_scenario::ScenarioFile = rst_core::source::from_ron_str("s", &text).unwrap();
            let again: rst_scenario::ScenarioFile =
                rst_core::source::from_ron_str("s", &to_ron(&s)).unwrap();
            assert_eq!(s, again, "{}", path.display());
        }
    }
    let mut rng = Rng(3);
    let (path, text) = &corpus()[0];
    let typed = (0..50)
        .filter_map(|_| mutate_typed(&mut rng, path, text))
        .filter(|t| t != text)
        .count();
    assert!(typed > 25, "{typed} of 50 typed mutations");
}

#[test]
fn a_few_hundred_cases() {
    let (n, ran) = fuzz(19, 300, Duration::from_secs(600));
    assert_eq!(n, 300);
    // the mutators reach the run, not only the parser
    assert!(ran >= 10, "{ran} of 300 cases validated and ran");
}

#[test]
#[ignore = "the long fuzz run: `.ci/run` runs it for RST_FUZZ_SECS (default 60) seconds"]
fn for_a_while() {
    let secs: u64 = std::env::var("RST_FUZZ_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    let seed: u64 = std::env::var("RST_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos() as u64)
        });
    eprintln!("fuzzing for {secs} s from seed {seed} (RST_FUZZ_SEED={seed} repeats it)");
    let (n, ran) = fuzz(seed, u64::MAX, Duration::from_secs(secs));
    eprintln!("{n} cases, none failed; {ran} of them validated and ran their first cycles");
    assert!(n > 0);
}
