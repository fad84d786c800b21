//! MCAP recordings (`run --mcap`) against the reference reader (`mcap`
//! 1.6.0 for Python, tests/recording/check_mcap.py): the signals equal the
//! CSV's, row for row; the parts' poses agree with the signals (the hook's
//! position, the king's slew); every drawn part's geometry spans its asset;
//! the same scene records the same bytes; bad outputs are refused before the run.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_cranetwin");

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `scene` for `duration` s with a CSV and a recording in `dir`.
fn record(dir: &Path, scene: &str, duration: &str, name: &str) -> (PathBuf, PathBuf) {
    let (csv, mcap) = (
        dir.join(format!("{name}.csv")),
        dir.join(format!("{name}.mcap")),
    );
    let out = Command::new(BIN)
        .arg("run")
        .arg(repo().join("scenes").join(scene))
        .args(["--duration", duration, "--fps", "30"])
        .arg("--signals")
        .arg(&csv)
        .arg("--mcap")
        .arg(&mcap)
        .output()
        .expect("cranetwin");
    assert!(
        out.status.success(),
        "{scene}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (csv, mcap)
}

/// The reference reader's verdict on a recording.
fn check(mcap: &Path, csv: &Path) -> String {
    let out = Command::new("python3")
        .arg(repo().join("tests/recording/check_mcap.py"))
        .arg(mcap)
        .arg(csv)
        .arg(repo().join("assets"))
        .arg("30")
        .output()
        .expect("python3 (make python-deps installs mcap and jsonschema)");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{}: {text}", mcap.display());
    text
}

#[test]
fn a_recording_opens_in_the_reference_reader_with_the_csv_s_signals_and_the_scene() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    // the default lift (hoist, payload, supply vessel: every kind of part and the ropes)
    let (csv, mcap) = record(dir.path(), "default.toml", "4", "default");
    let verdict = check(&mcap, &csv);
    eprintln!("default: {verdict}");
    assert!(verdict.contains("hook frame within"), "{verdict}");
    // a slewing crane: the king's turn against the vessel is the CSV's slew angle
    let (csv, mcap) = record(dir.path(), "working_cycle.toml", "24", "cycle");
    let verdict = check(&mcap, &csv);
    eprintln!("working cycle: {verdict}");
    let slew: f64 = verdict
        .split("slew up to ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .expect("the slew checked");
    assert!(slew > 30.0, "the crane slewed only {slew} deg: {verdict}");
    // a hydraulics bench: its signals only
    let (csv, mcap) = record(dir.path(), "thesis_test1.toml", "3", "bench");
    let verdict = check(&mcap, &csv);
    assert!(verdict.contains("no scene"), "{verdict}");
}

#[test]
fn the_same_scene_records_the_same_bytes() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let (_, a) = record(dir.path(), "default.toml", "2", "a");
    let (_, b) = record(dir.path(), "default.toml", "2", "b");
    let (a, b) = (std::fs::read(a).expect("a"), std::fs::read(b).expect("b"));
    assert!(a.len() > 100_000, "a recording of {} bytes", a.len());
    assert!(a == b, "two recordings of one scene differ");
}

#[test]
fn a_recording_that_cannot_be_written_is_refused_before_the_run() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let scene = repo().join("scenes/default.toml");
    for (target, expect) in [
        (scene.join("x.mcap"), "cannot create folder"),
        (dir.path().to_path_buf(), "folder"),
        (scene.clone(), "scene"),
    ] {
        let out = Command::new(BIN)
            .arg("run")
            .arg(&scene)
            .args(["--duration", "1"])
            .arg("--mcap")
            .arg(&target)
            .output()
            .expect("cranetwin");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{}: accepted", target.display());
        assert!(
            err.contains(expect) && !err.contains("panicked"),
            "{}: {err}",
            target.display()
        );
        assert!(
            !err.contains("wrote"),
            "{}: ran before refusing: {err}",
            target.display()
        );
    }
    // the scene is untouched
    assert!(
        std::fs::read_to_string(&scene)
            .expect("the scene")
            .contains("[scene]")
    );
}
