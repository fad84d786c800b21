//! Scene → model: applies the documented defaults, checks every value and
//! reports each problem at its place in the file. The only builder of a Model.

use super::schema::{
    ActuatorKindSpec, ActuatorSpec, BodySpec, BrakeSpec, CommandSpec, CraneSpec, IntegratorSpec,
    PairSpec, ProgramSpec, SceneFile,
};
use super::schema::{CameraKindSpec, FollowTargetSpec, HpuModelSpec, LoadStartSpec, SeaKindSpec};
use super::{Diagnostic, Locator, Seg};
use crate::command::{CommandProgram, ValveCommand};
use crate::hydraulics::{
    ActuatorParams, CylinderParams, EndStopParams, FrictionParams, HpuParams, Integrator,
    MotorParams, PortLimits, PumpParams, ValveParams,
};
use crate::key_path;
use crate::mechanics::geometry;
use crate::model::FollowTarget;
use crate::model::signals;
use crate::model::{
    ActuatorModel, BenchModel, BodyModel, BrakeModel, CRANE_DRIVES, CameraKind, CameraModel,
    CraneModel, DeckModel, DriveModel, LoadModel, LoadStart, Mechanism, Model, Pair, PayloadModel,
    Plant, RenderModel, RopeModel, SolverModel, WinchModel,
};

/// The most hydraulic steps per mechanics step.
pub const MAX_SUBSTEPS: u32 = 1000;

/// The most points a command table may have.
pub const MAX_TABLE_POINTS: usize = 100_000;

/// Collects diagnostics while reading values.
struct Checker<'l, 'a> {
    loc: &'l Locator<'a>,
    diags: Vec<Diagnostic>,
}

