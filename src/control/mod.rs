//! Tool-point control and motion compensation (the crane's "PLC"): a
//! resolved-rate controller that turns a desired tool-point path into valve
//! commands. It runs at the mechanics step as a command source (after
//! external control, before operator overrides), deterministic, and sees only
//! what a PLC would: joint angles and rates, chamber pressures, the supply
//! pressure and the vessel's motion from its motion reference unit (MRU,
//! delayed by its latency); never the sea model itself.
//!
//! Per step: `p` = forward kinematics of the measured joints (vessel frame),
//! `p*`, `ṗ*` = the target in the vessel frame (a path in the vessel frame, or
//! a world / supply-deck point seen through the MRU), `v = ṗ* + K_p·(p* − p)`,
//! `q̇ = Jᵀ(JJᵀ + λ²I)⁻¹·v` (damped least squares, λ growing towards the
//! stretched-jib singularity), actuator rates through the pin geometry,
//! each valve's command from the orifice law at the measured pressures
//! (feedforward), stroke ends respected, and the whole command vector scaled
//! down when any command would exceed ±1 (the path keeps its direction).

mod feedforward;
mod mru;
mod path;

pub use feedforward::*;
use mru::*;
pub use path::*;

use crate::hydraulics::{ActuatorParams, MotorParams};
use crate::mechanics::geometry::rotate;
use crate::mechanics::kinematics::{self, Joints};
use crate::mechanics::{G, Pose};
pub use crate::model::control::{ControlModel, Frame, FrameSwitch, Mode, Vertical, Waypoint};
use crate::model::{CraneModel, Mechanism, Model, Pair};
use glam::{DMat3, DVec3};

/// What the controller saw and did in a step (signals).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControlObservation {
    /// Target in the world [m].
    pub target_world_m: [f64; 3],
    /// Tool point minus target, in the path's frame axes [m].
    pub error_m: [f64; 3],
    /// How far the command vector was scaled down (1: not at all; < 1: the
    /// valves or the pump saturated): the valves' scale times the pump's.
    pub scale: f64,
}

/// Tracking statistics over a run (from `measure_from_s` on).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackingStats {
    /// Steps counted.
    pub samples: u64,
    /// Sum of the squared error per axis [m²].
    pub sum_sq_m2: [f64; 3],
    /// Largest error norm [m].
    pub max_m: f64,
    /// Steps with the commands scaled down (saturated).
    pub saturated: u64,
}

impl TrackingStats {
    fn add(&mut self, o: &ControlObservation) {
        self.samples += 1;
        for k in 0..3 {
            self.sum_sq_m2[k] += o.error_m[k] * o.error_m[k];
        }
        let n = (0..3).map(|k| o.error_m[k].powi(2)).sum::<f64>().sqrt();
        self.max_m = self.max_m.max(n);
        if o.scale < 1.0 {
            self.saturated += 1;
        }
    }

    /// RMS error per axis [m].
    pub fn rms_m(&self) -> [f64; 3] {
        let n = self.samples.max(1) as f64;
        self.sum_sq_m2.map(|s| (s / n).sqrt())
    }

    /// RMS of the error norm [m].
    pub fn rms_norm_m(&self) -> f64 {
        let r = self.rms_m();
        (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt()
    }

    /// RMS of the horizontal error [m].
    pub fn rms_horizontal_m(&self) -> f64 {
        let r = self.rms_m();
        r[0].hypot(r[1])
    }
}

/// The compensation efficiency `η = 1 − RMS(compensated) / RMS(uncompensated)`
/// (load-handling §5), vertical and horizontal.
pub fn efficiency(compensated: &TrackingStats, reference: &TrackingStats) -> (f64, f64) {
    let ratio = |a: f64, b: f64| if b > 0.0 { 1.0 - a / b } else { f64::NAN };
    (
        ratio(compensated.rms_m()[2], reference.rms_m()[2]),
        ratio(compensated.rms_horizontal_m(), reference.rms_horizontal_m()),
    )
}

/// What the controller measures at the start of a step.
pub struct Measured<'a> {
    /// Time [s].
    pub t_s: f64,
    /// Joint angles (ψ, θ1, φ) [rad].
    pub joints: Joints,
    /// Per drive: position, rate, p_A, p_B (drive order).
    pub drives: &'a [(f64, f64, f64, f64)],
    /// Supply pressure [Pa].
    pub supply_pa: f64,
}

/// Time constant of the load-pressure low-pass of the dynamic pressure
/// feedback [s]: slower than the oil columns' resonances (0.3–3 s periods),
/// so the feedback damps them and leaves the steady load alone.
pub const PRESSURE_FILTER_S: f64 = 2.0;

