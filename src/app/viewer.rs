//! `cranetwin view`: the interactive viewer. A winit window with a wgpu surface
//! and the clip renderer, an egui HMI (valve sliders, enable and program
//! toggles, readouts, live plots, status), keyboard and gamepad (gilrs) input.
//! The physics runs at its fixed step paced to the wall clock by an accumulator
//! with a clamped frame delta; the picture interpolates between the last two
//! physics states. Steps go through the same [`Stepper`] as headless runs (with
//! its divergence checks); the operator's valves are the last command source.
//! Reset and bookmarks restore a [`Snapshot`] of the state: no thread restarts.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::clip::{asset_files, frame_desc};
use crate::mechanics::CranePoses;
use crate::model::{CameraKind, CameraModel, Model};
use crate::render::Renderer;
use crate::sim::clock::FixedStepClock;
use crate::sim::commands::{CommandSources, ReplayLog};
use crate::sim::crane::{Snapshot, StepIo, Stepper};
use crate::sim::signals::Observation;

/// What `cranetwin view` was asked to do.
#[derive(Debug, Clone, Default)]
pub struct ViewRequest {
    /// Scene file.
    pub scene: PathBuf,
    /// glTF folder.
    pub assets: PathBuf,
    /// Window size [px].
    pub size: (u32, u32),
    /// Close after this many frames (scripted runs, tests).
    pub exit_after_frames: Option<u64>,
    /// Write a screenshot of the last frame here (with `exit_after_frames`) and
    /// where the screenshot key (P) saves when set.
    pub screenshot: Option<PathBuf>,
    /// Initial valve commands `(actuator index, u)` set from the command line.
    pub set_valves: Vec<(usize, f64)>,
    /// Slider moves at given frames `(frame, [(actuator index, u)])`, as an
    /// operator would make them (scripted sessions, tests).
    pub script: Vec<ScriptStep>,
    /// Start with the simulation running as fast as possible (scripted runs).
    pub fast: bool,
    /// Start paused (look at the scene before it runs; Space runs it).
    pub paused: bool,
    /// On exit, write the session's signals (since the last reset) as CSV.
    pub signals: Option<PathBuf>,
    /// On exit, write the session's valve commands by step, for `cranetwin run --replay`.
    pub log_commands: Option<PathBuf>,
    /// Record the session as an MP4 (frames at 30 per simulated second, without the HMI).
    pub record: Option<PathBuf>,
}

/// Frames per simulated second of `--record`.
const RECORD_FPS: u32 = 30;

const PLOT_SECONDS: f64 = 30.0;
/// How fast the jog keys move the tool-point target [m/s].
const JOG_SPEED_M_S: f64 = 0.5;
/// The longest wall time one frame may advance the simulation (a stall never makes it jump).
const MAX_FRAME_DELTA_S: f64 = 0.1;

/// One actuator's HMI state.
#[derive(Debug, Clone, Copy)]
struct ValveHmi {
    command: f64,
    enabled: bool,
    program: bool,
}

/// The orbit camera.
#[derive(Debug, Clone, Copy)]
struct Orbit {
    target: [f64; 3],
    distance: f64,
    azimuth: f64,
    elevation: f64,
    follow_tool: bool,
}

struct Gpu {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
    egui_renderer: egui_wgpu::Renderer,
    egui_state: egui_winit::State,
    can_copy: bool,
}

struct Sim {
    stepper: Stepper,
    /// The initial state (reset) and the operator's bookmark.
    initial: Snapshot,
    bookmark: Option<Snapshot>,
    previous: CranePoses,
    current: CranePoses,
    last: Option<Observation>,
    history: VecDeque<[f64; 10]>,
    warning: Option<String>,
    signals: crate::sim::Signals,
    command_log: ReplayLog,
    /// In compensate mode: the same scene with the controller off, stepped
    /// beside it with the same operator commands (the live efficiency's
    /// uncompensated reference).
    reference: Option<Stepper>,
}

/// The viewer application.
pub struct Viewer {
    req: ViewRequest,
    model: Arc<Model>,
    sim: Sim,
    valves: Vec<ValveHmi>,
    key_valves: Vec<f64>,
    pad_valves: Vec<f64>,
    /// Tool-point jog (scenes with `[control]`): on, and the held arrow /
    /// page keys per axis of the control frame (−1, 0, 1).
    jog: bool,
    jog_keys: [f64; 3],
    /// The controller switched on (its scene mode) or off by the operator.
    control_on: bool,
    /// Draw the overlays (the controller's target and path).
    overlays: bool,
    orbit: Orbit,
    presets: Vec<CameraModel>,
    clock: FixedStepClock,
    last_frame: Option<Instant>,
    paused: bool,
    single_step: bool,
    time_scale: f64,
    fast: bool,
    step_cost_us: f64,
    frame_time_ms: f64,
    frames: u64,
    help: bool,
    drag: Option<(MouseButton, (f64, f64))>,
    cursor: (f64, f64),
    gpu: Option<Gpu>,
    egui_ctx: egui::Context,
    gilrs: Option<gilrs::Gilrs>,
    screenshot_next: Option<PathBuf>,
    error: Option<anyhow::Error>,
    recorder: Option<super::clip::ClipSink>,
}

/// The compensation efficiency (vertical, horizontal) so far against the
/// reference stepped beside the session, once both have statistics.
fn live_efficiency(sim: &Sim) -> Option<(f64, f64)> {
    let t = sim.stepper.tracking()?;
    let r = sim.reference.as_ref()?.tracking()?;
    (t.samples > 0 && r.samples > 0).then(|| crate::control::efficiency(&t, &r))
}

fn new_sim(model: &Arc<Model>) -> Result<Sim> {
    let stepper = Stepper::new(Arc::clone(model))?;
    let poses = stepper.state().mechanics.poses();
    let initial = stepper.snapshot()?;
    let command_log = ReplayLog::for_crane(stepper.crane());
    let reference = match model.uncompensated() {
        Some(off) => Some(Stepper::new(Arc::new(off))?),
        None => None,
    };
    Ok(Sim {
        reference,
        stepper,
        initial,
        bookmark: None,
        previous: poses,
        current: poses,
        last: None,
        history: VecDeque::new(),
        warning: None,
        signals: crate::sim::Signals::for_table(&model.signals),
        command_log,
    })
}

