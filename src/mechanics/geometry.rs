//! Plane geometry of the luffing mechanism: pin-to-pin cylinder lengths as a
//! function of joint angle, and their inverse. Pure functions, no rapier.

use crate::model::{AxialBodyModel, BodyModel, CraneModel, CylinderPairModel};

/// Rotates a plane vector (a, b) by `angle_rad` (counter-clockwise, x towards z).
pub fn rotate(v: [f64; 2], angle_rad: f64) -> [f64; 2] {
    let (s, c) = angle_rad.sin_cos();
    [v[0] * c - v[1] * s, v[0] * s + v[1] * c]
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Main cylinder pin-to-pin length at boom angle θ1 [m].
pub fn main_cylinder_length_m(crane: &CraneModel, boom_angle_rad: f64) -> f64 {
    let p = &crane.main_cylinders;
    let r = rotate(p.rod_pin_m, boom_angle_rad);
    distance(
        [crane.main_pin_m[0] + r[0], crane.main_pin_m[1] + r[1]],
        p.base_pin_m,
    )
}

/// Knuckle cylinder pin-to-pin length at jib angle φ [m].
pub fn knuckle_cylinder_length_m(crane: &CraneModel, jib_angle_rad: f64) -> f64 {
    let p = &crane.knuckle_cylinders;
    let r = rotate(p.rod_pin_m, jib_angle_rad);
    distance([crane.knuckle_pin_x_m + r[0], r[1]], p.base_pin_m)
}

/// The boom and jib angles of the crane's initial strokes, or which stroke
/// the mechanism cannot reach.
pub fn initial_angles(crane: &CraneModel) -> anyhow::Result<(f64, f64)> {
    let theta = boom_angle_for_stroke(crane, crane.initial_main_stroke_m).ok_or_else(|| {
        anyhow::anyhow!(
            "initial main stroke {} m is out of the mechanism's reach",
            crane.initial_main_stroke_m
        )
    })?;
    let phi = jib_angle_for_stroke(crane, crane.initial_knuckle_stroke_m).ok_or_else(|| {
        anyhow::anyhow!(
            "initial knuckle stroke {} m is out of the mechanism's reach",
            crane.initial_knuckle_stroke_m
        )
    })?;
    Ok((theta, phi))
}

/// The angle in `[lo, hi]` at which `length(angle) = target` (bisection; the
/// length is monotonic over a cylinder's working range). `None` if out of reach.
pub fn solve_angle(length: impl Fn(f64) -> f64, target_m: f64, lo: f64, hi: f64) -> Option<f64> {
    let (mut a, mut b) = (lo, hi);
    let (fa, fb) = (length(a) - target_m, length(b) - target_m);
    if fa * fb > 0.0 {
        return None;
    }
    let rising = fb > fa;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        let fm = length(m) - target_m;
        if (fm < 0.0) == rising {
            a = m;
        } else {
            b = m;
        }
        if b - a < 1e-15 {
            break;
        }
    }
    Some(0.5 * (a + b))
}

/// Boom angle θ1 for a main stroke.
pub fn boom_angle_for_stroke(crane: &CraneModel, stroke_m: f64) -> Option<f64> {
    let target = crane.main_cylinders.closed_length_m + stroke_m;
    let start = crane.parked_boom_angle_rad;
    solve_angle(
        |a| main_cylinder_length_m(crane, a),
        target,
        start - 0.5,
        start + 2.5,
    )
}

/// Jib angle φ for a knuckle stroke.
pub fn jib_angle_for_stroke(crane: &CraneModel, stroke_m: f64) -> Option<f64> {
    let target = crane.knuckle_cylinders.closed_length_m + stroke_m;
    let start = crane.parked_jib_angle_rad;
    solve_angle(
        |a| knuckle_cylinder_length_m(crane, a),
        target,
        start - 0.5,
        start + 2.8,
    )
}

/// The smallest lever arm a cylinder may have about its joint [m]: below it
/// the cylinder cannot move the joint (a pin on the joint axis has none).
pub const MIN_LEVER_ARM_M: f64 = 0.05;

/// Checks that a pair's mechanism works over its whole stroke: every stroke in
/// [0, `stroke_m`] is reachable and the cylinder keeps a lever arm
/// `|dL/dθ| ≥ MIN_LEVER_ARM_M` about its joint. Returns what fails, at which stroke.
pub fn check_mechanism(
    crane: &CraneModel,
    pair: crate::model::Pair,
    stroke_m: f64,
) -> Result<(), String> {
    use crate::model::Pair;
    type AngleOf = fn(&CraneModel, f64) -> Option<f64>;
    type LengthAt = fn(&CraneModel, f64) -> f64;
    let (angle, length): (AngleOf, LengthAt) = match pair {
        Pair::Main => (boom_angle_for_stroke, main_cylinder_length_m),
        Pair::Knuckle => (jib_angle_for_stroke, knuckle_cylinder_length_m),
    };
    const SAMPLES: usize = 64;
    for k in 0..=SAMPLES {
        let x = stroke_m * k as f64 / SAMPLES as f64;
        let Some(theta) = angle(crane, x) else {
            return Err(format!("the pins cannot reach a stroke of {x:.3} m"));
        };
        let h = 1e-6;
        let arm = ((length(crane, theta + h) - length(crane, theta - h)) / (2.0 * h)).abs();
        if arm.is_nan() || arm < MIN_LEVER_ARM_M {
            return Err(format!(
                "at a stroke of {x:.3} m the cylinder's lever arm about its joint is {arm:.4} m (at least {MIN_LEVER_ARM_M} m is needed to move it)"
            ));
        }
    }
    Ok(())
}

