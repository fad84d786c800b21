//! Guarantees the twin's state is a value: a run saved at t and resumed gives
//! the same bytes as the run straight through; a state file of another format
//! version or another scene is refused; a hydraulic task that dies mid-step
//! becomes a clean error naming the step, fast.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use cranetwin::app::{RunRequest, run};
use cranetwin::sim::Signals;
use cranetwin::sim::crane::{StepIo, Stepper};

fn scene(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

fn run_req(req: RunRequest) -> Signals {
    match run(&req) {
        Ok(o) => o.signals,
        Err(e) => panic!("{e:#}"),
    }
}

fn rows_csv(s: &Signals, from: usize) -> String {
    let csv = s.to_csv();
    csv.lines().skip(1 + from).collect::<Vec<_>>().join("\n")
}

fn saved_state(dir: &Path, scene_file: &str, at: f64, duration: f64) -> (PathBuf, Signals) {
    let file = dir.join("state.bin");
    let signals = run_req(RunRequest {
        scene: scene(scene_file),
        duration_s: Some(duration),
        save_state: Some(file.clone()),
        save_at_s: Some(at),
        ..RunRequest::default()
    });
    (file, signals)
}

#[test]
fn save_and_resume_gives_the_bytes_of_the_run_straight_through() {
    // the default scene has a JONSWAP sea: the vessel moves, the crane works
    let dir = tempfile::tempdir().expect("tmp");
    let straight = run_req(RunRequest {
        scene: scene("default.toml"),
        duration_s: Some(6.0),
        ..RunRequest::default()
    });
    let (file, with_save) = saved_state(dir.path(), "default.toml", 2.5, 6.0);
    assert_eq!(
        with_save.to_csv(),
        straight.to_csv(),
        "saving does not disturb the run"
    );
    let resumed = run_req(RunRequest {
        scene: scene("default.toml"),
        duration_s: Some(6.0),
        from_state: Some(file),
        ..RunRequest::default()
    });
    // signals start at the saved time and are the straight run's, byte for byte
    assert_eq!(resumed.row(0)[0], 2.5);
    assert_eq!(resumed.len(), straight.len() - 250);
    assert_eq!(rows_csv(&resumed, 0), rows_csv(&straight, 250));
    // the run really moves in that window: the comparison is not of constants
    // (the winch hauls the container in from 3 s, the vessel rolls)
    let drum = straight.column("winch_x").expect("winch_x");
    let roll = straight.column("vessel_roll_deg").expect("roll");
    assert!(
        drum[600] - drum[250] > 1.0,
        "the drum turns {} rad",
        drum[600] - drum[250]
    );
    assert!((roll[600] - roll[250]).abs() > 1e-3, "the vessel rolls");
}

/// The tool-point controller's filters, rope split, target and statistics
/// are the twin's state too: the compensating scene resumed mid-run gives the
/// straight run's bytes, statistics and efficiency (the reference run, with
/// the controller off, runs from the start either way).
#[test]
fn a_compensating_scene_resumed_mid_run_is_the_run_straight_through() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("state.bin");
    let req = |from: Option<PathBuf>, save: bool| RunRequest {
        scene: scene("compensation.toml"),
        duration_s: Some(34.0),
        save_state: save.then(|| file.clone()),
        save_at_s: save.then_some(30.0),
        from_state: from,
        ..RunRequest::default()
    };
    let straight = run(&req(None, true)).expect("straight run");
    let resumed = run(&req(Some(file.clone()), false)).expect("resumed run");
    assert_eq!(resumed.signals.row(0)[0], 30.0);
    assert_eq!(
        rows_csv(&resumed.signals, 0),
        rows_csv(&straight.signals, 3000)
    );
    let (a, b) = (straight.signals.tracking, resumed.signals.tracking);
    assert!(a.is_some_and(|t| t.samples > 1000), "{a:?}");
    assert_eq!(a, b, "the statistics go on where they were saved");
    assert!(straight.reference_tracking.is_some());
    assert_eq!(straight.reference_tracking, resumed.reference_tracking);
    let control_lines = |o: &cranetwin::app::RunOutcome| -> Vec<String> {
        cranetwin::app::summary::run_summary(&o.model, &o.signals, o.reference_tracking.as_ref())
            .lines()
            .filter(|l| {
                l.contains("tracking error") || l.contains("efficiency") || l.contains("saturated")
            })
            .map(str::to_string)
            .collect()
    };
    let lines = control_lines(&straight);
    assert!(
        lines.iter().any(|l| l.contains("compensation efficiency")),
        "{lines:?}"
    );
    assert_eq!(lines, control_lines(&resumed));
}