impl Viewer {
    /// Loads the scene and prepares the simulation (the window opens on resume).
    pub fn new(req: ViewRequest) -> Result<Self> {
        let model = Arc::new(crate::scene::load(&req.scene)?);
        if !matches!(model.plant, crate::model::Plant::Crane(_)) {
            return Err(anyhow!(
                "the viewer needs a crane scene; `{}` is a bench",
                req.scene.display()
            ));
        }
        let sim = new_sim(&model)?;
        let drives = sim.stepper.crane().drives.len();
        // with a tool-point controller on, the valves follow it (the command
        // sources) until the operator takes one over
        let controlled = model
            .control
            .as_ref()
            .is_some_and(|c| c.mode != crate::control::Mode::Off);
        let mut valves = vec![
            ValveHmi {
                command: 0.0,
                enabled: true,
                program: controlled,
            };
            drives
        ];
        for (i, u) in &req.set_valves {
            if let Some(v) = valves.get_mut(*i) {
                v.command = u.clamp(-1.0, 1.0);
            }
        }
        let presets = model.render.cameras.clone();
        let gilrs = match gilrs::Gilrs::new() {
            Ok(g) => Some(g),
            Err(e) => {
                tracing::warn!("no gamepad support: {e}");
                None
            }
        };
        let (fast, paused) = (req.fast, req.paused);
        let clock = FixedStepClock::new(model.solver.mechanics_step_s, MAX_FRAME_DELTA_S);
        Ok(Self {
            req,
            model,
            sim,
            valves,
            key_valves: vec![0.0; drives],
            pad_valves: vec![0.0; drives],
            jog: false,
            jog_keys: [0.0; 3],
            control_on: controlled,
            overlays: true,
            orbit: Orbit {
                target: [-17.0, -6.0, 8.0],
                distance: 70.0,
                azimuth: (-140.0f64).to_radians(),
                elevation: 18f64.to_radians(),
                follow_tool: false,
            },
            presets,
            clock,
            last_frame: None,
            paused,
            single_step: false,
            time_scale: 1.0,
            fast,
            step_cost_us: 0.0,
            frame_time_ms: 0.0,
            frames: 0,
            help: false,
            drag: None,
            cursor: (0.0, 0.0),
            gpu: None,
            egui_ctx: egui::Context::default(),
            gilrs,
            screenshot_next: None,
            error: None,
            recorder: None,
        })
    }

    /// The operator's override of each drive: disabled valves are neutral, a
    /// valve on "program" follows the scene (`None`), otherwise keys, pad or
    /// slider (whichever is non-zero, in that order of precedence).
    fn overrides(&self) -> Vec<Option<f64>> {
        self.valves
            .iter()
            .zip(self.key_valves.iter().zip(&self.pad_valves))
            .map(|(v, (&key, &pad))| {
                if !v.enabled {
                    Some(0.0)
                } else if v.program {
                    None
                } else if key != 0.0 {
                    Some(key)
                } else if pad != 0.0 {
                    Some(pad)
                } else {
                    Some(v.command)
                }
            })
            .collect()
    }

    /// Takes `steps` steps through the stepper; stops (and pauses) at the first
    /// error, divergence included, as a headless run stops.
    fn take_steps(&mut self, steps: u64) -> Result<()> {
        if steps == 0 {
            return Ok(());
        }
        self.apply_jog();
        let overrides = self.overrides();
        let started = Instant::now();
        self.with_record_hook(|sim, hook| Self::run_steps(sim, hook, &overrides, steps))?;
        let per_step_us = started.elapsed().as_secs_f64() * 1e6 / steps as f64;
        self.step_cost_us = 0.9 * self.step_cost_us + 0.1 * per_step_us;
        self.sim.warning = self.sim.last.as_ref().and_then(|o| self.warning(o));
        Ok(())
    }

    /// Gives the controller the operator's mode and, while jogging, a target
    /// that moves at [`JOG_SPEED_M_S`] along the held keys' axes of the
    /// control frame (from where the target is now).
    fn apply_jog(&mut self) {
        let Some(scene_mode) = self.model.control.as_ref().map(|c| c.mode) else {
            return;
        };
        let t = self.sim.stepper.time_s();
        let (jog, keys, on) = (self.jog, self.jog_keys, self.control_on);
        let Some(c) = self.sim.stepper.controller_mut() else {
            return;
        };
        let mode = if on && scene_mode != crate::control::Mode::Off {
            scene_mode
        } else if on {
            // a scene with its controller off: hold in the vessel frame
            crate::control::Mode::Hold
        } else {
            crate::control::Mode::Off
        };
        if jog {
            let frame = if mode == crate::control::Mode::Hold {
                crate::control::Frame::Vessel
            } else {
                c.model().frame
            };
            c.remote(
                crate::control::Remote::Set {
                    mode,
                    frame,
                    position_m: c.target_at(t),
                    velocity_m_s: keys.map(|k| k * JOG_SPEED_M_S),
                },
                t,
            );
        } else {
            c.set_mode(mode);
        }
    }

