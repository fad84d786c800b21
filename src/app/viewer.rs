//! `cranetwin view`: the interactive viewer. A winit window with a wgpu surface
//! and the clip renderer, an egui HMI (valve sliders, enable and program
//! toggles, readouts, live plots, status), keyboard and gamepad (gilrs) input.
//! The physics runs at its fixed step paced to the wall clock by an accumulator
//! with a clamped frame delta; the picture interpolates between the last two
//! physics states. Steps are the same `exchange`/`advance` as headless runs.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::clip::{asset_files, frame_desc};
use crate::hydraulics::task::{ForcesMsg, UnitInput};
use crate::mechanics::CranePoses;
use crate::model::{CameraKind, CameraModel, CraneModel, Model, Plant};
use crate::render::Renderer;
use crate::sim::crane::{CraneState, UNIT_COUNT};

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
    /// Start with the simulation running as fast as possible (scripted runs).
    pub fast: bool,
    /// On exit, write the session's signals (since the last reset) as CSV.
    pub signals: Option<PathBuf>,
    /// On exit, write the session's valve commands by step, for `cranetwin run --replay`.
    pub log_commands: Option<PathBuf>,
    /// Record the session as an MP4 (frames at 30 per simulated second, without the HMI).
    pub record: Option<PathBuf>,
}

/// Frames per simulated second of `--record`.
const RECORD_FPS: u32 = 30;

const ACTUATORS: [&str; 3] = ["main", "knuckle", "slew"];
const PLOT_SECONDS: f64 = 30.0;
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
    state: CraneState,
    previous: CranePoses,
    current: CranePoses,
    last: Option<(ForcesMsg, [UnitInput; UNIT_COUNT])>,
    history: VecDeque<[f64; 10]>,
    warning: Option<String>,
    signals: crate::sim::Signals,
    command_log: Vec<(u64, [f64; 3])>,
}

/// The viewer application.
pub struct Viewer {
    req: ViewRequest,
    model: Model,
    crane: CraneModel,
    sim: Sim,
    valves: [ValveHmi; 3],
    key_valves: [f64; 3],
    pad_valves: [f64; 3],
    orbit: Orbit,
    presets: Vec<CameraModel>,
    accumulator_s: f64,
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
    next_record_frame: u64,
}

fn new_sim(model: &Model, crane: &CraneModel) -> Result<Sim> {
    let state = CraneState::new(model, crane)?;
    let poses = state.mechanics.poses();
    Ok(Sim {
        state,
        previous: poses,
        current: poses,
        last: None,
        history: VecDeque::new(),
        warning: None,
        signals: crate::sim::Signals::new(crate::sim::crane::columns(model, crane)),
        command_log: Vec::new(),
    })
}

impl Viewer {
    /// Loads the scene and prepares the simulation (the window opens on resume).
    pub fn new(req: ViewRequest) -> Result<Self> {
        let model = crate::scene::load(&req.scene)?;
        let Plant::Crane(crane) = &model.plant else {
            return Err(anyhow!(
                "the viewer needs a crane scene; `{}` is a bench",
                req.scene.display()
            ));
        };
        let crane = (**crane).clone();
        let sim = new_sim(&model, &crane)?;
        let mut valves = [ValveHmi {
            command: 0.0,
            enabled: true,
            program: false,
        }; 3];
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
        let fast = req.fast;
        Ok(Self {
            req,
            model,
            crane,
            sim,
            valves,
            key_valves: [0.0; 3],
            pad_valves: [0.0; 3],
            orbit: Orbit {
                target: [-17.0, -6.0, 8.0],
                distance: 70.0,
                azimuth: (-140.0f64).to_radians(),
                elevation: 18f64.to_radians(),
                follow_tool: false,
            },
            presets,
            accumulator_s: 0.0,
            last_frame: None,
            paused: false,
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
            next_record_frame: 0,
        })
    }

    /// The command each valve gets now: the HMI slider, keyboard or gamepad
    /// (whichever is non-zero, in that order of precedence: keys, pad, slider),
    /// or the scene's program; disabled valves are neutral.
    fn commands(&self, t: f64) -> [f64; 3] {
        let idx = [
            self.crane.main_actuator,
            self.crane.knuckle_actuator,
            self.crane.slew_actuator,
        ];
        let mut out = [0.0; 3];
        for k in 0..3 {
            let v = &self.valves[k];
            out[k] = if !v.enabled {
                0.0
            } else if v.program {
                self.model.actuators[idx[k]].command.at(t)
            } else if self.key_valves[k] != 0.0 {
                self.key_valves[k]
            } else if self.pad_valves[k] != 0.0 {
                self.pad_valves[k]
            } else {
                v.command
            };
        }
        out
    }