/// Bore, rod and stroke of the reference main cylinders [m].
pub const REFERENCE_MAIN_CYLINDER_M: (f64, f64, f64) = (0.28, 0.18, 3.07);
/// Bore, rod and stroke of the reference knuckle cylinders [m].
pub const REFERENCE_KNUCKLE_CYLINDER_M: (f64, f64, f64) = (0.22, 0.14, 2.32);

/// The reference crane of `docs/crane.md` (drives bound to actuators 0, 1, 2).
pub fn reference_crane() -> CraneModel {
    let mut crane = CraneModel {
        base_in_vessel_m: [-25.0, -6.0, 6.0],
        king: BodyModel {
            mass_kg: 9548.932,
            com_m: [0.019, -0.029, 1.023],
            inertia_kg_m2: [15537.580, 14993.169, 7026.717],
        },
        boom: BodyModel {
            mass_kg: 12778.219,
            com_m: [8.04374, 0.09635, 0.86496],
            inertia_kg_m2: [7114.726, 438926.984, 437213.616],
        },
        jib: BodyModel {
            mass_kg: 5344.619,
            com_m: [4.29518, 0.0916, 1.33344],
            inertia_kg_m2: [1911.378, 38034.924, 37329.160],
        },
        main_pin_m: [0.0, 4.543126 + 1.097 + 1.000],
        knuckle_pin_x_m: 17.939373,
        tool_point_x_m: 9.548784,
        parked_boom_angle_rad: (-15.0f64).to_radians(),
        parked_jib_angle_rad: (-100.0f64).to_radians(),
        main_cylinders: CylinderPairModel {
            base_pin_m: [0.40, 1.00],
            rod_pin_m: [2.10, -1.00],
            lateral_offset_m: 0.6,
            closed_length_m: 0.0,
            barrel: AxialBodyModel {
                mass_kg: 93.301,
                com_from_pin_m: 1.449,
                axial_inertia_kg_m2: 1.947,
                transverse_inertia_kg_m2: 134.27,
            },
            rod: AxialBodyModel {
                mass_kg: 99.933,
                com_from_pin_m: 0.177,
                axial_inertia_kg_m2: 0.479,
                transverse_inertia_kg_m2: 125.88,
            },
        },
        knuckle_cylinders: CylinderPairModel {
            base_pin_m: [12.50, 0.20],
            rod_pin_m: [0.80, -1.20],
            lateral_offset_m: 0.5,
            closed_length_m: 0.0,
            barrel: AxialBodyModel {
                mass_kg: 47.854,
                com_from_pin_m: 1.144,
                axial_inertia_kg_m2: 0.630,
                transverse_inertia_kg_m2: 46.23,
            },
            rod: AxialBodyModel {
                mass_kg: 50.313,
                com_from_pin_m: 0.141,
                axial_inertia_kg_m2: 0.151,
                transverse_inertia_kg_m2: 42.45,
            },
        },
        initial_main_stroke_m: 0.0,
        initial_knuckle_stroke_m: 0.0,
        initial_slew_rad: 0.0,
        solver_iterations: 4,
        drives: crate::model::CRANE_DRIVES
            .iter()
            .filter(|r| !r.optional)
            .enumerate()
            .map(|(i, r)| crate::model::DriveModel {
                name: r.name.to_string(),
                actuator: i,
                mechanism: r.mechanism,
                count: r.count,
                brake: None,
            })
            .collect(),
        deck: REFERENCE_DECK,
        load: None,
        supply_deck: None,
        structures: None,
    };
    update_closed_lengths(&mut crane);
    crane
}

/// The reference vessel's main deck: 90 × 20 m, 2 m above the waterline
/// (docs/crane.md), friction 0.5 against a payload.
pub const REFERENCE_DECK: crate::model::DeckModel = crate::model::DeckModel {
    length_m: 90.0,
    beam_m: 20.0,
    height_m: 2.0,
    friction: 0.5,
};

/// Recomputes the closed (zero-stroke) lengths from the pins and parked angles.
pub fn update_closed_lengths(crane: &mut CraneModel) {
    crane.main_cylinders.closed_length_m =
        main_cylinder_length_m(crane, crane.parked_boom_angle_rad);
    crane.knuckle_cylinders.closed_length_m =
        knuckle_cylinder_length_m(crane, crane.parked_jib_angle_rad);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_lengths_match_the_reference() {
        let c = reference_crane();
        assert!((c.main_cylinders.closed_length_m - 4.351826).abs() < 1e-6);
        assert!((c.knuckle_cylinders.closed_length_m - 4.191794).abs() < 1e-6);
        assert!((c.main_pin_m[1] - 6.640126).abs() < 1e-12);
    }

    #[test]
    fn strokes_map_to_angles_and_back() {
        let c = reference_crane();
        let parked = boom_angle_for_stroke(&c, 0.0).expect("reachable");
        assert!((parked - c.parked_boom_angle_rad).abs() < 1e-9);
        let full = boom_angle_for_stroke(&c, 3.07).expect("reachable");
        assert!(
            full > parked + 0.5,
            "extending raises the boom: {}",
            full.to_degrees()
        );
        assert!(
            (main_cylinder_length_m(&c, full) - (c.main_cylinders.closed_length_m + 3.07)).abs()
                < 1e-9
        );
        let jib_full = jib_angle_for_stroke(&c, 2.32).expect("reachable");
        assert!(
            jib_full > c.parked_jib_angle_rad + 0.5,
            "extending unfolds the jib"
        );
    }
}
