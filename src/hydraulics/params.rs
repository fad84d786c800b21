//! Parameter structs of the hydraulic model (constant while stepping), with the
//! defaults of `docs/hydraulics.md`. SI units everywhere except the valve
//! coefficient, which keeps its catalogue unit (L/min/√bar).

use std::f64::consts::PI;

/// One bar in pascal.
pub const PA_PER_BAR: f64 = 1.0e5;
/// Litres per minute in m³/s.
pub const M3_PER_S_PER_LPM: f64 = 1.0 / 60_000.0;

/// Constant-pressure hydraulic power unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HpuParams {
    /// Supply pressure [Pa].
    pub supply_pressure_pa: f64,
    /// Tank (return) pressure [Pa].
    pub tank_pressure_pa: f64,
}

impl Default for HpuParams {
    fn default() -> Self {
        Self {
            supply_pressure_pa: 250.0e5,
            tank_pressure_pa: 1.2e5,
        }
    }
}

/// 4/3 proportional directional valve with second-order spool dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveParams {
    /// Flow coefficient per metering edge [L/min/√bar].
    pub kv_lpm_per_sqrt_bar: f64,
    /// Cracking pressure subtracted from Δp [Pa].
    pub crack_pressure_pa: f64,
    /// Spool natural frequency [rad/s].
    pub spool_bandwidth_rad_s: f64,
    /// Spool damping ratio [-].
    pub spool_damping_ratio: f64,
    /// Port relief and anti-cavitation valves on both chambers (lines);
    /// `None`: the thesis' circuit without them.
    pub limits: Option<PortLimits>,
}

/// Port relief valves to tank and anti-cavitation check valves from tank on
/// each chamber (docs/hydraulics.md): the outflow of a chamber at pressure p is
/// `k_relief·max(0, p − p_relief) − k_check·max(0, p_tank − p)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PortLimits {
    /// Relief set pressure [Pa].
    pub relief_pressure_pa: f64,
    /// Relief override gain [m³/s per Pa above the set pressure].
    pub relief_gain_m3_s_per_pa: f64,
    /// Check-valve gain [m³/s per Pa below tank pressure].
    pub check_gain_m3_s_per_pa: f64,
}

impl PortLimits {
    /// Limits that pass `relief_lpm` at 10 % over `relief_pressure_pa` and
    /// refill `check_lpm` at 1 bar below tank.
    pub fn new(relief_pressure_pa: f64, relief_lpm: f64, check_lpm: f64) -> Self {
        Self {
            relief_pressure_pa,
            relief_gain_m3_s_per_pa: relief_lpm / 60_000.0 / (0.1 * relief_pressure_pa),
            check_gain_m3_s_per_pa: check_lpm / 60_000.0 / 1.0e5,
        }
    }

    /// The defaults of an operations crane: 280 bar (supply + 30), 100 L/min
    /// at 10 % override, refill 100 L/min at 1 bar.
    pub fn operations() -> Self {
        Self::new(280.0e5, 100.0, 100.0)
    }

    /// Net flow out of a chamber at `p` through its relief (out) and check
    /// valve (in) [m³/s].
    pub fn outflow_m3_s(&self, tank_pressure_pa: f64, p: f64) -> f64 {
        self.relief_gain_m3_s_per_pa * (p - self.relief_pressure_pa).max(0.0)
            - self.check_gain_m3_s_per_pa * (tank_pressure_pa - p).max(0.0)
    }
}

impl Default for ValveParams {
    fn default() -> Self {
        Self {
            // 10 L/min at 7 bar per metering edge.
            kv_lpm_per_sqrt_bar: 10.0 / 7.0_f64.sqrt(),
            crack_pressure_pa: 0.0,
            spool_bandwidth_rad_s: 30.0,
            spool_damping_ratio: 0.8,
            limits: None,
        }
    }
}

