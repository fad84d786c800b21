//! The scene file's TOML schema, as written by users. Every table rejects
//! unknown keys; every model parameter is optional and defaults as documented
//! in the README's scene reference. Validation and defaults live in `compile`.

use indexmap::IndexMap;
use serde::Deserialize;

/// Fixed-length arrays read exactly: serde's arrays ignore extra items, so
/// `[1, 2, 3, 4]` for a 3-vector would silently lose one. Too many items are
/// refused as firmly as too few, at the array's place in the file.
mod exact {
    use serde::Deserialize;
    use serde::de::{Deserializer, Error};

    fn exact<E: Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
        let n = v.len();
        <[f64; N]>::try_from(v)
            .map_err(|_| E::invalid_length(n, &format!("exactly {N} numbers").as_str()))
    }

    /// An optional array of exactly N numbers.
    pub fn array<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<[f64; N]>, D::Error> {
        Option::<Vec<f64>>::deserialize(d)?
            .map(exact::<D::Error, N>)
            .transpose()
    }

    /// An optional list of rows, each exactly N numbers.
    pub fn rows<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<Vec<[f64; N]>>, D::Error> {
        Option::<Vec<Vec<f64>>>::deserialize(d)?
            .map(|v| v.into_iter().map(exact::<D::Error, N>).collect())
            .transpose()
    }

    /// An optional list of pairs, each exactly two numbers.
    pub fn pairs<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<[f64; 2]>>, D::Error> {
        Option::<Vec<Vec<f64>>>::deserialize(d)?
            .map(|v| v.into_iter().map(exact::<D::Error, 2>).collect())
            .transpose()
    }
}

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// `[scene]`: name, description, duration.
    pub scene: SceneMeta,
    /// `[solver]`: steps and output interval.
    #[serde(default)]
    pub solver: SolverSpec,
    /// `[hpu]`: supply and tank pressure.
    #[serde(default)]
    pub hpu: HpuSpec,
    /// `[bench]`: present for a hydraulics-only bench (lumped mass).
    pub bench: Option<BenchSpec>,
    /// `[crane]`: present for a scene with the multibody crane.
    pub crane: Option<CraneSpec>,
    /// `[actuators.NAME]`, in file order.
    #[serde(default)]
    pub actuators: IndexMap<String, ActuatorSpec>,
    /// `[render]`: clip defaults.
    #[serde(default)]
    pub render: RenderSpec,
    /// `[cameras.NAME]`, in file order; the first is the default.
    #[serde(default)]
    pub cameras: IndexMap<String, CameraSpec>,
    /// `[sea]`: waves (crane scenes); absent is still water.
    pub sea: Option<SeaSpec>,
    /// `[vessel]`: the vessel's motion response.
    pub vessel: Option<VesselSpec>,
    /// `[winch]`: the hoist winch, rope and hook (crane scenes; absent: none).
    pub winch: Option<WinchSpec>,
    /// `[payload]`: a box slung under the hook (needs `[winch]`).
    pub payload: Option<PayloadSpec>,
    /// `[supply_vessel]`: a second hull alongside with its own deck.
    pub supply_vessel: Option<SupplyVesselSpec>,
    /// `[control]`: tool-point control and motion compensation.
    pub control: Option<ControlSpec>,
}

/// Controller modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlModeSpec {
    /// Off.
    Off,
    /// Follow the path in the vessel frame.
    Hold,
    /// Hold the path in the world or on the supply deck.
    Compensate,
}

/// Path frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameSpec {
    /// The crane vessel.
    Vessel,
    /// The world.
    World,
    /// The supply vessel.
    SupplyDeck,
    /// The world horizontally, the supply deck's heave vertically.
    SupplyHeave,
}

