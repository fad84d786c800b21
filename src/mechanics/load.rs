//! The hoist: winch drum (a 1-DOF state of ours), the elastic tension-only
//! rope from the sheave at the tool point to the hook (a force element), the
//! hook block with its payload (one free rigid body of ours), the vessels it
//! can land on or strike (their structures' solids, moving with the hulls:
//! contacts from parry's narrow phase, `collide`), the contacts' response
//! (speculative velocity-level impulses with Coulomb friction, ours) and the
//! landing and impact monitors.

use std::sync::Arc;

use glam::{DMat3, DQuat, DVec3};

use crate::model::structures::Structure;
use crate::model::{DeckModel, HOOK_RADIUS_M, LoadModel, LoadStart};

use super::collide::{LoadShapes, Touch, World};

use super::G;
/// A payload counts as landing only after this long clear of every deck [s].
pub const CLEAR_BEFORE_LANDING_S: f64 = 0.5;
/// The snatch-load window: peak rope tension from this long before a landing
/// to this long after it [s].
pub const SNATCH_WINDOW_S: f64 = 2.0;
/// Decks a hoist can land on: the crane vessel's and the supply vessel's.
pub const MAX_DECKS: usize = 2;

/// Most landings one run records.
pub const MAX_LANDINGS: usize = 64;
/// Most impacts one run records.
pub const MAX_IMPACTS: usize = 64;
/// An impact's force is reported as the mean over windows this long [s].
pub const IMPACT_WINDOW_S: f64 = 0.1;
/// Coulomb friction of the load against a structure that is not a deck
/// (steel on steel, dry and painted; docs/collisions.md) [-].
pub const STRUCTURE_FRICTION: f64 = 0.3;

/// Which deck.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Deck {
    /// The crane vessel's own deck.
    Own,
    /// The supply vessel's deck.
    Supply,
}

impl Deck {
    /// Its name in summaries and events.
    pub fn name(self) -> &'static str {
        match self {
            Deck::Own => "crane vessel deck",
            Deck::Supply => "supply vessel deck",
        }
    }

    /// Its vessel's name.
    pub fn vessel(self) -> &'static str {
        match self {
            Deck::Own => "crane vessel",
            Deck::Supply => "supply vessel",
        }
    }
}

/// What of the load struck.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum LoadPart {
    /// The hook block.
    Hook,
    /// The payload.
    Payload,
}

impl LoadPart {
    /// Its name in summaries and events.
    pub fn name(self) -> &'static str {
        match self {
            LoadPart::Hook => "hook",
            LoadPart::Payload => "payload",
        }
    }
}

/// One impact: the load's first contact with a structure other than a deck
/// (a hull's side, the superstructure, deck cargo, a railing …) after being
/// clear of it for [`CLEAR_BEFORE_LANDING_S`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Impact {
    /// Time of the step that made contact [s].
    pub t_s: f64,
    /// The part of the load.
    pub part: LoadPart,
    /// The vessel struck.
    pub vessel: Deck,
    /// What of it.
    pub structure: Structure,
    /// The first contact's point in the struck vessel's frame [m].
    pub point_m: [f64; 3],
    /// Approach speed along the contact's normal, load relative to the
    /// structure, just before contact [m/s] (the fastest of its points).
    pub speed_m_s: f64,
    /// The normal impulse over the first [`IMPACT_WINDOW_S`] [N·s].
    pub impulse_n_s: f64,
    /// The largest mean contact force over a window of [`IMPACT_WINDOW_S`]
    /// while the contact lasts (windows from the impact on) [N]. Rigid
    /// bodies meet in one step, so the force of that step is the impulse
    /// over the step and halves with it; over a fixed window it does not.
    pub peak_force_n: f64,
    /// The last step's time with the contact carrying load [s].
    pub last_contact_s: f64,
    /// The current window's start [s] and impulse so far [N·s].
    pub window: (f64, f64),
}

impl Impact {
    /// Its summary line's text.
    pub fn describe(&self) -> String {
        format!(
            "{} on the {} {} at {:.2} m/s (t = {:.2} s); peak contact force {:.0} kN ({} s mean), impulse {:.1} kN·s",
            self.part.name(),
            self.vessel.vessel(),
            self.structure.name(),
            self.speed_m_s,
            self.t_s,
            self.peak_force_n / 1e3,
            IMPACT_WINDOW_S,
            self.impulse_n_s / 1e3
        )
    }
}

/// One landing: the payload's first contact with a deck after being clear.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Landing {
    /// Time of the step that made contact [s].
    pub t_s: f64,
    /// The deck.
    pub deck: Deck,
    /// Approach speed along the deck's normal, payload relative to the deck,
    /// just before contact [m/s] (positive: closing).
    pub normal_speed_m_s: f64,
    /// The same of the payload's lowest corner (the hook's lowest point
    /// without a payload), the point that touches first [m/s].
    pub corner_speed_m_s: f64,
    /// Peak rope tension from [`SNATCH_WINDOW_S`] before to after the landing [N]
    /// (final once `t_s + SNATCH_WINDOW_S` has passed).
    pub peak_tension_n: f64,
}

