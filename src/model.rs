//! The compiled, immutable model of a scene (MuJoCo's `mjModel`): everything
//! that does not change while stepping. Built only by [`crate::scene::compile`].

use crate::command::ValveCommand;
use crate::hydraulics::{ActuatorParams, HpuParams, Integrator};

/// Fixed steps and the output interval, all checked to nest exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverModel {
    /// Hydraulic task cycle [s].
    pub hydraulic_step_s: f64,
    /// Mechanics step [s], an integer multiple of the hydraulic step.
    pub mechanics_step_s: f64,
    /// Signal output interval [s], an integer multiple of both steps.
    pub output_interval_s: f64,
    /// Hydraulic steps per mechanics step.
    pub substeps: u32,
    /// Hydraulic steps per output row.
    pub hydraulic_steps_per_output: u64,
    /// Mechanics steps per output row.
    pub mechanics_steps_per_output: u64,
    /// Integration scheme of the hydraulic state.
    pub integrator: Integrator,
}

/// One named actuator: its hydraulics, how many identical units act in
/// parallel (a cylinder pair), its command and initial pressures.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorModel {
    /// Name, used in signal columns.
    pub name: String,
    /// Hydraulic parameters of one unit.
    pub params: ActuatorParams,
    /// Units in parallel, each with its own valve and chambers.
    pub count: u32,
    /// The command program and valve enable.
    pub command: ValveCommand,
    /// Initial chamber/line A pressure [Pa].
    pub initial_pressure_a_pa: f64,
    /// Initial chamber/line B pressure [Pa].
    pub initial_pressure_b_pa: f64,
}

/// The hydraulics-only bench: one actuator on a lumped mass (the thesis' Test #1).
#[derive(Debug, Clone, PartialEq)]
pub struct BenchModel {
    /// Index into [`Model::actuators`].
    pub actuator: usize,
    /// Moving mass [kg].
    pub mass_kg: f64,
    /// Constant load opposing extension [N].
    pub load_force_n: f64,
    /// Initial stroke [m].
    pub initial_stroke_m: f64,
    /// Initial velocity [m/s].
    pub initial_velocity_m_s: f64,
}

/// What the actuators drive.
#[derive(Debug, Clone, PartialEq)]
pub enum Plant {
    /// A lumped mass.
    Bench(BenchModel),
}

/// A compiled scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Scene name.
    pub name: String,
    /// Scene description.
    pub description: String,
    /// Default duration [s].
    pub duration_s: f64,
    /// Steps.
    pub solver: SolverModel,
    /// The power unit.
    pub hpu: HpuParams,
    /// Actuators in signal order.
    pub actuators: Vec<ActuatorModel>,
    /// What they drive.
    pub plant: Plant,
}

impl Model {
    /// Number of whole output intervals in `duration_s` (rounded to the nearest).
    pub fn output_rows_for(&self, duration_s: f64) -> u64 {
        (duration_s / self.solver.output_interval_s).round() as u64
    }
}