/// Time constant of the low-pass on the chamber pressures' rate that the
/// compression feedforward uses [s]: a transducer's rate, differentiated at
/// the mechanics step, smoothed well above the oil column's periods.
pub const PRESSURE_RATE_FILTER_S: f64 = 0.02;

/// A drive's chamber-pressure filters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct PressureFilters {
    /// Low-passed (p_A, p_B) at [`PRESSURE_FILTER_S`] [Pa].
    slow_pa: (f64, f64),
    /// The last measured (p_A, p_B) [Pa] and when [s].
    last_pa: (f64, f64),
    last_t_s: f64,
    /// Low-passed rates (ṗ_A, ṗ_B) at [`PRESSURE_RATE_FILTER_S`] [Pa/s].
    rate_pa_s: (f64, f64),
}

impl PressureFilters {
    fn new(p: (f64, f64), t_s: f64) -> Self {
        Self {
            slow_pa: p,
            last_pa: p,
            last_t_s: t_s,
            rate_pa_s: (0.0, 0.0),
        }
    }

    /// Takes the measurement `p` at `t_s`, one mechanics step `dt` after the
    /// last. After a gap (the controller was switched off) the rate starts
    /// again from zero rather than from the difference across the gap.
    fn update(&mut self, (p_a, p_b): (f64, f64), t_s: f64, dt: f64) {
        let slow = dt / (PRESSURE_FILTER_S + dt);
        self.slow_pa.0 += slow * (p_a - self.slow_pa.0);
        self.slow_pa.1 += slow * (p_b - self.slow_pa.1);
        if t_s - self.last_t_s > 1.5 * dt {
            self.rate_pa_s = (0.0, 0.0);
        } else {
            let fast = dt / (PRESSURE_RATE_FILTER_S + dt);
            let (ra, rb) = ((p_a - self.last_pa.0) / dt, (p_b - self.last_pa.1) / dt);
            self.rate_pa_s.0 += fast * (ra - self.rate_pa_s.0);
            self.rate_pa_s.1 += fast * (rb - self.rate_pa_s.1);
        }
        self.last_pa = (p_a, p_b);
        self.last_t_s = t_s;
    }
}

/// The vertical on the rope ([`Vertical::Winch`]): taken as the controller
/// engages, and the hook's target moved by the winch's own command since.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
struct RopeSplit {
    /// The tool point's height in the vessel frame the arms keep [m].
    arm_z_m: Option<f64>,
    /// Tool point height − target height − rope length [m] (the hook's
    /// offset below its rope length: the rope's stretch and the hook block).
    offset_m: Option<f64>,
    /// The hook's target raised by the winch's own command so far [m].
    jog_m: f64,
    /// The measured point's height − its target's as the statistics began [m]
    /// (the hook hangs below the tool point's target).
    hook_dz_m: Option<f64>,
}

/// The arms' target in the vessel frame with the vertical on the rope: the
/// point at `height_m` in the vessel frame (the tool point's own height) whose
/// world position is horizontally `world`'s.
fn arm_point(vessel: &Pose, world: DVec3, height_m: f64) -> DVec3 {
    let r = DMat3::from_quat(vessel.rotation);
    let t = vessel.translation;
    let (bx, by) = (
        world.x - t.x - r.z_axis.x * height_m,
        world.y - t.y - r.z_axis.y * height_m,
    );
    let (a, b, c, d) = (r.x_axis.x, r.y_axis.x, r.x_axis.y, r.y_axis.y);
    let det = a * d - b * c;
    DVec3::new((d * bx - b * by) / det, (a * by - c * bx) / det, height_m)
}

/// How fast the pump's share follows the supply [s]: a sag of
/// [`PUMP_TRIM_BANDS`] regulation bands (or more) below the band takes the
/// share down by all of it in this time; a supply at its setting (the pump
/// idle) brings it back up as fast.
pub const PUMP_TRIM_S: f64 = 0.5;
/// The sag [regulation bands] at which the trim moves fastest.
pub const PUMP_TRIM_BANDS: f64 = 10.0;
/// The least share of the pump's flow the trim leaves the drives [-].
pub const MIN_PUMP_TRIM: f64 = 0.05;