/// The hoist's evolving state (saved with the mechanics).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HoistState {
    /// Drum angle hauled in since t = 0 [rad].
    pub drum_angle_rad: f64,
    /// Drum rate [rad/s], positive hauling in.
    pub drum_rate_rad_s: f64,
    /// Unstretched rope length at drum angle 0 [m].
    pub rope_length_at_zero_m: f64,
    /// Time since the payload last touched a deck [s] (∞-like when never).
    pub clear_s: f64,
    /// Touching a deck after the last step.
    pub in_contact: bool,
    /// Resting on or pressed against a structure that is not a deck (a
    /// contact carrying load) after the last step.
    pub on_structure: bool,
    /// Landings so far.
    pub landings: Vec<Landing>,
    /// Per-0.1 s maxima of the rope tension over the last [`SNATCH_WINDOW_S`]:
    /// (bucket index, max) [N].
    pub recent_peaks: Vec<(u64, f64)>,
    /// The hook body: hook-frame origin [m] and rotation (x, y, z, w) in the
    /// world, CoM velocity [m/s] and angular velocity [rad/s].
    pub body: [f64; 13],
    /// The decks' world poses now (translation, rotation x, y, z, w).
    pub decks: Vec<[f64; 7]>,
    /// The contact impulses of the last step that carried load, per contact
    /// (its key: vessel, shape, solid, features): normal and the two
    /// tangents [N·s]. The next step starts its sweeps from them (warm start).
    pub contact_impulses_n_s: Vec<(u64, [f64; 3])>,
    /// Impacts so far.
    pub impacts: Vec<Impact>,
}

/// What the rope does at an instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RopeState {
    /// Unstretched length L [m].
    pub length_m: f64,
    /// Sheave-to-hook distance d [m].
    pub distance_m: f64,
    /// Tension T [N] (0 when slack).
    pub tension_n: f64,
    /// Unit vector from the sheave to the hook.
    pub direction: DVec3,
}

/// The hook body now (the evolving part of [`HoistState::body`], typed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HookBody {
    /// Hook-frame pose in the world (the origin is the rope's end).
    pub pose: super::Pose,
    /// Velocity of the CoM [m/s].
    pub com_velocity_m_s: DVec3,
    /// Angular velocity [rad/s].
    pub angvel_rad_s: DVec3,
}

impl HookBody {
    fn to_array(self) -> [f64; 13] {
        let (t, r) = (self.pose.translation, self.pose.rotation);
        let (v, w) = (self.com_velocity_m_s, self.angvel_rad_s);
        [
            t.x, t.y, t.z, r.x, r.y, r.z, r.w, v.x, v.y, v.z, w.x, w.y, w.z,
        ]
    }

    fn from_array(a: &[f64; 13]) -> Self {
        Self {
            pose: super::Pose::from_parts(
                DVec3::new(a[0], a[1], a[2]),
                DQuat::from_xyzw(a[3], a[4], a[5], a[6]),
            ),
            com_velocity_m_s: DVec3::new(a[7], a[8], a[9]),
            angvel_rad_s: DVec3::new(a[10], a[11], a[12]),
        }
    }
}

fn pose_to_array(p: &super::Pose) -> [f64; 7] {
    let (t, r) = (p.translation, p.rotation);
    [t.x, t.y, t.z, r.x, r.y, r.z, r.w]
}

fn pose_from_array(a: &[f64; 7]) -> super::Pose {
    super::Pose::from_parts(
        DVec3::new(a[0], a[1], a[2]),
        DQuat::from_xyzw(a[3], a[4], a[5], a[6]),
    )
}

/// A load may start this far inside a structure (resting on a deck is
/// touching it) [m].
const START_PENETRATION_M: f64 = 0.01;
/// Penetration left uncorrected [m].
const CONTACT_SLOP_M: f64 = 1e-3;
/// The share of the penetration beyond the slop pushed out per step.
const CONTACT_BIAS: f64 = 0.2;
/// The fastest a penetration is pushed out [m/s]: a corner that enters the
/// deck's box from its side (the hull's sides are not modelled) is lifted
/// out at this speed, not launched (0.2 of a 0.5 m penetration per 1 ms step
/// would be 100 m/s).
const CONTACT_MAX_PUSH_M_S: f64 = 0.5;
/// Most contact points of one step (a payload across solids gets a
/// manifold of up to four points from each).
const MAX_CONTACTS: usize = 48;
/// The sweeps stop once a whole sweep changes no contact point's velocity by
/// more than this [m/s] (0.01 mm/s: 10 nm of travel in a 1 ms step).
const CONTACT_TOLERANCE_M_S: f64 = 1.0e-5;

/// One contact of a step: per direction d (normal, two tangents) the lever
/// r × d, the angular velocity a unit impulse along d gives, I⁻¹(r × d), and
/// the deck point's velocity along d, so an impulse costs no matrix product in
/// the sweeps.
#[derive(Debug, Clone, Copy)]
struct Contact {
    deck: usize,
    /// The same contact in the next step (vessel and the narrow phase's key).
    slot: u64,
    /// What it touches.
    structure: Structure,
    /// The load's part.
    part: LoadPart,
    /// Approach speed before the step (positive closing) [m/s].
    approach_m_s: f64,
    /// The point on the load, world [m].
    point_m: DVec3,
    dir: [DVec3; 3],
    lever: [DVec3; 3],
    spin: [DVec3; 3],
    deck_speed: [f64; 3],
    target_n: f64,
    mass: [f64; 3],
    impulse: [f64; 3],
    mu: f64,
}

