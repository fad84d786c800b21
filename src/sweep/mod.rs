//! Operability sweeps: one base scene run over a grid of parameters (sea
//! states, seeds, payload masses, controller modes, any scene key), each case
//! deterministic and independent, so a sweep splits into shards for a cluster
//! scheduler, resumes after a crash and merges into one table.
//!
//! A sweep file names the base scene, fixed overrides (`[set]`), the axes
//! (`[axes]`: scene keys by their dotted path, each a list or a range), the
//! metrics to record and the limits that decide pass or fail. Every case has
//! an id derived from its parameters alone (FNV-1a of their canonical text),
//! so adding a value to an axis keeps the ids of the cases already run.
//!
//! `DIR/sweep.json` describes the sweep (every case, the fingerprint of what
//! decides the results); `DIR/cases/ID.json` holds one case's result, written
//! atomically; `merge` reads them into `DIR/results.csv` and the operability
//! plots. See docs/sweeps.md.

pub mod merge;
pub mod plot;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};
use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use crate::model::{Model, Plant};
use crate::scene::{Locator, Seg};
use crate::sim::{self, RunOptions, Signals};

/// The most cases one sweep may expand to.
pub const MAX_CASES: usize = 100_000;
/// The most values one range axis may have.
const MAX_AXIS_VALUES: usize = 10_000;
/// The largest sweep file read.
const MAX_SWEEP_BYTES: u64 = 1 << 20;
/// Version of the files in a sweep's output folder.
pub const FORMAT_VERSION: u32 = 1;

/// A metric a case records: name, unit, meaning.
pub struct MetricInfo {
    /// The name (a column of the results table).
    pub name: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
}

/// Every metric a case can record, in the results table's column order.
pub const METRICS: &[MetricInfo] = &[
    MetricInfo {
        name: "diverged",
        unit: "-",
        description: "1 when the run stopped on a non-finite or diverged state, else 0",
    },
    MetricInfo {
        name: "max_chamber_pressure_bar",
        unit: "bar",
        description: "highest chamber (cylinder) or line (motor) pressure of any actuator",
    },
    MetricInfo {
        name: "relief_openings",
        unit: "-",
        description: "port relief openings of all actuators (counted at the output interval)",
    },
    MetricInfo {
        name: "max_brake_pct",
        unit: "%",
        description: "peak torque of any holding brake as a share of its holding torque (100: it slipped)",
    },
    MetricInfo {
        name: "min_supply_pressure_bar",
        unit: "bar",
        description: "lowest supply-line pressure (pump HPU; the ideal HPU's constant otherwise)",
    },
    MetricInfo {
        name: "max_rope_tension_kn",
        unit: "kN",
        description: "peak hoist rope tension",
    },
    MetricInfo {
        name: "slack_events",
        unit: "-",
        description: "times the rope went slack with the payload clear of every deck (a snatch load follows), at the output interval",
    },
    MetricInfo {
        name: "landings",
        unit: "-",
        description: "payload contacts with a deck after at least 0.5 s clear",
    },
    MetricInfo {
        name: "landing_speed_m_s",
        unit: "m/s",
        description: "largest approach speed normal to the deck over all landings (re-contacts included)",
    },
    MetricInfo {
        name: "max_tool_point_excursion_m",
        unit: "m",
        description: "largest distance of the tool point from the controller's target (scenes with [control])",
    },
    MetricInfo {
        name: "tracking_rms_cm",
        unit: "cm",
        description: "RMS tool-point tracking error (scenes with [control])",
    },
    MetricInfo {
        name: "controller_saturated_pct",
        unit: "%",
        description: "share of the steps the controller scaled its commands down (scenes with [control])",
    },
    MetricInfo {
        name: "compensation_vertical_pct",
        unit: "%",
        description: "vertical compensation efficiency against the same case with the controller off (mode compensate)",
    },
    MetricInfo {
        name: "compensation_horizontal_pct",
        unit: "%",
        description: "horizontal compensation efficiency against the same case with the controller off (mode compensate)",
    },
];

fn metric_index(name: &str) -> Option<usize> {
    METRICS.iter().position(|m| m.name == name)
}

/// A bound on a metric.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Bound {
    /// The metric must stay at or below this value.
    Max(f64),
    /// The metric must stay at or above this value.
    Min(f64),
}

impl Bound {
    /// How much of the allowance a value uses: 1 at the limit, above 1 beyond
    /// it; infinite for a value the limit cannot judge (missing, non-finite).
    pub fn utilisation(self, value: Option<f64>) -> f64 {
        let Some(v) = value.filter(|v| v.is_finite()) else {
            return f64::INFINITY;
        };
        let r = match self {
            Bound::Max(m) if m > 0.0 => v / m,
            Bound::Max(m) => {
                if v <= m {
                    0.0
                } else {
                    f64::INFINITY
                }
            }
            Bound::Min(m) if v > 0.0 && m > 0.0 => m / v,
            Bound::Min(m) => {
                if v >= m {
                    0.0
                } else {
                    f64::INFINITY
                }
            }
        };
        r.max(0.0)
    }

    /// True when the value is within the bound.
    pub fn holds(self, value: Option<f64>) -> bool {
        match (self, value.filter(|v| v.is_finite())) {
            (Bound::Max(m), Some(v)) => v <= m,
            (Bound::Min(m), Some(v)) => v >= m,
            (_, None) => false,
        }
    }
}

