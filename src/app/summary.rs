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
    let _ = writeln!(
        s,
        "  HPU: supply {} bar, tank {} bar",
        model.hpu.supply_pressure_pa / 1e5,
        model.hpu.tank_pressure_pa / 1e5
    );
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
                "slew motor: {} cm³/rev, gear {}",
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

/// Per-actuator summary of a run's signals.
pub fn run_summary(model: &Model, signals: &Signals) -> String {
    let mut s = String::new();
    let rows = signals.len();
    let t_end = if rows > 0 {
        signals.row(rows - 1)[0]
    } else {
        0.0
    };
    let _ = writeln!(
        s,
        "ran `{}` to t = {} s ({} signal rows)",
        model.name, t_end, rows
    );
    for a in &model.actuators {
        let col = |c: &str| {
            signals
                .column(&format!("{}_{c}", a.name))
                .unwrap_or_default()
        };
        let (x, v, pa, pb, f) = (col("x"), col("v"), col("p_a"), col("p_b"), col("f"));
        if x.is_empty() {
            continue;
        }
        let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let last = |v: &[f64]| v.last().copied().unwrap_or(f64::NAN);
        match &a.params {
            ActuatorParams::Cylinder(c) => {
                let t = signals.column("t").unwrap_or_default();
                let full = t
                    .iter()
                    .zip(&x)
                    .find(|(_, x)| **x >= c.stroke_m - 0.005)
                    .map_or("never".to_string(), |(t, _)| format!("at t = {t:.2} s"));
                let _ = writeln!(
                    s,
                    "  {}: stroke {:.4}..{:.4} m, final {:.4} m at {:.2e} m/s; p_A max {:.1} bar, p_B max {:.1} bar; force {:.1}..{:.1} kN; within 5 mm of full stroke: {full}",
                    a.name,
                    min(&x),
                    max(&x),
                    last(&x),
                    last(&v),
                    max(&pa) / 1e5,
                    max(&pb) / 1e5,
                    min(&f) / 1e3,
                    max(&f) / 1e3
                );
            }
            ActuatorParams::Motor(_) => {
                let _ = writeln!(
                    s,
                    "  {}: slew {:.2}..{:.2} deg, final {:.2} deg; p_A max {:.1} bar, p_B max {:.1} bar",
                    a.name,
                    min(&x).to_degrees(),
                    max(&x).to_degrees(),
                    last(&x).to_degrees(),
                    max(&pa) / 1e5,
                    max(&pb) / 1e5
                );
            }
        }
    }
    s
}
