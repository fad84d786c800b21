//! The crane loop: a fixed mechanics step (the reduced-coordinate chain) in this thread, the
//! hydraulics in their own task thread, exchanging in lockstep once per step.
//! Time is `step · dt`; nothing here reads a clock.
//!
//! The coupling (docs/hydraulics.md, "The coupling"): each step the mechanics
//! advance first under the forces of the hydraulic state at the step's start,
//! then the hydraulics advance along the motion the mechanics made (the
//! stroke from its start to its end value at the step's mean rate), so the
//! oil is compressed by exactly the displacement the bodies made. For an oil
//! column on a mass this is the symplectic Euler map (determinant 1: no
//! numerical growth or damping at any step below its stability limit), where
//! the hydraulics moved along the step's start rate before and the column
//! gained energy every step.
//!
//! [`Stepper`] is the one path every crane run takes — headless runs, clips,
//! the viewer, external control and replay: commands → checks → record →
//! advance the mechanics → exchange (advance the hydraulics) → frame sampling. The twin's evolving state is one value,
//! [`CraneState`], which [`Snapshot`] saves and restores.

mod observe;
mod run;
mod snapshot;

pub use observe::*;
pub use run::*;
pub use snapshot::*;

use std::sync::Arc;

use anyhow::{Result, anyhow};

use super::commands::{CommandSources, Commands, MAX_COMMANDS};
use super::signals::{DriveObservation, MAX_DRIVES, Observation};
use super::{FrameHook, RunOptions, Signals, SimError, check_finite};
use crate::hydraulics::ActuatorState;
use crate::hydraulics::task::{
    self, ForcesMsg, HydraulicLink, MAX_UNITS, TaskConfig, TaskUnit, UnitInput,
};
use crate::mechanics::{CranePoses, Mechanics};
use crate::model::{CraneModel, Model, UnitModel};

pub use crate::model::DIVERGED_PRESSURE_FACTOR;

/// Everything of a crane run that changes while stepping: a value (the
/// hydraulic task keeps nothing between steps).
pub struct CraneState {
    /// Mechanics steps taken.
    pub step: u64,
    /// The crane's mechanics.
    pub mechanics: Mechanics,
    /// Each hydraulic unit's `[y, ẏ, p_A, p_B]`, in [`CraneModel::units`] order.
    pub hydraulics: Vec<[f64; 4]>,
    /// The supply line's pressure [Pa] (constant with the ideal supply).
    pub supply_pressure_pa: f64,
    /// Per drive, the steps its valve command has been neutral (its holding
    /// brake applies after its delay); every brake is applied at the start.
    pub brake_neutral_steps: Vec<u64>,
    /// The tool-point controller (its mode and target, pressure filters, rope
    /// split and statistics), with `[control]`.
    pub controller: Option<crate::control::Controller>,
    /// What the controller gave at the last step (its target is drawn).
    pub control_obs: Option<crate::control::ControlObservation>,
    /// The commands of the last step.
    pub last_commands: Commands,
}

/// [`CraneState::brake_neutral_steps`] of a brake applied since long ago.
const BRAKE_LONG_APPLIED: u64 = u64::MAX / 2;

impl CraneState {
    /// The parked (or scene-given) initial state.
    pub fn new(model: &Model, crane: &CraneModel) -> Result<Self> {
        let mechanics = Mechanics::new(
            crane,
            model.solver.mechanics_step_s,
            vessel_motion_at(model, 0.0),
            model.sea.supply_pose(0.0),
        )?;
        let hydraulics = crane
            .units()
            .map(|u| {
                let a = &model.actuators[crane.drives[u.drive].actuator];
                ActuatorState::at_rest(&a.params, a.initial_pressure_a_pa, a.initial_pressure_b_pa)
                    .to_array()
            })
            .collect();
        Ok(Self {
            step: 0,
            hydraulics,
            supply_pressure_pa: model.hpu.supply_pressure_pa,
            brake_neutral_steps: vec![BRAKE_LONG_APPLIED; crane.drives.len()],
            controller: model.control.as_ref().map(|c| {
                let tool = mechanics.poses().tool_point_m;
                let vessel = mechanics.vessel_pose();
                crate::control::Controller::new(
                    model,
                    c,
                    vessel.inverse_transform_point(tool).to_array(),
                )
            }),
            control_obs: None,
            last_commands: [0.0; MAX_COMMANDS],
            mechanics,
        })
    }

