//! Motion RAO tables in WAMIT's `.4` format, and the response of a hull to a
//! wave component from a table or from the parametric model.
//!
//! A `.4` file has one line per period, heading and mode:
//! `PER BETA I MOD PHA RE IM` — period [s], heading β [deg] (the direction the
//! wave travels to, from the hull's +x towards +y), mode 1–6 (surge, sway,
//! heave, roll, pitch, yaw), modulus, phase [deg], real and imaginary parts.
//! Translations are per metre of wave amplitude, rotations per `A/ULEN` (the
//! table's length scale: with `ULEN` = 1 m they are rad/m). WAMIT's convention,
//! which this module keeps: the motion is `Re{X·A·e^{iωt}}` against the wave
//! `η = Re{A·e^{iωt}}` at the hull's origin, so the phase is a lead. Rows of
//! period 0 or −1 (WAMIT's infinite and zero periods) are skipped: the limits
//! below stand there.
//!
//! Between table points the complex value is interpolated linearly in ω and in
//! β. Headings are periodic; a table whose headings cover 0–180° only is taken
//! as a hull symmetric port to starboard and mirrored (`X(−β)` is `X(β)` with
//! sway, roll and yaw negated). Outside the table's frequencies: below its
//! lowest, linear in ω towards the long-wave limit at ω = 0 (the hull moves
//! with the water: heave 1, surge `−i·cos β`, sway `−i·sin β`, no rotation);
//! above its highest, the short-wave limit 0 (a hull does not follow waves
//! much shorter than itself). Never an extrapolation of the table's own slope.

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

/// A complex number `(re, im)`.
pub type Complex = (f64, f64);

/// The six degrees of freedom, in WAMIT's mode order.
pub const DOFS: usize = 6;

/// The DOFs' names, in mode order.
pub const DOF_NAMES: [&str; DOFS] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

/// The largest table file read.
pub const MAX_TABLE_BYTES: u64 = 16 << 20;

/// The largest heading spacing a table may leave around the circle [deg].
pub const MAX_HEADING_GAP_DEG: f64 = 45.0;

/// A motion RAO table: the complex response per unit wave amplitude on a grid
/// of frequencies × headings. (Its Debug text holds every value: the
/// fingerprint of a model's dynamics hashes it.)
#[derive(Debug, Clone, PartialEq)]
pub struct RaoTable {
    /// Where it was read from (messages, the FMU's packager).
    pub path: PathBuf,
    /// The length scale the rotations were divided by [m].
    pub ulen_m: f64,
    /// Angular frequencies, ascending [rad/s].
    pub omega_rad_s: Vec<f64>,
    /// Headings, ascending in [0, 360) after mirroring [rad].
    pub heading_rad: Vec<f64>,
    /// Per frequency, per heading, per DOF: `X` (rotations in rad/m).
    pub values: Vec<Vec<[Complex; DOFS]>>,
}

/// Where a table is wrong: line and column in its file (1-based; line 0: the
/// file as a whole) and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct TableError {
    /// The file.
    pub path: PathBuf,
    /// Line (1-based), 0 for the file as a whole.
    pub line: usize,
    /// Column (1-based).
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for TableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.path.display(), self.message)
        } else {
            write!(
                f,
                "{}:{}:{}: {}",
                self.path.display(),
                self.line,
                self.column,
                self.message
            )
        }
    }
}

impl RaoTable {
    /// Reads a `.4` file (at most [`MAX_TABLE_BYTES`]).
    pub fn read(path: &Path, ulen_m: f64) -> Result<Self, TableError> {
        use std::io::Read;
        let whole = |message: String| TableError {
            path: path.to_path_buf(),
            line: 0,
            column: 0,
            message,
        };
        let file = std::fs::File::open(path).map_err(|e| whole(format!("cannot open: {e}")))?;
        let mut bytes = Vec::new();
        file.take(MAX_TABLE_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| whole(format!("cannot read: {e}")))?;
        if bytes.len() as u64 > MAX_TABLE_BYTES {
            return Err(whole(format!(
                "larger than the {} MiB a RAO table may be",
                MAX_TABLE_BYTES >> 20
            )));
        }
        let text = String::from_utf8(bytes).map_err(|_| whole("not UTF-8 text".into()))?;
        Self::parse(&text, path, ulen_m)
    }

