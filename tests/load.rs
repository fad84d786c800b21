//! Load handling against independent values: a hanging load's rope tension is
//! its weight, a hook on a rope swings with the pendulum's period, a payload
//! dropped onto a deck lands at the free-fall speed, a limited pump caps what
//! all valves together can draw, a payload on a tilted deck sticks or slides
//! as Coulomb friction says, and the lift scenes land the container.

mod common;

use common::{col, scene};
use cranetwin::app::{RunRequest, run};
use cranetwin::sim::Signals;

const G: f64 = 9.81;

fn run_text(text: &str, duration_s: f64) -> Signals {
    common::run_text(text, duration_s).unwrap_or_else(|e| panic!("{e}"))
}

/// A crane holding its pose (reliefs on, valves closed) with a hoist.
fn crane_with(extra: &str) -> String {
    format!(
        r#"
[scene]
name = "hoist"
duration_s = 10.0
[solver]
output_interval_s = 0.01
[crane]
initial_main_stroke_m = 2.0
initial_knuckle_stroke_m = 1.0
[actuators.main]
initial_pressure_a_pa = 100.0e5
[actuators.main.relief]
[actuators.knuckle]
initial_pressure_a_pa = 100.0e5
[actuators.knuckle.relief]
[actuators.slew.relief]
[actuators.winch.relief]
{extra}
"#
    )
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn a_hanging_load_pulls_the_rope_with_its_weight() {
    // hook 300 kg + a 5 t container on 12 m of rope; the crane settles on its
    // locked oil first, so the tension is averaged over whole seconds later
    let s = run_text(
        &crane_with("[winch]\nrope_length_m = 12.0\n[payload]\n"),
        40.0,
    );
    let t = col(&s, "t");
    let tension = col(&s, "rope_tension_n");
    let window: Vec<f64> = t
        .iter()
        .zip(&tension)
        .filter(|(t, _)| **t >= 20.0 && **t < 40.0)
        .map(|(_, v)| *v)
        .collect();
    let weight = 5300.0 * G;
    let rel = (mean(&window) - weight) / weight;
    eprintln!("mean tension {} N, m·g {weight} N", mean(&window));
    assert!(
        rel.abs() < 1e-3,
        "mean tension {} N vs m·g {weight} N ({:.4} %)",
        mean(&window),
        rel * 100.0
    );
    // hanging, never slack, never on a deck
    assert!(window.iter().all(|&v| v > 0.5 * weight));
    assert!(col(&s, "payload_contact").iter().all(|&c| c == 0.0));
}

#[test]
fn a_hook_on_a_rope_swings_with_the_pendulum_period() {
    // hook alone (its CoM at the rope's end) on 16 m of rope (the tool
    // point is 20 m up: 20 m of rope hung the hook inside the hull, which
    // stops it now): a short slew jerk starts a small swing; its period is
    // 2π·√(L/g) (L with the static stretch, 0.9 mm). Measured from zero
    // crossings of the hook's offset from the tool point, across the swing
    // direction.
    let s = run_text(
        &crane_with(
            "[winch]\nrope_length_m = 16.0\n[actuators.slew.command]\nprogram = \"table\"\npoints = [[0.0, 0.0], [1.0, 0.0], [1.5, 0.6], [2.5, 0.6], [3.0, 0.0]]\n",
        ),
        60.0,
    );
    let t = col(&s, "t");
    let (hx, hy) = (col(&s, "hook_x_m"), col(&s, "hook_y_m"));
    let (tx, ty) = (col(&s, "tool_x_m"), col(&s, "tool_y_m"));
    // the swing is tangential to the slew circle: project the offset on the
    // horizontal direction normal to the tool point's radius
    let (cx, cy) = (-25.0, -6.0); // the slew axis (vessel at rest)
    let tangential: Vec<f64> = (0..t.len())
        .map(|i| {
            let (rx, ry) = (tx[i] - cx, ty[i] - cy);
            let r = (rx * rx + ry * ry).sqrt();
            ((hx[i] - tx[i]) * -ry + (hy[i] - ty[i]) * rx) / r
        })
        .collect();
    let crossings: Vec<f64> = (1..t.len())
        .filter(|&i| t[i] > 15.0 && tangential[i - 1] < 0.0 && tangential[i] >= 0.0)
        .map(|i| {
            let (a, b) = (tangential[i - 1], tangential[i]);
            t[i - 1] + (t[i] - t[i - 1]) * (-a / (b - a))
        })
        .collect();
    assert!(crossings.len() >= 4, "swing crossings: {crossings:?}");
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let length = 16.0 + 300.0 * G * 16.0 / 5.0e7;
    let expected = 2.0 * std::f64::consts::PI * (length / G).sqrt();
    let rel = (period - expected) / expected;
    eprintln!(
        "period {period} s, expected {expected} s, {} crossings",
        crossings.len()
    );
    assert!(
        rel.abs() < 0.01,
        "period {period:.4} s vs 2π√(L/g) = {expected:.4} s ({:.3} %)",
        rel * 100.0
    );
    let amplitude = tangential
        .iter()
        .skip(1500)
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(
        amplitude > 0.05 && amplitude < 2.0,
        "a small swing: {amplitude} m"
    );
}

#[test]
fn a_dropped_payload_lands_at_the_free_fall_speed() {
    // the container 3 m above the deck with 20 m of slack rope: free fall,
    // v = √(2·g·h) at contact (the landing monitor takes the approach speed
    // just before the contact step)
    let h = 3.0;
    let s = run_text(
        &crane_with(&format!(
            "[winch]\nstart = \"on_deck\"\nclearance_m = {h}\nslack_m = 20.0\n[payload]\n"
        )),
        3.0,
    );
    assert_eq!(s.landings.len(), 1, "one landing: {:?}", s.landings);
    let l = s.landings[0];
    let expected = (2.0 * G * h).sqrt();
    let rel = (l.normal_speed_m_s - expected) / expected;
    eprintln!("landing {l:?}, expected {expected} m/s");
    assert!(
        rel.abs() < 0.02,
        "landing {} m/s vs √(2gh) = {expected} m/s ({:.3} %)",
        l.normal_speed_m_s,
        rel * 100.0
    );
    // falling level, not turning: its lowest corner closes as fast as its centre
    assert!(
        ((l.corner_speed_m_s - expected) / expected).abs() < 0.02,
        "lowest corner {} m/s vs √(2gh) = {expected} m/s",
        l.corner_speed_m_s
    );
    assert_eq!(
        l.deck,
        cranetwin::mechanics::load::Deck::Own,
        "on its own deck"
    );
    // the fall took √(2h/g)
    let t_fall = (2.0 * h / G).sqrt();
    assert!((l.t_s - t_fall).abs() < 0.01, "landed at {} s", l.t_s);
    // and it stays there, rope slack
    assert_eq!(col(&s, "payload_contact").last(), Some(&1.0));
    assert_eq!(col(&s, "rope_tension_n").last(), Some(&0.0));
}

/// Main and knuckle extending at full command against a limited pump (or the
/// ideal supply): the oil the cylinders take, A·ẋ per cylinder.
fn cylinder_intake_lpm(pump: bool) -> (Vec<f64>, Signals) {
    let hpu = if pump {
        "[hpu]\nmodel = \"pump\"\nmax_flow_lpm = 300.0\n"
    } else {
        ""
    };
    let text = format!(
        r#"
[scene]
name = "pump"
duration_s = 8.0
{hpu}
[crane]
initial_main_stroke_m = 1.0
initial_knuckle_stroke_m = 1.0
[actuators.main]
initial_pressure_a_pa = 100.0e5
[actuators.main.valve]
kv_lpm_per_sqrt_bar = 60.0
[actuators.main.command]
program = "step"
before = 0.0
after = 1.0
time_s = 1.0
[actuators.knuckle]
initial_pressure_a_pa = 100.0e5
[actuators.knuckle.valve]
kv_lpm_per_sqrt_bar = 60.0
[actuators.knuckle.command]
program = "step"
before = 0.0
after = 1.0
time_s = 1.0
"#
    );
    let s = run_text(&text, 5.0);
    let area = |bore: f64| std::f64::consts::PI / 4.0 * bore * bore;
    let (vm, vk) = (col(&s, "main_v"), col(&s, "knuckle_v"));
    let t = col(&s, "t");
    let q: Vec<f64> = (0..t.len())
        .filter(|&i| t[i] >= 3.0)
        .map(|i| 2.0 * (area(0.28) * vm[i] + area(0.22) * vk[i]) * 60_000.0)
        .collect();
    (q, s)
}

#[test]
fn a_limited_pump_caps_what_all_valves_draw_together() {
    let (with_pump, s) = cylinder_intake_lpm(true);
    let (ideal, _) = cylinder_intake_lpm(false);
    let pump = mean(&with_pump);
    eprintln!("pump {pump} L/min, ideal {} L/min", mean(&ideal));
    // the ideal supply gives both drives far more than the pump can
    assert!(
        mean(&ideal) > 1.5 * 300.0,
        "ideal supply: {} L/min",
        mean(&ideal)
    );
    // with the pump they share its 300 L/min (compressibility aside)
    assert!(
        pump < 300.0 * 1.02 && pump > 300.0 * 0.9,
        "cylinders take {pump} L/min from a 300 L/min pump"
    );
    // the pump is saturated and the supply pressure sags below the band
    let p = s.stats("supply_p_pa").expect("supply column");
    assert!(p.min < 240.0e5, "supply sagged to {} bar", p.min / 1e5);
    let q = s.stats("pump_q_m3_s").expect("pump column");
    assert!((q.max * 60_000.0 - 300.0).abs() < 1e-6);
}

#[test]
fn the_lift_lands_the_container_on_the_supply_vessel() {
    let out = run(&RunRequest {
        scene: scene("lift.toml"),
        ..RunRequest::default()
    })
    .expect("runs");
    let s = &out.signals;
    let l = s.landings.first().expect("a landing");
    assert_eq!(l.deck, cranetwin::mechanics::load::Deck::Supply);
    // in calm water the deck is still: the landing speed is the hook's descent
    // rate, here read from the recorded hook heights over the last 0.3 s
    // before the contact (positions differenced, not the body's velocity)
    let (t, z) = (
        s.column("t").expect("t"),
        s.column("hook_z_m").expect("hook_z_m"),
    );
    let k = t
        .iter()
        .position(|&x| x >= l.t_s - 0.01)
        .expect("row before the landing");
    let descent = (z[k - 30] - z[k]) / (t[k] - t[k - 30]);
    assert!(
        (l.normal_speed_m_s - descent).abs() < 0.03 * descent,
        "landing {} m/s, the hook descending at {descent} m/s",
        l.normal_speed_m_s
    );
    assert!(
        l.normal_speed_m_s > 0.05,
        "it was lowered, not dropped or held"
    );
    // lifted (the rope carried the weight), then slack at the end
    let t = s.stats("rope_tension_n").expect("tension");
    assert!(t.max > 5300.0 * G && t.last == 0.0);
    // no chamber above its relief setting plus the 10 % override
    for c in s.columns() {
        if c.ends_with("_p_a") || c.ends_with("_p_b") {
            let p = s.stats(c).expect("stats").max;
            assert!(p <= 280.0e5 * 1.1, "{c} reached {} bar", p / 1e5);
        }
    }
    for c in [
        "winch_x",
        "winch_q_relief_a",
        "supply_p_pa",
        "pump_q_m3_s",
        "hook_vessel_z_m",
    ] {
        assert!(s.column_index(c).is_some(), "{c} recorded");
    }
}

/// The container on the slack rope of the test crane's hoist, sitting on the
/// crane vessel's deck at `deck` (the hoist alone, no crane), the sheave at
/// `tool` in the deck's frame; returns the hoist, the sheave in the world and
/// the step [s].
fn hoist_on_deck(
    deck: cranetwin::mechanics::Pose,
    tool_in_deck: glam::DVec3,
) -> (cranetwin::mechanics::load::Hoist, glam::DVec3, f64) {
    let text = crane_with("[winch]\nstart = \"on_deck\"\nslack_m = 20.0\n[payload]\n");
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).expect("write");
    let model = cranetwin::scene::load(&path).expect("valid");
    let cranetwin::model::Plant::Crane(crane) = &model.plant else {
        panic!("crane")
    };
    let tool = deck.transform_point(tool_in_deck);
    let load = crane.load.as_ref().expect("hoist");
    let dt = model.solver.mechanics_step_s;
    let hoist = cranetwin::mechanics::load::Hoist::new(
        load,
        (dt, crane.solver_iterations),
        tool,
        (deck, &crane.deck),
        None,
        crane
            .structures
            .as_deref()
            .map(|s| std::sync::Arc::new(cranetwin::mechanics::collide::World::new(s, 0.0))),
    )
    .expect("hoist");
    (hoist, tool, dt)
}

