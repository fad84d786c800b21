//! Tool-point kinematics of the knuckle-boom crane in joint coordinates
//! `q = (ψ slew, θ1 boom, φ jib)`: forward kinematics, the analytic Jacobian
//! and the cylinders' stroke rates per joint rate, from the same pins and
//! lengths the mechanics are built from (one source of truth:
//! [`crate::model::CraneModel`] and [`super::geometry`]).

use super::geometry::{knuckle_cylinder_length_m, main_cylinder_length_m, rotate};
use crate::model::CraneModel;

/// Joint coordinates (ψ, θ1, φ) [rad].
pub type Joints = [f64; 3];

/// Radius s and height z of the tool point in the luffing plane, from the
/// slew bearing [m].
pub fn luffing_plane(crane: &CraneModel, q: &Joints) -> (f64, f64) {
    let (l3, l4) = (crane.knuckle_pin_x_m, crane.tool_point_x_m);
    let (t, tf) = (q[1], q[1] + q[2]);
    (
        crane.main_pin_m[0] + l3 * t.cos() + l4 * tf.cos(),
        crane.main_pin_m[1] + l3 * t.sin() + l4 * tf.sin(),
    )
}

/// Tool point in the vessel frame [m]: `base + (s·cos ψ, s·sin ψ, z)`.
pub fn tool_in_vessel(crane: &CraneModel, q: &Joints) -> [f64; 3] {
    let (s, z) = luffing_plane(crane, q);
    let b = crane.base_in_vessel_m;
    [b[0] + s * q[0].cos(), b[1] + s * q[0].sin(), b[2] + z]
}

/// The Jacobian `∂p/∂q` of the tool point in the vessel frame: rows x, y, z;
/// columns ψ, θ1, φ.
pub fn jacobian(crane: &CraneModel, q: &Joints) -> [[f64; 3]; 3] {
    let (l3, l4) = (crane.knuckle_pin_x_m, crane.tool_point_x_m);
    let (s, _) = luffing_plane(crane, q);
    let (sp, cp) = q[0].sin_cos();
    let (st, ct) = q[1].sin_cos();
    let (stf, ctf) = (q[1] + q[2]).sin_cos();
    let ds_dt = -l3 * st - l4 * stf;
    let dz_dt = l3 * ct + l4 * ctf;
    let ds_df = -l4 * stf;
    let dz_df = l4 * ctf;
    [
        [-s * sp, ds_dt * cp, ds_df * cp],
        [s * cp, ds_dt * sp, ds_df * sp],
        [0.0, dz_dt, dz_df],
    ]
}

/// d(length)/d(angle) of a pin-to-pin distance `|P + R(a)·r − B|` [m/rad].
fn length_rate(p: [f64; 2], r: [f64; 2], b: [f64; 2], angle: f64) -> f64 {
    let rr = rotate(r, angle);
    let d = [p[0] + rr[0] - b[0], p[1] + rr[1] - b[1]];
    let len = d[0].hypot(d[1]);
    // d(R(a)·r)/da = R(a + π/2)·r = (−rr_z, rr_x)
    (d[0] * -rr[1] + d[1] * rr[0]) / len
}

/// Main stroke rate per boom rate, `dx_main/dθ1` [m/rad].
pub fn main_stroke_per_rad(crane: &CraneModel, boom_angle_rad: f64) -> f64 {
    let c = &crane.main_cylinders;
    length_rate(crane.main_pin_m, c.rod_pin_m, c.base_pin_m, boom_angle_rad)
}

/// Knuckle stroke rate per jib rate, `dx_knuckle/dφ` [m/rad].
pub fn knuckle_stroke_per_rad(crane: &CraneModel, jib_angle_rad: f64) -> f64 {
    let c = &crane.knuckle_cylinders;
    length_rate(
        [crane.knuckle_pin_x_m, 0.0],
        c.rod_pin_m,
        c.base_pin_m,
        jib_angle_rad,
    )
}

/// Main and knuckle strokes at a pose [m].
pub fn strokes(crane: &CraneModel, q: &Joints) -> (f64, f64) {
    (
        main_cylinder_length_m(crane, q[1]) - crane.main_cylinders.closed_length_m,
        knuckle_cylinder_length_m(crane, q[2]) - crane.knuckle_cylinders.closed_length_m,
    )
}

/// Damped least squares: `q̇ = Jᵀ·(J·Jᵀ + λ²·I)⁻¹·v`.
pub fn damped_least_squares(j: &[[f64; 3]; 3], v: [f64; 3], lambda: f64) -> [f64; 3] {
    let mut a = [[0.0; 3]; 3];
    for (r, row) in a.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| j[r][k] * j[c][k]).sum::<f64>();
        }
        row[r] += lambda * lambda;
    }
    let w = solve3(&a, v);
    std::array::from_fn(|k| (0..3).map(|r| j[r][k] * w[r]).sum())
}

/// Solves a symmetric positive-definite 3×3 system (Cramer's rule; the
/// damping keeps it well-conditioned).
fn solve3(a: &[[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-300 {
        return [0.0; 3];
    }
    std::array::from_fn(|i| {
        let mut m = *a;
        for (r, row) in m.iter_mut().enumerate() {
            row[i] = b[r];
        }
        det(&m) / d
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::geometry::reference_crane;

    #[test]
    fn jacobian_matches_finite_differences() {
        let c = reference_crane();
        for q in [[0.0, 0.3, -0.8], [1.2, 0.9, -0.2], [-2.0, -0.1, -1.5]] {
            let j = jacobian(&c, &q);
            for k in 0..3 {
                let h = 1e-6;
                let (mut a, mut b) = (q, q);
                a[k] += h;
                b[k] -= h;
                let (pa, pb) = (tool_in_vessel(&c, &a), tool_in_vessel(&c, &b));
                for r in 0..3 {
                    let fd = (pa[r] - pb[r]) / (2.0 * h);
                    assert!(
                        (fd - j[r][k]).abs() < 1e-6,
                        "J[{r}][{k}] {} vs {fd}",
                        j[r][k]
                    );
                }
            }
        }
    }

    #[test]
    fn stroke_rates_match_finite_differences() {
        let c = reference_crane();
        for a in [-0.2, 0.3, 0.9] {
            let h = 1e-6;
            let fd =
                (main_cylinder_length_m(&c, a + h) - main_cylinder_length_m(&c, a - h)) / (2.0 * h);
            assert!((fd - main_stroke_per_rad(&c, a)).abs() < 1e-6);
        }
        for a in [-1.6, -0.9, -0.3] {
            let h = 1e-6;
            let fd = (knuckle_cylinder_length_m(&c, a + h) - knuckle_cylinder_length_m(&c, a - h))
                / (2.0 * h);
            assert!((fd - knuckle_stroke_per_rad(&c, a)).abs() < 1e-6);
        }
    }

    #[test]
    fn damped_least_squares_inverts_a_regular_jacobian() {
        let c = reference_crane();
        let q = [0.4, 0.6, -0.9];
        let j = jacobian(&c, &q);
        let v = [0.1, -0.2, 0.3];
        let qd = damped_least_squares(&j, v, 1e-6);
        for r in 0..3 {
            let back: f64 = (0..3).map(|k| j[r][k] * qd[k]).sum();
            assert!((back - v[r]).abs() < 1e-6, "row {r}: {back} vs {}", v[r]);
        }
    }
}
