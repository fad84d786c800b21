//! The bounds table: every numeric scene key's practical range, one table.

use super::Seg;

/// Practical bounds of every numeric scene key, by key name: (key, lowest,
/// highest, why). A value outside is an error naming the range; a value inside
/// still has to pass the key's own check (> 0, ≥ 0, finite). One table, so no
/// key is forgotten: a key missing here is caught by `every_numeric_key_is_bounded`.
pub const BOUNDS: &[(&str, f64, f64, &str)] = &[
    (
        "rao_ulen_m",
        0.01,
        1.0e4,
        "a RAO table's length scale (WAMIT's ULEN)",
    ),
    (
        "duration_s",
        0.0,
        1.0e6,
        "at most 1e6 s (11.6 days) of simulated time",
    ),
    ("hydraulic_step_s", 1.0e-6, 1.0e-3, "1 µs to 1 ms"),
    ("mechanics_step_s", 1.0e-5, 0.05, "10 µs to 50 ms"),
    ("output_interval_s", 1.0e-4, 3600.0, "0.1 ms to 1 h"),
    ("supply_pressure_pa", 1.0e5, 1.0e8, "1 to 1000 bar"),
    ("tank_pressure_pa", 0.0, 5.0e6, "0 to 50 bar"),
    ("mass_kg", 0.0, 1.0e7, "up to 10 000 t"),
    ("load_force_n", -1.0e9, 1.0e9, "within ±1 GN"),
    ("initial_stroke_m", 0.0, 20.0, "a stroke of at most 20 m"),
    ("initial_velocity_m_s", -10.0, 10.0, "within ±10 m/s"),
    ("bore_m", 0.005, 2.0, "5 mm to 2 m"),
    ("rod_m", 0.002, 2.0, "2 mm to 2 m"),
    ("stroke_m", 0.01, 20.0, "1 cm to 20 m"),
    ("dead_volume_a_m3", 1.0e-6, 10.0, "1 cm³ to 10 m³"),
    ("dead_volume_b_m3", 1.0e-6, 10.0, "1 cm³ to 10 m³"),
    (
        "bulk_modulus_pa",
        1.0e7,
        1.0e10,
        "10 MPa (air-laden oil) to 10 GPa",
    ),
    (
        "displacement_m3_per_rev",
        1.0e-7,
        1.0e-2,
        "0.1 cm³ to 10 L per revolution",
    ),
    ("efficiency_hm", 0.0, 1.0, "(0, 1]"),
    ("line_volume_m3", 1.0e-6, 10.0, "1 cm³ to 10 m³"),
    ("gear_ratio", 1.0, 1.0e4, "1 to 10 000"),
    (
        "bearing_damping_n_m_s_per_rad",
        0.0,
        1.0e9,
        "up to 1e9 N·m·s/rad",
    ),
    ("initial_pressure_a_pa", 0.0, 1.0e8, "0 to 1000 bar"),
    ("initial_pressure_b_pa", 0.0, 1.0e8, "0 to 1000 bar"),
    ("kv_lpm_per_sqrt_bar", 0.0, 1.0e4, "up to 10 000 L/min/√bar"),
    ("crack_pressure_pa", 0.0, 1.0e7, "0 to 100 bar"),
    ("relief_pressure_pa", 1.0e5, 1.0e8, "1 to 1000 bar"),
    ("relief_flow_lpm", 0.1, 1.0e5, "0.1 to 100 000 L/min"),
    (
        "holding_torque_n_m",
        1.0,
        1.0e9,
        "1 N·m to 1 GN·m at the king or drum",
    ),
    (
        "release_command",
        1.0e-4,
        0.5,
        "0.0001 to 0.5 of full command",
    ),
    ("apply_delay_s", 0.0, 10.0, "0 to 10 s"),
    ("check_flow_lpm", 0.1, 1.0e5, "0.1 to 100 000 L/min"),
    (
        "spool_bandwidth_rad_s",
        0.1,
        5.0e3,
        "0.1 to 5000 rad/s (faster than the hydraulic step resolves)",
    ),
    ("spool_damping_ratio", 0.01, 10.0, "0.01 to 10"),
    ("viscous_n_s_per_m", 0.0, 1.0e8, "up to 1e8 N·s/m"),
    ("sign_smoothing_s_per_m", 1.0, 1.0e5, "1 to 1e5 s/m"),
    ("coulomb_n", 0.0, 1.0e7, "up to 10 MN"),
    ("static_n", 0.0, 1.0e7, "up to 10 MN"),
    ("stribeck_velocity_m_s", 1.0e-5, 10.0, "10 µm/s to 10 m/s"),
    ("stiffness_n_per_m", 0.0, 1.0e12, "up to 1e12 N/m"),
    ("damping_n_s_per_m", 0.0, 1.0e10, "up to 1e10 N·s/m"),
    ("value", -1.0, 1.0, "a valve command in [-1, 1]"),
    ("before", -1.0, 1.0, "a valve command in [-1, 1]"),
    ("after", -1.0, 1.0, "a valve command in [-1, 1]"),
    ("y0", -1.0, 1.0, "a valve command in [-1, 1]"),
    ("y1", -1.0, 1.0, "a valve command in [-1, 1]"),
    ("y3", -1.0, 1.0, "a valve command in [-1, 1]"),
    ("time_s", 0.0, 1.0e6, "0 to 1e6 s"),
    ("times_s", 0.0, 1.0e6, "0 to 1e6 s"),
    (
        "points",
        -1.0e6,
        1.0e6,
        "times 0 to 1e6 s, commands in [-1, 1]",
    ),
    (
        "base_in_vessel_m",
        -100.0,
        100.0,
        "on a 90 × 20 m vessel: within ±100 m",
    ),
    (
        "main_pin_m",
        -50.0,
        50.0,
        "within ±50 m of the slew bearing",
    ),
    ("knuckle_pin_x_m", 0.5, 100.0, "0.5 to 100 m along the boom"),
    ("tool_point_x_m", 0.5, 100.0, "0.5 to 100 m along the jib"),
    ("parked_boom_angle_deg", -180.0, 180.0, "within ±180°"),
    ("parked_jib_angle_deg", -180.0, 180.0, "within ±180°"),
    ("initial_main_stroke_m", 0.0, 20.0, "0 to 20 m"),
    ("initial_knuckle_stroke_m", 0.0, 20.0, "0 to 20 m"),
    ("initial_slew_deg", -3600.0, 3600.0, "within ±10 turns"),
    ("com_m", -100.0, 100.0, "within ±100 m of the body's frame"),
    ("inertia_kg_m2", 0.0, 1.0e9, "up to 1e9 kg·m²"),
    ("base_pin_m", -50.0, 50.0, "within ±50 m"),
    ("rod_pin_m", -50.0, 50.0, "within ±50 m"),
    (
        "lateral_offset_m",
        0.0,
        10.0,
        "0 to 10 m from the luffing plane",
    ),
    ("sun_elevation_deg", -90.0, 90.0, "within ±90°"),
    ("sun_azimuth_deg", -360.0, 360.0, "within ±360°"),
    ("eye_m", -1.0e5, 1.0e5, "within 100 km"),
    ("target_m", -1.0e5, 1.0e5, "within 100 km"),
    ("distance_m", 0.0, 1.0e5, "up to 100 km"),
    ("azimuth_deg", -3600.0, 3600.0, "within ±10 turns"),
    (
        "elevation_deg",
        -89.0,
        89.0,
        "within ±89° (straight up or down has no defined view)",
    ),
    ("rate_deg_s", -360.0, 360.0, "within ±360°/s"),
    ("offset_m", -1.0e4, 1.0e4, "within 10 km"),
    ("fov_deg", 1.0, 170.0, "1° to 170°"),
    ("height_m", 0.0, 30.0, "0 to 30 m"),
    ("period_s", 1.0, 40.0, "1 to 40 s"),
    ("phase_deg", -3600.0, 3600.0, "within ±10 turns"),
    ("hs_m", 0.0, 20.0, "0 to 20 m"),
    ("tp_s", 1.0, 40.0, "1 to 40 s"),
    ("gamma", 1.0, 10.0, "1 to 10"),
    ("spreading_s", 0.0, 100.0, "0 (long-crested) to 100"),
    ("direction_deg", -3600.0, 3600.0, "within ±10 turns"),
    ("ramp_s", 0.0, 3600.0, "0 to 1 h"),
    ("heave_period_s", 1.0, 60.0, "1 to 60 s"),
    ("roll_period_s", 1.0, 60.0, "1 to 60 s"),
    ("pitch_period_s", 1.0, 60.0, "1 to 60 s"),
    ("heave_damping", 0.001, 5.0, "0.001 to 5"),
    ("roll_damping", 0.001, 5.0, "0.001 to 5"),
    ("pitch_damping", 0.001, 5.0, "0.001 to 5"),
    ("max_flow_lpm", 1.0, 1.0e5, "1 to 100 000 L/min"),
    ("regulation_band_pa", 1.0e4, 1.0e7, "0.1 to 100 bar"),
    ("supply_volume_m3", 1.0e-4, 10.0, "0.1 L to 10 m³"),
    ("main_relief_pressure_pa", 1.0e5, 1.0e8, "1 to 1000 bar"),
    ("drum_radius_m", 0.05, 5.0, "5 cm to 5 m"),
    ("drum_inertia_kg_m2", 0.1, 1.0e6, "0.1 to 1e6 kg·m²"),
    ("rope_length_m", 0.1, 1000.0, "0.1 to 1000 m"),
    ("min_rope_length_m", 0.1, 1000.0, "0.1 to 1000 m"),
    ("max_rope_length_m", 0.1, 1000.0, "0.1 to 1000 m"),
    (
        "rope_stiffness_n",
        1.0e4,
        1.0e10,
        "EA of 1e4 to 1e10 N (a steel wire rope of 32 mm: 5e7)",
    ),
    ("rope_damping_ratio", 0.0, 2.0, "0 to 2"),
    ("hook_mass_kg", 1.0, 1.0e5, "1 kg to 100 t"),
    ("clearance_m", 0.0, 100.0, "0 to 100 m"),
    ("slack_m", 0.0, 100.0, "0 to 100 m"),
    ("size_m", 0.01, 100.0, "1 cm to 100 m"),
    ("sling_length_m", 0.0, 50.0, "0 to 50 m"),
    ("length_m", 1.0, 500.0, "1 to 500 m"),
    ("beam_m", 1.0, 100.0, "1 to 100 m"),
    ("freeboard_m", 0.1, 30.0, "0.1 to 30 m"),
    ("position_m", -1.0e4, 1.0e4, "within 10 km"),
    ("heading_deg", -3600.0, 3600.0, "within ±10 turns"),
    (
        "path",
        -1.0e6,
        1.0e6,
        "times 0 to 1e6 s, positions within 1000 km",
    ),
    ("path_accel_m_s2", 1.0e-3, 100.0, "1 mm/s² to 100 m/s²"),
    ("position_gain_per_s", 0.0, 100.0, "0 to 100 /s"),
    ("damping_m", 1.0e-6, 10.0, "1 µm to 10 m"),
    ("mru_latency_s", 0.0, 1.0, "0 to 1 s"),
    ("mru_noise_m", 0.0, 1.0, "0 to 1 m"),
    ("mru_noise_deg", 0.0, 5.0, "0 to 5°"),
    ("measure_from_s", 0.0, 1.0e6, "0 to 1e6 s"),
    ("engage_s", 0.0, 1.0e6, "0 to 1e6 s"),
    ("engage_ramp_s", 0.0, 600.0, "0 to 600 s"),
    ("pressure_feedback", 0.0, 100.0, "0 to 100"),
    ("slew_compression_feedforward", 0.0, 1.0, "0 to 1"),
    ("slew_weight_model", 0.0, 1.5, "0 to 1.5"),
    ("pump_flow_share", 0.0, 1.0, "0 to 1"),
    ("rope_gain_per_s", 0.0, 100.0, "0 to 100 /s"),
    ("measure_until_s", 0.0, 1.0e6, "0 to 1e6 s"),
    ("switch_s", 0.0, 1.0e6, "0 to 1e6 s"),
];

