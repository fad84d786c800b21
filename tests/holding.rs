//! What holds the operations crane at neutral besides its oil: the slew's and
//! the winch's holding brakes (hold exactly still within their holding torque,
//! slip with it beyond, release while commanded and apply after their delay)
//! and the valves' P-port checks (a line above the supply is held, not emptied
//! into the supply line).

mod common;

use common::{col, spread};

use cranetwin::model::Plant;
use cranetwin::sim::Signals;

/// The default scene with every valve neutral, `edit` applied to its tables.
fn default_scene(edit: impl FnOnce(&mut toml_edit::DocumentMut)) -> String {
    let text = std::fs::read_to_string(common::scene("default.toml")).expect("default scene");
    let mut doc: toml_edit::DocumentMut = text.parse().expect("toml");
    for a in ["main", "knuckle", "slew", "winch"] {
        doc["actuators"][a]
            .as_table_mut()
            .expect("actuator table")
            .remove("command");
    }
    edit(&mut doc);
    doc.to_string()
}

#[test]
fn the_slew_brake_holds_the_king_still_in_a_sea_and_the_oil_alone_does_not() {
    let braked = common::run_text(&default_scene(|_| {}), 60.0).expect("runs");
    let slew = col(&braked, "slew_x");
    assert!(
        spread(&slew) < 1e-9,
        "the braked king turns {} rad",
        spread(&slew)
    );
    // the brake carries the heel's torque: the motor's lines see none of it
    // (they only fill from tank to its 1.2 bar through their check valves)
    let torque = col(&braked, "slew_brake_n_m");
    let peak = torque.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    // (19.9 kN·m in the capytaine hull's motion: heel, sway and yaw together)
    assert!(peak > 1.0e4, "the sea loads the brake: {peak} N·m");
    for p in ["slew_p_a", "slew_p_b"] {
        assert!(spread(&col(&braked, p)) < 2.0e5, "{p} moves");
    }
    // without the brake the oil springs: the king swings and the lines carry the torque
    let free = common::run_text(
        &default_scene(|d| {
            d["actuators"]["slew"]
                .as_table_mut()
                .expect("slew")
                .remove("brake");
        }),
        60.0,
    )
    .expect("runs");
    assert!(
        spread(&col(&free, "slew_x")) > 1e-3,
        "oil-held king turns {} rad",
        spread(&col(&free, "slew_x"))
    );
    // (44 bar in the capytaine hull's motion: the sea's 20 kN·m on the oil spring)
    assert!(spread(&col(&free, "slew_p_a")) > 20.0e5);
    assert!(
        free.column("slew_brake_n_m").is_none(),
        "no brake, no column"
    );
}

#[test]
fn a_brake_too_weak_for_the_heel_slips_with_its_holding_torque() {
    let hold = 5.0e3;
    let s = common::run_text(
        &default_scene(|d| d["actuators"]["slew"]["brake"]["holding_torque_n_m"] = hold.into()),
        40.0,
    )
    .expect("runs");
    let (torque, rate) = (col(&s, "slew_brake_n_m"), col(&s, "slew_v"));
    assert!(torque.iter().all(|t| t.abs() <= hold * (1.0 + 1e-12)));
    // wherever the king moves relative to the vessel, the brake slips at its torque
    let slipping: Vec<usize> = (0..s.len()).filter(|&i| rate[i].abs() > 1e-5).collect();
    assert!(slipping.len() > 100, "it slips: {} rows", slipping.len());
    assert!(
        slipping
            .iter()
            .all(|&i| (torque[i].abs() - hold).abs() < 1e-6 * hold),
        "a slipping brake gives its holding torque"
    );
}

