//! External control across processes: command-to-state round-trip latency
//! (median, p99) with the twin in lockstep (one step per command, state every
//! step), and the real-time factor a lockstep controller reaches with 1 and 10
//! steps per command; with the hydraulic task placed automatically, and as a
//! thread placed by the OS (its hand-overs) for comparison.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cranetwin::ipc::ports::Controller;
use cranetwin::ipc::{CommandMsg, LAYOUT_VERSION, ValveCommandMsg};

fn run(steps_per_command: u32, commands: u64, placement: &str) -> Vec<Duration> {
    let instance = format!("bench{}s{steps_per_command}{placement}", std::process::id());
    let ctl = Controller::connect(&instance).expect("controller");
    let duration = format!("{}", commands as f64 * f64::from(steps_per_command) * 1e-3);
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
    let mut twin = Command::new(env!("CARGO_BIN_EXE_cranetwin"))
        .arg("run")
        .arg(scene)
        .args([
            "--control",
            "external",
            "--instance",
            &instance,
            "--lockstep",
            "--duration",
            &duration,
        ])
        .args([
            "--watchdog-ms",
            "20000",
            "--state-every",
            &steps_per_command.to_string(),
            "--task-placement",
            placement,
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("twin");
    let mut rtt = Vec::new();
    for seq in 1..=commands {
        let msg = CommandMsg {
            layout_version: LAYOUT_VERSION,
            steps: steps_per_command,
            sequence: seq,
            sender_time_ns: 0,
            valves: [ValveCommandMsg {
                command: 0.5,
                enabled: 1,
                reserved: 0,
            }; 4],
        };
        let t0 = Instant::now();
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
            std::hint::spin_loop();
        }
        if seq > 1 {
            rtt.push(t0.elapsed());
        }
    }
    let _ = twin.wait();
    rtt
}

fn main() {
    // CRANETWIN_BENCH_PLACEMENTS=auto,shared,... measures those only
    let placements = std::env::var("CRANETWIN_BENCH_PLACEMENTS").unwrap_or("auto,thread".into());
    for placement in placements.split(',') {
        for steps in [1u32, 10] {
            let mut rtt = run(steps, 3000, placement);
            rtt.sort();
            let total: Duration = rtt.iter().sum();
            let median = rtt[rtt.len() / 2];
            let p99 = rtt[rtt.len() * 99 / 100];
            let sim = rtt.len() as f64 * f64::from(steps) * 1e-3;
            println!(
                "lockstep, task {placement:>6}, {steps:>2} step(s) per command: round trip median {:.1} µs, p99 {:.1} µs; real-time factor {:.1}×",
                median.as_secs_f64() * 1e6,
                p99.as_secs_f64() * 1e6,
                sim / total.as_secs_f64()
            );
        }
    }
}
