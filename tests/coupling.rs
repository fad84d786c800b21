//! The coupling of the oil columns and the mechanics, pinned to a monolithic
//! fine-step solution of the same equations written here, independently of
//! the stepper: the crane's joints, their rates and every unit's
//! `[y, ẏ, p_A, p_B]` in one state vector, integrated together by RK4 at
//! 20 µs (the crane's equations from `Mechanics` as a function, the units'
//! rates from `hydraulics::actuator_rates`, the force of each unit at every
//! stage). The stepper at its default steps (1 ms mechanics, the scene's
//! hydraulic step) must follow it; the staggered coupling it replaced (the
//! oil moved along the step's start rate) grew the knuckle's oscillation by
//! ≈ ω²·h/4 a second and fails these bounds by orders of magnitude.

mod common;

use cranetwin::hydraulics::{ActuatorParams, actuator_rates, floor_pressures};
use cranetwin::mechanics::{Mechanics, still_vessel_pose};
use cranetwin::model::{CraneModel, Model, Plant, UnitModel};
use cranetwin::sim::Signals;

/// The coupled crane in one state vector (no hoist, calm water, ideal supply).
struct Monolithic {
    model: Model,
    crane: CraneModel,
    mechanics: Mechanics,
    units: Vec<UnitModel>,
    params: Vec<ActuatorParams>,
}

impl Monolithic {
    fn new(model: Model) -> Self {
        let Plant::Crane(crane) = &model.plant else {
            panic!("a crane scene")
        };
        let crane = (**crane).clone();
        assert!(crane.load.is_none(), "the reference has no hoist");
        assert!(
            model.hpu.pump.is_none(),
            "the reference has the ideal supply"
        );
        let mechanics = Mechanics::new(&crane, 1e-3, still_vessel_pose(), None).expect("crane");
        let units: Vec<UnitModel> = crane.units().collect();
        let params = units
            .iter()
            .map(|u| model.actuators[crane.drives[u.drive].actuator].params)
            .collect();
        Self {
            model,
            crane,
            mechanics,
            units,
            params,
        }
    }

    /// The initial state vector: q, q̇, then each unit's `[y, ẏ, p_A, p_B]`.
    fn initial(&self) -> Vec<f64> {
        let (q, qd) = self.mechanics.joints();
        let mut y: Vec<f64> = q.iter().chain(&qd).copied().collect();
        for u in &self.units {
            let a = &self.model.actuators[self.crane.drives[u.drive].actuator];
            y.extend([0.0, 0.0, a.initial_pressure_a_pa, a.initial_pressure_b_pa]);
        }
        y
    }

    /// Commands held over each 1 ms (the PLC's cycle, as the stepper holds them).
    fn commands(&self, t_s: f64) -> Vec<f64> {
        let held = (t_s / 1e-3 + 1e-9).floor() * 1e-3;
        self.units
            .iter()
            .map(|u| {
                self.model.actuators[self.crane.drives[u.drive].actuator]
                    .command
                    .at(held)
            })
            .collect()
    }

    fn rates(&mut self, y: &[f64], commands: &[f64]) -> Vec<f64> {
        self.mechanics
            .set_joints([y[0], y[1], y[2]], [y[3], y[4], y[5]]);
        let mut dy = vec![0.0; y.len()];
        let mut forces = Vec::new();
        for (i, (u, p)) in self.units.iter().zip(&self.params).enumerate() {
            let (x, v) = self.mechanics.unit_kinematics(u);
            let s = [y[6 + 4 * i], y[7 + 4 * i], y[8 + 4 * i], y[9 + 4 * i]];
            let (r, sample) = actuator_rates(p, &self.model.hpu, &s, commands[i], x, v);
            dy[6 + 4 * i..10 + 4 * i].copy_from_slice(&r);
            forces.push(sample.force);
        }
        let qdd = self
            .mechanics
            .joint_accelerations(self.units.iter().copied(), &forces);
        dy[..3].copy_from_slice(&y[3..6]);
        dy[3..6].copy_from_slice(&qdd);
        dy
    }

    /// RK4 at `dt_s` to `t_end_s`; a row (t, each unit's stroke, p_A, p_B) every 10 ms.
    fn solve(&mut self, dt_s: f64, t_end_s: f64) -> Vec<Vec<f64>> {
        let mut y = self.initial();
        let steps = (t_end_s / dt_s).round() as u64;
        let per_row = (0.01 / dt_s).round() as u64;
        let mut rows = Vec::new();
        let axpy = |y: &[f64], h: f64, k: &[f64]| -> Vec<f64> {
            y.iter().zip(k).map(|(a, b)| a + h * b).collect()
        };
        for step in 0..=steps {
            if step % per_row == 0 {
                rows.push(self.row(step as f64 * dt_s, &y));
            }
            if step == steps {
                break;
            }
            let commands = self.commands(step as f64 * dt_s);
            let k1 = self.rates(&y, &commands);
            let k2 = self.rates(&axpy(&y, 0.5 * dt_s, &k1), &commands);
            let k3 = self.rates(&axpy(&y, 0.5 * dt_s, &k2), &commands);
            let k4 = self.rates(&axpy(&y, dt_s, &k3), &commands);
            for i in 0..y.len() {
                y[i] += dt_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            for i in 0..self.units.len() {
                let h = floor_pressures([y[6 + 4 * i], y[7 + 4 * i], y[8 + 4 * i], y[9 + 4 * i]]);
                y[6 + 4 * i..10 + 4 * i].copy_from_slice(&h);
            }
        }
        rows
    }

    fn row(&mut self, t: f64, y: &[f64]) -> Vec<f64> {
        self.mechanics
            .set_joints([y[0], y[1], y[2]], [y[3], y[4], y[5]]);
        let mut r = vec![t];
        for (i, u) in self.units.iter().enumerate() {
            r.push(self.mechanics.unit_kinematics(u).0);
            r.push(y[8 + 4 * i]);
            r.push(y[9 + 4 * i]);
        }
        r
    }
}

/// The largest difference of each unit's stroke [m] and chamber pressures
/// [Pa] between the stepper's rows and the reference's.
fn largest_differences(
    signals: &Signals,
    names: &[&str],
    reference: &[Vec<f64>],
) -> Vec<(f64, f64)> {
    let col = |c: String| signals.column(&c).unwrap_or_else(|| panic!("column {c}"));
    names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let (x, pa, pb) = (
                col(format!("{n}_x")),
                col(format!("{n}_p_a")),
                col(format!("{n}_p_b")),
            );
            let mut worst = (0.0f64, 0.0f64);
            for (k, r) in reference.iter().enumerate() {
                worst.0 = worst.0.max((x[k] - r[1 + 3 * i]).abs());
                worst.1 = worst
                    .1
                    .max((pa[k] - r[2 + 3 * i]).abs())
                    .max((pb[k] - r[3 + 3 * i]).abs());
            }
            worst
        })
        .collect()
}

