//! The 4/3 proportional valve: second-order spool dynamics (eq. 2.18–2.26),
//! turbulent orifice flow (eq. 2.15–2.17) and the routing of the metering edges
//! between supply, tank and the two ports.

use super::params::{HpuParams, M3_PER_S_PER_LPM, PA_PER_BAR, ValveParams};

/// Spool state: normalised position (1 = fully open towards A) and its rate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SpoolState {
    /// Normalised spool position y [-].
    pub position: f64,
    /// Spool velocity ẏ [1/s].
    pub velocity_per_s: f64,
}

/// Spool acceleration ÿ = wn²·(u_cmd − y) − 2·zeta·wn·ẏ [1/s²].
pub fn spool_acceleration(valve: &ValveParams, spool: &SpoolState, command: f64) -> f64 {
    let wn = valve.spool_bandwidth_rad_s;
    wn * wn * (command - spool.position)
        - 2.0 * valve.spool_damping_ratio * wn * spool.velocity_per_s
}

/// The metering opening u = clamp(y, −1, 1) used by the flow equations.
pub fn metering_opening(spool: &SpoolState) -> f64 {
    spool.position.clamp(-1.0, 1.0)
}

/// Flow through one metering edge from `inlet_pa` to `outlet_pa` [m³/s]:
/// `Q = kv · u · sign(Δp) · √(|Δp| / 1 bar)` with `Δp = p_in − p_out − p_crack`.
pub fn orifice_flow_m3_s(valve: &ValveParams, opening: f64, inlet_pa: f64, outlet_pa: f64) -> f64 {
    let dp = inlet_pa - outlet_pa - valve.crack_pressure_pa;
    if dp == 0.0 {
        return 0.0;
    }
    let q_lpm = valve.kv_lpm_per_sqrt_bar * opening * dp.signum() * (dp.abs() / PA_PER_BAR).sqrt();
    q_lpm * M3_PER_S_PER_LPM
}

/// Port flows of the 4/3 valve: `(q_a, q_b)` with `q_a` into port A and `q_b`
/// out of port B [m³/s]. No leakage at u = 0. With the P-port check
/// ([`ValveParams::supply_check`]) the supply edge passes no flow back into
/// the supply: a port above the supply pressure is held, not emptied into it.
pub fn port_flows_m3_s(
    valve: &ValveParams,
    hpu: &HpuParams,
    opening: f64,
    port_a_pa: f64,
    port_b_pa: f64,
) -> (f64, f64) {
    // the supply edge's flow, into the port (u > 0) or out of it (u < 0)
    let checked = |q: f64, into_port: bool| match (valve.supply_check, into_port) {
        (false, _) => q,
        (true, true) => q.max(0.0),
        (true, false) => q.min(0.0),
    };
    if opening > 0.0 {
        (
            checked(
                orifice_flow_m3_s(valve, opening, hpu.supply_pressure_pa, port_a_pa),
                true,
            ),
            orifice_flow_m3_s(valve, opening, port_b_pa, hpu.tank_pressure_pa),
        )
    } else if opening < 0.0 {
        (
            orifice_flow_m3_s(valve, opening, port_a_pa, hpu.tank_pressure_pa),
            checked(
                orifice_flow_m3_s(valve, opening, hpu.supply_pressure_pa, port_b_pa),
                false,
            ),
        )
    } else {
        (0.0, 0.0)
    }
}