/// The payload on the crane vessel's deck tilted by `tilt_deg` (pitch), the
/// rope slack: its displacement down the slope along the deck after 1 s and
/// 2 s [m], stepped through the hoist alone.
fn slide_on_a_tilted_deck(tilt_deg: f64) -> (f64, f64) {
    use cranetwin::mechanics::Pose;
    use cranetwin::mechanics::load::Deck;
    use glam::{DQuat, DVec3};
    let deck_pose = Pose::from_rotation(DQuat::from_rotation_y(tilt_deg.to_radians()));
    let (mut hoist, tool, dt) = hoist_on_deck(deck_pose, DVec3::new(-20.0, 0.0, 30.0));
    let start = deck_pose.inverse_transform_point(hoist.hook_m());
    let mut at = [0.0; 2];
    for k in 0..2000 {
        hoist.apply(tool, DVec3::ZERO, 0.0);
        hoist.set_next_deck_pose(Deck::Own, deck_pose);
        hoist.step(k as f64 * dt, None);
        if k == 999 || k == 1999 {
            let p = deck_pose.inverse_transform_point(hoist.hook_m());
            at[(k / 1000) as usize] = p.x - start.x;
        }
    }
    (at[0], at[1])
}

#[test]
fn a_payload_sticks_or_slides_on_a_tilted_deck_as_coulomb_friction_says() {
    // μ = 0.5 (the deck's friction): it holds at 20° (tan 20° = 0.36) and
    // slides at 35° with a = g·(sin θ − μ·cos θ) = 1.609 m/s²
    let (s1, s2) = slide_on_a_tilted_deck(20.0);
    assert!(
        s1.abs() < 5e-3 && s2.abs() < 5e-3,
        "holds at 20°: {s1} m, {s2} m"
    );
    let (s1, s2) = slide_on_a_tilted_deck(35.0);
    let theta = 35f64.to_radians();
    let expected = G * (theta.sin() - 0.5 * theta.cos());
    // s = a·t²/2 from rest: the 1 → 2 s difference is 1.5·a
    let a = (s2 - s1) / 1.5;
    eprintln!("slides: {s1} m at 1 s, {s2} m at 2 s, a = {a} vs {expected} m/s²");
    assert!(
        (a.abs() - expected).abs() < 0.03 * expected,
        "a = {a} m/s² vs g·(sin θ − μ·cos θ) = {expected} m/s²"
    );
    assert!(
        (s1.abs() - expected / 2.0).abs() < 0.05 * expected / 2.0,
        "{s1} m after 1 s"
    );
}

