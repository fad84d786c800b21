//! Sea state and vessel motion: a wave field as a sum of seeded Airy
//! components (still, regular, or JONSWAP with directional spreading),
//! `η = Σ a·cos(ωt − k·(x cos β + y sin β) + φ)`, and each hull's motion in six
//! degrees of freedom from it through its RAO — a WAMIT `.4` table ([`rao`]) or
//! the parametric model — as `ξ = Re{Σ a·X(ω, β)·e^{i(ωt + φ₀)}}`, φ₀ the phase at
//! the hull's origin. Everything is a function of simulated time only: same
//! seed, same sea. docs/vessel-motion.md.

use std::f64::consts::{PI, TAU};

use rand::{RngExt, SeedableRng};

mod rao;
mod sampler;
mod waves;

pub use rao::*;
pub use sampler::*;
pub use waves::*;

/// Gravity [m/s²].
pub const G: f64 = 9.81;

/// One degree of freedom of the parametric RAO: a damped oscillator driven by
/// the wave's long-wave equilibrium response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofResponse {
    /// Natural period [s].
    pub natural_period_s: f64,
    /// Damping ratio [-].
    pub damping_ratio: f64,
}

impl DofResponse {
    /// The oscillator's transfer function H(ω) = 1 / (1 − r² + 2iζr), r = ω/ωn,
    /// as (re, im): causal in the `e^{iωt}` convention of the sea (the
    /// response lags its forcing by arg H ∈ [−π, 0]).
    pub fn transfer(&self, omega: f64) -> (f64, f64) {
        let r = omega * self.natural_period_s / TAU;
        let (re, im) = (1.0 - r * r, 2.0 * self.damping_ratio * r);
        let d = re * re + im * im;
        (re / d, -im / d)
    }
}

/// The parametric RAO (the no-table option): heave, roll and pitch as damped
/// oscillators driven by the surface's height and slopes, surge and sway
/// following the water's horizontal excursion, every DOF attenuated by the
/// hull's waterplane; no yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VesselResponse {
    /// Heave.
    pub heave: DofResponse,
    /// Roll.
    pub roll: DofResponse,
    /// Pitch.
    pub pitch: DofResponse,
    /// Waterline length [m], for the short-wave attenuation.
    pub length_m: f64,
    /// Beam [m].
    pub beam_m: f64,
}

impl Default for VesselResponse {
    fn default() -> Self {
        Self {
            heave: DofResponse {
                natural_period_s: 7.5,
                damping_ratio: 0.25,
            },
            roll: DofResponse {
                natural_period_s: 11.0,
                damping_ratio: 0.08,
            },
            pitch: DofResponse {
                natural_period_s: 6.5,
                damping_ratio: 0.3,
            },
            length_m: 90.0,
            beam_m: 20.0,
        }
    }
}

impl VesselResponse {
    /// The response per unit amplitude at `omega` and heading `beta_rad` (the
    /// direction the wave travels to in the hull's frame), in the table's
    /// convention ([`RaoTable`]): the long-wave responses — surge `−i·cos β`,
    /// sway `−i·sin β` (the water's horizontal excursion), heave 1, roll
    /// `∂η/∂y = −i·k·sin β`, pitch `−∂η/∂x = i·k·cos β` — each attenuated by
    /// sinc(k·L·|cos β|/2)·sinc(k·B·|sin β|/2), heave, roll and pitch through
    /// their oscillators.
    pub fn rao(&self, omega: f64, beta_rad: f64) -> [Complex; DOFS] {
        let k = omega * omega / G;
        let (sb, cb) = beta_rad.sin_cos();
        let att = sinc(k * self.length_m * cb.abs() / 2.0) * sinc(k * self.beam_m * sb.abs() / 2.0);
        [
            (0.0, -cb * att),
            (0.0, -sb * att),
            mul((att, 0.0), self.heave.transfer(omega)),
            mul((0.0, -k * sb * att), self.roll.transfer(omega)),
            mul((0.0, k * cb * att), self.pitch.transfer(omega)),
            (0.0, 0.0),
        ]
    }
}