    /// Simulated time [s].
    pub fn time_s(&self, model: &Model) -> f64 {
        self.step as f64 * model.solver.mechanics_step_s
    }
}

/// The hydraulic task for a crane's units, placed as asked.
fn start_task(
    model: &Model,
    crane: &CraneModel,
    placement: task::Placement,
) -> Result<HydraulicLink> {
    Ok(HydraulicLink::start_placed(
        task_config(model),
        task_units(model, crane),
        placement,
    )?)
}

fn crane_of(model: &Model) -> Result<Arc<CraneModel>> {
    match &model.plant {
        crate::model::Plant::Crane(c) => Ok(Arc::new((**c).clone())),
        crate::model::Plant::Bench(_) => Err(anyhow!(
            "scene `{}` is a hydraulics bench, not a crane",
            crate::output::escape(&model.name)
        )),
    }
}

fn task_units(model: &Model, crane: &CraneModel) -> Vec<TaskUnit> {
    crane
        .units()
        .map(|u| TaskUnit {
            params: model.actuators[crane.drives[u.drive].actuator].params,
            count: u.count as u32,
        })
        .collect()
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
fn vessel_motion_at(model: &Model, t_s: f64) -> crate::mechanics::BaseMotion {
    crate::mechanics::BaseMotion::from_motion(&model.sea.vessel_motion_rates(t_s))
}

/// Frame sampling at t = k / fps, poses interpolated between physics states.
struct FrameClock {
    fps: u32,
    next: u64,
    previous: CranePoses,
}

fn frame_time(k: u64, fps: u32) -> f64 {
    k as f64 / f64::from(fps)
}

/// What a step should do besides advancing (default: follow the scene's
/// programs, record nothing).
#[derive(Default)]
pub struct StepIo<'a, 'f> {
    /// The command sources.
    pub sources: CommandSources<'a>,
    /// Records a row here at every output interval.
    pub signals: Option<&'a mut Signals>,
    /// Frames sampled during the step.
    pub frames: Option<&'a mut FrameHook<'f>>,
    /// The final row of a run: exchange, check and record, but do not advance.
    pub last: bool,
    /// Keep this step's observation ([`Stepper::observation`]).
    pub observe: bool,
}

/// The one crane stepper (module docs). It shares the immutable model.
pub struct Stepper {
    model: Arc<Model>,
    crane: Arc<CraneModel>,
    units: Vec<UnitModel>,
    state: CraneState,
    hydraulics: HydraulicLink,
    /// The hydraulics at the start of the next step: every unit's sample
    /// (its `force` is what the mechanics apply over the step) and the
    /// supply's. A function of the state: the task's answer to the last step,
    /// or computed from the state itself ([`Stepper::resample`]).
    now: ForcesMsg,
    frames: Option<FrameClock>,
    observation: Option<Observation>,
    fault_next: bool,
    /// The hulls' motions at the steps (a cache: a function of the step alone).
    sea: crate::sea::SeaSampler,
}

impl Stepper {
    /// A stepper at the initial state of a crane scene, its hydraulics in the
    /// task thread, the two threads placed freely (the viewer, real time).
    pub fn new(model: Arc<Model>) -> Result<Self> {
        Self::placed(model, task::Placement::Thread)
    }

    /// [`Stepper::new`] with the placement of the sim and task threads.
    pub fn placed(model: Arc<Model>, placement: task::Placement) -> Result<Self> {
        let crane = crane_of(&model)?;
        let hydraulics = start_task(&model, &crane, placement)?;
        Self::with_hydraulics(model, crane, hydraulics)
    }

    fn with_hydraulics(
        model: Arc<Model>,
        crane: Arc<CraneModel>,
        hydraulics: HydraulicLink,
    ) -> Result<Self> {
        let units: Vec<UnitModel> = crane.units().collect();
        if units.len() > MAX_UNITS || crane.drives.len() > MAX_DRIVES.min(MAX_COMMANDS) {
            return Err(anyhow!(
                "{} hydraulic units in {} drives exceed the limits ({MAX_UNITS} units, {MAX_DRIVES} drives)",
                units.len(),
                crane.drives.len()
            ));
        }
        let state = CraneState::new(&model, &crane)?;
        let mut stepper = Self {
            crane,
            units,
            state,
            hydraulics,
            now: ForcesMsg::default(),
            frames: None,
            observation: None,
            fault_next: false,
            sea: model.sea.sampler(model.solver.mechanics_step_s),
            model,
        };
        stepper.resample();
        Ok(stepper)
    }

    /// Computes [`Stepper::now`] from the state (after building or restoring
    /// it), with the function the task ends each step with: the same bits the
    /// task's answer would have held.
    fn resample(&mut self) {
        let m = &self.state.mechanics;
        let mut at = [task::UnitAt::default(); MAX_UNITS];
        for ((a, unit), state) in at.iter_mut().zip(&self.units).zip(&self.state.hydraulics) {
            let (position, velocity) = m.unit_kinematics(unit);
            *a = task::UnitAt {
                state: *state,
                position,
                velocity,
            };
        }
        self.now = self
            .hydraulics
            .sample(&at[..self.units.len()], self.state.supply_pressure_pa);
        self.now.step = self.state.step;
    }

    /// The crane of the model.
    pub fn crane(&self) -> &CraneModel {
        &self.crane
    }

    /// The state (at the start of the next step).
    pub fn state(&self) -> &CraneState {
        &self.state
    }

    /// The step index of the next step.
    pub fn step_index(&self) -> u64 {
        self.state.step
    }

    /// Simulated time at the start of the next step [s].
    pub fn time_s(&self) -> f64 {
        self.state.time_s(&self.model)
    }

    /// The observation kept by the last step with [`StepIo::observe`].
    pub fn observation(&self) -> Option<&Observation> {
        self.observation.as_ref()
    }

    /// What the controller measures at the start of the step: joints, supply
    /// pressure, and per drive its position, rate and chamber pressures.
    #[allow(clippy::type_complexity)] // reason: a PLC's input vector, named in `Measured`
    fn measured(&self, _t: f64) -> (([f64; 3], f64), Vec<(f64, f64, f64, f64)>) {
        let m = &self.state.mechanics;
        let joints = [m.slew().0, m.boom_angle_rad(), m.jib_angle_rad()];
        let drives = self
            .units
            .iter()
            .zip(&self.state.hydraulics)
            .map(|(u, h)| {
                let (x, v) = m.unit_kinematics(u);
                (x, v, h[2], h[3])
            })
            .collect();
        ((joints, self.state.supply_pressure_pa), drives)
    }

    /// The tool-point controller's statistics so far (with `[control]`).
    pub fn tracking(&self) -> Option<crate::control::TrackingStats> {
        self.state.controller.as_ref().map(|c| c.stats)
    }

    /// Starts the controller's statistics again (after a jump in time).
    pub fn restart_tracking(&mut self) {
        if let Some(c) = self.state.controller.as_mut() {
            c.stats = crate::control::TrackingStats::default();
        }
    }

    /// The payload's landings so far (none without a hoist).
    pub fn landings(&self) -> &[crate::mechanics::load::Landing] {
        self.state
            .mechanics
            .hoist()
            .map_or(&[], |h| h.state.landings.as_slice())
    }

    /// The load's impacts on structures so far (none without a hoist).
    pub fn impacts(&self) -> &[crate::mechanics::load::Impact] {
        self.state
            .mechanics
            .hoist()
            .map_or(&[], |h| h.state.impacts.as_slice())
    }

    /// The crane's links' impacts on the crane vessel's structures so far.
    pub fn crane_impacts(&self) -> &[crate::mechanics::CraneImpact] {
        self.state.mechanics.crane_impacts()
    }

    /// The commands of the last step.
    pub fn last_commands(&self) -> &[f64] {
        &self.state.last_commands[..self.crane.drives.len()]
    }

    /// The poses a frame shows: the bodies', and the controller's target
    /// while it drives the crane.
    pub fn frame_poses(&self) -> CranePoses {
        let mut p = self.state.mechanics.poses();
        let driving = self.state.controller.as_ref().is_some_and(|c| {
            c.model().mode != crate::control::Mode::Off && self.time_s() >= c.model().engage_s
        });
        if driving {
            p.target_m = self
                .state
                .control_obs
                .map(|o| glam::DVec3::from_array(o.target_world_m));
        }
        // the latest impact, marked for a few seconds where it struck
        const IMPACT_MARK_S: f64 = 3.0;
        let now = self.time_s();
        let load = self.impacts().iter().map(|i| {
            let frame = match i.vessel {
                crate::mechanics::load::Deck::Own => Some(p.vessel),
                crate::mechanics::load::Deck::Supply => p.supply,
            };
            (
                i.t_s,
                frame.map(|f| f.transform_point(glam::DVec3::from_array(i.point_m))),
            )
        });
        let crane = self.crane_impacts().iter().map(|i| {
            (
                i.t_s,
                Some(p.vessel.transform_point(glam::DVec3::from_array(i.point_m))),
            )
        });
        p.impact_m = load
            .chain(crane)
            .filter(|(t, _)| (0.0..=IMPACT_MARK_S).contains(&(now - t)))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .and_then(|(_, at)| at);
        p
    }

    /// The observation of the next step as it would start with these command
    /// sources, changing nothing (an FMU's outputs between steps): the
    /// hydraulics at the step's start are known from the state, so no
    /// exchange is made; the controller's filters and statistics are put back.
    pub fn preview(&mut self, sources: CommandSources<'_>) -> Result<Observation, SimError> {
        let controller = self.state.controller.clone();
        let control_obs = self.state.control_obs;
        let last_commands = self.state.last_commands;
        let observation = self.observation.take();
        let mut io = StepIo {
            sources,
            last: true,
            observe: true,
            ..StepIo::default()
        };
        let r = self.step(&mut io);
        self.state.controller = controller;
        self.state.control_obs = control_obs;
        self.state.last_commands = last_commands;
        let obs = std::mem::replace(&mut self.observation, observation);
        r?;
        obs.ok_or_else(|| self.error("no observation"))
    }

    /// The tool-point controller (its filters and statistics), with `[control]`.
    pub fn controller(&self) -> Option<&crate::control::Controller> {
        self.state.controller.as_ref()
    }

    /// The tool-point controller, to change its mode or target (an FMU's inputs).
    pub fn controller_mut(&mut self) -> Option<&mut crate::control::Controller> {
        self.state.controller.as_mut()
    }

    /// Puts a controller saved with [`Stepper::controller`] back (the
    /// viewer's reference run keeps its own, controller-off one across a
    /// restore of the session's state).
    pub fn set_controller(&mut self, c: Option<crate::control::Controller>) {
        if self.state.controller.is_some() {
            self.state.controller = c;
        }
    }

    /// Makes the hydraulic task fail during the next step (tests of the
    /// link's failure handling).
    #[doc(hidden)]
    pub fn inject_task_fault(&mut self) {
        self.fault_next = true;
    }

    /// The state as a value.
    pub fn snapshot(&self) -> Result<Snapshot> {
        Ok(Snapshot {
            step: self.state.step,
            hydraulics: self.state.hydraulics.clone(),
            supply_pressure_pa: self.state.supply_pressure_pa,
            brake_neutral_steps: self.state.brake_neutral_steps.clone(),
            controller: self.state.controller.clone(),
            control_obs: self.state.control_obs,
            last_commands: self.state.last_commands[..self.crane.drives.len()].to_vec(),
            mechanics: self.state.mechanics.save()?,
        })
    }

    /// Puts the twin back into a saved state (frame sampling restarts there).
    pub fn restore(&mut self, snap: &Snapshot) -> Result<()> {
        if snap.hydraulics.len() != self.units.len() {
            return Err(anyhow!(
                "the state has {} hydraulic units, the crane {}",
                snap.hydraulics.len(),
                self.units.len()
            ));
        }
        if snap.brake_neutral_steps.len() != self.crane.drives.len() {
            return Err(anyhow!(
                "the state has {} drives' brakes, the crane {} drives",
                snap.brake_neutral_steps.len(),
                self.crane.drives.len()
            ));
        }
        self.state.mechanics.restore(&snap.mechanics)?;
        if snap.controller.is_some() != self.state.controller.is_some()
            || snap.last_commands.len() != self.crane.drives.len()
        {
            return Err(anyhow!(
                "the state is of another crane (its controller or drives differ)"
            ));
        }
        self.state
            .brake_neutral_steps
            .clone_from(&snap.brake_neutral_steps);
        self.state.controller.clone_from(&snap.controller);
        self.state.control_obs = snap.control_obs;
        self.state.last_commands = [0.0; MAX_COMMANDS];
        self.state.last_commands[..snap.last_commands.len()].copy_from_slice(&snap.last_commands);
        self.state.hydraulics.clone_from(&snap.hydraulics);
        self.state.supply_pressure_pa = snap.supply_pressure_pa;
        self.state.step = snap.step;
        self.frames = None;
        self.observation = None;
        self.resample();
        Ok(())
    }

    /// Starts sampling frames at `fps` from the current time on; a frame that
    /// falls exactly on it is delivered now.
    pub fn begin_frames(&mut self, hook: &mut FrameHook<'_>) -> Result<(), SimError> {
        let t = self.time_s();
        let first = (t * f64::from(hook.fps) - 1e-9).ceil().max(0.0) as u64;
        let poses = self.frame_poses();
        let mut clock = FrameClock {
            fps: hook.fps,
            next: first,
            previous: poses,
        };
        if frame_time(first, hook.fps) <= t + 1e-12 {
            (hook.on_frame)(first, t, &poses).map_err(|e| self.error(e))?;
            clock.next += 1;
        }
        self.frames = Some(clock);
        Ok(())
    }

    fn error(&self, e: impl std::fmt::Display) -> SimError {
        SimError::Setup {
            time_s: self.time_s(),
            step: self.state.step,
            message: format!("{e:#}"),
        }
    }

    /// One step: commands → checks → record → (external state) → advance
    /// (mechanics, then the exchange that advances the hydraulics) → frames.
    pub fn step(&mut self, io: &mut StepIo<'_, '_>) -> Result<(), SimError> {
        let model = Arc::clone(&self.model);
        let t = self.time_s();
        let step = self.state.step;
        let crane = Arc::clone(&self.crane);
        let measured = self.state.controller.as_ref().map(|_| self.measured(t));
        // a link that hands the state over before it gives the commands (a
        // PLC's cycle): the state at this step's start, with the commands
        // that brought the crane here
        if !io.last
            && let Some(x) = io.sources.external.as_deref_mut()
            && x.state_first()
            && x.state_due(step)
        {
            let sea = (!model.sea.is_still()).then(|| self.sea.at(&model.sea, step));
            let obs = self.observe(t, &self.state.last_commands, sea.as_ref());
            x.publish_state(state_msg(step, &obs))
                .map_err(|e| self.error(format!("{e:#}")))?;
        }
        let (controller, control_obs) = (&mut self.state.controller, &mut self.state.control_obs);
        let mechanics = &self.state.mechanics;
        let commands = io
            .sources
            .commands(&model, &crane, step, t, io.last, |u, remote| {
                if let (Some(c), Some(r)) = (controller.as_mut(), remote) {
                    c.remote(r, t);
                }
                if let (Some(c), Some((m, drives))) = (controller.as_mut(), measured.as_ref()) {
                    let measured = crate::control::Measured {
                        t_s: t,
                        joints: m.0,
                        drives,
                        supply_pa: m.1,
                    };
                    let tool = mechanics.poses().tool_point_m;
                    let hook = mechanics.hook_motion().map(|(p, _)| p);
                    *control_obs = Some(c.apply(&model, &crane, &measured, (tool, hook), u));
                }
            })
            .map_err(|e| self.error(format!("{e:#}")))?;
        self.check(t)?;
        let record =
            step.is_multiple_of(model.solver.mechanics_steps_per_output) && io.signals.is_some();
        let external = io
            .sources
            .external
            .as_deref()
            .is_some_and(|x| !x.state_first());
        if record || external || io.observe {
            let sea = (!model.sea.is_still()).then(|| self.sea.at(&model.sea, step));
            let obs = self.observe(t, &commands, sea.as_ref());
            if record && let Some(s) = io.signals.as_deref_mut() {
                s.push_observation(&model.signals, &obs);
            }
            if let Some(x) = io.sources.external.as_deref_mut()
                && !x.state_first()
            {
                x.publish_state(state_msg(step, &obs))
                    .map_err(|e| self.error(format!("{e:#}")))?;
            }
            if io.observe {
                self.observation = Some(obs);
            }
        }
        self.state.last_commands = commands;
        if io.last {
            return Ok(());
        }
        let landed = self.landings().len();
        let struck = (self.impacts().len(), self.crane_impacts().len());
        let plant_forces = io
            .sources
            .external
            .as_deref()
            .and_then(|x| x.plant_forces());
        self.advance(t, &commands, plant_forces)?;
        if let Some(x) = io.sources.external.as_mut() {
            if let Some(l) = self.landings().get(landed) {
                x.report_landing(step, l.t_s, l.normal_speed_m_s);
            }
            let speeds = self.impacts()[struck.0..]
                .iter()
                .map(|i| (i.t_s, i.speed_m_s))
                .chain(
                    self.crane_impacts()[struck.1..]
                        .iter()
                        .map(|i| (i.t_s, i.speed_m_s)),
                );
            for (t_s, speed) in speeds {
                x.report_impact(step, t_s, speed);
            }
        }
        if let Some(x) = io.sources.external.as_mut() {
            x.pace(step);
        }
        if let (Some(hook), Some(_)) = (io.frames.as_mut(), self.frames.as_ref()) {
            self.sample_frames(hook)?;
        }
        Ok(())
    }

    /// The holding brakes over the step from `t_s`: each drive's brake is
    /// released while its command is away from neutral or the tool-point
    /// controller drives the crane, and applies once the command has been
    /// neutral for its delay (the count is state, saved with the twin).
    fn brakes(
        &self,
        t_s: f64,
        commands: &Commands,
    ) -> ([u64; MAX_DRIVES], crate::mechanics::Brakes) {
        let controlled = self.state.controller.as_ref().is_some_and(|c| {
            c.model().mode != crate::control::Mode::Off && t_s >= c.model().engage_s
        });
        let h = self.model.solver.mechanics_step_s;
        let mut brakes = crate::mechanics::Brakes::default();
        let mut counts = [0; MAX_DRIVES];
        for (((d, drive), neutral), was) in self
            .crane
            .drives
            .iter()
            .enumerate()
            .zip(counts.iter_mut())
            .zip(&self.state.brake_neutral_steps)
        {
            *neutral = *was;
            let Some(b) = drive.brake else { continue };
            *neutral = if controlled || commands[d].abs() > b.release_command {
                0
            } else {
                neutral.saturating_add(1)
            };
            // applied once neutral for the delay (counted in whole steps)
            let applied = *neutral as f64 * h >= b.apply_delay_s - 0.5 * h;
            let hold = applied.then_some(b.holding_torque_n_m);
            match drive.mechanism {
                crate::model::Mechanism::Slew => brakes.slew_n_m = hold,
                crate::model::Mechanism::Winch => brakes.winch_n_m = hold,
                crate::model::Mechanism::Cylinders(_) => {}
            }
        }
        (counts, brakes)
    }

    /// Advances the mechanics one step under the forces applied (the
    /// hydraulic state's at the step's start, [`Stepper::step`]) and the
    /// brakes, then the hydraulics along the motion the mechanics made (the
    /// exchange with the task), and keeps the task's answer: the hydraulic
    /// state at the end and the forces of the next step.
    ///
    /// With `plant_forces` (forces mode: a PLC computes the hydraulics) the
    /// drives' forces are those, each drive's to each of its units, and the
    /// twin's hydraulics are not advanced: their state stays as it was, and
    /// the samples' forces report the forces applied.
    fn advance(
        &mut self,
        t_s: f64,
        commands: &Commands,
        plant_forces: Option<[f64; crate::ipc::VALVES]>,
    ) -> Result<(), SimError> {
        let n = self.units.len();
        let start: [(f64, f64); MAX_UNITS] = std::array::from_fn(|i| match self.units.get(i) {
            Some(u) => self.state.mechanics.unit_kinematics(u),
            None => (0.0, 0.0),
        });
        let (neutral, brakes) = self.brakes(t_s, commands);
        let drives = self.state.brake_neutral_steps.len();
        self.state
            .brake_neutral_steps
            .copy_from_slice(&neutral[..drives]);
        let f: [f64; MAX_UNITS] =
            std::array::from_fn(|i| match (plant_forces, self.units.get(i)) {
                (Some(p), Some(u)) => p.get(u.drive).copied().unwrap_or(0.0),
                _ => self.now.units[i].force,
            });
        let m = &mut self.state.mechanics;
        m.hold(brakes);
        m.apply(self.units.iter().copied(), &f[..n]);
        // the vessels are kinematic: their poses at the end of the step are prescribed by the sea
        if !self.model.sea.is_still() {
            let next = self.sea.at(&self.model.sea, self.state.step + 1);
            m.set_vessel_motion(crate::mechanics::BaseMotion::from_motion(&next.vessel));
            if let Some(s) = next.supply {
                m.set_supply_pose(s.pose);
            }
        }
        m.step(t_s);
        if plant_forces.is_some() {
            for (sample, force) in self.now.units.iter_mut().zip(&f[..n]) {
                sample.force = *force;
            }
            self.state.step += 1;
            self.now.step = self.state.step;
            return Ok(());
        }
        let h = self.model.solver.mechanics_step_s;
        let mut inputs = [UnitInput::default(); MAX_UNITS];
        for (((i, unit), state), (position, _)) in inputs
            .iter_mut()
            .zip(&self.units)
            .zip(&self.state.hydraulics)
            .zip(start)
        {
            let (end_position, end_velocity) = self.state.mechanics.unit_kinematics(unit);
            *i = UnitInput {
                command: commands[unit.drive],
                position,
                velocity: (end_position - position) / h,
                end_position,
                end_velocity,
                state: *state,
            };
        }
        let step = self.state.step;
        let supply = self.state.supply_pressure_pa;
        let answer = if std::mem::take(&mut self.fault_next) {
            self.hydraulics.exchange_with_fault(step, &inputs[..n])
        } else {
            self.hydraulics.exchange(step, &inputs[..n], supply)
        };
        let answer = answer.map_err(|e| self.error(e))?;
        if answer.step != step || answer.status != 0 {
            return Err(self.error(task::LinkError::OutOfStep {
                expected: step,
                got: answer.step,
                status: answer.status,
            }));
        }
        for (s, o) in self.state.hydraulics.iter_mut().zip(&answer.units) {
            *s = o.state;
        }
        self.state.supply_pressure_pa = answer.supply.pressure_pa;
        self.state.step += 1;
        self.now = answer;
        self.now.step = self.state.step;
        Ok(())
    }

    fn sample_frames(&mut self, hook: &mut FrameHook<'_>) -> Result<(), SimError> {
        let dt = self.model.solver.mechanics_step_s;
        let step = self.state.step;
        let now = self.frame_poses();
        let (t0, t1) = ((step - 1) as f64 * dt, step as f64 * dt);
        let Some(clock) = self.frames.as_mut() else {
            return Ok(());
        };
        let mut failed = None;
        while frame_time(clock.next, clock.fps) <= t1 + 1e-12 {
            let t = frame_time(clock.next, clock.fps);
            let alpha = ((t - t0) / dt).clamp(0.0, 1.0);
            if let Err(e) = (hook.on_frame)(clock.next, t, &clock.previous.interpolate(&now, alpha))
            {
                failed = Some((e, t));
                break;
            }
            clock.next += 1;
        }
        clock.previous = now;
        match failed {
            None => Ok(()),
            Some((e, t)) => Err(SimError::Setup {
                time_s: t,
                step,
                message: format!("{e:#}"),
            }),
        }
    }
}
