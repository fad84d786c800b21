//! Guarantees the multibody crane moves by its hydraulics as a crane must:
//! Test #2 reaches full stroke and then holds, the parked crane stays parked,
//! a held pose balances gravity by virtual work, the reduced chain follows the
//! rapier impulse-joint crane it replaced on a moving vessel, runs
//! are bit-identical (also side by side), and a divergent step is caught.

mod common;
#[path = "support/rapier_crane.rs"]
mod rapier_crane;

use common::{col, spread};
use std::path::{Path, PathBuf};
use std::process::Command;

use cranetwin::app::{RunRequest, run};
use cranetwin::mechanics::{Mechanics, still_vessel_pose};
use cranetwin::model::{CraneModel, Model, Plant};
use cranetwin::sim::Signals;

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

fn run_scene(path: &Path, duration_s: Option<f64>) -> Signals {
    match run(&RunRequest {
        scene: path.to_path_buf(),
        duration_s,
        ..RunRequest::default()
    }) {
        Ok(o) => o.signals,
        Err(e) => panic!("{e:#}"),
    }
}

fn scene_text(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).expect("write");
    (dir, path)
}

/// Full stroke within 5 mm at the time an independent solution gives (within
/// 0.5 %), then no creep and no growing oscillation.
///
/// The reference times come from a planar Lagrangian model of the same crane
/// (king fixed, boom and jib as rigid links with the reference masses and
/// inertias, cylinder masses neglected, the same hydraulics), integrated with
/// RK4 at 10 µs: main 243.66 s, knuckle 101.78 s. The twin's reduced-coordinate
/// crane with its cylinder bodies must agree to 0.5 %.
fn reaches_full_stroke_and_holds(
    scene_file: &str,
    actuator: &str,
    stroke_m: f64,
    angle: &str,
    reference_s: f64,
) {
    let s = run_scene(&scene(scene_file), None);
    let t = col(&s, "t");
    let x = col(&s, &format!("{actuator}_x"));
    let v = col(&s, &format!("{actuator}_v"));
    let reached = t
        .iter()
        .zip(&x)
        .find(|(_, x)| **x >= stroke_m - 0.005)
        .map(|(t, _)| *t);
    let Some(t_full) = reached else {
        panic!(
            "{actuator} never reached full stroke; max {}",
            x.iter().copied().fold(f64::MIN, f64::max)
        )
    };
    assert!(
        (t_full - reference_s).abs() / reference_s < 0.005,
        "{actuator} full stroke at {t_full} s; the Lagrangian reference says {reference_s} s"
    );
    let n = t.len();
    let last = |v: &[f64], secs: f64| v[n - (secs / 0.01) as usize..].to_vec();
    // holds still: no creep over the last 30 s, at most 0.1 mm, and at rest
    assert!(
        spread(&last(&x, 30.0)) < 1e-4,
        "{actuator} creeps: {}",
        spread(&last(&x, 30.0))
    );
    assert!(
        last(&v, 10.0).iter().all(|v| v.abs() < 1e-4),
        "{actuator} still moving"
    );
    // no growing oscillation: the last 10 s move no more than the 10 s before
    let a = col(&s, angle);
    let (w1, w2) = (&a[n - 2000..n - 1000], &a[n - 1000..]);
    assert!(
        spread(w2) <= spread(w1) + 1e-9,
        "{angle} oscillation grows: {} → {}",
        spread(w1),
        spread(w2)
    );
    // it stays on the end stop: stroke within 5 mm of full, not beyond 5 mm either
    let xe = x[n - 1];
    assert!((xe - stroke_m).abs() < 0.005, "{actuator} ends at {xe}");
}

#[test]
fn test2_main_boom_reaches_full_stroke_and_holds() {
    reaches_full_stroke_and_holds(
        "thesis_test2_main.toml",
        "main",
        3.07,
        "boom_angle_deg",
        243.66,
    );
}

#[test]
fn test2_knuckle_jib_reaches_full_stroke_and_holds() {
    reaches_full_stroke_and_holds(
        "thesis_test2_knuckle.toml",
        "knuckle",
        2.32,
        "jib_angle_deg",
        101.78,
    );
}

const PARKED: &str = r#"
[scene]
name = "parked"
duration_s = 20.0
[crane]
"#;