/// A hull's response to the waves: a RAO table, or the parametric model.
#[derive(Debug, Clone, PartialEq)]
pub enum HullResponse {
    /// The parametric RAO.
    Parametric(VesselResponse),
    /// A WAMIT `.4` table.
    Table(std::sync::Arc<RaoTable>),
}

impl Default for HullResponse {
    fn default() -> Self {
        Self::Parametric(VesselResponse::default())
    }
}

impl From<VesselResponse> for HullResponse {
    fn from(r: VesselResponse) -> Self {
        Self::Parametric(r)
    }
}

impl HullResponse {
    /// The response per unit wave amplitude (rotations in rad/m) at `omega`
    /// and heading `beta_rad` in the hull's frame: `ξ = Re{X·A·e^{iωt}}`.
    pub fn rao(&self, omega: f64, beta_rad: f64) -> [Complex; DOFS] {
        match self {
            Self::Parametric(p) => p.rao(omega, beta_rad),
            Self::Table(t) => t.at(omega, beta_rad),
        }
    }
}

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-9 { 1.0 } else { x.sin() / x }
}

/// A hull's motion at an instant, in its own frame at its waterline origin:
/// translations of the origin, rotations `R = R_z(yaw)·R_y(pitch)·R_x(roll)`
/// ([`SeaModel::vessel_pose`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VesselMotion {
    /// Surge, forward (+x) [m].
    pub surge_m: f64,
    /// Sway, to port (+y) [m].
    pub sway_m: f64,
    /// Heave, up [m].
    pub heave_m: f64,
    /// Roll about x, port side up positive (right-handed about +x) [rad].
    pub roll_rad: f64,
    /// Pitch about y, bow down positive (right-handed about +y) [rad].
    pub pitch_rad: f64,
    /// Yaw about z, bow to port positive (right-handed about +z) [rad].
    pub yaw_rad: f64,
}

impl VesselMotion {
    /// From the six values in mode order (surge, sway, heave, roll, pitch, yaw).
    pub fn from_dofs(d: [f64; DOFS]) -> Self {
        let [surge_m, sway_m, heave_m, roll_rad, pitch_rad, yaw_rad] = d;
        Self {
            surge_m,
            sway_m,
            heave_m,
            roll_rad,
            pitch_rad,
            yaw_rad,
        }
    }

    /// The six values in mode order.
    pub fn dofs(&self) -> [f64; DOFS] {
        [
            self.surge_m,
            self.sway_m,
            self.heave_m,
            self.roll_rad,
            self.pitch_rad,
            self.yaw_rad,
        ]
    }
}

/// Channels of a hull's sums: the six DOFs and the wave elevation at its origin.
const CHANNELS: usize = DOFS + 1;
/// The elevation's channel.
const ELEVATION: usize = DOFS;

/// Components per lane of a hull's sums.
const LANES: usize = 4;
/// One value per component of a lane.
type Lanes = [f64; LANES];

/// A hull's compiled response, in lanes of [`LANES`] components (structure of
/// arrays, the last lane padded with zero components): each step's sums over
/// the components run as [`LANES`] independent sums, which the compiler
/// vectorises, added in one fixed order at the end ([`hull_sums`]). A padding
/// component has ω = 0, phase 0 and zero coefficients: it adds exactly 0.
#[derive(Debug, Clone, PartialEq, Default)]
struct CompiledHull {
    /// Components (without the padding).
    count: usize,
    lanes: Vec<HullLane>,
}

/// [`LANES`] components of a hull.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct HullLane {
    omega: Lanes,
    phase: Lanes,
    /// Real and imaginary parts of each channel's coefficient.
    re: [Lanes; CHANNELS],
    im: [Lanes; CHANNELS],
}

