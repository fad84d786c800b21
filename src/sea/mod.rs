//! Sea state and vessel motion: a wave field as a sum of seeded Airy
//! components (still, regular, or JONSWAP with directional spreading), and the
//! vessel's heave, roll and pitch from it through a parametric RAO model.
//! Everything is a function of simulated time only: same seed, same sea.

use std::f64::consts::{PI, TAU};

use rand::{RngExt, SeedableRng};

/// Gravity [m/s²].
pub const G: f64 = 9.81;

/// One Airy (linear, deep-water) component: `a·cos(k·(x cosθ + y sinθ) − ω t + φ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveComponent {
    /// Amplitude [m].
    pub amplitude_m: f64,
    /// Angular frequency [rad/s].
    pub omega_rad_s: f64,
    /// Wave number k = ω²/g [1/m].
    pub wavenumber_per_m: f64,
    /// Propagation direction, from +x towards +y [rad].
    pub direction_rad: f64,
    /// Phase [rad].
    pub phase_rad: f64,
}

/// JONSWAP sea parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JonswapParams {
    /// Significant wave height Hs = 4√m0 [m].
    pub hs_m: f64,
    /// Peak period [s].
    pub tp_s: f64,
    /// Peak enhancement factor γ [-].
    pub gamma: f64,
    /// Mean propagation direction [rad].
    pub direction_rad: f64,
    /// Spreading exponent s of cos^(2s)((θ − θ0)/2); 0 = long-crested.
    pub spreading_s: f64,
    /// Number of frequency components.
    pub components: usize,
    /// Seed of phases, frequencies within their bins and directions.
    pub seed: u64,
}

/// The JONSWAP spectral density shape S(ω) (unnormalised, Hasselmann's form).
pub fn jonswap_shape(omega: f64, omega_p: f64, gamma: f64) -> f64 {
    if omega <= 0.0 {
        return 0.0;
    }
    let sigma = if omega <= omega_p { 0.07 } else { 0.09 };
    let r = (-(omega - omega_p).powi(2) / (2.0 * sigma * sigma * omega_p * omega_p)).exp();
    G * G * omega.powi(-5) * (-1.25 * (omega_p / omega).powi(4)).exp() * gamma.powf(r)
}

/// The frequency band the JONSWAP synthesis covers, in multiples of ω_p.
pub const JONSWAP_BAND: (f64, f64) = (0.55, 3.5);

/// The wave field.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WaveField {
    /// Components, largest amplitude first.
    pub components: Vec<WaveComponent>,
}

impl WaveField {
    /// Still water.
    pub fn still() -> Self {
        Self::default()
    }

    /// A regular wave of height H (crest to trough) and period T.
    pub fn regular(height_m: f64, period_s: f64, direction_rad: f64, phase_rad: f64) -> Self {
        let omega = TAU / period_s;
        Self {
            components: vec![WaveComponent {
                amplitude_m: height_m / 2.0,
                omega_rad_s: omega,
                wavenumber_per_m: omega * omega / G,
                direction_rad,
                phase_rad,
            }],
        }
    }