    /// Calls `f` with the simulation and the frame hook of `--record` (frames at
    /// 30 per simulated second from the viewer's camera; none without `--record`).
    fn with_record_hook<R>(
        &mut self,
        f: impl FnOnce(&mut Sim, &mut crate::sim::FrameHook<'_>) -> R,
    ) -> R {
        let cam = self.camera();
        let model = Arc::clone(&self.model);
        let recorder = &mut self.recorder;
        let mut on_frame = |k: u64, t: f64, poses: &CranePoses| -> Result<()> {
            match recorder.as_mut() {
                Some(r) => r.frame_with_camera(&model, k, t, poses, &cam),
                None => Ok(()),
            }
        };
        let mut hook = crate::sim::FrameHook {
            fps: RECORD_FPS,
            on_frame: &mut on_frame,
        };
        f(&mut self.sim, &mut hook)
    }

    fn run_steps(
        sim: &mut Sim,
        hook: &mut crate::sim::FrameHook<'_>,
        overrides: &[Option<f64>],
        steps: u64,
    ) -> Result<()> {
        for _ in 0..steps {
            let step = sim.stepper.step_index();
            let mut io = StepIo {
                sources: CommandSources {
                    overrides: Some(overrides),
                    ..CommandSources::default()
                },
                signals: Some(&mut sim.signals),
                frames: Some(&mut *hook),
                last: false,
                observe: true,
            };
            sim.stepper.step(&mut io)?;
            if let Some(r) = sim.reference.as_mut() {
                r.step(&mut StepIo {
                    sources: CommandSources {
                        overrides: Some(overrides),
                        ..CommandSources::default()
                    },
                    signals: None,
                    frames: None,
                    last: false,
                    observe: false,
                })?;
            }
            sim.command_log.record(step, sim.stepper.last_commands());
            sim.previous = sim.current;
            sim.current = sim.stepper.frame_poses();
            sim.last = sim.stepper.observation().copied();
            if let Some(obs) = sim.last.filter(|_| step.is_multiple_of(10)) {
                Self::push_history(sim, &obs);
            }
        }
        Ok(())
    }

    fn push_history(sim: &mut Sim, obs: &Observation) {
        let d = obs.drives();
        let (main, knuckle) = (d[0], d[1]);
        sim.history.push_back([
            obs.t_s,
            main.position,
            knuckle.position,
            obs.slew_angle_rad.to_degrees(),
            main.sample.pressure_a_pa / 1e5,
            main.sample.pressure_b_pa / 1e5,
            knuckle.sample.pressure_a_pa / 1e5,
            knuckle.sample.pressure_b_pa / 1e5,
            main.sample.flow_a_m3_s * 60_000.0,
            knuckle.sample.flow_a_m3_s * 60_000.0,
        ]);
        while sim
            .history
            .front()
            .is_some_and(|h| h[0] < obs.t_s - PLOT_SECONDS)
        {
            sim.history.pop_front();
        }
    }

    /// What the operator must see: end stops, a slack rope, relief valves
    /// blowing, pressure above supply.
    fn warning(&self, obs: &Observation) -> Option<String> {
        let crane = self.sim.stepper.crane();
        let supply = self.model.hpu.supply_pressure_pa;
        if let Some(l) = &obs.load
            && l.rope_slack
            && !l.contact
        {
            return Some("hoist rope slack with the load in the air".into());
        }
        if let Some(c) = &obs.control
            && c.scale < 1.0
        {
            return Some(format!(
                "tool-point controller saturated: commands scaled to {:.0} %",
                c.scale * 100.0
            ));
        }
        for (d, o) in crane.drives.iter().zip(obs.drives()) {
            if let crate::hydraulics::ActuatorParams::Cylinder(c) =
                &self.model.actuators[d.actuator].params
                && o.position >= c.stroke_m - 0.005
            {
                return Some(format!("{} cylinders at their upper end stop", d.name));
            }
        }
        // a relief valve blowing says the circuit is at its limit (honest
        // saturation); without reliefs, a chamber above the supply is unphysical
        if let Some((o, d)) = obs
            .drives()
            .iter()
            .zip(&crane.drives)
            .find(|(o, _)| o.sample.relief_a_m3_s.max(o.sample.relief_b_m3_s) > 1e-6)
        {
            return Some(format!(
                "`{}` relief valve open ({:.1} L/min)",
                d.name,
                o.sample.relief_a_m3_s.max(o.sample.relief_b_m3_s) * 60_000.0
            ));
        }
        obs.drives()
            .iter()
            .zip(&crane.drives)
            .find(|(o, _)| o.sample.pressure_a_pa.max(o.sample.pressure_b_pa) > supply)
            .map(|(_, d)| {
                if self.model.actuators[d.actuator].params.limits().is_some() {
                    format!("`{}` is above the supply pressure", d.name)
                } else {
                    format!(
                        "`{}` is above the supply pressure (it has no relief valve)",
                        d.name
                    )
                }
            })
    }

    /// Advances the simulation for the frame: the clock gets the clamped wall
    /// delta × time scale and whole steps are taken.
    fn advance(&mut self, wall_dt: f64) {
        let steps = if self.single_step {
            self.single_step = false;
            1
        } else if self.paused {
            0
        } else if self.fast {
            self.clock.reset();
            200
        } else {
            self.clock.advance(wall_dt, self.time_scale)
        };
        if let Err(e) = self.take_steps(steps) {
            self.paused = true;
            self.clock.reset();
            self.sim.warning = Some(format!("{e:#}; the simulation is paused"));
        }
    }

    fn camera(&self) -> CameraModel {
        let o = &self.orbit;
        let target = if o.follow_tool {
            let p = self.sim.current.tool_point_m;
            [p.x, p.y, p.z]
        } else {
            o.target
        };
        let (c, s) = (o.elevation.cos(), o.elevation.sin());
        let eye = [
            target[0] + o.distance * c * o.azimuth.cos(),
            target[1] + o.distance * c * o.azimuth.sin(),
            target[2] + o.distance * s,
        ];
        CameraModel {
            name: "viewer".into(),
            kind: CameraKind::Fixed {
                eye_m: eye,
                target_m: target,
            },
            fov_rad: 45f64.to_radians(),
        }
    }

    fn apply_preset(&mut self, i: usize) {
        let Some(cam) = self.presets.get(i) else {
            return;
        };
        let (eye, target) = match cam.kind {
            CameraKind::Fixed { eye_m, target_m } => (eye_m, target_m),
            CameraKind::Orbit {
                target_m,
                distance_m,
                azimuth_rad,
                elevation_rad,
                ..
            } => {
                self.orbit = Orbit {
                    target: target_m,
                    distance: distance_m,
                    azimuth: azimuth_rad,
                    elevation: elevation_rad,
                    follow_tool: false,
                };
                return;
            }
            CameraKind::Follow {
                offset_m,
                target: crate::model::FollowTarget::Tool,
            } => {
                let d = (offset_m[0].powi(2) + offset_m[1].powi(2) + offset_m[2].powi(2)).sqrt();
                self.orbit = Orbit {
                    target: self.orbit.target,
                    distance: d,
                    azimuth: offset_m[1].atan2(offset_m[0]),
                    elevation: (offset_m[2] / d).asin(),
                    follow_tool: true,
                };
                return;
            }
            // a hook, supply-deck or cabin preset places the camera where it
            // is now (the viewer's orbit camera follows the tool point only)
            CameraKind::Follow { .. } | CameraKind::Cabin => {
                let c = super::clip::camera_at(cam, 0.0, &self.sim.current);
                let f = |v: glam::Vec3| [f64::from(v.x), f64::from(v.y), f64::from(v.z)];
                (f(c.eye_m), f(c.target_m))
            }
        };
        let d = [eye[0] - target[0], eye[1] - target[1], eye[2] - target[2]];
        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1.0);
        self.orbit = Orbit {
            target,
            distance: dist,
            azimuth: d[1].atan2(d[0]),
            elevation: (d[2] / dist).asin(),
            follow_tool: false,
        };
    }