    fn step_once(&mut self) -> Result<()> {
        let t = self.sim.state.time_s(&self.model);
        let cmds = self.commands(t);
        let started = Instant::now();
        let step = self.sim.state.step;
        if self.sim.command_log.last().is_none_or(|(_, c)| *c != cmds) {
            self.sim.command_log.push((step, cmds));
        }
        let (forces, inputs) = self
            .sim
            .state
            .exchange(&self.model, &self.crane, Some(cmds))?;
        if step.is_multiple_of(self.model.solver.mechanics_steps_per_output) {
            crate::sim::crane::record(
                &self.model,
                &self.sim.state,
                t,
                &forces,
                &inputs,
                &mut self.sim.signals,
            );
        }
        self.sim.state.advance(&self.model, &forces);
        // the recording samples simulated time, so its speed is the simulation's
        if self.recorder.is_some() {
            let t1 = self.sim.state.time_s(&self.model);
            let dt = self.model.solver.mechanics_step_s;
            let before = self.sim.current;
            let now = self.sim.state.mechanics.poses();
            while (self.next_record_frame as f64) / f64::from(RECORD_FPS) <= t1 + 1e-12 {
                let tf = self.next_record_frame as f64 / f64::from(RECORD_FPS);
                let alpha = ((tf - (t1 - dt)) / dt).clamp(0.0, 1.0);
                let cam = self.camera();
                if let Some(r) = self.recorder.as_mut() {
                    r.frame_with_camera(
                        &self.model,
                        self.next_record_frame,
                        tf,
                        &before.interpolate(&now, alpha),
                        &cam,
                    )?;
                }
                self.next_record_frame += 1;
            }
        }
        self.step_cost_us = 0.9 * self.step_cost_us + 0.1 * started.elapsed().as_secs_f64() * 1e6;
        self.sim.previous = self.sim.current;
        self.sim.current = self.sim.state.mechanics.poses();
        if !self.sim.state.mechanics.is_finite() {
            return Err(anyhow!(
                "non-finite mechanics state at t = {t} s; the simulation is paused"
            ));
        }
        if self.sim.state.step.is_multiple_of(10) {
            let u = |k: usize| &forces.units[k];
            let m = &self.sim.state.mechanics;
            self.sim.history.push_back([
                t,
                inputs[0].position,
                inputs[2].position,
                m.slew().0.to_degrees(),
                u(0).pressure_a_pa / 1e5,
                u(0).pressure_b_pa / 1e5,
                u(2).pressure_a_pa / 1e5,
                u(2).pressure_b_pa / 1e5,
                u(0).flow_a_m3_s * 60_000.0,
                u(2).flow_a_m3_s * 60_000.0,
            ]);
            while self
                .sim
                .history
                .front()
                .is_some_and(|h| h[0] < t - PLOT_SECONDS)
            {
                self.sim.history.pop_front();
            }
        }
        // warnings the operator must see
        let stroke_max = |i: usize| match &self.model.actuators[i].params {
            crate::hydraulics::ActuatorParams::Cylinder(c) => c.stroke_m,
            crate::hydraulics::ActuatorParams::Motor(_) => f64::INFINITY,
        };
        let supply = self.model.hpu.supply_pressure_pa;
        self.sim.warning = if inputs[0].position >= stroke_max(self.crane.main_actuator) - 0.005 {
            Some("main cylinders at their upper end stop".into())
        } else if inputs[2].position >= stroke_max(self.crane.knuckle_actuator) - 0.005 {
            Some("knuckle cylinders at their upper end stop".into())
        } else if forces
            .units
            .iter()
            .take(UNIT_COUNT)
            .any(|u| u.pressure_a_pa.max(u.pressure_b_pa) > supply)
        {
            Some("a chamber is above the supply pressure (no relief valve in the model)".into())
        } else {
            None
        };
        self.sim.last = Some((forces, inputs));
        Ok(())
    }

