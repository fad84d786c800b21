//! Guarantees external control works across processes: the twin runs in its
//! own process under `--control external --realtime`; this test is the
//! controller. Commands take effect, the state arrives, garbage is rejected and
//! never applied, the watchdog trips when the controller goes silent (as when
//! it is killed), and the twin keeps running to the end.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cranetwin::ipc::ports::Controller;
use cranetwin::ipc::{CommandMsg, LAYOUT_VERSION, ValveCommandMsg, event};

/// Kills a child process when a failing test unwinds, so no twin outlives it.
struct KillOnDrop(u32);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let _ = Command::new("kill")
                .args(["-9", &self.0.to_string()])
                .status();
        }
    }
}

/// `cranetwin run SCENE --control external --instance INSTANCE`, to add to.
fn external_twin(scene: impl AsRef<std::ffi::OsStr>, instance: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cranetwin"));
    c.arg("run")
        .arg(scene)
        .args(["--control", "external", "--instance", instance]);
    c
}

#[test]
fn an_external_controller_drives_the_twin_and_the_watchdog_catches_its_silence() {
    let instance = format!("test{}", std::process::id());
    let dir = tempfile::tempdir().expect("tmp");
    let csv = dir.path().join("s.csv");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");

    let ctl = Controller::connect(&instance).expect("controller");

    let twin = external_twin(&scene, &instance)
        .args(["--realtime", "--duration", "4"])
        .args(["--watchdog-ms", "100", "--state-every", "10", "--signals"])
        .arg(&csv)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("twin starts");
    let _guard = KillOnDrop(twin.id());

    let send = |seq: u64, main: f64| {
        let valve = |command| ValveCommandMsg {
            command,
            enabled: 1,
            reserved: 0,
        };
        let msg = CommandMsg {
            layout_version: LAYOUT_VERSION,
            steps: 1,
            sequence: seq,
            sender_time_ns: seq,
            valves: [valve(main), valve(0.0), valve(0.0), valve(0.0)],
        };
        ctl.send(msg).expect("send");
    };
    // wait for the twin's first state, then drive the main valve for 1.5 s, with one garbage message
    let t0 = Instant::now();
    let mut states = 0;
    let mut first_state = None;
    while first_state.is_none() && t0.elapsed() < Duration::from_secs(20) {
        send(1, 1.0);
        while let Some(s) = ctl.state().expect("receive") {
            first_state = Some(s.sim_time_s);
            states += 1;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(first_state.is_some(), "the twin publishes its state");
    let drive = Instant::now();
    let mut seq = 1;
    let mut saw_watchdog_ok = false;
    let mut kinds_early = Vec::new();
    while drive.elapsed() < Duration::from_millis(1500) {
        seq += 1;
        if seq == 20 {
            // garbage: NaN and a wrong layout version must be rejected, never applied
            let mut bad = CommandMsg {
                layout_version: LAYOUT_VERSION,
                steps: 1,
                sequence: 999,
                sender_time_ns: 0,
                valves: [ValveCommandMsg {
                    command: f64::NAN,
                    enabled: 1,
                    reserved: 0,
                }; 4],
            };
            ctl.send(bad).expect("send");
            bad.layout_version = 77;
            bad.valves[0].command = -1.0;
            ctl.send(bad).expect("send");
        } else {
            send(seq, 1.0);
        }
        while let Some(e) = ctl.event().expect("events") {
            kinds_early.push(e.kind);
        }
        while let Some(s) = ctl.state().expect("receive") {
            states += 1;
            saw_watchdog_ok |= s.watchdog_tripped == 0 && s.actuators[0].command == 1.0;
            assert!(
                s.actuators[0].command.is_finite() && s.actuators[0].command >= 0.0,
                "garbage never applied"
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(saw_watchdog_ok, "the command took effect");
    // now the controller goes silent, as if killed; the twin must trip and keep
    // running. Events are read while the twin lives (its samples go with it).
    let mut kinds = kinds_early;
    let mut twin = twin;
    while twin.try_wait().expect("twin status").is_none() {
        while let Some(e) = ctl.event().expect("events") {
            kinds.push(e.kind);
        }
        while ctl.state().expect("receive").is_some() {
            states += 1;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let out = twin.wait_with_output().expect("twin ends");
    assert!(
        out.status.success(),
        "the twin kept running: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        kinds.contains(&event::COMMAND_REJECTED),
        "rejections reported: {kinds:?}"
    );
    assert!(
        kinds.contains(&event::WATCHDOG_TRIPPED),
        "watchdog tripped: {kinds:?}"
    );
    assert!(states > 50, "state arrives ({states} messages)");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("step latency p50") && stderr.contains("2 commands rejected"),
        "{stderr}"
    );

    let text = std::fs::read_to_string(&csv).expect("signals");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let (u, x) = (
        header.iter().position(|h| *h == "main_u_cmd").expect("u"),
        header.iter().position(|h| *h == "main_x").expect("x"),
    );
    let last = rows.last().expect("rows");
    assert!((last[0] - 4.0).abs() < 1e-9, "ran to the end");
    assert_eq!(last[u], 0.0, "neutral after the watchdog");
    assert!(
        rows.iter().any(|r| r[u] == 1.0),
        "the external command was applied"
    );
    assert!(last[x] > 0.003, "the boom moved: {}", last[x]);
}

/// Drives a lockstep twin with `n` commands of 10 steps each, waiting for the
/// state of each before sending the next; the controller starts `late` after
/// the twin, with the twin's watchdog at `watchdog_ms`. Returns the signals CSV.
fn lockstep_run(tag: &str, n: u64, late: Duration, watchdog_ms: &str) -> String {
    let instance = format!("ls{}{tag}", std::process::id());
    let dir = tempfile::tempdir().expect("tmp");
    let csv = dir.path().join("s.csv");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
    let duration = format!("{}", n as f64 * 0.01);
    let mut twin = external_twin(&scene, &instance)
        .args(["--lockstep", "--duration", &duration])
        .args([
            "--watchdog-ms",
            watchdog_ms,
            "--state-every",
            "10",
            "--signals",
        ])
        .arg(&csv)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("twin starts");
    let _guard = KillOnDrop(twin.id());
    std::thread::sleep(late);
    let ctl = Controller::connect(&instance).expect("controller");
    for seq in 1..=n {
        let u = if seq <= n / 2 { 1.0 } else { -0.5 };
        let valve = |command| ValveCommandMsg {
            command,
            enabled: 1,
            reserved: 0,
        };
        let msg = CommandMsg {
            layout_version: LAYOUT_VERSION,
            steps: 10,
            sequence: seq,
            sender_time_ns: 0,
            valves: [valve(u), valve(0.5), valve(0.2), valve(0.0)],
        };
        // the state of the first step of this command's batch says it was taken;
        // resend (same sequence: no extra steps) until then, for the twin's start
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut last_send: Option<Instant> = None;
        'wait: loop {
            if last_send.is_none_or(|t| t.elapsed() > Duration::from_millis(50)) {
                ctl.send(msg).expect("send");
                last_send = Some(Instant::now());
            }
            while let Some(s) = ctl.state().expect("receive") {
                if s.command_sequence == seq {
                    break 'wait;
                }
            }
            assert!(Instant::now() < deadline, "no state for command {seq}");
            assert!(
                twin.try_wait().expect("status").is_none() || seq == n,
                "twin ended early"
            );
            std::thread::sleep(Duration::from_micros(100));
        }
    }
    let status = twin.wait().expect("twin ends");
    assert!(status.success());
    std::fs::read_to_string(&csv).expect("signals")
}

#[test]
fn lockstep_runs_are_deterministic() {
    let a = lockstep_run("a", 150, Duration::ZERO, "20000");
    let b = lockstep_run("b", 150, Duration::ZERO, "20000");
    assert_eq!(
        a.lines().count(),
        152,
        "t = 0 … 1.5 s every 10 ms, and the header"
    );
    assert!(a == b, "two lockstep runs with the same commands differ");
    // the commands were applied: main at +1 then −0.5
    let header: Vec<&str> = a.lines().next().expect("header").split(',').collect();
    let u = header
        .iter()
        .position(|h| *h == "main_u_cmd")
        .expect("column");
    let values: Vec<f64> = a
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(u).expect("u").parse().expect("f64"))
        .collect();
    assert_eq!(values[10], 1.0);
    assert_eq!(values[140], -0.5);
}

#[test]
fn a_lockstep_twin_waits_for_a_controller_that_starts_late() {
    // the twin starts 2 s before its controller, with a 1 s watchdog: nothing
    // advances before the first command, so the run equals one started together
    let together = lockstep_run("t", 60, Duration::ZERO, "20000");
    let late = lockstep_run("l", 60, Duration::from_secs(2), "1000");
    assert!(
        together == late,
        "the controller's start-up time changed the results"
    );
}

#[test]
fn a_second_twin_on_a_live_instance_is_refused() {
    let instance = format!("dup{}", std::process::id());
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
    let twin = |extra: &[&str]| {
        external_twin(&scene, &instance)
            .args(extra)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("twin starts")
    };
    let mut first = twin(&["--realtime", "--duration", "20"]);
    let _guard = KillOnDrop(first.id());
    std::thread::sleep(Duration::from_millis(1500));
    let started = Instant::now();
    // from a shell with another TMPDIR: the lock lives with the services
    // (iceoryx2's root), so it is found all the same
    let other_tmp = tempfile::tempdir().expect("tmp");
    let second = external_twin(&scene, &instance)
        .args(["--duration", "1"])
        .env("TMPDIR", other_tmp.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .expect("ends");
    assert!(!second.status.success(), "the second twin must not run");
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        err.contains("already running as instance"),
        "a clear message: {err}"
    );
    assert!(started.elapsed() < Duration::from_secs(5));
    // once the first is gone (killed: its lock goes with it) the instance is free
    first.kill().expect("kill");
    first.wait().expect("reaped");
    let third = twin(&["--duration", "0.2"])
        .wait_with_output()
        .expect("ends");
    assert!(
        third.status.success(),
        "{}",
        String::from_utf8_lossy(&third.stderr)
    );
}

#[test]
fn the_python_client_drives_the_twin() {
    // the thesis' Python workflow: examples/python/ramp_client.py with the iceoryx2
    // package from PyPI (`make test` installs it)
    let have = Command::new("python3")
        .args(["-c", "import iceoryx2"])
        .status();
    assert!(
        have.is_ok_and(|s| s.success()),
        "python3 with the iceoryx2 package is needed: pip install iceoryx2==0.10.0 (make test installs it)"
    );
    let instance = format!("py{}", std::process::id());
    let dir = tempfile::tempdir().expect("tmp");
    let csv = dir.path().join("s.csv");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let twin = external_twin(root.join("scenes/default.toml"), &instance)
        .args(["--realtime", "--duration", "5"])
        .args(["--watchdog-ms", "200", "--signals"])
        .arg(&csv)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("twin starts");
    let _guard = KillOnDrop(twin.id());
    let client = Command::new("python3")
        .arg(root.join("examples/python/ramp_client.py"))
        .args([
            "--instance",
            &instance,
            "--seconds",
            "3.5",
            "--time-scale",
            "0.05",
        ])
        .output()
        .expect("client runs");
    let status = twin.wait_with_output().expect("twin ends").status;
    assert!(
        client.status.success(),
        "client: {}",
        String::from_utf8_lossy(&client.stderr)
    );
    assert!(status.success());
    let printed = String::from_utf8_lossy(&client.stdout);
    assert!(
        printed.contains("x = "),
        "the client read the state: {printed}"
    );
    let text = std::fs::read_to_string(&csv).expect("signals");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let u = header
        .iter()
        .position(|h| *h == "main_u_cmd")
        .expect("column");
    let max_u = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(u).expect("u").parse::<f64>().expect("f64"))
        .fold(f64::MIN, f64::max);
    assert!(
        (max_u - 0.6).abs() < 1e-9,
        "the ramp's 0.6 plateau reached the valve: {max_u}"
    );
}

#[test]
fn the_python_square_client_draws_a_square_through_the_tool_point_service() {
    // examples/python/square_client.py: tool-point targets over iceoryx2 in
    // lockstep; the twin's controller moves the crane
    let instance = format!("sq{}", std::process::id());
    let dir = tempfile::tempdir().expect("tmp");
    let csv = dir.path().join("s.csv");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let twin = external_twin(root.join("scenes/tool_point_square.toml"), &instance)
        .args([
            "--lockstep",
            "--duration",
            "50",
            "--state-every",
            "10",
            "--watchdog-ms",
            "5000",
            "--signals",
        ])
        .arg(&csv)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("twin starts");
    let _guard = KillOnDrop(twin.id());
    let client = Command::new("python3")
        .arg(root.join("examples/python/square_client.py"))
        .args([
            "--instance",
            &instance,
            "--side-m",
            "5",
            "--speed-m-s",
            "0.5",
        ])
        .output()
        .expect("client runs");
    let twin_out = twin.wait_with_output().expect("twin ends");
    let printed = String::from_utf8_lossy(&client.stdout).to_string();
    assert!(
        client.status.success(),
        "client: {printed}{}",
        String::from_utf8_lossy(&client.stderr)
    );
    assert!(
        twin_out.status.success(),
        "{}",
        String::from_utf8_lossy(&twin_out.stderr)
    );
    // the client's own measurement: the square is drawn within the
    // controller's accuracy (docs/control.md), nothing rejected
    let rms_cm: f64 = printed
        .split("tracking error RMS ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no RMS in: {printed}"));
    assert!(rms_cm < 20.0, "RMS {rms_cm} cm: {printed}");
    assert!(printed.contains("0 messages rejected"), "{printed}");
    // the twin's signals: the tool point went 5 m along x and 5 m up
    let text = std::fs::read_to_string(&csv).expect("signals");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).expect(n);
    let range = |c: usize| {
        let v: Vec<f64> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(c).expect("v").parse::<f64>().expect("f64"))
            .collect();
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let (dx, dz) = (range(col("tool_x_m")), range(col("tool_z_m")));
    assert!(
        (4.7..5.5).contains(&dx) && (4.7..5.5).contains(&dz),
        "square {dx} × {dz} m"
    );
}

/// Hardening II row 12: a controller flooding a lockstep twin with commands
/// far ahead of its steps fills a bounded queue (4096), and the rest are
/// rejected and counted (the queue grew without bound: RSS 18.6 → 22.3 MB
/// and rising in 20 s).
#[test]
fn a_command_flood_in_lockstep_is_bounded_and_counted() {
    let instance = format!("flood{}", std::process::id());
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
    let mut twin = external_twin(&scene, &instance)
        .args(["--lockstep", "--duration", "3000", "--watchdog-ms", "5000"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("twin starts");
    let _guard = KillOnDrop(twin.id());
    std::thread::sleep(Duration::from_millis(500));
    let ctl = Controller::connect(&instance).expect("controller");
    let valve = |command| ValveCommandMsg {
        command,
        enabled: 1,
        reserved: 0,
    };
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut seq = 0u64;
    let mut rejected = 0u64;
    while rejected == 0 {
        assert!(
            Instant::now() < deadline,
            "nothing rejected after {seq} commands"
        );
        for _ in 0..256 {
            seq += 1;
            ctl.send(CommandMsg {
                layout_version: LAYOUT_VERSION,
                // each in force for 1000 steps: far more than the twin can take
                steps: 1000,
                sequence: seq,
                sender_time_ns: 0,
                valves: [valve(0.0); 4],
            })
            .expect("send");
        }
        while let Some(s) = ctl.state().expect("receive") {
            rejected = rejected.max(s.rejected_commands);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(seq > 4096, "rejected after only {seq} commands");
    twin.kill().expect("kill");
    twin.wait().expect("reaped");
}

/// Runs the PLC test script `script` (tests/plc/) with the twin's binary, the
/// scenes (folder scenes/), a scratch folder and `extra`; it must end well
/// and print `done`. Returns what it printed.
fn plc_script(script: &str, scenes: &[&str], extra: &[&str], package: &str, done: &str) -> String {
    let dir = tempfile::tempdir().expect("tmp");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new("python3")
        .arg(repo.join("tests/plc").join(script))
        .arg(env!("CARGO_BIN_EXE_cranetwin"))
        .arg(repo.join("scenes").join(scenes[0]))
        .arg(dir.path())
        .args(scenes[1..].iter().map(|s| repo.join("scenes").join(s)))
        .args(extra)
        .output()
        .unwrap_or_else(|e| panic!("python3 ({e}; make python-deps installs {package})"));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success() && text.contains(done), "{text}");
    println!("{text}");
    text
}

/// The ADS link against pyads' ADS test server as the PLC (tests/plc/ads_plc.py,
/// docs/plc.md): a Python PLC program's P loop raises the boom through the
/// twin, the sensor symbols it reads equal the CSV bit for bit, lockstep on
/// the heartbeat twice gives identical signals, the watchdog trips when the
/// heartbeat stops, a missing or mistyped symbol is refused before the run.
#[test]
fn a_plc_over_ads_drives_the_twin() {
    plc_script(
        "ads_plc.py",
        &["default.toml", "tool_point_square.toml"],
        &[],
        "pyads",
        "all ADS checks passed",
    );
}

/// Forces mode (`--ads-plant mechanics`, the thesis' split): a Python PLC
/// computes the hydraulics from docs/hydraulics.md and writes the forces over
/// ADS (pyads' test server); at a 1 ms PLC cycle the crane moves as with the
/// twin's embedded hydraulics (within 1e-6; measured 1e-14), at a 50 ms cycle
/// the held forces drive the stiff oil columns unstable and the run stops,
/// diverged, as the thesis' frame-rate-bound co-simulation did.
#[test]
fn forces_mode_at_a_1_ms_cycle_moves_the_crane_as_the_embedded_hydraulics_do() {
    let text = plc_script(
        "forces_plc.py",
        &["thesis_test2_main.toml"],
        &["3", "1", "50"],
        "pyads",
        "forces mode: done",
    );
    let line = |cycle: &str| {
        text.lines()
            .find(|l| l.starts_with(cycle))
            .unwrap_or_else(|| panic!("no {cycle} line: {text}"))
            .to_string()
    };
    assert!(line("1 ms cycle").contains("ran to the end"), "{text}");
    assert!(line("50 ms cycle").contains("diverged"), "{text}");
}

/// The OPC UA server (`--control opcua`, docs/plc.md) against asyncua 2.1.0
/// as the client: a P loop written as Write requests raises the boom, the
/// joint angles read equal the CSV bit for bit, a subscription to the rope
/// tension is told the CSV's values, lockstep twice gives identical signals,
/// an anonymous client's write is refused unless allowed, a user writes over
/// Basic256Sha256, a value of the wrong type is not taken, the scene's
/// controller reaches a tool-point target the client sets.
#[test]
fn an_opcua_client_drives_the_twin() {
    plc_script(
        "opcua_client.py",
        &["default.toml", "tool_point_square.toml"],
        &[],
        "asyncua",
        "all OPC UA checks passed",
    );
}

/// docs/ipc.md's iceoryx2 type names are the Rust definitions' and the Python
/// client's (a client written from the doc alone failed with
/// `IncompatibleTypes`: the names were not written down).
#[test]
fn the_documented_payload_type_names_are_the_ones_in_use() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let rust = std::fs::read_to_string(repo.join("src/ipc/mod.rs")).expect("ipc");
    let doc = std::fs::read_to_string(repo.join("docs/ipc.md")).expect("doc");
    let python =
        std::fs::read_to_string(repo.join("examples/python/cranetwin_ipc.py")).expect("python");
    let mut names = Vec::new();
    for chunk in rust.split("#[type_name(\"").skip(1) {
        let name = chunk.split('"').next().expect("name");
        let ty = chunk
            .split("pub struct ")
            .nth(1)
            .and_then(|r| r.split([' ', '{']).next())
            .expect("struct");
        names.push((ty.to_string(), name.to_string()));
    }
    assert_eq!(names.len(), 4, "{names:?}");
    for (ty, name) in &names {
        assert!(
            doc.contains(&format!("| `{ty}` | `{name}` |")),
            "docs/ipc.md lacks {ty} = {name}"
        );
        if ty != "EventMsg" {
            assert!(
                python.contains(&format!("return \"{name}\"")),
                "the Python client's {ty} is not {name}"
            );
        }
    }
}