    /// An irregular sea from a JONSWAP spectrum: one component per frequency
    /// bin, at a seeded frequency inside the bin (so the record never repeats),
    /// with a seeded phase and a direction drawn from the spreading function;
    /// amplitudes `√(2 S(ω) Δω)` scaled so that 4√m0 = Hs exactly.
    pub fn jonswap(p: &JonswapParams) -> Self {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(p.seed);
        let omega_p = TAU / p.tp_s;
        let (lo, hi) = (JONSWAP_BAND.0 * omega_p, JONSWAP_BAND.1 * omega_p);
        let n = p.components.max(1);
        let d_omega = (hi - lo) / n as f64;
        let mut components: Vec<WaveComponent> = (0..n)
            .map(|i| {
                let omega = lo + (i as f64 + rng.random::<f64>()) * d_omega;
                let phase_rad = TAU * rng.random::<f64>();
                let direction_rad = p.direction_rad + spread_sample(&mut rng, p.spreading_s);
                WaveComponent {
                    amplitude_m: (2.0 * jonswap_shape(omega, omega_p, p.gamma) * d_omega).sqrt(),
                    omega_rad_s: omega,
                    wavenumber_per_m: omega * omega / G,
                    direction_rad,
                    phase_rad,
                }
            })
            .collect();
        let m0: f64 = components
            .iter()
            .map(|c| c.amplitude_m * c.amplitude_m / 2.0)
            .sum();
        let scale = if m0 > 0.0 {
            p.hs_m / (4.0 * m0.sqrt())
        } else {
            0.0
        };
        for c in &mut components {
            c.amplitude_m *= scale;
        }
        components.sort_by(|a, b| b.amplitude_m.total_cmp(&a.amplitude_m));
        Self { components }
    }

    /// Surface elevation η(x, y, t) [m].
    pub fn elevation_m(&self, x_m: f64, y_m: f64, t_s: f64) -> f64 {
        self.components
            .iter()
            .map(|c| {
                let (s, co) = c.direction_rad.sin_cos();
                c.amplitude_m
                    * (c.wavenumber_per_m * (x_m * co + y_m * s) - c.omega_rad_s * t_s
                        + c.phase_rad)
                        .cos()
            })
            .sum()
    }

    /// Zeroth spectral moment Σ a²/2 [m²].
    pub fn m0_m2(&self) -> f64 {
        self.components
            .iter()
            .map(|c| c.amplitude_m * c.amplitude_m / 2.0)
            .sum()
    }
}

/// A direction offset from cos^(2s)(Δ/2) on (−π, π] by rejection sampling.
fn spread_sample(rng: &mut rand_chacha::ChaCha8Rng, s: f64) -> f64 {
    if s <= 0.0 {
        return 0.0;
    }
    loop {
        let d = PI * (2.0 * rng.random::<f64>() - 1.0);
        if rng.random::<f64>() <= (d / 2.0).cos().powf(2.0 * s) {
            return d;
        }
    }
}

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
    /// The oscillator's transfer function H(ω) = 1 / (1 − r² + 2iζr), r = ω/ωn, as (re, im).
    pub fn transfer(&self, omega: f64) -> (f64, f64) {
        let r = omega * self.natural_period_s / TAU;
        let (re, im) = (1.0 - r * r, 2.0 * self.damping_ratio * r);
        let d = re * re + im * im;
        (re / d, -im / d)
    }
}

/// The vessel's response model (RAO parameters and its waterplane size).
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

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-9 { 1.0 } else { x.sin() / x }
}

/// The vessel's motion at an instant (vessel frame at its waterline origin).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VesselMotion {
    /// Heave, up [m].
    pub heave_m: f64,
    /// Roll about x, port side up positive (right-handed about +x) [rad].
    pub roll_rad: f64,
    /// Pitch about y, bow down positive (right-handed about +y) [rad].
    pub pitch_rad: f64,
}

/// Per-component complex response coefficients of heave, roll and pitch: the
/// compiled RAO, so a step costs three cosines per component.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ComponentResponse {
    omega: f64,
    phase: f64,
    heave: (f64, f64),
    roll: (f64, f64),
    pitch: (f64, f64),
}

