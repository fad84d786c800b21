//! `cranetwin view`: the interactive viewer. A winit window with a wgpu surface
//! and the clip renderer, an egui HMI (valve sliders, enable and program
//! toggles, readouts, live plots, status), keyboard and gamepad (gilrs) input.
//! The physics runs at its fixed step paced to the wall clock by an accumulator
//! (a frame is owed its whole wall time up to a 1 s stall, within a 50 ms
//! compute budget; the status line shows the speed achieved); the picture
//! interpolates between the last two physics states. Steps go through the same [`Stepper`] as headless runs (with
//! its divergence checks); the operator's valves are the last command source.
//! Reset and bookmarks restore a [`Snapshot`] of the state: no thread restarts.
//! (Over 800 lines: the session — its state, stepping and window events — is
//! one struct's; input, the HMI and the GPU side are apart.)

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

mod gpu;
mod hmi;
mod input;

pub use input::{ScriptStep, parse_script, parse_valves};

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
    /// Closes the window as its close button does when set (SIGINT, SIGTERM):
    /// the session's outputs are written.
    pub interrupt: Option<Arc<std::sync::atomic::AtomicBool>>,
}

/// Frames per simulated second of `--record`.
const RECORD_FPS: u32 = 30;

const PLOT_SECONDS: f64 = 30.0;
/// How fast the jog keys move the tool-point target [m/s].
const JOG_SPEED_M_S: f64 = 0.5;
use crate::sim::clock::MAX_FRAME_DELTA_S;
/// Wall time a frame may spend stepping; beyond it the backlog is dropped and
/// the status line shows the speed achieved falling behind the setting.
const FRAME_STEP_BUDGET_S: f64 = 0.05;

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
    /// The speed achieved (simulated over wall time), for the status line.
    speed: crate::sim::clock::SpeedMeter,
    /// When the session began (the meter's wall clock).
    began: Instant,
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
        let outputs: Vec<(&str, &std::path::Path)> = [
            ("--signals", req.signals.as_ref()),
            ("--log-commands", req.log_commands.as_ref()),
            ("--record", req.record.as_ref()),
            ("--screenshot", req.screenshot.as_ref()),
        ]
        .into_iter()
        .filter_map(|(w, p)| Some((w, p?.as_path())))
        .collect();
        crate::output::refuse_aliases(&[("scene", &req.scene)], &outputs)?;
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
            speed: crate::sim::clock::SpeedMeter::new(2.0),
            began: Instant::now(),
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
        self.speed.record(
            self.began.elapsed().as_secs_f64(),
            self.sim.stepper.time_s(),
        );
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
            self.speed.clear();
            200
        } else {
            let due = self.clock.advance(wall_dt, self.time_scale);
            self.clock
                .within_budget(due, self.step_cost_us * 1e-6, FRAME_STEP_BUDGET_S)
                .0
        };
        if self.paused || self.fast {
            self.speed.clear();
        }
        if let Err(e) = self.take_steps(steps) {
            self.paused = true;
            self.clock.reset();
            self.speed.clear();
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
        self.speed.clear();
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
        if self
            .req
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
        {
            event_loop.exit();
            return;
        }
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
    let polling = super::interrupt::polling();
    let ran = event_loop.run_app(&mut viewer);
    drop(polling);
    ran.context("the window's event loop failed")?;
    if let Some(mut r) = viewer.recorder.take() {
        r.finish()?;
        if let Some(p) = &viewer.req.record {
            crate::output::say(&format!("wrote {} ({} frames)", p.display(), r.frames));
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
        crate::output::say(&format!("wrote {}", path.display()));
    }
    if let Some(path) = &viewer.req.log_commands {
        crate::output::write_atomic(path, viewer.sim.command_log.to_csv().as_bytes())?;
        crate::output::say(&format!("wrote {}", path.display()));
    }
    match viewer.error.take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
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
        // and it is an efficiency, not a constant: the sea's horizontal motion
        // is being cancelled (the vertical is not yet: the controller's limit
        // cycle near standstill, tests/control.rs)
        assert!(h > 0.8 && v.is_finite(), "{v} {h}");
    }
}
