//! The sweep file: its axes (lists and ranges of scene keys), the cases they
//! expand to and their stable ids, and the scene text of each case.

#[allow(clippy::wildcard_imports)]
use super::*;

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
        let mut doc: toml_edit::DocumentMut =
            self.scene_text.parse().map_err(|e: toml_edit::TomlError| {
                // where and what, never the file's text (a sweep may name any file)
                let d = crate::scene::Locator::new(&self.scene_text)
                    .diagnostic_at(e.span().unwrap_or(0..0), e.message().trim().to_string());
                anyhow::anyhow!(
                    "{}:{}:{}: not a scene file: {}",
                    self.scene_path.display(),
                    d.line,
                    d.column,
                    d.message
                )
            })?;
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
