//! The crane's mechanics in reduced coordinates: the slew angle ψ, the boom
//! angle θ1 and the jib angle φ are the state, and every body's pose,
//! velocity and acceleration follows from them and the vessel's prescribed
//! motion. The king, boom and jib form an open chain on the moving vessel;
//! each cylinder (barrel on its base pin, rod on its rod pin, coaxial) rides
//! the loop its pins close, its axis angle and length functions of one joint
//! angle, so its mass and inertia enter the equations exactly with no joint to
//! hold it together. The equations are Kane's (projected Newton–Euler):
//! `M(q)·q̈ = Q − h(q, q̇, vessel)`, stepped semi-implicitly. Cylinder forces
//! enter by virtual work (`Q = F·dL/dq`), the rope by the tool point's
//! Jacobian. The hoist's hook and payload are a free body of ours with the
//! decks' contacts ([`load`]). Knows nothing of hydraulics: it reports
//! strokes and rates and applies the forces it is given. The rapier
//! impulse-joint crane this replaced is kept outside the product, in
//! `tests/support/rapier_crane.rs`, as the tests' and benchmarks' reference.

mod chain;
pub mod collide;
pub mod geometry;
pub mod kinematics;
pub mod load;

use chain::*;

use anyhow::{Result, anyhow};
use glam::{DMat3, DQuat, DVec3};

use crate::model::{AxialBodyModel, BodyModel, CraneModel, CylinderPairModel};
use crate::sea::VesselMotion;

/// Most cylinders one pair drive may have.
pub const MAX_PAIR_CYLINDERS: usize = 4;

/// Gravity [m/s²] (down the world's z): the sea's, one constant for the twin.
pub use crate::sea::G;

/// A joint rate above this means the integration diverged [rad/s]: the
/// reference crane's joints move at well under 0.5 rad/s.
pub const DIVERGED_JOINT_RATE_RAD_S: f64 = 20.0;

/// A rigid transform (rapier's f64 pose).
pub type Pose = glamx::DPose3;

/// Cylinders per pair (main, knuckle), from the drive table (2 without a row).
pub fn cylinder_counts(crane: &CraneModel) -> Result<(usize, usize)> {
    let count = |p: Pair| {
        crane
            .drive(Mechanism::Cylinders(p))
            .map_or(2, |d| d.count as usize)
    };
    let (main_count, knuckle_count) = (count(Pair::Main), count(Pair::Knuckle));
    if !(1..=MAX_PAIR_CYLINDERS).contains(&main_count)
        || !(1..=MAX_PAIR_CYLINDERS).contains(&knuckle_count)
    {
        return Err(anyhow!(
            "a cylinder drive has 1 to {MAX_PAIR_CYLINDERS} cylinders (main {main_count}, knuckle {knuckle_count})"
        ));
    }
    Ok((main_count, knuckle_count))
}

/// The vessel pose in still water: the vessel frame is the world frame.
pub fn still_vessel_pose() -> Pose {
    Pose::IDENTITY
}

pub use crate::model::Pair;
use crate::model::{Mechanism, UnitModel};

/// Stroke and stroke rate of a cylinder [m, m/s].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StrokeState {
    /// x [m], 0 fully retracted.
    pub stroke_m: f64,
    /// ẋ [m/s], positive extending.
    pub rate_m_s: f64,
}

/// World poses of everything a frame description needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CranePoses {
    /// Vessel frame.
    pub vessel: Pose,
    /// King (base frame rotated by the slew angle).
    pub king: Pose,
    /// Boom frame at the main pin.
    pub boom: Pose,
    /// Jib frame at the knuckle pin.
    pub jib: Pose,
    /// Main cylinders: (barrel, rod) from the −y to the +y side.
    pub main: [(Pose, Pose); MAX_PAIR_CYLINDERS],
    /// Knuckle cylinders.
    pub knuckle: [(Pose, Pose); MAX_PAIR_CYLINDERS],
    /// Cylinders in use per pair (main, knuckle).
    pub cylinder_counts: [usize; 2],
    /// Tool point in the world [m].
    pub tool_point_m: DVec3,
    /// The hook block's frame (at the rope's end), with a hoist.
    pub hook: Option<Pose>,
    /// The supply vessel's frame, with one.
    pub supply: Option<Pose>,
    /// The tool-point controller's target in the world, while it drives the
    /// crane (drawn as an overlay).
    pub target_m: Option<DVec3>,
    /// The latest impact's point in the world, for a few seconds after it
    /// (drawn as an overlay).
    pub impact_m: Option<DVec3>,
}

fn lerp_pose(a: &Pose, b: &Pose, alpha: f64) -> Pose {
    Pose::from_parts(
        a.translation.lerp(b.translation, alpha),
        a.rotation.slerp(b.rotation, alpha),
    )
}