/// The phasors (sin ψ, cos ψ) of a lane's components.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LanePhasors {
    sin: Lanes,
    cos: Lanes,
}

impl CompiledHull {
    fn new(components: &[ComponentResponse]) -> Self {
        let lanes = components
            .chunks(LANES)
            .map(|chunk| {
                let mut l = HullLane::default();
                for (j, c) in chunk.iter().enumerate() {
                    l.omega[j] = c.omega;
                    l.phase[j] = c.phase;
                    for (k, z) in c.channels.iter().enumerate() {
                        l.re[k][j] = z.0;
                        l.im[k][j] = z.1;
                    }
                }
                l
            })
            .collect();
        Self {
            count: components.len(),
            lanes,
        }
    }

    /// The exact phasors at `t_s`: ψ = ω·t + phase.
    fn phasors_at(&self, t_s: f64) -> Vec<LanePhasors> {
        self.lanes
            .iter()
            .map(|l| {
                let sc: [(f64, f64); LANES] =
                    std::array::from_fn(|j| (l.omega[j] * t_s + l.phase[j]).sin_cos());
                LanePhasors {
                    sin: sc.map(|p| p.0),
                    cos: sc.map(|p| p.1),
                }
            })
            .collect()
    }

    /// Per lane, the phasors of a rotation by `ω·dt`.
    fn rotation(&self, dt_s: f64) -> Vec<LanePhasors> {
        self.lanes
            .iter()
            .map(|l| {
                let sc: [(f64, f64); LANES] =
                    std::array::from_fn(|j| (l.omega[j] * dt_s).sin_cos());
                LanePhasors {
                    sin: sc.map(|p| p.0),
                    cos: sc.map(|p| p.1),
                }
            })
            .collect()
    }

    /// Component `index`'s six DOF coefficients (`X·a` at the hull's origin).
    fn component(&self, index: usize) -> Option<[Complex; DOFS]> {
        if index >= self.count {
            return None;
        }
        let (l, j) = (&self.lanes[index / LANES], index % LANES);
        Some(std::array::from_fn(|k| (l.re[k][j], l.im[k][j])))
    }
}

/// Per order (value, first and second time derivative), per channel.
type Sums = [[f64; CHANNELS]; 3];

/// The sums over a hull's components with each one's phasor: per channel
/// `Σ Re(z e^{iψ})` and, with `RATES`, its first and second time derivatives
/// (ψ̇ = ω). Lanes are summed apart and added as `(l0 + l1) + (l2 + l3)`, so
/// the motion is the same bits with and without the rates.
fn hull_sums<const RATES: bool>(hull: &CompiledHull, phasors: &[LanePhasors]) -> Sums {
    let mut out = [[0.0; CHANNELS]; 3];
    // one channel at a time: few enough accumulators to stay in registers
    // (a plain loop: through `array::from_fn` the closure cost 40 % more)
    #[allow(clippy::needless_range_loop)]
    for k in 0..CHANNELS {
        let (mut x_sum, mut r_sum, mut a_sum) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for (l, p) in hull.lanes.iter().zip(phasors) {
            let (re, im, w) = (&l.re[k], &l.im[k], &l.omega);
            for j in 0..LANES {
                // x = z.re cos ψ − z.im sin ψ
                let x = re[j] * p.cos[j] - im[j] * p.sin[j];
                x_sum[j] += x;
                if RATES {
                    r_sum[j] -= w[j] * (re[j] * p.sin[j] + im[j] * p.cos[j]);
                    a_sum[j] -= (w[j] * w[j]) * x;
                }
            }
        }
        for (order, a) in [x_sum, r_sum, a_sum].iter().enumerate() {
            out[order][k] = (a[0] + a[1]) + (a[2] + a[3]);
        }
    }
    out
}

