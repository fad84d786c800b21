//! The hydraulic task: a named thread that computes every hydraulic unit's
//! step and exchanges with the mechanics in lockstep over iceoryx2
//! publish-subscribe. Each mechanics step the sim publishes a [`KinematicsMsg`]
//! (step index; per unit its command, stroke, rate and hydraulic state at the
//! start of the step); the task advances each unit by its substeps and
//! publishes a [`ForcesMsg`] for the same step index with the mean force and
//! the state at the end of the step. The task keeps no state between steps, so
//! the twin's state is one value on the sim's side (snapshots, reset) and the
//! results depend only on the messages, never on scheduling.
//!
//! Waiting is bounded: a spin of a few tens of microseconds, then the thread
//! parks until the peer that publishes to it unparks it; the task's liveness is
//! checked between parks, so a dead or silent task becomes an error naming the
//! step, never a hang, and a waiting thread costs no CPU.

use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;

use super::{
    ActuatorParams, ActuatorSample, ActuatorState, HpuParams, Integrator, actuator_rates,
    advance_actuator, friction_n, store_state, substep_actuator,
};

/// Most hydraulic units one task serves.
pub const MAX_UNITS: usize = 8;

/// One unit's input for a mechanics step.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct UnitInput {
    /// Valve command u_cmd in [−1, 1].
    pub command: f64,
    /// Stroke [m] (motor: king slew angle [rad]) at the start of the step.
    pub position: f64,
    /// Stroke rate [m/s] (motor: king slew rate [rad/s]).
    pub velocity: f64,
    /// Hydraulic state `[y, ẏ, p_A, p_B]` at the start of the step.
    pub state: [f64; 4],
}

/// Sim → task: the mechanics state at the start of step `step`.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct KinematicsMsg {
    /// Mechanics step index this message belongs to.
    pub step: u64,
    /// What the task is asked to do: [`OP_STEP`], [`OP_SHUTDOWN`] or [`OP_FAULT`].
    pub op: u32,
    /// Units in use.
    pub unit_count: u32,
    /// Supply-line pressure at the start of the step [Pa] (the pump's state;
    /// the ideal supply ignores it).
    pub supply_pressure_pa: f64,
    /// Per-unit inputs.
    pub units: [UnitInput; MAX_UNITS],
}

/// [`KinematicsMsg::op`]: advance the units one mechanics step.
pub const OP_STEP: u32 = 0;
/// [`KinematicsMsg::op`]: end the task.
pub const OP_SHUTDOWN: u32 = 1;
/// [`KinematicsMsg::op`]: make the task fail (panic) mid-step, for tests of
/// the link's failure handling.
pub const OP_FAULT: u32 = 2;

/// One unit's result for a mechanics step.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct UnitOutput {
    /// Force [N] (motor: torque at the king [N·m]) averaged over the step.
    pub mean_force: f64,
    /// Metering opening at the start of the step [-].
    pub opening: f64,
    /// Chamber/line A pressure at the start of the step [Pa].
    pub pressure_a_pa: f64,
    /// Chamber/line B pressure at the start of the step [Pa].
    pub pressure_b_pa: f64,
    /// Flow into A at the start of the step [m³/s].
    pub flow_a_m3_s: f64,
    /// Flow out of B at the start of the step [m³/s].
    pub flow_b_m3_s: f64,
    /// Force at the start of the step [N or N·m].
    pub force: f64,
    /// Net relief/check-valve outflow of A at the start of the step [m³/s].
    pub relief_a_m3_s: f64,
    /// The same for B [m³/s].
    pub relief_b_m3_s: f64,
    /// Flow drawn from the supply by one of the unit's valves at the start of the step [m³/s].
    pub supply_draw_m3_s: f64,
    /// Hydraulic state `[y, ẏ, p_A, p_B]` at the end of the step.
    pub state: [f64; 4],
}