/// The sea of a scene: its wave field, the vessel's response and the ramp-in.
#[derive(Debug, Clone, PartialEq)]
pub struct SeaModel {
    /// The wave field.
    pub field: WaveField,
    /// The response model.
    pub response: VesselResponse,
    /// The sea ramps in over this time from t = 0 [s] (0: at once).
    pub ramp_s: f64,
    compiled: Vec<ComponentResponse>,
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

/// The supply vessel's compiled response.
#[derive(Debug, Clone, PartialEq)]
struct SupplyHull {
    response: VesselResponse,
    placement: HullPlacement,
    compiled: Vec<ComponentResponse>,
}

impl SupplyHull {
    /// World pose for a motion in its own frame: at its placement, turned by
    /// its heading, then heaved, pitched and rolled.
    fn pose(&self, m: &VesselMotion) -> rapier3d_f64::math::Pose {
        use rapier3d_f64::glamx::{DQuat, DVec3};
        let place = rapier3d_f64::math::Pose::from_parts(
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

/// Both hulls' motions at the steps `t = k·dt` of a run, cheaply: each
/// component's phasor `e^{iψ}` advances by one step as a complex rotation
/// (four products instead of a sine and cosine), re-anchored on exact sines
/// every [`SeaSampler::ANCHOR_STEPS`] steps. The phasor at step k is the
/// anchor's rotated `k mod ANCHOR_STEPS` times, so it depends on k alone, not
/// on which steps were sampled before (a restored run gets the same bits);
/// it differs from the exact sines by a few ulps times that count (< 1e-12).
#[derive(Debug, Clone)]
pub struct SeaSampler {
    dt_s: f64,
    /// Per hull (crane vessel, supply vessel) and component: (sin, cos) of `−ω·dt`.
    rotation: [Vec<(f64, f64)>; 2],
    /// The last sampled step and its phasors (sin ψ, cos ψ) per hull.
    cached: Option<(u64, HullPhasors)>,
}

/// Per hull (crane vessel, supply vessel): each component's (sin ψ, cos ψ).
type HullPhasors = [Vec<(f64, f64)>; 2];

/// Both hulls at one step.
#[derive(Debug, Clone, Copy)]
pub struct SeaSample {
    /// The crane vessel's motion, rates and accelerations.
    pub vessel: [VesselMotion; 3],
    /// The supply vessel's world pose, with one.
    pub supply: Option<rapier3d_f64::math::Pose>,
}

impl SeaSampler {
    /// Steps between exact anchors.
    pub const ANCHOR_STEPS: u64 = 1000;

    fn phasors(&mut self, sea: &SeaModel, k: u64) -> &HullPhasors {
        let follows = matches!(&self.cached, Some((c, _)) if *c + 1 == k && !k.is_multiple_of(Self::ANCHOR_STEPS));
        let fresh = !matches!(&self.cached, Some((c, _)) if *c == k);
        if follows {
            if let Some((c, phasors)) = self.cached.as_mut() {
                for (hull, rot) in phasors.iter_mut().zip(&self.rotation) {
                    for ((s, co), (rs, rc)) in hull.iter_mut().zip(rot) {
                        let (s0, c0) = (*s, *co);
                        *s = s0 * rc + c0 * rs;
                        *co = c0 * rc - s0 * rs;
                    }
                }
                *c = k;
            }
        } else if fresh {
            let anchor = k - k % Self::ANCHOR_STEPS;
            let t = anchor as f64 * self.dt_s;
            let exact = |c: &[ComponentResponse]| -> Vec<(f64, f64)> {
                c.iter()
                    .map(|c| (c.phase - c.omega * t).sin_cos())
                    .collect()
            };
            let supply = sea
                .supply
                .as_ref()
                .map_or(Vec::new(), |s| exact(&s.compiled));
            self.cached = Some((anchor, [exact(&sea.compiled), supply]));
            for j in anchor + 1..=k {
                // the same rotations a run stepping through would make
                let _ = self.phasors(sea, j);
            }
        }
        match &self.cached {
            Some((_, p)) => p,
            None => unreachable!("the phasors were just computed"),
        }
    }

    /// Both hulls at step `k` (t = k·dt) of `sea` (the sea this sampler was made from).
    pub fn at(&mut self, sea: &SeaModel, k: u64) -> SeaSample {
        let t = k as f64 * self.dt_s;
        let (ramp, ramp_rates) = (sea.ramp(t), sea.ramp_rates(t));
        let phasors = self.phasors(sea, k);
        let vessel = rates_from(&sea.compiled, &phasors[0], ramp_rates);
        let supply = sea.supply.as_ref().map(|s| {
            let mut m = VesselMotion::default();
            for (c, (sn, co)) in s.compiled.iter().zip(&phasors[1]) {
                m.heave_m += c.heave.0 * co - c.heave.1 * sn;
                m.roll_rad += c.roll.0 * co - c.roll.1 * sn;
                m.pitch_rad += c.pitch.0 * co - c.pitch.1 * sn;
            }
            s.pose(&VesselMotion {
                heave_m: m.heave_m * ramp,
                roll_rad: m.roll_rad * ramp,
                pitch_rad: m.pitch_rad * ramp,
            })
        });
        SeaSample { vessel, supply }
    }
}

/// Compiles a hull's response coefficients (docs of [`SeaModel::new`]) for a
/// hull at world `position_m` with `heading_rad`: each component's phase is
/// taken at the hull's origin and its direction relative to the heading. The
/// crane vessel is at the origin with heading 0, where both shifts are exactly 0.
fn compile_hull(
    field: &WaveField,
    response: &VesselResponse,
    position_m: [f64; 2],
    heading_rad: f64,
) -> Vec<ComponentResponse> {
    field
        .components
        .iter()
        .map(|c| {
            let (sw, cw) = c.direction_rad.sin_cos();
            let k = c.wavenumber_per_m;
            let phase = c.phase_rad + k * (position_m[0] * cw + position_m[1] * sw);
            let (sb, cb) = (c.direction_rad - heading_rad).sin_cos();
            let att = sinc(k * response.length_m * cb.abs() / 2.0)
                * sinc(k * response.beam_m * sb.abs() / 2.0);
            let a = c.amplitude_m * att;
            // η = Re(a e^{i(φ − ωt)}); ∂η/∂x = Re(i k cosβ · a e^{i(…)}), ∂η/∂y likewise with sinβ.
            // Following the surface: pitch = −∂η/∂x, roll = ∂η/∂y.
            let heave = mul((a, 0.0), response.heave.transfer(c.omega_rad_s));
            let roll = mul((0.0, a * k * sb), response.roll.transfer(c.omega_rad_s));
            let pitch = mul((0.0, -a * k * cb), response.pitch.transfer(c.omega_rad_s));
            ComponentResponse {
                omega: c.omega_rad_s,
                phase,
                heave,
                roll,
                pitch,
            }
        })
        .collect()
}

/// A hull's motion from its compiled response at `t_s`, scaled by the ramp.
fn motion_of(compiled: &[ComponentResponse], ramp: f64, t_s: f64) -> VesselMotion {
    let mut m = VesselMotion::default();
    for c in compiled {
        let (s, co) = (c.phase - c.omega * t_s).sin_cos();
        // Re(z · e^{iψ}) = z.re cos ψ − z.im sin ψ
        m.heave_m += c.heave.0 * co - c.heave.1 * s;
        m.roll_rad += c.roll.0 * co - c.roll.1 * s;
        m.pitch_rad += c.pitch.0 * co - c.pitch.1 * s;
    }
    VesselMotion {
        heave_m: m.heave_m * ramp,
        roll_rad: m.roll_rad * ramp,
        pitch_rad: m.pitch_rad * ramp,
    }
}

/// A hull's motion and its first and second time derivatives at `t_s`, ramp
/// included (the product rule through the ramp). The motion itself is
/// [`motion_of`]'s, bit for bit; the derivatives cost no further sines.
fn motion_rates_of(compiled: &[ComponentResponse], ramp: [f64; 3], t_s: f64) -> [VesselMotion; 3] {
    let phasors: Vec<(f64, f64)> = compiled
        .iter()
        .map(|c| (c.phase - c.omega * t_s).sin_cos())
        .collect();
    rates_from(compiled, &phasors, ramp)
}

/// [`motion_rates_of`] from each component's phasor (sin ψ, cos ψ).
fn rates_from(
    compiled: &[ComponentResponse],
    phasors: &[(f64, f64)],
    ramp: [f64; 3],
) -> [VesselMotion; 3] {
    let mut m = [[0.0; 3]; 3];
    for (c, &(s, co)) in compiled.iter().zip(phasors) {
        let (w, w2) = (c.omega, c.omega * c.omega);
        for (k, z) in [c.heave, c.roll, c.pitch].iter().enumerate() {
            // x = z.re cos ψ − z.im sin ψ with ψ̇ = −ω
            m[0][k] += z.0 * co - z.1 * s;
            m[1][k] += w * (z.0 * s + z.1 * co);
            m[2][k] -= w2 * (z.0 * co - z.1 * s);
        }
    }
    let [r, r1, r2] = ramp;
    let at = |k: usize| {
        [
            m[0][k] * r,
            r1 * m[0][k] + r * m[1][k],
            r2 * m[0][k] + 2.0 * r1 * m[1][k] + r * m[2][k],
        ]
    };
    let (h, ro, p) = (at(0), at(1), at(2));
    std::array::from_fn(|d| VesselMotion {
        heave_m: h[d],
        roll_rad: ro[d],
        pitch_rad: p[d],
    })
}

fn mul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

impl SeaModel {
    /// Compiles the response coefficients. Per component of amplitude a,
    /// wave number k and heading β (wave direction in the vessel frame), the
    /// equilibrium (long-wave) responses are heave a, roll a·k·sin β and pitch
    /// −a·k·cos β with the phase of the slope, each attenuated by
    /// sinc(k·L·|cos β|/2)·sinc(k·B·|sin β|/2) and filtered by its oscillator.
    pub fn new(field: WaveField, response: VesselResponse, ramp_s: f64) -> Self {
        let compiled = compile_hull(&field, &response, [0.0, 0.0], 0.0);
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
    pub fn with_supply(mut self, response: VesselResponse, placement: HullPlacement) -> Self {
        let compiled = compile_hull(
            &self.field,
            &response,
            placement.position_m,
            placement.heading_rad,
        );
        self.supply = Some(SupplyHull {
            response,
            placement,
            compiled,
        });
        self
    }

    /// The supply vessel's placement and response, if the scene has one.
    pub fn supply(&self) -> Option<(&VesselResponse, HullPlacement)> {
        self.supply.as_ref().map(|s| (&s.response, s.placement))
    }

    /// The supply vessel's motion at `t_s` (in its own frame), if any.
    pub fn supply_motion(&self, t_s: f64) -> Option<VesselMotion> {
        self.supply
            .as_ref()
            .map(|s| motion_of(&s.compiled, self.ramp(t_s), t_s))
    }

    /// The supply vessel's world pose at `t_s`, if any: at its placement,
    /// turned by its heading, then heaved, pitched and rolled.
    pub fn supply_pose(&self, t_s: f64) -> Option<rapier3d_f64::math::Pose> {
        let s = self.supply.as_ref()?;
        Some(s.pose(&motion_of(&s.compiled, self.ramp(t_s), t_s)))
    }

    /// The supply vessel's world pose in calm water (its placement), if any.
    pub fn supply_calm_pose(&self) -> Option<rapier3d_f64::math::Pose> {
        let s = self.supply.as_ref()?;
        Some(s.pose(&VesselMotion::default()))
    }

    /// A sampler of both hulls' motions at the steps of `dt_s`.
    pub fn sampler(&self, dt_s: f64) -> SeaSampler {
        let rotation = |c: &[ComponentResponse]| -> Vec<(f64, f64)> {
            c.iter().map(|c| (-c.omega * dt_s).sin_cos()).collect()
        };
        SeaSampler {
            dt_s,
            rotation: [
                rotation(&self.compiled),
                self.supply
                    .as_ref()
                    .map_or(Vec::new(), |s| rotation(&s.compiled)),
            ],
            cached: None,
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
        motion_rates_of(&self.compiled, self.ramp_rates(t_s), t_s)
    }

    /// The vessel's motion at `t_s`.
    pub fn vessel_motion(&self, t_s: f64) -> VesselMotion {
        motion_of(&self.compiled, self.ramp(t_s), t_s)
    }

    /// The vessel frame's world pose for a motion: translation up by heave,
    /// rotation roll about x then pitch about y.
    pub fn vessel_pose(motion: &VesselMotion) -> rapier3d_f64::math::Pose {
        use rapier3d_f64::glamx::{DQuat, DVec3};
        let rotation =
            DQuat::from_rotation_y(motion.pitch_rad) * DQuat::from_rotation_x(motion.roll_rad);
        rapier3d_f64::math::Pose::from_parts(DVec3::new(0.0, 0.0, motion.heave_m), rotation)
    }

    /// Amplitude and phase of one DOF's response to a single component, for tests.
    pub fn component_response(&self, index: usize) -> Option<[(f64, f64); 3]> {
        self.compiled.get(index).map(|c| [c.heave, c.roll, c.pitch])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sampler_is_the_exact_sea_and_a_function_of_the_step_alone() {
        let field = WaveField::jonswap(&JonswapParams {
            hs_m: 3.0,
            tp_s: 8.0,
            gamma: 3.3,
            direction_rad: 0.5,
            spreading_s: 4.0,
            components: 64,
            seed: 9,
        });
        let sea = SeaModel::new(field, VesselResponse::default(), 5.0).with_supply(
            VesselResponse::default(),
            HullPlacement {
                position_m: [10.0, -30.0],
                heading_rad: 0.3,
            },
        );
        let dt = 1e-3;
        let mut sequential = sea.sampler(dt);
        let mut worst: f64 = 0.0;
        let mut kept = Vec::new();
        for k in 0..2600u64 {
            let s = sequential.at(&sea, k);
            let exact = sea.vessel_motion_rates(k as f64 * dt);
            for (a, b) in s.vessel.iter().zip(&exact) {
                worst = worst
                    .max((a.heave_m - b.heave_m).abs())
                    .max((a.roll_rad - b.roll_rad).abs())
                    .max((a.pitch_rad - b.pitch_rad).abs());
            }
            let supply = sea.supply_pose(k as f64 * dt).expect("supply");
            let got = s.supply.expect("supply");
            worst = worst.max((got.translation - supply.translation).length());
            if k % 613 == 0 {
                kept.push((k, s.vessel[1].roll_rad, got.translation.z));
            }
        }
        assert!(worst < 1e-11, "differs from the exact sea by {worst}");
        // a fresh sampler jumping straight to a step gives the same bits
        for (k, roll_rate, z) in kept {
            let s = sea.sampler(dt).at(&sea, k);
            assert_eq!(
                s.vessel[1].roll_rad.to_bits(),
                roll_rate.to_bits(),
                "step {k}"
            );
            assert_eq!(
                s.supply.expect("supply").translation.z.to_bits(),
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
        let f = WaveField::regular(2.0, 8.0, 0.0, 0.0);
        let k = (TAU / 8.0).powi(2) / G;
        assert!((f.elevation_m(0.0, 0.0, 0.0) - 1.0).abs() < 1e-12);
        assert!((f.elevation_m(10.0, 0.0, 2.0) - (k * 10.0 - TAU / 8.0 * 2.0).cos()).abs() < 1e-12);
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
        assert!(
            (4.0 * a.m0_m2().sqrt() - 2.0).abs() < 1e-12,
            "Hs exact by construction"
        );
    }
}
