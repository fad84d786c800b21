//! The valve-controlled differential cylinder: chamber pressures (eq. 2.11–2.14),
//! Stribeck friction (eq. 2.6–2.8), end stops (eq. 2.9–2.10) and piston force
//! (eq. 2.4–2.5). Pure functions of parameters, state and the rod's kinematics.

use super::params::{CylinderParams, EndStopParams, FrictionParams, HpuParams};
use super::valve::{SpoolState, metering_opening, port_flows_m3_s, spool_acceleration};

/// Everything of one cylinder that is integrated in time (its own valve included).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CylinderState {
    /// The valve spool.
    pub spool: SpoolState,
    /// Chamber A (bore side) pressure [Pa], never below 0.
    pub chamber_a_pressure_pa: f64,
    /// Chamber B (rod side) pressure [Pa], never below 0.
    pub chamber_b_pressure_pa: f64,
}

impl CylinderState {
    /// The state as a flat vector `[y, ẏ, p_A, p_B]` for the integrators.
    pub fn to_array(&self) -> [f64; 4] {
        [
            self.spool.position,
            self.spool.velocity_per_s,
            self.chamber_a_pressure_pa,
            self.chamber_b_pressure_pa,
        ]
    }

    /// Rebuilds the state from `[y, ẏ, p_A, p_B]`, applying the 0 Pa floor.
    pub fn from_array(a: [f64; 4]) -> Self {
        Self {
            spool: SpoolState {
                position: a[0],
                velocity_per_s: a[1],
            },
            chamber_a_pressure_pa: a[2].max(0.0),
            chamber_b_pressure_pa: a[3].max(0.0),
        }
    }
}

/// Algebraic outputs of a cylinder at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CylinderOutputs {
    /// Metering opening u = clamp(y, −1, 1) [-].
    pub opening: f64,
    /// Flow into chamber A [m³/s].
    pub flow_a_m3_s: f64,
    /// Flow out of chamber B [m³/s].
    pub flow_b_m3_s: f64,
    /// p_A·A − p_B·a [N].
    pub hydraulic_force_n: f64,
    /// Friction force, same sign as the velocity [N].
    pub friction_force_n: f64,
    /// Force the cylinder applies between barrel and rod, positive extending [N].
    pub piston_force_n: f64,
}

/// Stribeck friction `(f_s·exp(−v·s/k_ft) + f_c)·s + f_v·v` with `s = tanh(k_fa·v)` [N].
pub fn friction_force_n(friction: &FrictionParams, velocity_m_s: f64) -> f64 {
    let s = (friction.sign_smoothing_s_per_m * velocity_m_s).tanh();
    // v·s ≥ 0, so the exponential is in (0, 1] and cannot overflow.
    let stribeck = (-velocity_m_s * s / friction.stribeck_velocity_m_s).exp();
    (friction.static_n * stribeck + friction.coulomb_n) * s
        + friction.viscous_n_s_per_m * velocity_m_s
}

/// End-stop forces `(F_upper, F_lower)` [N], each zero inside the stroke.
pub fn end_stop_forces_n(
    end_stop: &EndStopParams,
    stroke_m: f64,
    x_m: f64,
    v_m_s: f64,
) -> (f64, f64) {
    let upper = if x_m >= stroke_m {
        end_stop.stiffness_n_per_m * (x_m - stroke_m) + end_stop.damping_n_s_per_m * v_m_s
    } else {
        0.0
    };
    let lower = if x_m <= 0.0 {
        end_stop.stiffness_n_per_m * x_m.abs() - end_stop.damping_n_s_per_m * v_m_s
    } else {
        0.0
    };
    (upper, lower)
}