impl UnitOutput {
    /// The output of a step: its start-of-step sample, mean force and end state.
    pub fn new(sample: &ActuatorSample, mean_force: f64, state: [f64; 4]) -> Self {
        Self {
            mean_force,
            opening: sample.opening,
            pressure_a_pa: sample.pressure_a_pa,
            pressure_b_pa: sample.pressure_b_pa,
            flow_a_m3_s: sample.flow_a_m3_s,
            flow_b_m3_s: sample.flow_b_m3_s,
            force: sample.force,
            relief_a_m3_s: sample.relief_a_m3_s,
            relief_b_m3_s: sample.relief_b_m3_s,
            supply_draw_m3_s: sample.supply_draw_m3_s,
            state,
        }
    }

    /// The start-of-step sample.
    pub fn sample(&self) -> ActuatorSample {
        ActuatorSample {
            opening: self.opening,
            pressure_a_pa: self.pressure_a_pa,
            pressure_b_pa: self.pressure_b_pa,
            flow_a_m3_s: self.flow_a_m3_s,
            flow_b_m3_s: self.flow_b_m3_s,
            force: self.force,
            relief_a_m3_s: self.relief_a_m3_s,
            relief_b_m3_s: self.relief_b_m3_s,
            supply_draw_m3_s: self.supply_draw_m3_s,
        }
    }
}

/// The supply line over a step: its state and what flowed, at the start of the
/// step (like every unit's sample), and its pressure at the end.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct SupplyOutput {
    /// Supply pressure at the start of the step [Pa].
    pub pressure_pa: f64,
    /// Pump flow at the start of the step [m³/s] (ideal supply: what the units draw).
    pub pump_flow_m3_s: f64,
    /// Flow all units' valves draw at the start of the step [m³/s].
    pub demand_m3_s: f64,
    /// Main relief flow at the start of the step [m³/s].
    pub relief_m3_s: f64,
    /// Supply pressure at the end of the step [Pa] (the next step's state).
    pub end_pressure_pa: f64,
}

/// One unit of the task: its parameters and how many identical valves and
/// actuators it stands for (they all draw on the supply).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskUnit {
    /// Hydraulic parameters.
    pub params: ActuatorParams,
    /// Identical units it computes for.
    pub count: u32,
}

/// Task → sim: the forces for step `step`.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct ForcesMsg {
    /// Mechanics step index this answers.
    pub step: u64,
    /// 0 ok; 1 the task saw an out-of-order step and stopped.
    pub status: u32,
    /// Units in use.
    pub unit_count: u32,
    /// The supply line.
    pub supply: SupplyOutput,
    /// Per-unit results.
    pub units: [UnitOutput; MAX_UNITS],
}

/// Fixed settings of the task.
#[derive(Debug, Clone, Copy)]
pub struct TaskConfig {
    /// The power unit.
    pub hpu: HpuParams,
    /// The scheme.
    pub integrator: Integrator,
    /// Hydraulic step [s].
    pub dt_s: f64,
    /// Hydraulic steps per mechanics step.
    pub substeps: u32,
}

/// Errors of the lockstep link.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// iceoryx2 refused something.
    #[error("hydraulic task link: {0}")]
    Ipc(String),
    /// More units than a message holds.
    #[error("{0} hydraulic units exceed the task's limit of {MAX_UNITS}")]
    TooManyUnits(usize),
    /// The task answered for another step or stopped.
    #[error(
        "hydraulic task answered step {got} with status {status} while step {expected} was expected"
    )]
    OutOfStep {
        /// Expected step.
        expected: u64,
        /// Step in the answer.
        got: u64,
        /// Status in the answer.
        status: u32,
    },
    /// The task thread ended.
    #[error("the hydraulic task stopped during step {step}: {why}")]
    TaskGone {
        /// The step being exchanged.
        step: u64,
        /// Its panic message, or that it ended.
        why: String,
    },
    /// The task did not answer in time.
    #[error("the hydraulic task did not answer step {step} within {timeout_s} s")]
    Timeout {
        /// The step being exchanged.
        step: u64,
        /// The limit [s].
        timeout_s: f64,
    },
}

/// How long the sim waits for the task's answer to one step before giving up.
/// A step takes microseconds; this only catches a task that is stuck.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(5);

fn ipc<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> LinkError {
    move |e| LinkError::Ipc(format!("{what}: {e:?}"))
}

static LINK_COUNTER: AtomicU64 = AtomicU64::new(0);

