#![allow(dead_code)] // each includer (tests/crane.rs, tests/control.rs, benches/crane.rs) uses a part
//! The rapier crane the reduced-coordinate `cranetwin::mechanics::Mechanics` replaced,
//! kept as an independent reference for tests and benchmarks: vessel
//! (kinematic), king on the slew revolute, boom and jib on their pins, and
//! each cylinder as a barrel and a piston-rod body joined by a prismatic joint
//! between their pins, so the luffing loops close through rapier's impulse
//! joints and the cylinder masses are real bodies. No hoist. Outside the
//! product (rapier is a dev-dependency): included by the tests and
//! benchmarks that compare against it with `#[path]`.

use anyhow::Result;
use rapier3d_f64::glamx::{DQuat, DVec3};
use rapier3d_f64::prelude::*;

use cranetwin::mechanics::{CranePoses, Pose, StrokeState, geometry};
use cranetwin::model::{AxialBodyModel, BodyModel, CraneModel, CylinderPairModel, Pair};
use cranetwin::model::{Mechanism, UnitModel};

/// Handles of one cylinder's bodies.
#[derive(Debug, Clone, Copy)]
pub struct CylinderBodies {
    /// Barrel, frame at the base pin, x along the axis towards the rod pin.
    pub barrel: RigidBodyHandle,
    /// Piston and rod, frame at the rod pin, x along the same axis.
    pub rod: RigidBodyHandle,
}

/// The rapier impulse-joint crane.
pub struct RapierCrane {
    world: PhysicsWorld,
    vessel: RigidBodyHandle,
    king: RigidBodyHandle,
    boom: RigidBodyHandle,
    jib: RigidBodyHandle,
    main: Vec<CylinderBodies>,
    knuckle: Vec<CylinderBodies>,
    main_closed_m: f64,
    knuckle_closed_m: f64,
    tool_point_x_m: f64,
    slew_unwrapped_rad: f64,
    /// Every dynamic body with its mass [kg] and local CoM [m], from the model.
    masses: Vec<(RigidBodyHandle, f64, DVec3)>,
    /// Every pin: (body 1, anchor in body 1, body 2, anchor in body 2), for loop-closure checks.
    pins: Vec<(RigidBodyHandle, DVec3, RigidBodyHandle, DVec3)>,
}

fn plane(v: [f64; 2], y: f64) -> DVec3 {
    DVec3::new(v[0], y, v[1])
}

/// Rotation of a frame whose x axis is elevated by `angle_rad` in the x–z plane.
fn elevation(angle_rad: f64) -> DQuat {
    DQuat::from_rotation_y(-angle_rad)
}

fn body(b: &BodyModel, pose: Pose) -> RigidBody {
    RigidBodyBuilder::dynamic()
        .pose(pose)
        .can_sleep(false)
        .additional_mass_properties(MassProperties::new(
            DVec3::from_array(b.com_m),
            b.mass_kg,
            DVec3::from_array(b.inertia_kg_m2),
        ))
        .build()
}

fn axial_body(b: &AxialBodyModel, pose: Pose, com_sign: f64) -> RigidBody {
    RigidBodyBuilder::dynamic()
        .pose(pose)
        .can_sleep(false)
        .additional_mass_properties(MassProperties::new(
            DVec3::new(com_sign * b.com_from_pin_m, 0.0, 0.0),
            b.mass_kg,
            DVec3::new(
                b.axial_inertia_kg_m2,
                b.transverse_inertia_kg_m2,
                b.transverse_inertia_kg_m2,
            ),
        ))
        .build()
}

fn revolute_y(anchor1: DVec3, anchor2: DVec3) -> RevoluteJointBuilder {
    RevoluteJointBuilder::new(DVec3::Y)
        .local_anchor1(anchor1)
        .local_anchor2(anchor2)
        .contacts_enabled(false)
}

