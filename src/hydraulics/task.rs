//! The hydraulic task: a named thread that computes every hydraulic unit's
//! step and exchanges with the mechanics in lockstep over iceoryx2
//! publish-subscribe. Each mechanics step the mechanics advance first, with
//! the forces of the hydraulic state at the step's start; then the sim
//! publishes a [`KinematicsMsg`] (step index; per unit its command, its
//! hydraulic state at the start of the step and the motion the mechanics made
//! over it); the task advances each unit by its substeps along that motion and
//! publishes a [`ForcesMsg`] for the same step index with the state at the end
//! of the step and what it gives there: the forces of the next step. The task keeps no state between steps, so
//! the twin's state is one value on the sim's side (snapshots, reset) and the
//! results depend only on the messages, never on scheduling.
//!
//! Waiting is bounded: a spin of a few tens of microseconds, then the thread
//! parks until the peer that publishes to it unparks it; the task's liveness is
//! checked between parks, so a dead or silent task becomes an error naming the
//! step, never a hang, and a waiting thread costs no CPU.
//!
//! Where the task's step is computed is the link's [`Placement`]: in the task
//! thread (real time, the viewer), or in the sim's thread with the same
//! function on the same message (everything else: a hand-over between two
//! threads costs more than the step). The results are the same bits either way.

mod wire;

pub use wire::*;

use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;

use super::{
    ActuatorParams, ActuatorSample, ActuatorState, HpuParams, Integrator, actuator_rates,
    advance_actuator, store_state, substep_actuator,
};

/// How long the sim waits for the task's answer to one step before giving up.
/// A step takes microseconds; this only catches a task that is stuck.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(5);

fn ipc<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> LinkError {
    move |e| LinkError::Ipc(format!("{what}: {e:?}"))
}

static LINK_COUNTER: AtomicU64 = AtomicU64::new(0);

type Pub<T> = iceoryx2::port::publisher::Publisher<local::Service, T, ()>;
type Sub<T> = iceoryx2::port::subscriber::Subscriber<local::Service, T, ()>;