/// One swept key and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted scene key, e.g. `sea.hs_m`.
    pub key: String,
    /// The values, in the file's order.
    pub values: Vec<toml::Value>,
}

/// A compiled sweep file.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep's name.
    pub name: String,
    /// What it answers.
    pub description: String,
    /// The base scene file.
    pub scene_path: PathBuf,
    /// The base scene's text.
    pub scene_text: String,
    /// Overrides applied to every case (dotted key, value).
    pub set: Vec<(String, toml::Value)>,
    /// The axes, slowest first.
    pub axes: Vec<Axis>,
    /// Indices into [`METRICS`] to record, in table order.
    pub metrics: Vec<usize>,
    /// Limits (index into [`METRICS`], bound), in the file's order.
    pub limits: Vec<(usize, Bound)>,
    /// Hash of everything that decides a case's result besides its parameters.
    pub fingerprint: String,
}

/// One case: its id and parameter values (axis order).
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Stable id from the parameters.
    pub id: String,
    /// (key, value) per axis.
    pub params: Vec<(String, toml::Value)>,
}

/// A stable hash of case parameters and fingerprints (case ids must not
/// change between Rust releases as the standard library's hash may).
fn fnv1a(bytes: &[u8]) -> u64 {
    crate::output::fnv1a(bytes, crate::output::FNV_OFFSET)
}

/// A parameter value as the results table and the ids write it: TOML's own
/// form, strings without quotes.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => {
            let mut s = String::new();
            crate::sim::signals::write_number(&mut s, *f);
            if !s.contains(['.', 'e', 'E', 'n', 'i']) {
                s.push_str(".0");
            }
            s
        }
        other => other.to_string(),
    }
}

impl Case {
    fn new(params: Vec<(String, toml::Value)>) -> Self {
        let mut canonical = String::new();
        for (k, v) in &params {
            canonical.push_str(k);
            canonical.push('=');
            canonical.push_str(&v.to_string());
            canonical.push('\n');
        }
        Self {
            id: format!("{:016x}", fnv1a(canonical.as_bytes())),
            params,
        }
    }

    /// `key=value, …` for messages.
    pub fn label(&self) -> String {
        self.params
            .iter()
            .map(|(k, v)| format!("{k}={}", value_text(v)))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn diag(path: &Path, loc: &Locator<'_>, at: &[Seg], message: impl Into<String>) -> anyhow::Error {
    let d = loc.diagnostic(at, message);
    anyhow::anyhow!(
        "{}:{}:{}: {} ({})",
        path.display(),
        d.line,
        d.column,
        d.message,
        d.key_path
    )
}

/// Flattens nested tables into dotted keys; `leaf` says which tables are
/// values themselves (an axis range).
fn flatten(
    table: &toml::Table,
    prefix: &str,
    leaf: &dyn Fn(&toml::Table) -> bool,
    out: &mut Vec<(String, toml::Value)>,
) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) if !leaf(t) => flatten(t, &key, leaf, out),
            other => out.push((key, other.clone())),
        }
    }
}