#[test]
fn a_deep_penetration_is_pushed_out_gently_not_launched() {
    // the container put 0.5 m into the deck (as a corner entering the deck's
    // box from its side would be): it rises out at the push-out limit of
    // 0.5 m/s and comes to rest on the deck, never flying off
    use cranetwin::mechanics::Pose;
    use cranetwin::mechanics::load::Deck;
    use glam::DVec3;
    let deck = Pose::IDENTITY;
    let (mut hoist, tool, dt) = hoist_on_deck(deck, DVec3::new(-20.0, 0.0, 30.0));
    let rest_z = hoist.hook_m().z;
    hoist.state.body[2] -= 0.5;
    let mut fastest: f64 = 0.0;
    for k in 0..2000 {
        hoist.apply(tool, DVec3::ZERO, 0.0);
        hoist.set_next_deck_pose(Deck::Own, deck);
        hoist.step(k as f64 * dt, None);
        fastest = fastest.max(hoist.hook_motion().1.z);
    }
    assert!(
        fastest < 0.52,
        "rose at most at the push-out limit: {fastest} m/s"
    );
    let z = hoist.hook_m().z;
    assert!(
        (z - rest_z).abs() < 3e-3,
        "back on the deck: {z} vs {rest_z} m"
    );
    assert!(hoist.hook_motion().1.length() < 1e-2, "at rest");
}

