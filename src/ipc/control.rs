//! External control of a running twin: subscribes to the command service,
//! validates every message, runs the watchdog, publishes state and events, and
//! paces the loop (batch, real time, or lockstep with the controller).
//!
//! Wall-clock time enters only here, and only in real-time mode and in the
//! lockstep wait; batch and lockstep results depend on the messages alone.

use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use iceoryx2::prelude::*;

use super::{
    CommandMsg, EventMsg, LAYOUT_VERSION, StateMsg, ToolPointMsg, ToolPointSupport, VALVES, event,
    validate, validate_tool_point,
};

type Sub<T> = iceoryx2::port::subscriber::Subscriber<ipc::Service, T, ()>;
type Pub<T> = iceoryx2::port::publisher::Publisher<ipc::Service, T, ()>;

/// How the loop is paced against the outside world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// As fast as possible; the watchdog counts simulated time.
    Batch,
    /// Each step at its wall-clock time; the watchdog counts wall time.
    Realtime,
    /// The twin advances `steps` steps per command message.
    Lockstep,
}

/// Lockstep: the most commands waiting for their steps (each in force for at
/// least one step: ≥ 4 s ahead at the 1 ms step); more are rejected (code 8).
pub const MAX_PENDING: usize = 4096;

/// Settings of external control.
#[derive(Debug, Clone)]
pub struct ControlConfig {
    /// Instance name in the service names.
    pub instance: String,
    /// Pacing.
    pub pacing: Pacing,
    /// Watchdog time [s].
    pub watchdog_s: f64,
    /// Publish the state every this many mechanics steps (≥ 1).
    pub state_every: u64,
    /// Mechanics step [s].
    pub dt_s: f64,
    /// Lockstep: how long the twin waits for the controller's first valid
    /// command before it gives up [s]. Nothing advances before it.
    pub startup_timeout_s: f64,
    /// Real time: run the sim and hydraulic threads under SCHED_FIFO at this
    /// priority (1–99); needs CAP_SYS_NICE or an rtprio limit.
    pub rt_priority: Option<u8>,
    /// Real time: pin the sim thread to this CPU (the hydraulic task keeps the
    /// others, so the two never wait for one core).
    pub pin_cpu: Option<usize>,
    /// What the scene offers tool-point messages (set from the model).
    pub tool_point: ToolPointSupport,
    /// The run's interrupt flag (SIGINT, SIGTERM): the lockstep waits for
    /// the controller end when it is set.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl ControlConfig {
    fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
    }
}

/// Step-time statistics of a real-time run.
#[derive(Debug, Clone, Default)]
pub struct LatencyStats {
    /// Per step: wall time from its due time to its end [µs].
    pub step_latency_us: Vec<u32>,
    /// Steps that ended after the next one was due.
    pub overruns: u64,
}

impl LatencyStats {
    /// p50, p99, p99.9 and max [µs].
    pub fn percentiles_us(&self) -> [u32; 4] {
        percentiles_us(&self.step_latency_us)
    }
}

/// p50, p99, p99.9 and max of wall times [µs] (0 for none).
pub fn percentiles_us(times_us: &[u32]) -> [u32; 4] {
    let mut v = times_us.to_vec();
    v.sort_unstable();
    let at = |q: f64| {
        v.get(((v.len().max(1) - 1) as f64 * q).round() as usize)
            .copied()
            .unwrap_or(0)
    };
    [at(0.5), at(0.99), at(0.999), v.last().copied().unwrap_or(0)]
}

/// Real-time pacing of a twin driven from outside (the iceoryx2 services, a
/// PLC over ADS): each step ends at its wall-clock due time, and how late it
/// ended is recorded.
#[derive(Debug, Clone, Default)]
pub struct Pacer {
    start: Option<Instant>,
    dt_s: f64,
    pin_cpu: Option<usize>,
    /// Real-time statistics.
    pub latency: LatencyStats,
    /// What the real-time set-up got (scheduling class, pinning), for the report.
    pub realtime_setup: Vec<String>,
}

impl Pacer {
    /// A pacer for steps of `dt_s`, the calling thread put under SCHED_FIFO at
    /// `rt_priority` now (before the hydraulic task is spawned: it inherits
    /// the class) and pinned to `pin_cpu` at the first step.
    pub fn new(dt_s: f64, rt_priority: Option<u8>, pin_cpu: Option<usize>) -> Self {
        Self {
            start: None,
            dt_s,
            pin_cpu,
            latency: LatencyStats::default(),
            realtime_setup: rt_priority.map(set_fifo).into_iter().collect(),
        }
    }