/// Path segments of a dotted key as written in the file (quoted or nested).
fn segs(table: &str, key: &str, quoted: bool) -> Vec<Seg> {
    let mut s = vec![Seg::Key(table.to_string())];
    if quoted {
        s.push(Seg::Key(key.to_string()));
    } else {
        s.extend(key.split('.').map(|k| Seg::Key(k.to_string())));
    }
    s
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Rounds a generated range value to 12 significant digits, so 0.1 steps
/// give 0.3, not 0.30000000000000004.
fn tidy(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let digits = 11 - v.abs().log10().floor() as i32;
    let scale = 10f64.powi(digits.clamp(-300, 300));
    (v * scale).round() / scale
}

/// The values of an axis range table `{ from, to, step }` or `{ from, to, count }`.
fn range_values(t: &toml::Table) -> Result<Vec<toml::Value>, String> {
    for k in t.keys() {
        if !["from", "to", "step", "count"].contains(&k.as_str()) {
            return Err(format!(
                "unknown key `{k}` in a range (expected from, to and step or count)"
            ));
        }
    }
    let get = |k: &str| {
        t.get(k)
            .map(|v| number(v).ok_or(format!("`{k}` must be a number")))
    };
    let from = get("from").ok_or("a range needs `from`")??;
    let to = get("to").ok_or("a range needs `to`")??;
    if !(from.is_finite() && to.is_finite()) || to < from {
        return Err(format!(
            "a range needs finite from ≤ to (got {from} … {to})"
        ));
    }
    let ints = matches!(t.get("from"), Some(toml::Value::Integer(_)))
        && matches!(t.get("to"), Some(toml::Value::Integer(_)))
        && t.get("step")
            .is_none_or(|s| matches!(s, toml::Value::Integer(_)));
    let n = match (get("step").transpose()?, t.get("count")) {
        (Some(_), Some(_)) => return Err("give `step` or `count`, not both".into()),
        (None, None) => return Err("a range needs `step` or `count`".into()),
        (Some(step), None) => {
            if !(step.is_finite() && step > 0.0) {
                return Err(format!("`step` must be a positive number (got {step})"));
            }
            let n = ((to - from) / step * (1.0 + 1e-12) + 1e-9).floor() + 1.0;
            if n > MAX_AXIS_VALUES as f64 {
                return Err(format!(
                    "the range has {n} values; at most {MAX_AXIS_VALUES}"
                ));
            }
            let n = n as usize;
            return Ok((0..n)
                .map(|i| {
                    let v = from + i as f64 * step;
                    if ints {
                        toml::Value::Integer(v.round() as i64)
                    } else {
                        toml::Value::Float(tidy(v))
                    }
                })
                .collect());
        }
        (None, Some(c)) => match c {
            toml::Value::Integer(c) if (1..=MAX_AXIS_VALUES as i64).contains(c) => *c as usize,
            _ => {
                return Err(format!(
                    "`count` must be a whole number in 1..={MAX_AXIS_VALUES}"
                ));
            }
        },
    };
    if n == 1 {
        return Ok(vec![toml::Value::Float(from)]);
    }
    Ok((0..n)
        .map(|i| toml::Value::Float(tidy(from + (to - from) * i as f64 / (n - 1) as f64)))
        .collect())
}

/// Sets `key` (dotted) to `value` in a scene document, creating tables (sweeps, FMU parameters).
pub fn set_key(
    doc: &mut toml_edit::DocumentMut,
    key: &str,
    value: &toml::Value,
) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let (last, tables) = parts.split_last().ok_or("an empty key")?;
    let mut table: &mut dyn toml_edit::TableLike = doc.as_table_mut();
    for (i, p) in tables.iter().enumerate() {
        let item = table
            .entry(p)
            .or_insert(toml_edit::Item::Table(toml_edit::Table::new()));
        table = item.as_table_like_mut().ok_or_else(|| {
            format!(
                "`{}` is a value in the scene, not a table",
                parts[..=i].join(".")
            )
        })?;
    }
    let v: toml_edit::Value = value
        .to_string()
        .parse()
        .map_err(|e| format!("cannot write the value {value}: {e}"))?;
    table.insert(last, toml_edit::Item::Value(v));
    Ok(())
}