impl CranePoses {
    /// Poses a fraction `alpha` ∈ [0, 1] of the way from `self` to `next`
    /// (translations lerped, rotations slerped).
    pub fn interpolate(&self, next: &CranePoses, alpha: f64) -> CranePoses {
        let pair = |a: &[(Pose, Pose); MAX_PAIR_CYLINDERS],
                    b: &[(Pose, Pose); MAX_PAIR_CYLINDERS]| {
            std::array::from_fn(|i| {
                (
                    lerp_pose(&a[i].0, &b[i].0, alpha),
                    lerp_pose(&a[i].1, &b[i].1, alpha),
                )
            })
        };
        CranePoses {
            vessel: lerp_pose(&self.vessel, &next.vessel, alpha),
            king: lerp_pose(&self.king, &next.king, alpha),
            boom: lerp_pose(&self.boom, &next.boom, alpha),
            jib: lerp_pose(&self.jib, &next.jib, alpha),
            main: pair(&self.main, &next.main),
            knuckle: pair(&self.knuckle, &next.knuckle),
            cylinder_counts: self.cylinder_counts,
            tool_point_m: self.tool_point_m.lerp(next.tool_point_m, alpha),
            hook: self
                .hook
                .zip(next.hook)
                .map(|(a, b)| lerp_pose(&a, &b, alpha)),
            supply: self
                .supply
                .zip(next.supply)
                .map(|(a, b)| lerp_pose(&a, &b, alpha)),
            target_m: match (self.target_m, next.target_m) {
                (Some(a), Some(b)) => Some(a.lerp(b, alpha)),
                (a, b) => b.or(a),
            },
            impact_m: next.impact_m.or(self.impact_m),
        }
    }
}

/// The vessel frame's motion at an instant: its pose, angular velocity and
/// acceleration, and its origin's velocity and acceleration (world frame).
/// The crane's base is prescribed by it; the sea gives it at every step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseMotion {
    /// The six values (what the pose is made of).
    pub motion: VesselMotion,
    /// The vessel frame's world pose.
    pub pose: Pose,
    /// Angular velocity [rad/s].
    pub angvel_rad_s: DVec3,
    /// Angular acceleration [rad/s²].
    pub angacc_rad_s2: DVec3,
    /// Velocity of the frame's origin [m/s].
    pub linvel_m_s: DVec3,
    /// Acceleration of the frame's origin [m/s²].
    pub linacc_m_s2: DVec3,
}

impl BaseMotion {
    /// At rest at `pose` (the six values read as zero).
    pub fn at_rest(pose: Pose) -> Self {
        Self {
            motion: VesselMotion::default(),
            pose,
            angvel_rad_s: DVec3::ZERO,
            angacc_rad_s2: DVec3::ZERO,
            linvel_m_s: DVec3::ZERO,
            linacc_m_s2: DVec3::ZERO,
        }
    }

    /// From the six values and their first two time derivatives
    /// (`[motion, rate, acceleration]`, [`crate::sea::SeaModel::vessel_motion_rates`]):
    /// the pose of [`crate::sea::SeaModel::vessel_pose`], `R = R_z(y)·R_y(p)·R_x(r)`,
    /// so `ω = ẏ·z + R_z·ṗ·y + R_z R_y·ṙ·x` and, with `ω_zy = ẏ·z + R_z·ṗ·y`,
    /// `α = ÿ·z + R_z·p̈·y + ẏ·z × R_z·ṗ·y + R_z R_y·r̈·x + ω_zy × R_z R_y·ṙ·x`;
    /// the origin moves with the translations' rates.
    pub fn from_motion(m: &[VesselMotion; 3]) -> Self {
        let [x, v, a] = m;
        let pose = crate::sea::SeaModel::vessel_pose(x);
        let yaw = DQuat::from_rotation_z(x.yaw_rad);
        let yaw_pitch = yaw * DQuat::from_rotation_y(x.pitch_rad);
        let (pitch_axis, roll_axis) = (yaw.mul_vec3(DVec3::Y), yaw_pitch.mul_vec3(DVec3::X));
        let yaw_rate = DVec3::Z * v.yaw_rad;
        let pitch_rate = pitch_axis * v.pitch_rad;
        let roll_rate = roll_axis * v.roll_rad;
        let omega_zy = yaw_rate + pitch_rate;
        Self {
            motion: *x,
            pose,
            angvel_rad_s: omega_zy + roll_rate,
            angacc_rad_s2: DVec3::Z * a.yaw_rad
                + pitch_axis * a.pitch_rad
                + yaw_rate.cross(pitch_rate)
                + roll_axis * a.roll_rad
                + omega_zy.cross(roll_rate),
            linvel_m_s: DVec3::new(v.surge_m, v.sway_m, v.heave_m),
            linacc_m_s2: DVec3::new(a.surge_m, a.sway_m, a.heave_m),
        }
    }