/// `[control]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSpec {
    /// `"off"`, `"hold"` or `"compensate"`.
    pub mode: ControlModeSpec,
    /// `"vessel"` (hold's default), `"world"` (compensate's) or `"supply_deck"`.
    pub frame: Option<FrameSpec>,
    /// Tool-point path `[[t_s, x_m, y_m, z_m], …]` in the frame; absent: where it starts.
    #[serde(default, deserialize_with = "exact::rows")]
    pub path: Option<Vec<[f64; 4]>>,
    /// Each path segment rest to rest at this acceleration [m/s²]; absent:
    /// constant speed per segment.
    pub path_accel_m_s2: Option<f64>,
    /// Position gain [1/s], default 0.8.
    pub position_gain_per_s: Option<f64>,
    /// Least-squares damping [m], default 0.05.
    pub damping_m: Option<f64>,
    /// Motion reference unit latency [s], default 0.01.
    pub mru_latency_s: Option<f64>,
    /// MRU heave noise (standard deviation) [m], default 0.
    pub mru_noise_m: Option<f64>,
    /// MRU roll and pitch noise (standard deviation) [deg], default 0.
    pub mru_noise_deg: Option<f64>,
    /// Statistics from this time on [s], default the sea's ramp-in (or 0).
    pub measure_from_s: Option<f64>,
    /// The controller takes the valves from this time on [s], default 0; a
    /// path-less target is where the tool point is then.
    pub engage_s: Option<f64>,
    /// The engagement's blend from the held tool point to the target [s],
    /// default 0 (a step).
    pub engage_ramp_s: Option<f64>,
    /// Dynamic pressure feedback gain [-], default 0.02.
    pub pressure_feedback: Option<f64>,
    /// Share of the slew's oil compression flow fed forward [-], default 0.
    pub slew_compression_feedforward: Option<f64>,
    /// Share of the slew's weight load (crane and payload on the tilted king
    /// axis) the controller models [-], default 0.
    pub slew_weight_model: Option<f64>,
    /// Share of the pump's largest flow the controller's drives may ask
    /// together [-], default 0.9 (0: no limit).
    pub pump_flow_share: Option<f64>,
    /// Statistics until this time [s], default: the end.
    pub measure_until_s: Option<f64>,
    /// From this time on [s] the controller holds in `switch_frame`.
    pub switch_s: Option<f64>,
    /// The frame after `switch_s`.
    pub switch_frame: Option<FrameSpec>,
    /// What compensates vertically: `"arms"` (default) or `"winch"` (the
    /// rope's length; needs a `[winch]`).
    pub vertical: Option<VerticalSpec>,
    /// With `vertical = "winch"`: gain on the rope length's error [1/s], default 8.
    pub rope_gain_per_s: Option<f64>,
}

/// `[control] vertical`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VerticalSpec {
    /// Slew, boom and jib hold all three axes.
    Arms,
    /// The winch holds the hook's height; the arms the horizontal.
    Winch,
}

/// HPU models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HpuModelSpec {
    /// Constant supply pressure (the thesis).
    Ideal,
    /// Pressure-compensated pump with a supply line.
    Pump,
}

/// How the hook starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoadStartSpec {
    /// Hanging at rest on the rope under the tool point.
    Hanging,
    /// Under the tool point on (or `clearance_m` above) the crane vessel's deck.
    OnDeck,
}

/// `[winch]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WinchSpec {
    /// Drum radius [m], default 0.40.
    pub drum_radius_m: Option<f64>,
    /// Drum + motor inertia at the drum [kg·m²], default 400.
    pub drum_inertia_kg_m2: Option<f64>,
    /// Initial unstretched rope length when hanging [m], default 10.
    pub rope_length_m: Option<f64>,
    /// Shortest rope [m], default 0.5.
    pub min_rope_length_m: Option<f64>,
    /// Longest rope [m], default 60.
    pub max_rope_length_m: Option<f64>,
    /// Rope axial stiffness EA [N], default 5e7.
    pub rope_stiffness_n: Option<f64>,
    /// Rope damping ratio [-], default 0.05.
    pub rope_damping_ratio: Option<f64>,
    /// Hook block mass [kg], default 300.
    pub hook_mass_kg: Option<f64>,
    /// `"hanging"` (default) or `"on_deck"`.
    pub start: Option<LoadStartSpec>,
    /// on_deck: the payload's bottom above the deck [m], default 0.
    pub clearance_m: Option<f64>,
    /// on_deck: rope beyond the sheave-to-hook distance [m], default 0.2.
    pub slack_m: Option<f64>,
}