/// The bounds of the key a path ends in (its last key segment).
pub fn bounds_of(path: &[Seg]) -> Option<(f64, f64, &'static str)> {
    let key = path.iter().rev().find_map(|s| match s {
        Seg::Key(k) => Some(k.as_str()),
        Seg::Index(_) => None,
    })?;
    BOUNDS
        .iter()
        .find(|(k, ..)| *k == key)
        .map(|&(_, lo, hi, why)| (lo, hi, why))
}

#[cfg(test)]
mod tests {
    use super::BOUNDS;

    #[test]
    fn every_numeric_key_is_bounded() {
        // every f64 key of the schema (scalars, arrays, lists) has a row in BOUNDS
        let schema = include_str!("../schema.rs");
        let mut missing = Vec::new();
        for line in schema.lines().map(str::trim) {
            let Some(rest) = line.strip_prefix("pub ") else {
                continue;
            };
            let Some((name, ty)) = rest.split_once(':') else {
                continue;
            };
            if name.starts_with("fn ") {
                continue;
            }
            if ty.contains("f64") && !BOUNDS.iter().any(|(k, ..)| *k == name.trim()) {
                missing.push(name.trim().to_string());
            }
        }
        assert!(missing.is_empty(), "keys without bounds: {missing:?}");
    }

    #[test]
    fn every_bound_is_a_valid_range() {
        for (k, lo, hi, why) in BOUNDS {
            assert!(lo < hi && lo.is_finite() && hi.is_finite(), "{k}");
            assert!(!why.is_empty(), "{k}");
        }
    }
}