    fn to_array(self) -> [f64; 25] {
        let (t, r) = (self.pose.translation, self.pose.rotation);
        let mut out = [0.0; 25];
        out[..6].copy_from_slice(&self.motion.dofs());
        out[6..13].copy_from_slice(&[t.x, t.y, t.z, r.x, r.y, r.z, r.w]);
        for (i, v) in [
            self.angvel_rad_s,
            self.angacc_rad_s2,
            self.linvel_m_s,
            self.linacc_m_s2,
        ]
        .iter()
        .enumerate()
        {
            out[13 + 3 * i..16 + 3 * i].copy_from_slice(&v.to_array());
        }
        out
    }

    fn from_array(a: &[f64; 25]) -> Self {
        let v = |i: usize| DVec3::new(a[i], a[i + 1], a[i + 2]);
        Self {
            motion: VesselMotion::from_dofs(std::array::from_fn(|d| a[d])),
            pose: Pose::from_parts(v(6), DQuat::from_xyzw(a[9], a[10], a[11], a[12])),
            angvel_rad_s: v(13),
            angacc_rad_s2: v(16),
            linvel_m_s: v(19),
            linacc_m_s2: v(22),
        }
    }
}

impl From<Pose> for BaseMotion {
    fn from(pose: Pose) -> Self {
        Self::at_rest(pose)
    }
}

/// The holding brakes applied over the next step, each its holding torque
/// [N·m] (at the king, at the drum); `None`: released, or no brake. (As the
/// record of a step: the torques they gave.)
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Brakes {
    /// The slew brake, holding the king to the vessel.
    pub slew_n_m: Option<f64>,
    /// The winch brake, holding the drum.
    pub winch_n_m: Option<f64>,
}

/// The generalized forces set for the next step.
#[derive(Debug, Clone, Copy, Default)]
struct Applied {
    /// Slew torque [N·m], main and knuckle piston force per cylinder [N].
    slew_n_m: f64,
    main_n: f64,
    knuckle_n: f64,
    /// The rope's pull on the sheave at the tool point [N].
    rope_n: DVec3,
}

/// Everything of the mechanics that changes while stepping: the joint
/// coordinates and rates, the vessel's motion, the forces set for the step
/// and the hoist.
pub struct Mechanics {
    chain: Chain,
    dt_s: f64,
    /// (ψ, θ1, φ) [rad]; ψ unwrapped from the initial slew angle on.
    q: [f64; 3],
    /// q̇ [rad/s].
    qd: [f64; 3],
    base: BaseMotion,
    next_base: Option<BaseMotion>,
    applied: Applied,
    brakes: Brakes,
    /// The torques the brakes gave over the last step (state: the signals
    /// report them at the step's end).
    brake_torques: Brakes,
    hoist: Option<load::Hoist>,
    /// What the load and the crane collide with (from the model: no state).
    world: Option<std::sync::Arc<collide::World>>,
    /// The crane's links against the crane vessel's structures.
    crane_contacts: CraneContacts,
    /// The frames of the current state, computed whenever the state changes
    /// (every step needs them: a lazy cell cost two copies of them a step).
    frames: Frames,
}

/// How far from the crane's base origin a point of its links can be,
/// before the links' own extents: the main pin and the knuckle pin's
/// distance from it [m] (with the links' extents, the lever of every
/// joint rate on any link point).
fn chain_reach(crane: &CraneModel) -> f64 {
    crane.main_pin_m[0].hypot(crane.main_pin_m[1]) + crane.knuckle_pin_x_m.abs()
}

/// A crane link's contact with a structure of the crane vessel.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CraneImpact {
    /// Time of the step that made contact [s].
    pub t_s: f64,
    /// The link.
    pub link: crate::model::structures::Link,
    /// What it struck.
    pub structure: crate::model::structures::Structure,
    /// The contact's point in the crane vessel's frame [m].
    pub point_m: [f64; 3],
    /// The link's approach speed along the contact's normal, relative to
    /// the vessel, over the step that made contact [m/s].
    pub speed_m_s: f64,
    /// The last step's time in contact [s].
    pub last_contact_s: f64,
}

impl CraneImpact {
    /// Its summary line's text.
    pub fn describe(&self) -> String {
        format!(
            "crane {} on the crane vessel {} at {:.2} m/s (t = {:.2} s)",
            self.link.name(),
            self.structure.name(),
            self.speed_m_s,
            self.t_s
        )
    }
}

/// Most crane impacts one run records.
pub const MAX_CRANE_IMPACTS: usize = 64;
/// The crane's clearance is measured exactly again once its links may have
/// moved this close to a structure since the last measurement [m].
const CRANE_CLEARANCE_MARGIN_M: f64 = 0.05;

/// The crane's links against the crane vessel's structures: the impacts,
/// and when to measure again (the last clearance and how far any link
/// point may have moved since: within it, nothing can have touched).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CraneContacts {
    /// Impacts so far.
    pub impacts: Vec<CraneImpact>,
    /// The clearance when last measured [m] (0 before the first).
    pub clearance_m: f64,
    /// The most any link point may have moved since [m].
    pub moved_m: f64,
}