/// Practical bounds of every numeric scene key, by key name: (key, lowest,
/// highest, why). A value outside is an error naming the range; a value inside
/// still has to pass the key's own check (> 0, ≥ 0, finite). One table, so no
/// key is forgotten: a key missing here is caught by `every_numeric_key_is_bounded`.
pub const BOUNDS: &[(&str, f64, f64, &str)] = &[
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
    ("pressure_feedback", 0.0, 100.0, "0 to 100"),
    ("slew_compression_feedforward", 0.0, 1.0, "0 to 1"),
    ("slew_weight_model", 0.0, 1.5, "0 to 1.5"),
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

impl Checker<'_, '_> {
    fn error(&mut self, path: Vec<Seg>, message: impl Into<String>) {
        self.diags.push(self.loc.diagnostic(&path, message));
    }

    /// Checks `v` with `ok` and the key's bounds. A value that fails is
    /// reported and replaced by a safe stand-in (the default when it is valid,
    /// else the lowest bound), so nothing is ever built from an invalid value.
    fn checked(
        &mut self,
        path: Vec<Seg>,
        v: f64,
        default: f64,
        ok: fn(f64) -> bool,
        what: &str,
    ) -> f64 {
        let bounds = bounds_of(&path);
        let in_bounds = |x: f64| bounds.is_none_or(|(lo, hi, _)| (lo..=hi).contains(&x));
        let stand_in = if ok(default) && in_bounds(default) {
            default
        } else {
            bounds.map_or(1.0, |(lo, hi, _)| if ok(lo) { lo } else { hi })
        };
        if !ok(v) {
            self.error(path, format!("must be {what}, got {v}"));
            return stand_in;
        }
        if let Some((lo, hi, why)) = bounds
            && !(lo..=hi).contains(&v)
        {
            self.error(path, format!("{v} is out of range: {why}"));
            return stand_in;
        }
        v
    }

    /// A finite value > 0 within the key's bounds.
    fn positive(&mut self, path: Vec<Seg>, value: Option<f64>, default: f64) -> f64 {
        let v = value.unwrap_or(default);
        self.checked(
            path,
            v,
            default,
            |v| v.is_finite() && v > 0.0,
            "a finite number > 0",
        )
    }

    /// A finite value ≥ 0 within the key's bounds.
    fn non_negative(&mut self, path: Vec<Seg>, value: Option<f64>, default: f64) -> f64 {
        let v = value.unwrap_or(default);
        self.checked(
            path,
            v,
            default,
            |v| v.is_finite() && v >= 0.0,
            "a finite number ≥ 0",
        )
    }

    /// A finite value within the key's bounds.
    fn finite(&mut self, path: Vec<Seg>, value: Option<f64>, default: f64) -> f64 {
        let v = value.unwrap_or(default);
        self.checked(path, v, default, f64::is_finite, "a finite number")
    }

    /// A required value.
    fn required(&mut self, path: Vec<Seg>, value: Option<f64>, what: &str) -> Option<f64> {
        if value.is_none() {
            self.error(path, format!("missing: {what}"));
        }
        value
    }

    /// A valve command in [−1, 1] (0 stands in for an invalid one).
    fn command_value(&mut self, path: Vec<Seg>, value: f64) -> f64 {
        if !(value.is_finite() && (-1.0..=1.0).contains(&value)) {
            self.error(
                path,
                format!("valve command must be a finite number in [-1, 1], got {value}"),
            );
            return 0.0;
        }
        value
    }

    /// `b / a` must be a whole number ≥ 1; returns it.
    fn ratio(&mut self, path: Vec<Seg>, big: f64, small: f64, what: &str) -> u64 {
        if !(big.is_finite() && small.is_finite() && big > 0.0 && small > 0.0) {
            return 1;
        }
        let r = big / small;
        let n = r.round();
        if n < 1.0 || (r - n).abs() > 1e-9 * n {
            self.error(
                path,
                format!("{what} ({big} s / {small} s = {r}) must be a whole number ≥ 1"),
            );
            return 1;
        }
        n as u64
    }
}

/// Compiles a parsed scene; every problem found is returned, in file order.
pub fn compile(file: &SceneFile, loc: &Locator<'_>) -> Result<Model, Vec<Diagnostic>> {
    let mut c = Checker {
        loc,
        diags: Vec::new(),
    };

    let duration_s = c.positive(
        key_path!["scene", "duration_s"],
        Some(file.scene.duration_s),
        0.0,
    );

    // solver
    let s = &file.solver;
    let hydraulic_step_s = c.positive(
        key_path!["solver", "hydraulic_step_s"],
        s.hydraulic_step_s,
        1.0e-4,
    );
    let mechanics_step_s = c.positive(
        key_path!["solver", "mechanics_step_s"],
        s.mechanics_step_s,
        1.0e-3,
    );
    let output_interval_s = c.positive(
        key_path!["solver", "output_interval_s"],
        s.output_interval_s,
        0.01,
    );
    let substeps = c.ratio(
        key_path!["solver", "mechanics_step_s"],
        mechanics_step_s,
        hydraulic_step_s,
        "mechanics step / hydraulic step",
    );
    let hydraulic_steps_per_output = c.ratio(
        key_path!["solver", "output_interval_s"],
        output_interval_s,
        hydraulic_step_s,
        "output interval / hydraulic step",
    );
    let mechanics_steps_per_output = if file.crane.is_some() {
        c.ratio(
            key_path!["solver", "output_interval_s"],
            output_interval_s,
            mechanics_step_s,
            "output interval / mechanics step",
        )
    } else {
        1
    };
    let substeps = u32::try_from(substeps).unwrap_or_else(|_| {
        c.error(
            key_path!["solver", "mechanics_step_s"],
            "too many hydraulic steps per mechanics step",
        );
        1
    });
    let integrator = match s.integrator {
        Some(IntegratorSpec::Euler) => Integrator::Euler,
        Some(IntegratorSpec::Rk4) | None => Integrator::Rk4,
    };
    if substeps > MAX_SUBSTEPS {
        c.error(
            key_path!["solver", "hydraulic_step_s"],
            format!(
                "{substeps} hydraulic steps per mechanics step; at most {MAX_SUBSTEPS} (a finer hydraulic step than the error budget needs only costs time)"
            ),
        );
    }
    if file.scene.name.trim().is_empty() {
        c.error(key_path!["scene", "name"], "the scene needs a name");
    }
    if file.crane.is_some() && mechanics_step_s > crate::model::MECHANICS_STEP_WARN_S {
        tracing::warn!(
            "mechanics step {} ms is above 2 ms: the coupled crane is within ~1 mm of stroke of the converged solution up to 5 ms, ~3 mm at 10 ms, and diverges at about 25 ms",
            mechanics_step_s * 1e3
        );
    }

    // hpu
    let mut hpu = HpuParams {
        supply_pressure_pa: c.positive(
            key_path!["hpu", "supply_pressure_pa"],
            file.hpu.supply_pressure_pa,
            HpuParams::default().supply_pressure_pa,
        ),
        tank_pressure_pa: c.non_negative(
            key_path!["hpu", "tank_pressure_pa"],
            file.hpu.tank_pressure_pa,
            HpuParams::default().tank_pressure_pa,
        ),
        pump: None,
    };
    hpu.pump = pump(&mut c, file, hpu.supply_pressure_pa);
    if hpu.tank_pressure_pa >= hpu.supply_pressure_pa {
        c.error(
            key_path!["hpu", "tank_pressure_pa"],
            format!(
                "tank pressure {} Pa must be below supply pressure {} Pa",
                hpu.tank_pressure_pa, hpu.supply_pressure_pa
            ),
        );
    }

    // actuators
    if file.actuators.is_empty() && file.crane.is_none() {
        c.error(
            key_path!["actuators"],
            "a scene needs at least one [actuators.NAME] table",
        );
    }
    let mut actuators = Vec::with_capacity(file.actuators.len());
    if file.crane.is_some() {
        for name in file.actuators.keys() {
            if !CRANE_DRIVES.iter().any(|r| r.name == name.as_str()) {
                let names: Vec<String> = CRANE_DRIVES
                    .iter()
                    .map(|r| format!("`{}`", r.name))
                    .collect();
                c.error(
                    key_path!["actuators", name.as_str()],
                    format!(
                        "a crane scene's actuators are {}, not `{name}`",
                        names.join(", ")
                    ),
                );
            }
        }
        let absent = ActuatorSpec::default();
        if file.winch.is_none() && file.actuators.contains_key("winch") {
            c.error(
                key_path!["actuators", "winch"],
                "the `winch` actuator needs a [winch] table (drum, rope and hook)",
            );
        }
        for role in CRANE_DRIVES
            .iter()
            .filter(|r| !r.optional || file.winch.is_some())
        {
            let name = role.name;
            let spec = file.actuators.get(name).unwrap_or(&absent);
            if let Some(a) = actuator(&mut c, name, spec, crane_role(name), hpu.supply_pressure_pa)
            {
                actuators.push(a);
            }
        }
    }
    for (name, spec) in file.actuators.iter().filter(|_| file.crane.is_none()) {
        if !valid_name(name) {
            c.error(
                key_path!["actuators", name.as_str()],
                format!("actuator name `{name}` must be lower-case letters, digits and `_`, starting with a letter"),
            );
        }
        if let Some(a) = actuator(&mut c, name, spec, None, hpu.supply_pressure_pa) {
            actuators.push(a);
        }
    }

    // plant
    let plant = match (&file.bench, &file.crane) {
        (Some(_), Some(_)) => {
            c.error(
                key_path!["crane"],
                "a scene has either [bench] or [crane], not both",
            );
            None
        }
        (None, None) => {
            c.error(
                key_path!["scene"],
                "a scene needs a [bench] or a [crane] table",
            );
            None
        }
        (Some(b), None) => {
            let index = actuators.iter().position(|a| a.name == b.actuator);
            match index {
                None => {
                    c.error(
                        key_path!["bench", "actuator"],
                        format!("no actuator named `{}` in [actuators]", b.actuator),
                    );
                    None
                }
                Some(i) => {
                    if !matches!(actuators[i].params, ActuatorParams::Cylinder(_)) {
                        c.error(
                            key_path!["bench", "actuator"],
                            "the bench drives a cylinder, not a motor",
                        );
                    }
                    if actuators.len() > 1 {
                        c.error(
                            key_path!["actuators"],
                            "a bench scene has exactly one actuator",
                        );
                    }
                    Some(Plant::Bench(BenchModel {
                        actuator: i,
                        mass_kg: c.positive(key_path!["bench", "mass_kg"], Some(b.mass_kg), 0.0),
                        load_force_n: c.finite(
                            key_path!["bench", "load_force_n"],
                            Some(b.load_force_n),
                            0.0,
                        ),
                        initial_stroke_m: {
                            let x = c.non_negative(
                                key_path!["bench", "initial_stroke_m"],
                                b.initial_stroke_m,
                                0.0,
                            );
                            if let ActuatorParams::Cylinder(cyl) = &actuators[i].params
                                && x > cyl.stroke_m
                            {
                                c.error(
                                    key_path!["bench", "initial_stroke_m"],
                                    format!(
                                        "{x} m is beyond the cylinder's stroke of {} m",
                                        cyl.stroke_m
                                    ),
                                );
                            }
                            x
                        },
                        initial_velocity_m_s: c.finite(
                            key_path!["bench", "initial_velocity_m_s"],
                            b.initial_velocity_m_s,
                            0.0,
                        ),
                    }))
                }
            }
        }
        (None, Some(spec)) => crane(&mut c, spec, &actuators).map(|m| Plant::Crane(Box::new(m))),
    };

    let render = render(&mut c, file);
    let mut sea = sea(&mut c, file);
    let hoist = load(&mut c, file);
    let control = control(&mut c, file, sea.ramp_s);
    let supply = supply_vessel(&mut c, file);
    let mut plant = plant;
    if let Some(Plant::Crane(crane)) = plant.as_mut() {
        crane.load = hoist;
        if let Some((deck, response, placement)) = supply {
            crane.supply_deck = Some(deck);
            sea = sea.with_supply(response, placement);
        }
    } else if file.winch.is_some() || file.supply_vessel.is_some() {
        c.error(
            key_path!["scene"],
            "[winch] and [supply_vessel] need a crane scene",
        );
    }

    c.diags.sort_by_key(|d| (d.line, d.column));
    match plant {
        Some(plant) if c.diags.is_empty() => Ok(Model {
            signals: {
                let columns = |a: &ActuatorModel, kind| signals::DriveColumns {
                    name: a.name.clone(),
                    kind,
                    brake: a.brake.is_some(),
                    stroke_m: match &a.params {
                        ActuatorParams::Cylinder(c) => Some(c.stroke_m),
                        ActuatorParams::Motor(_) => None,
                    },
                    relief: a.params.limits().is_some(),
                };
                match &plant {
                    Plant::Bench(b) => signals::bench_table(&columns(
                        &actuators[b.actuator],
                        signals::DriveKind::Cylinder,
                    )),
                    Plant::Crane(crane) => signals::crane_table(
                        &crane
                            .drives
                            .iter()
                            .map(|d| {
                                columns(
                                    &actuators[d.actuator],
                                    match d.mechanism {
                                        Mechanism::Cylinders(_) => signals::DriveKind::Cylinder,
                                        Mechanism::Slew => signals::DriveKind::Slew,
                                        Mechanism::Winch => signals::DriveKind::Winch,
                                    },
                                )
                            })
                            .collect::<Vec<_>>(),
                        signals::TableExtras {
                            pump: hpu.pump.is_some(),
                            load: crane.load.is_some(),
                            control: control.is_some(),
                        },
                    ),
                }
            },
            name: file.scene.name.clone(),
            description: file.scene.description.clone(),
            duration_s,
            solver: SolverModel {
                hydraulic_step_s,
                mechanics_step_s,
                output_interval_s,
                substeps,
                hydraulic_steps_per_output,
                mechanics_steps_per_output,
                integrator,
            },
            hpu,
            actuators,
            plant,
            render,
            sea,
            control,
        }),
        _ => Err(c.diags),
    }
}

fn valid_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|ch| ch.is_ascii_lowercase())
        && chars.all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_')
}