type Pub<T> = iceoryx2::port::publisher::Publisher<local_threadsafe::Service, T, ()>;
type Sub<T> = iceoryx2::port::subscriber::Subscriber<local_threadsafe::Service, T, ()>;

/// The sim's end of the lockstep link; owns the task thread (joined on drop).
pub struct HydraulicLink {
    _node: Node<local_threadsafe::Service>,
    to_task: Pub<KinematicsMsg>,
    from_task: Sub<ForcesMsg>,
    thread: Option<JoinHandle<()>>,
    unit_count: usize,
    /// Woken by the task when it has answered: the thread exchanging.
    sim_wake: Wake,
    /// How long the sim spins for an answer before parking.
    sim_spin: Waiting,
    /// The CPU both threads are pinned to (shared-core placement).
    cpu: Option<usize>,
}

/// The message of a finished thread's panic, or that it simply ended.
fn end_reason(thread: Option<JoinHandle<()>>) -> String {
    match thread.map(JoinHandle::join) {
        Some(Err(payload)) => payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .map_or("it panicked".into(), |m| format!("it panicked: {m}")),
        _ => "its thread ended".into(),
    }
}

fn open_services(
    node: &Node<local_threadsafe::Service>,
    id: u64,
) -> Result<(PortFactoryPs<KinematicsMsg>, PortFactoryPs<ForcesMsg>), LinkError> {
    let name = |topic: &str| -> Result<ServiceName, LinkError> {
        format!("cranetwin/hydraulics/{id}/{topic}")
            .as_str()
            .try_into()
            .map_err(ipc("service name"))
    };
    let kin = node
        .service_builder(&name("kinematics")?)
        .publish_subscribe::<KinematicsMsg>()
        .subscriber_max_buffer_size(4)
        .history_size(0)
        .open_or_create()
        .map_err(ipc("kinematics service"))?;
    let forces = node
        .service_builder(&name("forces")?)
        .publish_subscribe::<ForcesMsg>()
        .subscriber_max_buffer_size(4)
        .history_size(0)
        .open_or_create()
        .map_err(ipc("forces service"))?;
    Ok((kin, forces))
}

type PortFactoryPs<T> = iceoryx2::service::port_factory::publish_subscribe::PortFactory<
    local_threadsafe::Service,
    T,
    (),
>;

/// Why a wait ended without a sample.
enum WaitEnd {
    /// `give_up` said so (the peer is gone).
    GaveUp,
    /// The deadline passed.
    TimedOut,
}

/// Waits for the next sample: spins for at most `spin` (an answer that comes
/// within microseconds is taken without a context switch), then parks the
/// thread until its peer unparks it after publishing ([`Wake`]), so a long wait
/// (a paused viewer, a second run on the same cores) costs no CPU. `give_up`
/// is asked between parks; `timeout` bounds the whole wait.
fn receive_waiting<T: std::fmt::Debug + Copy + ZeroCopySend>(
    sub: &Sub<T>,
    wait: Waiting,
    timeout: Option<Duration>,
    mut give_up: impl FnMut() -> bool,
) -> Result<Result<T, WaitEnd>, LinkError> {
    let start = Instant::now();
    let mut tries = 0u32;
    let mut yields = 0u32;
    loop {
        if let Some(sample) = sub.receive().map_err(ipc("receive"))? {
            return Ok(Ok(*sample));
        }
        if yields < wait.yields {
            // sharing a core: hand it to the peer, which is runnable there
            yields += 1;
            std::thread::yield_now();
            continue;
        }
        tries = tries.wrapping_add(1);
        // read the clock only every few tries: it costs more than a spin
        if !tries.is_multiple_of(16) || start.elapsed() < wait.spin {
            std::hint::spin_loop();
            continue;
        }
        if give_up() {
            return Ok(Err(WaitEnd::GaveUp));
        }
        let left = match timeout {
            Some(t) => match t.checked_sub(start.elapsed()) {
                Some(left) => left,
                None => return Ok(Err(WaitEnd::TimedOut)),
            },
            None => PARK_AT_MOST,
        };
        std::thread::park_timeout(left.min(PARK_AT_MOST));
    }
}