#[test]
fn parked_crane_stays_parked() {
    let (_d, path) = scene_text(PARKED);
    let s = run_scene(&path, None);
    assert_eq!(s.len(), 2001);
    // the oil starts at 0 bar, so the loads compress it by a few millimetres of
    // stroke (a few tenths of a degree); then everything is at rest
    for (c, parked, tol) in [
        ("boom_angle_deg", -15.0, 0.5),
        ("jib_angle_deg", -100.0, 0.5),
        ("slew_angle_deg", 0.0, 1e-3),
    ] {
        let v = col(&s, c);
        assert!(
            v.iter().all(|a| (a - parked).abs() < tol),
            "{c} leaves {parked}: {:?}",
            v.last()
        );
        assert!(
            spread(&v[1000..]) < 1e-3,
            "{c} still moving after 10 s: {}",
            spread(&v[1000..])
        );
    }
    for a in ["main", "knuckle"] {
        let x = col(&s, &format!("{a}_x"));
        assert!(
            x.iter().all(|x| x.abs() < 5e-3),
            "{a} stroke moves: {:?}",
            x.last()
        );
        let v = col(&s, &format!("{a}_v"));
        assert!(v[1500..].iter().all(|v| v.abs() < 1e-5), "{a} at rest");
    }
}

fn potential_energy_j(crane: &CraneModel, main_m: f64, knuckle_m: f64) -> f64 {
    let mut c = crane.clone();
    c.initial_main_stroke_m = main_m;
    c.initial_knuckle_stroke_m = knuckle_m;
    Mechanics::new(&c, 1e-3, still_vessel_pose(), None)
        .expect("builds")
        .potential_energy_j()
}

#[test]
fn held_pose_balances_gravity_by_virtual_work() {
    // luff up for 29 s, close the valve, let it settle, then compare the pair's
    // piston force with dPE/dx of the whole crane at the held strokes
    let text = r#"
[scene]
name = "hold"
duration_s = 50.0
[crane]
[actuators.main.command]
program = "table"
points = [[1.0, 0.0], [2.0, 1.0], [29.0, 1.0], [30.0, 0.0]]
"#;
    let (_d, path) = scene_text(text);
    let model: Model = cranetwin::scene::load(&path).expect("valid");
    let Plant::Crane(crane) = &model.plant else {
        panic!("crane")
    };
    let s = run_scene(&path, None);
    let n = s.len() - 1;
    let (x_main, x_knuckle) = (col(&s, "main_x")[n], col(&s, "knuckle_x")[n]);
    let f_main = col(&s, "main_f")[n];
    assert!(x_main > 0.2, "the boom was raised: {x_main}");
    assert!(col(&s, "main_v")[n].abs() < 1e-4, "at rest");
    let h = 1e-4;
    let dpe_dx = (potential_energy_j(crane, x_main + h, x_knuckle)
        - potential_energy_j(crane, x_main - h, x_knuckle))
        / (2.0 * h);
    let rel = (2.0 * f_main - dpe_dx).abs() / dpe_dx;
    assert!(
        rel < 0.02,
        "2·F = {} N vs dPE/dx = {dpe_dx} N ({rel})",
        2.0 * f_main
    );

    // energy: the work of the four piston forces on the mechanism equals the gain
    // in potential energy (the crane starts and ends at rest; friction is inside F)
    let work = |a: &str| {
        let (f, v) = (col(&s, &format!("{a}_f")), col(&s, &format!("{a}_v")));
        (0..n)
            .map(|i| 0.5 * (f[i] * v[i] + f[i + 1] * v[i + 1]) * 0.01)
            .sum::<f64>()
            * 2.0
    };
    let w = work("main") + work("knuckle");
    let (x0m, x0k) = (col(&s, "main_x")[0], col(&s, "knuckle_x")[0]);
    let d_pe = potential_energy_j(crane, x_main, x_knuckle) - potential_energy_j(crane, x0m, x0k);
    assert!(d_pe > 1e4, "the crane was lifted: ΔPE = {d_pe} J");
    let rel = (w - d_pe).abs() / d_pe;
    assert!(rel < 0.03, "piston work {w} J vs ΔPE {d_pe} J ({rel})");
}