/// `[payload]`: a box under the hook (default a 20 ft container).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    /// Length, width, height [m], default 6.06 × 2.44 × 2.59.
    #[serde(default, deserialize_with = "exact::array")]
    pub size_m: Option<[f64; 3]>,
    /// Mass [kg], default 5000.
    pub mass_kg: Option<f64>,
    /// Hook to the payload's top [m], default 2.5.
    pub sling_length_m: Option<f64>,
}

/// `[supply_vessel]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupplyVesselSpec {
    /// Length [m], default 80.
    pub length_m: Option<f64>,
    /// Beam [m], default 18.
    pub beam_m: Option<f64>,
    /// Deck height above its waterline [m], default 1.5.
    pub freeboard_m: Option<f64>,
    /// World (x, y) of its waterline origin [m], default alongside to starboard.
    #[serde(default, deserialize_with = "exact::array")]
    pub position_m: Option<[f64; 2]>,
    /// Heading from +x towards +y [deg], default 0.
    pub heading_deg: Option<f64>,
    /// `[supply_vessel.response]`: its RAO, the keys of `[vessel]`.
    pub response: Option<VesselSpec>,
}

/// `[scene]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneMeta {
    /// Human-readable name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Simulated duration [s].
    pub duration_s: f64,
}

/// `[solver]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// Hydraulic task cycle [s], default 1e-4.
    pub hydraulic_step_s: Option<f64>,
    /// Mechanics step [s], default 1e-3.
    pub mechanics_step_s: Option<f64>,
    /// Signal output interval [s], default 0.01.
    pub output_interval_s: Option<f64>,
    /// `"rk4"` (default) or `"euler"`.
    pub integrator: Option<IntegratorSpec>,
}

/// Integrator names.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntegratorSpec {
    /// Forward Euler.
    Euler,
    /// Classic RK4.
    Rk4,
}

/// `[hpu]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HpuSpec {
    /// Supply pressure [Pa] (pump: the compensator setting).
    pub supply_pressure_pa: Option<f64>,
    /// Tank pressure [Pa].
    pub tank_pressure_pa: Option<f64>,
    /// `"ideal"` (default) or `"pump"`.
    pub model: Option<HpuModelSpec>,
    /// pump: largest flow [L/min], default 1500.
    pub max_flow_lpm: Option<f64>,
    /// pump: compensator regulation band [Pa], default 10 bar.
    pub regulation_band_pa: Option<f64>,
    /// pump: supply-line volume [m³], default 0.02.
    pub supply_volume_m3: Option<f64>,
    /// pump: main relief set pressure [Pa], default supply + 30 bar.
    pub main_relief_pressure_pa: Option<f64>,
}

/// `[bench]`: one actuator on a lumped mass with a constant load.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchSpec {
    /// Name of the actuator in `[actuators]`.
    pub actuator: String,
    /// Moving mass [kg].
    pub mass_kg: f64,
    /// Constant load opposing extension [N].
    pub load_force_n: f64,
    /// Initial stroke [m], default 0.
    pub initial_stroke_m: Option<f64>,
    /// Initial velocity [m/s], default 0.
    pub initial_velocity_m_s: Option<f64>,
}

/// Actuator kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActuatorKindSpec {
    /// Valve-controlled cylinder.
    Cylinder,
    /// Slew motor.
    Motor,
}

