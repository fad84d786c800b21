//! Pure maths of the electro-hydraulic actuation (`docs/hydraulics.md`): valves,
//! orifices, chambers, friction, end stops, cylinders and the slew motor, and the
//! substepping of one actuator over a mechanics step with prescribed kinematics.
//! No allocation, no I/O, no clocks.

pub mod cylinder;
pub mod integrate;
pub mod motor;
pub mod params;
pub mod task;
pub mod valve;

pub use cylinder::{CylinderOutputs, CylinderState};
pub use integrate::Integrator;
pub use motor::{MotorOutputs, MotorState};
pub use params::{
    CylinderParams, EndStopParams, FrictionParams, HpuParams, MotorParams, PortLimits, PumpParams,
    ValveParams,
};
pub use valve::SpoolState;

/// Parameters of one hydraulic actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ActuatorParams {
    /// A valve-controlled cylinder; x is its stroke [m].
    Cylinder(CylinderParams),
    /// The slew motor; x is the king's slew angle [rad].
    Motor(MotorParams),
}

impl ActuatorParams {
    /// Its port relief and anti-cavitation valves, if it has them.
    pub fn limits(&self) -> Option<&PortLimits> {
        match self {
            ActuatorParams::Cylinder(c) => c.valve.limits.as_ref(),
            ActuatorParams::Motor(m) => m.valve.limits.as_ref(),
        }
    }
}

/// Integrated state of one actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ActuatorState {
    /// Cylinder state.
    Cylinder(CylinderState),
    /// Motor state.
    Motor(MotorState),
}

impl ActuatorState {
    /// The at-rest state of an actuator with the given chamber pressures.
    pub fn at_rest(params: &ActuatorParams, pressure_a_pa: f64, pressure_b_pa: f64) -> Self {
        match params {
            ActuatorParams::Cylinder(_) => ActuatorState::Cylinder(CylinderState {
                spool: SpoolState::default(),
                chamber_a_pressure_pa: pressure_a_pa,
                chamber_b_pressure_pa: pressure_b_pa,
            }),
            ActuatorParams::Motor(_) => ActuatorState::Motor(MotorState {
                spool: SpoolState::default(),
                line_a_pressure_pa: pressure_a_pa,
                line_b_pressure_pa: pressure_b_pa,
            }),
        }
    }

    /// `[y, ẏ, p_A, p_B]`.
    pub fn to_array(&self) -> [f64; 4] {
        match self {
            ActuatorState::Cylinder(s) => s.to_array(),
            ActuatorState::Motor(s) => s.to_array(),
        }
    }
}

/// What one actuator reports at an instant, in the units of the signals.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ActuatorSample {
    /// Metering opening u [-].
    pub opening: f64,
    /// Chamber/line A pressure [Pa].
    pub pressure_a_pa: f64,
    /// Chamber/line B pressure [Pa].
    pub pressure_b_pa: f64,
    /// Flow into A [m³/s].
    pub flow_a_m3_s: f64,
    /// Flow out of B [m³/s].
    pub flow_b_m3_s: f64,
    /// Piston force [N] (motor: net torque at the king [N·m]).
    pub force: f64,
    /// Net flow out of chamber/line A through its relief and check valves [m³/s].
    pub relief_a_m3_s: f64,
    /// The same for chamber/line B [m³/s].
    pub relief_b_m3_s: f64,
    /// Flow drawn from the supply line by this unit's valve [m³/s].
    pub supply_draw_m3_s: f64,
}

/// Right-hand side of one actuator: rates of `[y, ẏ, p_A, p_B]` and the sample.
pub fn actuator_rates(
    params: &ActuatorParams,
    hpu: &HpuParams,
    state: &[f64; 4],
    command: f64,
    position: f64,
    velocity: f64,
) -> ([f64; 4], ActuatorSample) {
    let relief = |limits: &Option<PortLimits>| match limits {
        Some(l) => (
            l.outflow_m3_s(hpu.tank_pressure_pa, state[2]),
            l.outflow_m3_s(hpu.tank_pressure_pa, state[3]),
        ),
        None => (0.0, 0.0),
    };
    match params {
        ActuatorParams::Cylinder(c) => {
            let s = CylinderState::from_array(*state);
            let (r, o) = cylinder::cylinder_rates(c, hpu, &s, command, position, velocity);
            let (relief_a_m3_s, relief_b_m3_s) = relief(&c.valve.limits);
            (
                r,
                ActuatorSample {
                    opening: o.opening,
                    pressure_a_pa: s.chamber_a_pressure_pa,
                    pressure_b_pa: s.chamber_b_pressure_pa,
                    flow_a_m3_s: o.flow_a_m3_s,
                    flow_b_m3_s: o.flow_b_m3_s,
                    force: o.piston_force_n,
                    relief_a_m3_s,
                    relief_b_m3_s,
                    supply_draw_m3_s: valve::supply_draw_m3_s(
                        o.opening,
                        o.flow_a_m3_s,
                        o.flow_b_m3_s,
                    ),
                },
            )
        }
        ActuatorParams::Motor(m) => {
            let s = MotorState::from_array(*state);
            let (r, o) = motor::motor_rates(m, hpu, &s, command, velocity);
            (
                r,
                ActuatorSample {
                    opening: o.opening,
                    pressure_a_pa: s.line_a_pressure_pa,
                    pressure_b_pa: s.line_b_pressure_pa,
                    flow_a_m3_s: o.flow_a_m3_s,
                    flow_b_m3_s: o.flow_b_m3_s,
                    force: o.king_torque_n_m,
                    relief_a_m3_s: relief(&m.valve.limits).0,
                    relief_b_m3_s: relief(&m.valve.limits).1,
                    supply_draw_m3_s: valve::supply_draw_m3_s(
                        o.opening,
                        o.flow_a_m3_s,
                        o.flow_b_m3_s,
                    ),
                },
            )
        }
    }
}