    /// Waits for the end time of step `step` and records how late it finished.
    pub fn pace(&mut self, step: u64) {
        if self.start.is_none()
            && let Some(cpu) = self.pin_cpu
        {
            // pinned after the hydraulic task started, so it keeps the other CPUs
            self.realtime_setup.push(pin_to(cpu));
        }
        let start = *self.start.get_or_insert_with(Instant::now);
        let due = start + Duration::from_secs_f64((step + 1) as f64 * self.dt_s);
        let now = Instant::now();
        let begin = due - Duration::from_secs_f64(self.dt_s);
        let late_us = now
            .saturating_duration_since(begin)
            .as_micros()
            .min(u128::from(u32::MAX)) as u32;
        self.latency.step_latency_us.push(late_us);
        if now > due {
            self.latency.overruns += 1;
        } else {
            // sleep most of the way, spin the rest
            let left = due - now;
            if left > Duration::from_micros(300) {
                std::thread::sleep(left - Duration::from_micros(200));
            }
            while Instant::now() < due {
                std::hint::spin_loop();
            }
        }
    }
}

/// How long a lockstep twin spins for its controller's next command before it
/// sleeps between looks: longer than a controller's usual turnaround, short
/// enough that a slow controller does not cost a core.
const LOCKSTEP_SPIN: Duration = Duration::from_micros(300);

/// Real-time scheduling is Linux's SCHED_FIFO; elsewhere (a Windows FMU's
/// library) the twin runs with normal scheduling.
#[cfg(not(target_os = "linux"))]
fn set_fifo(priority: u8) -> String {
    format!("normal scheduling (priority {priority}: SCHED_FIFO is Linux's)")
}

/// Puts the calling thread under SCHED_FIFO at `priority`; says what it got.
#[cfg(target_os = "linux")]
fn set_fifo(priority: u8) -> String {
    use thread_priority::{
        RealtimeThreadSchedulePolicy, ThreadPriority, ThreadPriorityValue, ThreadSchedulePolicy,
        set_thread_priority_and_policy, thread_native_id,
    };
    let value = match ThreadPriorityValue::try_from(priority.clamp(1, 99)) {
        Ok(v) => v,
        Err(e) => return format!("normal scheduling (priority {priority}: {e})"),
    };
    match set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    ) {
        Ok(()) => format!("SCHED_FIFO priority {priority}"),
        Err(e) => {
            tracing::warn!(
                "real time: SCHED_FIFO {priority} was refused ({e:?}); running with normal scheduling (needs CAP_SYS_NICE or `ulimit -r`)"
            );
            format!("normal scheduling (SCHED_FIFO refused: {e:?})")
        }
    }
}

/// Pins the calling thread to CPU `cpu`; says what it got.
fn pin_to(cpu: usize) -> String {
    if crate::hydraulics::task::pin_current(cpu) {
        format!("sim thread pinned to CPU {cpu}")
    } else {
        tracing::warn!("real time: cannot pin to CPU {cpu}; not pinned");
        format!("not pinned (CPU {cpu} unavailable)")
    }
}

/// The twin's end of external control.
pub struct ExternalControl {
    _node: Node<ipc::Service>,
    /// Held while this twin serves the instance (one twin per instance).
    _instance_lock: std::fs::File,
    commands: Sub<CommandMsg>,
    tool_points: Sub<ToolPointMsg>,
    state: Pub<StateMsg>,
    events: Pub<EventMsg>,
    config: ControlConfig,
    current: Option<CommandMsg>,
    last_valid_sim_s: f64,
    last_valid_wall: Instant,
    tripped: bool,
    rejected: u64,
    lockstep_budget: u64,
    pending: std::collections::VecDeque<CommandMsg>,
    /// The newest valid tool-point message not yet given to the controller.
    tool_point_new: Option<ToolPointMsg>,
    /// A tool-point target is in force (messages have come and not timed out).
    tool_point_active: bool,
    /// The tool-point watchdog has tripped and the controller is to freeze.
    tool_point_freeze: bool,
    tool_point_last_sim_s: f64,
    tool_point_last_wall: Instant,
    /// Real-time pacing and its statistics.
    pacer: Pacer,
}