/// The controller: settings, its pressure filters and its statistics.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Controller {
    model: ControlModel,
    /// The path's points where the scene gives none: where the tool point starts.
    path: Vec<Waypoint>,
    /// Per drive: its chamber-pressure filters (None: not yet seen).
    filters: Vec<Option<PressureFilters>>,
    /// The slew's modelled weight load pressure, filtered like a measured
    /// one (as p_A, with p_B = 0).
    weight: Option<PressureFilters>,
    /// With the vertical on the winch: what was taken as it engaged.
    rope: RopeSplit,
    /// The tool point as the controller engaged, in the vessel frame (the
    /// engagement ramp's start) [m].
    engage_hold_m: Option<[f64; 3]>,
    /// The share of the pump's flow the drives may ask, trimmed down while
    /// the supply sags below the compensator's band (1: as set).
    pump_trim: f64,
    /// The tracking statistics so far.
    pub stats: TrackingStats,
    /// The target is still to be taken from the tool point at `engage_s`.
    capture: bool,
    /// A target that replaces the path (an FMU's input, an external
    /// controller's tool-point message).
    fixed: Option<MovingTarget>,
}

/// A target given from outside: at `position_m` at `t_s`, moving at
/// `velocity_m_s`, in the controller's frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MovingTarget {
    /// Position at `t_s` [m].
    pub position_m: [f64; 3],
    /// Velocity [m/s].
    pub velocity_m_s: [f64; 3],
    /// When it was given [s].
    pub t_s: f64,
}

impl MovingTarget {
    /// The target at `t`.
    pub fn at(&self, t: f64) -> [f64; 3] {
        std::array::from_fn(|k| self.position_m[k] + self.velocity_m_s[k] * (t - self.t_s))
    }
}

/// What an external controller asks of the tool-point controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Remote {
    /// A mode, frame and moving target.
    Set {
        /// The mode.
        mode: Mode,
        /// The frame of the target.
        frame: Frame,
        /// Position [m].
        position_m: [f64; 3],
        /// Velocity [m/s].
        velocity_m_s: [f64; 3],
    },
    /// The messages stopped (watchdog): the target stops where it is.
    Freeze,
}

impl Controller {
    /// A controller for `control`, the tool point starting at `tool_vessel_m`
    /// (vessel frame) at t = 0.
    pub fn new(model: &Model, control: &ControlModel, tool_vessel_m: [f64; 3]) -> Self {
        let path = if control.path.is_empty() {
            vec![Waypoint {
                t_s: 0.0,
                position_m: Self::held_point(model, control.frame, 0.0, tool_vessel_m),
            }]
        } else {
            control.path.clone()
        };
        Self {
            model: control.clone(),
            path,
            filters: Vec::new(),
            weight: None,
            rope: RopeSplit::default(),
            engage_hold_m: None,
            pump_trim: 1.0,
            stats: TrackingStats::default(),
            capture: control.path.is_empty() && control.engage_s > 0.0,
            fixed: None,
        }
    }

    /// A tool point given in the vessel frame at `t`, in `frame` (true poses).
    fn held_point(model: &Model, frame: Frame, t: f64, tool_vessel_m: [f64; 3]) -> [f64; 3] {
        let w = mru_pose(model, t, 0.0).transform_point(DVec3::from_array(tool_vessel_m));
        Self::world_to_frame(model, frame, t, w).to_array()
    }

    /// The path point in `frame` that is targeted at the world point `w` at
    /// `t` (true poses).
    fn world_to_frame(model: &Model, frame: Frame, t: f64, w: DVec3) -> DVec3 {
        match frame {
            Frame::Vessel => mru_pose(model, t, 0.0).inverse_transform_point(w),
            Frame::World => w,
            Frame::SupplyDeck => supply_pose(model, t, 0.0).inverse_transform_point(w),
            Frame::SupplyHeave => {
                // p + ẑ·h(p) = w: h hardly depends on p.z (a roll or pitch
                // of a few degrees), so a few fixed-point steps are exact
                let s = supply_pose(model, t, 0.0);
                let mut p = w;
                for _ in 0..4 {
                    p.z = w.z - supply_heave_m(model, &s, p);
                }
                p
            }
        }
    }

    /// The target in the vessel frame at `t` as the MRU sees it (with its
    /// noise), and in the world.
    fn target(
        &self,
        model: &Model,
        t: f64,
        latency: f64,
        noise: [f64; crate::sea::DOFS],
    ) -> (DVec3, DVec3) {
        let p = match self.fixed {
            Some(f) => f.at(t),
            None => path_at(&self.path, t, self.model.path_accel_m_s2).0,
        };
        let p = DVec3::from_array(p);
        let vessel = mru_pose_noisy(model, t, latency, noise);
        let world = match self.model.frame {
            Frame::Vessel => vessel.transform_point(p),
            Frame::World => p,
            Frame::SupplyDeck => supply_pose(model, t, latency).transform_point(p),
            Frame::SupplyHeave => {
                let s = supply_pose(model, t, latency);
                p + DVec3::Z * supply_heave_m(model, &s, p)
            }
        };
        (vessel.inverse_transform_point(world), world)
    }