impl Mechanics {
    /// Builds the crane at its initial strokes and slew angle on the vessel
    /// moving as `vessel` (a pose: at rest there), at rest relative to it; a
    /// supply vessel (when the crane has a supply deck) at `supply_pose`.
    pub fn new(
        crane: &CraneModel,
        dt_s: f64,
        vessel: impl Into<BaseMotion>,
        supply_pose: Option<Pose>,
    ) -> Result<Self> {
        let base = vessel.into();
        let (theta, phi) = geometry::initial_angles(crane)?;
        let (main_count, knuckle_count) = cylinder_counts(crane)?;
        let chain = Chain {
            base_in_vessel_m: DVec3::from_array(crane.base_in_vessel_m),
            main_pin_m: DVec3::new(crane.main_pin_m[0], 0.0, crane.main_pin_m[1]),
            knuckle_pin_m: DVec3::new(crane.knuckle_pin_x_m, 0.0, 0.0),
            tool_point_m: DVec3::new(crane.tool_point_x_m, 0.0, 0.0),
            king: Inertia::of(&crane.king),
            boom: Inertia::of(&crane.boom),
            jib: Inertia::of(&crane.jib),
            main: PairGeometry::new(crane.main_pin_m, &crane.main_cylinders, main_count),
            knuckle: PairGeometry::new(
                [crane.knuckle_pin_x_m, 0.0],
                &crane.knuckle_cylinders,
                knuckle_count,
            ),
        };
        let q = [crane.initial_slew_rad, theta, phi];
        let frames = chain.frames(&base, &q, &[0.0; 3]);
        let mut mechanics = Self {
            chain,
            dt_s,
            q,
            qd: [0.0; 3],
            base,
            next_base: None,
            applied: Applied::default(),
            brakes: Brakes::default(),
            brake_torques: Brakes::default(),
            hoist: None,
            world: crane
                .structures
                .as_deref()
                .map(|s| std::sync::Arc::new(collide::World::new(s, chain_reach(crane)))),
            crane_contacts: CraneContacts::default(),
            frames,
        };
        if let Some(load) = &crane.load {
            let supply = match (&crane.supply_deck, supply_pose) {
                (Some(deck), Some(pose)) => Some((pose, deck)),
                (None, _) => None,
                (Some(_), None) => {
                    return Err(anyhow!("the supply vessel needs its pose"));
                }
            };
            let tool = mechanics.tool_point_world();
            mechanics.hoist = Some(load::Hoist::new(
                load,
                (dt_s, crane.solver_iterations),
                tool,
                (base.pose, &crane.deck),
                supply,
                mechanics.world.clone(),
            )?);
        }
        Ok(mechanics)
    }

    fn frames(&self) -> &Frames {
        &self.frames
    }

    /// Recomputes the frames after the joints or the base changed.
    fn update_frames(&mut self) {
        self.frames = self.chain.frames(&self.base, &self.q, &self.qd);
    }

    /// A pair's loop at the current joints (the frames' own, computed with
    /// them), its joint rate and closed length.
    fn pair_loop(&self, pair: Pair) -> (LoopAt, f64, f64) {
        let f = self.frames();
        match pair {
            Pair::Main => (f.main_loop, self.qd[1], self.chain.main.pin_loop.closed_m),
            Pair::Knuckle => (
                f.knuckle_loop,
                self.qd[2],
                self.chain.knuckle.pin_loop.closed_m,
            ),
        }
    }

    /// Stroke and rate of a pair's cylinders (all of a pair's cylinders have
    /// the same: the pins are coaxial across the pair).
    pub fn stroke(&self, pair: Pair) -> StrokeState {
        let (at, rate, closed) = self.pair_loop(pair);
        StrokeState {
            stroke_m: at.length_m - closed,
            rate_m_s: at.dlength_m * rate,
        }
    }

    /// Slew angle (unwrapped, from the initial angle on) and rate of the king
    /// relative to the vessel [rad, rad/s].
    pub fn slew(&self) -> (f64, f64) {
        (self.q[0], self.qd[0])
    }

    /// Boom angle θ1: elevation of the boom's x axis above the king's horizontal [rad].
    pub fn boom_angle_rad(&self) -> f64 {
        self.q[1]
    }

    /// Jib angle φ: angle of the jib's x axis relative to the boom's [rad].
    pub fn jib_angle_rad(&self) -> f64 {
        self.q[2]
    }

    /// Joint coordinates (ψ, θ1, φ) [rad] and their rates [rad/s].
    pub fn joints(&self) -> ([f64; 3], [f64; 3]) {
        (self.q, self.qd)
    }