/// `[actuators.NAME]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    /// `"cylinder"` or `"motor"`; in a crane scene it defaults from the name.
    pub kind: Option<ActuatorKindSpec>,
    /// Bore diameter [m].
    pub bore_m: Option<f64>,
    /// Rod diameter [m].
    pub rod_m: Option<f64>,
    /// Stroke [m].
    pub stroke_m: Option<f64>,
    /// Dead volume of chamber A [m³].
    pub dead_volume_a_m3: Option<f64>,
    /// Dead volume of chamber B [m³].
    pub dead_volume_b_m3: Option<f64>,
    /// Effective bulk modulus [Pa].
    pub bulk_modulus_pa: Option<f64>,
    /// Motor displacement [m³/rev].
    pub displacement_m3_per_rev: Option<f64>,
    /// Motor hydro-mechanical efficiency [-].
    pub efficiency_hm: Option<f64>,
    /// Motor line volume per side [m³].
    pub line_volume_m3: Option<f64>,
    /// Slew gear ratio [-].
    pub gear_ratio: Option<f64>,
    /// Slew bearing viscous friction at the king [N·m·s/rad].
    pub bearing_damping_n_m_s_per_rad: Option<f64>,
    /// Initial pressure of chamber/line A [Pa].
    pub initial_pressure_a_pa: Option<f64>,
    /// Initial pressure of chamber/line B [Pa].
    pub initial_pressure_b_pa: Option<f64>,
    /// `[actuators.NAME.valve]`.
    #[serde(default)]
    pub valve: ValveSpec,
    /// `[actuators.NAME.relief]`: port relief and anti-cavitation valves on
    /// both chambers (absent: none, as in the thesis).
    pub relief: Option<ReliefSpec>,
    /// `[actuators.NAME.brake]`: a holding brake on what a motor drives
    /// (absent: none, as in the thesis).
    pub brake: Option<BrakeSpec>,
    /// `[actuators.NAME.friction]`.
    #[serde(default)]
    pub friction: FrictionSpec,
    /// `[actuators.NAME.end_stop]`.
    #[serde(default)]
    pub end_stop: EndStopSpec,
    /// `[actuators.NAME.command]`; absent means a neutral valve.
    pub command: Option<CommandSpec>,
}

/// `[actuators.NAME.valve]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValveSpec {
    /// Flow coefficient [L/min/√bar].
    pub kv_lpm_per_sqrt_bar: Option<f64>,
    /// Cracking pressure [Pa].
    pub crack_pressure_pa: Option<f64>,
    /// Spool bandwidth [rad/s].
    pub spool_bandwidth_rad_s: Option<f64>,
    /// Spool damping ratio [-].
    pub spool_damping_ratio: Option<f64>,
    /// A check valve in the P port: no flow from a port back into the
    /// supply (default false, the thesis' valve).
    pub supply_check: Option<bool>,
}

/// `[actuators.NAME.friction]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Viscous [N·s/m].
    pub viscous_n_s_per_m: Option<f64>,
    /// tanh sign smoothing [s/m].
    pub sign_smoothing_s_per_m: Option<f64>,
    /// Coulomb [N].
    pub coulomb_n: Option<f64>,
    /// Static excess [N].
    pub static_n: Option<f64>,
    /// Stribeck velocity [m/s].
    pub stribeck_velocity_m_s: Option<f64>,
}

/// `[actuators.NAME.end_stop]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndStopSpec {
    /// Stiffness [N/m].
    pub stiffness_n_per_m: Option<f64>,
    /// Damping [N·s/m].
    pub damping_n_s_per_m: Option<f64>,
}

/// Command program names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProgramSpec {
    /// `value`.
    Constant,
    /// `before`, `after`, `time_s`.
    Step,
    /// `y0`, `y1`, `y3`, `times_s` (six breakpoints).
    Ramp,
    /// `points = [[t, u], …]`.
    Table,
}

/// `[actuators.NAME.command]`; which keys apply depends on `program`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandSpec {
    /// The program.
    pub program: ProgramSpec,
    /// Valve enable, default true.
    pub enabled: Option<bool>,
    /// constant: the value.
    pub value: Option<f64>,
    /// step: value before.
    pub before: Option<f64>,
    /// step: value after.
    pub after: Option<f64>,
    /// step: time [s].
    pub time_s: Option<f64>,
    /// ramp: y0.
    pub y0: Option<f64>,
    /// ramp: y1.
    pub y1: Option<f64>,
    /// ramp: y3.
    pub y3: Option<f64>,
    /// ramp: t0…t5 [s].
    pub times_s: Option<Vec<f64>>,
    /// table: `[t_s, u]` points.
    #[serde(default, deserialize_with = "exact::pairs")]
    pub points: Option<Vec<[f64; 2]>>,
}