/// Algebraic outputs of the cylinder for a state, valve state and rod kinematics.
pub fn cylinder_outputs(
    cyl: &CylinderParams,
    hpu: &HpuParams,
    state: &CylinderState,
    x_m: f64,
    v_m_s: f64,
) -> CylinderOutputs {
    let p_a = state.chamber_a_pressure_pa.max(0.0);
    let p_b = state.chamber_b_pressure_pa.max(0.0);
    let opening = metering_opening(&state.spool);
    let (flow_a_m3_s, flow_b_m3_s) = port_flows_m3_s(&cyl.valve, hpu, opening, p_a, p_b);
    let hydraulic_force_n = p_a * cyl.piston_area_m2() - p_b * cyl.annulus_area_m2();
    let friction = friction_force_n(&cyl.friction, v_m_s);
    let (upper, lower) = end_stop_forces_n(&cyl.end_stop, cyl.stroke_m, x_m, v_m_s);
    CylinderOutputs {
        opening,
        flow_a_m3_s,
        flow_b_m3_s,
        hydraulic_force_n,
        friction_force_n: friction,
        piston_force_n: hydraulic_force_n - friction - upper + lower,
    }
}

/// Time derivative of `[y, ẏ, p_A, p_B]` and the outputs at that instant.
pub fn cylinder_rates(
    cyl: &CylinderParams,
    hpu: &HpuParams,
    state: &CylinderState,
    command: f64,
    x_m: f64,
    v_m_s: f64,
) -> ([f64; 4], CylinderOutputs) {
    let out = cylinder_outputs(cyl, hpu, state, x_m, v_m_s);
    (
        chamber_rates(
            cyl,
            hpu.tank_pressure_pa,
            state,
            command,
            x_m,
            v_m_s,
            out.flow_a_m3_s,
            out.flow_b_m3_s,
        ),
        out,
    )
}

#[allow(clippy::too_many_arguments)] // reason: one chamber balance, all scalars
fn chamber_rates(
    cyl: &CylinderParams,
    tank_pressure_pa: f64,
    state: &CylinderState,
    command: f64,
    x_m: f64,
    v_m_s: f64,
    flow_a_m3_s: f64,
    flow_b_m3_s: f64,
) -> [f64; 4] {
    let area_a = cyl.piston_area_m2();
    let area_b = cyl.annulus_area_m2();
    let volume_a = cyl.dead_volume_a_m3 + area_a * x_m;
    let volume_b = cyl.dead_volume_b_m3 + area_b * (cyl.stroke_m - x_m);
    let mut rates = [
        state.spool.velocity_per_s,
        spool_acceleration(&cyl.valve, &state.spool, command),
        cyl.bulk_modulus_pa / volume_a * (flow_a_m3_s - area_a * v_m_s),
        cyl.bulk_modulus_pa / volume_b * (area_b * v_m_s - flow_b_m3_s),
    ];
    // port reliefs and check valves: their flow leaves (or refills) the chamber
    if let Some(l) = &cyl.valve.limits {
        let (out_a, out_b) = (
            l.outflow_m3_s(tank_pressure_pa, state.chamber_a_pressure_pa),
            l.outflow_m3_s(tank_pressure_pa, state.chamber_b_pressure_pa),
        );
        rates[2] -= cyl.bulk_modulus_pa / volume_a * out_a;
        rates[3] -= cyl.bulk_modulus_pa / volume_b * out_b;
    }
    rates
}