    /// Back to the initial state, without restarting anything; the session's
    /// signals and command log start again.
    fn reset(&mut self) -> Result<()> {
        let initial = self.sim.initial.clone();
        self.jump_to(&initial)?;
        self.sim.signals.truncate(0);
        self.sim.command_log = ReplayLog::for_crane(self.sim.stepper.crane());
        Ok(())
    }

    /// Saves the state as the bookmark.
    fn save_bookmark(&mut self) -> Result<()> {
        self.sim.bookmark = Some(self.sim.stepper.snapshot()?);
        Ok(())
    }

    /// Returns to the bookmark. The signals and command log are cut back to
    /// it, so they stay one timeline that `run --replay` reproduces.
    fn goto_bookmark(&mut self) -> Result<()> {
        let Some(b) = self.sim.bookmark.clone() else {
            return Err(anyhow!("no bookmark yet (B saves one)"));
        };
        self.jump_to(&b)?;
        let per_row = self.model.solver.mechanics_steps_per_output;
        self.sim.signals.truncate(b.step.div_ceil(per_row) as usize);
        self.sim.command_log.truncate_from(b.step);
        Ok(())
    }

    fn jump_to(&mut self, snap: &Snapshot) -> Result<()> {
        self.sim.stepper.restore(snap)?;
        // the statistics (and the live efficiency) start again from here, the
        // reference from the same state
        self.sim.stepper.restart_tracking();
        if let Some(r) = self.sim.reference.as_mut() {
            // the reference keeps its own controller (off): the state's is the session's
            let own = r.controller().cloned();
            r.restore(snap)?;
            r.set_controller(own);
            r.restart_tracking();
        }
        if self.recorder.is_some() {
            self.with_record_hook(|sim, hook| sim.stepper.begin_frames(hook))?;
        }
        let poses = self.sim.stepper.frame_poses();
        self.sim.previous = poses;
        self.sim.current = poses;
        self.sim.last = None;
        self.sim.history.clear();
        self.sim.warning = None;
        self.clock.reset();
        Ok(())
    }

    fn key(&mut self, key: &Key, pressed: bool) {
        let valve_key = |c: &str| -> Option<(usize, f64)> {
            match c {
                "q" => Some((0, 1.0)),
                "a" => Some((0, -1.0)),
                "w" => Some((1, 1.0)),
                "s" => Some((1, -1.0)),
                "e" => Some((2, 1.0)),
                "d" => Some((2, -1.0)),
                "u" => Some((3, 1.0)),
                "j" => Some((3, -1.0)),
                _ => None,
            }
        };
        match key {
            Key::Character(c) => {
                let c = c.to_lowercase();
                if let Some((k, u)) = valve_key(&c)
                    && let Some(v) = self.key_valves.get_mut(k)
                {
                    *v = if pressed { u } else { 0.0 };
                    return;
                }
                if !pressed {
                    return;
                }
                match c.as_str() {
                    "n" => self.single_step = true,
                    "r" => {
                        if let Err(e) = self.reset() {
                            self.sim.warning = Some(format!("{e:#}"));
                        }
                    }
                    "b" => {
                        if let Err(e) = self.save_bookmark() {
                            self.sim.warning = Some(format!("{e:#}"));
                        }
                    }
                    "g" => {
                        if let Err(e) = self.goto_bookmark() {
                            self.sim.warning = Some(format!("{e:#}"));
                        }
                    }
                    "f" => self.orbit.follow_tool = !self.orbit.follow_tool,
                    "h" => self.help = !self.help,
                    "p" => {
                        self.screenshot_next =
                            Some(self.req.screenshot.clone().unwrap_or_else(|| {
                                PathBuf::from(format!("cranetwin-{:06}.png", self.frames))
                            }))
                    }
                    "+" | "=" => self.time_scale = (self.time_scale * 2.0).min(10.0),
                    "-" => self.time_scale = (self.time_scale / 2.0).max(0.1),
                    "x" => self.fast = !self.fast,
                    d if d.len() == 1 && d.as_bytes()[0].is_ascii_digit() && d != "0" => {
                        self.apply_preset((d.as_bytes()[0] - b'1') as usize)
                    }
                    _ => {}
                }
            }
            Key::Named(
                n @ (NamedKey::ArrowLeft
                | NamedKey::ArrowRight
                | NamedKey::ArrowUp
                | NamedKey::ArrowDown
                | NamedKey::PageUp
                | NamedKey::PageDown),
            ) => {
                let (axis, sign) = match n {
                    NamedKey::ArrowRight => (0, 1.0),
                    NamedKey::ArrowLeft => (0, -1.0),
                    NamedKey::ArrowUp => (1, 1.0),
                    NamedKey::ArrowDown => (1, -1.0),
                    NamedKey::PageUp => (2, 1.0),
                    _ => (2, -1.0),
                };
                self.jog_keys[axis] = if pressed { sign } else { 0.0 };
            }
            Key::Named(NamedKey::Space) if pressed => self.paused = !self.paused,
            Key::Named(NamedKey::F1) if pressed => self.help = !self.help,
            _ => {}
        }
    }

    fn poll_gamepad(&mut self) {
        let Some(g) = self.gilrs.as_mut() else { return };
        // drain events: connects and disconnects (hot-plug) update the gamepad list
        while let Some(ev) = g.next_event() {
            if let gilrs::EventType::Disconnected = ev.event {
                self.pad_valves.fill(0.0);
            }
        }
        let dead = |v: f32| if v.abs() < 0.15 { 0.0 } else { f64::from(v) };
        if let Some((_, pad)) = g.gamepads().next() {
            // the thesis' layout: left stick main boom (y) and slew (x), right
            // stick knuckle (y); the winch on the triggers (right hauls in)
            let trigger = |b: gilrs::Button| pad.button_data(b).map_or(0.0, |d| d.value());
            let axes = [
                dead(pad.value(gilrs::Axis::LeftStickY)),
                dead(pad.value(gilrs::Axis::RightStickY)),
                dead(pad.value(gilrs::Axis::LeftStickX)),
                dead(trigger(gilrs::Button::RightTrigger2) - trigger(gilrs::Button::LeftTrigger2)),
            ];
            for (v, a) in self.pad_valves.iter_mut().zip(axes) {
                *v = a;
            }
        }
    }

