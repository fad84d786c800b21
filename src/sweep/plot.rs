//! Operability plots: per heading (and per value of any other swept key but
//! the seed) an Hs × Tp grid, each cell green where every case in it (every
//! seed) passed and red where one failed, labelled with the limiting metric
//! and its utilisation of the limit, as marine-operations reports show them.

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow};
use indexmap::IndexMap;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{CaseResult, Status, SweepManifest};
use crate::plots::{FONT, register_font};

/// The grid's row axis.
pub const HS_KEY: &str = "sea.hs_m";
/// The grid's column axis.
pub const TP_KEY: &str = "sea.tp_s";
/// Cases that differ only in this key share a cell (worst case shown).
pub const SEED_KEY: &str = "sea.seed";

/// A passing cell's fill by its utilisation (the limiting metric's share of
/// its limit): bands that part the cells near their limits, where operability
/// is decided (0.92 and 0.97 were two shades of one green), each named in the
/// plot's legend. The upper bound, the fill, the legend's label.
const BANDS: [(f64, RGBColor, &str); 5] = [
    (0.5, RGBColor(27, 120, 55), "under 0.5"),
    (0.8, RGBColor(70, 165, 80), "0.5–0.8"),
    (0.9, RGBColor(150, 205, 110), "0.8–0.9"),
    (0.95, RGBColor(215, 225, 120), "0.9–0.95"),
    (f64::INFINITY, RGBColor(245, 195, 85), "0.95–1"),
];
/// A failing cell's fill.
const FAIL_FILL: RGBColor = RGBColor(222, 84, 72);

/// The fill of a passing cell of utilisation `u`.
fn band_fill(u: f64) -> RGBColor {
    BANDS
        .iter()
        .find(|(upper, _, _)| u < *upper)
        .map_or(BANDS[BANDS.len() - 1].1, |b| b.1)
}

/// Text that reads on `fill`: white on the dark band, black elsewhere.
fn text_on(fill: RGBColor) -> RGBColor {
    let RGBColor(r, g, b) = fill;
    let luma = 0.2126 * f64::from(r) + 0.7152 * f64::from(g) + 0.0722 * f64::from(b);
    if luma < 110.0 { WHITE } else { BLACK }
}

const WIDTH: u32 = 1200;
const HEIGHT: u32 = 800;

/// Short labels of the metrics in cells.
fn short(metric: &str) -> &str {
    match metric {
        "diverged" => "diverged",
        "max_chamber_pressure_bar" => "p max",
        "relief_openings" => "relief",
        "min_supply_pressure_bar" => "p supply",
        "max_rope_tension_kn" => "T rope",
        "slack_events" => "slack",
        "landings" => "landings",
        "landing_speed_m_s" => "v landing",
        "landing_corner_speed_m_s" => "v corner",
        "max_tool_point_excursion_m" => "excursion",
        "tracking_rms_cm" => "tracking",
        "controller_saturated_pct" => "saturated",
        "compensation_vertical_pct" => "η vert",
        "compensation_horizontal_pct" => "η horiz",
        other => other,
    }
}

/// One cell: worst case over the cases in it.
#[derive(Clone)]
struct Cell {
    fail: bool,
    /// The limiting metric's value as text.
    value: String,
    limiting: String,
    utilisation: Option<f64>,
    cases: usize,
}

