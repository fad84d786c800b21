//! An external controller for a running twin: drives the main boom's valves
//! with the thesis' ramp (listing B.15, times scaled by `--time-scale`) over
//! iceoryx2 and prints the state it reads back.
//!
//! Terminal 1: `cargo run --release -- run scenes/default.toml --control external --realtime --duration 120`
//! Terminal 2: `cargo run --release --example ramp_client -- --instance default`

use std::time::{Duration, Instant};

use anyhow::{Result, anyhow};
use cranetwin::command::CommandProgram;
use cranetwin::ipc::ports::Controller;
use cranetwin::ipc::{CommandMsg, LAYOUT_VERSION, ValveCommandMsg};

fn main() -> Result<()> {
    let mut instance = "default".to_string();
    let mut time_scale = 1.0;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--instance" => instance = args.next().ok_or_else(|| anyhow!("--instance NAME"))?,
            "--time-scale" => {
                time_scale = args
                    .next()
                    .ok_or_else(|| anyhow!("--time-scale X"))?
                    .parse()?
            }
            other => {
                return Err(anyhow!(
                    "unknown argument `{other}` (use --instance NAME, --time-scale X)"
                ));
            }
        }
    }
    cranetwin::ipc::validate_instance(&instance).map_err(|e| anyhow!(e))?;
    let ctl = Controller::connect(&instance)?;
    let t = |s: f64| s * time_scale;
    let ramp = CommandProgram::Ramp {
        y0: 0.0,
        y1: 0.6,
        y3: -0.5,
        times_s: [t(5.0), t(15.0), t(55.0), t(65.0), t(95.0), t(105.0)],
    };
    let start = Instant::now();
    let mut sequence = 0;
    let mut last_print = 0.0;
    loop {
        let elapsed = start.elapsed().as_secs_f64();
        if elapsed > t(120.0) {
            break;
        }
        sequence += 1;
        let valve = |command| ValveCommandMsg {
            command,
            enabled: 1,
            reserved: 0,
        };
        let msg = CommandMsg {
            layout_version: LAYOUT_VERSION,
            steps: 10,
            sequence,
            sender_time_ns: start.elapsed().as_nanos() as u64,
            valves: [
                valve(ramp.value_at(elapsed)),
                valve(0.0),
                valve(0.0),
                valve(0.0),
            ],
        };
        ctl.send(msg)?;
        while let Some(s) = ctl.state()? {
            if s.sim_time_s - last_print >= 1.0 {
                last_print = s.sim_time_s;
                let m = &s.actuators[0];
                println!(
                    "t = {:7.2} s  u = {:+.3}  x = {:.4} m  p_A = {:6.1} bar  p_B = {:6.1} bar  watchdog {}",
                    s.sim_time_s,
                    m.command,
                    m.position,
                    m.pressure_a_pa / 1e5,
                    m.pressure_b_pa / 1e5,
                    if s.watchdog_tripped == 1 {
                        "TRIPPED"
                    } else {
                        "ok"
                    }
                );
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    Ok(())
}