    /// The target's world position and the tool point's error, in the path's
    /// frame axes, from the true poses (for measurement, not for control).
    fn error(&self, model: &Model, t: f64, tool_world: DVec3) -> ([f64; 3], [f64; 3]) {
        let (_, world) = self.target(model, t, 0.0, [0.0; crate::sea::DOFS]);
        let e = tool_world - world;
        let e = match self.model.frame {
            Frame::Vessel => mru_pose(model, t, 0.0).rotation.inverse() * e,
            Frame::World | Frame::SupplyHeave => e,
            Frame::SupplyDeck => supply_pose(model, t, 0.0).rotation.inverse() * e,
        };
        (world.to_array(), e.to_array())
    }

    /// Applies the controller to the command vector (drives in `crane` order)
    /// and returns what it saw. `tool_world` and `hook_world` are the true
    /// tool point and hook, for the statistics only (the hook's with the
    /// vertical on the winch: the spec's measure with a rope).
    pub fn apply(
        &mut self,
        model: &Model,
        crane: &CraneModel,
        m: &Measured<'_>,
        (tool_world, hook_world): (DVec3, Option<DVec3>),
        commands: &mut [f64],
    ) -> ControlObservation {
        if let Some(s) = self.model.switch.filter(|s| m.t_s >= s.t_s) {
            // hold where the target is now, in the new frame
            let (_, world) = self.target(model, m.t_s, 0.0, [0.0; crate::sea::DOFS]);
            let p = Self::world_to_frame(model, s.frame, m.t_s, world);
            self.path = vec![Waypoint {
                t_s: 0.0,
                position_m: p.to_array(),
            }];
            self.fixed = None;
            self.model.frame = s.frame;
            self.model.switch = None;
        }
        let engaged = m.t_s >= self.model.engage_s;
        if engaged && self.capture {
            // the target: where the tool point is as the controller engages
            let tool = kinematics::tool_in_vessel(crane, &m.joints);
            self.path[0].position_m = Self::held_point(model, self.model.frame, m.t_s, tool);
            self.capture = false;
        }
        let (target_world_m, error_m) = match (self.model.vertical, hook_world) {
            (Vertical::Winch, Some(hook)) => {
                // the hook, its height taken from where it hangs below the
                // target as the statistics begin, the winch's own command
                // moving its target
                let (target, _) = self.error(model, m.t_s, hook);
                let dz = *self.rope.hook_dz_m.get_or_insert(hook.z - target[2]);
                let (mut target, e) =
                    self.error(model, m.t_s, hook - DVec3::Z * (dz + self.rope.jog_m));
                target[2] += self.rope.jog_m;
                (target, e)
            }
            _ => self.error(model, m.t_s, tool_world),
        };
        let mut obs = ControlObservation {
            target_world_m,
            error_m,
            scale: 1.0,
        };
        if self.model.mode != Mode::Off && engaged {
            obs.scale = self.command(model, crane, m, commands);
        }
        if engaged && m.t_s >= self.model.measure_from_s && m.t_s < self.model.measure_until_s {
            self.stats.add(&obs);
        }
        obs
    }

