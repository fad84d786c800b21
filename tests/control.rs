//! Tool-point kinematics and control against independent values: the
//! kinematics module's tool point is the rapier crane's at many poses; the
//! resolved-rate controller tracks a square and compensates the vessel's
//! motion with the efficiencies the note reports, and with the thesis' valves
//! it saturates and says so.

mod common;

use common::scene;
use cranetwin::app::{RunRequest, run};
use cranetwin::mechanics::kinematics;
use cranetwin::mechanics::reference::RapierCrane;
use cranetwin::mechanics::{Mechanics, geometry, still_vessel_pose};

#[test]
fn kinematics_match_the_rapier_crane_within_a_millimetre() {
    let mut worst: f64 = 0.0;
    for (main, knuckle, slew_deg) in [
        (0.0, 0.0, 0.0),
        (0.5, 1.5, 30.0),
        (1.2, 0.3, -75.0),
        (2.0, 1.0, 140.0),
        (2.5, 2.2, -160.0),
        (3.0, 0.8, 10.0),
    ] {
        let mut c = geometry::reference_crane();
        c.initial_main_stroke_m = main;
        c.initial_knuckle_stroke_m = knuckle;
        c.initial_slew_rad = f64::to_radians(slew_deg);
        // the rapier crane closes its loops with joints: an independent
        // construction of the same pins
        let m = RapierCrane::new(&c, 1e-3, still_vessel_pose()).expect("builds");
        let q = [m.slew().0, m.boom_angle_rad(), m.jib_angle_rad()];
        let p = kinematics::tool_in_vessel(&c, &q);
        let r = m.poses().tool_point_m.to_array();
        let d = (0..3).map(|k| (p[k] - r[k]).powi(2)).sum::<f64>().sqrt();
        worst = worst.max(d);
        // and the twin's chain puts its tool point there too
        let chain = Mechanics::new(&c, 1e-3, still_vessel_pose(), None).expect("builds");
        let r = chain.poses().tool_point_m.to_array();
        let d = (0..3).map(|k| (p[k] - r[k]).powi(2)).sum::<f64>().sqrt();
        worst = worst.max(d);
        // and the strokes through the same pins
        let (xm, xk) = kinematics::strokes(&c, &q);
        assert!((xm - main).abs() < 1e-6 && (xk - knuckle).abs() < 1e-6);
    }
    assert!(worst < 1e-3, "tool point off by {worst} m");
}

fn run_scene(name: &str, duration_s: f64) -> cranetwin::app::RunOutcome {
    run(&RunRequest {
        scene: scene(name),
        duration_s: Some(duration_s),
        ..RunRequest::default()
    })
    .unwrap_or_else(|e| panic!("{e:#}"))
}

#[test]
fn the_tool_point_follows_the_square_within_centimetres() {
    // the whole square: along the vessel by slewing, up by luffing, back, down
    let out = run_scene("tool_point_square.toml", 100.0);
    let t = out.signals.tracking.expect("tracking");
    eprintln!("square: RMS {} m, max {} m", t.rms_norm_m(), t.max_m);
    // the bar: RMS ≤ 5 cm (3.2 cm here; max 12.5 cm as the slew starts)
    assert!(t.rms_norm_m() <= 0.05, "RMS {} m", t.rms_norm_m());
    assert!(t.max_m < 0.2, "max {} m", t.max_m);
    // the commands stay within the valves' range
    for c in ["main_u_cmd", "knuckle_u_cmd", "slew_u_cmd"] {
        let s = out.signals.stats(c).expect("command");
        assert!(s.min >= -1.0 && s.max <= 1.0, "{c}: {s:?}");
    }
    // the target column is the path: the second corner at 27.5 s, and
    // mid-edge at 0.5 m/s (16.25 s: 2.5 s of acceleration at 0.2 m/s² done)
    let time = out.signals.column("t").expect("t");
    let target = out.signals.column("target_x_m").expect("target");
    let at = |s: f64| time.iter().position(|&t| t >= s - 1e-9).expect("row");
    assert!(
        (target[at(27.5)] - -20.0).abs() < 1e-9,
        "{}",
        target[at(27.5)]
    );
    let speed = (target[at(16.3)] - target[at(16.2)]) / 0.1;
    assert!((speed - 0.5).abs() < 1e-6, "cruise {speed} m/s");
    assert!(
        (target[at(6.0)] - (-30.0 + 0.1)).abs() < 1e-9,
        "a·t²/2 after 1 s"
    );
}

#[test]
fn compensation_cancels_most_of_the_vessel_motion_and_the_thesis_valves_saturate() {
    let ops = run_scene("compensation.toml", 40.0);
    let (t, r) = (
        ops.signals.tracking.expect("tracking"),
        ops.reference_tracking.expect("reference"),
    );
    let (v, h) = cranetwin::control::efficiency(&t, &r);
    eprintln!("operations valves: η_v {v}, η_h {h}");
    // the uncompensated tool point moves by decimetres; compensated far less
    assert!(r.rms_m()[2] > 0.3, "uncompensated heave {} m", r.rms_m()[2]);
    assert!(v > 0.95 && h > 0.90, "η_v {v}, η_h {h}");
    assert!(t.saturated == 0, "saturated {} steps", t.saturated);
    // the slew's compression feedforward is what holds it horizontally: the
    // same scene without it lags the slew's load pressure (η_h ≈ 0.85)
    let text = std::fs::read_to_string(scene("compensation.toml")).expect("scene");
    let without = text.replace(
        "slew_compression_feedforward = 0.7",
        "slew_compression_feedforward = 0.0",
    );
    assert_ne!(without, text, "the scene sets the feedforward");
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("compensation_without.toml");
    std::fs::write(&path, without).expect("write");
    let lagging = run(&RunRequest {
        scene: path,
        duration_s: Some(40.0),
        ..RunRequest::default()
    })
    .unwrap_or_else(|e| panic!("{e:#}"));
    let (lv, lh) = cranetwin::control::efficiency(
        &lagging.signals.tracking.expect("tracking"),
        &lagging.reference_tracking.expect("reference"),
    );
    eprintln!("without the compression feedforward: η_v {lv}, η_h {lh}");
    assert!(h > lh + 0.04 && lh < 0.88, "η_h {h} with, {lh} without");
    let thesis = run_scene("compensation_thesis_valves.toml", 40.0);
    let tt = thesis.signals.tracking.expect("tracking");
    let (tv, th) =
        cranetwin::control::efficiency(&tt, &thesis.reference_tracking.expect("reference"));
    eprintln!(
        "thesis valves: η_v {tv}, η_h {th}, saturated {}",
        tt.saturated
    );
    assert!(
        tt.saturated as f64 > 0.5 * tt.samples as f64,
        "thesis valves saturate"
    );
    assert!(tv < v - 0.2, "and compensate worse: {tv} vs {v}");
}