/// The operations crane with its jib unfolded, every valve neutral, calm
/// water, the ideal supply (neutral valves draw nothing, so the pump could not
/// differ) and no hoist: the initial pressures are not those that hold the
/// pose, so the oil columns ring at ≈ 8 Hz and the seal friction damps them.
const NEUTRAL_HOLD: &str = r#"
[scene]
name = "neutral_hold"
duration_s = 10.0
[solver]
hydraulic_step_s = 5.0e-4
mechanics_step_s = 1.0e-3
output_interval_s = 0.01
[crane]
initial_main_stroke_m = 1.7
initial_knuckle_stroke_m = 1.6
[actuators.main]
initial_pressure_a_pa = 100.0e5
initial_pressure_b_pa = 10.0e5
[actuators.main.valve]
kv_lpm_per_sqrt_bar = 60.0
[actuators.main.relief]
[actuators.knuckle]
initial_pressure_a_pa = 100.0e5
initial_pressure_b_pa = 10.0e5
[actuators.knuckle.valve]
kv_lpm_per_sqrt_bar = 60.0
[actuators.knuckle.relief]
[actuators.slew.valve]
kv_lpm_per_sqrt_bar = 20.0
[actuators.slew.relief]
"#;

#[test]
fn a_neutral_hold_follows_the_monolithic_solution_and_dies_away() {
    let model = cranetwin::scene::load_str(NEUTRAL_HOLD, std::path::Path::new("neutral.toml"))
        .expect("scene");
    let reference = Monolithic::new(model).solve(2.0e-5, 10.0);
    let signals = common::run_text(NEUTRAL_HOLD, 10.0).expect("runs");
    let worst = largest_differences(&signals, &["main", "knuckle"], &reference);
    // the ringing's amplitude is ~10 mm of stroke and ~100 bar
    for ((x, p), name) in worst.iter().zip(["main", "knuckle"]) {
        assert!(*x < 2.0e-4, "{name} stroke {x} m from the reference");
        assert!(*p < 3.0e5, "{name} pressure {p} Pa from the reference");
    }
    // and it dies away, never growing: each second's knuckle rate RMS below the
    // second's before, under 1 mm/s in the tenth (the decay is the seal
    // friction's: linear while its Coulomb part dominates, then exponential)
    let v = signals.column("knuckle_v").expect("knuckle_v");
    let rms =
        |a: usize, b: usize| (v[a..b].iter().map(|v| v * v).sum::<f64>() / (b - a) as f64).sqrt();
    let seconds: Vec<f64> = (0..10).map(|s| rms(100 * s, 100 * s + 100)).collect();
    assert!(
        seconds[0] > 0.05,
        "the hold rings first: {seconds:?} m/s RMS"
    );
    assert!(
        seconds.windows(2).all(|w| w[1] < w[0]),
        "the ringing grows somewhere: {seconds:?}"
    );
    assert!(seconds[9] < 1e-3, "knuckle still moving: {seconds:?}");
}

/// Test #2's knuckle: the valve stepped fully open at 1 s, the jib unfolds
/// at full speed under the thesis' ideal supply; the first 8 s of the motion.
#[test]
fn test2_knuckle_motion_follows_the_monolithic_solution() {
    let path = common::scene("thesis_test2_knuckle.toml");
    let model = cranetwin::scene::load(&path).expect("scene");
    let reference = Monolithic::new(model).solve(2.0e-5, 8.0);
    let text = std::fs::read_to_string(&path).expect("scene text");
    let signals = common::run_text(&text, 8.0).expect("runs");
    let worst = largest_differences(&signals, &["main", "knuckle"], &reference);
    let moved =
        signals.column("knuckle_x").expect("x")[800] - signals.column("knuckle_x").expect("x")[0];
    assert!(moved > 0.1, "the knuckle moves ({moved} m)");
    for ((x, p), name) in worst.iter().zip(["main", "knuckle"]) {
        assert!(*x < 5.0e-4, "{name} stroke {x} m from the reference");
        assert!(*p < 5.0e5, "{name} pressure {p} Pa from the reference");
    }
}
