//! What the PLC links share (ADS, OPC UA; docs/plc.md): a PLC cycle's
//! exchange as a PLC's I/O image works — the heartbeat as the lockstep clock
//! and the watchdog, the valve commands and their check, the tool-point
//! requests, forces mode's forces, the exchange's cost. Each link reads its
//! protocol's inputs into [`Inputs`]; [`PlcCycle::take`] does the rest.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Result, bail};

use super::control::{Pacer, Pacing};
use super::{StateMsg, ToolPointMsg, ToolPointSupport, VALVES};

/// The largest force or torque a PLC may write [N, N·m]: beyond any crane's.
pub const MAX_PLANT_FORCE: f64 = 1.0e9;

/// Which way a symbol goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    /// The PLC writes it, the twin reads it.
    FromPlc,
    /// The twin writes it, the PLC reads it.
    ToPlc,
}

/// One symbol of the default `GVL_Twin` (docs/plc.md): the ADS symbol, and
/// the OPC UA variable of the same name without the `GVL_Twin.` prefix.
pub struct SymbolSpec {
    /// Its key in `--ads-map`.
    pub key: &'static str,
    /// The default symbol name.
    pub name: &'static str,
    /// The PLC type, as TwinCAT's symbol table names it.
    pub plc_type: &'static str,
    /// Bytes.
    pub size: usize,
    /// Which way it goes.
    pub dir: Dir,
}

const fn sym(
    key: &'static str,
    name: &'static str,
    plc_type: &'static str,
    size: usize,
    dir: Dir,
) -> SymbolSpec {
    SymbolSpec {
        key,
        name,
        plc_type,
        size,
        dir,
    }
}

/// The tool-point symbols (the scene's `[control]` controller driven from
/// the PLC): used when the scene has a controller and the PLC declares them.
pub const TOOL_POINT_KEYS: [&str; 5] = [
    "tool_mode",
    "tool_frame",
    "tool_target",
    "tool_target_vel",
    "tool_point",
];

/// The default symbols; their order is the sum-up requests' order.
pub const SYMBOLS: [SymbolSpec; 18] = [
    sym(
        "valve_cmd",
        "GVL_Twin.aValveCmd",
        "ARRAY [0..3] OF LREAL",
        32,
        Dir::FromPlc,
    ),
    sym(
        "valve_enable",
        "GVL_Twin.aValveEnable",
        "ARRAY [0..3] OF BOOL",
        4,
        Dir::FromPlc,
    ),
    sym("heartbeat", "GVL_Twin.nHeartbeat", "UDINT", 4, Dir::FromPlc),
    sym(
        "force",
        "GVL_Twin.aForce",
        "ARRAY [0..3] OF LREAL",
        32,
        Dir::FromPlc,
    ),
    sym("sim_time", "GVL_Twin.fSimTime", "LREAL", 8, Dir::ToPlc),
    sym(
        "joint_deg",
        "GVL_Twin.aJointDeg",
        "ARRAY [0..2] OF LREAL",
        24,
        Dir::ToPlc,
    ),
    sym(
        "stroke",
        "GVL_Twin.aStroke",
        "ARRAY [0..3] OF LREAL",
        32,
        Dir::ToPlc,
    ),
    sym(
        "stroke_rate",
        "GVL_Twin.aStrokeRate",
        "ARRAY [0..3] OF LREAL",
        32,
        Dir::ToPlc,
    ),
    sym(
        "pressure_a",
        "GVL_Twin.aPressureA",
        "ARRAY [0..3] OF LREAL",
        32,
        Dir::ToPlc,
    ),
    sym(
        "pressure_b",
        "GVL_Twin.aPressureB",
        "ARRAY [0..3] OF LREAL",
        32,
        Dir::ToPlc,
    ),
    sym(
        "rope_tension",
        "GVL_Twin.fRopeTension",
        "LREAL",
        8,
        Dir::ToPlc,
    ),
    sym(
        "hook_pos",
        "GVL_Twin.aHookPos",
        "ARRAY [0..2] OF LREAL",
        24,
        Dir::ToPlc,
    ),
    sym(
        "mru",
        "GVL_Twin.aMru",
        "ARRAY [0..5] OF LREAL",
        48,
        Dir::ToPlc,
    ),
    sym("tool_mode", "GVL_Twin.nToolMode", "UDINT", 4, Dir::FromPlc),
    sym(
        "tool_frame",
        "GVL_Twin.nToolFrame",
        "UDINT",
        4,
        Dir::FromPlc,
    ),
    sym(
        "tool_target",
        "GVL_Twin.aToolTarget",
        "ARRAY [0..2] OF LREAL",
        24,
        Dir::FromPlc,
    ),
    sym(
        "tool_target_vel",
        "GVL_Twin.aToolTargetVel",
        "ARRAY [0..2] OF LREAL",
        24,
        Dir::FromPlc,
    ),
    sym(
        "tool_point",
        "GVL_Twin.aToolPoint",
        "ARRAY [0..2] OF LREAL",
        24,
        Dir::ToPlc,
    ),
];

