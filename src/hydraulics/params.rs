//! Parameter structs of the hydraulic model (constant while stepping), with the
//! defaults of `docs/hydraulics.md`. SI units everywhere except the valve
//! coefficient, which keeps its catalogue unit (L/min/√bar).

use std::f64::consts::PI;

/// One bar in pascal.
pub const PA_PER_BAR: f64 = 1.0e5;
/// Litres per minute in m³/s.
pub const M3_PER_S_PER_LPM: f64 = 1.0 / 60_000.0;

/// The hydraulic power unit: an ideal constant-pressure supply (the thesis),
/// or a pressure-compensated pump feeding a supply line shared by all units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HpuParams {
    /// Supply pressure [Pa]; with a pump, its compensator setting `p_comp`.
    pub supply_pressure_pa: f64,
    /// Tank (return) pressure [Pa].
    pub tank_pressure_pa: f64,
    /// `None`: ideal supply at `supply_pressure_pa`; else the pump.
    pub pump: Option<PumpParams>,
}

impl Default for HpuParams {
    fn default() -> Self {
        Self {
            supply_pressure_pa: 250.0e5,
            tank_pressure_pa: 1.2e5,
            pump: None,
        }
    }
}

impl HpuParams {
    /// The same unit seen at a supply pressure of `p_s` (what every valve's
    /// P edge sees during one hydraulic step).
    pub fn at_supply(&self, p_s: f64) -> Self {
        Self {
            supply_pressure_pa: p_s,
            ..*self
        }
    }
}

/// A pressure-compensated pump of limited flow and its supply line
/// (docs/hydraulics.md, "Power unit"):
/// `ṗ_s = β/V_s·(Q_pump − ΣQ_supply − Q_relief)`,
/// `Q_pump = Q_max·clamp((p_comp − p_s)/Δp_reg, 0, 1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PumpParams {
    /// Largest pump flow Q_max [m³/s].
    pub max_flow_m3_s: f64,
    /// Compensator regulation band Δp_reg [Pa].
    pub regulation_band_pa: f64,
    /// Supply-line volume V_s [m³].
    pub supply_volume_m3: f64,
    /// Effective bulk modulus of the supply line [Pa].
    pub bulk_modulus_pa: f64,
    /// The supply line's main relief valve to tank (no check valve).
    pub relief: PortLimits,
}

impl PumpParams {
    /// The operations crane's pump for a compensator setting `p_comp`:
    /// 1500 L/min, Δp_reg 10 bar, 0.02 m³ line, main relief at p_comp + 30 bar
    /// passing the full pump flow at 10 % over its setting.
    pub fn operations(p_comp_pa: f64) -> Self {
        let max_lpm = 1500.0;
        Self {
            max_flow_m3_s: max_lpm * M3_PER_S_PER_LPM,
            regulation_band_pa: 10.0e5,
            supply_volume_m3: 0.02,
            bulk_modulus_pa: 1.2e9,
            relief: PortLimits::new(p_comp_pa + 30.0e5, max_lpm, 0.0),
        }
    }

    /// Pump flow at supply pressure `p_s` [m³/s].
    pub fn flow_m3_s(&self, p_comp_pa: f64, p_s: f64) -> f64 {
        self.max_flow_m3_s * ((p_comp_pa - p_s) / self.regulation_band_pa).clamp(0.0, 1.0)
    }

    /// One hydraulic step of the supply pressure from `p0` with the units
    /// drawing `demand_m3_s` (their step mean), implicit in the pump and
    /// relief terms: `p1 = p0 + dt·β/V·(Q_pump(p1) − Q_relief(p1) − Q_d)`.
    /// Both terms are piecewise linear and the residual is strictly
    /// increasing in p1, so the root is found exactly on its linear piece:
    /// stable at any step, and with no demand at p_comp it stays there.
    /// Returns (p1, Q_pump(p1), Q_relief(p1)).
    pub fn step_supply(
        &self,
        p_comp_pa: f64,
        p0: f64,
        demand_m3_s: f64,
        dt_s: f64,
    ) -> (f64, f64, f64) {
        let c = dt_s * self.bulk_modulus_pa / self.supply_volume_m3;
        let relief = |p: f64| self.relief.outflow_m3_s(0.0, p).max(0.0);
        let g = |p: f64| p - p0 - c * (self.flow_m3_s(p_comp_pa, p) - relief(p) - demand_m3_s);
        // breakpoints of the pieces, in order
        let mut knots = [
            p_comp_pa - self.regulation_band_pa,
            p_comp_pa,
            self.relief.relief_pressure_pa,
        ];
        knots.sort_by(f64::total_cmp);
        // below the first knot and above the last, g is linear with slope 1
        // (full flow) or 1 + c·k_relief (relief open, pump off)
        let p1 = if g(knots[0]) >= 0.0 {
            knots[0] - g(knots[0])
        } else if g(knots[2]) <= 0.0 {
            knots[2] - g(knots[2]) / (1.0 + c * self.relief.relief_gain_m3_s_per_pa)
        } else {
            let (a, b) = if g(knots[1]) >= 0.0 {
                (knots[0], knots[1])
            } else {
                (knots[1], knots[2])
            };
            let (ga, gb) = (g(a), g(b));
            if gb == ga {
                a
            } else {
                a - ga * (b - a) / (gb - ga)
            }
        };
        let p1 = p1.max(0.0);
        (p1, self.flow_m3_s(p_comp_pa, p1), relief(p1))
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
    /// A check valve in the P port (standard on a proportional crane valve):
    /// oil flows from the supply into a port, never from a port above the
    /// supply pressure back into the supply line. `false`: the thesis' valve.
    pub supply_check: bool,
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
            supply_check: false,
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
    /// The hoist winch's motor (docs/hydraulics.md): 250 cm³/rev, η_hm 0.9,
    /// 0.005 m³ lines, gear 30 to the drum, drum friction 2000 N·m·s/rad.
    pub fn winch() -> Self {
        Self {
            displacement_m3_per_rev: 250.0e-6,
            efficiency_hm: 0.9,
            line_volume_m3: 0.005,
            bulk_modulus_pa: 1.2e9,
            gear_ratio: 30.0,
            bearing_damping_n_m_s_per_rad: 2.0e3,
            valve: ValveParams::default(),
        }
    }

    /// Displacement per radian [m³/rad].
    pub fn displacement_m3_per_rad(&self) -> f64 {
        self.displacement_m3_per_rev / (2.0 * PI)
    }

    /// Displacement per radian of the driven shaft (the king, the drum),
    /// through the gear [m³/rad].
    pub fn output_displacement_m3_per_rad(&self) -> f64 {
        self.displacement_m3_per_rad() * self.gear_ratio
    }
}
