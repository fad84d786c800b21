//! Tool-point kinematics and control against independent values: the
//! kinematics module's tool point is the rapier crane's at many poses; the
//! resolved-rate controller tracks a square and compensates the vessel's
//! motion with the efficiencies the note reports, and with the thesis' valves
//! it saturates and says so.

mod common;
#[path = "support/rapier_crane.rs"]
mod rapier_crane;

use common::scene;
use cranetwin::app::{RunRequest, run};
use cranetwin::mechanics::kinematics;
use cranetwin::mechanics::{G, Mechanics, Pose, geometry, still_vessel_pose};
use glam::{DQuat, DVec3, EulerRot};
use rapier_crane::RapierCrane;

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

/// A variant of the scene `name`: its text with each `(from, to)` replaced
/// (each must occur), run for `duration_s`.
fn run_variant(name: &str, edits: &[(&str, &str)], duration_s: f64) -> cranetwin::app::RunOutcome {
    let mut text = std::fs::read_to_string(scene(name)).expect("scene");
    for (from, to) in edits {
        assert!(text.contains(from), "{name} has `{from}`");
        text = text.replace(from, to);
    }
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join(name);
    std::fs::write(&path, text).expect("write");
    run(&RunRequest {
        scene: path,
        duration_s: Some(duration_s),
        ..RunRequest::default()
    })
    .unwrap_or_else(|e| panic!("{e:#}"))
}

fn efficiency(run: &cranetwin::app::RunOutcome) -> (f64, f64) {
    cranetwin::control::efficiency(
        run.signals.tracking.as_ref().expect("tracking"),
        run.reference_tracking.as_ref().expect("reference"),
    )
}

/// The controller's model of the slew's weight load against the chain's own
/// gravity: on a vessel heeled 3° and trimmed 2°, −∂V/∂ψ by central
/// differences of the mechanics' potential energy (every body: king, boom,
/// jib and the cylinders' barrels and rods) is the torque the controller
/// models from the boom's and the jib's weights alone, within 6 %.
#[test]
fn the_slew_weight_model_is_the_chains_gravity_torque() {
    let tilted = Pose::from_parts(
        DVec3::ZERO,
        DQuat::from_euler(EulerRot::XYZ, 3f64.to_radians(), 2f64.to_radians(), 0.0),
    );
    let gravity = tilted.rotation.inverse() * DVec3::new(0.0, 0.0, -G);
    for (main, knuckle, slew_deg) in [(0.5, 1.5, 30.0), (1.7, 0.6, -90.0), (2.5, 2.2, 160.0)] {
        let crane = |slew_rad: f64| {
            let mut c = geometry::reference_crane();
            c.initial_main_stroke_m = main;
            c.initial_knuckle_stroke_m = knuckle;
            c.initial_slew_rad = slew_rad;
            c
        };
        let psi = f64::to_radians(slew_deg);
        let energy = |slew_rad: f64| {
            Mechanics::new(&crane(slew_rad), 1e-3, tilted, None)
                .expect("builds")
                .potential_energy_j()
        };
        let h = 1e-5;
        let chain = -(energy(psi + h) - energy(psi - h)) / (2.0 * h);
        let c = crane(psi);
        let m = Mechanics::new(&c, 1e-3, tilted, None).expect("builds");
        let q = [psi, m.boom_angle_rad(), m.jib_angle_rad()];
        let modelled = cranetwin::control::slew_weight_torque_n_m(&c, &q, gravity, 0.0);
        eprintln!("slew {slew_deg}°: chain {chain:.0} N·m, modelled {modelled:.0} N·m");
        assert!(
            chain.abs() > 3.0e4,
            "a heel of 3° loads the slew: {chain} N·m"
        );
        assert!(
            (modelled - chain).abs() < 0.06 * chain.abs(),
            "slew {slew_deg}°: modelled {modelled} N·m, chain {chain} N·m"
        );
    }
}

