//! The crane loop: a fixed mechanics step (rapier) in this thread, the
//! hydraulics in their own task thread, exchanging in lockstep once per step.
//! Time is `step · dt`; nothing here reads a clock.

use anyhow::Result;

use super::signals::ACTUATOR_COLUMNS;
use super::{RunOptions, Signals, SimError, check_finite};
use crate::hydraulics::task::{ForcesMsg, HydraulicLink, TaskConfig, Unit, UnitInput};
use crate::hydraulics::{ActuatorState, task};
use crate::mechanics::{Mechanics, Pair};
use crate::model::{CraneModel, Model};

/// A chamber pressure above this many times the supply means divergence.
pub const DIVERGED_PRESSURE_FACTOR: f64 = 4.0;
/// A pin separation above this means divergence [m].
pub const DIVERGED_PIN_ERROR_M: f64 = 0.05;

/// Hydraulic units in task order: two main cylinders, two knuckle cylinders, slew motor.
pub const UNIT_COUNT: usize = 5;

/// Everything of a crane run that changes while stepping.
pub struct CraneState {
    /// Mechanics steps taken.
    pub step: u64,
    /// The rapier crane.
    pub mechanics: Mechanics,
    link: HydraulicLink,
}

fn units(model: &Model, crane: &CraneModel) -> Vec<Unit> {
    let unit = |i: usize| {
        let a = &model.actuators[i];
        Unit {
            params: a.params,
            state: ActuatorState::at_rest(
                &a.params,
                a.initial_pressure_a_pa,
                a.initial_pressure_b_pa,
            ),
        }
    };
    vec![
        unit(crane.main_actuator),
        unit(crane.main_actuator),
        unit(crane.knuckle_actuator),
        unit(crane.knuckle_actuator),
        unit(crane.slew_actuator),
    ]
}

impl CraneState {
    /// The parked (or scene-given) initial state, with the hydraulic task started.
    pub fn new(model: &Model, crane: &CraneModel) -> Result<Self> {
        let mechanics = Mechanics::new(
            crane,
            model.solver.mechanics_step_s,
            vessel_pose_at(model, 0.0),
        )?;
        let config = task_config(model);
        let link = HydraulicLink::start(config, units(model, crane))?;
        Ok(Self {
            step: 0,
            mechanics,
            link,
        })
    }

    /// Simulated time [s].
    pub fn time_s(&self, model: &Model) -> f64 {
        self.step as f64 * model.solver.mechanics_step_s
    }

    /// The lockstep exchange for the current step: commands and kinematics out,
    /// forces back.
    pub fn exchange(
        &mut self,
        model: &Model,
        crane: &CraneModel,
        external: Option<[f64; 3]>,
    ) -> Result<(ForcesMsg, [UnitInput; UNIT_COUNT])> {
        let cmds = external.unwrap_or_else(|| program_commands(model, crane, self.time_s(model)));
        let inputs = unit_inputs(&self.mechanics, cmds);
        let forces = self.link.exchange(self.step, &inputs)?;
        Ok((forces, inputs))
    }

    /// Applies the exchanged forces and advances the mechanics one step.
    pub fn advance(&mut self, model: &Model, forces: &ForcesMsg) {
        let f: [f64; UNIT_COUNT] = std::array::from_fn(|i| forces.units[i].mean_force);
        step_mechanics(model, &mut self.mechanics, self.step, f);
        self.step += 1;
    }
}

/// The hydraulic task's settings from the model.
fn task_config(model: &Model) -> TaskConfig {
    TaskConfig {
        hpu: model.hpu,
        integrator: model.solver.integrator,
        dt_s: model.solver.hydraulic_step_s,
        substeps: model.solver.substeps,
    }
}

/// The vessel's world pose at `t_s`, prescribed by the sea.
fn vessel_pose_at(model: &Model, t_s: f64) -> crate::mechanics::Pose {
    crate::sea::SeaModel::vessel_pose(&model.sea.vessel_motion(t_s))
}

/// The scene's command programs at `t_s`: main, knuckle, slew.
fn program_commands(model: &Model, crane: &CraneModel, t_s: f64) -> [f64; 3] {
    [
        crane.main_actuator,
        crane.knuckle_actuator,
        crane.slew_actuator,
    ]
    .map(|i| model.actuators[i].command.at(t_s))
}