/// The hoist's fixed numbers and evolving state.
#[derive(Clone)]
pub struct Hoist {
    /// The model.
    pub model: LoadModel,
    /// The decks: which, and their model.
    pub decks: Vec<(Deck, DeckModel)>,
    /// The hook frame's CoM [m].
    pub com_local_m: DVec3,
    /// Mass of hook and payload [kg].
    pub mass_kg: f64,
    /// Principal inertia about the CoM along the hook frame's axes [kg·m²].
    pub inertia_kg_m2: DVec3,
    /// Contact points in the hook frame: the hook sphere's lowest point (taken
    /// along each deck's normal), the payload's corners.
    pub contact_points_m: Vec<DVec3>,
    /// The farthest contact point from the CoM [m] (culls decks out of reach).
    pub reach_m: f64,
    /// Mechanics step [s].
    pub dt_s: f64,
    /// The most contact impulse sweeps per step (projected Gauss–Seidel, warm
    /// started, ending at [`CONTACT_TOLERANCE_M_S`]; the crane's
    /// `solver_iterations`): a payload resting on a moving deck takes about two.
    pub contact_iterations: usize,
    /// The state.
    pub state: HoistState,
    /// The step's contacts: scratch, emptied at each step's start (no state).
    contacts: Vec<Contact>,
    /// The load's collision shapes (hook sphere, payload box).
    shapes: Arc<LoadShapes>,
    /// The vessels' structures.
    world: Option<Arc<World>>,
    /// The narrow phase's scratch (no state).
    manifold: parry3d_f64::query::ContactManifold<(), ()>,
    /// The narrow phase's contacts of one vessel: scratch (no state).
    touches: Vec<Touch>,
    /// Per vessel the body's distance to its solids when last measured and
    /// how far any point of the body may have moved relative to the vessel
    /// since [m]: while the one exceeds the other by more than a step can
    /// close, nothing can touch and the narrow phase is skipped. A cache
    /// that cannot change a result (what it skips finds nothing), so it is
    /// not state: a restored hoist measures again at its first step.
    proximity: [(f64, f64); MAX_DECKS],
    /// The decks' poses at the end of the coming step (set before it).
    pub next_decks: Vec<super::Pose>,
    /// Tension and winch torque applied for the current step [N, N·m].
    pub applied: (RopeState, f64),
}

/// The hook block and payload's mass properties in the hook frame: the hook a
/// sphere at the origin, the payload a box whose top is `sling` below it.
fn hook_mass(load: &LoadModel) -> (DVec3, f64, DVec3) {
    let mh = load.hook_mass_kg;
    let sphere = 0.4 * mh * HOOK_RADIUS_M * HOOK_RADIUS_M;
    let Some(p) = load.payload else {
        return (DVec3::ZERO, mh, DVec3::splat(sphere));
    };
    let zc = -(p.sling_length_m + p.size_m[2] / 2.0);
    let m = mh + p.mass_kg;
    let com_z = p.mass_kg * zc / m;
    let [a, b, c] = p.size_m;
    let box_i = |u: f64, v: f64| p.mass_kg * (u * u + v * v) / 12.0;
    // parallel axes to the combined CoM (x and y axes are horizontal)
    let dp = zc - com_z;
    let dh = -com_z;
    let ix = box_i(b, c) + p.mass_kg * dp * dp + sphere + mh * dh * dh;
    let iy = box_i(a, c) + p.mass_kg * dp * dp + sphere + mh * dh * dh;
    let iz = box_i(a, b) + sphere;
    (DVec3::new(0.0, 0.0, com_z), m, DVec3::new(ix, iy, iz))
}

/// Height of the hook above the payload's bottom (or the hook sphere's) [m].
fn hook_above_bottom_m(load: &LoadModel) -> f64 {
    load.payload
        .map_or(HOOK_RADIUS_M, |p| p.sling_length_m + p.size_m[2])
}