/// The rates of `[y, ẏ, p_A, p_B]` and the valve's supply draw
/// ([`super::valve::supply_draw_m3_s`]): what a hydraulic substep integrates.
/// The piston force is not needed inside a step: the mechanics apply the force
/// of the state at the step's start ([`cylinder_outputs`]).
pub fn chamber_rates_and_draw(
    cyl: &CylinderParams,
    hpu: &HpuParams,
    state: &[f64; 4],
    command: f64,
    x_m: f64,
    v_m_s: f64,
) -> ([f64; 4], [f64; 1]) {
    let s = CylinderState::from_array(*state);
    let opening = metering_opening(&s.spool);
    let (q_a, q_b) = port_flows_m3_s(
        &cyl.valve,
        hpu,
        opening,
        s.chamber_a_pressure_pa,
        s.chamber_b_pressure_pa,
    );
    (
        chamber_rates(cyl, hpu.tank_pressure_pa, &s, command, x_m, v_m_s, q_a, q_b),
        [super::valve::supply_draw_m3_s(opening, q_a, q_b)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydraulics::PortLimits;

    fn main_cylinder() -> CylinderParams {
        CylinderParams::with_geometry(0.28, 0.18, 3.07)
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1e-30)
    }

    /// Chamber A's pressure after `seconds` with the valve closed and the rod
    /// moving at `v` (RK4 at 10 µs on the pressure alone).
    fn closed_valve_pressure(cyl: &CylinderParams, p0: f64, v: f64, seconds: f64) -> f64 {
        let hpu = HpuParams::default();
        let mut s = CylinderState {
            chamber_a_pressure_pa: p0,
            chamber_b_pressure_pa: 50.0e5,
            ..CylinderState::default()
        };
        let dt = 1.0e-5;
        let x = 1.0;
        for _ in 0..(seconds / dt) as usize {
            let rate = |p: f64| {
                let st = CylinderState {
                    chamber_a_pressure_pa: p,
                    ..s
                };
                cylinder_rates(cyl, &hpu, &st, 0.0, x, v).0[2]
            };
            let p = s.chamber_a_pressure_pa;
            let k1 = rate(p);
            let k2 = rate(p + 0.5 * dt * k1);
            let k3 = rate(p + 0.5 * dt * k2);
            let k4 = rate(p + dt * k3);
            s.chamber_a_pressure_pa = p + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        s.chamber_a_pressure_pa
    }

    #[test]
    fn a_relief_holds_a_locked_chamber_at_its_override_pressure() {
        // a closed valve and the rod pushed in at 5 mm/s: A's oil can only leave
        // through the relief, so p settles where k·(p − p_set) = A·|v|
        let mut cyl = main_cylinder();
        let limits = PortLimits::operations();
        cyl.valve.limits = Some(limits);
        let v: f64 = -0.005;
        let expected = limits.relief_pressure_pa
            + cyl.piston_area_m2() * v.abs() / limits.relief_gain_m3_s_per_pa;
        let p = closed_valve_pressure(&cyl, 200.0e5, v, 4.0);
        assert!(close(p, expected, 1e-3), "{p} Pa vs {expected} Pa");
        assert!(
            p < 1.1 * limits.relief_pressure_pa,
            "within the 10 % override"
        );
        // the thesis' circuit (no relief) just keeps compressing
        let p_none = closed_valve_pressure(&main_cylinder(), 200.0e5, v, 4.0);
        assert!(p_none > 1.3 * limits.relief_pressure_pa, "{p_none}");
        // and the other way: pulled out, the check valve refills from tank
        let expected = HpuParams::default().tank_pressure_pa
            - cyl.piston_area_m2() * 0.005 / limits.check_gain_m3_s_per_pa;
        let p = closed_valve_pressure(&cyl, 1.0e5, 0.005, 0.5);
        assert!(close(p, expected, 1e-3), "{p} Pa vs {expected} Pa");
    }

    #[test]
    fn areas_of_the_main_cylinder() {
        let c = main_cylinder();
        assert!(close(c.piston_area_m2(), 0.061_575_216_01, 1e-9));
        assert!(close(c.annulus_area_m2(), 0.036_128_315_51, 1e-9));
    }

    #[test]
    fn friction_hand_values() {
        let f = FrictionParams::default();
        assert_eq!(friction_force_n(&f, 0.0), 0.0);
        // v = 0.1: s = tanh(25) ≈ 1, exp(−0.1/0.02) = e^−5.
        let expected = (10_000.0 * (-5.0f64).exp() + 75.0) * 25f64.tanh() + 150.0;
        assert!(close(friction_force_n(&f, 0.1), expected, 1e-12));
        // Odd in v.
        assert!(close(friction_force_n(&f, -0.1), -expected, 1e-12));
        // v = 0.002: s = tanh(0.5), breakaway hump.
        let s = 0.5f64.tanh();
        let expected = (10_000.0 * (-0.002 * s / 0.02).exp() + 75.0) * s + 3.0;
        assert!(close(friction_force_n(&f, 0.002), expected, 1e-12));
    }

    #[test]
    fn friction_is_finite_where_the_thesis_form_overflows() {
        let f = FrictionParams::default();
        for v in [1.0, 2.0, 5.0, -5.0, 50.0] {
            let force = friction_force_n(&f, v);
            assert!(force.is_finite(), "v = {v}: {force}");
            assert!(close(force, 75.0 * v.signum() + 1500.0 * v, 1e-9));
        }
    }

    #[test]
    fn end_stops_hand_values() {
        let e = EndStopParams::default();
        assert_eq!(end_stop_forces_n(&e, 3.07, 1.0, 0.3), (0.0, 0.0));
        // 1 mm past the top, moving out at 0.01 m/s: 6e6 + 2e5.
        let (u, l) = end_stop_forces_n(&e, 3.07, 3.071, 0.01);
        assert!(close(u, 6.2e6, 1e-9) && l == 0.0);
        // 1 mm below zero, moving in at −0.01 m/s: 6e6 + 2e5.
        let (u, l) = end_stop_forces_n(&e, 3.07, -0.001, -0.01);
        assert!(u == 0.0 && close(l, 6.2e6, 1e-9));
    }

    #[test]
    fn piston_force_and_chamber_rates_hand_values() {
        let c = main_cylinder();
        let hpu = HpuParams::default();
        let s = CylinderState {
            spool: SpoolState::default(),
            chamber_a_pressure_pa: 100.0e5,
            chamber_b_pressure_pa: 20.0e5,
        };
        // Closed valve, x = 1 m, v = 0.05 m/s.
        let (rates, out) = cylinder_rates(&c, &hpu, &s, 0.0, 1.0, 0.05);
        let (rates_substep, draw) = chamber_rates_and_draw(&c, &hpu, &s.to_array(), 0.0, 1.0, 0.05);
        assert_eq!(rates, rates_substep);
        assert_eq!(draw, [0.0], "a closed valve draws nothing");
        let fh = 100.0e5 * c.piston_area_m2() - 20.0e5 * c.annulus_area_m2();
        assert!(close(out.hydraulic_force_n, fh, 1e-12));
        let ff = friction_force_n(&c.friction, 0.05);
        assert!(close(out.piston_force_n, fh - ff, 1e-12));
        assert_eq!((out.flow_a_m3_s, out.flow_b_m3_s), (0.0, 0.0));
        // ṗ_A = β/(V_a0 + A·x)·(0 − A·v), ṗ_B = β/(V_b0 + a·(stroke − x))·(a·v − 0).
        let dpa = 1.2e9 / (0.01 + c.piston_area_m2()) * (-c.piston_area_m2() * 0.05);
        let dpb = 1.2e9 / (0.01 + c.annulus_area_m2() * 2.07) * (c.annulus_area_m2() * 0.05);
        assert!(close(rates[2], dpa, 1e-12) && close(rates[3], dpb, 1e-12));
    }

    #[test]
    fn nothing_becomes_nan_over_the_operating_envelope() {
        let c = main_cylinder();
        let hpu = HpuParams::default();
        let commands = [-1.0, -0.5, -1e-9, 0.0, 1e-9, 0.3, 1.0];
        let speeds = [-5.0, -1.0, -0.01, 0.0, 0.01, 1.0, 5.0];
        let strokes = [-0.01, 0.0, 1.5, 3.07, 3.08];
        let pressures = [0.0, 1.2e5, 250.0e5, 400.0e5];
        for &u in &commands {
            for &v in &speeds {
                for &x in &strokes {
                    for &p in &pressures {
                        let s = CylinderState {
                            spool: SpoolState {
                                position: u,
                                velocity_per_s: 0.0,
                            },
                            chamber_a_pressure_pa: p,
                            chamber_b_pressure_pa: 400.0e5 - p,
                        };
                        let (r, o) = cylinder_rates(&c, &hpu, &s, u, x, v);
                        assert!(
                            r.iter().all(|q| q.is_finite()),
                            "u {u} v {v} x {x} p {p}: {r:?}"
                        );
                        assert!(o.piston_force_n.is_finite() && o.flow_a_m3_s.is_finite());
                    }
                }
            }
        }
    }
}