impl Sweep {
    /// Reads and checks a sweep file; errors say file:line:col.
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::output::read_text_limited(path, MAX_SWEEP_BYTES)?;
        Self::parse(&text, path)
    }

    /// Checks sweep text; `path` locates messages and the base scene.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let loc = Locator::new(text);
        let doc: toml::Table = toml::from_str(text).map_err(|e| {
            let d = loc.diagnostic_at(e.span().unwrap_or(0..0), e.message().trim().to_string());
            anyhow::anyhow!("{}:{}:{}: {}", path.display(), d.line, d.column, d.message)
        })?;
        let err = |at: &[Seg], m: String| diag(path, &loc, at, m);
        for k in doc.keys() {
            if !["sweep", "set", "axes", "limits"].contains(&k.as_str()) {
                return Err(err(
                    &[Seg::Key(k.clone())],
                    format!("unknown table `{k}` (expected [sweep], [set], [axes], [limits])"),
                ));
            }
        }
        let table = |name: &str| -> Result<toml::Table> {
            match doc.get(name) {
                None => Ok(toml::Table::new()),
                Some(toml::Value::Table(t)) => Ok(t.clone()),
                Some(_) => Err(err(
                    &[Seg::Key(name.into())],
                    format!("`{name}` must be a table"),
                )),
            }
        };
        let head = table("sweep")?;
        if !doc.contains_key("sweep") {
            return Err(err(
                &[],
                "the sweep file needs a [sweep] table with `name` and `scene`".into(),
            ));
        }
        let s = |k: &str| Seg::Key(k.to_string());
        for k in head.keys() {
            if !["name", "description", "scene", "metrics"].contains(&k.as_str()) {
                return Err(err(
                    &[s("sweep"), s(k)],
                    format!("unknown key `{k}` (expected name, description, scene, metrics)"),
                ));
            }
        }
        let string = |k: &str| -> Result<Option<String>> {
            match head.get(k) {
                None => Ok(None),
                Some(toml::Value::String(v)) => Ok(Some(v.clone())),
                Some(_) => Err(err(&[s("sweep"), s(k)], format!("`{k}` must be a string"))),
            }
        };
        let name =
            string("name")?.ok_or_else(|| err(&[s("sweep")], "[sweep] needs `name`".into()))?;
        if name.is_empty()
            || name.len() > 64
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(err(
                &[s("sweep"), s("name")],
                format!(
                    "`name` must be 1–64 letters, digits, `_` or `-` (it names the output folder), got `{}`",
                    crate::output::escape(&name)
                ),
            ));
        }
        let description = string("description")?.unwrap_or_default();
        let scene_rel = string("scene")?.ok_or_else(|| {
            err(
                &[s("sweep")],
                "[sweep] needs `scene`: the base scene file".into(),
            )
        })?;
        let base_dir = path.parent().unwrap_or(Path::new("."));
        let scene_path = base_dir.join(&scene_rel);
        let scene_text =
            crate::output::read_text_limited(&scene_path, crate::scene::MAX_SCENE_BYTES)
                .map_err(|e| err(&[s("sweep"), s("scene")], format!("{e:#}")))?;

        // metrics: all by default
        let metrics = match head.get("metrics") {
            None => (0..METRICS.len()).collect::<Vec<_>>(),
            Some(toml::Value::Array(a)) => {
                let mut out = Vec::new();
                for (i, v) in a.iter().enumerate() {
                    let at = [s("sweep"), s("metrics"), Seg::Index(i)];
                    let name = v
                        .as_str()
                        .ok_or_else(|| err(&at, "a metric is a string".into()))?;
                    let m = metric_index(name).ok_or_else(|| {
                        err(
                            &at,
                            format!(
                                "unknown metric `{}`; metrics: {}",
                                crate::output::escape(name),
                                metric_names()
                            ),
                        )
                    })?;
                    if !out.contains(&m) {
                        out.push(m);
                    }
                }
                out
            }
            Some(_) => {
                return Err(err(
                    &[s("sweep"), s("metrics")],
                    "`metrics` must be a list of metric names".into(),
                ));
            }
        };

        let mut set = Vec::new();
        flatten(&table("set")?, "", &|_| false, &mut set);
        let mut raw_axes = Vec::new();
        let is_range = |t: &toml::Table| t.contains_key("from");
        flatten(&table("axes")?, "", &is_range, &mut raw_axes);
        let axes_table = table("axes")?;
        let mut axes = Vec::new();
        for (key, value) in raw_axes {
            let at = segs("axes", &key, axes_table.contains_key(&key));
            let values = match &value {
                toml::Value::Array(a) => {
                    if a.is_empty() {
                        return Err(err(&at, format!("axis `{key}` has no values")));
                    }
                    if a.len() > MAX_AXIS_VALUES {
                        return Err(err(
                            &at,
                            format!(
                                "axis `{key}` has {} values; at most {MAX_AXIS_VALUES}",
                                a.len()
                            ),
                        ));
                    }
                    a.clone()
                }
                toml::Value::Table(t) => {
                    range_values(t).map_err(|m| err(&at, format!("axis `{key}`: {m}")))?
                }
                _ => {
                    return Err(err(
                        &at,
                        format!(
                            "axis `{key}` must be a list of values or a range {{ from, to, step }}"
                        ),
                    ));
                }
            };
            let mut seen = Vec::new();
            for v in &values {
                let t = v.to_string();
                if seen.contains(&t) {
                    return Err(err(&at, format!("axis `{key}` repeats the value {t}")));
                }
                seen.push(t);
            }
            if set.iter().any(|(k, _)| *k == key) {
                return Err(err(&at, format!("`{key}` is both set and swept")));
            }
            axes.push(Axis { key, values });
        }
        let cases_n = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
            .filter(|&n| n <= MAX_CASES);
        if cases_n.is_none() {
            return Err(err(
                &[s("axes")],
                format!("the axes expand to more than {MAX_CASES} cases"),
            ));
        }

        let mut limits = Vec::new();
        let lim = table("limits")?;
        for (k, v) in &lim {
            let at = [s("limits"), s(k)];
            let m = metric_index(k).ok_or_else(|| {
                err(
                    &at,
                    format!(
                        "unknown metric `{}`; metrics: {}",
                        crate::output::escape(k),
                        metric_names()
                    ),
                )
            })?;
            let t = v.as_table().ok_or_else(|| {
                err(
                    &at,
                    format!("limit `{k}` must be a table {{ max = … }} or {{ min = … }}"),
                )
            })?;
            let bound = match (t.get("max").map(number), t.get("min").map(number), t.len()) {
                (Some(Some(x)), None, 1) if x.is_finite() => Bound::Max(x),
                (None, Some(Some(x)), 1) if x.is_finite() => Bound::Min(x),
                _ => {
                    return Err(err(
                        &at,
                        format!("limit `{k}` must be {{ max = NUMBER }} or {{ min = NUMBER }}"),
                    ));
                }
            };
            limits.push((m, bound));
        }
        let mut metrics = metrics;
        for (m, _) in &limits {
            if !metrics.contains(m) {
                metrics.push(*m);
            }
        }
        metrics.sort_unstable();

        let mut fp = String::new();
        fp.push_str(&scene_text);
        for (k, v) in &set {
            fp.push_str(&format!("\nset {k}={v}"));
        }
        for m in &metrics {
            fp.push_str(&format!("\nmetric {}", METRICS[*m].name));
        }
        for (m, b) in &limits {
            fp.push_str(&format!("\nlimit {} {b:?}", METRICS[*m].name));
        }
        let sweep = Self {
            name,
            description,
            scene_path,
            scene_text,
            set,
            axes,
            metrics,
            limits,
            fingerprint: format!("{:016x}", fnv1a(fp.as_bytes())),
        };
        // every case's scene must compile before any runs
        let cases = sweep.cases()?;
        for case in &cases {
            sweep.model(case)?;
        }
        Ok(sweep)
    }

    /// Every case, sorted by id (the order shards slice).
    pub fn cases(&self) -> Result<Vec<Case>> {
        let mut cases = vec![Vec::new()];
        for axis in &self.axes {
            let mut next = Vec::with_capacity(cases.len() * axis.values.len());
            for c in &cases {
                for v in &axis.values {
                    let mut p: Vec<(String, toml::Value)> = c.clone();
                    p.push((axis.key.clone(), v.clone()));
                    next.push(p);
                }
            }
            cases = next;
        }
        let mut cases: Vec<Case> = cases.into_iter().map(Case::new).collect();
        cases.sort_by(|a, b| a.id.cmp(&b.id));
        if let Some(w) = cases.windows(2).find(|w| w[0].id == w[1].id) {
            bail!(
                "two cases share the id {} ({} and {}); change an axis value",
                w[0].id,
                w[0].label(),
                w[1].label()
            );
        }
        Ok(cases)
    }

    /// The scene text of a case: the base with `[set]` and the case's values.
    pub fn scene_text(&self, case: &Case) -> Result<String> {
        let mut doc: toml_edit::DocumentMut = self
            .scene_text
            .parse()
            .with_context(|| format!("{}: not a TOML document", self.scene_path.display()))?;
        for (k, v) in self.set.iter().chain(&case.params) {
            set_key(&mut doc, k, v)
                .map_err(|m| anyhow::anyhow!("case {} ({}): `{k}`: {m}", case.id, case.label()))?;
        }
        Ok(doc.to_string())
    }

    /// The compiled model of a case.
    pub fn model(&self, case: &Case) -> Result<Model> {
        let text = self.scene_text(case)?;
        crate::scene::load_str(&text, &self.scene_path).map_err(|e| {
            anyhow::anyhow!(
                "case {} ({}) of the sweep: {e}\n(the scene is {} with the sweep's [set] and the case's values)",
                case.id,
                case.label(),
                self.scene_path.display()
            )
        })
    }
}

