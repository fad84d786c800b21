//! The hydraulic drives' sections: `[actuators.*]` (valve, brake, commands) with
//! the defaults each takes from its role on the crane.

#[allow(clippy::wildcard_imports)]
use super::*;

/// Defaults an actuator takes from its role in a crane scene.
#[derive(Clone, Copy)]
pub(super) struct RoleDefaults {
    kind: ActuatorKindSpec,
    /// bore, rod, stroke [m] (cylinders).
    geometry: Option<(f64, f64, f64)>,
    /// Motor defaults (motors).
    motor: Option<MotorParams>,
    count: u32,
}

pub(super) fn crane_role(name: &str) -> Option<RoleDefaults> {
    let role = CRANE_DRIVES.iter().find(|r| r.name == name)?;
    Some(match role.mechanism {
        Mechanism::Cylinders(pair) => RoleDefaults {
            kind: ActuatorKindSpec::Cylinder,
            geometry: Some(match pair {
                Pair::Main => geometry::REFERENCE_MAIN_CYLINDER_M,
                Pair::Knuckle => geometry::REFERENCE_KNUCKLE_CYLINDER_M,
            }),
            motor: None,
            count: role.count,
        },
        Mechanism::Slew => RoleDefaults {
            kind: ActuatorKindSpec::Motor,
            geometry: None,
            motor: Some(MotorParams::default()),
            count: role.count,
        },
        Mechanism::Winch => RoleDefaults {
            kind: ActuatorKindSpec::Motor,
            geometry: None,
            motor: Some(MotorParams::winch()),
            count: role.count,
        },
    })
}

