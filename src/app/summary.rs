//! Human-readable summaries: what a scene contains (`check`) and what a run did.

use std::fmt::Write;

use crate::hydraulics::ActuatorParams;
use crate::model::{Model, Plant};
use crate::sim::Signals;

/// A description of a compiled scene.
pub fn describe(model: &Model) -> String {
    let mut s = String::new();
    let s_ = &model.solver;
    let _ = writeln!(s, "scene `{}`: valid", crate::output::escape(&model.name));
    if !model.description.is_empty() {
        let _ = writeln!(s, "  {}", crate::output::escape(model.description.trim()));
    }
    let _ = writeln!(
        s,
        "  duration {} s; hydraulic step {} µs ({:?}); mechanics step {} ms ({} substeps); output every {} ms",
        model.duration_s,
        s_.hydraulic_step_s * 1e6,
        s_.integrator,
        s_.mechanics_step_s * 1e3,
        s_.substeps,
        s_.output_interval_s * 1e3
    );
    match &model.hpu.pump {
        None => {
            let _ = writeln!(
                s,
                "  HPU: ideal supply {} bar, tank {} bar",
                model.hpu.supply_pressure_pa / 1e5,
                model.hpu.tank_pressure_pa / 1e5
            );
        }
        Some(p) => {
            let _ = writeln!(
                s,
                "  HPU: pump of {:.0} L/min compensated at {} bar (band {} bar), supply line {} m³, main relief {} bar; tank {} bar",
                p.max_flow_m3_s * 60_000.0,
                model.hpu.supply_pressure_pa / 1e5,
                p.regulation_band_pa / 1e5,
                p.supply_volume_m3,
                p.relief.relief_pressure_pa / 1e5,
                model.hpu.tank_pressure_pa / 1e5
            );
        }
    }
    match &model.plant {
        Plant::Bench(b) => {
            let _ = writeln!(
                s,
                "  bench: `{}` on a lumped mass of {} kg against {} kN",
                model.actuators[b.actuator].name,
                b.mass_kg,
                b.load_force_n / 1e3
            );
        }
        Plant::Crane(c) => {
            let _ = writeln!(
                s,
                "  crane: king {} kg, boom {} kg, jib {} kg; base at {:?} m in the vessel; initial strokes main {} m, knuckle {} m, slew {}°",
                c.king.mass_kg,
                c.boom.mass_kg,
                c.jib.mass_kg,
                c.base_in_vessel_m,
                c.initial_main_stroke_m,
                c.initial_knuckle_stroke_m,
                c.initial_slew_rad.to_degrees()
            );
            if let Some(l) = &c.load {
                let payload = l.payload.map_or("no payload".to_string(), |p| {
                    format!(
                        "payload {} × {} × {} m, {} kg, sling {} m",
                        p.size_m[0], p.size_m[1], p.size_m[2], p.mass_kg, p.sling_length_m
                    )
                });
                let _ = writeln!(
                    s,
                    "  hoist: drum r {} m, rope EA {} MN, length {}..{} m; hook {} kg; {payload}; start {:?}",
                    l.winch.drum_radius_m,
                    l.rope.axial_stiffness_n / 1e6,
                    l.winch.min_rope_length_m,
                    l.winch.max_rope_length_m,
                    l.hook_mass_kg,
                    l.start
                );
            }
            if let (Some(d), Some((_, place))) = (&c.supply_deck, model.sea.supply()) {
                let _ = writeln!(
                    s,
                    "  supply vessel: {} × {} m, deck {} m above its waterline, at ({}, {}) m heading {}°",
                    d.length_m,
                    d.beam_m,
                    d.height_m,
                    place.position_m[0],
                    place.position_m[1],
                    place.heading_rad.to_degrees()
                );
            }
        }
    }
    for a in &model.actuators {
        let kind = match &a.params {
            ActuatorParams::Cylinder(c) => format!(
                "cylinder ×{}: bore {} mm, rod {} mm, stroke {} m",
                a.count,
                c.bore_m * 1e3,
                c.rod_m * 1e3,
                c.stroke_m
            ),
            ActuatorParams::Motor(m) => format!(
                "{} motor: {} cm³/rev, gear {}",
                if a.name == "winch" { "winch" } else { "slew" },
                m.displacement_m3_per_rev * 1e6,
                m.gear_ratio
            ),
        };
        let enabled = if a.command.enabled {
            ""
        } else {
            " (valve disabled)"
        };
        let _ = writeln!(
            s,
            "  actuator `{}`: {kind}; command {:?}{enabled}",
            a.name, a.command.program
        );
    }
    s
}

