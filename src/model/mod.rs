//! The compiled, immutable model of a scene (MuJoCo's `mjModel`): everything
//! that does not change while stepping. Built only by [`crate::scene::compile`].

pub mod control;
pub mod render;
pub mod signals;
pub mod structures;

use crate::command::ValveCommand;
use crate::hydraulics::{ActuatorParams, HpuParams, Integrator};

/// A chamber pressure above this many times the supply means divergence
/// (the run stops); the scene checker refuses initial pressures above it.
pub const DIVERGED_PRESSURE_FACTOR: f64 = 4.0;

/// Mechanics steps above this are warned about (docs/hydraulics.md).
pub const MECHANICS_STEP_WARN_S: f64 = 2.0e-3;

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
    /// A holding brake on what the motor drives (`[actuators.NAME.brake]`).
    pub brake: Option<BrakeModel>,
}

/// A spring-applied, hydraulically released holding brake on what a motor
/// drives (the king's slew, the winch drum), as standard on offshore cranes:
/// released while the drive's valve is commanded, applied once the command
/// has stayed neutral for `apply_delay_s` (and released throughout while the
/// tool-point controller drives the crane). Applied, it holds the joint still
/// with any torque up to `holding_torque_n_m` and slips with that torque
/// beyond it (docs/hydraulics.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeModel {
    /// Holding torque at the king or the drum [N·m].
    pub holding_torque_n_m: f64,
    /// Command magnitude above which the brake is released [-].
    pub release_command: f64,
    /// Neutral time before the brake applies [s].
    pub apply_delay_s: f64,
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
    /// The multibody crane on its vessel.
    Crane(Box<CraneModel>),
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
    /// Clip defaults and cameras.
    pub render: RenderModel,
    /// The sea and the vessel's response to it.
    pub sea: crate::sea::SeaModel,
    /// The signal table: every recorded column, its unit, meaning and source.
    pub signals: Vec<signals::SignalModel>,
    /// Tool-point control and compensation (`[control]`, crane scenes).
    pub control: Option<control::ControlModel>,
}

impl Model {
    /// Number of whole output intervals in `duration_s` (rounded to the nearest).
    pub fn output_rows_for(&self, duration_s: f64) -> u64 {
        (duration_s / self.solver.output_interval_s).round() as u64
    }

    /// The uncompensated reference of a compensating scene: the same model
    /// with the controller off (None: the scene does not compensate).
    pub fn uncompensated(&self) -> Option<Model> {
        let c = self
            .control
            .as_ref()
            .filter(|c| c.mode == control::Mode::Compensate)?;
        let mut off = self.clone();
        off.control = Some(c.off());
        Some(off)
    }
}

/// Mass properties of a rigid body in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyModel {
    /// Mass [kg].
    pub mass_kg: f64,
    /// Centre of mass in the body frame [m].
    pub com_m: [f64; 3],
    /// Principal inertia about the CoM along the body frame's x, y, z [kg·m²].
    pub inertia_kg_m2: [f64; 3],
}

/// A body lying along a cylinder axis (barrel or piston+rod).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxialBodyModel {
    /// Mass [kg].
    pub mass_kg: f64,
    /// Distance of the CoM from the body's pin along the axis, towards the
    /// other pin [m].
    pub com_from_pin_m: f64,
    /// Inertia about the long axis [kg·m²].
    pub axial_inertia_kg_m2: f64,
    /// Inertia about a transverse axis through the CoM [kg·m²].
    pub transverse_inertia_kg_m2: f64,
}

/// One pair of cylinders side by side, symmetric about the luffing plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderPairModel {
    /// Base pin in the parent's plane coordinates (king: (s, z); boom: (x_b, z_b)) [m].
    pub base_pin_m: [f64; 2],
    /// Rod pin in the child's plane coordinates (boom: (x_b, z_b); jib: (x_j, z_j)) [m].
    pub rod_pin_m: [f64; 2],
    /// Distance of each cylinder from the luffing plane [m].
    pub lateral_offset_m: f64,
    /// Pin-to-pin length at zero stroke [m], from the parked angle.
    pub closed_length_m: f64,
    /// The barrel (pinned at the base).
    pub barrel: AxialBodyModel,
    /// Piston and rod (pinned at the rod end).
    pub rod: AxialBodyModel,
}