/// The values of a twin → PLC symbol (by its key) in a state.
pub fn output_values(key: &str, msg: &StateMsg) -> Vec<f64> {
    let deg = f64::to_degrees;
    let a = &msg.actuators;
    match key {
        "sim_time" => vec![msg.sim_time_s],
        "joint_deg" => vec![
            deg(msg.boom_angle_rad),
            deg(msg.jib_angle_rad),
            deg(msg.slew_angle_rad),
        ],
        "stroke" => a.iter().map(|x| x.position).collect(),
        "stroke_rate" => a.iter().map(|x| x.velocity).collect(),
        "pressure_a" => a.iter().map(|x| x.pressure_a_pa).collect(),
        "pressure_b" => a.iter().map(|x| x.pressure_b_pa).collect(),
        "rope_tension" => vec![msg.rope_tension_n],
        "hook_pos" => msg.hook_vessel_m.to_vec(),
        "tool_point" => msg.tool_point_m.to_vec(),
        "mru" => vec![
            msg.vessel_surge_m,
            msg.vessel_sway_m,
            msg.vessel_heave_m,
            deg(msg.vessel_roll_rad),
            deg(msg.vessel_pitch_rad),
            deg(msg.vessel_yaw_rad),
        ],
        _ => Vec::new(),
    }
}

/// What a PLC wrote, as one read of its inputs gives it.
#[derive(Debug, Clone, Copy, Default)]
pub struct Inputs {
    /// Valve commands (main, knuckle, slew, winch).
    pub valves: [f64; VALVES],
    /// Valve enables (false: neutral).
    pub enables: [bool; VALVES],
    /// The heartbeat, where the PLC has one.
    pub heartbeat: Option<u32>,
    /// The tool-point request, where the link carries one.
    pub tool: Option<ToolPointMsg>,
    /// Forces mode: the drives' forces.
    pub forces: Option<[f64; VALVES]>,
}

/// What every PLC link is given (`--lockstep`/`--realtime`, its cycle,
/// `--watchdog-ms`, `--startup-timeout-s`, `--rt-priority`, `--pin-cpu`),
/// and what the run sets from the model.
#[derive(Debug, Clone)]
pub struct PlcSettings {
    /// Real time (the default) or lockstep on the heartbeat.
    pub pacing: Pacing,
    /// The exchange cycle [s] (a whole number of mechanics steps).
    pub cycle_s: f64,
    /// Heartbeat silence that sets the valves neutral [s].
    pub watchdog_s: f64,
    /// Lockstep: how long the twin waits for the first heartbeat [s].
    pub startup_timeout_s: f64,
    /// Real time: SCHED_FIFO priority of the sim thread.
    pub rt_priority: Option<u8>,
    /// Real time: pin the sim thread to this CPU.
    pub pin_cpu: Option<usize>,
    /// The mechanics step [s] (set from the model).
    pub dt_s: f64,
    /// The run's interrupt flag: the lockstep wait ends when it is set.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// What the scene offers a tool-point request (set from the model).
    pub tool_point: ToolPointSupport,
}