    fn ui(&mut self, root: &mut egui::Ui) {
        let ctx = root.ctx().clone();
        let t = self.sim.stepper.time_s();
        egui::Panel::top("status").show(root, |ui| {
            ui.horizontal(|ui| {
                let rtf = if self.paused { 0.0 } else { self.time_scale };
                ui.label(format!(
                    "t = {t:8.3} s   {}   speed {}   step cost {:.1} µs   frame {:.1} ms",
                    if self.paused { "PAUSED" } else { "running" },
                    if self.fast {
                        "as fast as possible".to_string()
                    } else {
                        format!("{rtf:.2}×")
                    },
                    self.step_cost_us,
                    self.frame_time_ms
                ));
                if let Some(w) = &self.sim.warning {
                    ui.colored_label(egui::Color32::from_rgb(230, 80, 40), format!("⚠ {w}"));
                }
            });
        });
        egui::Panel::left("hmi").default_size(330.0).show(root, |ui| {
            ui.heading("Valves");
            let last = self.sim.last;
            let drives = self.sim.stepper.crane().drives.clone();
            for (k, drive) in drives.iter().enumerate() {
                ui.separator();
                ui.label(egui::RichText::new(&drive.name).strong());
                let v = &mut self.valves[k];
                ui.horizontal(|ui| {
                    ui.add(egui::Slider::new(&mut v.command, -1.0..=1.0).text("u"));
                    ui.add(egui::DragValue::new(&mut v.command).speed(0.01).range(-1.0..=1.0));
                });
                ui.horizontal(|ui| {
                    ui.checkbox(&mut v.enabled, "enabled");
                    ui.checkbox(&mut v.program, "program");
                    if ui.button("neutral").clicked() {
                        v.command = 0.0;
                    }
                });
                if let Some(obs) = &last {
                    let i = &obs.drives()[k];
                    let f = &i.sample;
                    let (pos, vel, force) = if drive.mechanism.is_rotary() {
                        (
                            format!("{:.2}°", i.position.to_degrees()),
                            format!("{:.3}°/s", i.velocity.to_degrees()),
                            format!("{:.1} kN·m", f.force / 1e3),
                        )
                    } else {
                        (
                            format!("{:.4} m", i.position),
                            format!("{:.4} m/s", i.velocity),
                            format!("{:.1} kN", f.force / 1e3),
                        )
                    };
                    ui.label(format!(
                        "x {pos}   v {vel}   F {force}\np_A {:.1} bar   p_B {:.1} bar\nQ_A {:.1} L/min   Q_B {:.1} L/min",
                        f.pressure_a_pa / 1e5,
                        f.pressure_b_pa / 1e5,
                        f.flow_a_m3_s * 60_000.0,
                        f.flow_b_m3_s * 60_000.0
                    ));
                }
            }
            ui.separator();
            let m = &self.sim.stepper.state().mechanics;
            ui.label(format!(
                "boom θ1 {:.2}°   jib φ {:.2}°   slew {:.2}°",
                m.boom_angle_rad().to_degrees(),
                m.jib_angle_rad().to_degrees(),
                m.slew().0.to_degrees()
            ));
            if let Some(l) = last.as_ref().and_then(|o| o.load) {
                ui.separator();
                ui.label(egui::RichText::new("hoist").strong());
                ui.label(format!(
                    "rope {:.2} m   tension {:.1} kN{}\nhook z {:.2} m (vessel {:.2} m)   {}",
                    l.rope_length_m,
                    l.rope_tension_n / 1e3,
                    if l.rope_slack { " (slack)" } else { "" },
                    l.hook_m[2],
                    l.hook_vessel_m[2],
                    if l.contact { "on a deck" } else { "in the air" }
                ));
                if let Some(land) = self.sim.stepper.landings().last() {
                    ui.label(format!(
                        "landed at t = {:.2} s: {:.3} m/s onto the {}, peak tension {:.1} kN",
                        land.t_s,
                        land.normal_speed_m_s,
                        land.deck.name(),
                        land.peak_tension_n / 1e3
                    ));
                }
            }
            if let (Some(c), Some(o)) = (&self.model.control, last.as_ref().and_then(|o| o.control))
            {
                ui.separator();
                ui.label(egui::RichText::new("tool-point control").strong());
                ui.horizontal(|ui| {
                    ui.checkbox(&mut self.control_on, "controller on");
                    ui.checkbox(&mut self.overlays, "show the target and path");
                    ui.checkbox(
                        &mut self.jog,
                        "jog the target (arrows: x, y; PgUp/PgDn: z; 0.5 m/s in the control frame)",
                    );
                });
                let e = o.error_m;
                // the live mode and frame (the operator or a jog may have changed them)
                let (mode, frame) = self
                    .sim
                    .stepper
                    .controller()
                    .map_or((c.mode, c.frame), |k| (k.model().mode, k.model().frame));
                ui.label(format!(
                    "{:?} in the {:?} frame   error {:.1} cm (x {:.1}, y {:.1}, z {:.1})\ntarget ({:.2}, {:.2}, {:.2}) m world   command scale {:.2}{}",
                    mode,
                    frame,
                    (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt() * 100.0,
                    e[0] * 100.0,
                    e[1] * 100.0,
                    e[2] * 100.0,
                    o.target_world_m[0],
                    o.target_world_m[1],
                    o.target_world_m[2],
                    o.scale,
                    if o.scale < 1.0 { " (saturated)" } else { "" }
                ));
                if let Some(t) = self.sim.stepper.tracking() {
                    ui.label(format!(
                        "so far: RMS {:.1} cm, max {:.1} cm",
                        t.rms_norm_m() * 100.0,
                        t.max_m * 100.0
                    ));
                }
                if let Some((v, h)) = live_efficiency(&self.sim) {
                    ui.label(format!(
                        "compensation efficiency so far: vertical {:.1} %, horizontal {:.1} % (against the same session with the controller off)",
                        v * 100.0,
                        h * 100.0
                    ));
                }
            }
            if self.model.hpu.pump.is_some()
                && let Some(o) = &last
            {
                ui.label(format!(
                    "supply {:.1} bar   pump {:.0} L/min   {:.0} kW",
                    o.supply.pressure_pa / 1e5,
                    o.supply.pump_flow_m3_s * 60_000.0,
                    o.supply.pressure_pa * o.supply.pump_flow_m3_s / 1e3
                ));
            }
            ui.separator();
            ui.horizontal(|ui| {
                if ui.button(if self.paused { "run" } else { "pause" }).clicked() {
                    self.paused = !self.paused;
                }
                if ui.button("step").clicked() {
                    self.single_step = true;
                }
                if ui.button("reset").clicked()
                    && let Err(e) = self.reset()
                {
                    self.sim.warning = Some(format!("{e:#}"));
                }
                if ui.button("bookmark").clicked()
                    && let Err(e) = self.save_bookmark()
                {
                    self.sim.warning = Some(format!("{e:#}"));
                }
                if ui
                    .add_enabled(self.sim.bookmark.is_some(), egui::Button::new("go to bookmark"))
                    .clicked()
                    && let Err(e) = self.goto_bookmark()
                {
                    self.sim.warning = Some(format!("{e:#}"));
                }
            });
            ui.add(egui::Slider::new(&mut self.time_scale, 0.1..=10.0).logarithmic(true).text("time scale"));
            ui.checkbox(&mut self.fast, "as fast as possible");
            ui.checkbox(&mut self.orbit.follow_tool, "follow the tool point");
        });
        egui::Panel::bottom("plots")
            .default_size(190.0)
            .show(root, |ui| {
                let h = &self.sim.history;
                let line = |j: usize, name: &str| {
                    egui_plot::Line::new(
                        name.to_string(),
                        egui_plot::PlotPoints::from_iter(h.iter().map(|r| [r[0], r[j]])),
                    )
                };
                ui.columns(3, |cols| {
                    egui_plot::Plot::new("strokes")
                        .height(160.0)
                        .legend(egui_plot::Legend::default())
                        .show(&mut cols[0], |p| {
                            p.line(line(1, "main x [m]"));
                            p.line(line(2, "knuckle x [m]"));
                        });
                    egui_plot::Plot::new("pressures")
                        .height(160.0)
                        .legend(egui_plot::Legend::default())
                        .show(&mut cols[1], |p| {
                            p.line(line(4, "main p_A [bar]"));
                            p.line(line(5, "main p_B [bar]"));
                            p.line(line(6, "knuckle p_A [bar]"));
                            p.line(line(7, "knuckle p_B [bar]"));
                        });
                    egui_plot::Plot::new("flows")
                        .height(160.0)
                        .legend(egui_plot::Legend::default())
                        .show(&mut cols[2], |p| {
                            p.line(line(8, "main Q_A [L/min]"));
                            p.line(line(9, "knuckle Q_A [L/min]"));
                            p.line(line(3, "slew [deg]"));
                        });
                });
            });
        if self.help {
            egui::Window::new("Keys").collapsible(false).show(&ctx, |ui| {
                ui.label(
                    "Q / A   main boom valve + / −\nW / S   knuckle valve + / −\nE / D   slew valve + / −\nU / J   winch haul in / pay out\n\
                     Space   pause        N   single step      R   reset\nB       bookmark     G   go to the bookmark\n+ / −   time scale   X   as fast as possible\n\
                     1–9     camera presets   F   follow the tool point\nP       screenshot       H / F1   this help\n\
                     Arrows, PgUp / PgDn   jog the tool-point target (with [control] and \"jog\" ticked)\n\
                     Mouse: left drag orbit, right drag pan, wheel zoom\n\
                     Gamepad: left stick main (y) and slew (x), right stick knuckle (y), triggers winch",
                );
            });
        }
    }

    fn init_gpu(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let (w, h) = self.req.size;
        let window = Arc::new(
            event_loop
                .create_window(
                    Window::default_attributes()
                        .with_title(format!("cranetwin — {}", self.model.name))
                        .with_inner_size(winit::dpi::PhysicalSize::new(w, h)),
                )
                .context("cannot open a window (is a display available? try xvfb-run)")?,
        );
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN,
            ..wgpu::InstanceDescriptor::new_with_display_handle(Box::new(
                event_loop.owned_display_handle(),
            ))
        });
        let surface = instance
            .create_surface(window.clone())
            .context("cannot create the window surface")?;
        let (adapter, device, queue) = crate::render::open_device(&instance, Some(&surface))?;
        let caps = surface.get_capabilities(&adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| f.is_srgb())
            .or(caps.formats.first().copied())
            .ok_or_else(|| anyhow!("the window surface offers no format"))?;
        let can_copy = caps.usages.contains(wgpu::TextureUsages::COPY_SRC);
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | if can_copy {
                    wgpu::TextureUsages::COPY_SRC
                } else {
                    wgpu::TextureUsages::empty()
                },
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            // the renderer encodes sRGB itself and draws into a plain view
            view_formats: vec![format.remove_srgb_suffix()],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&device, &config);
        let view_format = format.remove_srgb_suffix();
        let egui_renderer =
            egui_wgpu::Renderer::new(&device, view_format, egui_wgpu::RendererOptions::default());
        let renderer = Renderer::with_device(
            (device, queue, adapter.get_info()),
            (config.width, config.height),
            &asset_files(&self.req.assets),
            view_format,
            self.model.render.quality,
        )?;
        tracing::info!("viewer on {}", renderer.adapter_name());
        let egui_state = egui_winit::State::new(
            self.egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            None,
        );
        self.gpu = Some(Gpu {
            window,
            surface,
            config,
            renderer,
            egui_renderer,
            egui_state,
            can_copy,
        });
        Ok(())
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let now = Instant::now();
        let wall_dt = self.last_frame.map_or(0.0, |l| (now - l).as_secs_f64());
        self.last_frame = Some(now);
        self.frame_time_ms = 0.9 * self.frame_time_ms + 0.1 * wall_dt * 1e3;
        self.poll_gamepad();
        let frame = self.frames;
        for (_, moves) in self.req.script.iter().filter(|(f, _)| *f == frame) {
            for &(i, u) in moves {
                if let Some(v) = self.valves.get_mut(i) {
                    v.command = u;
                }
            }
        }
        self.advance(wall_dt);
        let alpha = self.clock.alpha();
        let mut poses = self.sim.previous.interpolate(&self.sim.current, alpha);
        if !self.overlays {
            poses.target_m = None;
        }
        let t = self.sim.stepper.time_s();
        let desc = frame_desc(&self.model, &poses, t, &self.camera());

        let Some(gpu) = self.gpu.as_mut() else {
            return Ok(());
        };
        let raw = gpu.egui_state.take_egui_input(&gpu.window);
        let ctx = self.egui_ctx.clone();
        let mut output = ctx.run_ui(raw, |ui| self.ui(ui));
        let Some(gpu) = self.gpu.as_mut() else {
            return Ok(());
        };
        gpu.egui_state
            .handle_platform_output(&gpu.window, output.platform_output);
        let jobs = ctx.tessellate(output.shapes, output.pixels_per_point);

        let device = gpu.renderer.device().clone();
        let queue = gpu.renderer.queue().clone();
        // textures first: a frame that cannot be drawn still keeps egui's atlas current
        let mut textures = std::mem::take(&mut output.textures_delta);
        for (id, deltas) in &textures.set {
            for delta in deltas {
                gpu.egui_renderer
                    .update_texture(&device, &queue, *id, delta);
            }
        }
        let free = std::mem::take(&mut textures.free);
        textures.clear();
        let frame = match gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            _ => {
                for id in &free {
                    gpu.egui_renderer.free_texture(id);
                }
                gpu.surface.configure(gpu.renderer.device(), &gpu.config);
                return Ok(());
            }
        };
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(gpu.config.format.remove_srgb_suffix()),
            ..Default::default()
        });
        let mut enc = device.create_command_encoder(&Default::default());
        gpu.renderer.encode(&desc, &mut enc, &view)?;
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [gpu.config.width, gpu.config.height],
            pixels_per_point: output.pixels_per_point,
        };
        let extra = gpu
            .egui_renderer
            .update_buffers(&device, &queue, &mut enc, &jobs, &screen);
        {
            let pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("hmi"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            gpu.egui_renderer
                .render(&mut pass.forget_lifetime(), &jobs, &screen);
        }
        for id in &free {
            gpu.egui_renderer.free_texture(id);
        }
        self.frames += 1;
        let last_frame = self.req.exit_after_frames.is_some_and(|n| self.frames >= n);
        let shot = match (&self.screenshot_next, last_frame) {
            (Some(p), _) => Some(p.clone()),
            (None, true) => self.req.screenshot.clone(),
            _ => None,
        };
        let readback = shot.as_ref().filter(|_| gpu.can_copy).map(|_| {
            let (w, h) = (gpu.config.width, gpu.config.height);
            let row = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
                * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
            let buf = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("screenshot"),
                size: u64::from(row) * u64::from(h),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            enc.copy_texture_to_buffer(
                frame.texture.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &buf,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row),
                        rows_per_image: Some(h),
                    },
                },
                frame.texture.size(),
            );
            (buf, row, w, h)
        });
        queue.submit(extra.into_iter().chain([enc.finish()]));
        if let (Some(path), Some((buf, row, w, h))) = (&shot, readback) {
            let slice = buf.slice(..);
            slice.map_async(wgpu::MapMode::Read, |_| {});
            device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| anyhow!("screenshot: {e}"))?;
            let data = slice
                .get_mapped_range()
                .map_err(|e| anyhow!("screenshot: {e}"))?;
            let bgra = matches!(
                gpu.config.format,
                wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
            );
            let mut rgb = Vec::with_capacity((w * h * 3) as usize);
            for y in 0..h as usize {
                for px in data[y * row as usize..y * row as usize + w as usize * 4].chunks_exact(4)
                {
                    if bgra {
                        rgb.extend_from_slice(&[px[2], px[1], px[0]]);
                    } else {
                        rgb.extend_from_slice(&px[..3]);
                    }
                }
            }
            drop(data);
            crate::output::write_png_rgb(path, w, h, &rgb)?;
            println!("screenshot {}", path.display());
        } else if let Some(path) = &shot {
            tracing::warn!(
                "this surface cannot be read back; no screenshot {}",
                path.display()
            );
        }
        self.screenshot_next = None;
        queue.present(frame);
        let idle = self.idle();
        if last_frame {
            event_loop.exit();
        } else if !idle && let Some(gpu) = self.gpu.as_ref() {
            gpu.window.request_redraw();
        }
        Ok(())
    }
}