fn metric_names() -> String {
    METRICS
        .iter()
        .map(|m| m.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// How a case came out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Every limit held.
    Pass,
    /// A limit was broken (or the run diverged).
    Fail,
}

impl Status {
    /// `pass` or `fail`.
    pub fn word(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "fail",
        }
    }
}

impl std::fmt::Display for Bound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Bound::Max(x) => write!(f, "≤ {x}"),
            Bound::Min(x) => write!(f, "≥ {x}"),
        }
    }
}

/// ` (limiting METRIC = VALUE, limit ≤ X)` for a case's report line.
pub fn limiting_text(m: &SweepManifest, r: &CaseResult) -> String {
    match (m.limits.get(&r.limiting), r.metrics.get(&r.limiting)) {
        (Some(b), Some(v)) => {
            let v = if v.is_empty() { "n/a" } else { v.as_str() };
            format!(" (limiting {} = {v}, limit {b})", r.limiting)
        }
        _ if !r.limiting.is_empty() => format!(" ({})", r.limiting),
        _ => String::new(),
    }
}

/// One case's result file (`DIR/cases/ID.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// [`FORMAT_VERSION`].
    pub version: u32,
    /// The sweep's name.
    pub sweep: String,
    /// The sweep's fingerprint when the case ran.
    pub fingerprint: String,
    /// The case id.
    pub id: String,
    /// Parameter values as the table writes them (axis order).
    pub params: IndexMap<String, String>,
    /// Pass or fail.
    pub status: Status,
    /// The metric closest to (or furthest beyond) its limit; empty without limits.
    pub limiting: String,
    /// That metric's utilisation of its limit (1 = at the limit), as text.
    pub utilisation: String,
    /// Recorded metrics as text (shortest round-trip digits; empty: not applicable).
    pub metrics: IndexMap<String, String>,
    /// Why the run stopped early, if it did.
    pub message: String,
}

/// Runs a case's model to its duration and computes its metrics (`None`:
/// the metric does not apply to this scene). A run that diverges is a
/// result (`diverged` = 1, with what it recorded up to the stop); a run that
/// could not start is an error.
pub fn run_case(
    sweep: &Sweep,
    model: &Model,
    interrupt: Option<&AtomicBool>,
) -> Result<(Vec<Option<f64>>, String)> {
    let signals_of = |model: &Model| -> Result<(Signals, Option<sim::SimError>)> {
        let mut progress = |_: f64| {};
        let mut options = RunOptions {
            duration_s: model.duration_s,
            progress: &mut progress,
            frames: None,
            external: None,
            replay: None,
            state: sim::crane::StateIo::default(),
            interrupt,
            sink: None,
            stream_only: true,
            // a sweep's parallelism is its jobs: each case on one CPU, its
            // hydraulic task's steps computed in its sim thread (same bits)
            placement: Some(crate::hydraulics::task::Placement::SimThread),
        };
        match sim::run(model, &mut options) {
            Ok(s) => Ok((s, None)),
            Err((s, e)) => match e {
                sim::SimError::NonFinite { .. } | sim::SimError::Diverged { .. } => {
                    Ok((s, Some(e)))
                }
                other => Err(anyhow::anyhow!("{other}")),
            },
        }
    };
    let wants = |name: &str| sweep.metrics.iter().any(|&m| METRICS[m].name == name);
    let compensating = model
        .control
        .as_ref()
        .is_some_and(|c| c.mode == crate::control::Mode::Compensate);
    let reference = if compensating
        && (wants("compensation_vertical_pct") || wants("compensation_horizontal_pct"))
    {
        let mut off = model.clone();
        off.control = model
            .control
            .as_ref()
            .map(crate::control::ControlModel::off);
        let (s, e) = signals_of(&off)?;
        if e.is_some() { None } else { s.tracking }
    } else {
        None
    };
    let (signals, failure) = signals_of(model)?;
    let values = sweep
        .metrics
        .iter()
        .map(|&m| {
            metric(
                METRICS[m].name,
                model,
                &signals,
                failure.is_some(),
                reference.as_ref(),
            )
        })
        .collect();
    Ok((values, failure.map(|e| e.to_string()).unwrap_or_default()))
}

