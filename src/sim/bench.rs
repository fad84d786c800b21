//! The hydraulics-only bench (the thesis' Test #1): one cylinder on a lumped
//! mass, `m·ẍ = F_piston − F_load`, integrated together with the hydraulics at
//! the hydraulic step. No multibody is involved.

use super::signals::{DriveObservation, Observation};
use super::{RunOptions, Signals, SimError, check_finite};
use crate::hydraulics::{
    ActuatorParams, CylinderParams, CylinderState, actuator_rates, cylinder, floor_pressures,
    integrate,
};
use crate::model::{ActuatorModel, BenchModel, Model};

/// Everything of the bench that changes while stepping.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchState {
    /// Hydraulic steps taken; time is `step · dt`.
    pub step: u64,
    /// The cylinder's hydraulic state.
    pub cylinder: CylinderState,
    /// Stroke [m].
    pub stroke_m: f64,
    /// Stroke rate [m/s].
    pub velocity_m_s: f64,
}

impl BenchState {
    /// The initial state of a bench model.
    pub fn new(bench: &BenchModel, actuator: &ActuatorModel) -> Self {
        Self {
            step: 0,
            cylinder: CylinderState {
                chamber_a_pressure_pa: actuator.initial_pressure_a_pa,
                chamber_b_pressure_pa: actuator.initial_pressure_b_pa,
                ..CylinderState::default()
            },
            stroke_m: bench.initial_stroke_m,
            velocity_m_s: bench.initial_velocity_m_s,
        }
    }
}

fn cylinder_of(actuator: &ActuatorModel) -> Option<&CylinderParams> {
    match &actuator.params {
        ActuatorParams::Cylinder(c) => Some(c),
        ActuatorParams::Motor(_) => None,
    }
}

/// Advances the bench by one hydraulic step.
pub fn step(model: &Model, bench: &BenchModel, state: &mut BenchState) {
    let actuator = &model.actuators[bench.actuator];
    let Some(cyl) = cylinder_of(actuator) else {
        return;
    };
    let dt = model.solver.hydraulic_step_s;
    // the command is sampled at the start of the step and held, like the PLC task
    let command = actuator.command.at(state.step as f64 * dt);
    let y = [
        state.cylinder.spool.position,
        state.cylinder.spool.velocity_per_s,
        state.cylinder.chamber_a_pressure_pa,
        state.cylinder.chamber_b_pressure_pa,
        state.stroke_m,
        state.velocity_m_s,
    ];
    let (next, _) = integrate::step(model.solver.integrator, &y, dt, |_, s| {
        let cs = CylinderState::from_array([s[0], s[1], s[2], s[3]]);
        let (r, out) = cylinder::cylinder_rates(cyl, &model.hpu, &cs, command, s[4], s[5]);
        let accel = (out.piston_force_n - bench.load_force_n) / bench.mass_kg;
        ([r[0], r[1], r[2], r[3], s[5], accel], [0.0])
    });
    let hyd = floor_pressures([next[0], next[1], next[2], next[3]]);
    state.cylinder = CylinderState::from_array(hyd);
    state.stroke_m = next[4];
    state.velocity_m_s = next[5];
    state.step += 1;
}

fn record(model: &Model, bench: &BenchModel, state: &BenchState, signals: &mut Signals) {
    let actuator = &model.actuators[bench.actuator];
    let Some(cyl) = cylinder_of(actuator) else {
        return;
    };
    let t = state.step as f64 * model.solver.hydraulic_step_s;
    let command = actuator.command.at(t);
    // the one sample function of every unit: relief flows and the supply draw included
    let (_, sample) = actuator_rates(
        &ActuatorParams::Cylinder(*cyl),
        &model.hpu,
        &state.cylinder.to_array(),
        command,
        state.stroke_m,
        state.velocity_m_s,
    );
    let mut obs = Observation {
        t_s: t,
        drive_count: 1,
        ..Observation::default()
    };
    obs.drives[0] = DriveObservation {
        command,
        sample,
        position: state.stroke_m,
        velocity: state.velocity_m_s,
        brake_n_m: 0.0,
    };
    signals.push_observation(&model.signals, &obs);
}

/// Runs the bench for `rows` output intervals, recording a row at each one
/// (t = 0 included). On a non-finite state the signals so far are returned with
/// the error.
pub fn run(
    model: &Model,
    bench: &BenchModel,
    options: &mut RunOptions<'_>,
) -> Result<Signals, (Signals, SimError)> {
    let mut state = BenchState::new(bench, &model.actuators[bench.actuator]);
    let mut signals = options.new_signals(model)?;
    let rows = model.output_rows_for(options.duration_s);
    if !options.stream_only {
        signals.reserve_rows(rows as usize + 1);
    }
    record(model, bench, &state, &mut signals);
    let per_row = model.solver.hydraulic_steps_per_output;
    for row in 1..=rows {
        if options.interrupted() {
            let t = state.step as f64 * model.solver.hydraulic_step_s;
            return Err((
                signals,
                SimError::Interrupted {
                    time_s: t,
                    step: state.step,
                },
            ));
        }
        for _ in 0..per_row {
            step(model, bench, &mut state);
        }
        let t = state.step as f64 * model.solver.hydraulic_step_s;
        let quantities = [
            ("spool position", state.cylinder.spool.position),
            ("spool velocity", state.cylinder.spool.velocity_per_s),
            ("chamber A pressure", state.cylinder.chamber_a_pressure_pa),
            ("chamber B pressure", state.cylinder.chamber_b_pressure_pa),
            ("stroke", state.stroke_m),
            ("stroke rate", state.velocity_m_s),
        ];
        let name = &model.actuators[bench.actuator].name;
        if let Err(e) = check_finite(t, state.step, name, &quantities) {
            return Err((signals, e));
        }
        // divergence, as on the crane: a pressure no circuit can reach, or the
        // piston far outside its cylinder
        let supply = model.hpu.supply_pressure_pa;
        let p = state
            .cylinder
            .chamber_a_pressure_pa
            .max(state.cylinder.chamber_b_pressure_pa);
        let stroke =
            cylinder_of(&model.actuators[bench.actuator]).map_or(f64::INFINITY, |c| c.stroke_m);
        let what = if p > super::crane::DIVERGED_PRESSURE_FACTOR * supply {
            Some(format!(
                "`{name}` pressure {:.0} bar exceeds {}× the supply pressure",
                p / 1e5,
                super::crane::DIVERGED_PRESSURE_FACTOR
            ))
        } else if state.stroke_m < -0.1 * stroke || state.stroke_m > 1.1 * stroke {
            Some(format!(
                "`{name}` stroke {} m is far outside the cylinder's 0 … {stroke} m",
                state.stroke_m
            ))
        } else {
            None
        };
        if let Some(what) = what {
            return Err((
                signals,
                SimError::Diverged {
                    time_s: t,
                    step: state.step,
                    what,
                    cause: "the end stops and the load cannot hold the piston: check the load force, mass and end-stop keys".into(),
                },
            ));
        }
        record(model, bench, &state, &mut signals);
        (options.progress)(row as f64 / rows as f64);
    }
    Ok(signals)
}