/// Sets the integrated state from `[y, ẏ, p_A, p_B]`, with the 0 Pa floor.
pub fn store_state(state: &mut ActuatorState, a: [f64; 4]) {
    match state {
        ActuatorState::Cylinder(s) => *s = CylinderState::from_array(a),
        ActuatorState::Motor(s) => *s = MotorState::from_array(a),
    }
}

/// Advances one actuator over a mechanics step of `substeps` hydraulic steps of
/// `dt_s`, with the rod moving from `position` at the constant `velocity` and
/// the command held. `velocity` is the step's mean rate, the mechanics'
/// displacement over the step divided by the step, so the oil is compressed by
/// exactly the displacement the mechanics made (docs/hydraulics.md, "The
/// coupling").
#[allow(clippy::too_many_arguments)] // reason: the lockstep exchange's full input, all scalars
pub fn advance_actuator(
    params: &ActuatorParams,
    hpu: &HpuParams,
    integrator: Integrator,
    state: &mut ActuatorState,
    command: f64,
    position: f64,
    velocity: f64,
    dt_s: f64,
    substeps: u32,
) {
    let mut y = state.to_array();
    for k in 0..substeps {
        (y, _) = substep_actuator(
            params,
            hpu,
            integrator,
            &y,
            command,
            (position, velocity),
            f64::from(k) * dt_s,
            dt_s,
        );
    }
    store_state(state, y);
}

/// One hydraulic step of one actuator from `y` at `t0_s` into the mechanics
/// step (the rod at `position + velocity·t`), floored: the new state and the
/// valve's mean supply draw over the step [m³/s].
#[allow(clippy::too_many_arguments)] // reason: one substep's full input, all scalars
pub fn substep_actuator(
    params: &ActuatorParams,
    hpu: &HpuParams,
    integrator: Integrator,
    y: &[f64; 4],
    command: f64,
    (position, velocity): (f64, f64),
    t0_s: f64,
    dt_s: f64,
) -> ([f64; 4], f64) {
    let (next, [draw]) = integrate::step(integrator, y, dt_s, |tau, s| {
        let x = position + velocity * (t0_s + tau);
        match params {
            ActuatorParams::Cylinder(c) => {
                cylinder::chamber_rates_and_draw(c, hpu, s, command, x, velocity)
            }
            ActuatorParams::Motor(_) => {
                let (r, sample) = actuator_rates(params, hpu, s, command, x, velocity);
                (r, [sample.supply_draw_m3_s])
            }
        }
    });
    (floor_pressures(next), draw)
}

/// Below this magnitude the spool's position [-] and rate [1/s] are set to
/// exactly 0 after each hydraulic step. At neutral the spool decays as
/// e^(−ζω_n·t) (−24/s by default) and would reach subnormal floats after about
/// 30 s, which are up to 100× slower to compute with; 1e-30 is far below
/// anything physical (an opening of 1e-30 meters ~1e-34 m³/s) and far above
/// the subnormal range (2.2e-308), and flushing is deterministic.
pub const SPOOL_FLUSH: f64 = 1.0e-30;

/// After each hydraulic step: the 0 Pa floor on the pressures of
/// `[y, ẏ, p_A, p_B]`, and a decayed spool flushed to exactly 0 ([`SPOOL_FLUSH`]).
pub fn floor_pressures(mut a: [f64; 4]) -> [f64; 4] {
    for v in &mut a[..2] {
        if v.abs() < SPOOL_FLUSH {
            *v = 0.0;
        }
    }
    a[2] = a[2].max(0.0);
    a[3] = a[3].max(0.0);
    a
}