impl Hoist {
    /// Builds the hook body with the crane at its initial pose (tool point at
    /// `tool_m`, world), the vessels at rest at their poses; `dt_s` the
    /// mechanics step, `contact_iterations` the contact sweeps per step;
    /// `world` the vessels' structures it collides with (none: it falls
    /// through everything).
    pub fn new(
        load: &LoadModel,
        (dt_s, contact_iterations): (f64, usize),
        tool_m: DVec3,
        (vessel_pose, deck): (super::Pose, &DeckModel),
        supply: Option<(super::Pose, &DeckModel)>,
        world: Option<Arc<World>>,
    ) -> anyhow::Result<Self> {
        let mut decks = vec![(Deck::Own, *deck)];
        let mut poses = vec![vessel_pose];
        if let Some((pose, d)) = supply {
            decks.push((Deck::Supply, *d));
            poses.push(pose);
        }
        let (com, mass, inertia) = hook_mass(load);
        let (hook_m, rope_length_m) = match load.start {
            LoadStart::Hanging => {
                let l = load.winch.initial_rope_length_m;
                let stretch = load.total_mass_kg() * G * l / load.rope.axial_stiffness_n;
                (tool_m - DVec3::new(0.0, 0.0, l + stretch), l)
            }
            LoadStart::UnderToolPoint {
                clearance_m,
                slack_m,
            } => {
                // straight down in the vessel frame, onto (or above) the deck
                let local = vessel_pose.inverse_transform_point(tool_m);
                let z = deck.height_m + clearance_m + hook_above_bottom_m(load);
                let most_m = local.z
                    - hook_above_bottom_m(load)
                    - deck.height_m
                    - load.winch.min_rope_length_m;
                if z > local.z - load.winch.min_rope_length_m {
                    anyhow::bail!(
                        "[winch] clearance_m = {clearance_m} m puts the load above what the rope reaches: the tool point is {:.2} m above the deck, so at most {:.2} m of clearance leaves the rope its {} m minimum (min_rope_length_m)",
                        local.z - deck.height_m,
                        most_m.max(0.0),
                        load.winch.min_rope_length_m
                    );
                }
                let hook = vessel_pose.transform_point(DVec3::new(local.x, local.y, z));
                (hook, (tool_m - hook).length() + slack_m)
            }
        };
        // the hook's lowest point, and the payload's corners
        let mut contact_points_m = vec![DVec3::new(0.0, 0.0, -HOOK_RADIUS_M)];
        if let Some(p) = load.payload {
            let (hx, hy) = (p.size_m[0] / 2.0, p.size_m[1] / 2.0);
            let (top, bottom) = (-p.sling_length_m, -(p.sling_length_m + p.size_m[2]));
            for z in [bottom, top] {
                for (x, y) in [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)] {
                    contact_points_m.push(DVec3::new(x, y, z));
                }
            }
        }
        // on a deck the load sits square on it; hanging, it hangs plumb
        let rotation = match load.start {
            LoadStart::Hanging => DQuat::IDENTITY,
            LoadStart::UnderToolPoint { .. } => vessel_pose.rotation,
        };
        let body = HookBody {
            pose: super::Pose::from_parts(hook_m, rotation),
            com_velocity_m_s: DVec3::ZERO,
            angvel_rad_s: DVec3::ZERO,
        };
        let shapes = Arc::new(LoadShapes::new(
            HOOK_RADIUS_M,
            load.payload
                .map(|p| (p.size_m, -(p.sling_length_m + p.size_m[2] / 2.0))),
        ));
        // a load that starts inside a structure cannot be pushed out of it
        // sensibly (it is held there from every side): refused
        if let Some(w) = world.as_deref() {
            let vessels = std::iter::once((Deck::Own, vessel_pose))
                .chain(supply.map(|(pose, _)| (Deck::Supply, pose)));
            for (deck, pose) in vessels {
                let Some(solids) = w.vessel(deck) else {
                    continue;
                };
                if let Some((depth, what)) = shapes.penetration(&body.pose, &pose, solids)
                    && depth > START_PENETRATION_M
                {
                    anyhow::bail!(
                        "[winch] the load starts {depth:.2} m inside the {} {} (the hook at {:.2}, {:.2}, {:.2} m in the world): change rope_length_m or the crane's initial pose so that it hangs clear",
                        deck.vessel(),
                        what.name(),
                        body.pose.translation.x,
                        body.pose.translation.y,
                        body.pose.translation.z,
                    );
                }
            }
        }
        let reach_m = contact_points_m
            .iter()
            .map(|p| (*p - com).length())
            .fold(HOOK_RADIUS_M, f64::max)
            + HOOK_RADIUS_M;
        Ok(Self {
            model: *load,
            decks,
            reach_m,
            com_local_m: com,
            mass_kg: mass,
            inertia_kg_m2: inertia,
            contact_points_m,
            dt_s,
            contact_iterations: contact_iterations.max(1),
            contacts: Vec::with_capacity(MAX_CONTACTS),
            shapes,
            world,
            manifold: parry3d_f64::query::ContactManifold::new(),
            touches: Vec::with_capacity(MAX_CONTACTS),
            proximity: [(f64::NAN, 0.0); MAX_DECKS],
            state: HoistState {
                rope_length_at_zero_m: rope_length_m,
                clear_s: 0.0,
                in_contact: matches!(
                    load.start,
                    LoadStart::UnderToolPoint { clearance_m, .. } if clearance_m <= 0.0
                ),
                body: body.to_array(),
                decks: poses.iter().map(pose_to_array).collect(),
                ..HoistState::default()
            },
            next_decks: poses,
            applied: (RopeState::default(), 0.0),
        })
    }

    /// The hook body now.
    pub fn body(&self) -> HookBody {
        HookBody::from_array(&self.state.body)
    }

    /// A deck's world pose now (the hull it is on).
    pub fn deck_pose(&self, deck: Deck) -> Option<super::Pose> {
        self.decks
            .iter()
            .position(|(d, _)| *d == deck)
            .and_then(|i| self.state.decks.get(i))
            .map(pose_from_array)
    }

    /// Moves a deck's hull to `pose` at the end of the coming step.
    pub fn set_next_deck_pose(&mut self, deck: Deck, pose: super::Pose) {
        if let Some(i) = self.decks.iter().position(|(d, _)| *d == deck) {
            self.next_decks[i] = pose;
        }
    }

    /// The hook (rope end) in the world and its velocity [m, m/s].
    pub fn hook_motion(&self) -> (DVec3, DVec3) {
        let b = self.body();
        let p = b.pose.translation;
        let com = b.pose.transform_point(self.com_local_m);
        (p, b.com_velocity_m_s + b.angvel_rad_s.cross(p - com))
    }

    /// Unstretched rope length now [m].
    pub fn rope_length_m(&self) -> f64 {
        self.state.rope_length_at_zero_m
            - self.model.winch.drum_radius_m * self.state.drum_angle_rad
    }

    /// The rope between the sheave (at world `tool_m`, moving at `tool_m_s`)
    /// and the hook.
    pub fn rope(&self, tool_m: DVec3, tool_m_s: DVec3) -> RopeState {
        let (hook_m, hook_m_s) = self.hook_motion();
        let d_vec = hook_m - tool_m;
        let d = d_vec.length();
        let length_m = self.rope_length_m();
        let direction = if d > 1e-9 { d_vec / d } else { -DVec3::Z };
        let mut rope = RopeState {
            length_m,
            distance_m: d,
            tension_n: 0.0,
            direction,
        };
        if d <= length_m {
            return rope;
        }
        let stretch_rate = (hook_m_s - tool_m_s).dot(direction) - self.length_rate_m_s();
        let k = self.model.rope.axial_stiffness_n / length_m;
        let c = 2.0 * self.model.rope.damping_ratio * (k * self.model.total_mass_kg()).sqrt();
        rope.tension_n = (k * (d - length_m) + c * stretch_rate).max(0.0);
        rope
    }

    /// Rate of the unstretched length [m/s] (negative hauling in).
    pub fn length_rate_m_s(&self) -> f64 {
        -self.model.winch.drum_radius_m * self.state.drum_rate_rad_s
    }

    /// Sets the rope's tension for the next step, keeps the winch torque at
    /// the drum [N·m] and returns the rope's pull on the sheave [N] (the crane
    /// applies it at its tool point).
    pub fn apply(&mut self, tool_m: DVec3, tool_m_s: DVec3, winch_torque_n_m: f64) -> DVec3 {
        let rope = self.rope(tool_m, tool_m_s);
        self.applied = (rope, winch_torque_n_m);
        rope.direction * rope.tension_n
    }

    /// The applied winch brake's torque over the next step [N·m]: the one that
    /// stops the drum at the step's end, within the brake's holding torque
    /// `hold` (beyond it the brake slips with `hold`).
    fn brake_torque_n_m(&self, hold: f64) -> f64 {
        let w = &self.model.winch;
        let (rope, torque) = self.applied;
        let free_rate = self.state.drum_rate_rad_s
            + self.dt_s * (torque - w.drum_radius_m * rope.tension_n) / w.drum_inertia_kg_m2;
        (-free_rate * w.drum_inertia_kg_m2 / self.dt_s).clamp(-hold, hold)
    }

    /// Approach speeds towards each deck along its normal (positive
    /// closing) [m/s], before a step: of the body's centre of mass, and of
    /// its contact point nearest the deck (the payload's lowest corner; the
    /// hook's lowest point without a payload), which a swinging or turning
    /// box lands on faster or slower than its centre.
    fn approach_speeds(&self, decks: &[DeckMotion]) -> [[f64; 2]; MAX_DECKS] {
        let b = self.body();
        let rot = DMat3::from_quat(b.pose.rotation);
        let com = b.pose.transform_point(self.com_local_m);
        let mut speeds = [[0.0; 2]; MAX_DECKS];
        for (s, d) in speeds.iter_mut().zip(decks) {
            let lowest = self
                .contact_points_m
                .iter()
                .map(|local| b.pose.translation + rot * *local)
                .min_by(|p, q| {
                    let h = |x: &DVec3| (*x - d.pose.translation).dot(d.normal);
                    h(p).total_cmp(&h(q))
                })
                .unwrap_or(com);
            let at_lowest = b.com_velocity_m_s + b.angvel_rad_s.cross(lowest - com);
            *s = [
                -(b.com_velocity_m_s - d.velocity_at(com)).dot(d.normal),
                -(at_lowest - d.velocity_at(lowest)).dot(d.normal),
            ];
        }
        speeds
    }

    /// Steps the hook body (rope, gravity, deck contacts) and the drum one
    /// step, then the contacts' and landings' bookkeeping. `t_s` is the time
    /// at the start of the step.
    /// `winch_brake_n_m`: the holding torque of the winch brake when applied;
    /// returns the torque the brake gave over the step (0 released).
    pub fn step(&mut self, t_s: f64, winch_brake_n_m: Option<f64>) -> f64 {
        let dt = self.dt_s;
        // per step and without allocation: the hot path of a hoist scene
        let mut decks = [DeckMotion::default(); MAX_DECKS];
        let n = self.decks.len().min(MAX_DECKS);
        for ((d, now), next) in decks
            .iter_mut()
            .zip(&self.state.decks)
            .zip(&self.next_decks)
        {
            *d = DeckMotion::new(&pose_from_array(now), next, dt);
        }
        let decks = &decks[..n];
        let approach = self.approach_speeds(decks);
        let (rope, torque) = self.applied;
        let touching = self.advance_body(decks, rope.direction * rope.tension_n);
        for (now, next) in self.state.decks.iter_mut().zip(&self.next_decks) {
            *now = pose_to_array(next);
        }
        // the drum: J·θ̈ = τ_winch − r_d·T + τ_brake (semi-implicit Euler), the
        // applied brake's torque the one that stops the drum within its
        // holding torque (implicit, as the slew brake's), with hard end stops
        // at the rope's length limits
        let brake = winch_brake_n_m.map_or(0.0, |hold| self.brake_torque_n_m(hold));
        let w = &self.model.winch;
        let s = &mut self.state;
        s.drum_rate_rad_s +=
            dt * (torque - w.drum_radius_m * rope.tension_n + brake) / w.drum_inertia_kg_m2;
        s.drum_angle_rad += dt * s.drum_rate_rad_s;
        let angle_at = |l: f64| (s.rope_length_at_zero_m - l) / w.drum_radius_m;
        let length = s.rope_length_at_zero_m - w.drum_radius_m * s.drum_angle_rad;
        if length < w.min_rope_length_m {
            s.drum_angle_rad = angle_at(w.min_rope_length_m);
            s.drum_rate_rad_s = s.drum_rate_rad_s.min(0.0);
        } else if length > w.max_rope_length_m {
            s.drum_angle_rad = angle_at(w.max_rope_length_m);
            s.drum_rate_rad_s = s.drum_rate_rad_s.max(0.0);
        }
        // contacts and landings
        let t1 = t_s + dt;
        let any = touching.iter().any(|&t| t);
        if any && !s.in_contact && s.clear_s >= CLEAR_BEFORE_LANDING_S {
            let i = touching.iter().position(|&t| t).unwrap_or(0);
            if s.landings.len() < MAX_LANDINGS {
                let before = s.recent_peaks.iter().map(|p| p.1).fold(0.0, f64::max);
                s.landings.push(Landing {
                    t_s: t1,
                    deck: self.decks[i].0,
                    normal_speed_m_s: approach[i][0],
                    corner_speed_m_s: approach[i][1],
                    peak_tension_n: before.max(rope.tension_n),
                });
            }
        }
        s.in_contact = any;
        s.clear_s = if any { 0.0 } else { s.clear_s + dt };
        self.record_impacts(t1);
        let s = &mut self.state;
        // tension peaks: 0.1 s buckets over the window, and open landings' after-windows
        let bucket = (t_s * 10.0).floor() as u64;
        match s.recent_peaks.last_mut() {
            Some((b, m)) if *b == bucket => *m = m.max(rope.tension_n),
            _ => s.recent_peaks.push((bucket, rope.tension_n)),
        }
        let keep = (SNATCH_WINDOW_S * 10.0) as u64;
        s.recent_peaks.retain(|(b, _)| b + keep >= bucket);
        for l in &mut s.landings {
            if t_s <= l.t_s + SNATCH_WINDOW_S {
                l.peak_tension_n = l.peak_tension_n.max(rope.tension_n);
            }
        }
        brake
    }

    /// The step's contacts with structures other than the decks, as impacts:
    /// a new one where the part and the structure were clear of each other
    /// for [`CLEAR_BEFORE_LANDING_S`], else the open one's peak force.
    fn record_impacts(&mut self, t1_s: f64) {
        // (vessel, structure, part, fastest approach, normal impulse, its point)
        let mut pairs = [(
            0usize,
            Structure::Hull,
            LoadPart::Hook,
            0.0f64,
            0.0f64,
            DVec3::ZERO,
        ); 8];
        let mut n = 0;
        for c in &self.contacts {
            if c.impulse[0] <= 0.0 || c.structure == Structure::Deck {
                continue;
            }
            let key = (c.deck, c.structure, c.part);
            match pairs[..n].iter_mut().find(|p| (p.0, p.1, p.2) == key) {
                Some(p) => {
                    if c.approach_m_s > p.3 {
                        (p.3, p.5) = (c.approach_m_s, c.point_m);
                    }
                    p.4 += c.impulse[0];
                }
                None => {
                    if let Some(slot) = pairs.get_mut(n) {
                        *slot = (
                            c.deck,
                            c.structure,
                            c.part,
                            c.approach_m_s,
                            c.impulse[0],
                            c.point_m,
                        );
                        n += 1;
                    }
                }
            }
        }
        self.state.on_structure = n > 0;
        for &(i, structure, part, speed_m_s, impulse, point) in &pairs[..n] {
            let vessel = self.decks[i].0;
            let local = self
                .state
                .decks
                .get(i)
                .map_or(point, |d| pose_from_array(d).inverse_transform_point(point));
            let impacts = &mut self.state.impacts;
            let count = impacts.len();
            let open = impacts
                .iter_mut()
                .rev()
                .find(|m| m.vessel == vessel && m.structure == structure && m.part == part);
            let m = match open {
                Some(m) if t1_s - m.last_contact_s <= CLEAR_BEFORE_LANDING_S => m,
                _ if count < MAX_IMPACTS => {
                    impacts.push(Impact {
                        // the step's start: its impulse is the window's first
                        t_s: t1_s - self.dt_s,
                        part,
                        vessel,
                        structure,
                        point_m: local.to_array(),
                        speed_m_s,
                        impulse_n_s: 0.0,
                        peak_force_n: 0.0,
                        last_contact_s: t1_s,
                        window: (t1_s - self.dt_s, 0.0),
                    });
                    let Some(m) = impacts.last_mut() else {
                        continue;
                    };
                    m
                }
                _ => continue,
            };
            m.last_contact_s = t1_s;
            // the step's impulse in the window it ends in (a window is
            // closed by the first step ending past it)
            if t1_s - m.window.0 > IMPACT_WINDOW_S + 1e-9 {
                m.window = (
                    m.window.0 + IMPACT_WINDOW_S * ((t1_s - m.window.0) / IMPACT_WINDOW_S).floor(),
                    0.0,
                );
            }
            m.window.1 += impulse;
            if t1_s - m.t_s <= IMPACT_WINDOW_S + 1e-9 {
                m.impulse_n_s += impulse;
            }
            m.peak_force_n = m.peak_force_n.max(m.window.1 / IMPACT_WINDOW_S);
        }
    }

    /// The load's clearance to the structures of both vessels that are not
    /// decks or hulls (docs/collisions.md): the nearest distance [m], the
    /// vessel and what; `None` without such structures.
    pub fn clearance(&self) -> Option<(f64, Deck, Structure)> {
        let world = self.world.as_deref()?;
        let body = self.body().pose;
        let mut best: Option<(f64, Deck, Structure)> = None;
        for (i, (deck, _)) in self.decks.iter().enumerate() {
            let (Some(solids), Some(pose)) = (
                world.vessel(*deck).and_then(|v| v.load_clearance.as_ref()),
                self.state.decks.get(i),
            ) else {
                continue;
            };
            if let Some((d, s)) = self.shapes.clearance(&body, &pose_from_array(pose), solids)
                && best.is_none_or(|(b, ..)| d < b)
            {
                best = Some((d, *deck, s));
            }
        }
        best
    }

    /// One step of the free body under gravity and the rope's pull `rope_n`
    /// (on the sheave; the hook gets −rope_n at its origin), with the decks'
    /// contacts as velocity-level impulses: each contact point closer to a
    /// deck's top face than it can travel in the step gets a non-negative
    /// normal impulse that lets it close the gap and no more (speculative
    /// contact: no tunnelling, no bounce), pushing out a fifth of any
    /// penetration beyond 1 mm per step, and Coulomb friction (μ of the deck,
    /// the two tangent directions clamped to the friction cone's square).
    /// Semi-implicit Euler like the crane. Returns, per deck, whether a
    /// contact carried load this step.
    fn advance_body(&mut self, decks: &[DeckMotion], rope_n: DVec3) -> [bool; MAX_DECKS] {
        let dt = self.dt_s;
        let b = self.body();
        let rot = DMat3::from_quat(b.pose.rotation);
        let inertia = rot * DMat3::from_diagonal(self.inertia_kg_m2) * rot.transpose();
        let inv_inertia = inertia.inverse();
        let inv_mass = 1.0 / self.mass_kg;
        let com = b.pose.transform_point(self.com_local_m);
        let hook = b.pose.translation;
        // free velocities: gravity at the CoM, the rope at the hook
        let force = DVec3::new(0.0, 0.0, -G * self.mass_kg) - rope_n;
        let torque = (hook - com).cross(-rope_n);
        let mut v = b.com_velocity_m_s + dt * inv_mass * force;
        let w0 = b.angvel_rad_s;
        let mut w = w0 + dt * (inv_inertia * (torque - w0.cross(inertia * w0)));
        // contacts: per vessel, parry's narrow phase on the solids near the
        // load (culled first by the whole body's reach), then ours
        let mut contacts = std::mem::take(&mut self.contacts);
        contacts.clear();
        let mut touches = std::mem::take(&mut self.touches);
        let mut warm = std::mem::take(&mut self.state.contact_impulses_n_s);
        let reach = self.reach_m + (v.length() + w.length() * self.reach_m) * dt;
        let world = self.world.clone();
        for (i, (d, (deck, model))) in decks.iter().zip(&self.decks).enumerate() {
            let Some(solids) = world.as_deref().and_then(|w| w.vessel(*deck)) else {
                continue;
            };
            // a vessel the whole body is far from (it cannot reach it this step) is skipped
            let far = reach + d.velocity_at(com).length() * dt + CONTACT_SLOP_M;
            let c = d.pose.inverse_transform_point(com);
            let bounds = solids.all.local_aabb();
            if (c - bounds.center())
                .abs()
                .cmpgt(bounds.half_extents() + DVec3::splat(far))
                .any()
            {
                continue;
            }
            // what any point of the body and the vessel under it can close in the step
            let travel = far - self.reach_m;
            let speed =
                (v - d.velocity_at(com)).length() + (w - d.angvel_rad_s).length() * self.reach_m;
            if !near(
                &mut self.proximity[i],
                (&self.shapes, &b.pose, &d.pose, solids),
                travel,
                speed * dt,
            ) {
                continue;
            }
            touches.clear();
            self.shapes.contacts(
                &b.pose,
                (&d.pose, solids),
                travel,
                &mut self.manifold,
                (&mut touches, MAX_CONTACTS - contacts.len()),
            );
            for t in &touches {
                let (p, normal) = (t.point_m, t.normal);
                let r = p - com;
                let deck_velocity = d.velocity_at(p);
                let closing = -(v + w.cross(r) - deck_velocity).dot(normal);
                if t.gap_m > closing.max(0.0) * dt + CONTACT_SLOP_M {
                    continue;
                }
                let gap = t.gap_m;
                let target_n = if gap >= 0.0 {
                    -gap / dt
                } else {
                    (CONTACT_BIAS * (-gap - CONTACT_SLOP_M).max(0.0) / dt).min(CONTACT_MAX_PUSH_M_S)
                };
                let structure = solids.structures[t.solid as usize];
                let mu = if structure == Structure::Deck {
                    model.friction
                } else {
                    STRUCTURE_FRICTION
                };
                // tangents: the vessel's x projected on the contact's plane
                // (its y where the normal is along x)
                let x = d.tangent - normal * d.tangent.dot(normal);
                let t0 = if x.length_squared() > 1e-6 {
                    x.normalize()
                } else {
                    let y = d.pose.rotation.mul_vec3(DVec3::Y);
                    (y - normal * y.dot(normal)).normalize()
                };
                let dir = [normal, t0, normal.cross(t0)];
                let lever = dir.map(|u| r.cross(u));
                let spin = lever.map(|l| inv_inertia * l);
                let slot = ((i as u64) << 62) ^ t.key;
                // warm start: the impulses this contact carried last step, the
                // friction within the cone of the normal one
                let impulse = match warm.iter().find(|(s, _)| *s == slot) {
                    Some(&(_, [n, t1, t2])) => {
                        let limit = mu * n;
                        [n, t1.clamp(-limit, limit), t2.clamp(-limit, limit)]
                    }
                    None => [0.0; 3],
                };
                let before = b.com_velocity_m_s + b.angvel_rad_s.cross(r);
                contacts.push(Contact {
                    deck: i,
                    slot,
                    structure,
                    part: if t.shape == 0 {
                        LoadPart::Hook
                    } else {
                        LoadPart::Payload
                    },
                    approach_m_s: -(before - deck_velocity).dot(normal),
                    point_m: p,
                    dir,
                    lever,
                    spin,
                    deck_speed: dir.map(|u| deck_velocity.dot(u)),
                    target_n,
                    mass: [0, 1, 2].map(|k| 1.0 / (inv_mass + lever[k].dot(spin[k]))),
                    impulse,
                    mu,
                });
            }
        }
        self.touches = touches;
        // the warm start's impulses applied, then sweeps until one changes no
        // contact point's velocity by more than the tolerance
        for c in &contacts {
            for k in 0..3 {
                v += (inv_mass * c.impulse[k]) * c.dir[k];
                w += c.impulse[k] * c.spin[k];
            }
        }
        for _ in 0..self.contact_iterations {
            let mut largest_m_s: f64 = 0.0;
            for c in contacts.iter_mut() {
                // the contact point's velocity relative to the deck along d_k
                let rel = |v: DVec3, w: DVec3, k: usize| {
                    v.dot(c.dir[k]) + w.dot(c.lever[k]) - c.deck_speed[k]
                };
                // normal: the accumulated impulse stays ≥ 0
                let vn = rel(v, w, 0);
                let old = c.impulse[0];
                c.impulse[0] = (old + c.mass[0] * (c.target_n - vn)).max(0.0);
                let dp = c.impulse[0] - old;
                largest_m_s = largest_m_s.max(dp.abs() / c.mass[0]);
                v += (inv_mass * dp) * c.dir[0];
                w += dp * c.spin[0];
                // friction in the two tangent directions
                let limit = c.mu * c.impulse[0];
                for k in 1..3 {
                    let vt = rel(v, w, k);
                    let old = c.impulse[k];
                    c.impulse[k] = (old - c.mass[k] * vt).clamp(-limit, limit);
                    let dp = c.impulse[k] - old;
                    largest_m_s = largest_m_s.max(dp.abs() / c.mass[k]);
                    v += (inv_mass * dp) * c.dir[k];
                    w += dp * c.spin[k];
                }
            }
            if largest_m_s <= CONTACT_TOLERANCE_M_S {
                break;
            }
        }
        warm.clear();
        warm.extend(
            contacts
                .iter()
                .filter(|c| c.impulse[0] > 0.0)
                .map(|c| (c.slot, c.impulse)),
        );
        self.state.contact_impulses_n_s = warm;
        let mut touching = [false; MAX_DECKS];
        for c in &contacts {
            if c.impulse[0] > 0.0 && c.structure == Structure::Deck {
                touching[c.deck] = true;
            }
        }
        self.contacts = contacts;
        // positions with the new velocities
        let com1 = com + dt * v;
        let spin = DQuat::from_scaled_axis(w * dt);
        let rotation = (spin * b.pose.rotation).normalize();
        let hook1 = com1 + rotation.mul_vec3(-self.com_local_m);
        self.state.body = HookBody {
            pose: super::Pose::from_parts(hook1, rotation),
            com_velocity_m_s: v,
            angvel_rad_s: w,
        }
        .to_array();
        touching
    }

    /// The hook (rope end) in the world [m].
    pub fn hook_m(&self) -> DVec3 {
        self.body().pose.translation
    }

    /// True when the hook body's state is finite.
    pub fn is_finite(&self) -> bool {
        self.state.body.iter().all(|v| v.is_finite())
    }
}

