//! PNG plots of a run's signals, one figure per quantity and actuator, in the
//! manner of the thesis' figures 4.1–4.7: titled, axes labelled with units.

use std::path::{Path, PathBuf};
use std::sync::Once;

use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;

use crate::sim::Signals;

const WIDTH: u32 = 1200;
const HEIGHT: u32 = 700;
/// The plots' font family (registered by [`register_font`]).
pub(crate) const FONT: &str = "sans-serif";

/// Registers the embedded font once.
pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // the font ships inside a crate, so plots need no system fonts
        if plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        )
        .is_err()
        {
            tracing::warn!("could not register the plot font; plots will have no text");
        }
    });
}

/// One curve: a legend label, a signal column and a scale to the plotted unit.
struct Curve {
    label: &'static str,
    column: String,
    scale: f64,
}

/// One figure.
struct Figure {
    file: String,
    title: String,
    y_label: &'static str,
    curves: Vec<Curve>,
}

fn figures_for(actuator: &str, rotary: bool) -> Vec<Figure> {
    let c = |label, suffix: &str, scale| Curve {
        label,
        column: format!("{actuator}_{suffix}"),
        scale,
    };
    let (x_label, v_label, f_label, f_title, x_title, v_title, x_scale, v_scale, f_scale) =
        if rotary {
            (
                "slew angle [deg]",
                "slew rate [deg/s]",
                "torque at the king [kN·m]",
                "slew torque",
                "slew angle",
                "slew rate",
                180.0 / std::f64::consts::PI,
                180.0 / std::f64::consts::PI,
                1e-3,
            )
        } else {
            (
                "stroke x [m]",
                "velocity v [m/s]",
                "piston force [kN]",
                "piston force",
                "piston position",
                "piston velocity",
                1.0,
                1.0,
                1e-3,
            )
        };
    vec![
        Figure {
            file: format!("{actuator}_valve.png"),
            title: format!("{actuator}: valve command and spool opening"),
            y_label: "valve [-]",
            curves: vec![c("u_cmd (command)", "u_cmd", 1.0), c("u (spool)", "u", 1.0)],
        },
        Figure {
            file: format!("{actuator}_pressure.png"),
            title: format!("{actuator}: chamber pressures"),
            y_label: "pressure [bar]",
            curves: vec![c("p_A", "p_a", 1e-5), c("p_B", "p_b", 1e-5)],
        },
        Figure {
            file: format!("{actuator}_flow.png"),
            title: format!("{actuator}: valve flows (Q_A into A, Q_B out of B)"),
            y_label: "flow [L/min]",
            curves: vec![c("Q_A", "q_a", 60_000.0), c("Q_B", "q_b", 60_000.0)],
        },
        Figure {
            file: format!("{actuator}_position.png"),
            title: format!("{actuator}: {x_title}"),
            y_label: x_label,
            curves: vec![c("x", "x", x_scale)],
        },
        Figure {
            file: format!("{actuator}_velocity.png"),
            title: format!("{actuator}: {v_title}"),
            y_label: v_label,
            curves: vec![c("v", "v", v_scale)],
        },
        Figure {
            file: format!("{actuator}_force.png"),
            title: format!("{actuator}: {f_title}"),
            y_label: f_label,
            curves: vec![c("F", "f", f_scale)],
        },
    ]
}

/// Writes the plots of every actuator (named with `rotary` telling a motor) to
/// `dir`, returning the files written.
pub fn write_plots(
    dir: &Path,
    scene_name: &str,
    signals: &Signals,
    actuators: &[(String, bool)],
) -> Result<Vec<PathBuf>> {
    register_font();
    let t = signals
        .column("t")
        .ok_or_else(|| anyhow!("signals have no `t` column"))?;
    let mut written = Vec::new();
    for (name, rotary) in actuators {
        for fig in figures_for(name, *rotary) {
            let path = dir.join(&fig.file);
            draw(&path, scene_name, &t, signals, &fig)
                .with_context(|| format!("cannot plot {}", path.display()))?;
            written.push(path);
        }
    }
    Ok(written)
}

/// A figure of named signal columns with given labels, for other plots (joint angles).
pub fn write_custom_plot(
    path: &Path,
    scene_name: &str,
    signals: &Signals,
    title: &str,
    y_label: &'static str,
    curves: &[(&'static str, &str, f64)],
) -> Result<()> {
    register_font();
    let t = signals
        .column("t")
        .ok_or_else(|| anyhow!("signals have no `t` column"))?;
    let fig = Figure {
        file: String::new(),
        title: title.to_string(),
        y_label,
        curves: curves
            .iter()
            .map(|&(label, column, scale)| Curve {
                label,
                column: column.to_string(),
                scale,
            })
            .collect(),
    };
    draw(path, scene_name, &t, signals, &fig)
}

const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

fn draw(path: &Path, scene_name: &str, t: &[f64], signals: &Signals, fig: &Figure) -> Result<()> {
    let mut series = Vec::new();
    for curve in &fig.curves {
        let values = signals
            .column(&curve.column)
            .ok_or_else(|| anyhow!("no signal column `{}`", curve.column))?;
        series.push((
            curve.label,
            values
                .into_iter()
                .map(|v| v * curve.scale)
                .collect::<Vec<_>>(),
        ));
    }
    let t_end = t.last().copied().unwrap_or(1.0).max(1e-9);
    let (mut lo, mut hi) = series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-6 * hi.abs().max(1.0));
    let (lo, hi) = (lo - pad, hi + pad);

    let mut rgb = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{} — {}", fig.title, scene_name), (FONT, 26))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..t_end, lo..hi)
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc(fig.y_label)
            .label_style((FONT, 18))
            .axis_desc_style((FONT, 20))
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        for (i, (label, values)) in series.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            chart
                .draw_series(LineSeries::new(
                    t.iter().copied().zip(values.iter().copied()),
                    colour.stroke_width(2),
                ))
                .map_err(|e| anyhow!("{e}"))?
                .label(*label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 18))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    crate::output::write_png_rgb(path, WIDTH, HEIGHT, &rgb)
}
