//! From tool-point rates to valve commands: each drive's rate through its
//! geometry and the orifice law at the measured pressures, the weight the
//! slew and winch hold.
#[allow(clippy::wildcard_imports)]
use super::*;

/// The drive of `mechanism` when a motor drives it: its index (drive order)
/// and the motor.
pub(super) fn motor_drive<'m>(
    model: &'m Model,
    crane: &CraneModel,
    mechanism: Mechanism,
) -> Option<(usize, &'m MotorParams)> {
    crane.drives.iter().enumerate().find_map(|(i, d)| {
        match (d.mechanism, &model.actuators[d.actuator].params) {
            (m, ActuatorParams::Motor(mo)) if m == mechanism => Some((i, mo)),
            _ => None,
        }
    })
}

/// The slew motor's displacement at the king (through the gear) [m³/rad].
pub(super) fn slew_displacement(model: &Model, crane: &CraneModel) -> Option<f64> {
    motor_drive(model, crane, Mechanism::Slew).map(|(_, mo)| mo.output_displacement_m3_per_rad())
}

/// The rope tension as a PLC sees it, from the winch motor's load pressure
/// and the drum radius [N] (0 without a winch).
pub(super) fn rope_tension_n(model: &Model, crane: &CraneModel, m: &Measured<'_>) -> f64 {
    let (Some(load), Some((i, mo))) = (&crane.load, motor_drive(model, crane, Mechanism::Winch))
    else {
        return 0.0;
    };
    let (_, _, p_a, p_b) = m.drives[i];
    (mo.output_displacement_m3_per_rad() * (p_a - p_b)).abs() / load.winch.drum_radius_m
}

/// The torque about the king axis [N·m] of the weights of the boom, the jib
/// and the payload (the rope's `tension_n` hanging from the tool point), for
/// `gravity` in the vessel frame [m/s²] (tilted by roll and pitch): each
/// weight m·g at its radius r along the slew direction u gives
/// m·r·(u × g)·ẑ. The king is on the axis; the cylinders are left out (their
/// first moment is a few per cent of the boom's).
pub fn slew_weight_torque_n_m(
    crane: &CraneModel,
    q: &Joints,
    gravity: DVec3,
    tension_n: f64,
) -> f64 {
    let (t1, tj) = (q[1], q[1] + q[2]);
    let boom_r = crane.main_pin_m[0] + rotate([crane.boom.com_m[0], crane.boom.com_m[2]], t1)[0];
    let jib_r = crane.main_pin_m[0]
        + crane.knuckle_pin_x_m * t1.cos()
        + rotate([crane.jib.com_m[0], crane.jib.com_m[2]], tj)[0];
    let (tool_r, _) = kinematics::luffing_plane(crane, q);
    let moment_kg_m =
        crane.boom.mass_kg * boom_r + crane.jib.mass_kg * jib_r + tension_n / G * tool_r;
    let (su, cu) = q[0].sin_cos();
    moment_kg_m * (cu * gravity.y - su * gravity.x)
}

/// The motor rate [rad/s at the slew] whose flow equals the oil's compression
/// flow at the measured pressure rates: `(V/β)·ṗ_A` into A and `(V/β)·ṗ_B`
/// out of B, averaged over both edges, through the displacement D (gear
/// included). At the wave periods the slew's load pressure swings tens of bar
/// on a stiff inertia: the flow that builds that pressure is several times the
/// flow that moves it, and a rate-only feedforward lags by it. Zero for a
/// cylinder (its oil columns are stiffer and gravity-loaded; measured: the
/// same feedforward on the boom destabilises it, docs/control.md).
pub(super) fn compression_rate(params: &ActuatorParams, (rate_a, rate_b): (f64, f64)) -> f64 {
    match params {
        ActuatorParams::Motor(mo) => {
            let d = mo.output_displacement_m3_per_rad();
            0.5 * mo.line_volume_m3 * (rate_a - rate_b) / (mo.bulk_modulus_pa * d.max(1e-12))
        }
        ActuatorParams::Cylinder(_) => 0.0,
    }
}

/// The flow a drive draws from the supply at `rate` (stroke [m/s] or slew
/// and drum [rad/s]) [m³/s]: its meter-in side's, the piston side extending,
/// the annulus retracting, the displacement (through the gear) of a motor.
pub(super) fn supply_flow_m3_s(params: &ActuatorParams, rate: f64) -> f64 {
    match params {
        ActuatorParams::Cylinder(c) if rate >= 0.0 => c.piston_area_m2() * rate,
        ActuatorParams::Cylinder(c) => c.annulus_area_m2() * -rate,
        ActuatorParams::Motor(mo) => mo.output_displacement_m3_per_rad() * rate.abs(),
    }
}

/// The smallest share of its unloaded value the feedforward's metering
/// pressure may fall to: bounds its gain to √(1/0.3) ≈ 1.8× the unloaded one, so
/// a load near what the supply can move (or a pressure peak of the oil
/// column's resonance) cannot turn the command up without bound.
pub const MIN_METERING_SHARE: f64 = 0.3;

/// The valve command that gives an actuator the rate `rate` (stroke [m/s] or
/// slew [rad/s]) in steady state against the load its (low-passed) chamber
/// pressures carry: both metering edges in series, the meter-in edge from
/// supply and the meter-out edge to tank, `Q = K·u·√Δp` each, and the load
/// force `F = A·p_A − a·p_B` held. Extending: `(ẋ/(K·u))²·(A³ + a³) = A·p_s −
/// a·p_T − F`; retracting: `… = F − A·p_T + a·p_s` (a motor: A = a = its
/// displacement through the gear). A cylinder at a stroke end is not driven
/// further into it.
pub(super) fn feedforward(
    params: &ActuatorParams,
    (supply_pa, tank_pa): (f64, f64),
    x: f64,
    rate: f64,
    (p_a, p_b): (f64, f64),
) -> f64 {
    let (area_a, area_b, kv) = match params {
        ActuatorParams::Cylinder(c) => {
            if (x >= c.stroke_m - 0.01 && rate > 0.0) || (x <= 0.01 && rate < 0.0) {
                return 0.0;
            }
            (
                c.piston_area_m2(),
                c.annulus_area_m2(),
                c.valve.kv_lpm_per_sqrt_bar,
            )
        }
        ActuatorParams::Motor(mo) => {
            let d = mo.output_displacement_m3_per_rad();
            (d, d, mo.valve.kv_lpm_per_sqrt_bar)
        }
    };
    // K in m³/s per √Pa
    let k = kv.max(1e-9) / 60_000.0 / 1.0e5_f64.sqrt();
    let force = area_a * p_a - area_b * p_b;
    let (unloaded, loaded) = if rate >= 0.0 {
        let u = area_a * supply_pa - area_b * tank_pa;
        (u, u - force)
    } else {
        let u = area_b * supply_pa - area_a * tank_pa;
        (u, u + force)
    };
    let drive = loaded.max(MIN_METERING_SHARE * unloaded).max(1e-9);
    let cube = area_a.powi(3) + area_b.powi(3);
    rate / k * (cube / drive).sqrt()
}
