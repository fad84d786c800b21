//! What a step observes and checks: the observation at the step's start, the
//! divergence checks and the causes they name, the state an external
//! controller is sent.
#[allow(clippy::wildcard_imports)]
use super::*;

impl Stepper {
    /// The observation of the step about to be taken, at its start.
    /// The observation at the step's start; `sea`: the hulls at this step
    /// (`None` in still water).
    pub(super) fn observe(
        &self,
        t_s: f64,
        commands: &Commands,
        sea: Option<&crate::sea::SeaSample>,
    ) -> Observation {
        let m = &self.state.mechanics;
        let torques = m.brake_torques();
        let mut obs = Observation {
            t_s,
            drive_count: self.crane.drives.len(),
            boom_angle_rad: m.boom_angle_rad(),
            jib_angle_rad: m.jib_angle_rad(),
            slew_angle_rad: m.slew().0,
            ..Observation::default()
        };
        // one unit per drive, in drive order (CraneModel::units)
        for ((o, unit), now) in obs
            .drives
            .iter_mut()
            .take(obs.drive_count)
            .zip(&self.units)
            .zip(&self.now.units)
        {
            let (position, velocity) = m.unit_kinematics(unit);
            let brake = match unit.mechanism {
                crate::model::Mechanism::Slew => torques.slew_n_m,
                crate::model::Mechanism::Winch => torques.winch_n_m,
                crate::model::Mechanism::Cylinders(_) => None,
            };
            *o = DriveObservation {
                command: commands[unit.drive],
                sample: now.sample(),
                position,
                velocity,
                brake_n_m: brake.unwrap_or(0.0),
            };
        }
        obs.vessel = m.vessel_motion().motion;
        if let Some(s) = sea {
            obs.wave_elevation_m = s.wave_elevation_m;
            obs.supply_vessel = s.supply.map(|s| s.motion);
            obs.supply_wave_elevation_m = s.supply.map_or(0.0, |s| s.wave_elevation_m);
        } else if self.model.sea.supply().is_some() {
            obs.supply_vessel = Some(crate::sea::VesselMotion::default());
        }
        let poses = m.poses();
        obs.tool_point_m = poses.tool_point_m.to_array();
        obs.crane_clearance_m = m.crane_clearance().map_or(f64::NAN, |c| c.0);
        obs.supply = self.now.supply;
        obs.control = self.state.control_obs;
        if let (Some(rope), Some((hook, velocity))) = (m.rope(), m.hook_motion()) {
            let vessel = m.vessel_pose();
            let hoist = m.hoist();
            obs.load = Some(crate::sim::signals::LoadObservation {
                rope_length_m: rope.length_m,
                rope_tension_n: rope.tension_n,
                rope_slack: rope.tension_n <= 0.0,
                hook_m: hook.to_array(),
                hook_velocity_m_s: velocity.to_array(),
                hook_vessel_m: vessel.inverse_transform_point(hook).to_array(),
                contact: hoist.is_some_and(|h| h.state.in_contact || h.state.on_structure),
                landings: hoist.map_or(0, |h| h.state.landings.len()),
                clearance_m: hoist
                    .and_then(crate::mechanics::load::Hoist::clearance)
                    .map_or(f64::NAN, |c| c.0),
            });
        }
        obs
    }