    /// Position and rate of what a hydraulic unit moves: a cylinder's stroke
    /// [m, m/s] or the slew angle [rad, rad/s], or the winch drum's angle.
    pub fn unit_kinematics(&self, unit: &UnitModel) -> (f64, f64) {
        match unit.mechanism {
            Mechanism::Cylinders(pair) => {
                let s = self.stroke(pair);
                (s.stroke_m, s.rate_m_s)
            }
            Mechanism::Slew => self.slew(),
            Mechanism::Winch => self.hoist.as_ref().map_or((0.0, 0.0), |h| {
                (h.state.drum_angle_rad, h.state.drum_rate_rad_s)
            }),
        }
    }

    /// The hoist (winch, rope, hook), when the crane has one.
    pub fn hoist(&self) -> Option<&load::Hoist> {
        self.hoist.as_ref()
    }

    fn tool_point(&self) -> Point {
        self.frames().jib.point(self.chain.tool_point_m)
    }

    fn tool_point_world(&self) -> DVec3 {
        self.tool_point().p
    }

    /// The rope now (tension from the current state), with a hoist.
    pub fn rope(&self) -> Option<load::RopeState> {
        let h = self.hoist.as_ref()?;
        let tool = self.tool_point();
        Some(h.rope(tool.p, tool.v))
    }

    /// The hook (rope end) in the world and its velocity [m, m/s], with a hoist.
    pub fn hook_motion(&self) -> Option<(DVec3, DVec3)> {
        self.hoist.as_ref().map(load::Hoist::hook_motion)
    }

    /// The vessel frame's pose now.
    pub fn vessel_pose(&self) -> Pose {
        self.base.pose
    }

    /// The vessel's motion now (what the mechanics steps from).
    pub fn vessel_motion(&self) -> &BaseMotion {
        &self.base
    }

    /// Sets the forces for the next step, one per hydraulic unit: a cylinder's
    /// piston force (positive extending: pushes rod and barrel apart along the
    /// axis, on every cylinder of the pair) [N] or the slew torque about the
    /// king's z axis [N·m] or the winch torque at the drum [N·m].
    pub fn apply(&mut self, units: impl Iterator<Item = UnitModel>, forces: &[f64]) {
        let mut applied = Applied::default();
        let mut winch_torque = 0.0;
        for (unit, &force) in units.zip(forces) {
            match unit.mechanism {
                Mechanism::Cylinders(Pair::Main) => applied.main_n += force,
                Mechanism::Cylinders(Pair::Knuckle) => applied.knuckle_n += force,
                Mechanism::Slew => applied.slew_n_m += force,
                Mechanism::Winch => winch_torque = force,
            }
        }
        if self.hoist.is_some() {
            let tool = self.tool_point();
            if let Some(h) = self.hoist.as_mut() {
                applied.rope_n = h.apply(tool.p, tool.v, winch_torque);
            }
        }
        self.applied = applied;
    }

    /// The joint accelerations q̈ [rad/s²] at the current state under the
    /// applied forces.
    fn accelerations(&self, f: &Frames) -> [f64; 3] {
        self.accelerations_and_mass(f).0
    }

    /// [`Mechanics::accelerations`] and the mass matrix they came from.
    fn accelerations_and_mass(&self, f: &Frames) -> ([f64; 3], [[f64; 3]; 3]) {
        let (m, h) = self.chain.equations(f);
        let a = &self.applied;
        let tool = f.jib.point(self.chain.tool_point_m);
        let n_main = self.chain.main.lateral_m.len() as f64;
        let n_knuckle = self.chain.knuckle.lateral_m.len() as f64;
        let mut q = [
            a.slew_n_m,
            n_main * a.main_n * f.main_loop.dlength_m,
            n_knuckle * a.knuckle_n * f.knuckle_loop.dlength_m,
        ];
        for (j, qj) in q.iter_mut().enumerate() {
            *qj += tool.jv[j].dot(a.rope_n) - h[j];
        }
        (solve3(&m, &q), m)
    }

    /// Sets the holding brakes for the next step.
    pub fn hold(&mut self, brakes: Brakes) {
        self.brakes = brakes;
    }

    /// The slew brake's torque over the next step [N·m]: the torque that
    /// brings the king's rate relative to the vessel to rest at the step's
    /// end, within the brake's holding torque `hold` (beyond it the brake
    /// slips with that torque), and q̈ per unit of it. Implicit in the step,
    /// as a contact impulse is: an applied brake holds exactly still however
    /// stiff, and never chatters.
    fn slew_brake_n_m(&self, hold: f64, qdd: &[f64; 3], m: &[[f64; 3]; 3]) -> (f64, [f64; 3]) {
        // q̈ per unit torque about the king's axis
        let per_torque = solve3(m, &[1.0, 0.0, 0.0]);
        let free_rate = self.qd[0] + self.dt_s * qdd[0];
        let torque = (-free_rate / (self.dt_s * per_torque[0])).clamp(-hold, hold);
        (torque, per_torque)
    }

