//! A run's sampler of both hulls: exact sums every 10 ms, quintics between.
#[allow(clippy::wildcard_imports)]
use super::*;

/// Both hulls' motions at the steps `t = k·dt` of a run, cheaply. The sums
/// over the components are made exactly (with their first and second time
/// derivatives) at the ends of intervals of [`SeaSampler::INTERVAL_S`] or less
/// (a whole number of steps), and each channel is the quintic that matches its
/// value, rate and acceleration at both ends in between: the vessel's motion
/// is band-limited far below 1/h, so the quintic is within 10⁻¹⁰ of the exact
/// sums (module tests), for a polynomial per step instead of a pass over
/// every component. The ramp-in is applied exactly at each step. At the
/// interval ends each component's phasor `e^{iψ}` advances by one interval as
/// a complex rotation, re-anchored on exact sines every
/// [`SeaSampler::REANCHOR_INTERVALS`] intervals, so the sample at step k
/// depends on k alone, not on which steps were sampled before (a restored run
/// gets the same bits).
#[derive(Debug, Clone)]
pub struct SeaSampler {
    pub(super) dt_s: f64,
    /// Steps per interval.
    pub(super) steps: u64,
    /// Per lane: the phasors of a rotation by `ω·h` (one interval).
    pub(super) rotation: Vec<LanePhasors>,
    /// The interval of the last sample.
    pub(super) span: Option<Span>,
}

/// One interval of a [`SeaSampler`].
#[derive(Debug, Clone)]
pub(super) struct Span {
    pub(super) index: u64,
    /// Per hull (crane vessel, supply vessel) and channel: the quintic's
    /// coefficients in s = (t − t₀)/h, of the sums without the ramp.
    pub(super) coefficients: [[[f64; 6]; CHANNELS]; 2],
    /// The phasors at the interval's end (the supply vessel's coefficients
    /// carry its phase shift, so both hulls use these), and the sums there.
    pub(super) end_phasors: Vec<LanePhasors>,
    pub(super) end_sums: HullSums,
}

/// Per hull (crane vessel, supply vessel): the sums of [`hull_sums`] with rates.
pub(super) type HullSums = [Sums; 2];

/// The coefficients in s ∈ [0, 1] of the quintic with value, rate and
/// acceleration `a` at s = 0 and `b` at s = 1 (rates per second, over `h_s`).
pub(super) fn quintic(a: [f64; 3], b: [f64; 3], h_s: f64) -> [f64; 6] {
    let (p0, v0, a0) = (a[0], a[1] * h_s, a[2] * h_s * h_s);
    let (p1, v1, a1) = (b[0], b[1] * h_s, b[2] * h_s * h_s);
    let d = p1 - p0;
    [
        p0,
        v0,
        0.5 * a0,
        10.0 * d - 6.0 * v0 - 4.0 * v1 - 0.5 * (3.0 * a0 - a1),
        -15.0 * d + 8.0 * v0 + 7.0 * v1 + 0.5 * (3.0 * a0 - 2.0 * a1),
        6.0 * d - 3.0 * v0 - 3.0 * v1 - 0.5 * (a0 - a1),
    ]
}

/// A quintic's value and its first and second derivatives in s at `s`.
pub(super) fn quintic_at(c: &[f64; 6], s: f64) -> [f64; 3] {
    let p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
    let v = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
    let a = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
    [p, v, a]
}

/// The supply vessel at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupplySample {
    /// Its world pose.
    pub pose: glamx::DPose3,
    /// Its motion in its own frame.
    pub motion: VesselMotion,
    /// The wave elevation at its origin [m].
    pub wave_elevation_m: f64,
}

/// Both hulls at one step.
#[derive(Debug, Clone, Copy)]
pub struct SeaSample {
    /// The crane vessel's motion, rates and accelerations.
    pub vessel: [VesselMotion; 3],
    /// The wave elevation at the crane vessel's origin [m].
    pub wave_elevation_m: f64,
    /// The supply vessel, with one.
    pub supply: Option<SupplySample>,
}

impl SeaSampler {
    /// The longest interval between exact sums [s].
    pub const INTERVAL_S: f64 = 0.01;
    /// Intervals between exact sines.
    pub const REANCHOR_INTERVALS: u64 = 100;