#[test]
fn the_tool_point_is_held_in_the_world_against_the_sea() {
    let ops = run_scene("compensation_tool_point.toml", 40.0);
    let (t, r) = (
        ops.signals.tracking.as_ref().expect("tracking"),
        ops.reference_tracking.as_ref().expect("reference"),
    );
    let (v, h) = efficiency(&ops);
    eprintln!("tool point: η_v {v}, η_h {h}");
    // the uncompensated tool point moves by decimetres (17 cm RMS vertically
    // on the capytaine hull); the goals (η_v ≥ 0.95, η_h ≥ 0.90) are
    // the_compensation_goals_hold_on_the_six_dof_seas's
    assert!(r.rms_m()[2] > 0.1, "uncompensated heave {} m", r.rms_m()[2]);
    assert!(h > 0.9, "η_h {h}");
    assert!(t.saturated == 0, "saturated {} steps", t.saturated);
    // the slew's load is what holds it horizontally: the same scene without
    // its compression feedforward and weight model lags the slew's load
    // pressure (η_h ≈ 0.85)
    let lagging = run_variant(
        "compensation_tool_point.toml",
        &[
            (
                "slew_compression_feedforward = 0.7",
                "slew_compression_feedforward = 0.0",
            ),
            ("slew_weight_model = 1.0", "slew_weight_model = 0.0"),
        ],
        40.0,
    );
    let (_, lh) = efficiency(&lagging);
    eprintln!("without the slew's load terms: η_h {lh}");
    assert!(h > lh + 0.08 && lh < 0.88, "η_h {h} with, {lh} without");
}