/// One metric of a finished run.
fn metric(
    name: &str,
    model: &Model,
    s: &Signals,
    diverged: bool,
    reference: Option<&crate::control::TrackingStats>,
) -> Option<f64> {
    let stat = |c: &str| s.stats(c).filter(|_| s.recorded() > 0);
    let actuators = || model.actuators.iter().map(|a| a.name.as_str());
    match name {
        "diverged" => Some(if diverged { 1.0 } else { 0.0 }),
        "max_chamber_pressure_bar" => actuators()
            .flat_map(|a| [format!("{a}_p_a"), format!("{a}_p_b")])
            .filter_map(|c| stat(&c).map(|x| x.max))
            .reduce(f64::max)
            .map(|p| p / 1e5),
        "relief_openings" => {
            let n: Vec<u64> = actuators()
                .flat_map(|a| [format!("{a}_q_relief_a"), format!("{a}_q_relief_b")])
                .filter_map(|c| s.stats(&c).map(|x| x.rises))
                .collect();
            (!n.is_empty()).then(|| n.iter().sum::<u64>() as f64)
        }
        "max_brake_pct" => model
            .actuators
            .iter()
            .filter_map(|a| {
                let hold = a.brake?.holding_torque_n_m;
                let t = stat(&format!("{}_brake_n_m", a.name))?;
                Some(100.0 * t.max.abs().max(t.min.abs()) / hold)
            })
            .reduce(f64::max),
        "min_supply_pressure_bar" => match stat("supply_p_pa") {
            Some(p) => Some(p.min / 1e5),
            None => {
                matches!(model.plant, Plant::Crane(_)).then_some(model.hpu.supply_pressure_pa / 1e5)
            }
        },
        "max_rope_tension_kn" => stat("rope_tension_n").map(|t| t.max / 1e3),
        "slack_events" => stat("rope_tension_n").map(|_| s.slack_in_air as f64),
        "landings" => stat("rope_tension_n").map(|_| s.landings.len() as f64),
        "landing_speed_m_s" => s
            .landings
            .iter()
            .map(|l| l.normal_speed_m_s)
            .reduce(f64::max),
        "max_tool_point_excursion_m" => s.tracking.map(|t| t.max_m),
        "tracking_rms_cm" => s.tracking.map(|t| t.rms_norm_m() * 100.0),
        "controller_saturated_pct" => s
            .tracking
            .map(|t| 100.0 * t.saturated as f64 / t.samples.max(1) as f64),
        "compensation_vertical_pct" | "compensation_horizontal_pct" => {
            let (v, h) = crate::control::efficiency(s.tracking.as_ref()?, reference?);
            Some(
                100.0
                    * if name == "compensation_vertical_pct" {
                        v
                    } else {
                        h
                    },
            )
        }
        _ => None,
    }
}

/// Judges a case's metrics against the sweep's limits: status, limiting
/// metric and its utilisation.
pub fn judge(
    sweep: &Sweep,
    values: &[Option<f64>],
    diverged: bool,
) -> (Status, String, Option<f64>) {
    let value_of = |m: usize| {
        sweep
            .metrics
            .iter()
            .position(|&x| x == m)
            .and_then(|i| values[i])
    };
    let mut worst: Option<(usize, f64)> = None;
    let mut pass = !diverged;
    for &(m, bound) in &sweep.limits {
        let v = value_of(m);
        if !bound.holds(v) {
            pass = false;
        }
        let u = bound.utilisation(v);
        if worst.is_none_or(|(_, w)| u > w) {
            worst = Some((m, u));
        }
    }
    let status = if pass { Status::Pass } else { Status::Fail };
    if diverged {
        return (status, "diverged".into(), None);
    }
    match worst {
        Some((m, u)) => (
            status,
            METRICS[m].name.to_string(),
            u.is_finite().then_some(u),
        ),
        None => (status, String::new(), None),
    }
}

fn num_text(v: Option<f64>) -> String {
    let mut s = String::new();
    if let Some(v) = v {
        crate::sim::signals::write_number(&mut s, v);
    }
    s
}

/// The description of a sweep in its output folder (`DIR/sweep.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepManifest {
    /// [`FORMAT_VERSION`].
    pub version: u32,
    /// The sweep's name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// The fingerprint of what decides the results.
    pub fingerprint: String,
    /// The axes' keys, slowest first.
    pub axes: Vec<String>,
    /// The recorded metrics, in table order.
    pub metrics: Vec<String>,
    /// The limits: metric → bound.
    pub limits: IndexMap<String, Bound>,
    /// Every case: id → parameter values as text.
    pub cases: IndexMap<String, IndexMap<String, String>>,
}

