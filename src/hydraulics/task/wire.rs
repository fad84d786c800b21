//! What crosses between the sim and the hydraulic task: the messages of one
//! step (the mechanics' kinematics, the units' forces and states), the
//! task's configuration and the link's errors. Plain `Copy` data, zero-copy
//! over iceoryx2.
#[allow(clippy::wildcard_imports)]
use super::*;

/// Most hydraulic units one task serves.
pub const MAX_UNITS: usize = 8;

/// One unit's input for a mechanics step: its state at the step's start and
/// the motion the mechanics made over the step.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct UnitInput {
    /// Valve command u_cmd in [−1, 1].
    pub command: f64,
    /// Stroke [m] (motor: king slew angle [rad], winch: drum angle) at the start of the step.
    pub position: f64,
    /// The step's mean stroke rate [m/s] (motor: [rad/s]): the displacement over
    /// the step divided by the step, so the oil sees exactly the mechanics' motion.
    pub velocity: f64,
    /// Stroke at the end of the step [m or rad].
    pub end_position: f64,
    /// Stroke rate at the end of the step [m/s or rad/s] (friction and bearing
    /// damping of the force at the end).
    pub end_velocity: f64,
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

/// One unit at an instant: its hydraulic state and what it gives there. The
/// task's answer holds it at the end of the step, which is the start of the
/// next: `force` is what the mechanics apply over the next step.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct UnitOutput {
    /// Metering opening [-].
    pub opening: f64,
    /// Chamber/line A pressure [Pa].
    pub pressure_a_pa: f64,
    /// Chamber/line B pressure [Pa].
    pub pressure_b_pa: f64,
    /// Flow into A [m³/s].
    pub flow_a_m3_s: f64,
    /// Flow out of B [m³/s].
    pub flow_b_m3_s: f64,
    /// Force on the mechanics [N] (motor: torque at the king or drum [N·m]),
    /// friction, end stops and bearing damping included.
    pub force: f64,
    /// Net relief/check-valve outflow of A [m³/s].
    pub relief_a_m3_s: f64,
    /// The same for B [m³/s].
    pub relief_b_m3_s: f64,
    /// Flow drawn from the supply by one of the unit's valves [m³/s].
    pub supply_draw_m3_s: f64,
    /// Hydraulic state `[y, ẏ, p_A, p_B]`.
    pub state: [f64; 4],
}

impl UnitOutput {
    /// A unit's sample with its state.
    pub fn new(sample: &ActuatorSample, state: [f64; 4]) -> Self {
        Self {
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

    /// The sample.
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

/// The supply line at an instant (like every unit's sample: in the task's
/// answer, at the end of the step): its pressure and what flows.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct SupplyOutput {
    /// Supply pressure [Pa] (the pump's state).
    pub pressure_pa: f64,
    /// Pump flow [m³/s] (ideal supply: what the units draw).
    pub pump_flow_m3_s: f64,
    /// Flow all units' valves draw [m³/s].
    pub demand_m3_s: f64,
    /// Main relief flow [m³/s].
    pub relief_m3_s: f64,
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

/// Task → sim: the end of step `step`, every unit's state and sample there
/// (the forces of step `step + 1`).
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