/// The multibody crane of `docs/crane.md` on its vessel.
#[derive(Debug, Clone, PartialEq)]
pub struct CraneModel {
    /// Crane base frame origin in the vessel frame [m].
    pub base_in_vessel_m: [f64; 3],
    /// The king (slews about the base z axis).
    pub king: BodyModel,
    /// The main boom (frame at the main pin).
    pub boom: BodyModel,
    /// The knuckle jib (frame at the knuckle pin).
    pub jib: BodyModel,
    /// Main pin in the luffing plane (s, z) of the king [m].
    pub main_pin_m: [f64; 2],
    /// Knuckle pin on the boom's x axis [m].
    pub knuckle_pin_x_m: f64,
    /// Tool point on the jib's x axis [m].
    pub tool_point_x_m: f64,
    /// Boom angle θ1 at zero main stroke [rad].
    pub parked_boom_angle_rad: f64,
    /// Jib angle φ at zero knuckle stroke [rad].
    pub parked_jib_angle_rad: f64,
    /// Main (luffing) cylinders, king → boom.
    pub main_cylinders: CylinderPairModel,
    /// Knuckle cylinders, boom → jib.
    pub knuckle_cylinders: CylinderPairModel,
    /// Initial main stroke [m].
    pub initial_main_stroke_m: f64,
    /// Initial knuckle stroke [m].
    pub initial_knuckle_stroke_m: f64,
    /// Initial slew angle [rad].
    pub initial_slew_rad: f64,
    /// Contact solver sweeps per step of the hoist (and the rapier reference
    /// crane's velocity iterations).
    pub solver_iterations: usize,
    /// The drives in command order (the unit table): each names its actuator,
    /// what it moves and how many hydraulic units act in parallel.
    pub drives: Vec<DriveModel>,
    /// The crane vessel's main deck, a collider when the crane has a load.
    pub deck: DeckModel,
    /// Hoist winch, rope, hook and payload (`[winch]`); `None`: a crane without them.
    pub load: Option<LoadModel>,
    /// A supply vessel's deck (`[supply_vessel]`); its motion is the sea's.
    pub supply_deck: Option<DeckModel>,
    /// What the load and the crane collide with (the drawn assets' solids);
    /// `None`: nothing (a crane built without a scene).
    pub structures: Option<std::sync::Arc<structures::StructuresModel>>,
}

/// A vessel's deck as a box (the hull down to 1 m below the deck), in the
/// vessel's own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeckModel {
    /// Length along the vessel's x [m].
    pub length_m: f64,
    /// Beam along y [m].
    pub beam_m: f64,
    /// Deck height above the vessel frame's waterline origin [m].
    pub height_m: f64,
    /// Coulomb friction coefficient of the deck against a payload [-].
    pub friction: f64,
}

/// The hoist winch's drum and end stops (its motor and valve are the
/// `winch` actuator's; the motor's gear ratio is motor/drum speed and its
/// bearing damping the drum's viscous friction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WinchModel {
    /// Drum radius to the rope's centre [m].
    pub drum_radius_m: f64,
    /// Drum, gear and motor inertia at the drum [kg·m²].
    pub drum_inertia_kg_m2: f64,
    /// Unstretched rope length at t = 0 [m].
    pub initial_rope_length_m: f64,
    /// Shortest rope (end stop when hauling in) [m].
    pub min_rope_length_m: f64,
    /// Longest rope (end stop when paying out) [m].
    pub max_rope_length_m: f64,
}

/// The hoist rope from the sheave at the tool point to the hook.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RopeModel {
    /// Axial stiffness EA [N].
    pub axial_stiffness_n: f64,
    /// Damping ratio of the rope's stretch mode [-].
    pub damping_ratio: f64,
}

