//! Guarantees the port relief and anti-cavitation valves do what a circuit's
//! do: with them no chamber rises above its set pressure plus the 10 %
//! override (the working cycle's slew lines went to 561 bar without), the
//! heavy sea that diverged at t = 62 s runs its ten minutes, and scenes
//! without them (the thesis') have none of their columns.

mod common;

use common::{run_text, scene};
use cranetwin::sim::Signals;

fn peak_bar(s: &Signals) -> f64 {
    s.columns()
        .iter()
        .filter(|c| c.ends_with("_p_a") || c.ends_with("_p_b"))
        .filter_map(|c| s.stats(c))
        .map(|st| st.max / 1e5)
        .fold(f64::MIN, f64::max)
}

/// A scene's text without its relief tables (the thesis' bare circuit): each
/// `[….relief]` header and its keys, up to the next table.
fn without_reliefs(text: &str) -> String {
    let mut in_relief = false;
    let mut out = String::new();
    for l in text.lines() {
        if l.starts_with('[') {
            in_relief = l.ends_with(".relief]");
        }
        if !in_relief {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

#[test]
fn reliefs_cap_every_chamber_at_the_set_pressure_plus_override() {
    let text = std::fs::read_to_string(scene("working_cycle.toml")).expect("scene");
    assert_eq!(
        text.matches(".relief]").count(),
        3,
        "the working cycle has reliefs"
    );
    let with = run_text(&text, 60.0).expect("runs");
    let without = run_text(&without_reliefs(&text), 60.0).expect("runs");
    let (p_with, p_without) = (peak_bar(&with), peak_bar(&without));
    assert!(
        p_without > 400.0,
        "without reliefs the slew lines overshoot: {p_without} bar"
    );
    assert!(p_with <= 280.0 * 1.1, "with reliefs: {p_with} bar");
    assert!(p_with > 280.0, "the reliefs did open: {p_with} bar");
    // the relief flow is a signal, and it flowed
    let q = with.stats("slew_q_relief_b").expect("relief column");
    assert!(q.max > 1e-5, "slew B relieved {} m³/s", q.max);
    // and scenes without reliefs have no relief columns
    assert!(without.column_index("slew_q_relief_a").is_none());
}

#[test]
fn the_heavy_sea_that_diverged_runs_ten_minutes_within_the_reliefs() {
    let text = std::fs::read_to_string(scene("heavy_sea.toml")).expect("scene");
    assert!(text.contains("[actuators.slew.relief]"));
    let s = run_text(&text, 600.0).expect("runs without diverging");
    assert!(s.stats("t").expect("t").last >= 600.0 - 1e-9);
    assert!(peak_bar(&s) <= 280.0 * 1.1, "{} bar", peak_bar(&s));
    // the sea it diverged in: the same waves on the parametric hull of then
    // (roll 11 s, 6 % of critical: 30° of roll; the capytaine hull rolls less),
    // and the circuit of then: no slew brake, the king held by its oil alone
    let table = "rao_table = \"rao/crane_vessel.4\"";
    assert!(text.contains(table));
    let mut then: toml_edit::DocumentMut = text
        .replace(table, "roll_period_s = 11.0\nroll_damping = 0.06")
        .parse()
        .expect("toml");
    assert!(
        then["actuators"]["slew"]
            .as_table_mut()
            .expect("slew")
            .remove("brake")
            .is_some()
    );
    let then = then.to_string();
    let s = run_text(&then, 600.0).expect("runs without diverging");
    assert!(peak_bar(&s) <= 280.0 * 1.1, "{} bar", peak_bar(&s));
    // and without reliefs it still diverges (the case this fixes)
    let e = run_text(&without_reliefs(&then), 120.0).expect_err("diverges without reliefs");
    assert!(e.contains("diverged") && e.contains("slew"), "{e}");
}