/// How a thread waits for its peer before it parks.
#[derive(Debug, Clone, Copy)]
struct Waiting {
    /// Spin this long (peers on other cores answer within microseconds).
    spin: Duration,
    /// Yield the CPU this many times (a peer pinned to the same core runs
    /// in between: one context switch per hand-over, no futex wake).
    yields: u32,
}

/// Yields before parking on a shared core: the peer's compute is a few
/// µs, during which the yielding thread is not scheduled (the peer holds the
/// core); a long wait (a paused viewer, a peer that is gone) ends parked.
const SHARED_CORE_YIELDS: u32 = 64;

/// The longest one park lasts before the waiter looks again (liveness checks).
const PARK_AT_MOST: Duration = Duration::from_millis(10);
/// How long the sim spins for the task's answer before parking: the task
/// computes a step in about 10 µs.
const SIM_SPIN: Duration = Duration::from_micros(30);
/// How long the task spins for the next step before parking: the mechanics
/// step takes about 25 µs.
const TASK_SPIN: Duration = Duration::from_micros(40);

/// The CPU the calling thread runs on now (Linux), read from procfs.
fn current_cpu() -> Option<usize> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // fields after the command name (which may hold spaces): field 39 is the CPU
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(36)?.parse().ok()
}

/// Pins the calling thread to `cpu`; false when not possible.
fn pin_current(cpu: usize) -> bool {
    core_affinity::set_for_current(core_affinity::CoreId { id: cpu })
}

/// Links of this process pinned per CPU (`SharedCore`), so runs in threads of
/// one process (sweeps, tests) spread over the CPUs rather than share one.
static PINNED: std::sync::Mutex<Vec<usize>> = std::sync::Mutex::new(Vec::new());

/// Chooses the CPU for a shared-core link: the calling thread's own, unless
/// another link of this process already uses it and a less used one exists.
/// Counted until [`release_cpu`].
fn claim_cpu() -> Option<usize> {
    // the CPUs the process may use, read once before anything of ours is
    // pinned (a pinned thread's own set is just its CPU, and threads inherit it)
    static CPUS: std::sync::OnceLock<Vec<usize>> = std::sync::OnceLock::new();
    let ids = CPUS.get_or_init(|| {
        core_affinity::get_core_ids()
            .unwrap_or_default()
            .into_iter()
            .map(|c| c.id)
            .collect()
    });
    let here = current_cpu().filter(|c| ids.contains(c))?;
    let mut pinned = PINNED.lock().ok()?;
    let max = ids.iter().copied().max()?;
    if pinned.len() <= max {
        pinned.resize(max + 1, 0);
    }
    let least = ids
        .iter()
        .copied()
        .min_by_key(|&c| (pinned[c], c != here))?;
    let cpu = if pinned[here] <= pinned[least] {
        here
    } else {
        least
    };
    pinned[cpu] += 1;
    Some(cpu)
}

/// Gives back a CPU claimed by [`claim_cpu`].
fn release_cpu(cpu: usize) {
    if let Ok(mut pinned) = PINNED.lock()
        && let Some(n) = pinned.get_mut(cpu)
    {
        *n = n.saturating_sub(1);
    }
}

/// How the two threads of a link share the machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// Anywhere: each waits spinning briefly, then parks (the viewer, real time).
    Free,
    /// Both on the CPU the sim runs on when the link starts, handing the core
    /// to each other with no spinning. Lockstep never runs the two at once, so
    /// one core is all a run needs, and runs side by side do not slow each
    /// other (headless and batch runs).
    SharedCore,
}

/// The thread to wake after publishing to it.
#[derive(Clone, Default)]
struct Wake(std::sync::Arc<std::sync::Mutex<Option<std::thread::Thread>>>);

impl Wake {
    fn set(&self, t: std::thread::Thread) {
        if let Ok(mut w) = self.0.lock()
            && w.as_ref().is_none_or(|old| old.id() != t.id())
        {
            *w = Some(t);
        }
    }

    fn wake(&self) {
        if let Ok(w) = self.0.lock()
            && let Some(t) = w.as_ref()
        {
            t.unpark();
        }
    }
}