/// `[crane]`: overrides of the reference crane (`docs/crane.md`).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CraneSpec {
    /// Crane base frame origin in the vessel frame [m].
    #[serde(default, deserialize_with = "exact::array")]
    pub base_in_vessel_m: Option<[f64; 3]>,
    /// Main pin (s, z) in the king's luffing plane [m].
    #[serde(default, deserialize_with = "exact::array")]
    pub main_pin_m: Option<[f64; 2]>,
    /// Knuckle pin on the boom's x axis [m].
    pub knuckle_pin_x_m: Option<f64>,
    /// Tool point on the jib's x axis [m].
    pub tool_point_x_m: Option<f64>,
    /// Boom angle at zero main stroke [deg].
    pub parked_boom_angle_deg: Option<f64>,
    /// Jib angle at zero knuckle stroke [deg].
    pub parked_jib_angle_deg: Option<f64>,
    /// Initial main stroke [m].
    pub initial_main_stroke_m: Option<f64>,
    /// Initial knuckle stroke [m].
    pub initial_knuckle_stroke_m: Option<f64>,
    /// Initial slew angle [deg].
    pub initial_slew_deg: Option<f64>,
    /// Rapier velocity-solver iterations per step.
    pub solver_iterations: Option<u32>,
    /// `[crane.king]`.
    pub king: Option<BodySpec>,
    /// `[crane.boom]`.
    pub boom: Option<BodySpec>,
    /// `[crane.jib]`.
    pub jib: Option<BodySpec>,
    /// `[crane.main_cylinders]`.
    pub main_cylinders: Option<PairSpec>,
    /// `[crane.knuckle_cylinders]`.
    pub knuckle_cylinders: Option<PairSpec>,
}

/// Mass properties of a body in its own frame.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Mass [kg].
    pub mass_kg: Option<f64>,
    /// Centre of mass in the body frame [m].
    #[serde(default, deserialize_with = "exact::array")]
    pub com_m: Option<[f64; 3]>,
    /// Principal inertia about the body frame's x, y, z [kg·m²].
    #[serde(default, deserialize_with = "exact::array")]
    pub inertia_kg_m2: Option<[f64; 3]>,
}

/// Pin positions of a cylinder pair.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairSpec {
    /// Base pin in the parent's plane coordinates [m].
    #[serde(default, deserialize_with = "exact::array")]
    pub base_pin_m: Option<[f64; 2]>,
    /// Rod pin in the child's plane coordinates [m].
    #[serde(default, deserialize_with = "exact::array")]
    pub rod_pin_m: Option<[f64; 2]>,
    /// Distance of each cylinder from the luffing plane [m].
    pub lateral_offset_m: Option<f64>,
}

/// `[render]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderSpec {
    /// Frames per second of clips, default 30.
    pub fps: Option<u32>,
    /// Frame width [px], default 1280.
    pub width: Option<u32>,
    /// Frame height [px], default 720.
    pub height: Option<u32>,
    /// Default camera name.
    pub camera: Option<String>,
    /// Sun elevation above the horizon [deg], default 35.
    pub sun_elevation_deg: Option<f64>,
    /// Sun azimuth, from +x towards +y [deg], default 220.
    pub sun_azimuth_deg: Option<f64>,
    /// Draw overlays (the tool-point controller's target), default true.
    pub overlays: Option<bool>,
    /// Anti-aliasing of clips and stills: `none` (default), `fxaa` or `msaa4`.
    pub antialiasing: Option<AntialiasingSpec>,
    /// The sun's shadow map [px per side], a power of two in 256..=4096, default 1024.
    pub shadow_map_px: Option<u32>,
}

/// Anti-aliasing choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AntialiasingSpec {
    /// One sample per pixel.
    None,
    /// One sample per pixel, then FXAA.
    Fxaa,
    /// Four samples per pixel.
    Msaa4,
}

/// Camera kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CameraKindSpec {
    /// Fixed eye and target.
    Fixed,
    /// Orbiting a target.
    Orbit,
    /// Following the tool point (or the hook, or the supply deck) at an offset.
    Follow,
    /// The operator's cabin on the king.
    Cabin,
}

/// What a follow camera follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FollowTargetSpec {
    /// The tool point (default).
    Tool,
    /// The hook.
    Hook,
    /// The supply vessel's deck.
    SupplyDeck,
}