impl ExternalControl {
    /// Opens (or creates) the instance's services. A second twin on an
    /// instance another live twin serves is refused (a lock file the OS
    /// releases when its holder dies, so a crashed twin leaves nothing stale).
    pub fn open(config: ControlConfig) -> Result<Self> {
        super::validate_instance(&config.instance).map_err(|e| anyhow!(e))?;
        // the node first: it makes iceoryx2's root folder, where the lock
        // lives beside the services it guards (not in $TMPDIR, which differs
        // between users and shells while the services do not)
        let node = super::ports::node()?;
        let lock_path =
            super::ports::root_dir().join(format!("cranetwin-instance-{}.lock", config.instance));
        let lock = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .with_context(|| format!("cannot open the instance lock {}", lock_path.display()))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(anyhow!(
                    "another twin is already running as instance `{}`; stop it or choose another --instance",
                    config.instance
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(anyhow!(
                    "cannot lock the instance `{}` ({}): {e}",
                    config.instance,
                    lock_path.display()
                ));
            }
        }
        let pacer = if config.pacing == Pacing::Realtime {
            Pacer::new(config.dt_s, config.rt_priority, config.pin_cpu)
        } else {
            Pacer::new(config.dt_s, None, None)
        };
        let commands = super::ports::open::<CommandMsg>(&node, &config.instance, "commands")?
            .subscriber_builder()
            .create()
            .map_err(|e| anyhow!("cannot subscribe to commands: {e:?}"))?;
        let tool_points = super::ports::open::<ToolPointMsg>(&node, &config.instance, "toolpoint")?
            .subscriber_builder()
            .create()
            .map_err(|e| anyhow!("cannot subscribe to tool-point targets: {e:?}"))?;
        let state = super::ports::open::<StateMsg>(&node, &config.instance, "state")?
            .publisher_builder()
            .create()
            .map_err(|e| anyhow!("cannot publish state: {e:?}"))?;
        let events = super::ports::open::<EventMsg>(&node, &config.instance, "events")?
            .publisher_builder()
            .create()
            .map_err(|e| anyhow!("cannot publish events: {e:?}"))?;
        Ok(Self {
            _node: node,
            _instance_lock: lock,
            commands,
            tool_points,
            state,
            events,
            config,
            current: None,
            last_valid_sim_s: 0.0,
            last_valid_wall: Instant::now(),
            tripped: false,
            rejected: 0,
            lockstep_budget: 0,
            pending: std::collections::VecDeque::new(),
            tool_point_new: None,
            tool_point_active: false,
            tool_point_freeze: false,
            tool_point_last_sim_s: 0.0,
            tool_point_last_wall: Instant::now(),
            pacer,
        })
    }

    fn event(&self, kind: u32, step: u64, t: f64, value: f64) {
        let msg = EventMsg {
            layout_version: LAYOUT_VERSION,
            kind,
            step,
            sim_time_s: t,
            value,
        };
        // an event nobody reads is not an error of the twin
        if let Ok(s) = self.events.loan_uninit() {
            let _ = s.write_payload(msg).send();
        }
    }

    /// Takes every waiting command; returns whether a valid one arrived.
    fn drain(&mut self, step: u64, t: f64) -> Result<bool> {
        let mut fresh = false;
        while let Some(sample) = self
            .commands
            .receive()
            .map_err(|e| anyhow!("command receive failed: {e:?}"))?
        {
            let cmd = *sample;
            match validate(&cmd) {
                Ok(()) => {
                    fresh = true;
                    if self.config.pacing == Pacing::Lockstep {
                        // commands queue up and each is in force for its own steps; a
                        // repeated sequence number (a resend) only refreshes the watchdog
                        let last = self
                            .pending
                            .back()
                            .or(self.current.as_ref())
                            .map(|c| c.sequence);
                        if last != Some(cmd.sequence) {
                            if self.pending.len() < MAX_PENDING {
                                self.pending.push_back(cmd);
                            } else {
                                // bounded: a flood costs a counter, not memory
                                let why = crate::ipc::Rejection::QueueFull(MAX_PENDING);
                                self.rejected += 1;
                                if self.rejected.is_power_of_two() {
                                    tracing::warn!(
                                        "rejected command {}: {why} ({} rejected so far)",
                                        cmd.sequence,
                                        self.rejected
                                    );
                                }
                                self.event(event::COMMAND_REJECTED, step, t, why.code());
                            }
                        }
                    } else {
                        self.current = Some(cmd);
                    }
                }
                Err(why) => {
                    self.rejected += 1;
                    tracing::warn!("rejected command {}: {why}", cmd.sequence);
                    self.event(event::COMMAND_REJECTED, step, t, why.code());
                }
            }
        }
        Ok(fresh)
    }