    /// Parses the text of a `.4` file (`path` for messages).
    pub fn parse(text: &str, path: &Path, ulen_m: f64) -> Result<Self, TableError> {
        let at = |line: usize, column: usize, message: String| TableError {
            path: path.to_path_buf(),
            line,
            column,
            message,
        };
        // (period, heading) → per mode: value and the line it came from
        type Cell = [Option<(Complex, usize)>; DOFS];
        let mut cells: Vec<((f64, f64), Cell)> = Vec::new();
        let mut rows = 0usize;
        for (n, line) in text.lines().enumerate() {
            let line_no = n + 1;
            let mut fields = Vec::with_capacity(7);
            let mut rest = line;
            let mut offset = 0;
            while let Some(start) = rest.find(|c: char| !c.is_whitespace()) {
                let tail = &rest[start..];
                let len = tail.find(char::is_whitespace).unwrap_or(tail.len());
                fields.push((offset + start + 1, &tail[..len]));
                offset += start + len;
                rest = &tail[len..];
            }
            if fields.is_empty() {
                continue;
            }
            if fields.len() != 7 {
                return Err(at(
                    line_no,
                    1,
                    format!(
                        "{} fields where a WAMIT .4 line has 7: PER BETA I MOD PHA RE IM",
                        fields.len()
                    ),
                ));
            }
            let mut nums = [0.0; 7];
            for (k, (col, f)) in fields.iter().enumerate() {
                let v: f64 = f.parse().map_err(|_| {
                    at(
                        line_no,
                        *col,
                        format!(
                            "`{f}` is not a number (field {} of PER BETA I MOD PHA RE IM)",
                            k + 1
                        ),
                    )
                })?;
                if !v.is_finite() {
                    return Err(at(line_no, *col, format!("`{f}` is not a finite number")));
                }
                nums[k] = v;
            }
            let [per, beta, mode, modulus, phase_deg, re, im] = nums;
            let mode_col = fields[2].0;
            if mode.fract() != 0.0 || !(1.0..=6.0).contains(&mode) {
                return Err(at(
                    line_no,
                    mode_col,
                    format!(
                        "mode {mode} is not a motion mode 1–6 (surge, sway, heave, roll, pitch, yaw)"
                    ),
                ));
            }
            if per <= 0.0 {
                // WAMIT's infinite (0) and zero (−1) periods: the limits stand there
                continue;
            }
            if !(-360.0..=720.0).contains(&beta) {
                return Err(at(
                    line_no,
                    fields[1].0,
                    format!("heading {beta}° is not an angle in degrees"),
                ));
            }
            // the modulus and phase must say what RE and IM say (a table cut or
            // edited by hand fails here, not as a wrong motion)
            let (m2, p2) = (re.hypot(im), im.atan2(re).to_degrees());
            let dp = ((phase_deg - p2 + 180.0).rem_euclid(360.0) - 180.0).abs();
            if (modulus - m2).abs() > 1e-3 * modulus.max(m2) + 1e-6
                || (m2 > 1e-4 * modulus.max(1e-3) && dp > 0.1)
            {
                return Err(at(
                    line_no,
                    fields[3].0,
                    format!(
                        "MOD {modulus} PHA {phase_deg}° do not match RE {re} IM {im} (|X| = {m2:.6}, arg X = {p2:.3}°)"
                    ),
                ));
            }
            let beta = beta.rem_euclid(360.0);
            let key = (per, beta);
            let i = match cells.iter().position(|(k, _)| *k == key) {
                Some(i) => i,
                None => {
                    cells.push((key, [None; DOFS]));
                    cells.len() - 1
                }
            };
            let slot = &mut cells[i].1[mode as usize - 1];
            if let Some((_, first)) = slot {
                return Err(at(
                    line_no,
                    mode_col,
                    format!(
                        "period {per} s, heading {beta}°, mode {mode} again (first on line {first})"
                    ),
                ));
            }
            // rotations: the table gives X·ULEN (per A/ULEN); rad per metre is X/ULEN·… = value / ULEN
            let scale = if mode >= 4.0 { 1.0 / ulen_m } else { 1.0 };
            *slot = Some(((re * scale, im * scale), line_no));
            rows += 1;
        }
        if rows == 0 {
            return Err(at(
                0,
                0,
                "no RAO lines (a WAMIT .4 file: PER BETA I MOD PHA RE IM per line)".into(),
            ));
        }
        let mut periods: Vec<f64> = cells.iter().map(|(k, _)| k.0).collect();
        let mut headings: Vec<f64> = cells.iter().map(|(k, _)| k.1).collect();
        for v in [&mut periods, &mut headings] {
            v.sort_by(f64::total_cmp);
            v.dedup();
        }
        // every period has every heading with all six modes
        for &per in &periods {
            for &beta in &headings {
                let cell = cells.iter().find(|(k, _)| *k == (per, beta));
                let missing: Vec<&str> = match cell {
                    None => DOF_NAMES.to_vec(),
                    Some((_, c)) => (0..DOFS)
                        .filter(|&d| c[d].is_none())
                        .map(|d| DOF_NAMES[d])
                        .collect(),
                };
                if !missing.is_empty() {
                    let line = cell
                        .and_then(|(_, c)| c.iter().flatten().map(|(_, l)| *l).min())
                        .unwrap_or(0);
                    return Err(at(
                        line,
                        1,
                        format!(
                            "period {per} s, heading {beta}°: no {} (each period needs every heading, each with the six modes)",
                            missing.join(", ")
                        ),
                    ));
                }
            }
        }
        let value = |per: f64, beta: f64| -> [Complex; DOFS] {
            let c = &cells
                .iter()
                .find(|(k, _)| *k == (per, beta))
                .map(|(_, c)| *c)
                .unwrap_or([None; DOFS]);
            std::array::from_fn(|d| c[d].map_or((0.0, 0.0), |(v, _)| v))
        };
        // headings: a half circle 0–180 is mirrored; then the circle may have no gap
        let half = headings.first() == Some(&0.0)
            && headings.last() == Some(&180.0)
            && headings.iter().all(|b| *b <= 180.0);
        let mut circle: Vec<(f64, f64, bool)> = headings.iter().map(|&b| (b, b, false)).collect();
        if half {
            for &b in headings.iter().rev() {
                if b > 0.0 && b < 180.0 {
                    circle.push((360.0 - b, b, true));
                }
            }
        }
        circle.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (i, (b, ..)) in circle.iter().enumerate() {
            let next = circle.get(i + 1).map_or(circle[0].0 + 360.0, |c| c.0);
            if next - b > MAX_HEADING_GAP_DEG + 1e-9 {
                return Err(at(
                    0,
                    0,
                    format!(
                        "headings jump from {b}° to {}°: a gap of {}° (give headings at most {MAX_HEADING_GAP_DEG}° apart around the circle, or 0–180° for a hull symmetric port to starboard)",
                        next.rem_euclid(360.0),
                        next - b
                    ),
                ));
            }
        }
        // mirror: y → −y negates sway, roll and yaw
        const MIRROR: [f64; DOFS] = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0];
        let mut by_omega: Vec<(f64, Vec<[Complex; DOFS]>)> = periods
            .iter()
            .map(|&per| {
                let row = circle
                    .iter()
                    .map(|&(_, source, mirrored)| {
                        let v = value(per, source);
                        if mirrored {
                            std::array::from_fn(|d| (v[d].0 * MIRROR[d], v[d].1 * MIRROR[d]))
                        } else {
                            v
                        }
                    })
                    .collect();
                (TAU / per, row)
            })
            .collect();
        by_omega.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Self {
            path: path.to_path_buf(),
            ulen_m,
            omega_rad_s: by_omega.iter().map(|r| r.0).collect(),
            heading_rad: circle.iter().map(|c| c.0.to_radians()).collect(),
            values: by_omega.into_iter().map(|r| r.1).collect(),
        })
    }

    /// The long-wave limit at heading `beta_rad`: the hull moves with the water.
    pub fn long_wave_limit(beta_rad: f64) -> [Complex; DOFS] {
        let (s, c) = beta_rad.sin_cos();
        [
            (0.0, -c),
            (0.0, -s),
            (1.0, 0.0),
            (0.0, 0.0),
            (0.0, 0.0),
            (0.0, 0.0),
        ]
    }

    /// The response at `omega_rad_s` and heading `beta_rad` (the direction the
    /// wave travels to, in the hull's frame), per unit amplitude.
    pub fn at(&self, omega_rad_s: f64, beta_rad: f64) -> [Complex; DOFS] {
        let row = |i: usize| self.at_heading(i, beta_rad);
        let w = &self.omega_rad_s;
        let (lo, hi) = (w[0], w[w.len() - 1]);
        if omega_rad_s > hi {
            return [(0.0, 0.0); DOFS];
        }
        if omega_rad_s <= lo {
            let f = if lo > 0.0 {
                (omega_rad_s / lo).max(0.0)
            } else {
                1.0
            };
            return lerp(&Self::long_wave_limit(beta_rad), &row(0), f);
        }
        let i = w
            .partition_point(|x| *x <= omega_rad_s)
            .clamp(1, w.len() - 1);
        let f = (omega_rad_s - w[i - 1]) / (w[i] - w[i - 1]);
        lerp(&row(i - 1), &row(i), f)
    }

    fn at_heading(&self, i: usize, beta_rad: f64) -> [Complex; DOFS] {
        let h = &self.heading_rad;
        let row = &self.values[i];
        let b = beta_rad.rem_euclid(TAU);
        let n = h.len();
        if n == 1 {
            return row[0];
        }
        // the interval [h[j], h[j+1]) holding b, cyclic
        let j = h.partition_point(|x| *x <= b);
        let (a, c) = if j == 0 || j == n {
            (n - 1, 0)
        } else {
            (j - 1, j)
        };
        let (ha, mut hc) = (h[a], h[c]);
        let mut bb = b;
        if c <= a {
            hc += TAU;
            if bb < ha {
                bb += TAU;
            }
        }
        let f = if hc > ha { (bb - ha) / (hc - ha) } else { 0.0 };
        lerp(&row[a], &row[c], f)
    }
}