impl PlcSettings {
    /// The settings checked; the cycle in mechanics steps. `cycle_flag`
    /// names the cycle's option in the message (`--ads-cycle-ms`).
    pub fn cycle_steps(&self, cycle_flag: &str) -> Result<u64> {
        let ms = self.watchdog_s * 1e3;
        if !(ms.is_finite() && (1.0..=60_000.0).contains(&ms)) {
            bail!(
                "--watchdog-ms {ms}: the watchdog must trip after 1 to 60000 ms of a still heartbeat"
            );
        }
        if !(self.startup_timeout_s.is_finite()
            && (0.001..=3600.0).contains(&self.startup_timeout_s))
        {
            bail!(
                "--startup-timeout-s {}: must be 0.001 to 3600 s",
                self.startup_timeout_s
            );
        }
        let steps = self.cycle_s / self.dt_s;
        if !(self.cycle_s.is_finite()
            && steps >= 1.0 - 1e-9
            && (steps - steps.round()).abs() < 1e-6)
        {
            bail!(
                "{cycle_flag} {}: the cycle must be a whole number of mechanics steps ({} ms)",
                self.cycle_s * 1e3,
                self.dt_s * 1e3
            );
        }
        Ok(steps.round() as u64)
    }

    /// Paced at the wall clock.
    pub fn is_realtime(&self) -> bool {
        self.pacing == Pacing::Realtime
    }

    /// The pacer of the sim thread (priority and CPU in real time only).
    pub fn pacer(&self) -> Pacer {
        if self.is_realtime() {
            Pacer::new(self.dt_s, self.rt_priority, self.pin_cpu)
        } else {
            Pacer::new(self.dt_s, None, None)
        }
    }
}

/// How a PLC link is paced and watched, and named in the messages.
#[derive(Debug, Clone)]
pub struct Timing {
    /// `ADS`, `OPC UA`: how the messages name the link.
    pub protocol: &'static str,
    /// The PLC's address, for the messages.
    pub peer: String,
    /// Pacing, watchdog, start-up.
    pub settings: PlcSettings,
}

/// The state of a PLC link's exchange, cycle by cycle.
#[derive(Debug)]
pub struct PlcCycle {
    timing: Timing,
    /// The commands read last, with their enables applied.
    current: [f64; VALVES],
    heartbeat: Option<u32>,
    /// When the heartbeat last moved.
    heartbeat_wall: Instant,
    started: bool,
    tripped: bool,
    trips: u64,
    cycles: u64,
    /// Wall time of each exchange (the state's write + the read that took the
    /// commands) [µs].
    exchange_us: Vec<u32>,
    /// The write of the exchange under way [µs].
    write_us: u32,
    /// The tool-point request as read last, to hand the controller only what changed.
    tool_point_read: Option<ToolPointMsg>,
    /// A new valid tool-point request not yet given to the controller.
    tool_point_new: Option<ToolPointMsg>,
    /// The watchdog tripped with a tool-point target in force: it stops.
    tool_point_freeze: bool,
    rejected: u64,
    /// Forces mode: the drives' forces read last (valid ones only).
    forces: [f64; VALVES],
    /// The sim thread's pacing (real time only).
    pacer: Pacer,
}

/// Microseconds since `t`, saturated to `u32`.
fn micros_since(t: Instant) -> u32 {
    t.elapsed().as_micros().min(u128::from(u32::MAX)) as u32
}