/// Whether the load at `body` may come within `travel_m` of a vessel's
/// `solids` (at `vessel`) in this step, any of its points moving at most
/// `step_m` relative to it: from `proximity` (the distance last measured,
/// how far it may have moved since), measuring again when that no longer
/// tells (far: once the bound is used up; near, within `NEAR_M`: after
/// moving that far; NaN: never measured).
fn near(
    (distance, moved): &mut (f64, f64),
    (shapes, body, vessel, solids): (
        &LoadShapes,
        &super::Pose,
        &super::Pose,
        &super::collide::VesselSolids,
    ),
    travel_m: f64,
    step_m: f64,
) -> bool {
    /// Within this the narrow phase runs every step [m].
    const NEAR_M: f64 = 0.25;
    *moved += step_m;
    if *distance - *moved > travel_m + CONTACT_SLOP_M {
        return false;
    }
    if *distance < NEAR_M && *moved < NEAR_M {
        return true;
    }
    *distance = shapes.distance(body, vessel, &solids.all);
    *moved = 0.0;
    *distance <= travel_m + CONTACT_SLOP_M
}

/// A deck's motion over one step: its pose at the start, its top's normal
/// and a tangent, and the hull's velocity (from the poses at both ends, as
/// a kinematic body moves).
#[derive(Debug, Clone, Copy, Default)]
struct DeckMotion {
    pose: super::Pose,
    normal: DVec3,
    tangent: DVec3,
    velocity_m_s: DVec3,
    angvel_rad_s: DVec3,
}

impl DeckMotion {
    fn new(now: &super::Pose, next: &super::Pose, dt_s: f64) -> Self {
        let turn = (next.rotation * now.rotation.inverse()).normalize();
        Self {
            pose: *now,
            normal: now.rotation.mul_vec3(DVec3::Z),
            tangent: now.rotation.mul_vec3(DVec3::X),
            velocity_m_s: (next.translation - now.translation) / dt_s,
            angvel_rad_s: turn.to_scaled_axis() / dt_s,
        }
    }

    fn velocity_at(&self, p: DVec3) -> DVec3 {
        self.velocity_m_s + self.angvel_rad_s.cross(p - self.pose.translation)
    }
}