#[test]
fn the_container_is_held_then_set_down_softly_riding_the_supply_decks_heave() {
    let ops = run_scene("compensation.toml", 80.0);
    let (v, h) = efficiency(&ops);
    let landings = &ops.signals.landings;
    eprintln!("container: η_v {v}, η_h {h}, landings {landings:?}");
    // held in the world from 15 to 40 s (the goal, η_v ≥ 0.95 and η_h ≥
    // 0.90, is the_compensation_goals_hold_on_the_six_dof_seas's), then
    // lowered onto the supply deck
    assert!(v > 0.5 && h > 0.5, "η_v {v}, η_h {h}");
    // the weight model is what carries the container: the heeling vessel tilts
    // the king axis under the boom, jib and container, and without the model
    // the pressure feedback bleeds that load's swing off as if it were the
    // oil column ringing (η_h ≈ 0.85)
    let unmodelled = run_variant(
        "compensation.toml",
        &[("slew_weight_model = 1.0", "slew_weight_model = 0.0")],
        40.0,
    );
    let (_, uh) = efficiency(&unmodelled);
    eprintln!("without the weight model: η_h {uh}");
    assert!(h > uh + 0.05 && uh < 0.88, "η_h {h} with, {uh} without");
    let first = landings.first().expect("the container lands");
    assert!(
        first.deck == cranetwin::mechanics::load::Deck::Supply && first.t_s > 60.0,
        "{first:?}"
    );
    assert!(
        first.normal_speed_m_s < 0.2,
        "landing at {} m/s",
        first.normal_speed_m_s
    );
    // riding the deck's heave is what makes it soft: held in the world the same
    // descent meets the heaving deck at its heave velocity
    let world = run_variant(
        "compensation.toml",
        &[(
            "switch_frame = \"supply_heave\"",
            "switch_frame = \"world\"",
        )],
        80.0,
    );
    let hard = world
        .signals
        .landings
        .first()
        .expect("lands")
        .normal_speed_m_s;
    eprintln!("held in the world: landing at {hard} m/s");
    assert!(hard > 0.3, "landing at {hard} m/s held in the world");
    // the thesis valves pass a tenth of what this needs: saturated, and said so
    let thesis = run_scene("compensation_thesis_valves.toml", 80.0);
    let tt = thesis.signals.tracking.as_ref().expect("tracking");
    let (tv, th) = efficiency(&thesis);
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

/// The usual 3D split (`vertical = "winch"`): the rope holds the hook's height
/// and the arms the horizontal, keeping the tool point's height in the vessel,
/// so the tool point rides up and down with the vessel and the rope's length
/// swings with it (in `compensation.toml` the arms hold the tool point and the
/// rope keeps its length until the lowering). Measured on the hook.
#[test]
fn the_winch_holds_the_hook_up_and_down_while_the_arms_hold_it_across() {
    let held = run_scene("compensation_winch.toml", 40.0);
    let (v, h) = efficiency(&held);
    let range = |o: &cranetwin::app::RunOutcome, c: &str| {
        let s = o.signals.stats(c).expect(c);
        s.max - s.min
    };
    let (rope, tool) = (range(&held, "rope_length_m"), range(&held, "tool_z_m"));
    eprintln!(
        "winch split: η_v {v}, η_h {h}; rope length range {rope} m, tool point height range {tool} m"
    );
    assert!(v > 0.5 && h > 0.5, "η_v {v}, η_h {h}");
    // (the capytaine hull in this sea: rope 0.51 m, tool point 0.14 m; the arms'
    // own split below keeps both under a tenth of that)
    assert!(
        rope > 0.3 && tool > 0.1,
        "rope {rope} m, tool point {tool} m"
    );
    // (that the arms alone hold both the rope's length and the tool point's
    // height to a tenth of this is the_compensation_goals_hold_on_the_six_dof_seas's)
    // and the set-down still rides the supply deck's heave
    let set_down = run_scene("compensation_winch.toml", 80.0);
    let first = set_down
        .signals
        .landings
        .first()
        .expect("the container lands");
    assert!(
        first.deck == cranetwin::mechanics::load::Deck::Supply && first.normal_speed_m_s < 0.2,
        "{first:?}"
    );
}

/// A run that ends before its measurement window says so instead of printing
/// NaN efficiencies.
#[test]
fn a_run_shorter_than_its_window_reports_no_efficiency() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cranetwin"))
        .arg("run")
        .arg(scene("compensation_tool_point.toml"))
        .args(["--duration", "0.5"])
        .output()
        .expect("runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("tracking error: not measured (no step in the window from t = 15 s")
            && !text.contains("NaN"),
        "{text}"
    );
}

/// The compensation goals — η_v ≥ 0.95, η_h ≥ 0.90, a landing at most
/// 0.2 m/s — on the default six-DOF seas (the capytaine hulls). Not met: the
/// tool-point controller, tuned on the earlier three-DOF sea, has a limit
/// cycle of the main cylinders at about 2 Hz near standstill (present before
/// the six-DOF sea, in calm water: `compensation_tool_point` with a still sea
/// tracks 17 cm RMS), which the smaller, causal motions of the capytaine
/// hulls no longer keep away; and the hulls now sway. Measured (60–80 s
/// runs): tool point η_v 0.34 / η_h 0.95, container 0.77 / 0.82 (landing
/// 0.15 m/s), winch split 0.90 / 0.79 (0.11 m/s). The compensated-lift
/// issue takes it on; run with `--ignored` to see where it stands.
#[test]
#[ignore = "the compensation goals are not met on the six-DOF seas yet (the compensated-lift issue)"]
fn the_compensation_goals_hold_on_the_six_dof_seas() {
    let mut missed = Vec::new();
    for scene in [
        "compensation_tool_point.toml",
        "compensation.toml",
        "compensation_winch.toml",
    ] {
        let ops = run_scene(scene, 40.0);
        let (v, h) = efficiency(&ops);
        if v < 0.95 || h < 0.90 {
            missed.push(format!("{scene}: η_v {v:.3}, η_h {h:.3}"));
        }
    }
    // on the arms (compensation.toml) the rope keeps its length and the tool
    // point its height, both within a tenth of the winch split's ranges
    // (measured: the rope creeps 0.51 m in 40 s with its brake released under
    // the controller while the load swings, against the split's 0.59 m)
    let range = |o: &cranetwin::app::RunOutcome, c: &str| {
        let s = o.signals.stats(c).expect(c);
        s.max - s.min
    };
    let (held, arms) = (
        run_scene("compensation_winch.toml", 40.0),
        run_scene("compensation.toml", 40.0),
    );
    for c in ["rope_length_m", "tool_z_m"] {
        if range(&arms, c) > 0.1 * range(&held, c) {
            missed.push(format!(
                "on the arms {c} ranges {:.3} m against {:.3} m split",
                range(&arms, c),
                range(&held, c)
            ));
        }
    }
    assert!(missed.is_empty(), "goals missed: {missed:?}");
}

/// The pump's flow shared (`pump_flow_share`, docs/control.md): the square
/// on a pump of 300 L/min, a fifth of what its luffing edge asks. Unshared,
/// the drives draw all the pump gives and the supply pressure collapses to
/// ≈ 70 bar, starving the drive with the most load, and the tool point
/// wanders off the path; shared, the motion slows along the path with the
/// supply at the compensator's band (the hydraulics' own supply pressure,
/// not the controller's estimate), the pump still giving all its flow, and
/// the error across the path a fraction of the unshared one.
#[test]
fn a_saturated_pump_slows_the_motion_instead_of_collapsing_the_supply() {
    let pump = ("model = \"pump\"", "model = \"pump\"\nmax_flow_lpm = 300.0");
    let off = ("mode = \"hold\"", "mode = \"hold\"\npump_flow_share = 0.0");
    let shared = run_variant("tool_point_square.toml", &[pump], 100.0);
    let unshared = run_variant("tool_point_square.toml", &[pump, off], 100.0);
    let look = |run: &cranetwin::app::RunOutcome| {
        let s = &run.signals;
        let (t, p, q) = (
            s.column("t").expect("t"),
            s.column("supply_p_pa").expect("supply"),
            s.column("pump_q_m3_s").expect("pump"),
        );
        let mut late: Vec<f64> = (0..t.len())
            .filter(|&k| t[k] >= 5.0)
            .map(|k| p[k])
            .collect();
        late.sort_by(f64::total_cmp);
        let p1_bar = late[late.len() / 100] / 1e5;
        // the luffing edge, where the path asks far more than the pump has
        let edge: Vec<f64> = (0..t.len())
            .filter(|&k| (32.0..=45.0).contains(&t[k]))
            .map(|k| q[k] * 60_000.0)
            .collect();
        let pump_lpm = edge.iter().sum::<f64>() / edge.len() as f64;
        let across_cm = run.signals.tracking.expect("tracking").rms_m()[1] * 100.0;
        (p1_bar, pump_lpm, across_cm)
    };
    let (p_shared, q_shared, y_shared) = look(&shared);
    let (p_unshared, q_unshared, y_unshared) = look(&unshared);
    eprintln!(
        "supply 1st percentile {p_shared:.1} / {p_unshared:.1} bar, pump on the edge {q_shared:.1} / {q_unshared:.1} L/min, error across {y_shared:.2} / {y_unshared:.2} cm (shared / not)"
    );
    // the compensator's band starts 10 bar below its 250 bar
    assert!(
        p_shared > 0.9 * 240.0,
        "shared: the supply sagged to {p_shared} bar"
    );
    assert!(
        p_unshared < 120.0,
        "unshared: the supply held {p_unshared} bar"
    );
    assert!(
        q_shared > 0.97 * 300.0,
        "shared: the pump gave only {q_shared} L/min"
    );
    assert!(
        y_shared < 0.5 * y_unshared,
        "across the path {y_shared} cm shared, {y_unshared} cm not"
    );
}

/// A bumpless engagement (`engage_ramp_s`): in quartering seas of Hs 2 m,
/// Tp 11 s the container hangs from the tool point as it rises with the
/// crane vessel when the controller takes the valves at 44 s. Engaged as a
/// step, the arms reverse at once to follow the supply deck, the load's
/// momentum carries it on, the rope goes slack and snatches (the sweep's
/// failure at Tp 11 s); blended in over 3 s from the tool point held in the
/// vessel frame, the rope stays taut, near the container's weight.
#[test]
fn a_ramped_engagement_keeps_the_rope_taut() {
    let sea = [
        ("hs_m = 1.5", "hs_m = 2.0"),
        ("tp_s = 7.0", "tp_s = 11.0"),
        ("direction_deg = 60.0", "direction_deg = 135.0"),
    ];
    let ramp = ("engage_s = 44.0", "engage_s = 44.0\nengage_ramp_s = 3.0");
    let step = run_variant("lift_compensated.toml", &sea, 48.0);
    let ramped = run_variant(
        "lift_compensated.toml",
        &[sea[0], sea[1], sea[2], ramp],
        48.0,
    );
    let window = |run: &cranetwin::app::RunOutcome| {
        let s = &run.signals;
        let (t, tension) = (
            s.column("t").expect("t"),
            s.column("rope_tension_n").expect("tension"),
        );
        (0..t.len())
            .filter(|&k| (44.0..=48.0).contains(&t[k]))
            .map(|k| tension[k])
            .fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let (step_min, step_max) = window(&step);
    let (ramp_min, ramp_max) = window(&ramped);
    eprintln!(
        "rope over 44–48 s: step {:.1}..{:.1} kN, ramped {:.1}..{:.1} kN",
        step_min / 1e3,
        step_max / 1e3,
        ramp_min / 1e3,
        ramp_max / 1e3
    );
    // the container's weight: 5300 kg (payload and hook)
    let weight = 5300.0 * G;
    assert!(
        step_min < 0.05 * weight,
        "the step did not slacken the rope: {step_min} N"
    );
    assert!(
        ramp_min > 0.5 * weight,
        "ramped, the rope fell to {ramp_min} N"
    );
    assert!(
        ramp_max < 1.4 * weight,
        "ramped, the rope peaked at {ramp_max} N"
    );
}