fn worse(a: &Cell, b: &CaseResult) -> bool {
    let bf = b.status == Status::Fail;
    let bu: f64 = b.utilisation.parse().unwrap_or(f64::INFINITY);
    let au = a.utilisation.unwrap_or(f64::INFINITY);
    (bf && !a.fail) || (bf == a.fail && bu > au)
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// Writes one plot per combination of the axes besides Hs, Tp and seed;
/// none when the sweep does not vary both Hs and Tp.
pub fn write_operability_plots(
    dir: &Path,
    m: &SweepManifest,
    results: &[CaseResult],
) -> Result<Vec<PathBuf>> {
    if !(m.axes.iter().any(|a| a == HS_KEY) && m.axes.iter().any(|a| a == TP_KEY)) {
        return Ok(Vec::new());
    }
    let others: Vec<&String> = m
        .axes
        .iter()
        .filter(|a| ![HS_KEY, TP_KEY, SEED_KEY].contains(&a.as_str()))
        .collect();
    let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
    let sorted_values = |key: &str| {
        let mut v: Vec<String> = Vec::new();
        for r in results {
            if let Some(x) = r.params.get(key)
                && !v.contains(x)
            {
                v.push(x.clone());
            }
        }
        v.sort_by(|a, b| num(a).total_cmp(&num(b)));
        v
    };
    let hs = sorted_values(HS_KEY);
    let tp = sorted_values(TP_KEY);
    // group: combination of the other axes → (hs, tp) → cell
    let mut groups: IndexMap<Vec<String>, IndexMap<(usize, usize), Cell>> = IndexMap::new();
    for r in results {
        let combo: Vec<String> = others
            .iter()
            .map(|k| r.params.get(*k).cloned().unwrap_or_default())
            .collect();
        let (Some(i), Some(j)) = (
            r.params
                .get(HS_KEY)
                .and_then(|v| hs.iter().position(|x| x == v)),
            r.params
                .get(TP_KEY)
                .and_then(|v| tp.iter().position(|x| x == v)),
        ) else {
            continue;
        };
        let cells = groups.entry(combo).or_default();
        let new = Cell {
            fail: r.status == Status::Fail,
            value: r.metrics.get(&r.limiting).cloned().unwrap_or_default(),
            limiting: r.limiting.clone(),
            utilisation: r.utilisation.parse().ok(),
            cases: 1,
        };
        match cells.get_mut(&(i, j)) {
            None => {
                cells.insert((i, j), new);
            }
            Some(c) => {
                let n = c.cases + 1;
                if worse(c, r) {
                    *c = new;
                }
                c.cases = n;
            }
        }
    }
    // plots in a stable order: the combinations sorted as text
    groups.sort_keys();
    register_font();
    let mut files = Vec::new();
    for (combo, cells) in &groups {
        let label: Vec<String> = others
            .iter()
            .zip(combo)
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        let file = if label.is_empty() {
            "operability.png".to_string()
        } else {
            let parts: Vec<String> = others
                .iter()
                .zip(combo)
                .map(|(k, v)| slug(&format!("{}-{v}", k.rsplit('.').next().unwrap_or(k))))
                .collect();
            format!("operability_{}.png", parts.join("_"))
        };
        let path = dir.join(file);
        draw(&path, m, &label.join(", "), &hs, &tp, cells)?;
        files.push(path);
    }
    Ok(files)
}

fn draw(
    path: &Path,
    m: &SweepManifest,
    subtitle: &str,
    hs: &[String],
    tp: &[String],
    cells: &IndexMap<(usize, usize), Cell>,
) -> Result<()> {
    let e = |e: DrawingAreaErrorKind<_>| anyhow!("cannot draw {}: {e}", path.display());
    let mut rgb = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = crate::plots::Canvas::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let title = format!("operability — sweep {}", m.name);
        root.draw(&Text::new(title, (40, 20), (FONT, 30).into_font()))
            .map_err(e)?;
        let limits: Vec<String> = m.limits.iter().map(|(k, b)| format!("{k} {b}")).collect();
        let sub = if subtitle.is_empty() {
            format!("limits: {}", limits.join(", "))
        } else {
            format!("{subtitle}; limits: {}", limits.join(", "))
        };
        root.draw(&Text::new(sub, (40, 60), (FONT, 17).into_font()))
            .map_err(e)?;
        let (x0, y0, x1, y1) = (130i32, 100i32, WIDTH as i32 - 40, HEIGHT as i32 - 130);
        let nx = tp.len().max(1) as i32;
        let ny = hs.len().max(1) as i32;
        let cw = (x1 - x0) / nx;
        let ch = (y1 - y0) / ny;
        let centre = Pos::new(HPos::Center, VPos::Center);
        for (j, t) in tp.iter().enumerate() {
            let x = x0 + cw * j as i32 + cw / 2;
            root.draw(&Text::new(
                t.clone(),
                (x, y0 + ch * ny + 18),
                TextStyle::from((FONT, 18).into_font()).pos(centre),
            ))
            .map_err(e)?;
        }
        for (i, h) in hs.iter().enumerate() {
            // Hs grows upwards
            let y = y0 + ch * (ny - 1 - i as i32) + ch / 2;
            root.draw(&Text::new(
                h.clone(),
                (x0 - 14, y),
                TextStyle::from((FONT, 18).into_font()).pos(Pos::new(HPos::Right, VPos::Center)),
            ))
            .map_err(e)?;
        }
        root.draw(&Text::new(
            "peak period Tp [s]",
            ((x0 + x1) / 2, y0 + ch * ny + 50),
            TextStyle::from((FONT, 20).into_font()).pos(centre),
        ))
        .map_err(e)?;
        root.draw(&Text::new(
            "Hs [m]",
            (40, (y0 + y1) / 2),
            TextStyle::from((FONT, 20).into_font()).pos(centre),
        ))
        .map_err(e)?;
        for i in 0..hs.len() {
            for j in 0..tp.len() {
                let cx = x0 + cw * j as i32;
                let cy = y0 + ch * (ny - 1 - i as i32);
                let (fill, text) = match cells.get(&(i, j)) {
                    None => (RGBColor(220, 220, 220), vec!["no case".to_string()]),
                    Some(c) => {
                        let value = c.value.parse::<f64>().map_or("n/a".to_string(), |v| {
                            format!("{}", (v * 1000.0).round() / 1000.0)
                        });
                        let u = match m.limits.get(&c.limiting) {
                            Some(b) => format!("{value} ({b})"),
                            None => value,
                        };
                        let fill = if c.fail {
                            FAIL_FILL
                        } else {
                            band_fill(c.utilisation.unwrap_or(0.0))
                        };
                        let mut t = vec![short(&c.limiting).to_string(), u];
                        if c.cases > 1 {
                            t.push(format!("worst of {}", c.cases));
                        }
                        (fill, t)
                    }
                };
                root.draw(&Rectangle::new(
                    [(cx + 2, cy + 2), (cx + cw - 2, cy + ch - 2)],
                    fill.filled(),
                ))
                .map_err(e)?;
                let lines = text.len() as i32;
                for (k, line) in text.iter().enumerate() {
                    let y = cy + ch / 2 + (k as i32 * 2 - (lines - 1)) * 10;
                    root.draw(&Text::new(
                        line.clone(),
                        (cx + cw / 2, y),
                        (FONT, 16).into_font().color(&text_on(fill)).pos(centre),
                    ))
                    .map_err(e)?;
                }
            }
        }
        // the legend: the bands of utilisation (value / limit of the limiting metric)
        let legend_y = HEIGHT as i32 - 44;
        root.draw(&Text::new(
            "within limits, utilisation:",
            (40, legend_y),
            TextStyle::from((FONT, 15).into_font()).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(e)?;
        let mut x = 225;
        for (fill, label) in BANDS
            .iter()
            .map(|(_, f, l)| (*f, *l))
            .chain([(FAIL_FILL, "a limit broken")])
        {
            root.draw(&Rectangle::new(
                [(x, legend_y - 9), (x + 26, legend_y + 9)],
                fill.filled(),
            ))
            .map_err(e)?;
            root.draw(&Text::new(
                label,
                (x + 32, legend_y),
                TextStyle::from((FONT, 15).into_font()).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(e)?;
            x += 150;
        }
        root.draw(&Text::new(
            "Cell: the limiting metric (the nearest to its limit, or the one broken), its value (its limit); with seeds, the worst case of the cell.",
            (40, HEIGHT as i32 - 16),
            (FONT, 15).into_font(),
        ))
        .map_err(e)?;
        root.present().map_err(e)?;
    }
    crate::output::write_png_rgb(path, WIDTH, HEIGHT, &rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distance(a: RGBColor, b: RGBColor) -> f64 {
        let d = |x: u8, y: u8| f64::from(x) - f64::from(y);
        (d(a.0, b.0).powi(2) + d(a.1, b.1).powi(2) + d(a.2, b.2).powi(2)).sqrt()
    }

    /// Cells near their limits are told apart: 0.92 and 0.97 (one green
    /// before) fall in different bands, every band differs from its
    /// neighbours and from the failing red by a visible step, and each
    /// cell's text reads on its fill.
    #[test]
    fn utilisations_near_the_limit_have_distinct_fills() {
        assert!(distance(band_fill(0.92), band_fill(0.97)) > 40.0);
        for pair in BANDS.windows(2) {
            assert!(
                distance(pair[0].1, pair[1].1) > 40.0,
                "{} and {}",
                pair[0].2,
                pair[1].2
            );
        }
        for (_, fill, label) in BANDS {
            assert!(
                distance(fill, FAIL_FILL) > 80.0,
                "{label} vs the failing red"
            );
            let text = text_on(fill);
            assert!(distance(fill, text) > 180.0, "{label}: text on its fill");
        }
        // the bands cover [0, 1] in order; a utilisation at or over 1 (a pass at
        // the limit) takes the last
        assert!(BANDS.windows(2).all(|p| p[0].0 < p[1].0));
        assert_eq!(band_fill(1.0), BANDS[4].1);
        assert_eq!(band_fill(0.0), BANDS[0].1);
    }
}
