//! The hoist: winch drum (a 1-DOF state of ours), the elastic tension-only
//! rope from the sheave at the tool point to the hook (a force element), the
//! hook block with its payload (one free rapier body), the decks it can land
//! on (colliders on the kinematic hulls) and the landing monitor.

use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::prelude::*;

use crate::model::{DeckModel, HOOK_RADIUS_M, LoadModel, LoadStart};

/// Gravity [m/s²] (the world's).
const G: f64 = 9.81;
/// A payload counts as landing only after this long clear of every deck [s].
pub const CLEAR_BEFORE_LANDING_S: f64 = 0.5;
/// The snatch-load window: peak rope tension from this long before a landing
/// to this long after it [s].
pub const SNATCH_WINDOW_S: f64 = 2.0;
/// Decks a hoist can land on: the crane vessel's and the supply vessel's.
pub const MAX_DECKS: usize = 2;

/// Most landings one run records.
pub const MAX_LANDINGS: usize = 64;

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
    /// Peak rope tension from [`SNATCH_WINDOW_S`] before to after the landing [N]
    /// (final once `t_s + SNATCH_WINDOW_S` has passed).
    pub peak_tension_n: f64,
}

/// The hoist's evolving state besides rapier's (saved with the mechanics).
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
    /// Landings so far.
    pub landings: Vec<Landing>,
    /// Per-0.1 s maxima of the rope tension over the last [`SNATCH_WINDOW_S`]:
    /// (bucket index, max) [N].
    pub recent_peaks: Vec<(u64, f64)>,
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

/// The rapier handles and fixed numbers of the hoist.
#[derive(Debug, Clone)]
pub struct Hoist {
    /// The model.
    pub model: LoadModel,
    /// Hook block (+ payload): frame at the hook (the rope's end).
    pub hook: RigidBodyHandle,
    /// The hook's colliders (hook sphere, payload box).
    pub contacts: Vec<ColliderHandle>,
    /// The decks: which, their body and collider.
    pub decks: Vec<(Deck, RigidBodyHandle, ColliderHandle)>,
    /// The supply vessel's kinematic body.
    pub supply: Option<RigidBodyHandle>,
    /// The hook frame's CoM [m].
    pub com_local_m: DVec3,
    /// Mechanics step [s].
    pub dt_s: f64,
    /// The state.
    pub state: HoistState,
    /// Tension and winch torque applied for the current step [N, N·m].
    pub applied: (RopeState, f64),
}