/// Per-component complex coefficients of the six DOFs and the elevation at
/// the hull's origin: the compiled RAO, so a step costs a cosine per
/// component (and none between exact sums, [`SeaSampler`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct ComponentResponse {
    omega: f64,
    phase: f64,
    channels: [Complex; CHANNELS],
}

/// The sea of a scene: its wave field, the crane vessel's response and the ramp-in.
#[derive(Debug, Clone, PartialEq)]
pub struct SeaModel {
    /// The wave field.
    pub field: WaveField,
    /// The crane vessel's response.
    pub response: HullResponse,
    /// The sea ramps in over this time from t = 0 [s] (0: at once).
    pub ramp_s: f64,
    compiled: CompiledHull,
    supply: Option<SupplyHull>,
}

/// Where a second hull floats: its waterline origin in the world and its
/// heading (x axis from world +x towards +y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullPlacement {
    /// World (x, y) of its waterline origin [m].
    pub position_m: [f64; 2],
    /// Heading [rad].
    pub heading_rad: f64,
}

/// The supply vessel's compiled response, in the crane vessel's phases: each
/// coefficient turned by its component's phase shift from the crane vessel
/// to this hull, `z·e^{iΔ}`, so that both hulls are summed with the same
/// phasors ([`SeaSampler`]).
#[derive(Debug, Clone, PartialEq)]
struct SupplyHull {
    response: HullResponse,
    placement: HullPlacement,
    compiled: CompiledHull,
}

impl SupplyHull {
    /// World pose for a motion in its own frame: at its placement, turned by
    /// its heading, then moved by its six values.
    fn pose(&self, m: &VesselMotion) -> glamx::DPose3 {
        use glam::{DQuat, DVec3};
        let place = glamx::DPose3::from_parts(
            DVec3::new(
                self.placement.position_m[0],
                self.placement.position_m[1],
                0.0,
            ),
            DQuat::from_rotation_z(self.placement.heading_rad),
        );
        place * SeaModel::vessel_pose(m)
    }
}

/// Compiles a hull's response coefficients (docs of [`SeaModel::new`]) for a
/// hull at world `position_m` with `heading_rad`: each component's phase is
/// taken at the hull's origin and its direction relative to the heading. The
/// crane vessel is at the origin with heading 0, where both shifts are exactly 0.
fn compile_hull(
    field: &WaveField,
    response: &HullResponse,
    position_m: [f64; 2],
    heading_rad: f64,
) -> Vec<ComponentResponse> {
    field
        .components
        .iter()
        .map(|c| {
            let (sw, cw) = c.direction_rad.sin_cos();
            let k = c.wavenumber_per_m;
            // η = Re{a·e^{i(ωt − k(x cos β + y sin β) + φ)}}: the phase at the hull's origin
            let phase = c.phase_rad - k * (position_m[0] * cw + position_m[1] * sw);
            let x = response.rao(c.omega_rad_s, c.direction_rad - heading_rad);
            let a = c.amplitude_m;
            let mut channels = [(0.0, 0.0); CHANNELS];
            for (ch, z) in channels.iter_mut().zip(x) {
                *ch = (a * z.0, a * z.1);
            }
            channels[ELEVATION] = (a, 0.0);
            ComponentResponse {
                omega: c.omega_rad_s,
                phase,
                channels,
            }
        })
        .collect()
}

/// A hull's motion from its compiled response at `t_s`, scaled by the ramp.
fn motion_of(hull: &CompiledHull, ramp: f64, t_s: f64) -> VesselMotion {
    let [m, _, _] = hull_sums::<false>(hull, &hull.phasors_at(t_s));
    VesselMotion::from_dofs(std::array::from_fn(|d| m[d] * ramp))
}

