//! Guarantees the twin refuses bad input clearly and fast, keeps what it
//! computed when stopped, and never clobbers a file: one test per case an
//! adversarial user tried (each must end within seconds with a clear message,
//! no panic, no hang and no absurd allocation).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_cranetwin");

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

/// Runs the binary with `args`; kills it after `limit`. Returns (exit code,
/// stdout + stderr, wall time).
fn run_bin(args: &[&str], limit: Duration) -> (Option<i32>, String, Duration) {
    let started = Instant::now();
    let args: Vec<&std::ffi::OsStr> = args.iter().map(std::ffi::OsStr::new).collect();
    let what = format!(
        "`cranetwin {}`",
        args.join(std::ffi::OsStr::new(" ")).display()
    );
    let (code, out) = ends_within(spawn(&args), limit, &what);
    (code, out, started.elapsed())
}

/// Waits at most `limit` for `child` and returns its exit code and output.
fn ends_within(
    mut child: std::process::Child,
    limit: Duration,
    what: &str,
) -> (Option<i32>, String) {
    let started = Instant::now();
    loop {
        if let Some(s) = child.try_wait().expect("status") {
            let mut out = String::new();
            if let Some(mut o) = child.stdout.take() {
                let _ = o.read_to_string(&mut out);
            }
            if let Some(mut e) = child.stderr.take() {
                let _ = e.read_to_string(&mut out);
            }
            return (s.code(), out);
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn spawn(args: &[&std::ffi::OsStr]) -> std::process::Child {
    Command::new(BIN)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts")
}

/// Writes a scene and checks that `check` and `run` both refuse it within a
/// second with `message` in the output.
fn refused(text: &str, message: &str) {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).expect("write");
    let p = path.to_str().expect("utf8");
    for cmd in [vec!["check", p], vec!["run", p, "--duration", "1"]] {
        let (code, out, took) = run_bin(&cmd, Duration::from_secs(10));
        assert_eq!(code, Some(1), "`{}` must fail: {out}", cmd.join(" "));
        assert!(out.contains(message), "`{message}` in: {out}");
        assert!(!out.contains("panicked"), "{out}");
        assert!(took < Duration::from_secs(3), "took {took:?}: {out}");
    }
}

const CRANE: &str = "[scene]\nname = \"h\"\nduration_s = 5.0\n[crane]\n";

fn jonswap(extra: &str) -> String {
    format!("{CRANE}[sea]\nkind = \"jonswap\"\nhs_m = 2.0\ntp_s = 8.0\n{extra}")
}

#[test]
fn sea_values_that_hung_or_exhausted_memory_are_refused() {
    for v in ["nan", "inf", "1e300", "1e12"] {
        refused(&jonswap(&format!("spreading_s = {v}\n")), "sea.spreading_s");
    }
    for v in ["1000000000", "100000000", "10000000"] {
        refused(&jonswap(&format!("components = {v}\n")), "sea.components");
    }
    for (k, v) in [("tp_s", "1e300"), ("hs_m", "1e300")] {
        let text = format!("{CRANE}[sea]\nkind = \"jonswap\"\nhs_m = 2.0\ntp_s = 8.0\n")
            .replace(&format!("{k} = "), &format!("{k} = {v}\n#"));
        refused(&text, &format!("sea.{k}"));
    }
    refused(
        &format!("{CRANE}[vessel]\nroll_period_s = 1e300\n"),
        "vessel.roll_period_s",
    );
}

#[test]
fn durations_beyond_memory_and_time_are_refused() {
    refused(
        "[scene]\nname = \"h\"\nduration_s = 1e12\n[crane]\n",
        "scene.duration_s",
    );
    for d in ["1e300", "1e12", "nan", "-5", "0"] {
        let (code, out, took) = run_bin(
            &[
                "run",
                scene("default.toml").to_str().expect("utf8"),
                "--duration",
                d,
            ],
            Duration::from_secs(10),
        );
        assert_eq!(code, Some(1), "--duration {d}: {out}");
        assert!(out.contains("--duration"), "{out}");
        assert!(took < Duration::from_secs(3));
    }
}

#[test]
fn watchdog_times_that_never_or_always_trip_are_refused() {
    for ms in ["nan", "inf", "1e20", "-5", "0"] {
        let (code, out, _) = run_bin(
            &[
                "run",
                scene("default.toml").to_str().expect("utf8"),
                "--control",
                "external",
                "--instance",
                &format!("wd{}", std::process::id()),
                "--watchdog-ms",
                ms,
                "--duration",
                "1",
            ],
            Duration::from_secs(10),
        );
        assert_eq!(code, Some(1), "--watchdog-ms {ms}: {out}");
        assert!(out.contains("--watchdog-ms"), "{out}");
    }
}

#[test]
fn physically_absurd_values_are_refused_with_their_range() {
    let bench = std::fs::read_to_string(scene("thesis_test1.toml")).expect("scene");
    for (from, to, key) in [
        (
            "initial_pressure_b_pa = 0.0",
            "initial_pressure_b_pa = 1e300",
            "initial_pressure_b_pa",
        ),
        (
            "initial_stroke_m = 0.0",
            "initial_stroke_m = -1.0",
            "bench.initial_stroke_m",
        ),
        (
            "initial_stroke_m = 0.0",
            "initial_stroke_m = 1e300",
            "bench.initial_stroke_m",
        ),
        (
            "initial_stroke_m = 0.0",
            "initial_stroke_m = 5.0",
            "beyond the cylinder's stroke",
        ),
        ("bore_m = 0.28", "bore_m = 1e300", "actuators.main.bore_m"),
        (
            "hydraulic_step_s = 1.0e-4",
            "hydraulic_step_s = 1.0e-9",
            "solver.hydraulic_step_s",
        ),
    ] {
        assert!(bench.contains(from), "{from}");
        refused(&bench.replace(from, to), key);
    }
    refused(
        &format!("{CRANE}[actuators.main]\nbulk_modulus_pa = 1e300\n"),
        "out of range",
    );
    refused(
        &format!("{CRANE}[actuators.main.friction]\nstatic_n = 1e300\n"),
        "actuators.main.friction.static_n",
    );
    refused(
        &format!("{CRANE}knuckle_pin_x_m = 1e300\n"),
        "crane.knuckle_pin_x_m",
    );
}

#[test]
fn impossible_geometry_is_refused_before_it_runs() {
    // a rod pin on the joint: no lever arm
    refused(
        &format!("{CRANE}[crane.main_cylinders]\nbase_pin_m = [0.0, 6.640126]\n"),
        "lever arm",
    );
    // a base pin 100 m away
    refused(
        &format!("{CRANE}[crane.knuckle_cylinders]\nbase_pin_m = [100.0, 0.2]\n"),
        "crane.knuckle_cylinders.base_pin_m",
    );
}

#[test]
fn cameras_without_a_view_are_refused() {
    for (cam, key) in [
        (
            "kind = \"fixed\"\neye_m = [0.0, 0.0, 5.0]\ntarget_m = [0.0, 0.0, 5.0]\n",
            "no view",
        ),
        (
            "kind = \"fixed\"\neye_m = [0.0, 0.0, 50.0]\ntarget_m = [0.0, 0.0, 5.0]\n",
            "straight up or down",
        ),
        (
            "kind = \"fixed\"\neye_m = [1e30, 0.0, 5.0]\ntarget_m = [0.0, 0.0, 5.0]\n",
            "cameras.c.eye_m",
        ),
        ("kind = \"follow\"\noffset_m = [0.0, 0.0, 0.0]\n", "no view"),
        (
            "kind = \"orbit\"\ntarget_m = [0.0, 0.0, 5.0]\nelevation_deg = 90.0\n",
            "cameras.c.elevation_deg",
        ),
    ] {
        refused(&format!("{CRANE}[cameras.c]\n{cam}"), key);
    }
}

#[test]
fn fixed_length_arrays_refuse_extra_items() {
    refused(
        &format!("{CRANE}base_in_vessel_m = [-25.0, -6.0, 6.0, 9.0]\n"),
        "exactly 3 numbers",
    );
    refused(
        &format!("{CRANE}[crane.boom]\ncom_m = [8.0, 0.1, 0.8, 1.0, 2.0]\n"),
        "exactly 3 numbers",
    );
    refused(
        &format!(
            "{CRANE}[actuators.main.command]\nprogram = \"table\"\npoints = [[0.0, 0.0, 1.0]]\n"
        ),
        "exactly 2 numbers",
    );
}

#[test]
fn huge_inputs_are_refused_without_reading_them_whole() {
    // a 1e6-point command table (28 MB)
    let mut text = format!("{CRANE}[actuators.main.command]\nprogram = \"table\"\npoints = [");
    for i in 0..1_000_000 {
        text.push_str(&format!("[{i}.0, 0.5],"));
    }
    text.push_str("]\n");
    refused(&text, "larger than");
    // an endless file
    let (code, out, took) = run_bin(&["check", "/dev/zero"], Duration::from_secs(10));
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("larger than") && took < Duration::from_secs(3),
        "{out}"
    );
    // a long table below the file limit
    let mut text = format!("{CRANE}[actuators.main.command]\nprogram = \"table\"\npoints = [");
    for i in 0..150_000 {
        text.push_str(&format!("[{i},0],"));
    }
    text.push_str("]\n");
    refused(&text, "at most 100000");
}

#[test]
fn names_are_escaped_and_an_empty_one_is_refused() {
    refused(
        "[scene]\nname = \"\"\nduration_s = 1.0\n[crane]\n",
        "the scene needs a name",
    );
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("s.toml");
    std::fs::write(
        &path,
        "[scene]\nname = \"a\\u001b[2Jb\\u202ec\"\nduration_s = 1.0\n[crane]\n",
    )
    .expect("write");
    let (code, out, _) = run_bin(
        &["check", path.to_str().expect("utf8")],
        Duration::from_secs(10),
    );
    assert_eq!(code, Some(0), "{out}");
    assert!(
        !out.contains('\u{1b}') && !out.contains('\u{202e}'),
        "raw control text: {out:?}"
    );
    assert!(
        out.contains("\\u{1b}") && out.contains("\\u{202e}"),
        "{out}"
    );
}

#[test]
fn unwritable_outputs_are_found_before_the_run_and_devices_stay_devices() {
    use std::os::unix::fs::FileTypeExt;
    let default = scene("default.toml");
    let d = default.to_str().expect("utf8");
    // a 600 s run whose output cannot be written fails at once
    let (code, out, took) = run_bin(
        &["run", d, "--duration", "600", "--signals", "/proc/x.csv"],
        Duration::from_secs(10),
    );
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("/proc") && took < Duration::from_secs(3),
        "{out}"
    );
    // a device is written through, not replaced by a regular file
    let (code, out, _) = run_bin(
        &["run", d, "--duration", "0.2", "--signals", "/dev/null"],
        Duration::from_secs(30),
    );
    assert_eq!(code, Some(0), "{out}");
    // a full device: a clear write error at the start (the header is
    // flushed), not after a 600 s run, and it too stays a device
    let (code, out, took) = run_bin(
        &["run", d, "--duration", "600", "--signals", "/dev/full"],
        Duration::from_secs(60),
    );
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("cannot write /dev/full"), "{out}");
    assert!(took < Duration::from_secs(3), "refused after {took:?}");
    for dev in ["/dev/null", "/dev/full"] {
        let meta = std::fs::metadata(dev).expect("device");
        assert!(
            meta.file_type().is_char_device(),
            "{dev} is still a character device"
        );
    }
}