pub(super) fn actuator(
    c: &mut Checker<'_, '_>,
    name: &str,
    a: &ActuatorSpec,
    role: Option<RoleDefaults>,
    supply_pressure_pa: f64,
) -> Option<ActuatorModel> {
    let p = |key: &str| key_path!["actuators", name, key];
    if let (Some(r), Some(k)) = (role, a.kind)
        && r.kind != k
    {
        c.error(
            p("kind"),
            format!("the crane's `{name}` actuator is a {:?}", r.kind).to_lowercase(),
        );
    }
    let Some(kind) = a.kind.or(role.map(|r| r.kind)) else {
        c.error(
            key_path!["actuators", name],
            "missing: kind = \"cylinder\" or \"motor\"",
        );
        return None;
    };
    let valve = valve(c, name, a);
    let bulk_modulus_pa = c.positive(p("bulk_modulus_pa"), a.bulk_modulus_pa, 1.2e9);
    let params = match kind {
        ActuatorKindSpec::Cylinder => {
            for (key, present) in [
                (
                    "displacement_m3_per_rev",
                    a.displacement_m3_per_rev.is_some(),
                ),
                ("efficiency_hm", a.efficiency_hm.is_some()),
                ("line_volume_m3", a.line_volume_m3.is_some()),
                ("gear_ratio", a.gear_ratio.is_some()),
                (
                    "bearing_damping_n_m_s_per_rad",
                    a.bearing_damping_n_m_s_per_rad.is_some(),
                ),
            ] {
                if present {
                    c.error(
                        p(key),
                        format!("`{key}` is a motor parameter; this actuator is a cylinder"),
                    );
                }
            }
            let g = role.and_then(|r| r.geometry);
            let bore = c.required(
                p("bore_m"),
                a.bore_m.or(g.map(|g| g.0)),
                "bore_m (bore diameter in m)",
            );
            let rod = c.required(
                p("rod_m"),
                a.rod_m.or(g.map(|g| g.1)),
                "rod_m (rod diameter in m)",
            );
            let stroke = c.required(
                p("stroke_m"),
                a.stroke_m.or(g.map(|g| g.2)),
                "stroke_m (stroke in m)",
            );
            let (Some(bore), Some(rod), Some(stroke)) = (bore, rod, stroke) else {
                return None;
            };
            let bore_m = c.positive(p("bore_m"), Some(bore), 0.0);
            let rod_m = c.positive(p("rod_m"), Some(rod), 0.0);
            let stroke_m = c.positive(p("stroke_m"), Some(stroke), 0.0);
            if rod_m >= bore_m {
                c.error(
                    p("rod_m"),
                    format!("rod diameter {rod_m} m must be smaller than the bore {bore_m} m"),
                );
            }
            let f = &a.friction;
            let fp = |key: &str| key_path!["actuators", name, "friction", key];
            let d = FrictionParams::default();
            let friction = FrictionParams {
                viscous_n_s_per_m: c.non_negative(
                    fp("viscous_n_s_per_m"),
                    f.viscous_n_s_per_m,
                    d.viscous_n_s_per_m,
                ),
                sign_smoothing_s_per_m: c.positive(
                    fp("sign_smoothing_s_per_m"),
                    f.sign_smoothing_s_per_m,
                    d.sign_smoothing_s_per_m,
                ),
                coulomb_n: c.non_negative(fp("coulomb_n"), f.coulomb_n, d.coulomb_n),
                static_n: c.non_negative(fp("static_n"), f.static_n, d.static_n),
                stribeck_velocity_m_s: c.positive(
                    fp("stribeck_velocity_m_s"),
                    f.stribeck_velocity_m_s,
                    d.stribeck_velocity_m_s,
                ),
            };
            let e = &a.end_stop;
            let ep = |key: &str| key_path!["actuators", name, "end_stop", key];
            let d = EndStopParams::default();
            let end_stop = EndStopParams {
                stiffness_n_per_m: c.non_negative(
                    ep("stiffness_n_per_m"),
                    e.stiffness_n_per_m,
                    d.stiffness_n_per_m,
                ),
                damping_n_s_per_m: c.non_negative(
                    ep("damping_n_s_per_m"),
                    e.damping_n_s_per_m,
                    d.damping_n_s_per_m,
                ),
            };
            ActuatorParams::Cylinder(CylinderParams {
                bore_m,
                rod_m,
                stroke_m,
                dead_volume_a_m3: c.positive(p("dead_volume_a_m3"), a.dead_volume_a_m3, 0.01),
                dead_volume_b_m3: c.positive(p("dead_volume_b_m3"), a.dead_volume_b_m3, 0.01),
                bulk_modulus_pa,
                valve,
                friction,
                end_stop,
            })
        }
        ActuatorKindSpec::Motor => {
            for (key, present) in [
                ("bore_m", a.bore_m.is_some()),
                ("rod_m", a.rod_m.is_some()),
                ("stroke_m", a.stroke_m.is_some()),
                ("dead_volume_a_m3", a.dead_volume_a_m3.is_some()),
                ("dead_volume_b_m3", a.dead_volume_b_m3.is_some()),
            ] {
                if present {
                    c.error(
                        p(key),
                        format!("`{key}` is a cylinder parameter; this actuator is a motor"),
                    );
                }
            }
            let d = role.and_then(|r| r.motor).unwrap_or_default();
            let efficiency_hm = c.positive(p("efficiency_hm"), a.efficiency_hm, d.efficiency_hm);
            if efficiency_hm > 1.0 {
                c.error(
                    p("efficiency_hm"),
                    format!("efficiency must be in (0, 1], got {efficiency_hm}"),
                );
            }
            ActuatorParams::Motor(MotorParams {
                displacement_m3_per_rev: c.positive(
                    p("displacement_m3_per_rev"),
                    a.displacement_m3_per_rev,
                    d.displacement_m3_per_rev,
                ),
                efficiency_hm,
                line_volume_m3: c.positive(p("line_volume_m3"), a.line_volume_m3, d.line_volume_m3),
                bulk_modulus_pa,
                gear_ratio: c.positive(p("gear_ratio"), a.gear_ratio, d.gear_ratio),
                bearing_damping_n_m_s_per_rad: c.non_negative(
                    p("bearing_damping_n_m_s_per_rad"),
                    a.bearing_damping_n_m_s_per_rad,
                    d.bearing_damping_n_m_s_per_rad,
                ),
                valve,
            })
        }
    };
    let brake = a
        .brake
        .as_ref()
        .and_then(|b| brake(c, name, b, &params, supply_pressure_pa));
    let command = match &a.command {
        Some(spec) => command(c, name, spec),
        None => ValveCommand {
            program: CommandProgram::Constant { value: 0.0 },
            enabled: true,
        },
    };
    Some(ActuatorModel {
        name: name.to_string(),
        brake,
        params,
        count: role.map_or(1, |r| r.count),
        command,
        initial_pressure_a_pa: initial_pressure(
            c,
            name,
            "a",
            a.initial_pressure_a_pa,
            supply_pressure_pa,
        ),
        initial_pressure_b_pa: initial_pressure(
            c,
            name,
            "b",
            a.initial_pressure_b_pa,
            supply_pressure_pa,
        ),
    })
}