/// Flow a valve draws from the supply line: through the P→A edge when
/// opened towards A, through P→B when opened towards B [m³/s] (negative when a
/// port above supply pressure pushes oil back into the line).
pub fn supply_draw_m3_s(opening: f64, q_a: f64, q_b: f64) -> f64 {
    if opening > 0.0 {
        q_a
    } else if opening < 0.0 {
        -q_b
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1e-30)
    }

    #[test]
    fn orifice_gives_catalogue_flow_at_seven_bar() {
        // 10 L/min at 7 bar, fully open.
        let v = ValveParams::default();
        let q = orifice_flow_m3_s(&v, 1.0, 8.0e5, 1.0e5);
        assert!(close(q, 10.0 / 60_000.0, 1e-12), "q = {q}");
    }

    #[test]
    fn orifice_hand_value_and_reverse_flow() {
        // kv = 10/√7, u = 0.5, Δp = 100 bar: Q = 10/√7·0.5·10 L/min = 18.898 L/min.
        let v = ValveParams::default();
        let expected = 10.0 / 7f64.sqrt() * 0.5 * 10.0 / 60_000.0;
        let q = orifice_flow_m3_s(&v, 0.5, 101.0e5, 1.0e5);
        assert!(close(q, expected, 1e-12));
        // Reversed pressures reverse the flow.
        let q_rev = orifice_flow_m3_s(&v, 0.5, 1.0e5, 101.0e5);
        assert!(close(q_rev, -expected, 1e-12));
        assert_eq!(orifice_flow_m3_s(&v, 1.0, 5.0e5, 5.0e5), 0.0);
    }

    #[test]
    fn cracking_pressure_shifts_the_pressure_drop() {
        let v = ValveParams {
            crack_pressure_pa: 2.0e5,
            ..ValveParams::default()
        };
        // Δp = 9 − 0 − 2 = 7 bar → 10 L/min.
        let q = orifice_flow_m3_s(&v, 1.0, 9.0e5, 0.0);
        assert!(close(q, 10.0 / 60_000.0, 1e-12));
    }

    #[test]
    fn routing_follows_the_spool_sign() {
        let v = ValveParams::default();
        let hpu = HpuParams::default();
        let (pa, pb) = (100.0e5, 50.0e5);
        let (qa, qb) = port_flows_m3_s(&v, &hpu, 0.5, pa, pb);
        assert!(close(qa, orifice_flow_m3_s(&v, 0.5, 250.0e5, pa), 1e-15) && qa > 0.0);
        assert!(close(qb, orifice_flow_m3_s(&v, 0.5, pb, 1.2e5), 1e-15) && qb > 0.0);
        let (qa, qb) = port_flows_m3_s(&v, &hpu, -0.5, pa, pb);
        assert!(qa < 0.0 && qb < 0.0, "both negative for u < 0: {qa} {qb}");
        assert!(close(qa, orifice_flow_m3_s(&v, -0.5, pa, 1.2e5), 1e-15));
        assert!(close(qb, orifice_flow_m3_s(&v, -0.5, 250.0e5, pb), 1e-15));
        assert_eq!(port_flows_m3_s(&v, &hpu, 0.0, pa, pb), (0.0, 0.0));
    }

    #[test]
    fn the_supply_check_holds_a_port_above_the_supply() {
        let hpu = HpuParams::default();
        let plain = ValveParams::default();
        let checked = ValveParams {
            supply_check: true,
            ..plain
        };
        // port A at 280 bar, above the 250 bar supply, the spool open towards A:
        // the plain valve empties A into the supply, the checked one holds it
        let (qa, _) = port_flows_m3_s(&plain, &hpu, 0.5, 280.0e5, 10.0e5);
        assert!(close(qa, orifice_flow_m3_s(&plain, 0.5, 250.0e5, 280.0e5), 1e-15) && qa < 0.0);
        assert_eq!(port_flows_m3_s(&checked, &hpu, 0.5, 280.0e5, 10.0e5).0, 0.0);
        // the same for B with the spool open towards B (q_b > 0 is out of B)
        let (_, qb) = port_flows_m3_s(&plain, &hpu, -0.5, 10.0e5, 280.0e5);
        assert!(qb > 0.0);
        assert_eq!(
            port_flows_m3_s(&checked, &hpu, -0.5, 10.0e5, 280.0e5).1,
            0.0
        );
        // below the supply the check is open: the same flows as the plain valve,
        // and the tank edges are never checked
        for (u, pa, pb) in [(0.5, 100.0e5, 300.0e5), (-0.5, 300.0e5, 100.0e5)] {
            assert_eq!(
                port_flows_m3_s(&checked, &hpu, u, pa, pb),
                port_flows_m3_s(&plain, &hpu, u, pa, pb)
            );
        }
    }

    #[test]
    fn spool_acceleration_hand_value() {
        // wn = 30, zeta = 0.8: ÿ = 900·(1 − 0.2) − 48·0.5 = 720 − 24 = 696.
        let v = ValveParams::default();
        let s = SpoolState {
            position: 0.2,
            velocity_per_s: 0.5,
        };
        assert!(close(spool_acceleration(&v, &s, 1.0), 696.0, 1e-12));
        let over = SpoolState {
            position: 1.3,
            velocity_per_s: 0.0,
        };
        assert_eq!(metering_opening(&over), 1.0);
    }
}