    /// The torques the brakes gave over the last step [N·m]: `Some` for
    /// each applied brake (a slipping brake's is its holding torque), `None`
    /// released.
    pub fn brake_torques(&self) -> Brakes {
        self.brake_torques
    }

    /// Sets the joints and their rates (the vessel's motion and the hoist
    /// unchanged): with [`Mechanics::joint_accelerations`] the crane's
    /// equations as a function, for reference solutions that integrate the
    /// mechanics and the hydraulics together (the coupling's tests).
    #[doc(hidden)]
    pub fn set_joints(&mut self, q: [f64; 3], qd: [f64; 3]) {
        self.q = q;
        self.qd = qd;
        self.update_frames();
    }

    /// The joint accelerations q̈ [rad/s²] at the current state under these
    /// unit forces ([`Mechanics::apply`]'s), the rope's pull included.
    #[doc(hidden)]
    pub fn joint_accelerations(
        &mut self,
        units: impl Iterator<Item = UnitModel>,
        forces: &[f64],
    ) -> [f64; 3] {
        self.apply(units, forces);
        self.accelerations(self.frames())
    }

    /// Advances one fixed mechanics step from time `t_s` (semi-implicit
    /// Euler: rates first, then angles with the new rates).
    pub fn step(&mut self, t_s: f64) {
        let (mut qdd, m) = self.accelerations_and_mass(self.frames());
        self.brake_torques = Brakes::default();
        if let Some(hold) = self.brakes.slew_n_m {
            let (torque, per_torque) = self.slew_brake_n_m(hold, &qdd, &m);
            for (a, p) in qdd.iter_mut().zip(per_torque) {
                *a += torque * p;
            }
            self.brake_torques.slew_n_m = Some(torque);
        }
        for ((q, qd), a) in self.q.iter_mut().zip(&mut self.qd).zip(qdd) {
            *qd += self.dt_s * a;
            *q += self.dt_s * *qd;
        }
        if let Some(next) = self.next_base.take() {
            self.base = next;
        }
        self.update_frames();
        if let Some(h) = self.hoist.as_mut() {
            h.set_next_deck_pose(load::Deck::Own, self.base.pose);
            let torque = h.step(t_s, self.brakes.winch_n_m);
            self.brake_torques.winch_n_m = self.brakes.winch_n_m.map(|_| torque);
        }
        self.check_crane_contacts(t_s + self.dt_s);
    }

    /// The links' poses in the vessel frame at the joints `q` (the base's
    /// motion is the vessel's: it does not move them in its frame).
    fn link_poses(&self, f: &Frames) -> Vec<(crate::model::structures::Link, Pose)> {
        use crate::model::structures::Link;
        let to_vessel = self.base.pose.inverse();
        let mut out = vec![
            (Link::King, to_vessel * f.king.pose()),
            (Link::Boom, to_vessel * f.boom.pose()),
            (Link::Jib, to_vessel * f.jib.pose()),
        ];
        for (pair, (barrel, rod), n) in [
            (
                &f.main,
                (Link::MainBarrel, Link::MainRod),
                self.chain.main.lateral_m.len(),
            ),
            (
                &f.knuckle,
                (Link::KnuckleBarrel, Link::KnuckleRod),
                self.chain.knuckle.lateral_m.len(),
            ),
        ] {
            let geometry = if barrel == Link::MainBarrel {
                &self.chain.main
            } else {
                &self.chain.knuckle
            };
            for (b, r) in &geometry.poses(pair)[..n] {
                out.push((barrel, to_vessel * *b));
                out.push((rod, to_vessel * *r));
            }
        }
        out
    }

    /// The crane's clearance to the crane vessel's structures now (not its
    /// pedestal and boom rest): distance [m], link and structure.
    pub fn crane_clearance(
        &self,
    ) -> Option<(
        f64,
        crate::model::structures::Link,
        crate::model::structures::Structure,
    )> {
        let world = self.world.as_deref()?;
        world.crane_clearance(&self.link_poses(self.frames()))
    }