/// A chamber's initial pressure: at most the pressure at which a run stops
/// as diverged (it would stop at its first step, blaming the valve).
fn initial_pressure(
    c: &mut Checker<'_, '_>,
    name: &str,
    side: &str,
    value: Option<f64>,
    supply_pressure_pa: f64,
) -> f64 {
    let key = format!("initial_pressure_{side}_pa");
    let p = c.non_negative(key_path!["actuators", name, key.as_str()], value, 0.0);
    let most = crate::model::DIVERGED_PRESSURE_FACTOR * supply_pressure_pa;
    if p > most {
        c.error(
            key_path!["actuators", name, key.as_str()],
            format!(
                "{:.0} bar is above {}× the supply pressure ({:.0} bar), where a run stops as diverged: it would stop at its first step",
                p / 1e5,
                crate::model::DIVERGED_PRESSURE_FACTOR,
                most / 1e5
            ),
        );
    }
    p
}

fn valve(c: &mut Checker<'_, '_>, name: &str, a: &ActuatorSpec) -> ValveParams {
    let v = &a.valve;
    let vp = |key: &str| key_path!["actuators", name, "valve", key];
    let d = ValveParams::default();
    ValveParams {
        kv_lpm_per_sqrt_bar: c.positive(
            vp("kv_lpm_per_sqrt_bar"),
            v.kv_lpm_per_sqrt_bar,
            d.kv_lpm_per_sqrt_bar,
        ),
        crack_pressure_pa: c.non_negative(
            vp("crack_pressure_pa"),
            v.crack_pressure_pa,
            d.crack_pressure_pa,
        ),
        spool_bandwidth_rad_s: c.positive(
            vp("spool_bandwidth_rad_s"),
            v.spool_bandwidth_rad_s,
            d.spool_bandwidth_rad_s,
        ),
        spool_damping_ratio: c.positive(
            vp("spool_damping_ratio"),
            v.spool_damping_ratio,
            d.spool_damping_ratio,
        ),
        supply_check: v.supply_check.unwrap_or(false),
        limits: a.relief.as_ref().map(|r| {
            let rp = |key: &str| key_path!["actuators", name, "relief", key];
            let ops = PortLimits::operations();
            PortLimits::new(
                c.positive(
                    rp("relief_pressure_pa"),
                    r.relief_pressure_pa,
                    ops.relief_pressure_pa,
                ),
                c.positive(rp("relief_flow_lpm"), r.relief_flow_lpm, 100.0),
                c.positive(rp("check_flow_lpm"), r.check_flow_lpm, 100.0),
            )
        }),
    }
}

/// `[actuators.NAME.brake]`: motors only (a brake holds what a motor turns).
fn brake(
    c: &mut Checker<'_, '_>,
    name: &str,
    b: &BrakeSpec,
    params: &ActuatorParams,
    supply_pressure_pa: f64,
) -> Option<BrakeModel> {
    let bp = |key: &str| key_path!["actuators", name, "brake", key];
    let ActuatorParams::Motor(m) = params else {
        c.error(
            key_path!["actuators", name, "brake"],
            "a holding brake is for a motor drive (the slew, the winch); a cylinder is held by its oil",
        );
        return None;
    };
    // twice the drive's torque at the pressure its lines can hold: a line
    // trapped at its relief after a stop, with as much again for heel and inertia
    let p_max = m
        .valve
        .limits
        .map_or(supply_pressure_pa, |l| l.relief_pressure_pa);
    let drive_torque = p_max * m.output_displacement_m3_per_rad() * m.efficiency_hm;
    Some(BrakeModel {
        holding_torque_n_m: c.positive(
            bp("holding_torque_n_m"),
            b.holding_torque_n_m,
            2.0 * drive_torque,
        ),
        release_command: c.positive(bp("release_command"), b.release_command, 0.01),
        apply_delay_s: c.non_negative(bp("apply_delay_s"), b.apply_delay_s, 0.3),
    })
}