    /// Finiteness and divergence of the state at the start of the step.
    pub(super) fn check(&self, t: f64) -> Result<(), SimError> {
        let step = self.state.step;
        let n = self.units.len();
        let name = |i: usize| self.crane.drives[self.units[i].drive].name.as_str();
        for (i, u) in self.now.units[..n].iter().enumerate() {
            check_finite(
                t,
                step,
                name(i),
                &[
                    ("force", u.force),
                    ("chamber A pressure", u.pressure_a_pa),
                    ("chamber B pressure", u.pressure_b_pa),
                ],
            )?;
        }
        // divergence: a state no real crane can be in (MuJoCo's mj_checkPos, as state not a crash)
        let supply = self.model.hpu.supply_pressure_pa;
        for (i, u) in self.now.units[..n].iter().enumerate() {
            let p = u.pressure_a_pa.max(u.pressure_b_pa);
            if p > DIVERGED_PRESSURE_FACTOR * supply {
                return Err(SimError::Diverged {
                    time_s: t,
                    step,
                    what: format!(
                        "`{}` pressure {:.0} bar exceeds {DIVERGED_PRESSURE_FACTOR}× the supply pressure",
                        name(i),
                        p / 1e5
                    ),
                    cause: pressure_cause(
                        name(i),
                        u.opening,
                        self.model.actuators[self.crane.drives[self.units[i].drive].actuator]
                            .params
                            .limits()
                            .map(|l| l.relief_pressure_pa),
                        self.model.solver.mechanics_step_s,
                    ),
                });
            }
        }
        let m = &self.state.mechanics;
        let rate = m.max_joint_rate_rad_s();
        if rate > crate::mechanics::DIVERGED_JOINT_RATE_RAD_S {
            return Err(SimError::Diverged {
                time_s: t,
                step,
                what: format!("a joint turns at {rate:.1} rad/s (no crane moves that fast)"),
                cause: step_cause(self.model.solver.mechanics_step_s),
            });
        }
        if !m.is_finite() {
            return Err(SimError::NonFinite {
                time_s: t,
                step,
                actuator: "mechanics".into(),
                quantity: "body pose or velocity".into(),
                value: f64::NAN,
            });
        }
        Ok(())
    }
}

/// The likely cause of a pressure beyond any circuit's, from the valve's state.
pub fn pressure_cause(
    unit: &str,
    opening: f64,
    relief_pa: Option<f64>,
    mechanics_step_s: f64,
) -> String {
    match relief_pa {
        _ if opening.abs() >= 1e-3 => step_cause(mechanics_step_s),
        None => format!(
            "the `{unit}` valve is closed, so its oil is locked while the load moves the actuator, and it has no relief valve to open ([actuators.{unit}.relief] adds one)"
        ),
        Some(p) => format!(
            "the `{unit}` valve is closed and the load pushes its oil out faster than its reliefs (set at {:.0} bar) pass it: their flow (relief_flow_lpm) is too small for this load, or {}",
            p / 1e5,
            step_cause(mechanics_step_s)
        ),
    }
}

/// The likely cause of a coupled-step divergence.
pub fn step_cause(mechanics_step_s: f64) -> String {
    if mechanics_step_s > crate::model::MECHANICS_STEP_WARN_S {
        format!(
            "the mechanics step of {} ms is too large for the coupled crane: 1 ms converges",
            mechanics_step_s * 1e3
        )
    } else {
        "is the mechanics step too large, or a parameter far from the crane's?".into()
    }
}

/// The public state message of an observed step.
pub(super) fn state_msg(step: u64, obs: &Observation) -> crate::ipc::StateMsg {
    let mut msg = crate::ipc::StateMsg {
        step,
        sim_time_s: obs.t_s,
        boom_angle_rad: obs.boom_angle_rad,
        jib_angle_rad: obs.jib_angle_rad,
        slew_angle_rad: obs.slew_angle_rad,
        tool_point_m: obs.tool_point_m,
        vessel_surge_m: obs.vessel.surge_m,
        vessel_sway_m: obs.vessel.sway_m,
        vessel_heave_m: obs.vessel.heave_m,
        vessel_roll_rad: obs.vessel.roll_rad,
        vessel_pitch_rad: obs.vessel.pitch_rad,
        vessel_yaw_rad: obs.vessel.yaw_rad,
        supply_pressure_pa: obs.supply.pressure_pa,
        pump_flow_m3_s: obs.supply.pump_flow_m3_s,
        ..crate::ipc::StateMsg::default()
    };
    if let Some(l) = &obs.load {
        msg.has_hoist = 1;
        msg.payload_contact = u32::from(l.contact);
        msg.rope_length_m = l.rope_length_m;
        msg.rope_tension_n = l.rope_tension_n;
        msg.hook_m = l.hook_m;
        msg.hook_vessel_m = l.hook_vessel_m;
        msg.landings = l.landings as u64;
    }
    for (a, d) in msg.actuators.iter_mut().zip(obs.drives()) {
        let s = &d.sample;
        *a = crate::ipc::ActuatorStateMsg {
            command: d.command,
            opening: s.opening,
            pressure_a_pa: s.pressure_a_pa,
            pressure_b_pa: s.pressure_b_pa,
            flow_a_m3_s: s.flow_a_m3_s,
            flow_b_m3_s: s.flow_b_m3_s,
            position: d.position,
            velocity: d.velocity,
            force: s.force,
        };
    }
    msg
}