fn publish<T: std::fmt::Debug + Copy + ZeroCopySend>(
    port: &Pub<T>,
    msg: T,
) -> Result<(), LinkError> {
    let sample = port.loan_uninit().map_err(ipc("loan"))?;
    sample.write_payload(msg).send().map_err(ipc("send"))?;
    Ok(())
}

impl HydraulicLink {
    /// Starts the task thread `hydraulics` for units with these parameters
    /// (in task order) and connects to it, the threads placed freely.
    pub fn start(config: TaskConfig, units: Vec<TaskUnit>) -> Result<Self, LinkError> {
        Self::start_placed(config, units, Placement::Free)
    }

    /// [`HydraulicLink::start`] with a placement of the two threads.
    pub fn start_placed(
        config: TaskConfig,
        units: Vec<TaskUnit>,
        placement: Placement,
    ) -> Result<Self, LinkError> {
        if units.len() > MAX_UNITS {
            return Err(LinkError::TooManyUnits(units.len()));
        }
        let id = LINK_COUNTER.fetch_add(1, Ordering::Relaxed);
        // an explicit default config: no config-file search and no warning about it
        let ipc_config = iceoryx2::config::Config::default();
        let node = NodeBuilder::new()
            .config(&ipc_config)
            .create::<local_threadsafe::Service>()
            .map_err(ipc("node"))?;
        let (kin, forces) = open_services(&node, id)?;
        let from_task = forces
            .subscriber_builder()
            .create()
            .map_err(ipc("subscriber"))?;
        let to_task = kin.publisher_builder().create().map_err(ipc("publisher"))?;
        // the task's ports are made before the thread starts, so no message is lost
        let task_node = NodeBuilder::new()
            .config(&ipc_config)
            .create::<local_threadsafe::Service>()
            .map_err(ipc("task node"))?;
        let (task_kin, task_forces) = open_services(&task_node, id)?;
        let task_in = task_kin
            .subscriber_builder()
            .create()
            .map_err(ipc("task subscriber"))?;
        let task_out = task_forces
            .publisher_builder()
            .create()
            .map_err(ipc("task publisher"))?;
        let unit_count = units.len();
        let sim_wake = Wake::default();
        let task_sim_wake = sim_wake.clone();
        // sharing a core: both threads pinned to the sim's CPU, no spinning
        let shared = match placement {
            Placement::SharedCore => claim_cpu().filter(|&cpu| {
                let pinned = pin_current(cpu);
                if !pinned {
                    release_cpu(cpu);
                }
                pinned
            }),
            Placement::Free => None,
        };
        let (sim_spin, task_spin) = match shared {
            Some(_) => {
                let w = Waiting {
                    spin: Duration::ZERO,
                    yields: SHARED_CORE_YIELDS,
                };
                (w, w)
            }
            None => (
                Waiting {
                    spin: SIM_SPIN,
                    yields: 0,
                },
                Waiting {
                    spin: TASK_SPIN,
                    yields: 0,
                },
            ),
        };
        let thread = std::thread::Builder::new()
            .name("hydraulics".into())
            .spawn(move || {
                let _node = task_node;
                if let Some(cpu) = shared {
                    pin_current(cpu);
                }
                if let Err(e) = task_loop(
                    config,
                    units,
                    &task_in,
                    &task_out,
                    &task_sim_wake,
                    task_spin,
                ) {
                    tracing::error!("{e}");
                }
            })
            .map_err(|e| LinkError::Ipc(format!("spawn: {e}")))?;
        Ok(Self {
            _node: node,
            to_task,
            from_task,
            thread: Some(thread),
            unit_count,
            sim_wake,
            sim_spin,
            cpu: shared,
        })
    }

    /// One lockstep exchange: sends the state at the start of `step`, waits for
    /// the task's forces for that step.
    pub fn exchange(
        &mut self,
        step: u64,
        inputs: &[UnitInput],
        supply_pressure_pa: f64,
    ) -> Result<ForcesMsg, LinkError> {
        self.exchange_op(step, inputs, supply_pressure_pa, OP_STEP)
    }