    /// After a step ending at `t1_s`: measures the crane's clearance when
    /// its links may have come near a structure, and records a contact as
    /// an impact (new after [`load::CLEAR_BEFORE_LANDING_S`] apart).
    fn check_crane_contacts(&mut self, t1_s: f64) {
        let Some(world) = self.world.clone() else {
            return;
        };
        let rate: f64 = self.qd.iter().map(|r| r.abs()).sum();
        let c = &mut self.crane_contacts;
        c.moved_m += rate * world.reach_m * self.dt_s;
        if c.moved_m < c.clearance_m - CRANE_CLEARANCE_MARGIN_M {
            return;
        }
        let now = self.link_poses(self.frames());
        let Some((d, link, structure)) = world.crane_clearance(&now) else {
            return;
        };
        let c = &mut self.crane_contacts;
        c.clearance_m = d;
        c.moved_m = 0.0;
        if d > 0.0 {
            return;
        }
        if let Some(open) = c
            .impacts
            .iter_mut()
            .rev()
            .find(|i| i.link == link && i.structure == structure)
            && t1_s - open.last_contact_s <= load::CLEAR_BEFORE_LANDING_S
        {
            open.last_contact_s = t1_s;
            return;
        }
        if c.impacts.len() >= MAX_CRANE_IMPACTS {
            return;
        }
        // the approach: the contact point's motion over the step (the joints
        // a step before, q − dt·q̇, exactly what semi-implicit Euler came from)
        let q0: [f64; 3] = std::array::from_fn(|k| self.q[k] - self.dt_s * self.qd[k]);
        let before = self.link_poses(&self.chain.frames(&self.base, &q0, &self.qd));
        let (speed_m_s, point_m) = now
            .iter()
            .zip(&before)
            .filter(|((l, _), _)| *l == link)
            .filter_map(|((_, p1), (_, p0))| world.approach_m_s(link, (p0, p1), self.dt_s))
            .fold((0.0, DVec3::ZERO), |a, b| if b.0 > a.0 { b } else { a });
        self.crane_contacts.impacts.push(CraneImpact {
            t_s: t1_s,
            link,
            structure,
            point_m: point_m.to_array(),
            speed_m_s,
            last_contact_s: t1_s,
        });
    }

    /// The crane's impacts so far.
    pub fn crane_impacts(&self) -> &[CraneImpact] {
        &self.crane_contacts.impacts
    }

    /// The vessel's motion at the end of the next step (the sea prescribes it).
    pub fn set_vessel_motion(&mut self, motion: BaseMotion) {
        self.next_base = Some(motion);
    }

    /// Moves the kinematic supply vessel (if any) to `pose` for the next step.
    pub fn set_supply_pose(&mut self, pose: Pose) {
        if let Some(h) = self.hoist.as_mut() {
            h.set_next_deck_pose(load::Deck::Supply, pose);
        }
    }

    /// World poses of every body and the tool point (no controller target:
    /// the stepper adds it).
    pub fn poses(&self) -> CranePoses {
        let f = self.frames();
        let (n_main, n_knuckle) = (
            self.chain.main.lateral_m.len(),
            self.chain.knuckle.lateral_m.len(),
        );
        CranePoses {
            vessel: self.base.pose,
            king: f.king.pose(),
            boom: f.boom.pose(),
            jib: f.jib.pose(),
            main: self.chain.main.poses(&f.main),
            knuckle: self.chain.knuckle.poses(&f.knuckle),
            cylinder_counts: [n_main, n_knuckle],
            tool_point_m: f.jib.point(self.chain.tool_point_m).p,
            hook: self.hoist.as_ref().map(|h| h.body().pose),
            supply: self
                .hoist
                .as_ref()
                .and_then(|h| h.deck_pose(load::Deck::Supply)),
            target_m: None,
            impact_m: None,
        }
    }

    /// Potential energy of the crane's bodies in gravity relative to world
    /// z = 0 [J] (the hook and payload not included).
    pub fn potential_energy_j(&self) -> f64 {
        let f = self.frames();
        self.chain
            .bodies(f)
            .map(|(frame, b)| b.mass_kg * G * frame.point(b.com_m).p.z)
            .sum()
    }

    /// Kinetic energy of the crane's bodies in the world frame [J].
    pub fn kinetic_energy_j(&self) -> f64 {
        let f = self.frames();
        self.chain
            .bodies(f)
            .map(|(frame, b)| {
                let v = frame.point(b.com_m).v;
                0.5 * b.mass_kg * v.length_squared()
                    + 0.5 * frame.w.dot(b.world(&frame.m) * frame.w)
            })
            .sum()
    }

    /// The fastest joint rate [rad/s]: beyond [`DIVERGED_JOINT_RATE_RAD_S`]
    /// the integration has diverged.
    pub fn max_joint_rate_rad_s(&self) -> f64 {
        self.qd.iter().fold(0.0, |m, r| m.max(r.abs()))
    }

