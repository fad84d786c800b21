//! What a case records and how it is judged: the metric table, the bounds
//! of the limits, a case's run and its result file.

#[allow(clippy::wildcard_imports)]
use super::*;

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
        name: "landing_corner_speed_m_s",
        unit: "m/s",
        description: "the same of the payload's lowest corner, the point that touches first (a swinging box's corner lands faster or slower than its centre)",
    },
    MetricInfo {
        name: "impacts",
        unit: "-",
        description: "contacts of the load with a structure other than a deck (hull sides, superstructure, deck cargo, railings …) and of the crane's links with the crane vessel's structures, each after 0.5 s clear",
    },
    MetricInfo {
        name: "max_impact_speed_m_s",
        unit: "m/s",
        description: "fastest approach speed along the contact's normal over all impacts (0 without any)",
    },
    MetricInfo {
        name: "min_clearance_m",
        unit: "m",
        description: "closest approach of the load to a structure other than a deck or hull, and of the crane's links to the crane vessel's structures (not its pedestal and boom rest), at the output interval",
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

pub(super) fn metric_index(name: &str) -> Option<usize> {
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

pub(super) fn metric_names() -> String {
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
    /// FNV-1a 64 (hex) of the result's compact JSON with this field empty:
    /// a case file edited or damaged after it was written is not counted.
    #[serde(default)]
    pub checksum: String,
}

impl CaseResult {
    fn digest(&self) -> String {
        let mut bare = self.clone();
        bare.checksum.clear();
        let json = serde_json::to_vec(&bare).unwrap_or_default();
        format!(
            "{:016x}",
            crate::output::fnv1a(&json, crate::output::FNV_OFFSET)
        )
    }

    /// Sets the checksum (the last thing before the file is written).
    pub fn seal(mut self) -> Self {
        self.checksum = self.digest();
        self
    }

    /// Whether this is an intact, current result of case `id` of the sweep
    /// `m` describes: the reason when not (the case runs again; a merge
    /// refuses it).
    pub fn check(&self, m: &SweepManifest, id: &str) -> std::result::Result<(), String> {
        if self.version != FORMAT_VERSION {
            return Err(format!("format version {}", self.version));
        }
        if self.checksum != self.digest() {
            return Err("its checksum does not match its contents (edited or damaged)".into());
        }
        if self.sweep != m.name || self.fingerprint != m.fingerprint {
            return Err(format!(
                "a result of sweep `{}` as it was (fingerprint {}), not of this one",
                crate::output::escape(&self.sweep),
                crate::output::escape(&self.fingerprint)
            ));
        }
        if self.id != id {
            return Err(format!(
                "it holds case `{}`'s result",
                crate::output::escape(&self.id)
            ));
        }
        if m.cases.get(id) != Some(&self.params) {
            return Err("its parameter values are not the case's".into());
        }
        if !self.metrics.keys().eq(m.metrics.iter()) {
            return Err("its metrics are not the sweep's".into());
        }
        // the status follows from the metrics and the limits
        let holds = m.limits.iter().all(|(name, bound)| {
            let v = self.metrics.get(name).and_then(|t| t.parse::<f64>().ok());
            bound.holds(v)
        });
        let pass = holds && self.message.is_empty();
        if (self.status == Status::Pass) != pass {
            return Err(format!(
                "its status `{}` does not follow from its metrics and the sweep's limits",
                self.status.word()
            ));
        }
        Ok(())
    }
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
    let crane = matches!(model.plant, Plant::Crane(_));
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
        "landing_corner_speed_m_s" => s
            .landings
            .iter()
            .map(|l| l.corner_speed_m_s)
            .reduce(f64::max),
        "impacts" => crane.then_some((s.impacts.len() + s.crane_impacts.len()) as f64),
        "max_impact_speed_m_s" => crane.then_some(
            s.impacts
                .iter()
                .map(|i| i.speed_m_s)
                .chain(s.crane_impacts.iter().map(|i| i.speed_m_s))
                .fold(0.0, f64::max),
        ),
        "min_clearance_m" => ["load_clearance_m", "crane_clearance_m"]
            .into_iter()
            .filter_map(|c| stat(c).map(|c| c.min).filter(|m| m.is_finite()))
            .reduce(f64::min),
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

pub(super) fn num_text(v: Option<f64>) -> String {
    let mut s = String::new();
    if let Some(v) = v {
        crate::sim::signals::write_number(&mut s, v);
    }
    s
}