/// Steps the reduced-coordinate crane and the rapier impulse-joint reference
/// (the formulation it replaced: 11 bodies, loops closed by joints) side by
/// side on the same moving vessel, each under the same stiff feedback law on
/// its own state (cylinder forces and slew torque tracking slow sines), and
/// returns the largest joint-angle and tool-point differences [rad, m] and the
/// largest excursion of the tool point the sea causes in the reduced crane [m].
fn chain_against_rapier(sea_scene: &str, seconds: f64) -> (f64, f64, f64) {
    use crate::rapier_crane::RapierCrane;
    use cranetwin::mechanics::BaseMotion;
    use cranetwin::model::{Mechanism, Pair};
    let model: Model = cranetwin::scene::load(&scene(sea_scene)).expect("valid");
    let Plant::Crane(crane) = &model.plant else {
        panic!("crane")
    };
    let crane = crane.without_hoist();
    let dt = model.solver.mechanics_step_s;
    let motion = |t: f64| BaseMotion::from_motion(&model.sea.vessel_motion_rates(t));
    let mut chain = Mechanics::new(&crane, dt, motion(0.0), None).expect("chain");
    let mut still = Mechanics::new(&crane, dt, still_vessel_pose(), None).expect("chain");
    let mut rapier = RapierCrane::new(&crane, dt, motion(0.0).pose).expect("rapier");
    let units: Vec<_> = crane.units().collect();
    let x0: Vec<f64> = units.iter().map(|u| chain.unit_kinematics(u).0).collect();
    // per cylinder N/m and N·s/m; slew N·m/rad and N·m·s/rad
    let law = |u: &cranetwin::model::UnitModel, i: usize, t: f64, (x, v): (f64, f64)| {
        let (k, c, amp, w) = match u.mechanism {
            Mechanism::Cylinders(Pair::Main) => (4.0e7, 1.0e7, 0.15, 0.6),
            Mechanism::Cylinders(Pair::Knuckle) => (2.0e7, 4.0e6, 0.12, 0.9),
            _ => (2.0e7, 1.5e7, 0.3, 0.4),
        };
        k * (x0[i] + amp * (w * t).sin() - x) - c * v
    };
    let (mut worst_q, mut worst_tool, mut sea_effect) = (0.0f64, 0.0f64, 0.0f64);
    let steps = (seconds / dt).round() as u64;
    for k in 0..steps {
        let t = k as f64 * dt;
        let f = |m: &dyn Fn(&cranetwin::model::UnitModel) -> (f64, f64)| -> Vec<f64> {
            units
                .iter()
                .enumerate()
                .map(|(i, u)| law(u, i, t, m(u)))
                .collect()
        };
        let fc = f(&|u| chain.unit_kinematics(u));
        let fs = f(&|u| still.unit_kinematics(u));
        let fr = f(&|u| rapier.unit_kinematics(u));
        chain.apply(units.iter().copied(), &fc);
        still.apply(units.iter().copied(), &fs);
        rapier.apply(units.iter().copied(), &fr);
        let next = motion(t + dt);
        chain.set_vessel_motion(next);
        rapier.set_vessel_pose(next.pose);
        chain.step(t);
        still.step(t);
        rapier.step();
        let (q, _) = chain.joints();
        let qr = [
            rapier.slew().0,
            rapier.boom_angle_rad(),
            rapier.jib_angle_rad(),
        ];
        for j in 0..3 {
            worst_q = worst_q.max((q[j] - qr[j]).abs());
        }
        let (pc, pr) = (chain.poses(), rapier.poses());
        worst_tool = worst_tool.max((pc.tool_point_m - pr.tool_point_m).length());
        let in_vessel = pc.vessel.inverse_transform_point(pc.tool_point_m);
        sea_effect = sea_effect.max((in_vessel - still.poses().tool_point_m).length());
    }
    (worst_q, worst_tool, sea_effect)
}

#[test]
fn reduced_chain_follows_the_rapier_impulse_joint_crane_on_a_moving_vessel() {
    // the heavy sea (Hs 6 m, beam): the vessel's motion moves the tool point by
    // decimetres in the vessel frame, through inertia alone
    let (dq, dtool, sea) = chain_against_rapier("heavy_sea.toml", 30.0);
    assert!(
        sea > 0.05,
        "the sea must matter for this to test it: {sea} m"
    );
    eprintln!("joint angles differ by {dq} rad, tool points by {dtool} m, sea effect {sea} m");
    assert!(dq < 1e-4, "joint angles differ by {dq} rad");
    assert!(
        dtool < 2e-3,
        "tool points differ by {dtool} m (sea effect {sea} m)"
    );
}

#[test]
fn runs_are_bit_identical_also_side_by_side() {
    let path = scene("default.toml");
    let reference = run_scene(&path, Some(8.0)).to_csv();
    // two more at once, in two threads of this process: lockstep links must not cross
    let handles: Vec<_> = (0..2)
        .map(|_| {
            let p = path.clone();
            std::thread::spawn(move || run_scene(&p, Some(8.0)).to_csv())
        })
        .collect();
    for h in handles {
        assert!(h.join().expect("thread") == reference, "a run differs");
    }
}