/// A payload slung rigidly under the hook (a box, CoM at its centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadModel {
    /// Length, width, height (x, y, z in the hook frame) [m].
    pub size_m: [f64; 3],
    /// Mass [kg].
    pub mass_kg: f64,
    /// Hook to the payload's top face [m].
    pub sling_length_m: f64,
}

/// Where the hook starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoadStart {
    /// At rest on the rope under the tool point, the rope stretched by the weight.
    Hanging,
    /// Under the tool point with the payload's (or hook's) bottom this high
    /// above the crane vessel's deck (0: resting on it), the rope this much
    /// longer than the sheave-to-hook distance (slack).
    UnderToolPoint {
        /// Bottom above the deck [m].
        clearance_m: f64,
        /// Rope length beyond the sheave-to-hook distance [m].
        slack_m: f64,
    },
}

/// Winch, rope, hook block and optional payload: one free body on a rope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadModel {
    /// The drum.
    pub winch: WinchModel,
    /// The rope.
    pub rope: RopeModel,
    /// Hook block mass [kg] (a sphere of 0.3 m radius for contacts).
    pub hook_mass_kg: f64,
    /// The payload, if any.
    pub payload: Option<PayloadModel>,
    /// Initial placement.
    pub start: LoadStart,
}

impl LoadModel {
    /// Hook plus payload [kg].
    pub fn total_mass_kg(&self) -> f64 {
        self.hook_mass_kg + self.payload.map_or(0.0, |p| p.mass_kg)
    }
}

/// Radius of the hook block's contact sphere [m].
pub const HOOK_RADIUS_M: f64 = 0.3;

impl CraneModel {
    /// The same crane with no winch, rope, payload or supply deck (the
    /// luffing and slewing mechanism alone: comparisons of formulations).
    pub fn without_hoist(&self) -> CraneModel {
        let mut crane = self.clone();
        crane.load = None;
        crane.supply_deck = None;
        crane.drives.retain(|d| d.mechanism != Mechanism::Winch);
        crane
    }

    /// The drive moving `mechanism`.
    pub fn drive(&self, mechanism: Mechanism) -> Option<&DriveModel> {
        self.drives.iter().find(|d| d.mechanism == mechanism)
    }

    /// Every hydraulic unit in task order: (drive index, what it moves,
    /// cylinder index within its pair).
    ///
    /// One unit per drive: a drive's identical cylinders (a pair, symmetric
    /// about the luffing plane, each with its own valve fed the same command)
    /// behave identically, so one unit computes one of them, at the pair's mean
    /// stroke and rate, and its force is applied to each cylinder.
    pub fn units(&self) -> impl Iterator<Item = UnitModel> + '_ {
        self.drives.iter().enumerate().map(|(d, drive)| UnitModel {
            drive: d,
            mechanism: drive.mechanism,
            count: drive.count as usize,
        })
    }
}

/// Which cylinder pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pair {
    /// Main (luffing) cylinders, king → boom.
    Main,
    /// Knuckle cylinders, boom → jib.
    Knuckle,
}

/// What a drive moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mechanism {
    /// A set of parallel cylinders between two bodies (stroke in metres).
    Cylinders(Pair),
    /// The slew ring: a motor turning the king (angle in radians).
    Slew,
    /// The hoist winch: a motor turning the drum (drum angle in radians,
    /// positive hauling in).
    Winch,
}

impl Mechanism {
    /// True for a rotary (motor) drive.
    pub fn is_rotary(self) -> bool {
        matches!(self, Mechanism::Slew | Mechanism::Winch)
    }
}

/// One drive role of the crane: the name a scene gives its actuator, what it
/// moves and how many identical units it has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveRole {
    /// Actuator name in scenes, signals, the IPC layout and the HMI.
    pub name: &'static str,
    /// What it moves.
    pub mechanism: Mechanism,
    /// Hydraulic units in parallel (cylinders of a pair, motors on the ring).
    pub count: u32,
    /// Present only when the scene has the drive's table (`[winch]`); the
    /// others are always there.
    pub optional: bool,
}

