//! The hydraulic task: a named thread that owns every hydraulic unit's state
//! and exchanges with the mechanics in lockstep over iceoryx2 publish-subscribe.
//! Each mechanics step the sim publishes a [`KinematicsMsg`] (step index,
//! per-unit command, stroke and rate); the task advances each unit by its
//! substeps and publishes a [`ForcesMsg`] for the same step index. The results
//! depend only on the messages, never on scheduling.

use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;

use iceoryx2::prelude::*;

use super::{
    ActuatorParams, ActuatorSample, ActuatorState, HpuParams, Integrator, actuator_rates,
    advance_actuator,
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
}

/// Sim → task: the mechanics state at the start of step `step`.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct KinematicsMsg {
    /// Mechanics step index this message belongs to.
    pub step: u64,
    /// 1 asks the task to stop.
    pub shutdown: u32,
    /// Units in use.
    pub unit_count: u32,
    /// Per-unit inputs.
    pub units: [UnitInput; MAX_UNITS],
}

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
}

impl UnitOutput {
    /// The start-of-step sample.
    pub fn sample(&self) -> ActuatorSample {
        ActuatorSample {
            opening: self.opening,
            pressure_a_pa: self.pressure_a_pa,
            pressure_b_pa: self.pressure_b_pa,
            flow_a_m3_s: self.flow_a_m3_s,
            flow_b_m3_s: self.flow_b_m3_s,
            force: self.force,
        }
    }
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
    /// Per-unit results.
    pub units: [UnitOutput; MAX_UNITS],
}

/// One hydraulic unit the task owns.
#[derive(Debug, Clone, Copy)]
pub struct Unit {
    /// Its parameters.
    pub params: ActuatorParams,
    /// Its initial state.
    pub state: ActuatorState,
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
    #[error("the hydraulic task thread stopped unexpectedly")]
    TaskGone,
}

fn ipc<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> LinkError {
    move |e| LinkError::Ipc(format!("{what}: {e:?}"))
}

static LINK_COUNTER: AtomicU64 = AtomicU64::new(0);

type Pub<T> = iceoryx2::port::publisher::Publisher<local_threadsafe::Service, T, ()>;
type Sub<T> = iceoryx2::port::subscriber::Subscriber<local_threadsafe::Service, T, ()>;

/// The sim's end of the lockstep link; owns the task thread.
pub struct HydraulicLink {
    _node: Node<local_threadsafe::Service>,
    to_task: Pub<KinematicsMsg>,
    from_task: Sub<ForcesMsg>,
    thread: Option<JoinHandle<()>>,
    unit_count: usize,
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

/// Waits for the next sample, spinning briefly then yielding the core.
fn receive_blocking<T: std::fmt::Debug + Copy + ZeroCopySend>(
    sub: &Sub<T>,
) -> Result<T, LinkError> {
    let mut spins = 0u32;
    loop {
        if let Some(sample) = sub.receive().map_err(ipc("receive"))? {
            return Ok(*sample);
        }
        spins += 1;
        if spins < 2000 {
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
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
    /// Starts the task thread `hydraulics` with its units and connects to it.
    pub fn start(config: TaskConfig, units: Vec<Unit>) -> Result<Self, LinkError> {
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
        let thread = std::thread::Builder::new()
            .name("hydraulics".into())
            .spawn(move || {
                let _node = task_node;
                if let Err(e) = task_loop(config, units, &task_in, &task_out) {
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
        })
    }

    /// One lockstep exchange: sends the state at the start of `step`, waits for
    /// the task's forces for that step.
    pub fn exchange(&mut self, step: u64, inputs: &[UnitInput]) -> Result<ForcesMsg, LinkError> {
        let mut msg = KinematicsMsg {
            step,
            shutdown: 0,
            unit_count: self.unit_count as u32,
            units: [UnitInput::default(); MAX_UNITS],
        };
        msg.units[..inputs.len()].copy_from_slice(inputs);
        publish(&self.to_task, msg)?;
        if self.thread.as_ref().is_none_or(|t| t.is_finished()) {
            return Err(LinkError::TaskGone);
        }
        let answer = receive_blocking(&self.from_task)?;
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
            shutdown: 1,
            ..KinematicsMsg::default()
        };
        if publish(&self.to_task, msg).is_ok()
            && let Some(t) = self.thread.take()
        {
            let _ = t.join();
        }
    }
}

fn task_loop(
    config: TaskConfig,
    mut units: Vec<Unit>,
    input: &Sub<KinematicsMsg>,
    output: &Pub<ForcesMsg>,
) -> Result<(), LinkError> {
    let mut expected = None::<u64>;
    loop {
        let msg = receive_blocking(input)?;
        if msg.shutdown != 0 {
            return Ok(());
        }
        let mut answer = ForcesMsg {
            step: msg.step,
            status: 0,
            unit_count: units.len() as u32,
            units: [UnitOutput::default(); MAX_UNITS],
        };
        if expected.is_some_and(|e| e != msg.step) || msg.unit_count as usize != units.len() {
            answer.status = 1;
            publish(output, answer)?;
            return Ok(());
        }
        expected = Some(msg.step + 1);
        for (unit, (inp, out)) in units
            .iter_mut()
            .zip(msg.units.iter().zip(answer.units.iter_mut()))
        {
            *out = advance_unit(&config, unit, inp);
        }
        publish(output, answer)?;
    }
}

/// Advances one unit over a mechanics step: the start-of-step sample, then the
/// substeps. Shared by the task thread and the in-thread reference path.
pub fn advance_unit(config: &TaskConfig, unit: &mut Unit, input: &UnitInput) -> UnitOutput {
    let (_, sample) = actuator_rates(
        &unit.params,
        &config.hpu,
        &unit.state.to_array(),
        input.command,
        input.position,
        input.velocity,
    );
    let mean_force = advance_actuator(
        &unit.params,
        &config.hpu,
        config.integrator,
        &mut unit.state,
        input.command,
        input.position,
        input.velocity,
        config.dt_s,
        config.substeps,
    );
    UnitOutput {
        mean_force,
        opening: sample.opening,
        pressure_a_pa: sample.pressure_a_pa,
        pressure_b_pa: sample.pressure_b_pa,
        flow_a_m3_s: sample.flow_a_m3_s,
        flow_b_m3_s: sample.flow_b_m3_s,
        force: sample.force,
    }
}