impl Viewer {
    /// Paused and not scripted: draw only when something happens, so a paused
    /// viewer costs (almost) no CPU.
    fn idle(&self) -> bool {
        self.paused && !self.single_step && self.req.exit_after_frames.is_none()
    }
}

impl ApplicationHandler for Viewer {
    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if self.idle() {
            // look at the gamepad a few times a second; draw on events only
            event_loop.set_control_flow(ControlFlow::WaitUntil(
                Instant::now() + Duration::from_millis(100),
            ));
        } else {
            event_loop.set_control_flow(ControlFlow::Poll);
        }
    }

    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_none()
            && let Err(e) = self.init_gpu(event_loop)
        {
            self.error = Some(e);
            event_loop.exit();
            return;
        }
        event_loop.set_control_flow(ControlFlow::Poll);
        if let Some(g) = &self.gpu {
            g.window.request_redraw();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let consumed = match self.gpu.as_mut() {
            Some(g) => g.egui_state.on_window_event(&g.window, &event).consumed,
            None => false,
        };
        // a paused viewer redraws on input (the HMI must answer)
        if !matches!(event, WindowEvent::RedrawRequested)
            && let Some(g) = &self.gpu
        {
            g.window.request_redraw();
        }
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(g) = self.gpu.as_mut() {
                    g.config.width = size.width.max(1);
                    g.config.height = size.height.max(1);
                    g.surface.configure(g.renderer.device(), &g.config);
                    g.renderer.resize(g.config.width, g.config.height);
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(event_loop) {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
            WindowEvent::KeyboardInput { event, .. } if !consumed => {
                self.key(&event.logical_key, event.state == ElementState::Pressed);
            }
            WindowEvent::MouseInput { state, button, .. } if !consumed => {
                self.drag = (state == ElementState::Pressed).then_some((button, self.cursor));
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (x, y) = (position.x, position.y);
                if let Some((button, (x0, y0))) = self.drag {
                    let (dx, dy) = (x - x0, y - y0);
                    match button {
                        MouseButton::Left => {
                            self.orbit.azimuth -= dx * 0.005;
                            self.orbit.elevation =
                                (self.orbit.elevation + dy * 0.005).clamp(-0.2, 1.5);
                        }
                        MouseButton::Right | MouseButton::Middle => {
                            let k = self.orbit.distance * 0.0015;
                            let (s, c) = self.orbit.azimuth.sin_cos();
                            self.orbit.target[0] += k * (dx * s - dy * c * 0.0);
                            self.orbit.target[1] += k * (-dx * c);
                            self.orbit.target[2] += k * dy;
                            self.orbit.follow_tool = false;
                        }
                        _ => {}
                    }
                    self.drag = Some((button, (x, y)));
                }
                self.cursor = (x, y);
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(y),
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                self.orbit.distance = (self.orbit.distance * (1.0 - 0.1 * lines)).clamp(3.0, 600.0);
            }
            _ => {}
        }
    }
}