/// Defaults an actuator takes from its role in a crane scene.
#[derive(Clone, Copy)]
struct RoleDefaults {
    kind: ActuatorKindSpec,
    /// bore, rod, stroke [m] (cylinders).
    geometry: Option<(f64, f64, f64)>,
    /// Motor defaults (motors).
    motor: Option<MotorParams>,
    count: u32,
}

fn crane_role(name: &str) -> Option<RoleDefaults> {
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

fn actuator(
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
        initial_pressure_a_pa: c.non_negative(
            p("initial_pressure_a_pa"),
            a.initial_pressure_a_pa,
            0.0,
        ),
        initial_pressure_b_pa: c.non_negative(
            p("initial_pressure_b_pa"),
            a.initial_pressure_b_pa,
            0.0,
        ),
    })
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

fn body(
    c: &mut Checker<'_, '_>,
    key: &str,
    spec: &Option<BodySpec>,
    default: BodyModel,
) -> BodyModel {
    let Some(b) = spec else { return default };
    let path = |k: &str| key_path!["crane", key, k];
    let mut com_m = b.com_m.unwrap_or(default.com_m);
    for (i, v) in com_m.iter_mut().enumerate() {
        *v = c.finite(key_path!["crane", key, "com_m", i], Some(*v), 0.0);
    }
    let mut inertia_kg_m2 = b.inertia_kg_m2.unwrap_or(default.inertia_kg_m2);
    for (i, v) in inertia_kg_m2.iter_mut().enumerate() {
        *v = c.positive(key_path!["crane", key, "inertia_kg_m2", i], Some(*v), 0.0);
    }
    let [a, b_, c_] = inertia_kg_m2;
    if a + b_ < c_ || a + c_ < b_ || b_ + c_ < a {
        c.error(path("inertia_kg_m2"), "principal inertias must satisfy the triangle inequality (each ≤ the sum of the others)");
    }
    BodyModel {
        mass_kg: c.positive(path("mass_kg"), b.mass_kg, default.mass_kg),
        com_m,
        inertia_kg_m2,
    }
}

fn pair(
    c: &mut Checker<'_, '_>,
    key: &str,
    spec: &Option<PairSpec>,
    default: &mut crate::model::CylinderPairModel,
) {
    let Some(p) = spec else { return };
    let check2 = |c: &mut Checker<'_, '_>, k: &str, v: Option<[f64; 2]>, d: [f64; 2]| -> [f64; 2] {
        let mut v = v.unwrap_or(d);
        for (i, x) in v.iter_mut().enumerate() {
            *x = c.finite(key_path!["crane", key, k, i], Some(*x), 0.0);
        }
        v
    };
    default.base_pin_m = check2(c, "base_pin_m", p.base_pin_m, default.base_pin_m);
    default.rod_pin_m = check2(c, "rod_pin_m", p.rod_pin_m, default.rod_pin_m);
    default.lateral_offset_m = c.non_negative(
        key_path!["crane", key, "lateral_offset_m"],
        p.lateral_offset_m,
        default.lateral_offset_m,
    );
}

