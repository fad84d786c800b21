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
    // pressures stay within [0, supply]
    for col in ["main_p_a", "main_p_b"] {
        let p = s.column(col).expect("column");
        assert!(
            p.iter().all(|&p| (0.0..=250.0e5 + 1.0).contains(&p)),
            "{col} in range"
        );
    }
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