    fn command(
        &mut self,
        model: &Model,
        crane: &CraneModel,
        m: &Measured<'_>,
        commands: &mut [f64],
    ) -> f64 {
        let c = &self.model;
        let tau = c.mru_latency_s;
        let dt = model.solver.mechanics_step_s;
        // one noise sample per step, the same for the feedforward's difference
        let noise = mru_noise(c, (m.t_s / dt).round() as u64);
        let p = DVec3::from_array(kinematics::tool_in_vessel(crane, &m.joints));
        let (mut p_star, w_now) = self.target(model, m.t_s, tau, noise);
        let (mut p_next, w_next) = self.target(model, m.t_s + dt, tau, noise);
        let on_rope = c.vertical == Vertical::Winch && crane.load.is_some();
        // the vessel as the MRU reports it now, for the rope split and the
        // weight model (a sum over the sea's components: taken once)
        let vessel_now = std::cell::OnceCell::new();
        let vessel_now = || *vessel_now.get_or_init(|| mru_pose_noisy(model, m.t_s, tau, noise));
        let mut rope = self.rope;
        // with the vertical on the rope: the tool point's world height now
        // and a step on, as the arms will hold it
        let mut tool_heights = (0.0, 0.0);
        if on_rope {
            let z = *rope.arm_z_m.get_or_insert(p.z);
            let (now, next) = (vessel_now(), mru_pose_noisy(model, m.t_s + dt, tau, noise));
            p_star = arm_point(&now, w_now, z);
            p_next = arm_point(&next, w_next, z);
            tool_heights = (
                now.transform_point(p_star).z - w_now.z,
                next.transform_point(p_next).z - w_next.z,
            );
        }
        // a bumpless engagement: over engage_ramp_s the target blends from
        // the tool point held in the vessel frame (what the closed valves did
        // before) to the frame's target, so the arms do not reverse at once
        // against the load's momentum (a step slackened the rope)
        if c.engage_ramp_s > 0.0 {
            let hold = DVec3::from_array(*self.engage_hold_m.get_or_insert(p.to_array()));
            let share = |t: f64| {
                let x = ((t - c.engage_s) / c.engage_ramp_s).clamp(0.0, 1.0);
                x * x * (3.0 - 2.0 * x)
            };
            p_star = hold.lerp(p_star, share(m.t_s));
            p_next = hold.lerp(p_next, share(m.t_s + dt));
        }
        let v_ff = (p_next - p_star) / dt;
        let v = v_ff + (p_star - p) * c.position_gain_per_s;
        // damping grows as the jib stretches out (φ → 0: J loses rank)
        let stretch = (1.0 - m.joints[2].abs() / 0.2).max(0.0);
        let lambda = c.damping_m * (1.0 + 10.0 * stretch);
        let j = kinematics::jacobian(crane, &m.joints);
        let qd = kinematics::damped_least_squares(&j, v.to_array(), lambda);
        // the slew's weight load as a load pressure p_A − p_B, from the MRU's
        // attitude, the joints and the rope tension (the winch's pressures)
        let weight_pa = match slew_displacement(model, crane) {
            Some(d) if c.slew_weight_model > 0.0 => {
                let gravity = vessel_now().rotation.inverse() * DVec3::new(0.0, 0.0, -G);
                let tension = rope_tension_n(model, crane, m);
                -c.slew_weight_model * slew_weight_torque_n_m(crane, &m.joints, gravity, tension)
                    / d
            }
            _ => 0.0,
        };
        let w = self
            .weight
            .get_or_insert(PressureFilters::new((weight_pa, 0.0), m.t_s));
        w.update((weight_pa, 0.0), m.t_s, dt);
        let (weight_swing, weight_rate) = (weight_pa - w.slow_pa.0, w.rate_pa_s);
        let mut u = vec![None; crane.drives.len()];
        // each drive's rate, its low-passed pressures and its pressure feedback
        let mut asked = vec![None; crane.drives.len()];
        self.filters.resize(crane.drives.len(), None);
        let rope_gain = c.rope_gain_per_s;
        for (i, d) in crane.drives.iter().enumerate() {
            let (x, _, p_a, p_b) = m.drives[i];
            // dynamic pressure feedback: the load pressure's deviation from its
            // low-passed value bleeds flow off the command, damping the oil
            // column's resonance (a closed-centre valve adds none)
            let f = self.filters[i].get_or_insert(PressureFilters::new((p_a, p_b), m.t_s));
            f.update((p_a, p_b), m.t_s, dt);
            let (filtered, pressure_rate) = (f.slow_pa, f.rate_pa_s);
            let mut swing = (p_a - p_b) - (filtered.0 - filtered.1);
            if d.mechanism == Mechanism::Slew {
                // the weight's swing is load to carry, not a resonance to damp
                swing -= weight_swing;
            }
            let u_pf = -self.model.pressure_feedback * swing / m.supply_pa.max(1.0);
            let params = &model.actuators[d.actuator].params;
            let rate = match d.mechanism {
                Mechanism::Cylinders(Pair::Main) => {
                    kinematics::main_stroke_per_rad(crane, m.joints[1]) * qd[1]
                }
                Mechanism::Cylinders(Pair::Knuckle) => {
                    kinematics::knuckle_stroke_per_rad(crane, m.joints[2]) * qd[2]
                }
                Mechanism::Slew => {
                    qd[0]
                        + compression_rate(params, weight_rate)
                        + self.model.slew_compression_feedforward
                            * compression_rate(params, pressure_rate)
                }
                Mechanism::Winch => {
                    let (Some(load), true) = (&crane.load, on_rope) else {
                        continue;
                    };
                    let r = load.winch.drum_radius_m;
                    let length = load.winch.initial_rope_length_m - r * x;
                    // the winch's own command is a hook speed (as its valve
                    // gives it now) that moves the hook's target
                    let pressures = (m.supply_pa, model.hpu.tank_pressure_pa);
                    let asked = commands[i];
                    let unit = feedforward(params, pressures, x, asked.signum(), filtered).abs();
                    let jog_m_s = if asked == 0.0 || unit == 0.0 {
                        0.0
                    } else {
                        r * asked / unit
                    };
                    rope.jog_m += jog_m_s * dt;
                    // the rope as long as the tool point is above the target
                    let offset = *rope.offset_m.get_or_insert(tool_heights.0 - length);
                    let wanted = tool_heights.0 - rope.jog_m - offset;
                    let wanted_rate = (tool_heights.1 - tool_heights.0) / dt - jog_m_s;
                    // hauling in (drum rate > 0) shortens it
                    -(wanted_rate + rope_gain * (wanted - length)) / r
                }
            };
            asked[i] = Some((rate, filtered, u_pf));
        }
        self.rope = rope;
        // the pump's flow shared: the drives together ask no more than the
        // share of its largest flow; beyond it every rate slows alike (the
        // path keeps its direction), so a saturated pump slows the motion
        // instead of starving one drive and letting the supply collapse
        // The estimate leaves out what the valves' pressure feedback and the
        // oil's compression draw, and what other sources command: the
        // supply's own pressure trims it, down while the supply sags below
        // the compensator's band (the pump at its largest flow), back up
        // while it is within it (time constant PUMP_TRIM_S)
        let flow_scale = match (&model.hpu.pump, c.pump_flow_share) {
            (Some(pump), share) if share > 0.0 => {
                let band = pump.regulation_band_pa.max(1.0);
                let sag = model.hpu.supply_pressure_pa - band - m.supply_pa;
                // below the band: down, fastest from PUMP_TRIM_BANDS bands;
                // within it (the pump has flow to spare): up, fastest at the
                // supply's setting
                let rate_per_s = if sag > 0.0 {
                    -(sag / (PUMP_TRIM_BANDS * band)).min(1.0)
                } else {
                    (-sag / band).min(1.0)
                };
                self.pump_trim =
                    (self.pump_trim + dt * rate_per_s / PUMP_TRIM_S).clamp(MIN_PUMP_TRIM, 1.0);
                let share = share * self.pump_trim;
                let demand_m3_s: f64 = asked
                    .iter()
                    .zip(&crane.drives)
                    .filter_map(|(a, d)| {
                        a.map(|(rate, ..)| {
                            supply_flow_m3_s(&model.actuators[d.actuator].params, rate)
                        })
                    })
                    .sum();
                let available = share * pump.max_flow_m3_s;
                if demand_m3_s > available {
                    available / demand_m3_s
                } else {
                    1.0
                }
            }
            _ => 1.0,
        };
        for (i, d) in crane.drives.iter().enumerate() {
            if let Some((rate, filtered, u_pf)) = asked[i] {
                let params = &model.actuators[d.actuator].params;
                let pressures = (m.supply_pa, model.hpu.tank_pressure_pa);
                let x = m.drives[i].0;
                u[i] = Some(feedforward(params, pressures, x, flow_scale * rate, filtered) + u_pf);
            }
        }
        let peak = u.iter().flatten().fold(0.0_f64, |a, b| a.max(b.abs()));
        let scale = if peak > 1.0 { 1.0 / peak } else { 1.0 };
        for (cmd, ui) in commands.iter_mut().zip(&u) {
            if let Some(ui) = ui {
                *cmd = ui * scale;
            }
        }
        scale * flow_scale
    }

