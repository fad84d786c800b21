//! The hydraulic slew motor (listing B.6 and the Simulink slew subsystem): a
//! fixed-displacement motor fed by the same valve type, driving the king through
//! the slew gear, with viscous bearing friction at the king.

use super::params::{HpuParams, MotorParams};
use super::valve::{SpoolState, metering_opening, port_flows_m3_s, spool_acceleration};

/// Everything of the slew drive that is integrated in time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotorState {
    /// The valve spool.
    pub spool: SpoolState,
    /// Line A pressure [Pa], never below 0.
    pub line_a_pressure_pa: f64,
    /// Line B pressure [Pa], never below 0.
    pub line_b_pressure_pa: f64,
}

impl MotorState {
    /// The state as `[y, ẏ, p_A, p_B]`.
    pub fn to_array(&self) -> [f64; 4] {
        [
            self.spool.position,
            self.spool.velocity_per_s,
            self.line_a_pressure_pa,
            self.line_b_pressure_pa,
        ]
    }

    /// Rebuilds the state from `[y, ẏ, p_A, p_B]`, applying the 0 Pa floor.
    pub fn from_array(a: [f64; 4]) -> Self {
        Self {
            spool: SpoolState {
                position: a[0],
                velocity_per_s: a[1],
            },
            line_a_pressure_pa: a[2].max(0.0),
            line_b_pressure_pa: a[3].max(0.0),
        }
    }
}

/// Algebraic outputs of the slew drive at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotorOutputs {
    /// Metering opening u [-].
    pub opening: f64,
    /// Flow into line A [m³/s].
    pub flow_a_m3_s: f64,
    /// Flow out of line B [m³/s].
    pub flow_b_m3_s: f64,
    /// Motor shaft torque `(p_A − p_B)·d_m·eta_hm/(2π)` [N·m].
    pub motor_torque_n_m: f64,
    /// Net torque on the king: motor torque through the gear minus bearing friction [N·m].
    pub king_torque_n_m: f64,
}

/// Outputs of the drive for a state and the king's slew rate [rad/s].
pub fn motor_outputs(
    motor: &MotorParams,
    hpu: &HpuParams,
    state: &MotorState,
    king_rate_rad_s: f64,
) -> MotorOutputs {
    let p_a = state.line_a_pressure_pa.max(0.0);
    let p_b = state.line_b_pressure_pa.max(0.0);
    let opening = metering_opening(&state.spool);
    let (flow_a_m3_s, flow_b_m3_s) = port_flows_m3_s(&motor.valve, hpu, opening, p_a, p_b);
    let motor_torque_n_m = (p_a - p_b) * motor.displacement_m3_per_rad() * motor.efficiency_hm;
    let king_torque_n_m =
        motor_torque_n_m * motor.gear_ratio - motor.bearing_damping_n_m_s_per_rad * king_rate_rad_s;
    MotorOutputs {
        opening,
        flow_a_m3_s,
        flow_b_m3_s,
        motor_torque_n_m,
        king_torque_n_m,
    }
}

/// Time derivative of `[y, ẏ, p_A, p_B]` and the outputs, for the king's slew rate.
pub fn motor_rates(
    motor: &MotorParams,
    hpu: &HpuParams,
    state: &MotorState,
    command: f64,
    king_rate_rad_s: f64,
) -> ([f64; 4], MotorOutputs) {
    let out = motor_outputs(motor, hpu, state, king_rate_rad_s);
    let motor_flow_m3_s = motor.displacement_m3_per_rad() * king_rate_rad_s * motor.gear_ratio;
    let stiffness = motor.bulk_modulus_pa / motor.line_volume_m3;
    let mut rates = [
        state.spool.velocity_per_s,
        spool_acceleration(&motor.valve, &state.spool, command),
        stiffness * (out.flow_a_m3_s - motor_flow_m3_s),
        stiffness * (motor_flow_m3_s - out.flow_b_m3_s),
    ];
    // port reliefs and check valves on the lines
    if let Some(l) = &motor.valve.limits {
        rates[2] -= stiffness * l.outflow_m3_s(hpu.tank_pressure_pa, state.line_a_pressure_pa);
        rates[3] -= stiffness * l.outflow_m3_s(hpu.tank_pressure_pa, state.line_b_pressure_pa);
    }
    (rates, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn torque_and_line_rates_hand_values() {
        let m = MotorParams::default();
        let hpu = HpuParams::default();
        let s = MotorState {
            spool: SpoolState::default(),
            line_a_pressure_pa: 150.0e5,
            line_b_pressure_pa: 10.0e5,
        };
        // ω_king = 0.01 rad/s → ω_m = 2 rad/s.
        let (r, o) = motor_rates(&m, &hpu, &s, 0.0, 0.01);
        let t_m = 140.0e5 * 189.0e-6 * 0.9 / (2.0 * PI);
        assert!((o.motor_torque_n_m - t_m).abs() < 1e-9 * t_m);
        assert!((o.king_torque_n_m - (t_m * 200.0 - 5.0e4 * 0.01)).abs() < 1e-6);
        let q_m = 189.0e-6 * 2.0 / (2.0 * PI);
        let k = 1.2e9 / 0.005;
        assert!((r[2] - (-k * q_m)).abs() < 1e-9 * k * q_m);
        assert!((r[3] - k * q_m).abs() < 1e-9 * k * q_m);
    }

    #[test]
    fn motor_never_nan() {
        let m = MotorParams::default();
        let hpu = HpuParams::default();
        for u in [-1.0, -0.2, 0.0, 0.2, 1.0] {
            for w in [-1.0, 0.0, 1.0] {
                let s = MotorState {
                    spool: SpoolState {
                        position: u,
                        velocity_per_s: 0.0,
                    },
                    line_a_pressure_pa: 0.0,
                    line_b_pressure_pa: 300.0e5,
                };
                let (r, o) = motor_rates(&m, &hpu, &s, u, w);
                assert!(r.iter().all(|x| x.is_finite()) && o.king_torque_n_m.is_finite());
            }
        }
    }
}