/// The sim's end of the lockstep link; owns the task thread (joined on drop).
pub struct HydraulicLink {
    _node: Node<local::Service>,
    to_task: Pub<KinematicsMsg>,
    from_task: Sub<ForcesMsg>,
    thread: Option<JoinHandle<()>>,
    unit_count: usize,
    /// Woken by the task when it has answered: the thread exchanging.
    sim_wake: Wake,
    /// Where the task's steps are computed.
    placement: Placement,
    /// The task's settings and units, for the steps the sim computes itself.
    config: TaskConfig,
    units: Vec<TaskUnit>,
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

/// A side's node and its ports: subscribed to `S`, publishing `P`.
type Endpoint<S, P> = (Node<local::Service>, Sub<S>, Pub<P>);

/// One side of the link: its own node (a `local` port is single-threaded, so
/// each thread makes its own), subscribed to `topics.0` and publishing `topics.1`.
fn endpoint<S, P>(
    config: &iceoryx2::config::Config,
    id: u64,
    topics: (&str, &str),
) -> Result<Endpoint<S, P>, LinkError>
where
    S: std::fmt::Debug + Copy + ZeroCopySend,
    P: std::fmt::Debug + Copy + ZeroCopySend,
{
    let node = NodeBuilder::new()
        .config(config)
        .create::<local::Service>()
        .map_err(ipc("node"))?;
    let input = service::<S>(&node, id, topics.0)?
        .subscriber_builder()
        .create()
        .map_err(ipc("subscriber"))?;
    let output = service::<P>(&node, id, topics.1)?
        .publisher_builder()
        .create()
        .map_err(ipc("publisher"))?;
    Ok((node, input, output))
}

/// The link's service `topic` carrying `T`, opened or created.
fn service<T: std::fmt::Debug + Copy + ZeroCopySend>(
    node: &Node<local::Service>,
    id: u64,
    topic: &str,
) -> Result<PortFactoryPs<T>, LinkError> {
    let name: ServiceName = format!("cranetwin/hydraulics/{id}/{topic}")
        .as_str()
        .try_into()
        .map_err(ipc("service name"))?;
    node.service_builder(&name)
        .publish_subscribe::<T>()
        .subscriber_max_buffer_size(4)
        .history_size(0)
        .open_or_create()
        .map_err(ipc("service"))
}

type PortFactoryPs<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<local::Service, T, ()>;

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
    loop {
        if let Some(sample) = sub.receive().map_err(ipc("receive"))? {
            return Ok(Ok(*sample));
        }
        tries = tries.wrapping_add(1);
        // read the clock only every few tries: it costs more than a spin
        if !tries.is_multiple_of(16) {
            std::hint::spin_loop();
            continue;
        }
        if start.elapsed() < wait.spin {
            // a peer the OS put on this CPU gets it now, not after the spin
            // (with the CPU to itself, a yield returns at once)
            std::thread::yield_now();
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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Waiting {
    /// Spin this long (peers on other cores answer within microseconds).
    spin: Duration,
}

impl Waiting {
    /// The sim on a core of its own: spin for the task's answer, then park.
    const SIM_SPIN: Self = Self { spin: SIM_SPIN };
    /// The task on a core of its own.
    const TASK_SPIN: Self = Self { spin: TASK_SPIN };
}

/// The longest one park lasts before the waiter looks again (liveness checks).
const PARK_AT_MOST: Duration = Duration::from_millis(10);
/// How long the sim spins for the task's answer before parking: the task
/// computes a step in a few µs.
const SIM_SPIN: Duration = Duration::from_micros(30);
/// How long the task spins for the next step before parking: the mechanics
/// and recording of a step take a few µs.
const TASK_SPIN: Duration = Duration::from_micros(40);

/// Lets the calling thread run on `cpus`; false when not possible (on
/// Linux; elsewhere, as in a Windows FMU, threads are not pinned).
#[cfg(not(target_os = "linux"))]
fn set_cpus(cpus: impl IntoIterator<Item = usize>) -> bool {
    let _ = cpus.into_iter();
    false
}

/// Lets the calling thread run on `cpus`; false when not possible.
#[cfg(target_os = "linux")]
fn set_cpus(cpus: impl IntoIterator<Item = usize>) -> bool {
    let mut set = nix::sched::CpuSet::new();
    for cpu in cpus {
        if set.set(cpu).is_err() {
            return false;
        }
    }
    nix::sched::sched_setaffinity(nix::unistd::Pid::from_raw(0), &set).is_ok()
}

/// Pins the calling thread to `cpu`; false when not possible.
pub fn pin_current(cpu: usize) -> bool {
    set_cpus([cpu])
}

/// Where a link's task steps are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// In the task's own thread, placed by the OS: the twin's design (a
    /// hydraulic task of its own, as a PLC task), for real time and the
    /// viewer. Each side waits spinning briefly, then parks.
    Thread,
    /// In the sim's thread, with the task's function ([`advance_units`]) on
    /// the same message, while the task thread waits parked: lockstep never
    /// runs the two at once, and a hand-over between two threads costs more
    /// than the step (batch runs, sweeps, clips, lockstep control, the FMU).
    /// The same bits as [`Placement::Thread`].
    SimThread,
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
        Self::start_placed(config, units, Placement::Thread)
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
        let (node, from_task, to_task) = endpoint(&ipc_config, id, ("forces", "kinematics"))?;
        let unit_count = units.len();
        let sim_wake = Wake::default();
        let task_sim_wake = sim_wake.clone();

        let task_units = units.clone();
        // the task's ports belong to its thread (the process-local service is
        // single-threaded per port: no locks on the hot path); the link is
        // returned once they exist, so no message is lost
        let (ready_tx, ready_rx) = std::sync::mpsc::sync_channel::<Result<(), LinkError>>(1);
        let thread = std::thread::Builder::new()
            .name("hydraulics".into())
            .spawn(move || {
                let ports = endpoint(&ipc_config, id, ("kinematics", "forces"));
                let (_node, input, output) = match ports {
                    Ok(p) => {
                        let _ = ready_tx.send(Ok(()));
                        p
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                if let Err(e) = task_loop(config, task_units, &input, &output, &task_sim_wake) {
                    tracing::error!("{e}");
                }
            })
            .map_err(|e| LinkError::Ipc(format!("spawn: {e}")))?;
        match ready_rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(e),
            Err(_) => {
                return Err(LinkError::TaskGone {
                    step: 0,
                    why: end_reason(Some(thread)),
                });
            }
        }
        Ok(Self {
            _node: node,
            to_task,
            from_task,
            thread: Some(thread),
            unit_count,
            sim_wake,
            placement,
            config,
            units,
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

    /// Every unit's sample and the supply's at a state that did not come from
    /// the task (the initial state, a restored one), computed here with the
    /// function the task ends each step with ([`sample_units`]).
    pub fn sample(&self, at: &[UnitAt], supply_pressure_pa: f64) -> ForcesMsg {
        let mut msg = ForcesMsg {
            unit_count: self.units.len() as u32,
            ..ForcesMsg::default()
        };
        msg.supply = sample_units(
            &self.config,
            &self.units,
            at,
            supply_pressure_pa,
            &mut msg.units,
        );
        msg
    }

    /// Where the task's steps are computed.
    pub fn placement(&self) -> Placement {
        self.placement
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
        if op == OP_STEP && self.placement == Placement::SimThread {
            // one CPU for both: the task's function here, on the same message
            let answer = answer_step(&self.config, &self.units, &msg);
            return checked(answer, step);
        }
        self.sim_wake.set(std::thread::current());
        publish(&self.to_task, msg)?;
        self.wake_task();
        let thread = &self.thread;
        let waiting = Waiting::SIM_SPIN;
        let answer = match receive_waiting(&self.from_task, waiting, Some(ANSWER_TIMEOUT), || {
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
        checked(answer, step)
    }
}

/// The answer if it is for `step` and the task was content.
fn checked(answer: ForcesMsg, step: u64) -> Result<ForcesMsg, LinkError> {
    if answer.step != step || answer.status != 0 {
        return Err(LinkError::OutOfStep {
            expected: step,
            got: answer.step,
            status: answer.status,
        });
    }
    Ok(answer)
}

/// The task's answer to a step's message (status 1 when the message is for
/// another set of units). The task thread and the sim, when it computes the
/// steps itself, call this one function.
fn answer_step(config: &TaskConfig, units: &[TaskUnit], msg: &KinematicsMsg) -> ForcesMsg {
    let mut answer = ForcesMsg {
        step: msg.step,
        status: 0,
        unit_count: units.len() as u32,
        ..ForcesMsg::default()
    };
    if msg.unit_count as usize != units.len() {
        answer.status = 1;
        return answer;
    }
    answer.supply = advance_units(
        config,
        units,
        &msg.units[..units.len()],
        msg.supply_pressure_pa,
        &mut answer.units,
    );
    answer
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
    }
}

fn task_loop(
    config: TaskConfig,
    units: Vec<TaskUnit>,
    input: &Sub<KinematicsMsg>,
    output: &Pub<ForcesMsg>,
    sim: &Wake,
) -> Result<(), LinkError> {
    let publish = |answer: ForcesMsg| {
        let sent = publish(output, answer);
        sim.wake();
        sent
    };
    loop {
        // the task waits as long as the sim needs (a paused viewer, steps
        // the sim computes itself), parked
        let Ok(msg) = receive_waiting(input, Waiting::TASK_SPIN, None, || false)? else {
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
        let answer = answer_step(&config, &units, &msg);
        publish(answer)?;
        if answer.status != 0 {
            return Ok(());
        }
    }
}

/// One unit's sample at a state, its rod at `position` moving at `velocity`.
/// The sample does not depend on the command (the spool's position is state).
fn sample_unit(
    params: &ActuatorParams,
    hpu: &HpuParams,
    state: [f64; 4],
    position: f64,
    velocity: f64,
) -> UnitOutput {
    let (_, sample) = actuator_rates(params, hpu, &state, 0.0, position, velocity);
    UnitOutput::new(&sample, state)
}

/// One unit's hydraulic state and the kinematics of what it moves at an
/// instant, as [`sample_units`] takes them.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UnitAt {
    /// Hydraulic state `[y, ẏ, p_A, p_B]`.
    pub state: [f64; 4],
    /// Stroke [m] or angle [rad].
    pub position: f64,
    /// Its rate [m/s or rad/s].
    pub velocity: f64,
}

/// Every unit's sample and the supply line's at an instant: what the task's
/// answer gives at the end of a step, for a state that came from elsewhere
/// (the initial state, a restored one). The same function the task ends each
/// step with, so both give the same bits.
pub fn sample_units(
    config: &TaskConfig,
    units: &[TaskUnit],
    at: &[UnitAt],
    supply_pressure_pa: f64,
    out: &mut [UnitOutput],
) -> SupplyOutput {
    let hpu = match config.hpu.pump {
        Some(_) => config.hpu.at_supply(supply_pressure_pa),
        None => config.hpu,
    };
    let mut demand = 0.0;
    for ((u, a), o) in units.iter().zip(at).zip(out.iter_mut()) {
        *o = sample_unit(&u.params, &hpu, a.state, a.position, a.velocity);
        demand += o.supply_draw_m3_s * f64::from(u.count);
    }
    match config.hpu.pump {
        None => SupplyOutput {
            pressure_pa: config.hpu.supply_pressure_pa,
            pump_flow_m3_s: demand,
            demand_m3_s: demand,
            relief_m3_s: 0.0,
        },
        Some(pump) => SupplyOutput {
            pressure_pa: supply_pressure_pa,
            pump_flow_m3_s: pump.flow_m3_s(config.hpu.supply_pressure_pa, supply_pressure_pa),
            demand_m3_s: demand,
            relief_m3_s: pump.relief.outflow_m3_s(0.0, supply_pressure_pa).max(0.0),
        },
    }
}

/// Advances every unit over a mechanics step along the motion in its input,
/// and the supply line with them, then samples all at the end of the step
/// ([`sample_units`]). With the ideal supply each unit is independent
/// ([`advance_unit`]); with a pump the units share the supply pressure: each
/// hydraulic step every unit advances at the current `p_s`, then `p_s`
/// advances with their mean draw ([`super::PumpParams::step_supply`]), so one
/// unit's demand slows the others.
pub fn advance_units(
    config: &TaskConfig,
    units: &[TaskUnit],
    inputs: &[UnitInput],
    supply_pressure_pa: f64,
    out: &mut [UnitOutput],
) -> SupplyOutput {
    let mut ends = [UnitAt::default(); MAX_UNITS];
    let mut p_s = supply_pressure_pa;
    match config.hpu.pump {
        None => {
            for ((u, inp), end) in units.iter().zip(inputs).zip(ends.iter_mut()) {
                let mut state = ActuatorState::at_rest(&u.params, 0.0, 0.0);
                store_state(&mut state, inp.state);
                advance_actuator(
                    &u.params,
                    &config.hpu,
                    config.integrator,
                    &mut state,
                    inp.command,
                    inp.position,
                    inp.velocity,
                    config.dt_s,
                    config.substeps,
                );
                end.state = state.to_array();
            }
        }
        Some(pump) => {
            for (inp, end) in inputs.iter().zip(ends.iter_mut()) {
                end.state = inp.state;
            }
            let p_comp = config.hpu.supply_pressure_pa;
            for k in 0..config.substeps {
                let hpu = config.hpu.at_supply(p_s);
                let mut step_demand = 0.0;
                for ((u, inp), end) in units.iter().zip(inputs).zip(ends.iter_mut()) {
                    let (next, draw) = substep_actuator(
                        &u.params,
                        &hpu,
                        config.integrator,
                        &end.state,
                        inp.command,
                        (inp.position, inp.velocity),
                        f64::from(k) * config.dt_s,
                        config.dt_s,
                    );
                    end.state = next;
                    step_demand += draw * f64::from(u.count);
                }
                p_s = pump.step_supply(p_comp, p_s, step_demand, config.dt_s).0;
            }
        }
    }
    for (inp, end) in inputs.iter().zip(ends.iter_mut()) {
        end.position = inp.end_position;
        end.velocity = inp.end_velocity;
    }
    sample_units(
        config,
        units,
        &ends[..units.len().min(inputs.len())],
        p_s,
        out,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn units() -> (TaskConfig, Vec<TaskUnit>) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
        let model = crate::scene::load(&path).expect("default scene");
        let crate::model::Plant::Crane(crane) = &model.plant else {
            panic!("a crane scene")
        };
        let config = TaskConfig {
            hpu: model.hpu,
            integrator: model.solver.integrator,
            dt_s: model.solver.hydraulic_step_s,
            substeps: model.solver.substeps,
        };
        let units = crane
            .units()
            .map(|u| TaskUnit {
                params: model.actuators[crane.drives[u.drive].actuator].params,
                count: u.count as u32,
            })
            .collect();
        (config, units)
    }

    /// The task thread's answers, carried both ways through the iceoryx2
    /// messages, are the in-sim computation's to the bit: where the steps are
    /// computed cannot reach a result.
    #[test]
    fn the_task_thread_answers_what_the_sim_thread_computes() {
        let (config, units) = units();
        let n = units.len();
        let mut thread =
            HydraulicLink::start_placed(config, units.clone(), Placement::Thread).expect("link");
        let mut sim =
            HydraulicLink::start_placed(config, units, Placement::SimThread).expect("link");
        let mut inputs: Vec<UnitInput> = (0..n)
            .map(|i| UnitInput {
                command: 0.3 - 0.2 * i as f64,
                position: 0.5,
                end_position: 0.5,
                state: [0.0, 0.0, 100.0e5, 80.0e5],
                ..UnitInput::default()
            })
            .collect();
        let mut supply = config.hpu.supply_pressure_pa;
        let mut moved = 0.0f64;
        for step in 0..1500u64 {
            let a = thread.exchange(step, &inputs, supply).expect("exchange");
            let b = sim.exchange(step, &inputs, supply).expect("exchange");
            assert_eq!(a, b, "step {step}");
            for (inp, out) in inputs.iter_mut().zip(&a.units) {
                moved = moved.max((out.state[2] - inp.state[2]).abs());
                inp.state = out.state;
                inp.velocity = 0.01 * (step as f64 * 0.01).sin();
                inp.position = inp.end_position;
                inp.end_position += inp.velocity * 1e-3;
                inp.end_velocity = inp.velocity;
            }
            supply = a.supply.pressure_pa;
        }
        assert!(
            moved > 1.0e3,
            "the pressures move ({moved} Pa a step at most)"
        );
    }
}