#[test]
fn where_the_hydraulic_task_runs_never_reaches_a_result() {
    // the default scene (sea, pump, hoist with a container) with the task in
    // in the task thread (free: always; adaptive: while a CPU is spare) and
    // computed in the sim's own thread (shared)
    use cranetwin::hydraulics::task::Placement;
    let path = scene("default.toml");
    let run_placed = |placement| match run(&RunRequest {
        scene: path.clone(),
        duration_s: Some(6.0),
        placement: Some(placement),
        ..RunRequest::default()
    }) {
        Ok(o) => o.signals.to_csv(),
        Err(e) => panic!("{placement:?}: {e:#}"),
    };
    let reference = run_placed(Placement::Thread);
    assert!(reference.lines().count() > 500, "a real run");
    assert!(
        run_placed(Placement::SimThread) == reference,
        "the steps computed in the sim's thread differ from the task thread's"
    );
}

#[test]
fn csv_digits_round_every_number_and_nothing_else() {
    let dir = tempfile::tempdir().expect("temp dir");
    let run = |extra: &[&str], name: &str| {
        let csv = dir.path().join(name);
        let out = Command::new(env!("CARGO_BIN_EXE_cranetwin"))
            .arg("run")
            .arg(scene("default.toml"))
            .args(["--duration", "4", "--signals"])
            .arg(&csv)
            .args(extra)
            .output()
            .expect("runs");
        (out, csv)
    };
    let (out, exact) = run(&["--csv-digits", "exact"], "exact.csv");
    assert!(out.status.success());
    // the default is 15 significant digits
    let (out, default) = run(&[], "default.csv");
    assert!(out.status.success());
    let (out, fifteen) = run(&["--csv-digits", "15"], "fifteen.csv");
    assert!(out.status.success());
    let (default, fifteen) = (
        std::fs::read(default).expect("csv"),
        std::fs::read(fifteen).expect("csv"),
    );
    assert!(default == fifteen, "the default is --csv-digits 15");
    let (out, rounded) = run(&["--csv-digits", "6"], "six.csv");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (exact, rounded) = (
        std::fs::read_to_string(exact).expect("csv"),
        std::fs::read_to_string(rounded).expect("csv"),
    );
    assert_eq!(exact.lines().next(), rounded.lines().next(), "same header");
    assert_eq!(exact.lines().count(), rounded.lines().count());
    let mut long_exact = 0;
    for (a, b) in exact.lines().zip(rounded.lines()).skip(1) {
        for (x, y) in a.split(',').zip(b.split(',')) {
            let (xv, yv): (f64, f64) = (x.parse().expect("f64"), y.parse().expect("f64"));
            // the value rounded to 6 significant digits, as a decimal
            assert_eq!(
                yv,
                format!("{xv:.5e}").parse::<f64>().expect("f64"),
                "{x} → {y}"
            );
            let digits = y
                .split('e')
                .next()
                .unwrap_or(y)
                .chars()
                .filter(char::is_ascii_digit)
                .collect::<String>();
            let significant = digits.trim_start_matches('0').trim_end_matches('0').len();
            assert!(significant <= 6, "{y} has {significant} significant digits");
            long_exact += usize::from(x.len() > 12);
        }
    }
    assert!(
        long_exact > 1000,
        "the exact file has long numbers to round"
    );
    assert!(rounded.len() * 10 < exact.len() * 7, "a smaller file");
    // out of range: refused before anything runs
    let (out, csv) = run(&["--csv-digits", "2"], "two.csv");
    assert!(!out.status.success() && !csv.exists());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--csv-digits") && err.contains("3..=17"),
        "{err}"
    );
}

#[test]
fn a_divergent_step_is_stopped_with_the_signals_kept() {
    let text = r#"
[scene]
name = "too_coarse"
duration_s = 20.0
[solver]
mechanics_step_s = 0.025
output_interval_s = 0.025
[crane]
[actuators.main.command]
program = "constant"
value = 1.0
"#;
    let (dir, path) = scene_text(text);
    let csv = dir.path().join("s.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_cranetwin"))
        .arg("run")
        .arg(&path)
        .arg("--signals")
        .arg(&csv)
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("above 2 ms"), "warns about the step: {err}");
    assert!(
        err.contains("diverged at t = ") && err.contains("(step "),
        "{err}"
    );
    let kept = std::fs::read_to_string(&csv).expect("signals kept");
    assert!(kept.lines().count() >= 2 && kept.starts_with("t,boom_angle_deg"));
}