#[test]
fn the_slew_brake_releases_while_commanded_and_applies_after_its_delay() {
    // a brake that holds whatever the stop leaves in the lines, so that "held"
    // is exact (the default one may slip under a line trapped at its relief
    // plus the heel: a_brake_too_weak_for_the_heel_slips_with_its_holding_torque)
    let s = common::run_text(
        &default_scene(|d| {
            d["actuators"]["slew"]["brake"]["holding_torque_n_m"] = 2.0e6.into();
            let mut cmd = toml_edit::Table::new();
            cmd["program"] = "table".into();
            let points: toml_edit::Array =
                [[0.0, 0.0], [2.0, 0.0], [2.5, 0.2], [5.0, 0.2], [5.5, 0.0]]
                    .iter()
                    .map(|p| {
                        toml_edit::Value::Array(p.iter().copied().collect::<toml_edit::Array>())
                    })
                    .collect();
            cmd["points"] = toml_edit::value(points);
            d["actuators"]["slew"]["command"] = toml_edit::Item::Table(cmd);
        }),
        10.0,
    )
    .expect("runs");
    let (t, torque, cmd) = (
        col(&s, "t"),
        col(&s, "slew_brake_n_m"),
        col(&s, "slew_u_cmd"),
    );
    let commanded = |i: &usize| cmd[*i].abs() > 0.01;
    let first = (0..s.len()).find(commanded).expect("commanded");
    let last_commanded = (0..s.len()).rfind(commanded).expect("commanded");
    // a row gives the torque over the step just ended: applied before the
    // command, released from the command's row to the delay's end
    for i in 1..s.len() {
        if i < first {
            assert_ne!(torque[i], 0.0, "applied before the command (t = {})", t[i]);
        } else if t[i] < t[last_commanded] + 0.3 - 0.005 {
            assert_eq!(torque[i], 0.0, "released at t = {}", t[i]);
        }
    }
    // applied again after the delay, holding the king where the motion left it
    let after = (0..s.len()).filter(|&i| t[i] > t[last_commanded] + 1.0);
    assert!(after.clone().any(|i| torque[i] != 0.0), "applied again");
    let x = col(&s, "slew_x");
    let moved = x[s.len() - 1] - x[0];
    assert!(moved.abs() > 0.01, "the king slewed {moved} rad");
    let held: Vec<f64> = after.map(|i| x[i]).collect();
    assert!(
        spread(&held) < 1e-9,
        "held after the delay: {}",
        spread(&held)
    );
}

#[test]
fn the_winch_brake_carries_a_hanging_load_with_its_weight_times_the_drum_radius() {
    let text = default_scene(|d| {
        d["winch"]["start"] = "hanging".into();
        d["winch"].as_table_mut().expect("winch").remove("slack_m");
        d.remove("sea");
    });
    let model =
        cranetwin::scene::load_str(&text, std::path::Path::new("hanging.toml")).expect("scene");
    let Plant::Crane(crane) = &model.plant else {
        panic!("a crane")
    };
    let load = crane.load.as_ref().expect("a hoist");
    let expected = load.winch.drum_radius_m * load.total_mass_kg() * cranetwin::mechanics::G;
    let s = common::run_text(&text, 20.0).expect("runs");
    let (torque, drum) = (col(&s, "winch_brake_n_m"), col(&s, "winch_x"));
    // once the hook's first bounce on the rope has died away (10 s on)
    let settled = &torque[1000..];
    for t in settled {
        assert!(
            (t - expected).abs() < 5e-3 * expected,
            "brake {t} N·m, the load's r·m·g {expected} N·m"
        );
    }
    assert!(spread(&drum) < 1e-9, "the drum turns {}", spread(&drum));
    // the winch's lines keep their pressure: the brake, not the oil, holds it
    assert!(spread(&col(&s, "winch_p_a")) < 1.0);
}