#[test]
fn sigint_keeps_the_signals_and_the_clip_up_to_the_interruption() {
    interrupted_run_keeps_its_outputs("-INT");
}

#[test]
fn sigterm_keeps_the_signals_and_the_clip_up_to_the_interruption() {
    interrupted_run_keeps_its_outputs("-TERM");
}

fn interrupted_run_keeps_its_outputs(signal: &str) {
    let dir = tempfile::tempdir().expect("tmp");
    let (csv, mp4) = (dir.path().join("s.csv"), dir.path().join("c.mp4"));
    let mut child = Command::new(BIN)
        .arg("run")
        .arg(scene("default.toml"))
        .args([
            "--duration",
            "600",
            "--fps",
            "5",
            "--size",
            "160x96",
            "--signals",
        ])
        .arg(&csv)
        .arg("--video")
        .arg(&mp4)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("starts");
    std::thread::sleep(Duration::from_secs(3));
    let _ = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status();
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("status") {
            break s;
        }
        assert!(started.elapsed() < Duration::from_secs(10), "did not stop");
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut out = String::new();
    child
        .stdout
        .take()
        .expect("stdout")
        .read_to_string(&mut out)
        .expect("read");
    assert_eq!(status.code(), Some(130), "a distinct status: {out}");
    assert!(out.contains("interrupted at t ="), "{out}");
    let text = std::fs::read_to_string(&csv).expect("the signals were kept");
    let rows = text.lines().count() - 1;
    let last_t: f64 = text
        .lines()
        .last()
        .and_then(|l| l.split(',').next())
        .and_then(|t| t.parse().ok())
        .expect("t");
    // every row up to the stop, none lost, and the stop the one reported
    let interval = 0.01;
    assert!(rows > 10 && last_t < 600.0, "{rows} rows to {last_t} s");
    assert_eq!(
        rows as f64,
        (last_t / interval).round() + 1.0,
        "rows 0, {interval} … {last_t} s"
    );
    let reported: f64 = out
        .split("interrupted at t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|t| t.trim_end_matches(['s', ',', ')']).parse().ok())
        .expect("the reported time");
    assert!(
        (reported - last_t).abs() <= interval + 1e-9,
        "stopped at {reported} s, last row at {last_t} s"
    );
    let video = std::fs::read(&mp4).expect("the clip so far was finished");
    assert!(video.len() > 500 && &video[4..8] == b"ftyp");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".part"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// A closed standard output (`cranetwin check … | head -1`) ends the command
/// quietly with status 0, as a Unix tool ends on SIGPIPE, not with a panic.
#[test]
fn a_closed_stdout_ends_quietly() {
    for args in [
        vec!["check", "scenes/default.toml", "--signals"],
        vec!["fmu", "scenes/default.toml", "--variables"],
        vec!["run", "scenes/default.toml", "--duration", "0.05"],
    ] {
        let mut child = Command::new(BIN)
            .args(&args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("starts");
        // the reader goes away before the command writes a line
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("ends");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
    }
}

// ---- Hardening II: the rows of the second adversarial probe ----

/// Sends `signal` to `pid`.
fn kill(signal: &str, pid: u32) {
    let _ = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status();
}

/// Row 3: SIGINT on a compensating scene also stops the uncompensated
/// reference run beside it (it ran on for ~33 s; a `--duration 1e6` run for
/// hours).
#[test]
fn sigint_stops_a_compensating_run_and_its_reference_at_once() {
    let s = scene("compensation.toml");
    let child = spawn(&[
        "run".as_ref(),
        s.as_os_str(),
        "--duration".as_ref(),
        "3000".as_ref(),
    ]);
    std::thread::sleep(Duration::from_secs(2));
    kill("-INT", child.id());
    let (code, out) = ends_within(child, Duration::from_secs(5), "compensation run");
    assert_eq!(code, Some(130), "{out}");
    assert!(out.contains("interrupted at t ="), "{out}");
    // the time as the step writes it, not 23.400000000000002
    let t = out
        .split("interrupted at t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .expect("time");
    assert!(t.len() <= 10, "{t}");
}

/// Row 4: SIGINT while the lockstep twin waits for its first command (up to
/// --startup-timeout-s, 3600 s) ends it at once with the interrupted status.
#[test]
fn sigint_ends_the_lockstep_start_up_wait() {
    let s = scene("default.toml");
    let instance = format!("wait{}", std::process::id());
    let child = spawn(&[
        "run".as_ref(),
        s.as_os_str(),
        "--control".as_ref(),
        "external".as_ref(),
        "--lockstep".as_ref(),
        "--instance".as_ref(),
        instance.as_ref(),
        "--startup-timeout-s".as_ref(),
        "3600".as_ref(),
    ]);
    std::thread::sleep(Duration::from_millis(1500));
    kill("-INT", child.id());
    let (code, out) = ends_within(child, Duration::from_secs(3), "lockstep wait");
    assert_eq!(code, Some(130), "{out}");
    assert!(!out.contains("panicked"), "{out}");
}

/// Row 5: SIGTERM while the twin blocks reading a FIFO nobody writes (a
/// scene, a state file) ends it at once: nothing there polls the flag.
#[test]
fn sigterm_ends_a_read_blocked_on_a_fifo() {
    let dir = tempfile::tempdir().expect("tmp");
    let fifo = dir.path().join("f");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .expect("mkfifo")
            .success()
    );
    let s = scene("default.toml");
    for args in [
        vec!["check".as_ref(), fifo.as_os_str()],
        vec![
            "run".as_ref(),
            s.as_os_str(),
            "--from-state".as_ref(),
            fifo.as_os_str(),
        ],
    ] {
        let child = spawn(&args);
        std::thread::sleep(Duration::from_millis(700));
        kill("-TERM", child.id());
        let (code, out) = ends_within(child, Duration::from_secs(2), "FIFO read");
        assert_eq!(code, Some(130), "{args:?}: {out}");
    }
}

/// Row 6: 100 000 invalid table points are located in linear time (the
/// line/column lookup was quadratic: 104 s of CPU in the probe, 14.7 s for
/// this file), the first hundred printed with file:line:col and the rest
/// counted.
#[test]
fn a_hundred_thousand_errors_are_located_fast_and_summarised() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("many.toml");
    let mut text = String::from(
        "[scene]\nname = \"many\"\nduration_s = 1.0\n[crane]\n[actuators.main.command]\nprogram = \"table\"\npoints = [",
    );
    for k in 0..100_000 {
        text.push_str(&format!("[{k}.0, 5.0], "));
    }
    text.push_str("]\n");
    std::fs::write(&path, &text).expect("write");
    let (code, out, took) = run_bin(
        &["check", path.to_str().expect("utf8")],
        Duration::from_secs(60),
    );
    assert_eq!(code, Some(1), "{}", &out[..out.len().min(2000)]);
    // a hang guard, not a benchmark: 0.5 s here, 14.7 s before the fix
    assert!(took < Duration::from_secs(5), "took {took:?}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines.len() <= 105, "{} lines printed", lines.len());
    // the first point is on line 7, at its column
    let col = text
        .lines()
        .nth(6)
        .expect("line 7")
        .find("[0.0")
        .expect("the first point")
        + 1;
    assert!(
        out.contains(&format!("many.toml:7:{col}:")),
        "{}",
        &out[..out.len().min(600)]
    );
    assert!(
        out.contains("and 99900 more problems"),
        "{}",
        lines.last().unwrap_or(&"")
    );
}

/// Row 7: two Ctrl-C in a row during `run --signals` keep the signals up to
/// the stop (it left a 9.5 MB `.part` and no CSV): the second signal waits
/// for the loop to stop and the outputs to be finished.
#[test]
fn two_sigints_in_a_row_still_keep_the_signals() {
    let dir = tempfile::tempdir().expect("tmp");
    let csv = dir.path().join("s.csv");
    let s = scene("default.toml");
    let child = spawn(&[
        "run".as_ref(),
        s.as_os_str(),
        "--duration".as_ref(),
        "3000".as_ref(),
        "--signals".as_ref(),
        csv.as_os_str(),
    ]);
    // tens of MB by then: the finish (flush, sync, rename) takes long enough
    // for the second signal to arrive during it
    std::thread::sleep(Duration::from_secs(4));
    kill("-INT", child.id());
    std::thread::sleep(Duration::from_millis(1));
    kill("-INT", child.id());
    let (code, out) = ends_within(child, Duration::from_secs(5), "double Ctrl-C");
    assert_eq!(code, Some(130), "{out}");
    let text = std::fs::read_to_string(&csv).expect("the signals were kept");
    assert!(text.lines().count() > 10, "{} lines", text.lines().count());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".part"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// Row 10: an output never replaces an input (the scene, a replay log, the
/// state it resumes from) or another output; the scene is left as it was.
#[test]
fn outputs_that_alias_inputs_are_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().expect("tmp");
    let victim = dir.path().join("victim.toml");
    let text = std::fs::read_to_string(scene("default.toml")).expect("scene");
    std::fs::write(&victim, &text).expect("write");
    let v = victim.to_str().expect("utf8");
    let linked = dir.path().join("link.csv");
    std::os::unix::fs::symlink(&victim, &linked).expect("symlink");
    let l = linked.to_str().expect("utf8");
    let other = dir.path().join("o.csv");
    let o = other.to_str().expect("utf8");
    for args in [
        vec!["run", v, "--duration", "0.1", "--signals", v],
        vec!["run", v, "--duration", "0.1", "--signals", l],
        vec![
            "run",
            v,
            "--duration",
            "0.1",
            "--save-state",
            v,
            "--at",
            "0",
        ],
        vec![
            "run",
            v,
            "--duration",
            "0.1",
            "--signals",
            o,
            "--save-state",
            o,
            "--at",
            "0",
        ],
    ] {
        let (code, out, _) = run_bin(&args, Duration::from_secs(20));
        assert_eq!(code, Some(1), "{args:?}: {out}");
        assert!(
            out.contains("never replaces an input") || out.contains("its own file"),
            "{args:?}: {out}"
        );
        assert_eq!(std::fs::read_to_string(&victim).expect("kept"), text);
    }
    let (code, out, _) = run_bin(&["fmu", v, "-o", v], Duration::from_secs(20));
    assert_eq!(code, Some(1), "{out}");
    assert_eq!(std::fs::read_to_string(&victim).expect("kept"), text);
}

/// Row 14: user text reaches the terminal escaped everywhere: unknown keys
/// and tables, camera names, flags' values, and the format and separator
/// characters (U+061C, U+2028, U+200B) as well as controls.
#[test]
fn user_text_in_every_message_is_escaped() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("e.toml");
    std::fs::write(
        &path,
        "[scene]\nname = \"a\\u061cb\\u2028c\\u200bd\"\nduration_s = 1.0\n[crane]\n\"k\\u001b[31m\" = 1\n[\"t\\u202e\"]\nx = 1\n",
    )
    .expect("write");
    let p = path.to_str().expect("utf8");
    let raw = ['\u{1b}', '\u{202e}', '\u{061c}', '\u{2028}', '\u{200b}'];
    let (code, out, _) = run_bin(&["check", p], Duration::from_secs(10));
    assert_eq!(code, Some(1), "{out}");
    assert!(!out.contains(raw), "raw control text: {out:?}");
    assert!(out.contains("\\u{1b}"), "{out}");
    // an unknown table's name
    std::fs::write(
        &path,
        "[scene]\nname = \"a\"\nduration_s = 1.0\n[crane]\n[\"t\\u202e\\u2028\"]\nx = 1\n",
    )
    .expect("write");
    let (code, out, _) = run_bin(&["check", p], Duration::from_secs(10));
    assert_eq!(code, Some(1), "{out}");
    assert!(!out.contains(raw), "raw control text: {out:?}");
    assert!(out.contains("\\u{202e}"), "{out}");
    // a name with only format characters passes the checker: its summary too
    std::fs::write(
        &path,
        "[scene]\nname = \"a\\u061cb\\u2028c\\u200bd\"\nduration_s = 1.0\n[crane]\n",
    )
    .expect("write");
    let (_, out, _) = run_bin(&["check", p], Duration::from_secs(10));
    assert!(!out.contains(raw), "raw format text: {out:?}");
    assert!(
        out.contains("\\u{61c}") && out.contains("\\u{2028}"),
        "{out}"
    );
    let d = scene("default.toml");
    let d = d.to_str().expect("utf8");
    let frames = dir.path().join("frames");
    let frames = frames.to_str().expect("utf8");
    // a sweep's case labels (its axis values) in the progress lines
    let sweep = dir.path().join("sw.toml");
    std::fs::write(
        &sweep,
        format!(
            "[sweep]\nname = \"esc\"\nscene = \"{d}\"\nmetrics = [\"diverged\"]\n[set]\n\"scene.duration_s\" = 0.05\n[axes]\n\"scene.name\" = [\"a\\u001b[2J\\u2028b\"]\n"
        ),
    )
    .expect("write");
    let sweep_out = dir.path().join("sw");
    let (code, out, _) = run_bin(
        &[
            "sweep",
            sweep.to_str().expect("utf8"),
            "--out",
            sweep_out.to_str().expect("utf8"),
        ],
        Duration::from_secs(60),
    );
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("\\u{1b}"),
        "the label is shown, escaped: {out}"
    );
    assert!(!out.contains(raw), "raw text in a case label: {out:?}");
    for args in [
        vec![
            "run",
            d,
            "--duration",
            "0.1",
            "--frames",
            frames,
            "--camera",
            "x\u{1b}[2J\u{2028}",
        ],
        vec![
            "run",
            d,
            "--control",
            "external",
            "--instance",
            "i\u{1b}[2J",
        ],
    ] {
        let (code, out, _) = run_bin(&args, Duration::from_secs(10));
        assert_eq!(code, Some(1), "{args:?}: {out}");
        assert!(!out.contains(raw), "{args:?}: raw text: {out:?}");
    }
}

/// Row 15: what `check` calls valid runs: an initial pressure above the
/// divergence limit (4× supply) and a load placed beyond the rope's reach are
/// refused by `check`, with their keys; the divergence hint names a relief
/// valve only where there is none.
#[test]
fn check_refuses_what_would_diverge_at_the_first_step() {
    refused(
        "[scene]\nname = \"p\"\nduration_s = 1.0\n[hpu]\nsupply_pressure_pa = 2.0e6\n[crane]\n[actuators.main]\ninitial_pressure_a_pa = 1.0e7\n",
        "initial_pressure_a_pa",
    );
    let text = std::fs::read_to_string(scene("default.toml")).expect("scene");
    let mut doc: toml_edit::DocumentMut = text.parse().expect("toml");
    doc["winch"]["clearance_m"] = toml_edit::value(100.0);
    refused(&doc.to_string(), "clearance_m = 100 m puts the load above");
}

/// Row 17: the smaller ones.
#[test]
fn the_small_refusals_are_clear() {
    let d = scene("default.toml");
    let d = d.to_str().expect("utf8");
    // a real-time priority beyond SCHED_FIFO's 1–99 is refused, not clamped
    let (code, out, _) = run_bin(
        &[
            "run",
            d,
            "--control",
            "external",
            "--realtime",
            "--rt-priority",
            "200",
        ],
        Duration::from_secs(10),
    );
    assert_eq!(code, Some(2), "{out}");
    assert!(out.contains("rt-priority") && out.contains("200"), "{out}");
    // a relief below the tank pressure
    refused(
        &format!("{CRANE}[actuators.main.relief]\nrelief_pressure_pa = 1.0e5\n"),
        "not above the tank pressure",
    );
    // a winch gain nothing reads
    refused(
        &format!("{CRANE}[control]\nmode = \"hold\"\nrope_gain_per_s = 3.0\n"),
        "rope_gain_per_s is the winch's gain",
    );
    // two waypoints at one time: said as such, not "at least inf m/s²"
    refused(
        &format!(
            "{CRANE}[control]\nmode = \"hold\"\npath_accel_m_s2 = 1.0\npath = [[0.0, -30.0, -27.5, 14.0], [0.0, -29.0, -27.5, 14.0]]\n"
        ),
        "path times must increase",
    );
    // a huge number printed as such
    refused(
        "[scene]\nname = \"n\"\nduration_s = 1e300\n[crane]\n",
        "1e300",
    );
    // not UTF-8: said once
    let dir = tempfile::tempdir().expect("tmp");
    let bin = dir.path().join("b.toml");
    std::fs::write(&bin, b"\xff\xfe[scene]\n").expect("write");
    let (code, out, _) = run_bin(
        &["check", bin.to_str().expect("utf8")],
        Duration::from_secs(10),
    );
    assert_eq!(code, Some(1), "{out}");
    assert_eq!(out.matches("UTF-8").count(), 1, "{out}");
    // a sweep naming a file that is not a scene: where, never its text
    let secret = dir.path().join("shadow");
    std::fs::write(&secret, "root:$6$SECRETHASH:19000:0:99999:7:::\n").expect("write");
    let sweep = dir.path().join("s.toml");
    std::fs::write(
        &sweep,
        "[sweep]\nname = \"x\"\nscene = \"shadow\"\nmetrics = [\"diverged\"]\n[axes]\n\"sea.hs_m\" = [0.5]\n",
    )
    .expect("write");
    let out_dir = dir.path().join("out");
    let (code, out, _) = run_bin(
        &[
            "sweep",
            sweep.to_str().expect("utf8"),
            "--out",
            out_dir.to_str().expect("utf8"),
        ],
        Duration::from_secs(10),
    );
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("shadow:1:"), "{out}");
    assert!(!out.contains("SECRETHASH"), "the file's text echoed: {out}");
    // resuming a state with less than an output interval left to run
    let state = dir.path().join("s.bin");
    let s = state.to_str().expect("utf8");
    let (code, out, _) = run_bin(
        &[
            "run",
            d,
            "--duration",
            "0.5",
            "--save-state",
            s,
            "--at",
            "0.5",
        ],
        Duration::from_secs(30),
    );
    assert_eq!(code, Some(0), "{out}");
    let (code, out, _) = run_bin(
        &["run", d, "--from-state", s, "--duration", "0.505"],
        Duration::from_secs(30),
    );
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("at least one output interval"), "{out}");
}