    /// Makes the task fail mid-step (it panics), as a dead PLC task would: the
    /// exchange of `step` then returns [`LinkError::TaskGone`]. For tests.
    #[doc(hidden)]
    pub fn exchange_with_fault(
        &mut self,
        step: u64,
        inputs: &[UnitInput],
    ) -> Result<ForcesMsg, LinkError> {
        self.exchange_op(step, inputs, 0.0, OP_FAULT)
    }

    fn wake_task(&self) {
        if let Some(t) = &self.thread {
            t.thread().unpark();
        }
    }

    fn exchange_op(
        &mut self,
        step: u64,
        inputs: &[UnitInput],
        supply_pressure_pa: f64,
        op: u32,
    ) -> Result<ForcesMsg, LinkError> {
        let gone = |thread: &mut Option<JoinHandle<()>>| LinkError::TaskGone {
            step,
            why: end_reason(thread.take()),
        };
        if self.thread.as_ref().is_none_or(|t| t.is_finished()) {
            return Err(gone(&mut self.thread));
        }
        let mut msg = KinematicsMsg {
            step,
            op,
            unit_count: self.unit_count as u32,
            supply_pressure_pa,
            units: [UnitInput::default(); MAX_UNITS],
        };
        msg.units[..inputs.len()].copy_from_slice(inputs);
        self.sim_wake.set(std::thread::current());
        publish(&self.to_task, msg)?;
        self.wake_task();
        let thread = &self.thread;
        let answer =
            match receive_waiting(&self.from_task, self.sim_spin, Some(ANSWER_TIMEOUT), || {
                thread.as_ref().is_none_or(|t| t.is_finished())
            })? {
                Ok(a) => a,
                // the task may have answered just before it ended
                Err(WaitEnd::GaveUp) => match self.from_task.receive().map_err(ipc("receive"))? {
                    Some(sample) => *sample,
                    None => return Err(gone(&mut self.thread)),
                },
                Err(WaitEnd::TimedOut) => {
                    return Err(LinkError::Timeout {
                        step,
                        timeout_s: ANSWER_TIMEOUT.as_secs_f64(),
                    });
                }
            };
        if answer.step != step || answer.status != 0 {
            return Err(LinkError::OutOfStep {
                expected: step,
                got: answer.step,
                status: answer.status,
            });
        }
        Ok(answer)
    }
}

impl Drop for HydraulicLink {
    fn drop(&mut self) {
        let msg = KinematicsMsg {
            op: OP_SHUTDOWN,
            ..KinematicsMsg::default()
        };
        // a task that already ended is joined too; one that cannot be told to
        // stop is left detached rather than waited on forever
        let told = publish(&self.to_task, msg).is_ok();
        self.wake_task();
        if let Some(t) = self.thread.take()
            && (told || t.is_finished())
        {
            let _ = t.join();
        }
        if let Some(cpu) = self.cpu.take() {
            release_cpu(cpu);
        }
    }
}

fn task_loop(
    config: TaskConfig,
    units: Vec<TaskUnit>,
    input: &Sub<KinematicsMsg>,
    output: &Pub<ForcesMsg>,
    sim: &Wake,
    spin: Waiting,
) -> Result<(), LinkError> {
    let publish = |answer: ForcesMsg| {
        let sent = publish(output, answer);
        sim.wake();
        sent
    };
    loop {
        // the task waits as long as the sim needs (a paused viewer), parked
        let Ok(msg) = receive_waiting(input, spin, None, || false)? else {
            return Ok(());
        };
        match msg.op {
            OP_STEP => {}
            // unwinds like a panic, without the panic hook's report (a test of
            // the link's failure handling, not of Rust's backtraces)
            OP_FAULT => std::panic::resume_unwind(Box::new(format!(
                "fault injected into the hydraulic task at step {}",
                msg.step
            ))),
            _ => return Ok(()),
        }
        let mut answer = ForcesMsg {
            step: msg.step,
            status: 0,
            unit_count: units.len() as u32,
            ..ForcesMsg::default()
        };
        if msg.unit_count as usize != units.len() {
            answer.status = 1;
            publish(answer)?;
            return Ok(());
        }
        answer.supply = advance_units(
            &config,
            &units,
            &msg.units[..units.len()],
            msg.supply_pressure_pa,
            &mut answer.units,
        );
        publish(answer)?;
    }
}