#[test]
fn the_p_port_check_keeps_a_line_above_the_supply_out_of_the_supply() {
    // the default lift with the slew reversed while it turns (plugging): the
    // king's inertia drives the new meter-in line, open to P, past the 250 bar
    // supply to its 280 bar relief
    let text = std::fs::read_to_string(common::scene("default.toml")).expect("default scene");
    let stop = "points = [[0.0, 0.0], [22.0, 0.0], [26.0, -0.175], [38.0, -0.175], [42.0, 0.0]]";
    assert!(text.contains(stop), "the default slew program");
    let text = text.replace(
        stop,
        "points = [[0.0, 0.0], [22.0, 0.0], [26.0, -0.175], [38.0, -0.175], [38.5, 0.175], [40.0, 0.175], [41.0, 0.0]]",
    );
    let checked = common::run_text(&text, 45.0).expect("runs");
    let mut doc: toml_edit::DocumentMut = text.parse().expect("toml");
    doc["actuators"]["slew"]["valve"]["supply_check"] = false.into();
    let plain = common::run_text(&doc.to_string(), 45.0).expect("runs");
    let max = |s: &Signals, c: &str| col(s, c).into_iter().fold(f64::MIN, f64::max);
    assert!(max(&plain, "slew_p_a").max(max(&plain, "slew_p_b")) > 260.0e5);
    assert!(
        max(&plain, "supply_p_pa") > 270.0e5,
        "without the check the slew's line pushes the supply up: {} bar",
        max(&plain, "supply_p_pa") / 1e5
    );
    // with it the supply stays at the compensator's setting (250 bar), its band
    // above only while no valve draws
    assert!(
        max(&checked, "supply_p_pa") <= 250.0e5 + 1.0,
        "{} bar",
        max(&checked, "supply_p_pa") / 1e5
    );
    assert!(
        col(&checked, "supply_q_relief_m3_s")
            .iter()
            .all(|q| *q == 0.0)
    );
}

/// Every crane scene's starting pose with every valve neutral, in calm water
/// and with no controller: the crane's motion dies away (main and knuckle rate
/// RMS under 1 mm/s in the tenth second) and never grows on the way.
#[test]
fn every_scene_s_pose_held_at_neutral_in_calm_water_comes_to_rest() {
    let mut checked = 0;
    for entry in std::fs::read_dir(common::scene("")).expect("scenes") {
        let path = entry.expect("entry").path();
        let text = std::fs::read_to_string(&path).expect("scene");
        let mut doc: toml_edit::DocumentMut = text.parse().expect("toml");
        if doc.get("crane").is_none() {
            continue;
        }
        for key in ["sea", "control"] {
            doc.remove(key);
        }
        if let Some(actuators) = doc.get_mut("actuators").and_then(|a| a.as_table_like_mut()) {
            for (_, a) in actuators.iter_mut() {
                if let Some(a) = a.as_table_like_mut() {
                    a.remove("command");
                }
            }
        }
        let s = common::run_text(&doc.to_string(), 10.0)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        for c in ["main_v", "knuckle_v"] {
            let v = col(&s, c);
            let rms = |k: usize| {
                let w = &v[100 * k..100 * k + 100];
                (w.iter().map(|v| v * v).sum::<f64>() / w.len() as f64).sqrt()
            };
            let seconds: Vec<f64> = (0..10).map(rms).collect();
            assert!(
                seconds[9] <= 1e-3,
                "{} {c}: still {} m/s RMS in the tenth second: {seconds:?}",
                path.display(),
                seconds[9]
            );
            // never growing, down to a floor of 50 µm/s (a hanging load keeps
            // swinging: nothing damps a pendulum)
            assert!(
                seconds[1..]
                    .windows(2)
                    .all(|w| w[1] <= w[0] * 1.05 || w[1] < 5e-5),
                "{} {c} grows somewhere: {seconds:?}",
                path.display()
            );
        }
        checked += 1;
    }
    assert!(checked >= 12, "{checked} crane scenes");
}