    /// The settings.
    pub fn model(&self) -> &ControlModel {
        &self.model
    }

    /// Switches the controller on or off from now on (an FMU's input); the
    /// frame stays the scene's.
    pub fn set_mode(&mut self, mode: Mode) {
        if mode != self.model.mode {
            // the rope's split is taken again as it engages
            self.rope = RopeSplit {
                hook_dz_m: self.rope.hook_dz_m,
                ..RopeSplit::default()
            };
        }
        self.model.mode = mode;
    }

    /// Holds `target` (in the path's frame) instead of the scene's path from
    /// now on, or goes back to the path (`None`).
    pub fn set_target(&mut self, target: Option<[f64; 3]>) {
        self.fixed = target.map(|position_m| MovingTarget {
            position_m,
            velocity_m_s: [0.0; 3],
            t_s: 0.0,
        });
    }

    /// The target at `t` in the world, from the true poses (a still's overlay).
    pub fn target_world_at(&self, model: &Model, t: f64) -> [f64; 3] {
        self.target(model, t, 0.0, [0.0; crate::sea::DOFS])
            .1
            .to_array()
    }

    /// The target at `t` in the controller's frame (the path, or a target given
    /// from outside).
    pub fn target_at(&self, t: f64) -> [f64; 3] {
        match self.fixed {
            Some(f) => f.at(t),
            None => path_at(&self.path, t, self.model.path_accel_m_s2).0,
        }
    }