/// A hull's motion, rates and accelerations from its sums (per order: value,
/// first and second time derivative; per channel) and the ramp's (the product rule).
fn ramped(m: &Sums, ramp: [f64; 3]) -> [VesselMotion; 3] {
    let [r, r1, r2] = ramp;
    let at = |k: usize| {
        [
            m[0][k] * r,
            r1 * m[0][k] + r * m[1][k],
            r2 * m[0][k] + 2.0 * r1 * m[1][k] + r * m[2][k],
        ]
    };
    let per: [[f64; 3]; DOFS] = std::array::from_fn(at);
    std::array::from_fn(|order| VesselMotion::from_dofs(std::array::from_fn(|d| per[d][order])))
}

fn mul(a: Complex, b: Complex) -> Complex {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

impl SeaModel {
    /// Compiles the response coefficients: per component of amplitude a and
    /// heading β (its direction in the hull's frame), `a·X(ω, β)` of the
    /// hull's response ([`HullResponse::rao`]) with the component's phase at
    /// the hull's origin, and `a` for the elevation there.
    pub fn new(field: WaveField, response: impl Into<HullResponse>, ramp_s: f64) -> Self {
        let response = response.into();
        let compiled = CompiledHull::new(&compile_hull(&field, &response, [0.0, 0.0], 0.0));
        Self {
            field,
            response,
            ramp_s,
            compiled,
            supply: None,
        }
    }

    /// The same sea with a second hull (the supply vessel) at a world
    /// position and heading, with its own response to the same waves.
    pub fn with_supply(
        mut self,
        response: impl Into<HullResponse>,
        placement: HullPlacement,
    ) -> Self {
        let response = response.into();
        let own = compile_hull(
            &self.field,
            &response,
            placement.position_m,
            placement.heading_rad,
        );
        let shifted: Vec<ComponentResponse> = own
            .iter()
            .zip(&self.field.components)
            .map(|(c, wave)| {
                // the crane vessel's phase is the component's own (it sits at the origin)
                let turn = (c.phase - wave.phase_rad).sin_cos();
                let turn = (turn.1, turn.0);
                ComponentResponse {
                    phase: wave.phase_rad,
                    channels: c.channels.map(|z| mul(z, turn)),
                    ..*c
                }
            })
            .collect();
        self.supply = Some(SupplyHull {
            response,
            placement,
            compiled: CompiledHull::new(&shifted),
        });
        self
    }

    /// The supply vessel's placement and response, if the scene has one.
    pub fn supply(&self) -> Option<(&HullResponse, HullPlacement)> {
        self.supply.as_ref().map(|s| (&s.response, s.placement))
    }

    /// The supply vessel's motion at `t_s` (in its own frame), if any.
    pub fn supply_motion(&self, t_s: f64) -> Option<VesselMotion> {
        self.supply
            .as_ref()
            .map(|s| motion_of(&s.compiled, self.ramp(t_s), t_s))
    }

    /// The supply vessel's world pose at `t_s`, if any: at its placement,
    /// turned by its heading, then moved by its six values.
    pub fn supply_pose(&self, t_s: f64) -> Option<glamx::DPose3> {
        let s = self.supply.as_ref()?;
        Some(s.pose(&motion_of(&s.compiled, self.ramp(t_s), t_s)))
    }

    /// The supply vessel's world pose in calm water (its placement), if any.
    pub fn supply_calm_pose(&self) -> Option<glamx::DPose3> {
        let s = self.supply.as_ref()?;
        Some(s.pose(&VesselMotion::default()))
    }

    /// A sampler of both hulls' motions at the steps of `dt_s`.
    pub fn sampler(&self, dt_s: f64) -> SeaSampler {
        // a whole number of steps, at most the interval (0.01 / 0.001 may round below 10)
        let steps = ((SeaSampler::INTERVAL_S / dt_s * (1.0 + 1e-9)).floor() as u64).max(1);
        SeaSampler {
            dt_s,
            steps,
            rotation: self.compiled.rotation(steps as f64 * dt_s),
            span: None,
        }
    }

    /// A still sea.
    pub fn still() -> Self {
        Self::new(WaveField::still(), VesselResponse::default(), 0.0)
    }

    /// True when there are no waves.
    pub fn is_still(&self) -> bool {
        self.field.components.iter().all(|c| c.amplitude_m == 0.0)
    }

    /// The ramp-in factor at `t_s`: a half-cosine from 0 to 1 over `ramp_s`.
    pub fn ramp(&self, t_s: f64) -> f64 {
        if self.ramp_s <= 0.0 || t_s >= self.ramp_s {
            1.0
        } else if t_s <= 0.0 {
            0.0
        } else {
            0.5 - 0.5 * (PI * t_s / self.ramp_s).cos()
        }
    }

    /// The ramp-in factor and its first two time derivatives at `t_s`.
    pub fn ramp_rates(&self, t_s: f64) -> [f64; 3] {
        if self.ramp_s <= 0.0 || t_s >= self.ramp_s {
            [1.0, 0.0, 0.0]
        } else if t_s <= 0.0 {
            [0.0, 0.0, 0.0]
        } else {
            let w = PI / self.ramp_s;
            let (s, c) = (w * t_s).sin_cos();
            [self.ramp(t_s), 0.5 * w * s, 0.5 * w * w * c]
        }
    }

    /// The vessel's motion at `t_s` with its rates and accelerations
    /// (`[motion, rate, acceleration]`); the motion equals
    /// [`SeaModel::vessel_motion`]'s bit for bit.
    pub fn vessel_motion_rates(&self, t_s: f64) -> [VesselMotion; 3] {
        ramped(
            &hull_sums::<true>(&self.compiled, &self.compiled.phasors_at(t_s)),
            self.ramp_rates(t_s),
        )
    }

    /// The vessel's motion at `t_s`.
    pub fn vessel_motion(&self, t_s: f64) -> VesselMotion {
        motion_of(&self.compiled, self.ramp(t_s), t_s)
    }

    /// The wave elevation at the crane vessel's origin at `t_s` (ramp included) [m].
    pub fn wave_elevation_m(&self, t_s: f64) -> f64 {
        let [m, _, _] = hull_sums::<false>(&self.compiled, &self.compiled.phasors_at(t_s));
        m[ELEVATION] * self.ramp(t_s)
    }

    /// A hull frame's pose for a motion (the crane vessel's world pose):
    /// translation by surge, sway and heave, rotation
    /// `R = R_z(yaw)·R_y(pitch)·R_x(roll)`.
    pub fn vessel_pose(motion: &VesselMotion) -> glamx::DPose3 {
        use glam::{DQuat, DVec3};
        let rotation = DQuat::from_rotation_z(motion.yaw_rad)
            * DQuat::from_rotation_y(motion.pitch_rad)
            * DQuat::from_rotation_x(motion.roll_rad);
        glamx::DPose3::from_parts(
            DVec3::new(motion.surge_m, motion.sway_m, motion.heave_m),
            rotation,
        )
    }

    /// One component's six DOF coefficients at the crane vessel (`a·X`), for tests.
    pub fn component_response(&self, index: usize) -> Option<[Complex; DOFS]> {
        self.compiled.component(index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// The worst differences of a sampler from the exact sea over `steps`,
    /// relative to the largest exact value, per order (motion, rate,
    /// acceleration of the crane vessel; the supply vessel's position).
    fn sampler_error(sea: &SeaModel, dt: f64, steps: u64) -> [f64; 4] {
        let mut sampler = sea.sampler(dt);
        let (mut worst, mut size) = ([0.0f64; 4], [0.0f64; 4]);
        for k in 0..steps {
            let s = sampler.at(sea, k);
            let exact = sea.vessel_motion_rates(k as f64 * dt);
            for (order, (a, b)) in s.vessel.iter().zip(&exact).enumerate() {
                for (x, y) in a.dofs().into_iter().zip(b.dofs()) {
                    worst[order] = worst[order].max((x - y).abs());
                    size[order] = size[order].max(y.abs());
                }
            }
            let eta = sea.wave_elevation_m(k as f64 * dt);
            worst[0] = worst[0].max((s.wave_elevation_m - eta).abs());
            let supply = sea.supply_pose(k as f64 * dt).expect("supply");
            let got = s.supply.expect("supply");
            worst[3] = worst[3].max((got.pose.translation - supply.translation).length());
            size[3] = size[3].max(supply.translation.z.abs());
        }
        std::array::from_fn(|o| worst[o] / size[o])
    }

    fn two_hull_sea(hs_m: f64, tp_s: f64, seed: u64) -> SeaModel {
        let field = WaveField::jonswap(&JonswapParams {
            hs_m,
            tp_s,
            gamma: 3.3,
            direction_rad: 0.5,
            spreading_s: 4.0,
            components: 64,
            seed,
        });
        SeaModel::new(field, VesselResponse::default(), 5.0).with_supply(
            VesselResponse::default(),
            HullPlacement {
                position_m: [10.0, -30.0],
                heading_rad: 0.3,
            },
        )
    }

    #[test]
    fn the_sampler_is_the_exact_sea_and_a_function_of_the_step_alone() {
        // the quintic between exact sums every 10 ms, through the ramp-in, a
        // re-anchoring (t = 1 s) and on: far below any physical effect, yet a
        // linear or cubic interpolation (or a wrong coefficient) fails it
        for (hs_m, tp_s, seed, dt) in [
            (3.0, 8.0, 9, 1e-3),
            (2.0, 4.0, 3, 1e-3),
            (2.0, 4.0, 3, 4e-4),
        ] {
            let sea = two_hull_sea(hs_m, tp_s, seed);
            let err = sampler_error(&sea, dt, (2.6 / dt) as u64);
            eprintln!("Hs {hs_m} m Tp {tp_s} s dt {dt}: relative errors {err:?}");
            for (o, e) in err.iter().enumerate() {
                assert!(
                    *e < 1e-9,
                    "order {o} differs from the exact sea by {e} (relative)"
                );
            }
        }
        // the supply hull in the crane vessel's phases is the hull in its own
        // phases (its position's phase shift folded into its coefficients)
        let sea = two_hull_sea(3.0, 8.0, 9);
        let (response, placement) = sea.supply().expect("supply");
        let own = CompiledHull::new(&compile_hull(
            &sea.field,
            response,
            placement.position_m,
            placement.heading_rad,
        ));
        for t in [0.3, 7.0, 41.5, 600.25] {
            let a = motion_of(&own, sea.ramp(t), t);
            let b = sea.supply_motion(t).expect("supply");
            for (x, y) in a.dofs().into_iter().zip(b.dofs()) {
                assert!(
                    (x - y).abs() < 1e-12 * (1.0 + x.abs()),
                    "t = {t}: {x} vs {y}"
                );
            }
            assert!(t < 5.0 || a.heave_m.abs() > 1e-3, "a real sea at t = {t}");
        }
        // a fresh sampler jumping straight to a step gives the same bits
        let dt = 1e-3;
        let mut sequential = sea.sampler(dt);
        let mut kept = Vec::new();
        for k in 0..2600u64 {
            let s = sequential.at(&sea, k);
            if k % 613 == 0 || k == 2000 || k == 1999 {
                kept.push((
                    k,
                    s.vessel[1].roll_rad,
                    s.supply.expect("supply").pose.translation.z,
                ));
            }
        }
        for (k, roll_rate, z) in kept {
            let s = sea.sampler(dt).at(&sea, k);
            assert_eq!(
                s.vessel[1].roll_rad.to_bits(),
                roll_rate.to_bits(),
                "step {k}"
            );
            assert_eq!(
                s.supply.expect("supply").pose.translation.z.to_bits(),
                z.to_bits()
            );
        }
    }

    #[test]
    fn still_water_is_still() {
        let s = SeaModel::still();
        for t in [0.0, 1.0, 100.0] {
            assert_eq!(s.vessel_motion(t), VesselMotion::default());
            assert_eq!(s.field.elevation_m(3.0, 4.0, t), 0.0);
        }
    }

    #[test]
    fn regular_wave_elevation_hand_value() {
        // η = a·cos(ωt − k·(x cos β + y sin β) + φ)
        let (w, phase, beta) = (TAU / 8.0, 0.7, 0.4_f64);
        let f = WaveField::regular(2.0, 8.0, beta, phase);
        let k = w * w / G;
        assert!((f.elevation_m(0.0, 0.0, 0.0) - phase.cos()).abs() < 1e-12);
        let (x, y, t) = (10.0, -3.0, 2.0);
        let want = (w * t - k * (x * beta.cos() + y * beta.sin()) + phase).cos();
        assert!((f.elevation_m(x, y, t) - want).abs() < 1e-12);
    }

    #[test]
    fn the_parametric_heave_at_resonance_lags_its_wave_a_quarter_period() {
        // a regular 2 m beam wave at the heave natural period (7.5 s, ζ 0.25):
        // heave = a·sinc(kB/2)/(2ζ)·sin ωt = +1.834·sin ωt against η = cos ωt
        let (w, r) = (TAU / 7.5, VesselResponse::default());
        let sea = SeaModel::new(WaveField::regular(2.0, 7.5, FRAC_PI_2, 0.0), r, 0.0);
        let k = w * w / G;
        let x = k * r.beam_m / 2.0;
        let amp = x.sin() / x / (2.0 * r.heave.damping_ratio);
        assert!((amp - 1.834).abs() < 1e-3, "{amp}");
        for t in [0.0, 1.0, 1.875, 3.3, 100.0] {
            let h = sea.vessel_motion(t).heave_m;
            assert!(
                (h - amp * (w * t).sin()).abs() < 1e-9,
                "heave({t}) = {h}, a causal response {}",
                amp * (w * t).sin()
            );
        }
        // and sway follows the water's excursion, a·sinc·sin ωt, a quarter period behind η
        let sway = sea.vessel_motion(1.0).sway_m;
        assert!(
            (sway - x.sin() / x * (w * 1.0).sin()).abs() < 1e-9,
            "{sway}"
        );
    }

    #[test]
    fn oscillator_transfer_at_resonance_and_static() {
        let d = DofResponse {
            natural_period_s: 10.0,
            damping_ratio: 0.1,
        };
        let (re, im) = d.transfer(1e-6);
        assert!((re - 1.0).abs() < 1e-9 && im.abs() < 1e-6);
        let (re, im) = d.transfer(TAU / 10.0);
        assert!(
            re.abs() < 1e-12 && (im + 5.0).abs() < 1e-9,
            "|H| = 1/(2ζ) at resonance, lagging 90°"
        );
    }

    #[test]
    fn same_seed_same_sea_other_seed_other_sea() {
        let p = JonswapParams {
            hs_m: 2.0,
            tp_s: 8.0,
            gamma: 3.3,
            direction_rad: 0.3,
            spreading_s: 4.0,
            components: 64,
            seed: 7,
        };
        let a = WaveField::jonswap(&p);
        assert_eq!(a, WaveField::jonswap(&p));
        assert_ne!(a, WaveField::jonswap(&JonswapParams { seed: 8, ..p }));
        // the spectrum's m0 is the elevation's variance in the time domain:
        // an hour of the surface at one point, sampled every 0.1 s
        let n = 36_000;
        let var = (0..n)
            .map(|k| a.elevation_m(0.0, 0.0, k as f64 * 0.1).powi(2))
            .sum::<f64>()
            / n as f64;
        assert!(
            (var / a.m0_m2() - 1.0).abs() < 0.05,
            "variance {var} m² against m0 {} m²",
            a.m0_m2()
        );
    }
}