impl RapierCrane {
    /// Builds the crane at its initial strokes and slew angle, the vessel at
    /// `vessel_pose` and at rest; a supply vessel (when the crane has a
    /// supply deck) at `supply_pose`.
    pub fn new(crane: &CraneModel, dt_s: f64, vessel_pose: Pose) -> Result<Self> {
        let mut world = PhysicsWorld::new();
        world.gravity = DVec3::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = dt_s;
        world.integration_parameters.num_solver_iterations = crane.solver_iterations.max(1);

        let (theta, phi) = geometry::initial_angles(crane)?;

        // vessel (kinematic) and the crane base frame on it
        let vessel = world.bodies.insert(
            RigidBodyBuilder::kinematic_position_based()
                .pose(vessel_pose)
                .build(),
        );
        let base = vessel_pose * Pose::from_translation(DVec3::from_array(crane.base_in_vessel_m));
        let king_pose = base * Pose::from_rotation(DQuat::from_rotation_z(crane.initial_slew_rad));
        let king = world.bodies.insert(body(&crane.king, king_pose));
        let slew = RevoluteJointBuilder::new(DVec3::Z)
            .local_anchor1(DVec3::from_array(crane.base_in_vessel_m))
            .local_anchor2(DVec3::ZERO)
            .contacts_enabled(false);
        world.impulse_joints.insert(vessel, king, slew, true);

        // boom on the main pin, jib on the knuckle pin
        let main_pin = plane(crane.main_pin_m, 0.0);
        let boom_pose = king_pose * Pose::from_parts(main_pin, elevation(theta));
        let boom = world.bodies.insert(body(&crane.boom, boom_pose));
        world
            .impulse_joints
            .insert(king, boom, revolute_y(main_pin, DVec3::ZERO), true);
        let mut pins = vec![
            (
                vessel,
                DVec3::from_array(crane.base_in_vessel_m),
                king,
                DVec3::ZERO,
            ),
            (king, main_pin, boom, DVec3::ZERO),
        ];
        let knuckle_pin = DVec3::new(crane.knuckle_pin_x_m, 0.0, 0.0);
        let jib_pose = boom_pose * Pose::from_parts(knuckle_pin, elevation(phi));
        let jib = world.bodies.insert(body(&crane.jib, jib_pose));
        world
            .impulse_joints
            .insert(boom, jib, revolute_y(knuckle_pin, DVec3::ZERO), true);
        pins.push((boom, knuckle_pin, jib, DVec3::ZERO));

        let mut masses = vec![
            (
                king,
                crane.king.mass_kg,
                DVec3::from_array(crane.king.com_m),
            ),
            (
                boom,
                crane.boom.mass_kg,
                DVec3::from_array(crane.boom.com_m),
            ),
            (jib, crane.jib.mass_kg, DVec3::from_array(crane.jib.com_m)),
        ];
        // cylinder pairs, as many cylinders as the drive has units
        let (main_count, knuckle_count) = cranetwin::mechanics::cylinder_counts(crane)?;
        let main = Self::cylinder_pair(
            &mut world,
            &mut pins,
            main_count,
            &crane.main_cylinders,
            (king, king_pose),
            (boom, boom_pose),
        );
        let knuckle = Self::cylinder_pair(
            &mut world,
            &mut pins,
            knuckle_count,
            &crane.knuckle_cylinders,
            (boom, boom_pose),
            (jib, jib_pose),
        );
        for (pair, model) in [
            (&main, &crane.main_cylinders),
            (&knuckle, &crane.knuckle_cylinders),
        ] {
            for c in pair {
                masses.push((
                    c.barrel,
                    model.barrel.mass_kg,
                    DVec3::new(model.barrel.com_from_pin_m, 0.0, 0.0),
                ));
                masses.push((
                    c.rod,
                    model.rod.mass_kg,
                    DVec3::new(-model.rod.com_from_pin_m, 0.0, 0.0),
                ));
            }
        }

        Ok(Self {
            world,
            vessel,
            king,
            boom,
            jib,
            main,
            knuckle,
            main_closed_m: crane.main_cylinders.closed_length_m,
            knuckle_closed_m: crane.knuckle_cylinders.closed_length_m,
            tool_point_x_m: crane.tool_point_x_m,
            slew_unwrapped_rad: crane.initial_slew_rad,
            masses,
            pins,
        })
    }