/// Runs the viewer until its window closes (or its scripted frames are done).
pub fn view(req: ViewRequest) -> Result<()> {
    let event_loop =
        EventLoop::new().context("cannot connect to a display (set DISPLAY, or use xvfb-run)")?;
    let mut viewer = Viewer::new(req)?;
    if let Some(path) = viewer.req.record.clone() {
        let cam = viewer.camera();
        let (w, h) = viewer.req.size;
        let clip = super::clip::ClipRequest {
            frames_dir: None,
            video: Some(path),
            fps: RECORD_FPS,
            width: w - w % 2,
            height: h - h % 2,
            quality: viewer.model.render.quality,
        };
        viewer.recorder = Some(super::clip::ClipSink::start(
            &cam,
            &clip,
            &viewer.req.assets,
        )?);
        // frame sampling starts at the initial state
        let initial = viewer.sim.initial.clone();
        viewer.jump_to(&initial)?;
    }
    event_loop
        .run_app(&mut viewer)
        .context("the window's event loop failed")?;
    if let Some(mut r) = viewer.recorder.take() {
        r.finish()?;
        if let Some(p) = &viewer.req.record {
            println!("wrote {} ({} frames)", p.display(), r.frames);
        }
    }
    if let Some(path) = &viewer.req.signals {
        crate::output::write_atomic(
            path,
            viewer
                .sim
                .signals
                .to_csv_at(crate::sim::signals::CsvPrecision::default())
                .as_bytes(),
        )?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &viewer.req.log_commands {
        crate::output::write_atomic(path, viewer.sim.command_log.to_csv().as_bytes())?;
        println!("wrote {}", path.display());
    }
    match viewer.error.take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Slider moves at one frame: `(frame, [(actuator index, u)])`.
pub type ScriptStep = (u64, Vec<(usize, f64)>);

/// Parses `10:main=0.8;25:main=0,slew=-1` into slider moves by frame.
pub fn parse_script(text: &str) -> Result<Vec<ScriptStep>> {
    let mut out = Vec::new();
    for item in text.split(';').map(str::trim).filter(|s| !s.is_empty()) {
        let (frame, valves) = item.split_once(':').ok_or_else(|| {
            anyhow!(
                "--script `{}` must look like 10:main=0.5",
                crate::output::escape(item)
            )
        })?;
        let frame: u64 = frame.trim().parse().map_err(|_| {
            anyhow!(
                "--script `{}`: `{}` is not a frame number",
                crate::output::escape(item),
                crate::output::escape(frame.trim())
            )
        })?;
        out.push((frame, parse_valves(valves)?));
    }
    Ok(out)
}

/// Parses `main=0.8,slew=-0.5` into (actuator index, command) pairs.
pub fn parse_valves(text: &str) -> Result<Vec<(usize, f64)>> {
    let mut out = Vec::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| anyhow!("--set `{item}` must look like main=0.5"))?;
        let names: Vec<&str> = crate::model::CRANE_DRIVES.iter().map(|d| d.name).collect();
        let index = names
            .iter()
            .position(|a| *a == name.trim())
            .ok_or_else(|| {
                anyhow!(
                    "--set: no actuator `{}` ({})",
                    crate::output::escape(name.trim()),
                    names.join(", ")
                )
            })?;
        let u: f64 = value
            .trim()
            .parse()
            .map_err(|_| anyhow!("--set `{item}`: `{value}` is not a number"))?;
        if !(u.is_finite() && (-1.0..=1.0).contains(&u)) {
            return Err(anyhow!(
                "--set `{item}`: a valve command must be in [-1, 1]"
            ));
        }
        out.push((index, u));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_live_efficiency_is_the_headless_runs() {
        // the viewer's session stepped without a window and without operator
        // input: its live efficiency must be what `cranetwin run` reports for
        // the same scene and duration (computed there by a reference run on
        // its own thread through sim::run)
        let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes/compensation_tool_point.toml");
        let model = Arc::new(crate::scene::load(&scene).expect("scene"));
        let mut sim = new_sim(&model).expect("sim");
        let mut on_frame = |_: u64, _: f64, _: &CranePoses| -> Result<()> { Ok(()) };
        let mut hook = crate::sim::FrameHook {
            fps: RECORD_FPS,
            on_frame: &mut on_frame,
        };
        let overrides = vec![None; sim.stepper.crane().drives.len()];
        let steps = 20_000;
        Viewer::run_steps(&mut sim, &mut hook, &overrides, steps).expect("steps");
        let (v, h) = live_efficiency(&sim).expect("efficiency");
        let run = crate::app::run(&crate::app::RunRequest {
            scene,
            duration_s: Some(steps as f64 * model.solver.mechanics_step_s),
            ..crate::app::RunRequest::default()
        })
        .expect("run");
        let (rv, rh) = crate::control::efficiency(
            run.signals.tracking.as_ref().expect("tracking"),
            run.reference_tracking.as_ref().expect("reference"),
        );
        // (the headless run also counts its final row's step: ≈ 4e-6 apart)
        assert!(
            (v - rv).abs() < 1e-4 && (h - rh).abs() < 1e-4,
            "live {v} {h}, headless {rv} {rh}"
        );
        // and it is an efficiency, not a constant: the sea is being cancelled
        assert!(v > 0.9 && h > 0.8, "{v} {h}");
    }
}