impl Sweep {
    /// The manifest of this sweep.
    pub fn manifest(&self) -> Result<SweepManifest> {
        Ok(SweepManifest {
            version: FORMAT_VERSION,
            name: self.name.clone(),
            description: self.description.clone(),
            fingerprint: self.fingerprint.clone(),
            axes: self.axes.iter().map(|a| a.key.clone()).collect(),
            metrics: self
                .metrics
                .iter()
                .map(|&m| METRICS[m].name.to_string())
                .collect(),
            limits: self
                .limits
                .iter()
                .map(|&(m, b)| (METRICS[m].name.to_string(), b))
                .collect(),
            cases: self
                .cases()?
                .into_iter()
                .map(|c| {
                    let p = c
                        .params
                        .iter()
                        .map(|(k, v)| (k.clone(), value_text(v)))
                        .collect();
                    (c.id, p)
                })
                .collect(),
        })
    }
}

/// Which slice of the cases a process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// All cases.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N` (0 ≤ I < N).
    pub fn parse(s: &str) -> Result<Self> {
        let bad = || {
            anyhow::anyhow!(
                "--shard `{}` must be I/N with 0 ≤ I < N (e.g. 0/4)",
                crate::output::escape(s)
            )
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        Self::new(index, count).ok_or_else(bad)
    }

    fn new(index: usize, count: usize) -> Option<Self> {
        (count >= 1 && index < count && count <= MAX_CASES).then_some(Self { index, count })
    }

    /// The shard from a scheduler's environment, when one is set: Kubernetes
    /// Indexed Jobs (`JOB_COMPLETION_INDEX`, with `CRANETWIN_SHARDS` = the
    /// completions), Slurm job arrays (`SLURM_ARRAY_TASK_ID` −
    /// `SLURM_ARRAY_TASK_MIN`, `SLURM_ARRAY_TASK_COUNT`), AWS Batch array jobs
    /// (`AWS_BATCH_JOB_ARRAY_INDEX`, with `CRANETWIN_SHARDS` = the array size).
    pub fn from_env(get: &dyn Fn(&str) -> Option<String>) -> Result<Option<(Self, &'static str)>> {
        let num = |name: &str| -> Result<Option<usize>> {
            match get(name) {
                None => Ok(None),
                Some(v) => v.trim().parse().map(Some).map_err(|_| {
                    anyhow::anyhow!(
                        "{name}=`{}` is not a whole number",
                        crate::output::escape(&v)
                    )
                }),
            }
        };
        let need_count = |who: &str| -> Result<usize> {
            num("CRANETWIN_SHARDS")?.ok_or_else(|| {
                anyhow::anyhow!("{who} is set but CRANETWIN_SHARDS (the number of shards) is not; set it to the job's completions / array size, or pass --shard I/N")
            })
        };
        let found = if let Some(i) = num("JOB_COMPLETION_INDEX")? {
            Some((
                i,
                need_count("JOB_COMPLETION_INDEX")?,
                "Kubernetes JOB_COMPLETION_INDEX",
            ))
        } else if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let count = num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
                anyhow::anyhow!("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not")
            })?;
            let i = id.checked_sub(min).ok_or_else(|| {
                anyhow::anyhow!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}")
            })?;
            Some((i, count, "Slurm SLURM_ARRAY_TASK_ID"))
        } else if let Some(i) = num("AWS_BATCH_JOB_ARRAY_INDEX")? {
            Some((
                i,
                need_count("AWS_BATCH_JOB_ARRAY_INDEX")?,
                "AWS Batch AWS_BATCH_JOB_ARRAY_INDEX",
            ))
        } else {
            None
        };
        match found {
            None => Ok(None),
            Some((i, n, who)) => Self::new(i, n).map(|s| Some((s, who))).ok_or_else(|| {
                anyhow::anyhow!("{who}: shard {i} of {n} is not a valid slice (0 ≤ index < count)")
            }),
        }
    }

    /// True when the case at `position` (in id order) belongs to this shard.
    pub fn takes(self, position: usize) -> bool {
        position % self.count == self.index
    }
}

/// What `sweep` was asked to do.
pub struct SweepRequest<'a> {
    /// The sweep file.
    pub sweep: PathBuf,
    /// The output folder (default `out/sweeps/NAME`).
    pub out: Option<PathBuf>,
    /// Parallel cases.
    pub jobs: usize,
    /// The slice to run.
    pub shard: Shard,
    /// Set by a signal handler: no new case starts, running ones stop.
    pub interrupt: Option<&'a AtomicBool>,
    /// Called with a line per finished case.
    pub report: &'a (dyn Fn(&str) + Sync),
}

/// What a sweep run did.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutcome {
    /// Cases in this shard.
    pub in_shard: usize,
    /// Of those, already done before (skipped).
    pub skipped: usize,
    /// Run now.
    pub ran: usize,
    /// Of those run now: passed.
    pub passed: usize,
    /// Cases that could not run (not written; a rerun tries them again).
    pub errors: Vec<String>,
    /// True when interrupted before the shard was done.
    pub interrupted: bool,
    /// The output folder.
    pub out: PathBuf,
}

/// The result file of a case.
pub fn case_path(out: &Path, id: &str) -> PathBuf {
    out.join("cases").join(format!("{id}.json"))
}

/// Reads a case result; `None` when absent or not readable as one.
pub fn read_case(path: &Path) -> Option<CaseResult> {
    let bytes = crate::output::read_bytes_limited(path, 1 << 20).ok()?;
    serde_json::from_slice(&bytes).ok()
}