fn lerp(a: &[Complex; DOFS], b: &[Complex; DOFS], f: f64) -> [Complex; DOFS] {
    std::array::from_fn(|d| {
        (
            a[d].0 + (b[d].0 - a[d].0) * f,
            a[d].1 + (b[d].1 - a[d].1) * f,
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(per: f64, beta: f64, mode: u32, re: f64, im: f64) -> String {
        format!(
            "{per} {beta} {mode} {} {} {re} {im}\n",
            re.hypot(im),
            im.atan2(re).to_degrees()
        )
    }

    fn table(headings: &[f64]) -> String {
        let mut t = String::new();
        for per in [4.0, 8.0] {
            for &b in headings {
                for mode in 1..=6 {
                    // a value that tells period, heading and mode apart
                    t += &line(per, b, mode, per + b / 100.0, f64::from(mode));
                }
            }
        }
        t
    }

    #[test]
    fn interpolates_linearly_in_omega_and_heading_and_mirrors_a_half_circle() {
        let headings: Vec<f64> = (0..=4).map(|i| f64::from(i) * 45.0).collect();
        let t = RaoTable::parse(&table(&headings), Path::new("t.4"), 1.0).expect("parses");
        // between 45° and 90° at the 8 s point: re = 8 + β/100 linear in β
        let w8 = TAU / 8.0;
        let x = t.at(w8, 60f64.to_radians());
        assert!(
            (x[2].0 - 8.6).abs() < 1e-12 && (x[2].1 - 3.0).abs() < 1e-12,
            "{x:?}"
        );
        // midway in ω between the two periods
        let wm = 0.5 * (TAU / 4.0 + w8);
        let x = t.at(wm, 0.0);
        assert!((x[0].0 - 6.0).abs() < 1e-12, "{x:?}");
        // the mirrored side: β = −60° is +60° with sway, roll, yaw negated
        let (p, m) = (t.at(w8, 60f64.to_radians()), t.at(w8, -60f64.to_radians()));
        for d in 0..DOFS {
            let s = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0][d];
            assert!((m[d].0 - s * p[d].0).abs() < 1e-12 && (m[d].1 - s * p[d].1).abs() < 1e-12);
        }
        // beyond the table: the long-wave limit at ω = 0, nothing above
        assert_eq!(t.at(0.0, 0.0), RaoTable::long_wave_limit(0.0));
        assert_eq!(t.at(10.0, 0.0), [(0.0, 0.0); DOFS]);
    }

    #[test]
    fn bad_tables_are_refused_at_their_place() {
        let err = |text: &str| RaoTable::parse(text, Path::new("t.4"), 1.0).expect_err("refused");
        let e = err("8 0 3 1 0 1 x\n");
        assert_eq!((e.line, e.column), (1, 13), "{e}");
        assert!(e.message.contains("not a number"), "{e}");
        let e = err("8 0 7 1 0 1 0\n");
        assert!(e.message.contains("mode 7"), "{e}");
        let e = err("8 0 3 2 0 1 0\n");
        assert!(e.message.contains("do not match"), "{e}");
        let e = err("8 0 3 1 0\n");
        assert!(e.message.contains("7: PER BETA"), "{e}");
        // a missing mode, named
        let mut t = table(&[0.0, 45.0, 90.0, 135.0, 180.0]);
        t = t
            .lines()
            .filter(|l| !l.starts_with("8 90 4 "))
            .collect::<Vec<_>>()
            .join("\n");
        let e = err(&t);
        assert!(e.message.contains("no roll"), "{e}");
        // a heading gap
        let e = err(&table(&[0.0, 90.0, 180.0]));
        assert!(e.message.contains("gap"), "{e}");
        let e = err("");
        assert!(e.message.contains("no RAO lines"), "{e}");
    }
}