    /// The evolving part of the mechanics (joints, vessel motion, the
    /// hoist's state) as bytes; [`Mechanics::restore`] on a crane built from
    /// the same model brings it back exactly.
    pub fn save(&self) -> Result<Vec<u8>> {
        #[derive(serde::Serialize)]
        struct Saved<'a> {
            q: [f64; 3],
            qd: [f64; 3],
            base: Vec<f64>,
            brake_torques: Brakes,
            hoist: Option<&'a load::HoistState>,
            crane_contacts: &'a CraneContacts,
        }
        postcard::to_allocvec(&Saved {
            q: self.q,
            qd: self.qd,
            base: self.base.to_array().to_vec(),
            brake_torques: self.brake_torques,
            hoist: self.hoist.as_ref().map(|h| &h.state),
            crane_contacts: &self.crane_contacts,
        })
        .map_err(|e| anyhow!("cannot encode the mechanics state: {e}"))
    }

    /// Restores what [`Mechanics::save`] wrote (the crane must have been built
    /// from the same model).
    pub fn restore(&mut self, bytes: &[u8]) -> Result<()> {
        #[derive(serde::Deserialize)]
        struct Saved {
            q: [f64; 3],
            qd: [f64; 3],
            base: Vec<f64>,
            brake_torques: Brakes,
            hoist: Option<load::HoistState>,
            crane_contacts: CraneContacts,
        }
        let saved: Saved = postcard::from_bytes(bytes)
            .map_err(|e| anyhow!("the mechanics state does not decode: {e}"))?;
        if saved.hoist.is_some() != self.hoist.is_some() {
            return Err(anyhow!(
                "the mechanics state is of another crane (the hoist differs)"
            ));
        }
        let base: [f64; 25] = saved.base.as_slice().try_into().map_err(|_| {
            anyhow!(
                "the mechanics state's vessel motion has {} numbers, not 25",
                saved.base.len()
            )
        })?;
        let finite = saved
            .q
            .iter()
            .chain(&saved.qd)
            .chain(&base)
            .all(|v| v.is_finite());
        if !finite {
            return Err(anyhow!(
                "the mechanics state has a non-finite joint or vessel value"
            ));
        }
        if let (Some(h), Some(state)) = (self.hoist.as_mut(), saved.hoist) {
            if state.decks.len() != h.decks.len() {
                return Err(anyhow!(
                    "the mechanics state is of another crane ({} decks, the crane has {})",
                    state.decks.len(),
                    h.decks.len()
                ));
            }
            h.next_decks = state
                .decks
                .iter()
                .map(|d| {
                    Pose::from_parts(
                        DVec3::new(d[0], d[1], d[2]),
                        DQuat::from_xyzw(d[3], d[4], d[5], d[6]),
                    )
                })
                .collect();
            h.state = state;
        }
        self.q = saved.q;
        self.qd = saved.qd;
        self.brake_torques = saved.brake_torques;
        self.crane_contacts = saved.crane_contacts;
        self.base = BaseMotion::from_array(&base);
        self.next_base = None;
        self.update_frames();
        Ok(())
    }

    /// True when the joints and every hoist body's pose and velocity are finite.
    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(&self.qd).all(|v| v.is_finite())
            && self.hoist.as_ref().is_none_or(load::Hoist::is_finite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A six-DOF motion of harmonics, with its exact rates and accelerations.
    fn harmonic(t: f64) -> [VesselMotion; 3] {
        // amplitude, ω, phase per DOF: surge, sway, heave [m]; roll, pitch, yaw [rad]
        const H: [(f64, f64, f64); 6] = [
            (0.4, 0.7, 0.1),
            (0.6, 0.9, 1.3),
            (1.2, 0.8, 2.0),
            (0.15, 0.55, 0.4),
            (0.08, 1.1, 2.9),
            (0.05, 0.6, 5.0),
        ];
        std::array::from_fn(|order| {
            VesselMotion::from_dofs(std::array::from_fn(|d| {
                let (a, w, p) = H[d];
                let x = w * t + p;
                match order {
                    0 => a * x.sin(),
                    1 => a * w * x.cos(),
                    _ => -a * w * w * x.sin(),
                }
            }))
        })
    }

    #[test]
    fn the_base_motion_is_the_derivative_of_the_pose_in_six_dof() {
        // central differences of the pose of crate::sea::SeaModel::vessel_pose
        // against the analytic velocities and accelerations of from_motion
        let h = 1e-4;
        for t in [0.3, 2.0, 7.7, 13.1] {
            let at = |t: f64| BaseMotion::from_motion(&harmonic(t));
            let (b, before, after) = (at(t), at(t - h), at(t + h));
            let fd_v = (after.pose.translation - before.pose.translation) / (2.0 * h);
            let fd_a = (after.linvel_m_s - before.linvel_m_s) / (2.0 * h);
            // ω from R(t+h)·R(t−h)ᵀ ≈ exp([ω]·2h) in the world frame
            let turn = after.pose.rotation * before.pose.rotation.inverse();
            let fd_w = turn.to_scaled_axis() / (2.0 * h);
            let fd_alpha = (after.angvel_rad_s - before.angvel_rad_s) / (2.0 * h);
            for (name, got, want, scale) in [
                ("velocity", b.linvel_m_s, fd_v, 1.0),
                ("acceleration", b.linacc_m_s2, fd_a, 1.0),
                ("angular velocity", b.angvel_rad_s, fd_w, 0.1),
                ("angular acceleration", b.angacc_rad_s2, fd_alpha, 0.1),
            ] {
                assert!(
                    (got - want).length() < 1e-6 * scale,
                    "t = {t}: {name} {got} against the pose's derivative {want}"
                );
            }
        }
    }
}