fn command(c: &mut Checker<'_, '_>, name: &str, s: &CommandSpec) -> ValveCommand {
    let cp = |key: &str| key_path!["actuators", name, "command", key];
    // keys that belong to another program are errors, not silently ignored
    let allowed: &[&str] = match s.program {
        ProgramSpec::Constant => &["value"],
        ProgramSpec::Step => &["before", "after", "time_s"],
        ProgramSpec::Ramp => &["y0", "y1", "y3", "times_s"],
        ProgramSpec::Table => &["points"],
    };
    let present = [
        ("value", s.value.is_some()),
        ("before", s.before.is_some()),
        ("after", s.after.is_some()),
        ("time_s", s.time_s.is_some()),
        ("y0", s.y0.is_some()),
        ("y1", s.y1.is_some()),
        ("y3", s.y3.is_some()),
        ("times_s", s.times_s.is_some()),
        ("points", s.points.is_some()),
    ];
    let program_name = format!("{:?}", s.program).to_lowercase();
    for (key, is_present) in present {
        if is_present && !allowed.contains(&key) {
            c.error(
                cp(key),
                format!(
                    "`{key}` does not apply to program \"{program_name}\" (it takes: {})",
                    allowed.join(", ")
                ),
            );
        }
    }
    let value = |c: &mut Checker<'_, '_>, key: &str, v: Option<f64>| -> f64 {
        match c.required(cp(key), v, &format!("{key} (program \"{program_name}\")")) {
            Some(v) => c.command_value(cp(key), v),
            None => 0.0,
        }
    };
    let program = match s.program {
        ProgramSpec::Constant => CommandProgram::Constant {
            value: value(c, "value", s.value),
        },
        ProgramSpec::Step => {
            let before = value(c, "before", s.before);
            let after = value(c, "after", s.after);
            let time_s = c
                .required(cp("time_s"), s.time_s, "time_s (program \"step\")")
                .map_or(0.0, |t| c.non_negative(cp("time_s"), Some(t), 0.0));
            CommandProgram::Step {
                before,
                after,
                time_s,
            }
        }
        ProgramSpec::Ramp => {
            let y0 = value(c, "y0", s.y0);
            let y1 = value(c, "y1", s.y1);
            let y3 = value(c, "y3", s.y3);
            let mut times_s = [0.0; 6];
            match &s.times_s {
                None => c.error(
                    cp("times_s"),
                    "missing: times_s = [t0, t1, t2, t3, t4, t5] (program \"ramp\")",
                ),
                Some(t) if t.len() != 6 => c.error(
                    cp("times_s"),
                    format!("times_s needs exactly 6 breakpoints t0…t5, got {}", t.len()),
                ),
                Some(t) => {
                    for (i, &ti) in t.iter().enumerate() {
                        times_s[i] = c.non_negative(
                            key_path!["actuators", name, "command", "times_s", i],
                            Some(ti),
                            0.0,
                        );
                        if i > 0 && ti < t[i - 1] {
                            c.error(
                                key_path!["actuators", name, "command", "times_s", i],
                                format!(
                                    "breakpoints must not decrease: t{i} = {ti} < t{} = {}",
                                    i - 1,
                                    t[i - 1]
                                ),
                            );
                        }
                    }
                }
            }
            CommandProgram::Ramp {
                y0,
                y1,
                y3,
                times_s,
            }
        }
        ProgramSpec::Table => {
            let mut points = Vec::new();
            match &s.points {
                None => c.error(
                    cp("points"),
                    "missing: points = [[t_s, u], …] (program \"table\")",
                ),
                Some(p) if p.is_empty() => {
                    c.error(cp("points"), "points needs at least one [t_s, u] pair")
                }
                Some(p) if p.len() > MAX_TABLE_POINTS => c.error(
                    cp("points"),
                    format!(
                        "{} points: a command table has at most {MAX_TABLE_POINTS} (use a replay log or external control for longer inputs)",
                        p.len()
                    ),
                ),
                Some(p) => {
                    for (i, &[t, u]) in p.iter().enumerate() {
                        let path = key_path!["actuators", name, "command", "points", i];
                        let t = c.non_negative(path.clone(), Some(t), 0.0);
                        let u = c.command_value(path.clone(), u);
                        if let Some(&(prev, _)) = points.last()
                            && t < prev
                        {
                            c.error(
                                path,
                                format!("points must be sorted by time: {t} s after {prev} s"),
                            );
                        }
                        points.push((t, u));
                    }
                }
            }
            CommandProgram::Table { points }
        }
    };
    ValveCommand {
        program,
        enabled: s.enabled.unwrap_or(true),
    }
}