/// Each hydraulic unit's input: its valve command and the mechanism's
/// stroke and rate (slew: angle and rate) at the start of the step.
fn unit_inputs(m: &Mechanics, [u_main, u_knuckle, u_slew]: [f64; 3]) -> [UnitInput; UNIT_COUNT] {
    let input = |command: f64, s: crate::mechanics::StrokeState| UnitInput {
        command,
        position: s.stroke_m,
        velocity: s.rate_m_s,
    };
    let (slew_rad, slew_rate) = m.slew();
    [
        input(u_main, m.stroke(Pair::Main, 0)),
        input(u_main, m.stroke(Pair::Main, 1)),
        input(u_knuckle, m.stroke(Pair::Knuckle, 0)),
        input(u_knuckle, m.stroke(Pair::Knuckle, 1)),
        UnitInput {
            command: u_slew,
            position: slew_rad,
            velocity: slew_rate,
        },
    ]
}

/// Applies the unit forces (main ×2, knuckle ×2, slew), moves the vessel to
/// its pose at the end of the step and advances the mechanics one step.
fn step_mechanics(model: &Model, mechanics: &mut Mechanics, step: u64, f: [f64; UNIT_COUNT]) {
    mechanics.apply([f[0], f[1]], [f[2], f[3]], f[4]);
    // the vessel is kinematic: its pose at the end of the step is prescribed by the sea
    if !model.sea.is_still() {
        mechanics.set_vessel_pose(vessel_pose_at(
            model,
            (step + 1) as f64 * model.solver.mechanics_step_s,
        ));
    }
    mechanics.step();
}