impl PlcCycle {
    /// A link's exchange before its first cycle (its heartbeat from
    /// [`PlcCycle::start_at`]; under SCHED_FIFO now when real time asks it).
    pub fn new(timing: Timing) -> Self {
        Self {
            pacer: timing.settings.pacer(),
            timing,
            current: [0.0; VALVES],
            heartbeat: None,
            heartbeat_wall: Instant::now(),
            started: false,
            tripped: false,
            trips: 0,
            cycles: 0,
            exchange_us: Vec::new(),
            write_us: 0,
            tool_point_read: None,
            tool_point_new: None,
            tool_point_freeze: false,
            rejected: 0,
            forces: [0.0; VALVES],
        }
    }

    fn interrupted(&self) -> bool {
        self.timing
            .settings
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// The heartbeat moved: the watchdog resets (and a tripped one recovers).
    fn heartbeat_moved(&mut self, t: f64) {
        self.heartbeat_wall = Instant::now();
        if self.tripped {
            self.tripped = false;
            tracing::warn!(
                "{} watchdog: the heartbeat moves again at t = {t} s; commands resume",
                self.timing.protocol
            );
        }
    }

    fn trip(&mut self, t: f64) {
        if !self.tripped {
            self.tripped = true;
            self.trips += 1;
            // a moving target stops where it is; when the heartbeat returns,
            // the PLC's request is taken again
            if self.tool_point_read.take().is_some() {
                self.tool_point_freeze = true;
                self.tool_point_new = None;
            }
            tracing::warn!(
                "{} watchdog: the heartbeat has not moved for {:.0} ms at t = {t} s; valves neutral until it moves",
                self.timing.protocol,
                self.timing.settings.watchdog_s * 1e3
            );
        }
    }

    /// The PLC's heartbeat as the run starts (read once the link is checked):
    /// the first change after it starts the run, the watchdog's clock from now.
    pub fn start_at(&mut self, heartbeat: Option<u32>) {
        self.heartbeat = heartbeat;
        self.heartbeat_wall = Instant::now();
    }

    /// The state's write of this cycle began at `began` (counted in the exchange).
    pub fn wrote(&mut self, began: Instant) {
        self.write_us = micros_since(began);
    }

    /// Real time: waits for the end of step `step` (lockstep: the heartbeat
    /// is the clock, nothing to wait for).
    pub fn pace(&mut self, step: u64) {
        if self.is_realtime() {
            self.pacer.pace(step);
        }
    }

    /// Paced at the wall clock.
    pub fn is_realtime(&self) -> bool {
        self.timing.settings.is_realtime()
    }

    /// The pacer and its statistics.
    pub fn pacer(&self) -> &Pacer {
        &self.pacer
    }

    /// One cycle's commands at `t`: `read` until the heartbeat moves
    /// (lockstep: the PLC's cycle is the clock) or once (real time, the
    /// watchdog on the wall clock); the commands, the tool-point request and
    /// the forces checked, the last valid ones kept.
    pub fn take(&mut self, t: f64, mut read: impl FnMut() -> Result<Inputs>) -> Result<()> {
        let lockstep = self.timing.settings.pacing == Pacing::Lockstep;
        let wait_from = Instant::now();
        let mut polls = 0u32;
        let mut read_us;
        let inputs = loop {
            let read_began = Instant::now();
            let inputs = read()?;
            read_us = micros_since(read_began);
            if inputs.heartbeat != self.heartbeat {
                self.heartbeat = inputs.heartbeat;
                self.started = true;
                self.heartbeat_moved(t);
                break inputs;
            }
            let silent_s = self.heartbeat_wall.elapsed().as_secs_f64();
            if !lockstep {
                if self.started && silent_s >= self.timing.settings.watchdog_s {
                    self.trip(t);
                }
                break inputs;
            }
            if self.interrupted() {
                bail!("interrupted while waiting for the PLC's heartbeat");
            }
            if !self.started {
                if wait_from.elapsed().as_secs_f64() > self.timing.settings.startup_timeout_s {
                    bail!(
                        "{} lockstep: the heartbeat of {} did not move within {} s of the start (--startup-timeout-s): is the PLC program incrementing it?",
                        self.timing.protocol,
                        crate::output::escape(&self.timing.peer),
                        self.timing.settings.startup_timeout_s
                    );
                }
            } else if silent_s >= self.timing.settings.watchdog_s {
                // the twin runs on with neutral valves until the heartbeat returns
                self.trip(t);
                break inputs;
            }
            polls += 1;
            if polls > 20 {
                std::thread::sleep(Duration::from_micros(200));
            }
        };
        // a command the valves cannot take is refused whole, as iceoryx2's are
        if inputs
            .valves
            .iter()
            .all(|v| v.is_finite() && (-1.0..=1.0).contains(v))
        {
            self.current = std::array::from_fn(|k| {
                if inputs.enables[k] {
                    inputs.valves[k]
                } else {
                    0.0
                }
            });
        } else {
            tracing::warn!(
                "{}: a valve command outside [-1, 1] or not finite at t = {t} s; the last valid commands stay",
                self.timing.protocol
            );
        }
        if let Some(f) = inputs.forces {
            if f.iter()
                .all(|v| v.is_finite() && v.abs() <= MAX_PLANT_FORCE)
            {
                self.forces = f;
            } else {
                self.rejected += 1;
                tracing::warn!(
                    "{}: forces {f:?} at t = {t} s are not finite or beyond {MAX_PLANT_FORCE:e}; the last valid forces stay",
                    self.timing.protocol
                );
            }
        }
        self.cycles += 1;
        // a changed tool-point request goes to the controller, checked as the
        // iceoryx2 service's messages are
        if let Some(m) = inputs.tool
            && !self.tripped
            && self.tool_point_read != Some(m)
        {
            self.tool_point_read = Some(m);
            match super::validate_tool_point(&m, self.timing.settings.tool_point) {
                Ok(()) => self.tool_point_new = Some(m),
                Err(e) => {
                    self.rejected += 1;
                    tracing::warn!(
                        "{}: the tool-point request at t = {t} s: {e}; the controller keeps what it had",
                        self.timing.protocol
                    );
                }
            }
        }
        // the exchange's cost: the state's write and the read that took the
        // commands (not the wait for the PLC's cycle before it)
        self.exchange_us
            .push(std::mem::take(&mut self.write_us).saturating_add(read_us));
        Ok(())
    }

    /// The heartbeat last seen to move (`None` before).
    pub fn heartbeat(&self) -> Option<u32> {
        self.heartbeat
    }

    /// The commands in force (neutral while the watchdog is tripped).
    pub fn in_force(&self) -> [f64; VALVES] {
        if self.tripped {
            [0.0; VALVES]
        } else {
            self.current
        }
    }

    /// The drives' forces read last (forces mode).
    pub fn forces(&self) -> [f64; VALVES] {
        self.forces
    }

    /// What the tool-point controller is to do, if anything new.
    pub fn take_tool_point(&mut self) -> Option<crate::control::Remote> {
        if std::mem::take(&mut self.tool_point_freeze) {
            return Some(crate::control::Remote::Freeze);
        }
        self.tool_point_new.take().map(|m| super::remote(&m))
    }

    /// Requests refused so far (tool points, forces).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// `PROTOCOL PEER: N cycles of K step(s); exchange (WHAT) p50 …, p99 …, max … µs; watchdog tripped …`.
    pub fn report(&self, cycle_steps: u64, exchange: &str) -> String {
        let [p50, p99, _, max] = super::control::percentiles_us(&self.exchange_us);
        format!(
            "{} {}: {} cycles of {} step(s); exchange ({exchange}) p50 {p50} µs, p99 {p99} µs, max {max} µs; watchdog tripped {} time(s)",
            self.timing.protocol,
            crate::output::escape(&self.timing.peer),
            self.cycles,
            cycle_steps,
            self.trips
        )
    }
}
