//! The target's path: waypoints in time, uniform or rest-to-rest with an
//! acceleration limit.
#[allow(clippy::wildcard_imports)]
use super::*;

/// The share of a segment covered and its rate [1/s] at `tau` of `span`
/// seconds: uniform without an acceleration limit; with one, rest to rest
/// (accelerate at `a`, cruise, decelerate at `a`) over the same time, the
/// cruise speed `v = (a·T − √(a²·T² − 4·a·L))/2` for the segment's length L.
/// A limit the segment cannot meet in its time (`a·T² < 4·L`, refused by the
/// scene compiler) falls back to the triangle of `4·L/T²`.
pub(super) fn segment_progress(
    length_m: f64,
    span: f64,
    tau: f64,
    accel: Option<f64>,
) -> (f64, f64) {
    let uniform = (tau / span, 1.0 / span);
    let Some(a) = accel else {
        return uniform;
    };
    if length_m <= 0.0 {
        return uniform;
    }
    let a = a.max(4.0 * length_m / (span * span));
    let v = (a * span - (a * a * span * span - 4.0 * a * length_m).max(0.0).sqrt()) / 2.0;
    let ramp = v / a;
    let (s, rate) = if tau < ramp {
        (0.5 * a * tau * tau, a * tau)
    } else if tau <= span - ramp {
        (v * (tau - 0.5 * ramp), v)
    } else {
        let left = span - tau;
        (length_m - 0.5 * a * left * left, a * left)
    };
    (s / length_m, rate / length_m)
}

/// The path's point and velocity at `t` in its own frame: piecewise linear,
/// each segment at constant speed or, with `accel` [m/s²], rest to rest.
pub(super) fn path_at(path: &[Waypoint], t: f64, accel: Option<f64>) -> ([f64; 3], [f64; 3]) {
    let Some(first) = path.first() else {
        return ([0.0; 3], [0.0; 3]);
    };
    if t <= first.t_s || path.len() == 1 {
        return (first.position_m, [0.0; 3]);
    }
    for w in path.windows(2) {
        let (a, b) = (w[0], w[1]);
        if t <= b.t_s {
            let span = (b.t_s - a.t_s).max(1e-12);
            let d: [f64; 3] = std::array::from_fn(|k| b.position_m[k] - a.position_m[k]);
            let length = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let (f, rate) = segment_progress(length, span, t - a.t_s, accel);
            return (
                std::array::from_fn(|k| a.position_m[k] + f * d[k]),
                std::array::from_fn(|k| rate * d[k]),
            );
        }
    }
    (path[path.len() - 1].position_m, [0.0; 3])
}

/// The acceleration a path segment of `length_m` needs at least to be
/// covered rest to rest in `span_s` [m/s²].
pub fn segment_min_accel_m_s2(length_m: f64, span_s: f64) -> f64 {
    4.0 * length_m / (span_s * span_s)
}