/// The deck's collider: the hull as a box down to 1 m below the deck.
fn deck_collider(deck: &DeckModel) -> Collider {
    ColliderBuilder::cuboid(deck.length_m / 2.0, deck.beam_m / 2.0, 0.5)
        .translation(DVec3::new(0.0, 0.0, deck.height_m - 0.5))
        .friction(deck.friction)
        .restitution(0.0)
        .build()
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
    /// Builds the hook body and the deck colliders with the crane at its
    /// initial pose (tool point at `tool_m`, world), the vessels at rest.
    #[allow(clippy::too_many_arguments)] // reason: the parts of the world the hoist joins
    pub fn new(
        world: &mut PhysicsWorld,
        load: &LoadModel,
        dt_s: f64,
        tool_m: DVec3,
        (vessel, vessel_pose, deck): (RigidBodyHandle, super::Pose, &DeckModel),
        supply: Option<(super::Pose, &DeckModel)>,
    ) -> Self {
        let mut decks = vec![(
            Deck::Own,
            vessel,
            world.insert_collider(deck_collider(deck), Some(vessel)),
        )];
        let supply = supply.map(|(pose, d)| {
            let body = world.insert_body(RigidBodyBuilder::kinematic_position_based().pose(pose));
            decks.push((
                Deck::Supply,
                body,
                world.insert_collider(deck_collider(d), Some(body)),
            ));
            body
        });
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
                let hook = vessel_pose.transform_point(DVec3::new(local.x, local.y, z));
                (hook, (tool_m - hook).length() + slack_m)
            }
        };
        let hook = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(super::Pose::from_translation(hook_m))
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(com, mass, inertia)),
        );
        let mut contacts = vec![
            world.insert_collider(
                ColliderBuilder::ball(HOOK_RADIUS_M)
                    .density(0.0)
                    .friction(deck.friction)
                    .restitution(0.0),
                Some(hook),
            ),
        ];
        if let Some(p) = load.payload {
            contacts.push(
                world.insert_collider(
                    ColliderBuilder::cuboid(
                        p.size_m[0] / 2.0,
                        p.size_m[1] / 2.0,
                        p.size_m[2] / 2.0,
                    )
                    .translation(DVec3::new(
                        0.0,
                        0.0,
                        -(p.sling_length_m + p.size_m[2] / 2.0),
                    ))
                    .density(0.0)
                    .friction(deck.friction)
                    .restitution(0.0),
                    Some(hook),
                ),
            );
        }
        Self {
            model: *load,
            hook,
            contacts,
            decks,
            supply,
            com_local_m: com,
            dt_s,
            state: HoistState {
                rope_length_at_zero_m: rope_length_m,
                clear_s: 0.0,
                in_contact: matches!(
                    load.start,
                    LoadStart::UnderToolPoint { clearance_m, .. } if clearance_m <= 0.0
                ),
                ..HoistState::default()
            },
            applied: (RopeState::default(), 0.0),
        }
    }

    /// Unstretched rope length now [m].
    pub fn rope_length_m(&self) -> f64 {
        self.state.rope_length_at_zero_m
            - self.model.winch.drum_radius_m * self.state.drum_angle_rad
    }

    /// The rope between the sheave (at world `tool_m`, moving at `tool_m_s`)
    /// and the hook.
    pub fn rope(&self, world: &PhysicsWorld, tool_m: DVec3, tool_m_s: DVec3) -> RopeState {
        let hook_body = &world.bodies[self.hook];
        let hook_m = hook_body.position().translation;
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
        let stretch_rate = (hook_body.velocity_at_point(hook_m) - tool_m_s).dot(direction)
            - self.length_rate_m_s();
        let k = self.model.rope.axial_stiffness_n / length_m;
        let c = 2.0 * self.model.rope.damping_ratio * (k * self.model.total_mass_kg()).sqrt();
        rope.tension_n = (k * (d - length_m) + c * stretch_rate).max(0.0);
        rope
    }

    /// Rate of the unstretched length [m/s] (negative hauling in).
    pub fn length_rate_m_s(&self) -> f64 {
        -self.model.winch.drum_radius_m * self.state.drum_rate_rad_s
    }

    /// Applies the rope's tension for the next step to the hook, keeps the
    /// winch torque at the drum [N·m] and returns the rope's pull on the
    /// sheave [N] (the crane applies it at its tool point).
    pub fn apply(
        &mut self,
        world: &mut PhysicsWorld,
        tool_m: DVec3,
        tool_m_s: DVec3,
        winch_torque_n_m: f64,
    ) -> DVec3 {
        let rope = self.rope(world, tool_m, tool_m_s);
        let f = rope.direction * rope.tension_n;
        let hook_m = world.bodies[self.hook].position().translation;
        let hook = &mut world.bodies[self.hook];
        hook.reset_forces(false);
        hook.reset_torques(false);
        hook.add_force_at_point(-f, hook_m, false);
        self.applied = (rope, winch_torque_n_m);
        f
    }

    /// Approach speeds of the payload towards each deck along its normal
    /// (positive closing) [m/s], before a step.
    fn approach_speeds(&self, world: &PhysicsWorld) -> [f64; MAX_DECKS] {
        let hook = &world.bodies[self.hook];
        let com = hook.position().transform_point(self.com_local_m);
        let v = hook.velocity_at_point(com);
        let mut speeds = [0.0; MAX_DECKS];
        for (s, (_, body, _)) in speeds.iter_mut().zip(&self.decks) {
            let b = &world.bodies[*body];
            let n = b.position().rotation.mul_vec3(DVec3::Z);
            *s = -(v - b.velocity_at_point(com)).dot(n);
        }
        speeds
    }

    /// Steps rapier and the drum one step, then updates contacts and landings.
    /// `step_world` is the world's step (the caller's, so the slew unwrap
    /// stays there); `t_s` is the time at the start of the step.
    pub fn step(
        &mut self,
        world: &mut PhysicsWorld,
        t_s: f64,
        step_world: impl FnOnce(&mut PhysicsWorld),
    ) {
        let approach = self.approach_speeds(world);
        step_world(world);
        // the drum: J·θ̈ = τ_winch − r_d·T (semi-implicit Euler), with hard
        // end stops at the rope's length limits
        let (rope, torque) = self.applied;
        let w = &self.model.winch;
        let s = &mut self.state;
        s.drum_rate_rad_s +=
            self.dt_s * (torque - w.drum_radius_m * rope.tension_n) / w.drum_inertia_kg_m2;
        s.drum_angle_rad += self.dt_s * s.drum_rate_rad_s;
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
        // per step and without allocation: the hot path of a hoist scene
        let mut touching = [false; MAX_DECKS];
        for (t, (_, _, deck)) in touching.iter_mut().zip(&self.decks) {
            *t = self.contacts.iter().any(|c| {
                world
                    .contact_pair(*c, *deck)
                    .is_some_and(|p| p.has_any_active_contact())
            });
        }
        let t1 = t_s + self.dt_s;
        let s = &mut self.state;
        let any = touching.iter().any(|&t| t);
        if any && !s.in_contact && s.clear_s >= CLEAR_BEFORE_LANDING_S {
            let i = touching.iter().position(|&t| t).unwrap_or(0);
            if s.landings.len() < MAX_LANDINGS {
                let before = s.recent_peaks.iter().map(|p| p.1).fold(0.0, f64::max);
                s.landings.push(Landing {
                    t_s: t1,
                    deck: self.decks[i].0,
                    normal_speed_m_s: approach[i],
                    peak_tension_n: before.max(rope.tension_n),
                });
            }
        }
        s.in_contact = any;
        s.clear_s = if any { 0.0 } else { s.clear_s + self.dt_s };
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
    }

    /// The hook (rope end) in the world [m].
    pub fn hook_m(&self, world: &PhysicsWorld) -> DVec3 {
        world.bodies[self.hook].position().translation
    }
}