    /// The sums with rates of both hulls for the phasors `p`.
    pub(super) fn sums(sea: &SeaModel, p: &[LanePhasors]) -> HullSums {
        [
            hull_sums::<true>(&sea.compiled, p),
            sea.supply
                .as_ref()
                .map_or([[0.0; CHANNELS]; 3], |s| hull_sums::<true>(&s.compiled, p)),
        ]
    }

    /// The phasors at the end of interval `i` from those at its start:
    /// exact sines every [`Self::REANCHOR_INTERVALS`] intervals, a rotation
    /// otherwise.
    pub(super) fn next_phasors(
        &self,
        sea: &SeaModel,
        i: u64,
        start: &[LanePhasors],
    ) -> Vec<LanePhasors> {
        let end = i + 1;
        if end.is_multiple_of(Self::REANCHOR_INTERVALS) {
            return sea
                .compiled
                .phasors_at((end * self.steps) as f64 * self.dt_s);
        }
        start
            .iter()
            .zip(&self.rotation)
            .map(|(p, r)| LanePhasors {
                sin: std::array::from_fn(|j| p.sin[j] * r.cos[j] + p.cos[j] * r.sin[j]),
                cos: std::array::from_fn(|j| p.cos[j] * r.cos[j] - p.sin[j] * r.sin[j]),
            })
            .collect()
    }

    /// Interval `i`, made from the previous one's end when it follows it,
    /// else from the last exact sines before it, rotating as a run stepping
    /// through would (the same bits).
    pub(super) fn span(&mut self, sea: &SeaModel, i: u64) -> &Span {
        let (start_phasors, start_sums) = match self.span.take() {
            Some(span) if span.index == i => return self.span.insert(span),
            Some(span) if span.index + 1 == i => (span.end_phasors, span.end_sums),
            _ => {
                let anchor = i - i % Self::REANCHOR_INTERVALS;
                let mut p = sea
                    .compiled
                    .phasors_at((anchor * self.steps) as f64 * self.dt_s);
                for j in anchor..i {
                    p = self.next_phasors(sea, j, &p);
                }
                let sums = Self::sums(sea, &p);
                (p, sums)
            }
        };
        let end_phasors = self.next_phasors(sea, i, &start_phasors);
        let end_sums = Self::sums(sea, &end_phasors);
        let h_s = self.steps as f64 * self.dt_s;
        let coefficients = std::array::from_fn(|hull| {
            std::array::from_fn(|ch| {
                let at = |s: &HullSums| std::array::from_fn(|order| s[hull][order][ch]);
                quintic(at(&start_sums), at(&end_sums), h_s)
            })
        });
        self.span.insert(Span {
            index: i,
            coefficients,
            end_phasors,
            end_sums,
        })
    }

    /// Both hulls at step `k` (t = k·dt) of `sea` (the sea this sampler was made from).
    pub fn at(&mut self, sea: &SeaModel, k: u64) -> SeaSample {
        let t = k as f64 * self.dt_s;
        let (ramp, ramp_rates) = (sea.ramp(t), sea.ramp_rates(t));
        let (steps, dt_s) = (self.steps, self.dt_s);
        let i = k / steps;
        let s = (k - i * steps) as f64 / steps as f64;
        let h_s = steps as f64 * dt_s;
        let span = self.span(sea, i);
        // the sums and their time derivatives at t, per hull
        let sums = |hull: usize| -> Sums {
            let per: [[f64; 3]; CHANNELS] =
                std::array::from_fn(|ch| quintic_at(&span.coefficients[hull][ch], s));
            std::array::from_fn(|order| {
                let scale = [1.0, 1.0 / h_s, 1.0 / (h_s * h_s)][order];
                std::array::from_fn(|ch| per[ch][order] * scale)
            })
        };
        let own = sums(0);
        let vessel = ramped(&own, ramp_rates);
        let supply = sea.supply.as_ref().map(|hull| {
            let [m, _, _] = sums(1);
            let motion = VesselMotion::from_dofs(std::array::from_fn(|d| m[d] * ramp));
            SupplySample {
                pose: hull.pose(&motion),
                motion,
                wave_elevation_m: m[ELEVATION] * ramp,
            }
        });
        SeaSample {
            vessel,
            wave_elevation_m: own[0][ELEVATION] * ramp,
            supply,
        }
    }
}
