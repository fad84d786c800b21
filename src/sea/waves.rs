//! The wave field: seeded Airy components, still, regular or JONSWAP with
//! directional spreading, and the elevation they sum to.
#[allow(clippy::wildcard_imports)]
use super::*;

/// One Airy (linear, deep-water) component: `a·cos(ωt − k·(x cosβ + y sinβ) + φ)`,
/// β the direction it travels to (from +x towards +y).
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

    /// A regular wave of height H (crest to trough) and period T, with phase
    /// φ at the origin: `η(0, 0, t) = H/2·cos(ωt + φ)`.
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
                // the draw of the earlier convention a·cos(k·x − ωt + φ'), as φ = −φ':
                // the same surface, so seeds keep their seas
                let phase_rad = -TAU * rng.random::<f64>();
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
                    * (c.omega_rad_s * t_s - c.wavenumber_per_m * (x_m * co + y_m * s)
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
pub(super) fn spread_sample(rng: &mut rand_chacha::ChaCha8Rng, s: f64) -> f64 {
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