/// The signal table: column, unit, meaning, one line each.
pub fn signal_table(model: &Model) -> String {
    let mut s = format!("  signals ({} columns):\n", model.signals.len());
    let width = model
        .signals
        .iter()
        .map(|x| x.name.len())
        .max()
        .unwrap_or(0);
    for x in &model.signals {
        let _ = writeln!(s, "    {:<width$}  [{}]  {}", x.name, x.unit, x.description);
    }
    s
}

/// Per-actuator summary of a run's signals, from the statistics kept while
/// recording (so a run that streamed its rows without keeping them has one too).
/// With a controller on, `reference` is the same scene's tracking with it off:
/// the compensation efficiency follows.
pub fn run_summary(
    model: &Model,
    signals: &Signals,
    reference: Option<&crate::control::TrackingStats>,
) -> String {
    let mut s = String::new();
    let rows = signals.recorded();
    let t_end = signals
        .stats("t")
        .filter(|_| rows > 0)
        .map_or(0.0, |t| t.last);
    let _ = writeln!(
        s,
        "ran `{}` to t = {} s ({} signal rows)",
        crate::output::escape(&model.name),
        t_end,
        rows
    );
    for a in &model.actuators {
        let stat = |c: &str| signals.stats(&format!("{}_{c}", a.name)).copied();
        let (Some(x), Some(v), Some(pa), Some(pb), Some(f)) =
            (stat("x"), stat("v"), stat("p_a"), stat("p_b"), stat("f"))
        else {
            continue;
        };
        if rows == 0 {
            continue;
        }
        let relief = match (stat("q_relief_a"), stat("q_relief_b")) {
            (Some(ra), Some(rb)) => format!(
                "; relief peak {:.1} L/min (A, {} openings), {:.1} L/min (B, {} openings)",
                ra.max.max(0.0) * 60_000.0,
                ra.rises,
                rb.max.max(0.0) * 60_000.0,
                rb.rises
            ),
            _ => String::new(),
        };
        match &a.params {
            ActuatorParams::Cylinder(_) => {
                let full = x
                    .first_t_at_watch
                    .map_or("never".to_string(), |t| format!("at t = {t:.2} s"));
                let _ = writeln!(
                    s,
                    "  {}: stroke {:.4}..{:.4} m, final {:.4} m at {:.2e} m/s; p_A max {:.1} bar, p_B max {:.1} bar; force {:.1}..{:.1} kN; within 5 mm of full stroke: {full}{relief}",
                    a.name,
                    x.min,
                    x.max,
                    x.last,
                    v.last,
                    pa.max / 1e5,
                    pb.max / 1e5,
                    f.min / 1e3,
                    f.max / 1e3
                );
            }
            ActuatorParams::Motor(_) => {
                // the brake's peak torque against its holding torque: at it, it slipped
                let brake = match (a.brake, stat("brake_n_m")) {
                    (Some(b), Some(t)) => {
                        let peak = t.max.abs().max(t.min.abs());
                        let slipped = peak >= b.holding_torque_n_m * (1.0 - 1e-9);
                        format!(
                            "; brake peak {:.1} kN·m of {:.1}{}",
                            peak / 1e3,
                            b.holding_torque_n_m / 1e3,
                            if slipped { " (slipped)" } else { "" }
                        )
                    }
                    _ => String::new(),
                };
                let _ = writeln!(
                    s,
                    "  {}: {} {:.2}..{:.2} deg, final {:.2} deg; p_A max {:.1} bar, p_B max {:.1} bar{relief}{brake}",
                    a.name,
                    if a.name == "winch" { "drum" } else { "slew" },
                    x.min.to_degrees(),
                    x.max.to_degrees(),
                    x.last.to_degrees(),
                    pa.max / 1e5,
                    pb.max / 1e5
                );
            }
        }
    }
    if rows > 0 {
        hoist_summary(&mut s, model, signals);
    }
    if let (Some(t), Some(c)) = (&signals.tracking, &model.control) {
        control_summary(&mut s, c, t, reference);
    }
    s
}