#[test]
fn a_payload_on_a_heaving_deck_is_carried_by_its_four_corners_level() {
    // the container resting on a deck that heaves 1 m at 7 s: to follow it,
    // the deck must give it m·(g + z̈) — per step the discrete
    // m·(z_{k+1} − 2·z_k + z_{k−1})/dt + m·g·dt — through its four bottom
    // corners, level (its CoM is over their centre)
    use cranetwin::mechanics::Pose;
    use cranetwin::mechanics::load::Deck;
    use glam::DVec3;
    let (amplitude_m, omega) = (0.5, std::f64::consts::TAU / 7.0);
    let z = |t: f64| amplitude_m * (omega * t).sin();
    let pose = |t: f64| Pose::from_translation(DVec3::new(0.0, 0.0, z(t)));
    let (mut hoist, tool, dt) = hoist_on_deck(pose(0.0), DVec3::new(-20.0, 0.0, 30.0));
    let m = hoist.mass_kg;
    let (mut worst_sum, mut worst_share, mut tilt): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for k in 0..6000 {
        let t = k as f64 * dt;
        hoist.apply(tool, DVec3::ZERO, 0.0);
        hoist.set_next_deck_pose(Deck::Own, pose(t + dt));
        hoist.step(t, None);
        if k < 1000 {
            continue; // settled
        }
        let normals: Vec<f64> = hoist
            .state
            .contact_impulses_n_s
            .iter()
            .map(|(_, p)| p[0])
            .collect();
        assert_eq!(normals.len(), 4, "four corners carry it at {t} s");
        let expected = m * (z(t + dt) - 2.0 * z(t) + z(t - dt)) / dt + m * G * dt;
        let sum: f64 = normals.iter().sum();
        worst_sum = worst_sum.max((sum - expected).abs() / expected);
        // four corners of a rectangle under its CoM carry it statically
        // indeterminately: any split with the diagonals alike balances the
        // moments (the solver's split follows its sweep order); what the
        // statics fix is that the two diagonals' pairs carry alike
        let mut sorted = normals.clone();
        sorted.sort_by(f64::total_cmp);
        for pair in [[sorted[0], sorted[1]], [sorted[2], sorted[3]]] {
            worst_share = worst_share.max((pair[0] / pair[1] - 1.0).abs());
        }
        tilt = tilt.max(hoist.body().angvel_rad_s.length());
    }
    eprintln!(
        "worst: sum {worst_sum:.2e}, diagonals' shares {worst_share:.2e}, tilt rate {tilt:.2e} rad/s"
    );
    assert!(worst_sum < 1e-3, "the deck carries m·(g + z̈): {worst_sum}");
    assert!(worst_share < 1e-2, "the diagonals alike: {worst_share}");
    assert!(tilt < 1e-4, "carried level: {tilt} rad/s");
}