/// Every crane scene with a sea, at its starting pose with every valve neutral
/// and no controller, for 600 s of its own sea: no joint drifts by more than
/// 0.5° once the first ringing has died away (10 s), no relief opens. And
/// `heavy_sea` also at the pose its programs unfold the crane to (held from
/// 45 s): its storm asks the most of the slew brake.
#[test]
fn every_sea_scene_s_pose_holds_in_its_sea_for_ten_minutes() {
    let mut cases = Vec::new();
    for entry in std::fs::read_dir(common::scene("")).expect("scenes") {
        let path = entry.expect("entry").path();
        let text = std::fs::read_to_string(&path).expect("scene");
        let mut doc: toml_edit::DocumentMut = text.parse().expect("toml");
        if doc.get("crane").is_none() || doc.get("sea").is_none() {
            continue;
        }
        let name = path
            .file_stem()
            .expect("stem")
            .to_string_lossy()
            .into_owned();
        if name == "heavy_sea" {
            cases.push((format!("{name}, unfolded"), text.clone(), 4500));
        }
        doc.remove("control");
        if let Some(actuators) = doc.get_mut("actuators").and_then(|a| a.as_table_like_mut()) {
            for (_, a) in actuators.iter_mut() {
                if let Some(a) = a.as_table_like_mut() {
                    a.remove("command");
                }
            }
        }
        cases.push((name, doc.to_string(), 1000));
    }
    cases.sort();
    assert!(cases.len() >= 10, "{} cases", cases.len());
    let failures: Vec<String> = std::thread::scope(|scope| {
        let runs: Vec<_> = cases
            .iter()
            .map(|(name, text, from)| scope.spawn(move || holds_for_ten_minutes(name, text, *from)))
            .collect();
        runs.into_iter()
            .flat_map(|r| r.join().expect("case thread"))
            .collect()
    });
    assert!(failures.is_empty(), "{failures:#?}");
}

/// What drifts or opens in 600 s of `text` from row `from` on (none: holds).
fn holds_for_ten_minutes(name: &str, text: &str, from: usize) -> Vec<String> {
    let s = common::run_text(text, 600.0).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut failures = Vec::new();
    for c in ["boom_angle_deg", "jib_angle_deg", "slew_angle_deg"] {
        let a = col(&s, c);
        let drift = a[from..]
            .iter()
            .map(|x| (x - a[from]).abs())
            .fold(0.0, f64::max);
        if drift >= 0.5 {
            failures.push(format!("{name}: {c} drifts {drift}°"));
        }
    }
    for a in ["main", "knuckle", "slew", "winch"] {
        for side in ["a", "b"] {
            let c = format!("{a}_q_relief_{side}");
            if let Some(stats) = s.stats(&c)
                && (stats.rises > 0 || stats.max > 0.0)
            {
                failures.push(format!(
                    "{name}: {c} opens {} times, up to {} m³/s",
                    stats.rises, stats.max
                ));
            }
        }
    }
    failures
}

/// A bench's relief flows are recorded (they were zeros: the bench's sample
/// was built without them) and its summary counts the openings: the 400 kN
/// load on the 280 mm piston (65 bar) against a relief set at 50 bar.
#[test]
fn a_bench_records_its_relief_flows_and_the_summary_counts_them() {
    let text = std::fs::read_to_string(common::scene("thesis_test1.toml")).expect("scene");
    let mut doc: toml_edit::DocumentMut = text.parse().expect("toml");
    doc["actuators"]["main"]["relief"]["relief_pressure_pa"] = 50.0e5.into();
    let text = doc.to_string();
    let s = common::run_text(&text, 20.0).expect("runs");
    let relief = col(&s, "main_q_relief_a");
    let peak = relief.iter().fold(0.0f64, |m, q| m.max(*q));
    // the load pushes A's oil out through the relief until the piston's
    // pressure is the relief's: flow = what the descending piston displaces
    assert!(peak > 1e-4, "relief flow {peak} m³/s");
    let model =
        cranetwin::scene::load_str(&text, std::path::Path::new("bench.toml")).expect("scene");
    let summary = cranetwin::app::summary::run_summary(&model, &s, None);
    let line = summary
        .lines()
        .find(|l| l.trim_start().starts_with("main:"))
        .expect("main line");
    assert!(
        !line.contains("(A, 0 openings)") && line.contains("relief peak"),
        "{line}"
    );
}