/// Tracking error and compensation efficiency: lines a script can read.
fn control_summary(
    s: &mut String,
    c: &crate::control::ControlModel,
    t: &crate::control::TrackingStats,
    reference: Option<&crate::control::TrackingStats>,
) {
    let r = t.rms_m();
    let until = if c.measure_until_s.is_finite() {
        format!(" to {} s", c.measure_until_s)
    } else {
        String::new()
    };
    if t.samples == 0 {
        // a run that ends before its window: nothing to report, not NaN
        let _ = writeln!(
            s,
            "  tracking error: not measured (no step in the window from t = {} s{until}; {:?} mode)",
            c.measure_from_s, c.mode
        );
        return;
    }
    let switch = c.switch.map_or(String::new(), |w| {
        format!(", then the {:?} frame from {} s", w.frame, w.t_s)
    });
    let _ = writeln!(
        s,
        "  tracking error: RMS {:.1} cm, max {:.1} cm (x {:.1}, y {:.1}, z {:.1} cm RMS in the {:?} frame, from t = {} s{until}; {:?} mode{switch})",
        t.rms_norm_m() * 100.0,
        t.max_m * 100.0,
        r[0] * 100.0,
        r[1] * 100.0,
        r[2] * 100.0,
        c.frame,
        c.measure_from_s,
        c.mode
    );
    let _ = writeln!(
        s,
        "  controller saturated: {:.1} % of the steps (commands scaled down to stay within ±1 or the pump's flow)",
        100.0 * t.saturated as f64 / t.samples.max(1) as f64
    );
    if let Some(reference) = reference {
        let (v, h) = crate::control::efficiency(t, reference);
        let _ = writeln!(
            s,
            "  compensation efficiency: vertical {:.1} %, horizontal {:.1} % (uncompensated RMS: vertical {:.1} cm, horizontal {:.1} cm)",
            v * 100.0,
            h * 100.0,
            reference.rms_m()[2] * 100.0,
            reference.rms_horizontal_m() * 100.0
        );
    }
}

/// The hoist, the supply line and the landings: lines a script can read.
fn hoist_summary(s: &mut String, model: &Model, signals: &Signals) {
    if let (Some(len), Some(t)) = (
        signals.stats("rope_length_m"),
        signals.stats("rope_tension_n"),
    ) {
        let _ = writeln!(
            s,
            "  rope: length {:.2}..{:.2} m, final {:.2} m; tension max {:.1} kN, final {:.1} kN{}; slack with the load in the air {} times",
            len.min,
            len.max,
            len.last,
            t.max / 1e3,
            t.last / 1e3,
            if t.last <= 0.0 { " (slack)" } else { "" },
            signals.slack_in_air
        );
    }
    if let (Some(q), Some(p), Some(w), Some(pump)) = (
        signals.stats("pump_q_m3_s"),
        signals.stats("supply_p_pa"),
        signals.stats("hydraulic_power_w"),
        model.hpu.pump,
    ) {
        let _ = writeln!(
            s,
            "  pump: flow peak {:.0} L/min of {:.0}; supply pressure {:.1}..{:.1} bar; power peak {:.0} kW",
            q.max * 60_000.0,
            pump.max_flow_m3_s * 60_000.0,
            p.min / 1e5,
            p.max / 1e5,
            w.max / 1e3
        );
    }
    for i in &signals.impacts {
        let _ = writeln!(s, "  impact: {}", i.describe());
    }
    for i in &signals.crane_impacts {
        let _ = writeln!(s, "  impact: {}", i.describe());
    }
    for (name, what) in [
        (
            "load_clearance_m",
            "load (hook and payload) to the structures",
        ),
        (
            "crane_clearance_m",
            "crane to the crane vessel's structures",
        ),
    ] {
        if let Some(c) = signals.stats(name).filter(|c| c.min.is_finite()) {
            let _ = writeln!(s, "  clearance: {what} at least {:.2} m", c.min);
        }
    }
    for l in &signals.landings {
        let _ = writeln!(
            s,
            "  landing: {:.3} m/s relative to the {} at t = {:.2} s (lowest corner {:.3} m/s); peak rope tension {:.1} kN (±{} s)",
            l.normal_speed_m_s,
            l.deck.name(),
            l.t_s,
            l.corner_speed_m_s,
            l.peak_tension_n / 1e3,
            crate::mechanics::load::SNATCH_WINDOW_S
        );
    }
}