    fn cylinder_pair(
        world: &mut PhysicsWorld,
        pins: &mut Vec<(RigidBodyHandle, DVec3, RigidBodyHandle, DVec3)>,
        count: usize,
        pair: &CylinderPairModel,
        (parent, parent_pose): (RigidBodyHandle, Pose),
        (child, child_pose): (RigidBodyHandle, Pose),
    ) -> Vec<CylinderBodies> {
        // one cylinder lies in the luffing plane; several spread evenly over ±offset
        let side = |i: usize| {
            if count == 1 {
                0.0
            } else {
                -1.0 + 2.0 * i as f64 / (count - 1) as f64
            }
        };
        (0..count)
            .map(side)
            .map(|side| {
                let y = side * pair.lateral_offset_m;
                let base_local = plane(pair.base_pin_m, y);
                let rod_local = plane(pair.rod_pin_m, y);
                let base_world = parent_pose.transform_point(base_local);
                let rod_world = child_pose.transform_point(rod_local);
                // the cylinder's frames: x along the axis; y stays the pin axis
                let axis_in_parent = parent_pose.inverse_transform_vector(rod_world - base_world);
                let angle = axis_in_parent.z.atan2(axis_in_parent.x);
                let rotation = parent_pose.rotation * elevation(angle);
                let barrel_pose = Pose::from_parts(base_world, rotation);
                let rod_pose = Pose::from_parts(rod_world, rotation);
                let barrel = world
                    .bodies
                    .insert(axial_body(&pair.barrel, barrel_pose, 1.0));
                let rod = world.bodies.insert(axial_body(&pair.rod, rod_pose, -1.0));
                world.impulse_joints.insert(
                    parent,
                    barrel,
                    revolute_y(base_local, DVec3::ZERO),
                    true,
                );
                world
                    .impulse_joints
                    .insert(child, rod, revolute_y(rod_local, DVec3::ZERO), true);
                let slider = PrismaticJointBuilder::new(DVec3::X)
                    .local_anchor1(DVec3::ZERO)
                    .local_anchor2(DVec3::ZERO)
                    .contacts_enabled(false);
                world.impulse_joints.insert(barrel, rod, slider, true);
                pins.push((parent, base_local, barrel, DVec3::ZERO));
                pins.push((child, rod_local, rod, DVec3::ZERO));
                CylinderBodies { barrel, rod }
            })
            .collect()
    }

    fn pose(&self, h: RigidBodyHandle) -> Pose {
        *self.world.bodies[h].position()
    }

    /// Stroke and rate of cylinder `index` (0: −y side, 1: +y side) of a pair.
    pub fn stroke(&self, pair: Pair, index: usize) -> StrokeState {
        let (bodies, closed) = match pair {
            Pair::Main => (self.main[index], self.main_closed_m),
            Pair::Knuckle => (self.knuckle[index], self.knuckle_closed_m),
        };
        let barrel = &self.world.bodies[bodies.barrel];
        let rod = &self.world.bodies[bodies.rod];
        let base = barrel.position().translation;
        let tip = rod.position().translation;
        let d = tip - base;
        let length = d.length();
        let axis = d / length;
        let rate = (rod.velocity_at_point(tip) - barrel.velocity_at_point(base)).dot(axis);
        StrokeState {
            stroke_m: length - closed,
            rate_m_s: rate,
        }
    }

    /// Slew angle (unwrapped, from the initial angle on) and rate of the king
    /// relative to the vessel [rad, rad/s].
    pub fn slew(&self) -> (f64, f64) {
        let vessel = &self.world.bodies[self.vessel];
        let king = &self.world.bodies[self.king];
        let rate = vessel
            .position()
            .rotation
            .inverse()
            .mul_vec3(king.angvel() - vessel.angvel())
            .z;
        (self.slew_unwrapped_rad, rate)
    }

    fn slew_wrapped(&self) -> f64 {
        let rel = self.pose(self.vessel).rotation.inverse() * self.pose(self.king).rotation;
        let x = rel.mul_vec3(DVec3::X);
        x.y.atan2(x.x)
    }

    /// Boom angle θ1: elevation of the boom's x axis above the king's horizontal [rad].
    pub fn boom_angle_rad(&self) -> f64 {
        let x = self
            .pose(self.king)
            .rotation
            .inverse()
            .mul_vec3(self.pose(self.boom).rotation.mul_vec3(DVec3::X));
        x.z.atan2(x.x)
    }

    /// Jib angle φ: angle of the jib's x axis relative to the boom's [rad].
    pub fn jib_angle_rad(&self) -> f64 {
        let x = self
            .pose(self.boom)
            .rotation
            .inverse()
            .mul_vec3(self.pose(self.jib).rotation.mul_vec3(DVec3::X));
        x.z.atan2(x.x)
    }

    /// Position and rate of what a hydraulic unit moves: a cylinder's stroke
    /// [m, m/s] or the slew angle [rad, rad/s].
    /// A unit driving several cylinders sees their mean stroke and rate
    /// (they differ only by the joints' tolerance).
    pub fn unit_kinematics(&self, unit: &UnitModel) -> (f64, f64) {
        match unit.mechanism {
            Mechanism::Cylinders(pair) => {
                let n = self.pair(pair).len();
                let (x, v) = (0..n).fold((0.0, 0.0), |(x, v), i| {
                    let s = self.stroke(pair, i);
                    (x + s.stroke_m, v + s.rate_m_s)
                });
                (x / n as f64, v / n as f64)
            }
            Mechanism::Slew => self.slew(),
            Mechanism::Winch => (0.0, 0.0),
        }
    }