    /// Applies an external controller's request at time `t`.
    pub fn remote(&mut self, r: Remote, t: f64) {
        match r {
            Remote::Set {
                mode,
                frame,
                position_m,
                velocity_m_s,
            } => {
                self.model.mode = mode;
                self.model.frame = frame;
                self.capture = false;
                self.fixed = Some(MovingTarget {
                    position_m,
                    velocity_m_s,
                    t_s: t,
                });
            }
            Remote::Freeze => {
                if let Some(f) = self.fixed {
                    self.fixed = Some(MovingTarget {
                        position_m: f.at(t),
                        velocity_m_s: [0.0; 3],
                        t_s: t,
                    });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pressure_rate_follows_a_ramp_and_restarts_after_a_gap() {
        // p_A rising at 50 bar/s, p_B falling at 20 bar/s, sampled at 1 ms
        let (dt, ra, rb) = (1e-3, 50e5, -20e5);
        let p = |t: f64| (100e5 + ra * t, 80e5 + rb * t);
        let mut f = PressureFilters::new(p(0.0), 0.0);
        for k in 0..=500 {
            let t = k as f64 * dt;
            f.update(p(t), t, dt);
        }
        // a first-order low-pass of a constant rate: within e^(−0.5/0.02) of it
        let tol = 1e-9 * ra.abs();
        assert!((f.rate_pa_s.0 - ra).abs() < tol && (f.rate_pa_s.1 - rb).abs() < tol);
        // and the 2 s low-pass lags a ramp by its time constant (minus the
        // ramp's start-up, e^(−0.5/2) of it)
        let lag = ra * (PRESSURE_FILTER_S - PRESSURE_FILTER_S * (-0.5 / PRESSURE_FILTER_S).exp());
        assert!(
            (p(0.5).0 - f.slow_pa.0 - lag).abs() < 0.01 * lag.abs(),
            "{}",
            p(0.5).0 - f.slow_pa.0
        );
        // 3 s later (the controller was off): no spike of the jump across the gap
        f.update(p(3.5), 3.5, dt);
        assert_eq!(f.rate_pa_s, (0.0, 0.0));
        f.update(p(3.501), 3.501, dt);
        assert!(f.rate_pa_s.0 > 0.0 && f.rate_pa_s.0 < ra);
    }

    fn model(noise_m: f64, noise_rad: f64) -> ControlModel {
        ControlModel {
            mode: Mode::Compensate,
            frame: Frame::World,
            path: Vec::new(),
            path_accel_m_s2: None,
            position_gain_per_s: 1.0,
            damping_m: 0.05,
            mru_latency_s: 0.01,
            mru_noise_m: noise_m,
            mru_noise_rad: noise_rad,
            measure_from_s: 0.0,
            engage_s: 0.0,
            engage_ramp_s: 0.0,
            pressure_feedback: 0.02,
            slew_compression_feedforward: 0.0,
            slew_weight_model: 0.0,
            pump_flow_share: 0.0,
            vertical: Vertical::Arms,
            rope_gain_per_s: 8.0,
            measure_until_s: f64::INFINITY,
            switch: None,
        }
    }

    #[test]
    fn mru_noise_is_white_with_its_sigma_and_the_same_every_run() {
        let c = model(0.02, 0.001);
        assert_eq!(mru_noise(&c, 7), mru_noise(&c, 7));
        assert_ne!(mru_noise(&c, 7), mru_noise(&c, 8));
        let n = 20_000;
        let samples: Vec<[f64; 6]> = (0..n).map(|k| mru_noise(&c, k)).collect();
        for (axis, sigma) in [
            (0, 0.02),
            (1, 0.02),
            (2, 0.02),
            (3, 0.001),
            (4, 0.001),
            (5, 0.001),
        ] {
            let mean = samples.iter().map(|s| s[axis]).sum::<f64>() / n as f64;
            let var = samples
                .iter()
                .map(|s| (s[axis] - mean).powi(2))
                .sum::<f64>()
                / n as f64;
            assert!(mean.abs() < 4.0 * sigma / (n as f64).sqrt(), "mean {mean}");
            assert!((var.sqrt() / sigma - 1.0).abs() < 0.03, "σ {}", var.sqrt());
        }
        // lag-1 correlation of a white sequence is ~0
        let r: f64 =
            samples.windows(2).map(|w| w[0][0] * w[1][0]).sum::<f64>() / (n as f64 * 0.02 * 0.02);
        assert!(r.abs() < 0.03, "lag-1 correlation {r}");
        // and without noise none is drawn
        assert_eq!(mru_noise(&model(0.0, 0.0), 3), [0.0; 6]);
    }

    #[test]
    fn a_remote_target_moves_with_its_velocity_and_freezes_on_silence() {
        let m = model(0.0, 0.0);
        let mut c = Controller {
            model: m,
            path: vec![Waypoint {
                t_s: 0.0,
                position_m: [1.0, 2.0, 3.0],
            }],
            filters: Vec::new(),
            weight: None,
            rope: RopeSplit::default(),
            engage_hold_m: None,
            pump_trim: 1.0,
            stats: TrackingStats::default(),
            capture: false,
            fixed: None,
        };
        assert_eq!(c.target_at(5.0), [1.0, 2.0, 3.0]);
        c.remote(
            Remote::Set {
                mode: Mode::Compensate,
                frame: Frame::World,
                position_m: [10.0, 0.0, 5.0],
                velocity_m_s: [0.5, 0.0, -0.25],
            },
            2.0,
        );
        assert_eq!(
            (c.model().mode, c.model().frame),
            (Mode::Compensate, Frame::World)
        );
        assert_eq!(c.target_at(2.0), [10.0, 0.0, 5.0]);
        assert_eq!(c.target_at(6.0), [12.0, 0.0, 4.0]);
        // the watchdog: the target stops where it is at that moment
        c.remote(Remote::Freeze, 4.0);
        assert_eq!(c.target_at(4.0), [11.0, 0.0, 4.5]);
        assert_eq!(c.target_at(100.0), [11.0, 0.0, 4.5]);
        // back to the scene's path
        c.set_target(None);
        assert_eq!(c.target_at(7.0), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn the_path_is_piecewise_linear_and_held_at_its_ends() {
        let path = [
            Waypoint {
                t_s: 1.0,
                position_m: [0.0, 0.0, 0.0],
            },
            Waypoint {
                t_s: 3.0,
                position_m: [2.0, -4.0, 1.0],
            },
        ];
        assert_eq!(path_at(&path, 0.0, None), ([0.0; 3], [0.0; 3]));
        let (p, v) = path_at(&path, 2.0, None);
        assert_eq!(p, [1.0, -2.0, 0.5]);
        assert_eq!(v, [1.0, -2.0, 0.5]);
        assert_eq!(path_at(&path, 9.0, None), ([2.0, -4.0, 1.0], [0.0; 3]));
    }

    #[test]
    fn an_acceleration_limited_segment_goes_rest_to_rest_in_its_time() {
        // 10 m in 20 s at 0.5 m/s²: cruise (10 − √80)/2 = 0.5279 m/s after 1.056 s
        let path = [
            Waypoint {
                t_s: 0.0,
                position_m: [0.0; 3],
            },
            Waypoint {
                t_s: 20.0,
                position_m: [10.0, 0.0, 0.0],
            },
        ];
        let at = |t: f64| path_at(&path, t, Some(0.5));
        let cruise = (10.0 - 80f64.sqrt()) / 2.0;
        let ramp = cruise / 0.5;
        assert!((at(10.0).1[0] - cruise).abs() < 1e-12);
        assert!(
            (at(0.5).1[0] - 0.25).abs() < 1e-12,
            "accelerating at 0.5 m/s²"
        );
        assert!((at(0.5).0[0] - 0.0625).abs() < 1e-12, "s = a·t²/2");
        assert!((at(ramp).0[0] - cruise * ramp / 2.0).abs() < 1e-9);
        assert!((at(20.0).0[0] - 10.0).abs() < 1e-12 && at(20.0).1[0].abs() < 1e-12);
        assert!((at(19.5).1[0] - 0.25).abs() < 1e-12, "decelerating");
        // the speed never jumps: finite differences of the position match it
        for k in 1..2000 {
            let t = k as f64 * 0.01;
            let fd = (at(t + 1e-6).0[0] - at(t - 1e-6).0[0]) / 2e-6;
            assert!((fd - at(t).1[0]).abs() < 1e-5, "t = {t}");
        }
    }
}