    /// Takes the waiting tool-point messages (after the step's valve command,
    /// so in lockstep the messages sent before that command are in) and runs
    /// their watchdog.
    fn drain_tool_points(&mut self, step: u64, t: f64) -> Result<()> {
        let mut fresh = false;
        while let Some(sample) = self
            .tool_points
            .receive()
            .map_err(|e| anyhow!("tool-point receive failed: {e:?}"))?
        {
            let m = *sample;
            match validate_tool_point(&m, self.config.tool_point) {
                Ok(()) => {
                    fresh = true;
                    self.tool_point_new = Some(m);
                }
                Err(why) => {
                    self.rejected += 1;
                    tracing::warn!("rejected tool-point message {}: {why}", m.sequence);
                    self.event(event::COMMAND_REJECTED, step, t, why.code());
                }
            }
        }
        if fresh {
            self.tool_point_active = true;
            self.tool_point_last_sim_s = t;
            self.tool_point_last_wall = Instant::now();
        } else if self.tool_point_active {
            let silent_s = match self.config.pacing {
                Pacing::Batch => t - self.tool_point_last_sim_s,
                Pacing::Realtime | Pacing::Lockstep => {
                    self.tool_point_last_wall.elapsed().as_secs_f64()
                }
            };
            if silent_s >= self.config.watchdog_s {
                self.tool_point_active = false;
                self.tool_point_freeze = true;
                tracing::warn!(
                    "tool-point watchdog: no target for {silent_s:.3} s at t = {t} s; the target stops"
                );
                self.event(event::TOOL_POINT_WATCHDOG_TRIPPED, step, t, silent_s);
            }
        }
        Ok(())
    }
}

impl super::Link for ExternalControl {
    /// The valve commands for the step starting at `t` (main, knuckle, slew),
    /// neutral while the watchdog is tripped. In lockstep mode it waits for the
    /// controller's next message (at most the watchdog time).
    fn commands(&mut self, step: u64, t: f64) -> Result<[f64; VALVES]> {
        let mut fresh = self.drain(step, t)?;
        if self.config.pacing == Pacing::Lockstep && self.current.is_none() {
            // nothing advances before the controller's first valid command, so
            // results never depend on when it started; the watchdog starts then
            let wait_from = Instant::now();
            let mut polls = 0u32;
            while self.pending.is_empty() {
                if self.config.interrupted() {
                    bail!("interrupted while waiting for the controller's first command");
                }
                if wait_from.elapsed().as_secs_f64() > self.config.startup_timeout_s {
                    return Err(anyhow!(
                        "lockstep: no valid command from a controller on instance `{}` within {} s of the start (--startup-timeout-s)",
                        self.config.instance,
                        self.config.startup_timeout_s
                    ));
                }
                polls += 1;
                if polls < 200 {
                    std::hint::spin_loop();
                } else {
                    std::thread::sleep(Duration::from_micros(200));
                }
                fresh |= self.drain(step, t)?;
            }
            self.last_valid_wall = Instant::now();
        }
        if self.config.pacing == Pacing::Lockstep && self.lockstep_budget == 0 {
            // wait for the controller, unless the watchdog has tripped: then the twin
            // runs on with neutral valves until commands return
            let wait_from = Instant::now();

            while !self.tripped
                && self.pending.is_empty()
                && wait_from.elapsed().as_secs_f64() < self.config.watchdog_s
            {
                if self.config.interrupted() {
                    bail!("interrupted while waiting for the controller");
                }
                // spin for a while (a fast controller answers within a step's
                // time; a sleep costs ~50 µs of timer slack), then sleep in short
                // naps so the controller gets the core on small machines
                if wait_from.elapsed() < LOCKSTEP_SPIN {
                    std::hint::spin_loop();
                } else {
                    std::thread::sleep(Duration::from_micros(20));
                }
                fresh |= self.drain(step, t)?;
            }
            // the next queued command takes over when the last one's steps are done
            if let Some(next) = self.pending.pop_front() {
                self.lockstep_budget = u64::from(next.steps.max(1));
                self.current = Some(next);
                fresh = true;
            }
        }
        if fresh {
            self.last_valid_sim_s = t;
            self.last_valid_wall = Instant::now();
        }
        let silent_s = match self.config.pacing {
            Pacing::Batch => t - self.last_valid_sim_s,
            Pacing::Realtime | Pacing::Lockstep => self.last_valid_wall.elapsed().as_secs_f64(),
        };
        if !fresh && silent_s >= self.config.watchdog_s && !self.tripped {
            self.tripped = true;
            tracing::warn!(
                "watchdog: no valid command for {silent_s:.3} s at t = {t} s; valves neutral"
            );
            self.event(event::WATCHDOG_TRIPPED, step, t, silent_s);
        } else if fresh && self.tripped {
            self.tripped = false;
            tracing::info!("watchdog cleared at t = {t} s");
            self.event(event::WATCHDOG_CLEARED, step, t, 0.0);
        }
        self.lockstep_budget = self.lockstep_budget.saturating_sub(1);
        self.drain_tool_points(step, t)?;
        match (&self.current, self.tripped) {
            (Some(c), false) => Ok(c
                .valves
                .map(|v| if v.enabled == 1 { v.command } else { 0.0 })),
            _ => Ok([0.0; VALVES]),
        }
    }