    /// Advances the simulation for the frame: the accumulator gets the clamped
    /// wall delta × time scale and whole steps are taken.
    fn advance(&mut self, wall_dt: f64) {
        let dt = self.model.solver.mechanics_step_s;
        let mut steps = 0u64;
        if self.single_step {
            steps = 1;
            self.single_step = false;
        } else if !self.paused {
            if self.fast {
                steps = 200;
                self.accumulator_s = 0.0;
            } else {
                self.accumulator_s += wall_dt.min(MAX_FRAME_DELTA_S) * self.time_scale;
                steps = (self.accumulator_s / dt).floor() as u64;
                self.accumulator_s -= steps as f64 * dt;
            }
        }
        for _ in 0..steps {
            if let Err(e) = self.step_once() {
                self.paused = true;
                self.sim.warning = Some(format!("{e:#}"));
                break;
            }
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
            CameraKind::Follow { offset_m } => {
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

    fn reset(&mut self) -> Result<()> {
        self.sim = new_sim(&self.model, &self.crane)?;
        self.accumulator_s = 0.0;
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
                _ => None,
            }
        };
        match key {
            Key::Character(c) => {
                let c = c.to_lowercase();
                if let Some((k, u)) = valve_key(&c) {
                    self.key_valves[k] = if pressed { u } else { 0.0 };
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
                self.pad_valves = [0.0; 3];
            }
        }
        let dead = |v: f32| if v.abs() < 0.15 { 0.0 } else { f64::from(v) };
        if let Some((_, pad)) = g.gamepads().next() {
            // the thesis' layout: left stick main boom (y) and slew (x), right stick knuckle (y)
            self.pad_valves = [
                dead(pad.value(gilrs::Axis::LeftStickY)),
                dead(pad.value(gilrs::Axis::RightStickY)),
                dead(pad.value(gilrs::Axis::LeftStickX)),
            ];
        }
    }

    fn ui(&mut self, root: &mut egui::Ui) {
        let ctx = root.ctx().clone();
        let t = self.sim.state.time_s(&self.model);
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
            for k in 0..3 {
                ui.separator();
                ui.label(egui::RichText::new(ACTUATORS[k]).strong());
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
                if let Some((forces, inputs)) = &last {
                    let unit = [0usize, 2, 4][k];
                    let (f, i) = (&forces.units[unit], &inputs[unit]);
                    let (pos, vel, force) = if k == 2 {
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
            let m = &self.sim.state.mechanics;
            ui.label(format!(
                "boom θ1 {:.2}°   jib φ {:.2}°   slew {:.2}°",
                m.boom_angle_rad().to_degrees(),
                m.jib_angle_rad().to_degrees(),
                m.slew().0.to_degrees()
            ));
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
                    "Q / A   main boom valve + / −\nW / S   knuckle valve + / −\nE / D   slew valve + / −\n\
                     Space   pause        N   single step      R   reset\n+ / −   time scale   X   as fast as possible\n\
                     1–9     camera presets   F   follow the tool point\nP       screenshot       H / F1   this help\n\
                     Mouse: left drag orbit, right drag pan, wheel zoom\n\
                     Gamepad: left stick main (y) and slew (x), right stick knuckle (y)",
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
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&device, &config);
        let egui_renderer =
            egui_wgpu::Renderer::new(&device, format, egui_wgpu::RendererOptions::default());
        let renderer = Renderer::with_device(
            device,
            queue,
            adapter.get_info(),
            config.width,
            config.height,
            &asset_files(&self.req.assets),
            format,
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
        self.advance(wall_dt);
        let alpha = (self.accumulator_s / self.model.solver.mechanics_step_s).clamp(0.0, 1.0);
        let poses = self.sim.previous.interpolate(&self.sim.current, alpha);
        let t = self.sim.state.time_s(&self.model);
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
        let view = frame.texture.create_view(&Default::default());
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
        if last_frame {
            event_loop.exit();
        } else {
            gpu.window.request_redraw();
        }
        Ok(())
    }
}

impl ApplicationHandler for Viewer {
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
        };
        viewer.recorder = Some(super::clip::ClipSink::start(
            &cam,
            &clip,
            &viewer.req.assets,
        )?);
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
        crate::output::write_atomic(path, viewer.sim.signals.to_csv().as_bytes())?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &viewer.req.log_commands {
        let mut csv = String::from("step,main,knuckle,slew\n");
        for (step, u) in &viewer.sim.command_log {
            csv.push_str(&format!("{step},{},{},{}\n", u[0], u[1], u[2]));
        }
        crate::output::write_atomic(path, csv.as_bytes())?;
        println!("wrote {}", path.display());
    }
    match viewer.error.take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Parses `main=0.8,slew=-0.5` into (actuator index, command) pairs.
pub fn parse_valves(text: &str) -> Result<Vec<(usize, f64)>> {
    let mut out = Vec::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| anyhow!("--set `{item}` must look like main=0.5"))?;
        let index = ACTUATORS
            .iter()
            .position(|a| *a == name.trim())
            .ok_or_else(|| anyhow!("--set: no actuator `{name}` (main, knuckle, slew)"))?;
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