/// `[cameras.NAME]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// The kind.
    pub kind: CameraKindSpec,
    /// fixed: eye [m].
    #[serde(default, deserialize_with = "exact::array")]
    pub eye_m: Option<[f64; 3]>,
    /// fixed, orbit: target [m].
    #[serde(default, deserialize_with = "exact::array")]
    pub target_m: Option<[f64; 3]>,
    /// orbit: distance from the target [m].
    pub distance_m: Option<f64>,
    /// orbit: initial azimuth from +x towards +y [deg].
    pub azimuth_deg: Option<f64>,
    /// orbit: elevation [deg].
    pub elevation_deg: Option<f64>,
    /// orbit: azimuth rate [deg/s].
    pub rate_deg_s: Option<f64>,
    /// follow: eye offset from what it follows [m].
    #[serde(default, deserialize_with = "exact::array")]
    pub offset_m: Option<[f64; 3]>,
    /// follow: `"tool"` (default), `"hook"` or `"supply_deck"`.
    pub follow: Option<FollowTargetSpec>,
    /// Vertical field of view [deg], default 45.
    pub fov_deg: Option<f64>,
}

/// Sea kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SeaKindSpec {
    /// No waves.
    Still,
    /// One Airy wave.
    Regular,
    /// An irregular JONSWAP sea.
    Jonswap,
}

/// `[sea]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeaSpec {
    /// The kind.
    pub kind: SeaKindSpec,
    /// regular: wave height, crest to trough [m].
    pub height_m: Option<f64>,
    /// regular: period [s].
    pub period_s: Option<f64>,
    /// regular: phase [deg].
    pub phase_deg: Option<f64>,
    /// jonswap: significant wave height [m].
    pub hs_m: Option<f64>,
    /// jonswap: peak period [s].
    pub tp_s: Option<f64>,
    /// jonswap: peak enhancement factor, default 3.3.
    pub gamma: Option<f64>,
    /// jonswap: spreading exponent s of cos^(2s)(Δθ/2), default 0 (long-crested).
    pub spreading_s: Option<f64>,
    /// jonswap: frequency components, default 128.
    pub components: Option<u32>,
    /// jonswap: random seed, default 1.
    pub seed: Option<u64>,
    /// (Mean) propagation direction in the vessel frame, from +x towards +y [deg].
    pub direction_deg: Option<f64>,
    /// Ramp-in time from t = 0 [s], default 10.
    pub ramp_s: Option<f64>,
}

/// `[vessel]`: the hull's response, a RAO table (WAMIT `.4`) or the
/// parametric RAO (natural periods and damping ratios).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VesselSpec {
    /// A WAMIT `.4` motion RAO table: a path relative to the scene file, or
    /// to the asset folder when no such file is beside the scene.
    pub rao_table: Option<String>,
    /// The table's length scale ULEN: its rotations are per A/ULEN [m], default 1.
    pub rao_ulen_m: Option<f64>,
    /// Heave natural period [s].
    pub heave_period_s: Option<f64>,
    /// Heave damping ratio [-].
    pub heave_damping: Option<f64>,
    /// Roll natural period [s].
    pub roll_period_s: Option<f64>,
    /// Roll damping ratio [-].
    pub roll_damping: Option<f64>,
    /// Pitch natural period [s].
    pub pitch_period_s: Option<f64>,
    /// Pitch damping ratio [-].
    pub pitch_damping: Option<f64>,
}

/// `[actuators.NAME.brake]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrakeSpec {
    /// Holding torque at the king or drum [N·m] (default twice the drive's
    /// torque at its relief pressure, or at the supply pressure without reliefs).
    pub holding_torque_n_m: Option<f64>,
    /// Command magnitude above which the brake is released [-] (default 0.01).
    pub release_command: Option<f64>,
    /// Neutral time before the brake applies [s] (default 0.3).
    pub apply_delay_s: Option<f64>,
}

/// `[actuators.NAME.relief]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReliefSpec {
    /// Relief set pressure [Pa] (default 280 bar).
    pub relief_pressure_pa: Option<f64>,
    /// Relief flow at 10 % over the set pressure [L/min] (default 100).
    pub relief_flow_lpm: Option<f64>,
    /// Check-valve refill at 1 bar below tank [L/min] (default 100).
    pub check_flow_lpm: Option<f64>,
}