fn crane(
    c: &mut Checker<'_, '_>,
    s: &CraneSpec,
    actuators: &[ActuatorModel],
) -> Option<CraneModel> {
    let mut m = geometry::reference_crane();
    let k = |key: &str| key_path!["crane", key];
    if let Some(v) = s.base_in_vessel_m {
        for (i, x) in v.iter().enumerate() {
            m.base_in_vessel_m[i] =
                c.finite(key_path!["crane", "base_in_vessel_m", i], Some(*x), 0.0);
        }
    }
    if let Some(v) = s.main_pin_m {
        for (i, x) in v.iter().enumerate() {
            m.main_pin_m[i] = c.finite(key_path!["crane", "main_pin_m", i], Some(*x), 0.0);
        }
    }
    m.knuckle_pin_x_m = c.positive(k("knuckle_pin_x_m"), s.knuckle_pin_x_m, m.knuckle_pin_x_m);
    m.tool_point_x_m = c.positive(k("tool_point_x_m"), s.tool_point_x_m, m.tool_point_x_m);
    m.parked_boom_angle_rad = c
        .finite(
            k("parked_boom_angle_deg"),
            s.parked_boom_angle_deg,
            m.parked_boom_angle_rad.to_degrees(),
        )
        .to_radians();
    m.parked_jib_angle_rad = c
        .finite(
            k("parked_jib_angle_deg"),
            s.parked_jib_angle_deg,
            m.parked_jib_angle_rad.to_degrees(),
        )
        .to_radians();
    m.initial_slew_rad = c
        .finite(k("initial_slew_deg"), s.initial_slew_deg, 0.0)
        .to_radians();
    m.solver_iterations = s
        .solver_iterations
        .map_or(m.solver_iterations, |n| n as usize);
    if m.solver_iterations == 0 || m.solver_iterations > 1000 {
        c.error(
            k("solver_iterations"),
            "solver_iterations must be in 1..=1000",
        );
    }
    m.king = body(c, "king", &s.king, m.king);
    m.boom = body(c, "boom", &s.boom, m.boom);
    m.jib = body(c, "jib", &s.jib, m.jib);
    pair(
        c,
        "main_cylinders",
        &s.main_cylinders,
        &mut m.main_cylinders,
    );
    pair(
        c,
        "knuckle_cylinders",
        &s.knuckle_cylinders,
        &mut m.knuckle_cylinders,
    );
    geometry::update_closed_lengths(&mut m);

    let mut drives = Vec::with_capacity(CRANE_DRIVES.len());
    for role in CRANE_DRIVES {
        let Some(actuator) = actuators.iter().position(|a| a.name == role.name) else {
            if role.optional {
                continue;
            }
            return None;
        };
        drives.push(DriveModel {
            name: role.name.to_string(),
            actuator,
            mechanism: role.mechanism,
            count: actuators[actuator].count,
            brake: actuators[actuator].brake,
        });
    }
    m.drives = drives;
    let index_of = |p: Pair| {
        m.drive(Mechanism::Cylinders(p))
            .map(|d| d.actuator)
            .unwrap_or_default()
    };
    let (main, knuckle) = (index_of(Pair::Main), index_of(Pair::Knuckle));
    let stroke_of = |i: usize| match &actuators[i].params {
        ActuatorParams::Cylinder(cyl) => cyl.stroke_m,
        ActuatorParams::Motor(_) => 0.0,
    };
    m.initial_main_stroke_m =
        c.non_negative(k("initial_main_stroke_m"), s.initial_main_stroke_m, 0.0);
    m.initial_knuckle_stroke_m = c.non_negative(
        k("initial_knuckle_stroke_m"),
        s.initial_knuckle_stroke_m,
        0.0,
    );
    if m.initial_main_stroke_m > stroke_of(main) {
        c.error(
            k("initial_main_stroke_m"),
            format!("beyond the main stroke of {} m", stroke_of(main)),
        );
    }
    if m.initial_knuckle_stroke_m > stroke_of(knuckle) {
        c.error(
            k("initial_knuckle_stroke_m"),
            format!("beyond the knuckle stroke of {} m", stroke_of(knuckle)),
        );
    }
    for (pair, key, actuator) in [
        (Pair::Main, "main_cylinders", main),
        (Pair::Knuckle, "knuckle_cylinders", knuckle),
    ] {
        if let Err(why) = geometry::check_mechanism(&m, pair, stroke_of(actuator)) {
            c.error(key_path!["crane", key], why);
        }
    }
    if geometry::boom_angle_for_stroke(&m, m.initial_main_stroke_m).is_none() {
        c.error(
            k("initial_main_stroke_m"),
            "the main cylinder pins cannot reach this stroke",
        );
    }
    if geometry::jib_angle_for_stroke(&m, m.initial_knuckle_stroke_m).is_none() {
        c.error(
            k("initial_knuckle_stroke_m"),
            "the knuckle cylinder pins cannot reach this stroke",
        );
    }
    Some(m)
}

/// `[hpu] model = "pump"` and its keys (which an ideal HPU refuses).
fn pump(c: &mut Checker<'_, '_>, file: &SceneFile, p_comp: f64) -> Option<PumpParams> {
    let h = &file.hpu;
    let hp = |k: &str| key_path!["hpu", k];
    let keys = [
        ("max_flow_lpm", h.max_flow_lpm.is_some()),
        ("regulation_band_pa", h.regulation_band_pa.is_some()),
        ("supply_volume_m3", h.supply_volume_m3.is_some()),
        (
            "main_relief_pressure_pa",
            h.main_relief_pressure_pa.is_some(),
        ),
    ];
    if h.model != Some(HpuModelSpec::Pump) {
        for (k, present) in keys {
            if present {
                c.error(hp(k), format!("`{k}` needs model = \"pump\""));
            }
        }
        return None;
    }
    let d = PumpParams::operations(p_comp);
    let max_lpm = c.positive(hp("max_flow_lpm"), h.max_flow_lpm, 1500.0);
    let relief_pa = c.positive(
        hp("main_relief_pressure_pa"),
        h.main_relief_pressure_pa,
        d.relief.relief_pressure_pa,
    );
    if relief_pa <= p_comp {
        c.error(
            hp("main_relief_pressure_pa"),
            format!(
                "the main relief ({relief_pa} Pa) must be set above the compensator ({p_comp} Pa)"
            ),
        );
    }
    Some(PumpParams {
        max_flow_m3_s: max_lpm / 60_000.0,
        regulation_band_pa: c.positive(
            hp("regulation_band_pa"),
            h.regulation_band_pa,
            d.regulation_band_pa,
        ),
        supply_volume_m3: c.positive(
            hp("supply_volume_m3"),
            h.supply_volume_m3,
            d.supply_volume_m3,
        ),
        bulk_modulus_pa: d.bulk_modulus_pa,
        relief: PortLimits::new(relief_pa, max_lpm, 0.0),
    })
}