/// Every single-bit flip of a state file is refused as damaged (40 of 40
/// were accepted before the checksum, 17 resuming into other results), and
/// so is every truncation.
#[test]
fn a_damaged_state_file_is_refused_whatever_bit_changed() {
    let dir = tempfile::tempdir().expect("tmp");
    let (file, _) = saved_state(dir.path(), "default.toml", 0.5, 0.6);
    let model = cranetwin::scene::load(&scene("default.toml")).expect("scene");
    let bytes = std::fs::read(&file).expect("state");
    assert!(cranetwin::sim::crane::Snapshot::from_bytes(&bytes, &model).is_ok());
    let bits = bytes.len() * 8;
    let mut flips = 0;
    // every bit of the head and the checksum, and 400 spread over the body
    let spread = (0..400).map(|k| (k * 7919 + 13) % bits);
    for bit in (0..20 * 8).chain(bits - 64..bits).chain(spread) {
        let mut b = bytes.clone();
        b[bit / 8] ^= 1 << (bit % 8);
        let e = cranetwin::sim::crane::Snapshot::from_bytes(&b, &model)
            .expect_err("a flipped bit is refused");
        let e = format!("{e}");
        assert!(
            e.contains("damaged") || e.contains("not a cranetwin state") || e.contains("version"),
            "bit {bit}: {e}"
        );
        flips += 1;
    }
    for len in [0, 10, 20, 27, bytes.len() / 2, bytes.len() - 1] {
        let e = cranetwin::sim::crane::Snapshot::from_bytes(&bytes[..len], &model)
            .expect_err("truncated");
        let e = format!("{e}");
        assert!(
            e.contains("damaged") || e.contains("truncated") || e.contains("not a cranetwin"),
            "{len} bytes: {e}"
        );
    }
    assert!(flips > 600, "{flips}");
}

#[test]
fn a_state_of_another_version_or_scene_is_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let (file, _) = saved_state(dir.path(), "default.toml", 0.5, 1.0);
    let resume = |scene_file: &str, state: &Path| {
        run(&RunRequest {
            scene: scene(scene_file),
            duration_s: Some(2.0),
            from_state: Some(state.to_path_buf()),
            ..RunRequest::default()
        })
        .map(|_| ())
        .map_err(|e| format!("{e:#}"))
    };
    assert!(resume("default.toml", &file).is_ok());
    let other = resume("heavy_sea.toml", &file).expect_err("another scene");
    assert!(other.contains("another scene"), "{other}");
    // another format version
    let mut bytes = std::fs::read(&file).expect("state");
    bytes[16] = bytes[16].wrapping_add(1);
    let v2 = dir.path().join("v2.bin");
    std::fs::write(&v2, &bytes).expect("write");
    let e = resume("default.toml", &v2).expect_err("another version");
    assert!(e.contains("format version"), "{e}");
    // damage and garbage
    let bytes = std::fs::read(&file).expect("state");
    let cut = dir.path().join("cut.bin");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    let e = resume("default.toml", &cut).expect_err("truncated");
    assert!(e.contains("damaged"), "{e}");
    let junk = dir.path().join("junk.bin");
    std::fs::write(&junk, b"hello").expect("write");
    let e = resume("default.toml", &junk).expect_err("junk");
    assert!(e.contains("not a cranetwin state file"), "{e}");
    // a state to resume must lie before the end
    let e = run(&RunRequest {
        scene: scene("default.toml"),
        duration_s: Some(0.5),
        from_state: Some(file.clone()),
        ..RunRequest::default()
    })
    .map(|_| ())
    .expect_err("ends before the state");
    assert!(
        format!("{e:#}").contains("must end at least one output interval after it"),
        "{e:#}"
    );
    // --at must be a whole number of output intervals inside the run
    for at in [0.005, -1.0, 5.0, f64::NAN] {
        let e = run(&RunRequest {
            scene: scene("default.toml"),
            duration_s: Some(1.0),
            save_state: Some(dir.path().join("x.bin")),
            save_at_s: Some(at),
            ..RunRequest::default()
        })
        .map(|_| ())
        .expect_err("bad --at");
        assert!(format!("{e:#}").contains("--at"), "{e:#}");
    }
}

#[test]
fn the_viewer_way_restore_in_memory_repeats_the_steps_bit_for_bit() {
    let model = Arc::new(cranetwin::scene::load(&scene("default.toml")).expect("valid"));
    let mut stepper = Stepper::new(Arc::clone(&model)).expect("starts");
    for _ in 0..700 {
        stepper.step(&mut StepIo::default()).expect("steps");
    }
    let bookmark = stepper.snapshot().expect("snapshot");
    let run_on = |stepper: &mut Stepper| {
        let mut s = Signals::for_table(&model.signals);
        for _ in 0..1500 {
            stepper
                .step(&mut StepIo {
                    signals: Some(&mut s),
                    ..StepIo::default()
                })
                .expect("steps");
        }
        s.to_csv()
    };
    let first = run_on(&mut stepper);
    stepper.restore(&bookmark).expect("restores");
    assert_eq!(stepper.step_index(), 700);
    let again = run_on(&mut stepper);
    assert_eq!(first, again);
}

#[test]
fn a_hydraulic_task_that_dies_mid_step_is_a_clean_error_within_a_second() {
    let model = Arc::new(cranetwin::scene::load(&scene("default.toml")).expect("valid"));
    let mut stepper = Stepper::new(model).expect("starts");
    for _ in 0..50 {
        stepper.step(&mut StepIo::default()).expect("steps");
    }
    stepper.inject_task_fault();
    let started = Instant::now();
    let e = stepper
        .step(&mut StepIo::default())
        .expect_err("the task died");
    let took = started.elapsed();
    let text = e.to_string();
    assert!(took < Duration::from_secs(1), "took {took:?}");
    assert!(
        text.contains("step 50") && text.contains("panicked"),
        "the error names the step and the cause: {text}"
    );
    assert_eq!(e.place().1, 50);
    // and it stays an error, not a hang, on the next try
    let started = Instant::now();
    assert!(stepper.step(&mut StepIo::default()).is_err());
    assert!(started.elapsed() < Duration::from_secs(1));
}