/// `cranetwin sweep`: runs this shard's cases not yet done, `jobs` at a time,
/// each result written atomically as it finishes.
pub fn run(req: &SweepRequest<'_>) -> Result<SweepOutcome> {
    let sweep = Sweep::load(&req.sweep)?;
    if !(1..=256).contains(&req.jobs) {
        bail!("--jobs {} must be 1..=256", req.jobs);
    }
    let out = req
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join("sweeps").join(&sweep.name));
    let manifest = sweep.manifest()?;
    let manifest_path = out.join("sweep.json");
    if let Ok(bytes) = crate::output::read_bytes_limited(&manifest_path, 64 << 20) {
        let old: SweepManifest = serde_json::from_slice(&bytes).with_context(|| {
            format!(
                "{} is not a sweep description; choose another --out",
                manifest_path.display()
            )
        })?;
        if old.name != manifest.name {
            bail!(
                "{} holds the results of sweep `{}`, not `{}`; choose another --out",
                out.display(),
                crate::output::escape(&old.name),
                manifest.name
            );
        }
    }
    let json = serde_json::to_string_pretty(&manifest)? + "\n";
    crate::output::write_atomic(&manifest_path, json.as_bytes())?;
    std::fs::create_dir_all(out.join("cases"))
        .with_context(|| format!("cannot create {}", out.join("cases").display()))?;

    let cases = sweep.cases()?;
    let mine: Vec<&Case> = cases
        .iter()
        .enumerate()
        .filter(|(i, _)| req.shard.takes(*i))
        .map(|(_, c)| c)
        .collect();
    let todo: Vec<&Case> = mine
        .iter()
        .copied()
        .filter(|c| {
            read_case(&case_path(&out, &c.id))
                .is_none_or(|r| r.fingerprint != sweep.fingerprint || r.version != FORMAT_VERSION)
        })
        .collect();
    let skipped = mine.len() - todo.len();
    (req.report)(&format!(
        "sweep `{}`: {} cases, shard {}/{} has {}: {} done before, {} to run on {} job(s)",
        sweep.name,
        cases.len(),
        req.shard.index,
        req.shard.count,
        mine.len(),
        skipped,
        todo.len(),
        req.jobs.min(todo.len().max(1))
    ));
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let passed = AtomicUsize::new(0);
    let errors = std::sync::Mutex::new(Vec::new());
    let stop = || req.interrupt.is_some_and(|f| f.load(Ordering::Relaxed));
    std::thread::scope(|scope| {
        for _ in 0..req.jobs.min(todo.len()) {
            scope.spawn(|| {
                loop {
                    if stop() {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = todo.get(k) else { break };
                    match run_one(&sweep, case, &out, req.interrupt) {
                        Ok(Some(r)) => {
                            if r.status == Status::Pass {
                                passed.fetch_add(1, Ordering::Relaxed);
                            }
                            let n = finished.fetch_add(1, Ordering::Relaxed) + 1;
                            (req.report)(&format!(
                                "[{n}/{}] {} {}{}: {}",
                                todo.len(),
                                r.id,
                                r.status.word(),
                                limiting_text(&manifest, &r),
                                case.label()
                            ));
                        }
                        Ok(None) => break, // interrupted
                        Err(e) => {
                            (req.report)(&format!("case {} failed to run: {e:#}", case.id));
                            if let Ok(mut v) = errors.lock() {
                                v.push(format!("{}: {e:#}", case.id));
                            }
                        }
                    }
                }
            });
        }
    });
    let ran = finished.load(Ordering::Relaxed);
    Ok(SweepOutcome {
        in_shard: mine.len(),
        skipped,
        ran,
        passed: passed.load(Ordering::Relaxed),
        errors: errors.into_inner().unwrap_or_default(),
        interrupted: stop() && skipped + ran < mine.len(),
        out,
    })
}

/// Runs one case and writes its result; `None` when interrupted.
fn run_one(
    sweep: &Sweep,
    case: &Case,
    out: &Path,
    interrupt: Option<&AtomicBool>,
) -> Result<Option<CaseResult>> {
    let model = sweep.model(case)?;
    let (values, message) = match run_case(sweep, &model, interrupt) {
        Ok(v) => v,
        Err(_) if interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) => return Ok(None),
        Err(e) => return Err(e),
    };
    let diverged = !message.is_empty();
    let (status, limiting, utilisation) = judge(sweep, &values, diverged);
    let result = CaseResult {
        version: FORMAT_VERSION,
        sweep: sweep.name.clone(),
        fingerprint: sweep.fingerprint.clone(),
        id: case.id.clone(),
        params: case
            .params
            .iter()
            .map(|(k, v)| (k.clone(), value_text(v)))
            .collect(),
        status,
        limiting,
        utilisation: num_text(utilisation),
        metrics: sweep
            .metrics
            .iter()
            .zip(&values)
            .map(|(&m, v)| (METRICS[m].name.to_string(), num_text(*v)))
            .collect(),
        message,
    };
    let json = serde_json::to_string_pretty(&result)? + "\n";
    crate::output::write_atomic(&case_path(out, &case.id), json.as_bytes())?;
    Ok(Some(result))
}