    /// What the tool-point controller is to do this step, if anything new.
    fn take_tool_point(&mut self) -> Option<crate::control::Remote> {
        use crate::control::Remote;
        if std::mem::take(&mut self.tool_point_freeze) {
            return Some(Remote::Freeze);
        }
        self.tool_point_new.take().map(|m| super::remote(&m))
    }

    /// The commands in force, without taking or waiting for new ones (the last
    /// row of a run, which starts no step).
    fn in_force(&self) -> [f64; VALVES] {
        match (&self.current, self.tripped) {
            (Some(c), false) => c
                .valves
                .map(|v| if v.enabled == 1 { v.command } else { 0.0 }),
            _ => [0.0; VALVES],
        }
    }

    /// Publishes the state of step `step` when it is due.
    fn publish_state(&mut self, mut msg: StateMsg) -> Result<()> {
        if !msg.step.is_multiple_of(self.config.state_every.max(1)) {
            return Ok(());
        }
        msg.layout_version = LAYOUT_VERSION;
        msg.watchdog_tripped = u32::from(self.tripped);
        msg.rejected_commands = self.rejected;
        if let Some(c) = &self.current {
            msg.command_sequence = c.sequence;
            msg.command_sender_time_ns = c.sender_time_ns;
        }
        let sample = self
            .state
            .loan_uninit()
            .map_err(|e| anyhow!("state loan failed: {e:?}"))?;
        sample
            .write_payload(msg)
            .send()
            .map_err(|e| anyhow!("state send failed: {e:?}"))
            .context("publishing state")?;
        Ok(())
    }

    /// Real-time pacing after step `step` has been computed: waits for its end
    /// time and records how late the step finished.
    fn pace(&mut self, step: u64) {
        if self.config.pacing == Pacing::Realtime {
            self.pacer.pace(step);
        }
    }

    /// True when the run is paced to the wall clock.
    fn is_realtime(&self) -> bool {
        self.config.pacing == Pacing::Realtime
    }

    /// Commands rejected so far.
    fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Reports a stop on error to the controller.
    fn report_error(&self, step: u64, t: f64) {
        self.event(event::ERROR, step, t, 0.0);
    }

    /// Reports a landing with its approach speed normal to the deck [m/s].
    fn report_landing(&self, step: u64, t: f64, normal_speed_m_s: f64) {
        self.event(event::LANDING, step, t, normal_speed_m_s);
    }

    /// Reports an impact with its approach speed along the contact's normal [m/s].
    fn report_impact(&self, step: u64, t: f64, speed_m_s: f64) {
        self.event(event::IMPACT, step, t, speed_m_s);
    }

    fn pacer(&self) -> &Pacer {
        &self.pacer
    }
}
