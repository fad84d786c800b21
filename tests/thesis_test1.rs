//! Guarantees the thesis' Test #1 bench behaves as the hydraulics spec says:
//! the piston lifts during the +0.6 hold, lowers during the −0.5 hold, comes to
//! rest, conserves oil volume, and runs bit-for-bit the same every time.

use std::path::PathBuf;

use cranetwin::app::{RunRequest, run};
use cranetwin::sim::Signals;

fn scene() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/thesis_test1.toml")
}

fn run_test1() -> Signals {
    let outcome = run(&RunRequest {
        scene: scene(),
        ..RunRequest::default()
    })
    .expect("Test #1 runs");
    outcome.signals
}

fn at(signals: &Signals, column: &str, t: f64) -> f64 {
    let j = signals.column_index(column).expect("column exists");
    let i = (t / 0.01).round() as usize;
    assert!((signals.row(i)[0] - t).abs() < 1e-9, "row {i} is t = {t}");
    signals.row(i)[j]
}

#[test]
fn piston_lifts_lowers_and_comes_to_rest() {
    let s = run_test1();
    assert_eq!(s.len(), 12001, "one row every 10 ms from 0 to 120 s");
    let header: Vec<&str> = s.columns().iter().map(String::as_str).collect();
    assert_eq!(
        header,
        [
            "t",
            "main_u_cmd",
            "main_u",
            "main_p_a",
            "main_p_b",
            "main_q_a",
            "main_q_b",
            "main_x",
            "main_v",
            "main_f"
        ]
    );
    // parked on the lower end stop until the ramp starts
    assert!(at(&s, "main_x", 5.0).abs() < 1e-3);
    // +0.6 hold (15–55 s): lifts
    let (x15, x55) = (at(&s, "main_x", 15.0), at(&s, "main_x", 55.0));
    assert!(x55 - x15 > 0.2, "lifts during the +0.6 hold: {x15} → {x55}");
    // −0.5 hold (65–95 s): lowers
    let (x65, x95) = (at(&s, "main_x", 65.0), at(&s, "main_x", 95.0));
    assert!(
        x65 - x95 > 0.15,
        "lowers during the −0.5 hold: {x65} → {x95}"
    );
    // comes to rest after the valve closes, held by the trapped oil above the end stop
    let (x110, x120) = (at(&s, "main_x", 110.0), at(&s, "main_x", 120.0));
    assert!((x120 - x110).abs() < 1e-5, "at rest: {x110} → {x120}");
    assert!(at(&s, "main_v", 120.0).abs() < 1e-6);
    assert!(
        x120 > 0.01,
        "it stops where the valve closed, not on the end stop"
    );
    // the load is carried: piston force balances 400 kN at rest
    assert!((at(&s, "main_f", 120.0) - 4.0e5).abs() < 1e3);
    // no chamber rises above the supply: nothing in the circuit can pump it higher
    for col in ["main_p_a", "main_p_b"] {
        let p = s.column(col).expect("column");
        let max = p.iter().copied().fold(f64::MIN, f64::max);
        assert!(max <= 250.0e5 + 1.0, "{col} peaks at {max} Pa");
    }
}

/// The same bench at a 10 µs hydraulic step (ten times finer), computed here.
fn fine_step_reference() -> Signals {
    let text = std::fs::read_to_string(scene())
        .expect("scene")
        .replace("hydraulic_step_s = 1.0e-4", "hydraulic_step_s = 1.0e-5");
    assert!(text.contains("1.0e-5"), "the scene's step was replaced");
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("fine.toml");
    std::fs::write(&path, text).expect("write");
    run(&RunRequest {
        scene: path,
        ..RunRequest::default()
    })
    .expect("the fine-step reference runs")
    .signals
}

#[test]
fn matches_a_fine_step_solution_within_the_error_budget() {
    // the error budget of the default scheme (RK4 at 100 µs) against RK4 at
    // 10 µs: stroke within 0.1 mm RMS, pressures within 1.5 bar RMS, and at the
    // phase boundaries of the ramp each value within a few times that
    let (s, r) = (run_test1(), fine_step_reference());
    assert_eq!(s.len(), r.len());
    let rms = |c: &str| {
        let (a, b) = (s.column(c).expect("col"), r.column(c).expect("col"));
        (a.iter().zip(&b).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
    };
    assert!(rms("main_x") < 1e-4, "stroke RMS error {} m", rms("main_x"));
    for c in ["main_p_a", "main_p_b"] {
        assert!(rms(c) < 1.5e5, "{c} RMS error {} bar", rms(c) / 1e5);
    }
    for t in [10.0, 15.0, 35.0, 55.0, 65.0, 80.0, 95.0, 105.0, 120.0] {
        let (x, xr) = (at(&s, "main_x", t), at(&r, "main_x", t));
        assert!((x - xr).abs() < 3e-4, "x({t}) = {x} vs fine-step {xr}");
        let (p, pr) = (at(&s, "main_p_a", t), at(&r, "main_p_a", t));
        assert!((p - pr).abs() < 5e5, "p_A({t}) = {p} vs fine-step {pr}");
    }
    // and the solution is not trivially flat: the lift is there in both
    assert!(at(&r, "main_x", 55.0) - at(&r, "main_x", 15.0) > 0.2);
}

#[test]
fn oil_volume_is_conserved_during_the_lift() {
    // ∫Q_A dt = A·Δx + V_A·Δp_A/β over 20–50 s (trapezoid on 10 ms rows).
    let s = run_test1();
    let area_a = std::f64::consts::PI / 4.0 * 0.28 * 0.28;
    let (i0, i1) = (2000, 5000);
    let q = s.column("main_q_a").expect("q_a");
    let x = s.column("main_x").expect("x");
    let p = s.column("main_p_a").expect("p_a");
    let inflow: f64 = (i0..i1).map(|i| 0.5 * (q[i] + q[i + 1]) * 0.01).sum();
    let swept = area_a * (x[i1] - x[i0]);
    let compressed = (0.01 + area_a * x[i1]) * (p[i1] - p[i0]) / 1.2e9;
    let rel = (inflow - swept - compressed).abs() / swept;
    assert!(
        rel < 0.02,
        "inflow {inflow} vs swept {swept} + compressed {compressed}: {rel}"
    );
}

#[test]
fn two_runs_give_identical_bytes() {
    assert_eq!(run_test1().to_csv(), run_test1().to_csv());
}