/// The crane's drives in command order: the one table every command vector,
/// IPC valve array, HMI row and signal group follows. A new drive is a row here
/// (plus its mechanism in `mechanics`).
pub const CRANE_DRIVES: [DriveRole; 4] = [
    DriveRole {
        name: "main",
        mechanism: Mechanism::Cylinders(Pair::Main),
        count: 2,
        optional: false,
    },
    DriveRole {
        name: "knuckle",
        mechanism: Mechanism::Cylinders(Pair::Knuckle),
        count: 2,
        optional: false,
    },
    DriveRole {
        name: "slew",
        mechanism: Mechanism::Slew,
        count: 1,
        optional: false,
    },
    DriveRole {
        name: "winch",
        mechanism: Mechanism::Winch,
        count: 1,
        optional: true,
    },
];

/// A compiled drive: a role bound to its actuator.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveModel {
    /// Actuator name.
    pub name: String,
    /// Index into [`Model::actuators`].
    pub actuator: usize,
    /// What it moves.
    pub mechanism: Mechanism,
    /// Hydraulic units in parallel (the actuator's `count`).
    pub count: u32,
    /// Its holding brake (the actuator's).
    pub brake: Option<BrakeModel>,
}

/// One hydraulic unit of the task: which drive, what it moves, which of the drive's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitModel {
    /// Index into [`CraneModel::drives`].
    pub drive: usize,
    /// What it moves.
    pub mechanism: Mechanism,
    /// Identical cylinders it drives (its force acts on each); 1 for a motor.
    pub count: usize,
}

/// How a camera moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CameraKind {
    /// Fixed eye and target [m].
    Fixed {
        /// Eye [m].
        eye_m: [f64; 3],
        /// Target [m].
        target_m: [f64; 3],
    },
    /// Orbiting a target at a distance and elevation; azimuth advances with time.
    Orbit {
        /// Target [m].
        target_m: [f64; 3],
        /// Distance [m].
        distance_m: f64,
        /// Azimuth at t = 0 [rad].
        azimuth_rad: f64,
        /// Elevation [rad].
        elevation_rad: f64,
        /// Azimuth rate [rad/s].
        rate_rad_s: f64,
    },
    /// Eye at a world offset from a moving point, looking at it.
    Follow {
        /// Offset [m].
        offset_m: [f64; 3],
        /// What it follows.
        target: FollowTarget,
    },
    /// The operator's view from the cabin on the king (it slews with the
    /// king and rides the vessel), looking at the hook (the tool point
    /// without a hoist).
    Cabin,
}

/// What a follow camera follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FollowTarget {
    /// The tool point.
    Tool,
    /// The hook (the tool point without a hoist).
    Hook,
    /// The supply vessel's deck centre (the tool point without one).
    SupplyDeck,
}

/// The cabin's eye in the king's frame [m]: beside the king, above its base.
pub const CABIN_EYE_IN_KING_M: [f64; 3] = [0.6, 2.2, 3.4];

/// A named camera.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraModel {
    /// Name (`--camera NAME`).
    pub name: String,
    /// Motion.
    pub kind: CameraKind,
    /// Vertical field of view [rad].
    pub fov_rad: f64,
}

/// Clip defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderModel {
    /// Frames per second.
    pub fps: u32,
    /// Frame width [px].
    pub width: u32,
    /// Frame height [px].
    pub height: u32,
    /// Cameras; the default first.
    pub cameras: Vec<CameraModel>,
    /// Unit vector towards the sun (world).
    pub sun_direction: [f64; 3],
    /// Draw overlays: the tool-point controller's target while it drives.
    pub overlays: bool,
    /// Anti-aliasing and shadow map of clips, stills and the viewer.
    pub quality: render::Quality,
}

/// The asset folder: `CRANETWIN_ASSETS`, else the repository's `assets/`
/// (meshes, and the RAO tables a scene names by a path relative to it).
pub fn default_assets_dir() -> std::path::PathBuf {
    std::env::var_os("CRANETWIN_ASSETS").map_or_else(
        || std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets"),
        std::path::PathBuf::from,
    )
}
