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

/// The plots' drawing surface: plotters' RGB bitmap with the text drawn
/// here. plotters 0.3.7 places each glyph of its embedded-font text at the
/// pen position without the glyph's left side bearing, so the gaps between
/// letters follow their shapes ("v landing" read "vlanding", "slack_events"
/// "slack _events"); here each glyph is placed at its pen position plus its
/// bearing, with kerning, as the font's metrics say. Every other primitive is
/// the bitmap backend's own.
pub(crate) struct Canvas<'a>(BitMapBackend<'a>);

impl<'a> Canvas<'a> {
    /// A canvas over an RGB8 buffer of `size` pixels.
    pub(crate) fn with_buffer(rgb: &'a mut [u8], size: (u32, u32)) -> Self {
        Self(BitMapBackend::with_buffer(rgb, size))
    }
}

/// The embedded font's outlines (the face [`register_font`] gives plotters).
fn glyph_font() -> Option<&'static ab_glyph::FontRef<'static>> {
    static FONT_REF: std::sync::OnceLock<Option<ab_glyph::FontRef<'static>>> =
        std::sync::OnceLock::new();
    FONT_REF
        .get_or_init(|| ab_glyph::FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT).ok())
        .as_ref()
}

impl plotters_backend::DrawingBackend for Canvas<'_> {
    type ErrorType = <BitMapBackend<'static> as plotters_backend::DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(
        &mut self,
    ) -> Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }

    fn draw_pixel(
        &mut self,
        point: plotters_backend::BackendCoord,
        color: plotters_backend::BackendColor,
    ) -> Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: plotters_backend::BackendCoord,
        to: plotters_backend::BackendCoord,
        style: &S,
    ) -> Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: plotters_backend::BackendCoord,
        bottom_right: plotters_backend::BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<
        S: plotters_backend::BackendStyle,
        I: IntoIterator<Item = plotters_backend::BackendCoord>,
    >(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: plotters_backend::BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<
        S: plotters_backend::BackendStyle,
        I: IntoIterator<Item = plotters_backend::BackendCoord>,
    >(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: plotters_backend::BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, (iw, ih), src)
    }

    fn draw_text<S: plotters_backend::BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: plotters_backend::BackendCoord,
    ) -> Result<(), plotters_backend::DrawingErrorKind<Self::ErrorType>> {
        use ab_glyph::{Font as _, ScaleFont as _};
        use plotters_backend::text_anchor::{HPos, VPos};
        let color = style.color();
        let Some(font) = glyph_font() else {
            return Ok(());
        };
        if color.alpha == 0.0 {
            return Ok(());
        }
        // the layout box as plotters measures it (advances and kerning: right),
        // anchored as plotters anchors it
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| plotters_backend::DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let transform = style.transform();
        let (w, h) = self.get_size();
        let size = style.size() as f32;
        let scaled = font.as_scaled(size);
        let mut pen_x = 0.0f32;
        let mut previous = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = previous {
                pen_x += scaled.kern(p, id);
            }
            previous = Some(id);
            // the glyph at the pen, its baseline half the size below the top
            // (plotters' vertical convention, which its layout box assumes)
            let glyph = id.with_scale_and_position(size, ab_glyph::point(pen_x, size / 2.0));
            if let Some(outline) = scaled.outline_glyph(glyph) {
                let bounds = outline.px_bounds();
                let mut pixels = Vec::new();
                outline.draw(|x, y, coverage| pixels.push((x, y, coverage)));
                for (x, y, coverage) in pixels {
                    let (x, y) = transform.transform(
                        bounds.min.x as i32 + x as i32 + dx - min_x,
                        bounds.min.y as i32 + y as i32 + dy - min_y,
                    );
                    let (x, y) = (pos.0 + x, pos.1 + y);
                    if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                        self.draw_pixel(
                            (x, y),
                            plotters_backend::BackendColor {
                                alpha: color.alpha * f64::from(coverage),
                                rgb: color.rgb,
                            },
                        )?;
                    }
                }
            }
            pen_x += scaled.h_advance(id);
        }
        Ok(())
    }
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
        let root = Canvas::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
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

#[cfg(test)]
mod tests {
    use super::*;
    use ab_glyph::{Font as _, ScaleFont as _};

    /// The first column of each run of inked columns of a line of text.
    fn ink_starts(text: &str, size: f64) -> Vec<i32> {
        register_font();
        let (w, h) = (600u32, 100u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        {
            let root = Canvas::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            root.draw(&Text::new(text, (20, 20), (FONT, size).into_font()))
                .expect("draw");
            root.present().expect("present");
        }
        let inked = |x: u32| (0..h).any(|y| rgb[((y * w + x) * 3) as usize] < 128);
        let mut starts = Vec::new();
        let mut previous = false;
        for x in 0..w {
            let now = inked(x);
            if now && !previous {
                starts.push(x as i32);
            }
            previous = now;
        }
        starts
    }

    /// Each glyph's ink starts where the font's metrics put it: the pen
    /// (advances and kerning from the text's start) plus the glyph's left side
    /// bearing. plotters' own text drawing left the bearing out, so a glyph
    /// with a large one ("l") sat that far left of its place ("v landing"
    /// read "vlanding").
    #[test]
    fn glyphs_sit_where_the_font_s_metrics_put_them() {
        let size = 48.0;
        let text = "l _ l i _ v";
        let font = glyph_font().expect("the embedded font");
        let scaled = font.as_scaled(size as f32);
        let mut pen = 0.0f32;
        let mut previous = None;
        let mut expected = Vec::new();
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = previous {
                pen += scaled.kern(p, id);
            }
            previous = Some(id);
            if c != ' ' {
                expected.push(20.0 + pen + scaled.h_side_bearing(id));
            }
            pen += scaled.h_advance(id);
        }
        let got = ink_starts(text, size);
        assert_eq!(
            got.len(),
            expected.len(),
            "ink runs {got:?}, glyphs at {expected:?}"
        );
        for (g, e) in got.iter().zip(&expected) {
            assert!(
                (*g as f32 - e).abs() <= 1.0,
                "a glyph's ink starts at x = {g}, the font puts it at {e:.1} (all: {got:?} vs {expected:?})"
            );
        }
        // the bearings are large enough for the check to tell (l: several px)
        let l = scaled.h_side_bearing(scaled.glyph_id('l'));
        assert!(l >= 2.0, "l's bearing {l} px");
    }
}