/// Signal columns of a crane run.
pub fn columns(model: &Model, crane: &CraneModel) -> Vec<String> {
    let mut c: Vec<String> = ["t", "boom_angle_deg", "jib_angle_deg", "slew_angle_deg"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for i in [
        crane.main_actuator,
        crane.knuckle_actuator,
        crane.slew_actuator,
    ] {
        let name = &model.actuators[i].name;
        c.extend(ACTUATOR_COLUMNS.iter().map(|s| format!("{name}_{s}")));
    }
    c.extend(VESSEL_COLUMNS.iter().map(|s| s.to_string()));
    c
}

/// Vessel motion and tool-point columns, after the actuators.
pub const VESSEL_COLUMNS: [&str; 6] = [
    "vessel_heave_m",
    "vessel_roll_deg",
    "vessel_pitch_deg",
    "tool_x_m",
    "tool_y_m",
    "tool_z_m",
];

/// Appends the signal row of the current step (before it is advanced).
pub fn record(
    model: &Model,
    state: &CraneState,
    t: f64,
    forces: &ForcesMsg,
    inputs: &[UnitInput; UNIT_COUNT],
    signals: &mut Signals,
) {
    let m = &state.mechanics;
    let mut row = [0.0; 4 + 3 * 9 + 6];
    row[0] = t;
    row[1] = m.boom_angle_rad().to_degrees();
    row[2] = m.jib_angle_rad().to_degrees();
    row[3] = m.slew().0.to_degrees();
    // a pair reports its first cylinder
    for (k, unit) in [0usize, 2, 4].into_iter().enumerate() {
        let s = forces.units[unit].sample();
        let i = &inputs[unit];
        row[4 + 9 * k..4 + 9 * (k + 1)].copy_from_slice(&[
            i.command,
            s.opening,
            s.pressure_a_pa,
            s.pressure_b_pa,
            s.flow_a_m3_s,
            s.flow_b_m3_s,
            i.position,
            i.velocity,
            s.force,
        ]);
    }
    let motion = model.sea.vessel_motion(t);
    let tool = m.poses().tool_point_m;
    row[31..37].copy_from_slice(&[
        motion.heave_m,
        motion.roll_rad.to_degrees(),
        motion.pitch_rad.to_degrees(),
        tool.x,
        tool.y,
        tool.z,
    ]);
    signals.push_row(&row);
}

/// The public state message of the current step.
fn state_msg(
    model: &Model,
    state: &CraneState,
    forces: &ForcesMsg,
    inputs: &[UnitInput; UNIT_COUNT],
) -> crate::ipc::StateMsg {
    let m = &state.mechanics;
    let t = state.time_s(model);
    let actuator = |unit: usize| {
        let s = forces.units[unit].sample();
        let i = &inputs[unit];
        crate::ipc::ActuatorStateMsg {
            command: i.command,
            opening: s.opening,
            pressure_a_pa: s.pressure_a_pa,
            pressure_b_pa: s.pressure_b_pa,
            flow_a_m3_s: s.flow_a_m3_s,
            flow_b_m3_s: s.flow_b_m3_s,
            position: i.position,
            velocity: i.velocity,
            force: s.force,
        }
    };
    let motion = model.sea.vessel_motion(t);
    let tool = m.poses().tool_point_m;
    crate::ipc::StateMsg {
        step: state.step,
        sim_time_s: t,
        actuators: [actuator(0), actuator(2), actuator(4)],
        boom_angle_rad: m.boom_angle_rad(),
        jib_angle_rad: m.jib_angle_rad(),
        slew_angle_rad: m.slew().0,
        tool_point_m: [tool.x, tool.y, tool.z],
        vessel_heave_m: motion.heave_m,
        vessel_roll_rad: motion.roll_rad,
        vessel_pitch_rad: motion.pitch_rad,
        ..crate::ipc::StateMsg::default()
    }
}

fn finite_check(model: &Model, state: &CraneState, forces: &ForcesMsg) -> Result<(), SimError> {
    let t = state.time_s(model);
    let names = ["main", "main", "knuckle", "knuckle", "slew"];
    for (u, name) in forces.units[..UNIT_COUNT].iter().zip(names) {
        check_finite(
            t,
            state.step,
            name,
            &[
                ("force", u.mean_force),
                ("chamber A pressure", u.pressure_a_pa),
                ("chamber B pressure", u.pressure_b_pa),
            ],
        )?;
    }
    // divergence: a state no real crane can be in (MuJoCo's mj_checkPos, as state not a crash)
    let supply = model.hpu.supply_pressure_pa;
    for (u, name) in forces.units[..UNIT_COUNT].iter().zip(names) {
        if u.pressure_a_pa.max(u.pressure_b_pa) > DIVERGED_PRESSURE_FACTOR * supply {
            return Err(SimError::Diverged {
                time_s: t,
                step: state.step,
                what: format!(
                    "`{name}` pressure {:.0} bar exceeds {DIVERGED_PRESSURE_FACTOR}× the supply pressure",
                    u.pressure_a_pa.max(u.pressure_b_pa) / 1e5
                ),
            });
        }
    }
    let pin_error = state.mechanics.max_pin_error_m();
    if pin_error > DIVERGED_PIN_ERROR_M {
        return Err(SimError::Diverged {
            time_s: t,
            step: state.step,
            what: format!("a pin's halves are {pin_error:.3} m apart (the joints no longer hold)"),
        });
    }
    if !state.mechanics.is_finite() {
        return Err(SimError::NonFinite {
            time_s: t,
            step: state.step,
            actuator: "mechanics".into(),
            quantity: "body pose or velocity".into(),
            value: f64::NAN,
        });
    }
    Ok(())
}

/// Runs the crane for `rows` output intervals, recording t = 0 and every interval.
pub fn run(
    model: &Model,
    crane: &CraneModel,
    options: &mut RunOptions<'_>,
) -> Result<Signals, (Signals, SimError)> {
    let mut signals = Signals::new(columns(model, crane));
    let fail = |signals: Signals, e: anyhow::Error, t: f64, step: u64| {
        (
            signals,
            SimError::Setup {
                time_s: t,
                step,
                message: format!("{e:#}"),
            },
        )
    };
    let mut state = match CraneState::new(model, crane) {
        Ok(s) => s,
        Err(e) => return Err(fail(signals, e, 0.0, 0)),
    };
    let rows = model.output_rows_for(options.duration_s);
    signals.reserve_rows(rows as usize + 1);
    let per_row = model.solver.mechanics_steps_per_output;
    let last_step = rows * per_row;
    let dt = model.solver.mechanics_step_s;
    // frames at t = k / fps for k = 0 ..= duration·fps, poses interpolated between steps
    let mut next_frame = 0u64;
    let frame_time = |k: u64, fps: u32| k as f64 / f64::from(fps);
    let frame_count = options.frames.as_ref().map_or(0, |f| {
        (options.duration_s * f64::from(f.fps) + 1e-9).floor() as u64 + 1
    });
    let mut prev_poses = options.frames.as_ref().map(|_| state.mechanics.poses());
    if let (Some(hook), Some(p)) = (options.frames.as_mut(), prev_poses.as_ref())
        && let Err(e) = (hook.on_frame)(0, 0.0, p)
    {
        return Err(fail(signals, e, 0.0, 0));
    }
    next_frame += 1;
    loop {
        let t_now = state.time_s(model);
        let last = state.step == last_step;
        let replayed = options.replay.map(|log| replay_at(log, state.step));
        let external = match options.external.as_mut().map(|x| {
            if last {
                Ok(x.in_force())
            } else {
                x.commands(state.step, t_now)
            }
        }) {
            None => None,
            Some(Ok(c)) => Some(c),
            Some(Err(e)) => return Err(fail(signals, e, t_now, state.step)),
        };
        let (forces, inputs) = match state.exchange(model, crane, external.or(replayed)) {
            Ok(x) => x,
            Err(e) => {
                let (t, k) = (state.time_s(model), state.step);
                return Err(fail(signals, e, t, k));
            }
        };
        if let Err(e) = finite_check(model, &state, &forces) {
            return Err((signals, e));
        }
        if state.step % per_row == 0 {
            record(
                model,
                &state,
                state.time_s(model),
                &forces,
                &inputs,
                &mut signals,
            );
            (options.progress)(state.step as f64 / last_step.max(1) as f64);
        }
        if let Some(x) = options.external.as_mut()
            && let Err(e) = x.publish_state(state_msg(model, &state, &forces, &inputs))
        {
            return Err(fail(signals, e, t_now, state.step));
        }
        if state.step == last_step {
            return Ok(signals);
        }
        state.advance(model, &forces);
        if let Some(x) = options.external.as_mut() {
            x.pace(state.step - 1);
        }
        if let (Some(hook), Some(before)) = (options.frames.as_mut(), prev_poses.as_mut()) {
            let now = state.mechanics.poses();
            let (t0, t1) = ((state.step - 1) as f64 * dt, state.step as f64 * dt);
            while next_frame < frame_count && frame_time(next_frame, hook.fps) <= t1 + 1e-12 {
                let t = frame_time(next_frame, hook.fps);
                let alpha = ((t - t0) / dt).clamp(0.0, 1.0);
                if let Err(e) = (hook.on_frame)(next_frame, t, &before.interpolate(&now, alpha)) {
                    return Err(fail(signals, e, t, state.step));
                }
                next_frame += 1;
            }
            *before = now;
        }
    }
}

/// A crane run without the task thread's lockstep, for the benchmark of the
/// exchange's own cost: hydraulics advanced inline in this thread.
pub fn run_inline_steps(model: &Model, crane: &CraneModel, steps: u64) -> Result<Mechanics> {
    let mut mechanics = Mechanics::new(
        crane,
        model.solver.mechanics_step_s,
        vessel_pose_at(model, 0.0),
    )?;
    let config = task_config(model);
    let mut units = units(model, crane);
    for step in 0..steps {
        let t = step as f64 * model.solver.mechanics_step_s;
        let inputs = unit_inputs(&mechanics, program_commands(model, crane, t));
        let f: [f64; UNIT_COUNT] = std::array::from_fn(|k| {
            task::advance_unit(&config, &mut units[k], &inputs[k]).mean_force
        });
        step_mechanics(model, &mut mechanics, step, f);
    }
    Ok(mechanics)
}

/// The commands in force at `step` in a replay log of `(first step, [main,
/// knuckle, slew])` entries sorted by step (neutral before the first).
pub fn replay_at(log: &[(u64, [f64; 3])], step: u64) -> [f64; 3] {
    let i = log.partition_point(|(s, _)| *s <= step);
    if i == 0 { [0.0; 3] } else { log[i - 1].1 }
}

/// Reads a command log written by the viewer: a header, then `step,main,knuckle,slew`
/// rows sorted by step, each command finite and in [−1, 1].
pub fn read_replay(text: &str) -> Result<Vec<(u64, [f64; 3])>> {
    let mut out: Vec<(u64, [f64; 3])> = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let bad = || {
            anyhow::anyhow!(
                "line {}: expected step,main,knuckle,slew, got `{line}`",
                n + 1
            )
        };
        if f.len() != 4 {
            return Err(bad());
        }
        let step: u64 = f[0].trim().parse().map_err(|_| bad())?;
        let mut u = [0.0f64; 3];
        for k in 0..3 {
            u[k] = f[k + 1].trim().parse().map_err(|_| bad())?;
            if !(u[k].is_finite() && (-1.0..=1.0).contains(&u[k])) {
                return Err(anyhow::anyhow!(
                    "line {}: command {} outside [-1, 1]",
                    n + 1,
                    u[k]
                ));
            }
        }
        if out.last().is_some_and(|(s, _)| *s > step) {
            return Err(anyhow::anyhow!("line {}: steps must not decrease", n + 1));
        }
        out.push((step, u));
    }
    Ok(out)
}