    /// The vessel frame's pose now.
    pub fn vessel_pose(&self) -> Pose {
        self.pose(self.vessel)
    }

    fn pair(&self, pair: Pair) -> &[CylinderBodies] {
        match pair {
            Pair::Main => &self.main,
            Pair::Knuckle => &self.knuckle,
        }
    }

    /// Sets the forces for the next step, one per hydraulic unit: a cylinder's
    /// piston force (positive extending: pushes rod and barrel apart along the
    /// axis) [N] or the slew torque about the king's z axis [N·m]. Units that
    /// share a body add up.
    pub fn apply(&mut self, units: impl Iterator<Item = UnitModel>, forces: &[f64]) {
        for h in self.masses.iter().map(|m| m.0) {
            let b = &mut self.world.bodies[h];
            b.reset_forces(false);
            b.reset_torques(false);
        }
        for (unit, &force) in units.zip(forces) {
            let pair = match unit.mechanism {
                Mechanism::Cylinders(pair) => pair,
                Mechanism::Slew => {
                    let z = self.pose(self.king).rotation.mul_vec3(DVec3::Z);
                    self.world.bodies[self.king].add_torque(z * force, false);
                    continue;
                }
                Mechanism::Winch => continue,
            };
            for i in 0..self.pair(pair).len() {
                let bodies = self.pair(pair)[i];
                let base = self.world.bodies[bodies.barrel].position().translation;
                let tip = self.world.bodies[bodies.rod].position().translation;
                let axis = (tip - base).normalize();
                self.world.bodies[bodies.barrel].add_force(-axis * force, false);
                self.world.bodies[bodies.rod].add_force(axis * force, false);
            }
        }
    }

    /// Advances one fixed mechanics step.
    pub fn step(&mut self) {
        let before = self.slew_wrapped();
        self.world.step();
        // unwrap the slew angle: the step changes it by far less than π
        let mut delta = self.slew_wrapped() - before;
        if delta > std::f64::consts::PI {
            delta -= 2.0 * std::f64::consts::PI;
        } else if delta < -std::f64::consts::PI {
            delta += 2.0 * std::f64::consts::PI;
        }
        self.slew_unwrapped_rad += delta;
    }

    /// Moves the kinematic vessel to `pose` for the next step.
    pub fn set_vessel_pose(&mut self, pose: Pose) {
        self.world.bodies[self.vessel].set_next_kinematic_position(pose);
    }

    /// World poses of every body and the tool point (no controller target:
    /// the stepper adds it).
    pub fn poses(&self) -> CranePoses {
        let pair = |c: &[CylinderBodies]| {
            std::array::from_fn(|i| {
                c.get(i).map_or((Pose::IDENTITY, Pose::IDENTITY), |b| {
                    (self.pose(b.barrel), self.pose(b.rod))
                })
            })
        };
        let jib = self.pose(self.jib);
        CranePoses {
            vessel: self.pose(self.vessel),
            king: self.pose(self.king),
            boom: self.pose(self.boom),
            jib,
            main: pair(&self.main),
            knuckle: pair(&self.knuckle),
            cylinder_counts: [self.main.len(), self.knuckle.len()],
            tool_point_m: jib.transform_point(DVec3::new(self.tool_point_x_m, 0.0, 0.0)),
            hook: None,
            supply: None,
            target_m: None,
            impact_m: None,
        }
    }

    /// Potential energy of all moving bodies in gravity relative to world z = 0 [J],
    /// from the model's masses (valid before the first step too).
    pub fn potential_energy_j(&self) -> f64 {
        self.masses
            .iter()
            .map(|(h, m, com)| m * 9.81 * self.pose(*h).transform_point(*com).z)
            .sum()
    }

    /// Kinetic energy of all moving bodies [J] (rapier's, valid after a step).
    pub fn kinetic_energy_j(&self) -> f64 {
        self.masses
            .iter()
            .map(|(h, _, _)| self.world.bodies[*h].kinetic_energy())
            .sum()
    }

    /// Largest separation of any pin's two halves [m]: how far the joints
    /// (and so the closed loops) are from exact.
    pub fn max_pin_error_m(&self) -> f64 {
        self.pins
            .iter()
            .map(|(a, pa, b, pb)| {
                (self.pose(*a).transform_point(*pa) - self.pose(*b).transform_point(*pb)).length()
            })
            .fold(0.0, f64::max)
    }

    /// True when every body's pose and velocity is finite.
    pub fn is_finite(&self) -> bool {
        self.world.bodies.iter().all(|(_, b)| {
            b.position().is_finite() && b.linvel().is_finite() && b.angvel().is_finite()
        })
    }
}