/// Advances one unit over a mechanics step from the state in its input: the
/// start-of-step sample, then the substeps. Shared by the task thread and the
/// in-thread reference path.
pub fn advance_unit(config: &TaskConfig, params: &ActuatorParams, input: &UnitInput) -> UnitOutput {
    let (_, sample) = actuator_rates(
        params,
        &config.hpu,
        &input.state,
        input.command,
        input.position,
        input.velocity,
    );
    let mut state = ActuatorState::at_rest(params, 0.0, 0.0);
    store_state(&mut state, input.state);
    let mean_force = advance_actuator(
        params,
        &config.hpu,
        config.integrator,
        &mut state,
        input.command,
        input.position,
        input.velocity,
        config.dt_s,
        config.substeps,
    );
    UnitOutput::new(&sample, mean_force, state.to_array())
}

/// Advances every unit over a mechanics step, and the supply line with them.
/// With the ideal supply each unit is independent ([`advance_unit`]); with a
/// pump the units share the supply pressure: each hydraulic step every unit
/// advances at the current `p_s`, then `p_s` advances with their mean draw
/// ([`super::PumpParams::step_supply`]), so one unit's demand slows the others.
pub fn advance_units(
    config: &TaskConfig,
    units: &[TaskUnit],
    inputs: &[UnitInput],
    supply_pressure_pa: f64,
    out: &mut [UnitOutput],
) -> SupplyOutput {
    let hpu0 = match config.hpu.pump {
        Some(_) => config.hpu.at_supply(supply_pressure_pa),
        None => config.hpu,
    };
    let mut demand = 0.0;
    for ((u, inp), o) in units.iter().zip(inputs).zip(out.iter_mut()) {
        *o = match config.hpu.pump {
            None => advance_unit(config, &u.params, inp),
            Some(_) => {
                let (_, sample) = actuator_rates(
                    &u.params,
                    &hpu0,
                    &inp.state,
                    inp.command,
                    inp.position,
                    inp.velocity,
                );
                UnitOutput::new(&sample, 0.0, inp.state)
            }
        };
        demand += o.supply_draw_m3_s * f64::from(u.count);
    }
    let Some(pump) = config.hpu.pump else {
        let p = config.hpu.supply_pressure_pa;
        return SupplyOutput {
            pressure_pa: p,
            pump_flow_m3_s: demand,
            demand_m3_s: demand,
            relief_m3_s: 0.0,
            end_pressure_pa: p,
        };
    };
    let p_comp = config.hpu.supply_pressure_pa;
    let start = SupplyOutput {
        pressure_pa: supply_pressure_pa,
        pump_flow_m3_s: pump.flow_m3_s(p_comp, supply_pressure_pa),
        demand_m3_s: demand,
        relief_m3_s: pump.relief.outflow_m3_s(0.0, supply_pressure_pa).max(0.0),
        end_pressure_pa: supply_pressure_pa,
    };
    let n = units.len();
    let mut force_sum = [0.0; MAX_UNITS];
    let mut p_s = supply_pressure_pa;
    for k in 0..config.substeps {
        let hpu = config.hpu.at_supply(p_s);
        let mut step_demand = 0.0;
        for (i, (u, inp)) in units.iter().zip(inputs).enumerate() {
            let (next, [force, draw]) = substep_actuator(
                &u.params,
                &hpu,
                config.integrator,
                &out[i].state,
                inp.command,
                (inp.position, inp.velocity),
                f64::from(k) * config.dt_s,
                config.dt_s,
            );
            out[i].state = next;
            force_sum[i] += force;
            step_demand += draw * f64::from(u.count);
        }
        p_s = pump.step_supply(p_comp, p_s, step_demand, config.dt_s).0;
    }
    for (i, (u, inp)) in units.iter().zip(inputs).enumerate().take(n) {
        out[i].mean_force =
            force_sum[i] / f64::from(config.substeps.max(1)) - friction_n(&u.params, inp.velocity);
    }
    SupplyOutput {
        end_pressure_pa: p_s,
        ..start
    }
}