/// Stribeck friction of a cylinder (eq. 2.6–2.8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionParams {
    /// Viscous friction coefficient [N·s/m].
    pub viscous_n_s_per_m: f64,
    /// Sign-smoothing constant of tanh [s/m].
    pub sign_smoothing_s_per_m: f64,
    /// Coulomb friction [N].
    pub coulomb_n: f64,
    /// Static (breakaway) friction excess [N].
    pub static_n: f64,
    /// Stribeck velocity [m/s].
    pub stribeck_velocity_m_s: f64,
}

impl Default for FrictionParams {
    fn default() -> Self {
        Self {
            viscous_n_s_per_m: 1500.0,
            sign_smoothing_s_per_m: 250.0,
            coulomb_n: 75.0,
            static_n: 10_000.0,
            stribeck_velocity_m_s: 0.02,
        }
    }
}

/// End-stop spring-dampers at both ends of the stroke (eq. 2.9–2.10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndStopParams {
    /// Spring stiffness [N/m].
    pub stiffness_n_per_m: f64,
    /// Damping [N·s/m].
    pub damping_n_s_per_m: f64,
}

impl Default for EndStopParams {
    fn default() -> Self {
        Self {
            stiffness_n_per_m: 6.0e9,
            damping_n_s_per_m: 2.0e7,
        }
    }
}

/// A valve-controlled differential cylinder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderParams {
    /// Bore diameter [m].
    pub bore_m: f64,
    /// Rod diameter [m].
    pub rod_m: f64,
    /// Stroke [m]; x = 0 is fully retracted.
    pub stroke_m: f64,
    /// Dead volume of chamber A including lines [m³].
    pub dead_volume_a_m3: f64,
    /// Dead volume of chamber B including lines [m³].
    pub dead_volume_b_m3: f64,
    /// Effective bulk modulus [Pa].
    pub bulk_modulus_pa: f64,
    /// The cylinder's own valve.
    pub valve: ValveParams,
    /// Friction.
    pub friction: FrictionParams,
    /// End stops.
    pub end_stop: EndStopParams,
}

impl CylinderParams {
    /// A cylinder of the given geometry with the thesis' default hydraulics.
    pub fn with_geometry(bore_m: f64, rod_m: f64, stroke_m: f64) -> Self {
        Self {
            bore_m,
            rod_m,
            stroke_m,
            dead_volume_a_m3: 0.01,
            dead_volume_b_m3: 0.01,
            bulk_modulus_pa: 1.2e9,
            valve: ValveParams::default(),
            friction: FrictionParams::default(),
            end_stop: EndStopParams::default(),
        }
    }

    /// Piston (bore-side) area A [m²].
    pub fn piston_area_m2(&self) -> f64 {
        PI / 4.0 * self.bore_m * self.bore_m
    }

    /// Annulus (rod-side) area a [m²].
    pub fn annulus_area_m2(&self) -> f64 {
        PI / 4.0 * (self.bore_m * self.bore_m - self.rod_m * self.rod_m)
    }
}

/// Hydraulic slew motor driving the king through a gear (listing B.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorParams {
    /// Displacement [m³/rev].
    pub displacement_m3_per_rev: f64,
    /// Hydro-mechanical efficiency [-].
    pub efficiency_hm: f64,
    /// Line volume per side [m³].
    pub line_volume_m3: f64,
    /// Effective bulk modulus [Pa].
    pub bulk_modulus_pa: f64,
    /// Gear ratio motor speed / slew speed [-].
    pub gear_ratio: f64,
    /// Viscous slew-bearing friction at the king [N·m·s/rad].
    pub bearing_damping_n_m_s_per_rad: f64,
    /// The motor's valve.
    pub valve: ValveParams,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            displacement_m3_per_rev: 189.0e-6,
            efficiency_hm: 0.9,
            line_volume_m3: 0.005,
            bulk_modulus_pa: 1.2e9,
            gear_ratio: 200.0,
            bearing_damping_n_m_s_per_rad: 5.0e4,
            valve: ValveParams::default(),
        }
    }
}

impl MotorParams {
    /// Displacement per radian [m³/rad].
    pub fn displacement_m3_per_rad(&self) -> f64 {
        self.displacement_m3_per_rev / (2.0 * PI)
    }
}