/// `[control]`.
fn control(
    c: &mut Checker<'_, '_>,
    file: &SceneFile,
    ramp_s: f64,
) -> Option<crate::control::ControlModel> {
    use super::schema::{ControlModeSpec, FrameSpec, VerticalSpec};
    use crate::control::{ControlModel, Frame, Mode, Vertical, Waypoint};
    let s = file.control.as_ref()?;
    let cp = |k: &str| key_path!["control", k];
    if file.crane.is_none() {
        c.error(key_path!["control"], "[control] needs a crane scene");
    }
    let mode = match s.mode {
        ControlModeSpec::Off => Mode::Off,
        ControlModeSpec::Hold => Mode::Hold,
        ControlModeSpec::Compensate => Mode::Compensate,
    };
    let of = |f: FrameSpec| match f {
        FrameSpec::Vessel => Frame::Vessel,
        FrameSpec::World => Frame::World,
        FrameSpec::SupplyDeck => Frame::SupplyDeck,
        FrameSpec::SupplyHeave => Frame::SupplyHeave,
    };
    let frame = match (s.frame, mode) {
        (Some(f), _) => of(f),
        (None, Mode::Compensate) => Frame::World,
        (None, _) => Frame::Vessel,
    };
    if mode == Mode::Hold && frame != Frame::Vessel {
        c.error(
            cp("frame"),
            "hold keeps the tool point in the vessel frame; use mode = \"compensate\" for the world or the supply deck",
        );
    }
    let needs_supply = |f: Frame| matches!(f, Frame::SupplyDeck | Frame::SupplyHeave);
    if needs_supply(frame) && file.supply_vessel.is_none() {
        c.error(
            cp("frame"),
            "frame = \"supply_deck\" or \"supply_heave\" needs a [supply_vessel]",
        );
    }
    let switch = match (s.switch_s, s.switch_frame) {
        (None, None) => None,
        (Some(_), None) => {
            c.error(
                cp("switch_s"),
                "switch_s needs switch_frame (the frame from then on)",
            );
            None
        }
        (None, Some(_)) => {
            c.error(cp("switch_frame"), "switch_frame needs switch_s (when)");
            None
        }
        (Some(t), Some(f)) => {
            let f = of(f);
            if mode != Mode::Compensate || f == Frame::Vessel {
                c.error(
                    cp("switch_frame"),
                    "a frame switch is for mode = \"compensate\", to the world, the supply deck or its heave",
                );
            }
            if needs_supply(f) && file.supply_vessel.is_none() {
                c.error(cp("switch_frame"), "this frame needs a [supply_vessel]");
            }
            Some(crate::control::FrameSwitch {
                t_s: c.non_negative(cp("switch_s"), Some(t), 0.0),
                frame: f,
            })
        }
    };
    let vertical = match s.vertical {
        None | Some(VerticalSpec::Arms) => Vertical::Arms,
        Some(VerticalSpec::Winch) => {
            if file.winch.is_none() {
                c.error(
                    cp("vertical"),
                    "vertical = \"winch\" needs a [winch] (the rope it pays out)",
                );
            }
            if mode != Mode::Compensate {
                c.error(
                    cp("vertical"),
                    "vertical = \"winch\" is for mode = \"compensate\" (hold keeps the tool point in the vessel)",
                );
            }
            Vertical::Winch
        }
    };
    let mut path = Vec::new();
    if let Some(rows) = &s.path {
        if rows.len() > MAX_TABLE_POINTS {
            c.error(cp("path"), format!("at most {MAX_TABLE_POINTS} points"));
        }
        for (i, r) in rows.iter().take(MAX_TABLE_POINTS).enumerate() {
            let t = c.non_negative(key_path!["control", "path", i, 0], Some(r[0]), 0.0);
            let pos: [f64; 3] = std::array::from_fn(|k| {
                c.finite(key_path!["control", "path", i, k + 1], Some(r[k + 1]), 0.0)
            });
            if path.last().is_some_and(|w: &Waypoint| w.t_s > t) {
                c.error(
                    key_path!["control", "path", i],
                    "path times must not decrease",
                );
            }
            path.push(Waypoint {
                t_s: t,
                position_m: pos,
            });
        }
    }
    let path_accel_m_s2 = s
        .path_accel_m_s2
        .map(|a| c.positive(cp("path_accel_m_s2"), Some(a), 1.0));
    if let Some(a) = path_accel_m_s2 {
        for (i, w) in path.windows(2).enumerate() {
            let d: f64 = (0..3)
                .map(|k| (w[1].position_m[k] - w[0].position_m[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            let span = w[1].t_s - w[0].t_s;
            let need = crate::control::segment_min_accel_m_s2(d, span);
            if d > 0.0 && (span <= 0.0 || need > a) {
                c.error(
                    key_path!["control", "path", i + 1],
                    format!(
                        "this segment ({d:.3} m in {span} s) needs an acceleration of at least {need:.3} m/s² to go rest to rest; path_accel_m_s2 is {a}"
                    ),
                );
            }
        }
    }
    let measure_from_s = c.non_negative(cp("measure_from_s"), s.measure_from_s, ramp_s);
    let measure_until_s = match s.measure_until_s {
        None => f64::INFINITY,
        Some(v) => {
            let v = c.non_negative(cp("measure_until_s"), Some(v), f64::INFINITY);
            if v <= measure_from_s {
                c.error(
                    cp("measure_until_s"),
                    format!("must be later than measure_from_s ({measure_from_s} s)"),
                );
            }
            v
        }
    };
    Some(ControlModel {
        mode,
        frame,
        path,
        path_accel_m_s2,
        position_gain_per_s: c.non_negative(cp("position_gain_per_s"), s.position_gain_per_s, 0.8),
        damping_m: c.positive(cp("damping_m"), s.damping_m, 0.05),
        mru_latency_s: c.non_negative(cp("mru_latency_s"), s.mru_latency_s, 0.01),
        mru_noise_m: c.non_negative(cp("mru_noise_m"), s.mru_noise_m, 0.0),
        mru_noise_rad: c
            .non_negative(cp("mru_noise_deg"), s.mru_noise_deg, 0.0)
            .to_radians(),
        measure_from_s,
        measure_until_s,
        switch,
        engage_s: c.non_negative(cp("engage_s"), s.engage_s, 0.0),
        pressure_feedback: c.non_negative(cp("pressure_feedback"), s.pressure_feedback, 0.02),
        slew_compression_feedforward: c.non_negative(
            cp("slew_compression_feedforward"),
            s.slew_compression_feedforward,
            0.0,
        ),
        slew_weight_model: c.non_negative(cp("slew_weight_model"), s.slew_weight_model, 0.0),
        vertical,
        rope_gain_per_s: c.non_negative(cp("rope_gain_per_s"), s.rope_gain_per_s, 8.0),
    })
}

/// `[winch]` and `[payload]`.
fn load(c: &mut Checker<'_, '_>, file: &SceneFile) -> Option<LoadModel> {
    let Some(w) = &file.winch else {
        if file.payload.is_some() {
            c.error(
                key_path!["payload"],
                "a payload hangs on the hook: add a [winch] table",
            );
        }
        return None;
    };
    let wp = |k: &str| key_path!["winch", k];
    let min = c.positive(wp("min_rope_length_m"), w.min_rope_length_m, 0.5);
    let max = c.positive(wp("max_rope_length_m"), w.max_rope_length_m, 60.0);
    let length = c.positive(
        wp("rope_length_m"),
        w.rope_length_m,
        10.0_f64.clamp(min, max.max(min)),
    );
    if min >= max {
        c.error(
            wp("max_rope_length_m"),
            format!("the longest rope ({max} m) must exceed the shortest ({min} m)"),
        );
    }
    if !(min..=max).contains(&length) {
        c.error(
            wp("rope_length_m"),
            format!("{length} m is outside the rope's limits {min}..{max} m"),
        );
    }
    let start = match w.start {
        None | Some(LoadStartSpec::Hanging) => {
            for (k, present) in [
                ("clearance_m", w.clearance_m.is_some()),
                ("slack_m", w.slack_m.is_some()),
            ] {
                if present {
                    c.error(wp(k), format!("`{k}` applies to start = \"on_deck\""));
                }
            }
            LoadStart::Hanging
        }
        Some(LoadStartSpec::OnDeck) => {
            if w.rope_length_m.is_some() {
                c.error(
                    wp("rope_length_m"),
                    "on_deck: the rope's length follows from the tool point's height (use slack_m)",
                );
            }
            LoadStart::UnderToolPoint {
                clearance_m: c.non_negative(wp("clearance_m"), w.clearance_m, 0.0),
                slack_m: c.non_negative(wp("slack_m"), w.slack_m, 0.2),
            }
        }
    };
    let payload = file.payload.as_ref().map(|p| {
        let pp = |k: &str| key_path!["payload", k];
        let mut size = [6.06, 2.44, 2.59];
        if let Some(v) = p.size_m {
            for (i, x) in v.iter().enumerate() {
                size[i] = c.positive(key_path!["payload", "size_m", i], Some(*x), size[i]);
            }
        }
        PayloadModel {
            size_m: size,
            mass_kg: c.positive(pp("mass_kg"), p.mass_kg, 5000.0),
            sling_length_m: c.non_negative(pp("sling_length_m"), p.sling_length_m, 2.5),
        }
    });
    Some(LoadModel {
        winch: WinchModel {
            drum_radius_m: c.positive(wp("drum_radius_m"), w.drum_radius_m, 0.40),
            drum_inertia_kg_m2: c.positive(wp("drum_inertia_kg_m2"), w.drum_inertia_kg_m2, 400.0),
            initial_rope_length_m: length,
            min_rope_length_m: min,
            max_rope_length_m: max,
        },
        rope: RopeModel {
            axial_stiffness_n: c.positive(wp("rope_stiffness_n"), w.rope_stiffness_n, 5.0e7),
            damping_ratio: c.non_negative(wp("rope_damping_ratio"), w.rope_damping_ratio, 0.05),
        },
        hook_mass_kg: c.positive(wp("hook_mass_kg"), w.hook_mass_kg, 300.0),
        payload,
        start,
    })
}

/// `[supply_vessel]`: its deck, response and placement. By default it lies
/// alongside the crane vessel's starboard side, 5 m off, parallel.
fn supply_vessel(
    c: &mut Checker<'_, '_>,
    file: &SceneFile,
) -> Option<(
    DeckModel,
    crate::sea::VesselResponse,
    crate::sea::HullPlacement,
)> {
    use crate::sea::{DofResponse, VesselResponse};
    let v = file.supply_vessel.as_ref()?;
    let sp = |k: &str| key_path!["supply_vessel", k];
    let length_m = c.positive(sp("length_m"), v.length_m, 80.0);
    let beam_m = c.positive(sp("beam_m"), v.beam_m, 18.0);
    let own = geometry::REFERENCE_DECK;
    let mut position = [0.0, -(own.beam_m / 2.0 + 5.0 + beam_m / 2.0)];
    if let Some(p) = v.position_m {
        for (i, x) in p.iter().enumerate() {
            position[i] = c.finite(key_path!["supply_vessel", "position_m", i], Some(*x), 0.0);
        }
    }
    // a smaller hull: shorter natural periods than the crane vessel's
    let defaults = VesselResponse {
        heave: DofResponse {
            natural_period_s: 6.5,
            damping_ratio: 0.25,
        },
        roll: DofResponse {
            natural_period_s: 9.0,
            damping_ratio: 0.1,
        },
        pitch: DofResponse {
            natural_period_s: 6.0,
            damping_ratio: 0.3,
        },
        length_m,
        beam_m,
    };
    let response = response(
        c,
        v.response.as_ref(),
        &["supply_vessel", "response"],
        defaults,
    );
    let deck = DeckModel {
        length_m,
        beam_m,
        height_m: c.positive(sp("freeboard_m"), v.freeboard_m, 1.5),
        friction: own.friction,
    };
    let placement = crate::sea::HullPlacement {
        position_m: position,
        heading_rad: c.finite(sp("heading_deg"), v.heading_deg, 0.0).to_radians(),
    };
    Some((deck, response, placement))
}

/// The cameras every scene has unless it names its own: an overview from aft
/// starboard, a slow orbit, a side view, a close-up of the cylinders and one
/// following the tool point.
pub fn default_cameras() -> Vec<CameraModel> {
    let deg = f64::to_radians;
    let cam = |name: &str, kind| CameraModel {
        name: name.to_string(),
        kind,
        fov_rad: deg(45.0),
    };
    vec![
        cam(
            "overview",
            CameraKind::Fixed {
                eye_m: [-68.0, -48.0, 24.0],
                target_m: [-16.0, -4.0, 7.0],
            },
        ),
        cam(
            "orbit",
            CameraKind::Orbit {
                target_m: [-20.0, -6.0, 9.0],
                distance_m: 60.0,
                azimuth_rad: deg(-135.0),
                elevation_rad: deg(16.0),
                rate_rad_s: deg(3.0),
            },
        ),
        cam(
            "side",
            CameraKind::Fixed {
                eye_m: [-16.0, -52.0, 11.0],
                target_m: [-16.0, -6.0, 10.0],
            },
        ),
        cam(
            "cylinders",
            CameraKind::Fixed {
                eye_m: [-19.0, -17.0, 10.0],
                target_m: [-21.0, -6.0, 10.5],
            },
        ),
        cam(
            "tool",
            CameraKind::Follow {
                offset_m: [-16.0, -24.0, 12.0],
                target: FollowTarget::Tool,
            },
        ),
        cam(
            "hook",
            CameraKind::Follow {
                offset_m: [-9.0, -13.0, 4.0],
                target: FollowTarget::Hook,
            },
        ),
        cam(
            "supply_deck",
            CameraKind::Follow {
                offset_m: [-30.0, -38.0, 20.0],
                target: FollowTarget::SupplyDeck,
            },
        ),
        cam("cabin", CameraKind::Cabin),
    ]
}

fn vec3(c: &mut Checker<'_, '_>, path: &[&str], v: Option<[f64; 3]>, what: &str) -> [f64; 3] {
    let Some(v) = v else {
        let mut p: Vec<Seg> = path.iter().map(|s| Seg::from(*s)).collect();
        p.pop();
        c.error(p, format!("missing: {what}"));
        return [0.0; 3];
    };
    for (i, x) in v.iter().enumerate() {
        let mut p: Vec<Seg> = path.iter().map(|s| Seg::from(*s)).collect();
        p.push(Seg::Index(i));
        c.finite(p, Some(*x), 0.0);
    }
    v
}

fn render(c: &mut Checker<'_, '_>, file: &SceneFile) -> RenderModel {
    let r = &file.render;
    let rp = |k: &str| key_path!["render", k];
    let fps = r.fps.unwrap_or(30);
    if !(1..=240).contains(&fps) {
        c.error(rp("fps"), format!("fps must be in 1..=240, got {fps}"));
    }
    let (width, height) = (r.width.unwrap_or(1280), r.height.unwrap_or(720));
    for (k, v) in [("width", width), ("height", height)] {
        if !(16..=8192).contains(&v) {
            c.error(rp(k), format!("{k} must be in 16..=8192 pixels, got {v}"));
        }
    }
    let shadow_map_px = r
        .shadow_map_px
        .unwrap_or(crate::render::Quality::default().shadow_map_px);
    let range = crate::render::SHADOW_MAP_PX;
    if !range.contains(&shadow_map_px) || !shadow_map_px.is_power_of_two() {
        c.error(
            rp("shadow_map_px"),
            format!(
                "shadow_map_px must be a power of two in {}..={}, got {shadow_map_px}",
                range.start(),
                range.end()
            ),
        );
    }
    let quality = crate::render::Quality {
        antialiasing: match r.antialiasing {
            None => crate::render::Antialiasing::default(),
            Some(super::schema::AntialiasingSpec::None) => crate::render::Antialiasing::None,
            Some(super::schema::AntialiasingSpec::Fxaa) => crate::render::Antialiasing::Fxaa,
            Some(super::schema::AntialiasingSpec::Msaa4) => crate::render::Antialiasing::Msaa4,
        },
        shadow_map_px,
    };
    let elevation = c
        .finite(rp("sun_elevation_deg"), r.sun_elevation_deg, 35.0)
        .to_radians();
    let azimuth = c
        .finite(rp("sun_azimuth_deg"), r.sun_azimuth_deg, 220.0)
        .to_radians();
    if !(0.0..=90.0f64.to_radians()).contains(&elevation) {
        c.error(
            rp("sun_elevation_deg"),
            "the sun's elevation must be in 0..=90 degrees",
        );
    }
    let sun_direction = [
        elevation.cos() * azimuth.cos(),
        elevation.cos() * azimuth.sin(),
        elevation.sin(),
    ];
    let mut cameras = Vec::new();
    for (name, spec) in &file.cameras {
        let p = |k: &'static str| key_path!["cameras", name.as_str(), k];
        let key = |k: &'static str| ["cameras", name.as_str(), k];
        let allowed: &[&str] = match spec.kind {
            CameraKindSpec::Fixed => &["eye_m", "target_m"],
            CameraKindSpec::Orbit => &[
                "target_m",
                "distance_m",
                "azimuth_deg",
                "elevation_deg",
                "rate_deg_s",
            ],
            CameraKindSpec::Follow => &["offset_m", "follow"],
            CameraKindSpec::Cabin => &[],
        };
        for (k, present) in [
            ("eye_m", spec.eye_m.is_some()),
            ("target_m", spec.target_m.is_some()),
            ("distance_m", spec.distance_m.is_some()),
            ("azimuth_deg", spec.azimuth_deg.is_some()),
            ("elevation_deg", spec.elevation_deg.is_some()),
            ("rate_deg_s", spec.rate_deg_s.is_some()),
            ("offset_m", spec.offset_m.is_some()),
            ("follow", spec.follow.is_some()),
        ] {
            if present && !allowed.contains(&k) {
                c.error(
                    p(k),
                    format!("`{k}` does not apply to a {:?} camera", spec.kind).to_lowercase(),
                );
            }
        }
        let kind = match spec.kind {
            CameraKindSpec::Fixed => CameraKind::Fixed {
                eye_m: vec3(c, &key("eye_m"), spec.eye_m, "eye_m = [x, y, z]"),
                target_m: vec3(c, &key("target_m"), spec.target_m, "target_m = [x, y, z]"),
            },
            CameraKindSpec::Orbit => CameraKind::Orbit {
                target_m: vec3(c, &key("target_m"), spec.target_m, "target_m = [x, y, z]"),
                distance_m: c.positive(p("distance_m"), spec.distance_m, 60.0),
                azimuth_rad: c
                    .finite(p("azimuth_deg"), spec.azimuth_deg, -135.0)
                    .to_radians(),
                elevation_rad: c
                    .finite(p("elevation_deg"), spec.elevation_deg, 15.0)
                    .to_radians(),
                rate_rad_s: c.finite(p("rate_deg_s"), spec.rate_deg_s, 0.0).to_radians(),
            },
            CameraKindSpec::Follow => CameraKind::Follow {
                offset_m: vec3(c, &key("offset_m"), spec.offset_m, "offset_m = [x, y, z]"),
                target: match spec.follow {
                    None | Some(FollowTargetSpec::Tool) => FollowTarget::Tool,
                    Some(FollowTargetSpec::Hook) => FollowTarget::Hook,
                    Some(FollowTargetSpec::SupplyDeck) => FollowTarget::SupplyDeck,
                },
            },
            CameraKindSpec::Cabin => CameraKind::Cabin,
        };
        let fov = c.positive(p("fov_deg"), spec.fov_deg, 45.0);
        // a view must be defined: an eye away from its target, not looking
        // straight up or down (the up vector is world z)
        let view = |d: [f64; 3]| {
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if len < 0.1 {
                Err("the eye is less than 0.1 m from what it looks at")
            } else if d[2].abs() / len > 0.999 {
                Err("it looks straight up or down, so its picture has no defined orientation")
            } else {
                Ok(())
            }
        };
        let (view_key, check) = match kind {
            CameraKind::Fixed { eye_m, target_m } => (
                "eye_m",
                view([
                    eye_m[0] - target_m[0],
                    eye_m[1] - target_m[1],
                    eye_m[2] - target_m[2],
                ]),
            ),
            CameraKind::Follow { offset_m, .. } => ("offset_m", view(offset_m)),
            CameraKind::Cabin => ("kind", Ok(())),
            CameraKind::Orbit { .. } => ("distance_m", Ok(())),
        };
        if let Err(why) = check {
            c.error(p(view_key), format!("this camera has no view: {why}"));
        }
        cameras.push(CameraModel {
            name: name.clone(),
            kind,
            fov_rad: fov.to_radians(),
        });
    }
    // the built-in cameras stay available after the scene's own, unless one
    // of those takes their name
    let builtin: Vec<CameraModel> = default_cameras()
        .into_iter()
        .filter(|d| !cameras.iter().any(|c: &CameraModel| c.name == d.name))
        .collect();
    cameras.extend(builtin);
    if cameras.is_empty() {
        cameras = default_cameras();
    }
    if let Some(name) = &r.camera {
        match cameras.iter().position(|cam| &cam.name == name) {
            Some(i) => {
                let cam = cameras.remove(i);
                cameras.insert(0, cam);
            }
            None => c.error(
                rp("camera"),
                format!(
                    "no camera `{name}`; cameras: {}",
                    cameras
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ),
        }
    }
    RenderModel {
        fps,
        width,
        height,
        cameras,
        sun_direction,
        overlays: file.render.overlays.unwrap_or(true),
        quality,
    }
}

/// A hull's RAO from `[vessel]` or `[supply_vessel.response]` (`root` is the
/// table's path), each key defaulting to `d`'s.
fn response(
    c: &mut Checker<'_, '_>,
    v: Option<&super::schema::VesselSpec>,
    root: &[&str],
    d: crate::sea::VesselResponse,
) -> crate::sea::VesselResponse {
    use crate::sea::DofResponse;
    let path = |k: &str| -> Vec<Seg> {
        root.iter()
            .map(|r| Seg::from(*r))
            .chain(std::iter::once(Seg::from(k)))
            .collect()
    };
    let mut dof =
        |pk: &str, dk: &str, p: Option<f64>, z: Option<f64>, def: DofResponse| DofResponse {
            natural_period_s: c.positive(path(pk), p, def.natural_period_s),
            damping_ratio: c.positive(path(dk), z, def.damping_ratio),
        };
    crate::sea::VesselResponse {
        heave: dof(
            "heave_period_s",
            "heave_damping",
            v.and_then(|v| v.heave_period_s),
            v.and_then(|v| v.heave_damping),
            d.heave,
        ),
        roll: dof(
            "roll_period_s",
            "roll_damping",
            v.and_then(|v| v.roll_period_s),
            v.and_then(|v| v.roll_damping),
            d.roll,
        ),
        pitch: dof(
            "pitch_period_s",
            "pitch_damping",
            v.and_then(|v| v.pitch_period_s),
            v.and_then(|v| v.pitch_damping),
            d.pitch,
        ),
        ..d
    }
}

fn sea(c: &mut Checker<'_, '_>, file: &SceneFile) -> crate::sea::SeaModel {
    use crate::sea::{JonswapParams, SeaModel, VesselResponse, WaveField};
    let response = response(
        c,
        file.vessel.as_ref(),
        &["vessel"],
        VesselResponse::default(),
    );
    let Some(s) = &file.sea else {
        return SeaModel::new(WaveField::still(), response, 0.0);
    };
    if file.bench.is_some() {
        c.error(
            key_path!["sea"],
            "a hydraulics bench has no vessel: [sea] needs a crane scene",
        );
    }
    let sp = |k: &str| key_path!["sea", k];
    let allowed: &[&str] = match s.kind {
        SeaKindSpec::Still => &[],
        SeaKindSpec::Regular => &[
            "height_m",
            "period_s",
            "phase_deg",
            "direction_deg",
            "ramp_s",
        ],
        SeaKindSpec::Jonswap => &[
            "hs_m",
            "tp_s",
            "gamma",
            "spreading_s",
            "components",
            "seed",
            "direction_deg",
            "ramp_s",
        ],
    };
    for (k, present) in [
        ("height_m", s.height_m.is_some()),
        ("period_s", s.period_s.is_some()),
        ("phase_deg", s.phase_deg.is_some()),
        ("hs_m", s.hs_m.is_some()),
        ("tp_s", s.tp_s.is_some()),
        ("gamma", s.gamma.is_some()),
        ("spreading_s", s.spreading_s.is_some()),
        ("components", s.components.is_some()),
        ("seed", s.seed.is_some()),
        ("direction_deg", s.direction_deg.is_some()),
        ("ramp_s", s.ramp_s.is_some()),
    ] {
        if present && !allowed.contains(&k) {
            c.error(
                sp(k),
                format!("`{k}` does not apply to a {:?} sea", s.kind).to_lowercase(),
            );
        }
    }
    let direction_rad = c
        .finite(sp("direction_deg"), s.direction_deg, 0.0)
        .to_radians();
    let ramp_s = c.non_negative(sp("ramp_s"), s.ramp_s, 10.0);
    let field = match s.kind {
        SeaKindSpec::Still => WaveField::still(),
        SeaKindSpec::Regular => {
            let h = c.required(sp("height_m"), s.height_m, "height_m (crest to trough, m)");
            let t = c.required(sp("period_s"), s.period_s, "period_s");
            let (Some(h), Some(t)) = (h, t) else {
                return SeaModel::still();
            };
            let h = c.non_negative(sp("height_m"), Some(h), 0.0);
            let t = c.positive(sp("period_s"), Some(t), 0.0);
            WaveField::regular(
                h,
                t,
                direction_rad,
                c.finite(sp("phase_deg"), s.phase_deg, 0.0).to_radians(),
            )
        }
        SeaKindSpec::Jonswap => {
            let hs = c.required(sp("hs_m"), s.hs_m, "hs_m (significant wave height, m)");
            let tp = c.required(sp("tp_s"), s.tp_s, "tp_s (peak period, s)");
            let (Some(hs), Some(tp)) = (hs, tp) else {
                return SeaModel::still();
            };
            let gamma = c.positive(sp("gamma"), s.gamma, 3.3);
            if !(1.0..=10.0).contains(&gamma) {
                c.error(sp("gamma"), format!("gamma must be in 1..=10, got {gamma}"));
            }
            let mut components = s.components.unwrap_or(128);
            if !(1..=4096).contains(&components) {
                c.error(sp("components"), "components must be in 1..=4096");
                components = 128;
            }
            WaveField::jonswap(&JonswapParams {
                hs_m: c.non_negative(sp("hs_m"), Some(hs), 0.0),
                tp_s: c.positive(sp("tp_s"), Some(tp), 0.0),
                gamma,
                direction_rad,
                spreading_s: c.non_negative(sp("spreading_s"), s.spreading_s, 0.0),
                components: components as usize,
                seed: s.seed.unwrap_or(1),
            })
        }
    };
    SeaModel::new(field, response, ramp_s)
}

#[cfg(test)]
mod tests {
    use super::BOUNDS;

    #[test]
    fn every_numeric_key_is_bounded() {
        // every f64 key of the schema (scalars, arrays, lists) has a row in BOUNDS
        let schema = include_str!("schema.rs");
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
