//! The recorded signals of a run: named columns sampled at the output interval,
//! stored row-major. The simulation owns one table and appends to it; the
//! table's description is the model's ([`crate::model::signals`]), the CSV's
//! number formatting the output's ([`crate::output::csv`]).

use crate::hydraulics::ActuatorSample;
pub use crate::model::signals::{
    DriveColumns, DriveKind, LoadQuantity, Quantity, SignalModel, SignalSource, SupplyQuantity,
    TableExtras,
};
use crate::output::csv::push_row_csv_at;
pub use crate::output::csv::{CsvPrecision, RowSink, push_row_csv, write_number};

/// What a run saw of one column, whether or not its rows are kept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColumnStats {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Last value.
    pub last: f64,
    /// The threshold watched for ([`SignalModel::watch_at_least`]).
    pub watch: Option<f64>,
    /// The time (column 0) the column first reached `watch`.
    pub first_t_at_watch: Option<f64>,
    /// Times the column rose from ≤ 0 to > 0 between rows (a relief
    /// valve's openings, a rope's take-ups).
    pub rises: u64,
}

impl ColumnStats {
    fn new(watch: Option<f64>) -> Self {
        Self {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            last: f64::NAN,
            watch,
            first_t_at_watch: None,
            rises: 0,
        }
    }

    fn add(&mut self, t: f64, v: f64) {
        if v > 0.0 && (self.last <= 0.0 || self.last.is_nan()) {
            self.rises += 1;
        }
        self.min = self.min.min(v);
        self.max = self.max.max(v);
        self.last = v;
        if self.first_t_at_watch.is_none() && self.watch.is_some_and(|w| v >= w) {
            self.first_t_at_watch = Some(t);
        }
    }
}

/// A table of signals; column 0 is `t`. Rows are kept in memory (the default)
/// and/or streamed to a [`RowSink`] as they come; per-column statistics are
/// kept either way, so a long run can stream without holding its rows.
#[derive(Debug, Default)]
pub struct Signals {
    columns: Vec<String>,
    values: Vec<f64>,
    stats: Vec<ColumnStats>,
    recorded: usize,
    drop_rows: bool,
    stream: Option<Box<Stream>>,
    /// The payload's landings during the run (crane scenes with a hoist).
    pub landings: Vec<crate::mechanics::load::Landing>,
    /// The load's impacts on structures during the run.
    pub impacts: Vec<crate::mechanics::load::Impact>,
    /// The crane's links' impacts on the crane vessel's structures.
    pub crane_impacts: Vec<crate::mechanics::CraneImpact>,
    /// The tool-point controller's statistics (scenes with `[control]`).
    pub tracking: Option<crate::control::TrackingStats>,
    /// Times the rope went slack with the payload clear of every deck (the
    /// load in the air: a snatch follows), counted at the output interval.
    pub slack_in_air: u64,
    /// The rope is slack with the payload in the air at the last row.
    slack_now: bool,
}

/// A stream of rows with its line buffer and first error.
#[derive(Debug)]
struct Stream {
    sink: Box<dyn RowSink + Send>,
    error: Option<String>,
    line: String,
    /// How the numbers are written, and a buffer for rounding them.
    precision: CsvPrecision,
    scratch: String,
}

impl Clone for Signals {
    /// The recorded table (a stream stays with the original).
    fn clone(&self) -> Self {
        Self {
            columns: self.columns.clone(),
            values: self.values.clone(),
            stats: self.stats.clone(),
            recorded: self.recorded,
            drop_rows: self.drop_rows,
            stream: None,
            landings: self.landings.clone(),
            impacts: self.impacts.clone(),
            crane_impacts: self.crane_impacts.clone(),
            tracking: self.tracking,
            slack_in_air: self.slack_in_air,
            slack_now: self.slack_now,
        }
    }
}

impl PartialEq for Signals {
    fn eq(&self, other: &Self) -> bool {
        self.columns == other.columns && self.values == other.values
    }
}

/// What the hoist shows at the start of a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LoadObservation {
    /// Unstretched rope length [m].
    pub rope_length_m: f64,
    /// Rope tension [N].
    pub rope_tension_n: f64,
    /// True when the rope carries nothing.
    pub rope_slack: bool,
    /// Hook in the world [m].
    pub hook_m: [f64; 3],
    /// Hook velocity in the world [m/s].
    pub hook_velocity_m_s: [f64; 3],
    /// Hook in the crane vessel's frame [m].
    pub hook_vessel_m: [f64; 3],
    /// Touching a deck, or carried by another structure.
    pub contact: bool,
    /// Landings so far.
    pub landings: usize,
    /// Clearance to the structures that are not decks or hulls [m] (NaN
    /// without structures).
    pub clearance_m: f64,
}

/// The most drives an observation holds.
pub const MAX_DRIVES: usize = 8;

/// One drive's state at the start of a step, as the PLC sees it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriveObservation {
    /// Valve command applied [-].
    pub command: f64,
    /// The hydraulics' start-of-step sample.
    pub sample: ActuatorSample,
    /// Stroke [m] (motor: angle [rad]).
    pub position: f64,
    /// Stroke rate [m/s] (motor: [rad/s]).
    pub velocity: f64,
    /// Its holding brake's torque over the step just ended [N·m] (0:
    /// released or none).
    pub brake_n_m: f64,
}

impl DriveObservation {
    /// The value of one quantity.
    pub fn read(&self, q: Quantity) -> f64 {
        match q {
            Quantity::Command => self.command,
            Quantity::Opening => self.sample.opening,
            Quantity::PressureA => self.sample.pressure_a_pa,
            Quantity::PressureB => self.sample.pressure_b_pa,
            Quantity::FlowA => self.sample.flow_a_m3_s,
            Quantity::FlowB => self.sample.flow_b_m3_s,
            Quantity::Position => self.position,
            Quantity::Velocity => self.velocity,
            Quantity::Force => self.sample.force,
            Quantity::ReliefA => self.sample.relief_a_m3_s,
            Quantity::ReliefB => self.sample.relief_b_m3_s,
            Quantity::Brake => self.brake_n_m,
        }
    }
}

/// Everything a signal, the IPC state or a readout reads at one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Observation {
    /// Simulated time [s].
    pub t_s: f64,
    /// Drives in command order (the first `drive_count`).
    pub drives: [DriveObservation; MAX_DRIVES],
    /// Drives in use.
    pub drive_count: usize,
    /// Boom angle θ1 [rad].
    pub boom_angle_rad: f64,
    /// Jib angle φ [rad].
    pub jib_angle_rad: f64,
    /// Slew angle [rad].
    pub slew_angle_rad: f64,
    /// The crane vessel's six values.
    pub vessel: crate::sea::VesselMotion,
    /// The wave elevation at the crane vessel's origin [m].
    pub wave_elevation_m: f64,
    /// The supply vessel's six values (in its own frame), with one.
    pub supply_vessel: Option<crate::sea::VesselMotion>,
    /// The wave elevation at the supply vessel's origin [m].
    pub supply_wave_elevation_m: f64,
    /// Tool point in the world [m].
    pub tool_point_m: [f64; 3],
    /// The crane's clearance to the crane vessel's structures [m] (NaN
    /// without structures).
    pub crane_clearance_m: f64,
    /// The hoist, with a winch.
    pub load: Option<LoadObservation>,
    /// The supply line.
    pub supply: crate::hydraulics::task::SupplyOutput,
    /// The tool-point controller, with a `[control]` table.
    pub control: Option<crate::control::ControlObservation>,
}

/// A hull's DOF `k` as its signal gives it: translations [m], rotations [deg].
fn dof_signal(m: &crate::sea::VesselMotion, k: usize) -> f64 {
    let v = m.dofs()[k.min(5)];
    if k >= 3 { v.to_degrees() } else { v }
}

impl Observation {
    /// The value of a signal source.
    pub fn read(&self, source: SignalSource) -> f64 {
        match source {
            SignalSource::Time => self.t_s,
            SignalSource::BoomAngleDeg => self.boom_angle_rad.to_degrees(),
            SignalSource::JibAngleDeg => self.jib_angle_rad.to_degrees(),
            SignalSource::SlewAngleDeg => self.slew_angle_rad.to_degrees(),
            SignalSource::Drive(d, q) => self.drives[d].read(q),
            SignalSource::Vessel(k) => dof_signal(&self.vessel, k),
            SignalSource::SupplyVessel(k) => self
                .supply_vessel
                .as_ref()
                .map_or(f64::NAN, |m| dof_signal(m, k)),
            SignalSource::WaveElevation => self.wave_elevation_m,
            SignalSource::SupplyWaveElevation => self.supply_wave_elevation_m,
            SignalSource::ToolPoint(k) => self.tool_point_m[k],
            SignalSource::CraneClearance => self.crane_clearance_m,
            SignalSource::Load(q) => {
                let Some(l) = &self.load else {
                    return f64::NAN;
                };
                match q {
                    LoadQuantity::RopeLength => l.rope_length_m,
                    LoadQuantity::RopeTension => l.rope_tension_n,
                    LoadQuantity::Hook(k) => l.hook_m[k],
                    LoadQuantity::HookVessel(k) => l.hook_vessel_m[k],
                    LoadQuantity::Contact => f64::from(u8::from(l.contact)),
                    LoadQuantity::Clearance => l.clearance_m,
                }
            }
            SignalSource::Target(k) => self.control.map_or(f64::NAN, |c| c.target_world_m[k]),
            SignalSource::TrackingError(k) => self.control.map_or(f64::NAN, |c| c.error_m[k]),
            SignalSource::TrackingErrorNorm => self.control.map_or(f64::NAN, |c| {
                (c.error_m[0].powi(2) + c.error_m[1].powi(2) + c.error_m[2].powi(2)).sqrt()
            }),
            SignalSource::ControlScale => self.control.map_or(f64::NAN, |c| c.scale),
            SignalSource::Supply(q) => {
                let s = &self.supply;
                match q {
                    SupplyQuantity::Pressure => s.pressure_pa,
                    SupplyQuantity::PumpFlow => s.pump_flow_m3_s,
                    SupplyQuantity::Demand => s.demand_m3_s,
                    SupplyQuantity::Relief => s.relief_m3_s,
                    SupplyQuantity::Power => s.pressure_pa * s.pump_flow_m3_s,
                }
            }
        }
    }

    /// The drives in use.
    pub fn drives(&self) -> &[DriveObservation] {
        &self.drives[..self.drive_count]
    }
}

impl Signals {
    /// An empty table with the columns of a signal table.
    pub fn for_table(table: &[SignalModel]) -> Self {
        let mut s = Self::new(table.iter().map(|s| s.name.clone()).collect());
        s.stats = table
            .iter()
            .map(|x| ColumnStats::new(x.watch_at_least))
            .collect();
        s
    }

    /// Appends the row the signal table reads from an observation.
    pub fn push_observation(&mut self, table: &[SignalModel], obs: &Observation) {
        debug_assert_eq!(table.len(), self.columns.len());
        let start = self.values.len();
        self.values.extend(table.iter().map(|s| obs.read(s.source)));
        if let Some(l) = &obs.load {
            let now = l.rope_slack && !l.contact;
            if now && !self.slack_now {
                self.slack_in_air += 1;
            }
            self.slack_now = now;
        }
        self.took_row(start);
    }

    /// Statistics and stream for the row at `values[start..]`; dropped after
    /// when rows are not kept.
    fn took_row(&mut self, start: usize) {
        let row = &self.values[start..];
        let t = row.first().copied().unwrap_or(0.0);
        for (st, v) in self.stats.iter_mut().zip(row) {
            st.add(t, *v);
        }
        self.recorded += 1;
        if let Some(s) = self.stream.as_mut()
            && s.error.is_none()
        {
            s.line.clear();
            push_row_csv_at(&mut s.line, row, s.precision, &mut s.scratch);
            if let Err(e) = s.sink.write_row(&s.line, row) {
                s.error = Some(format!("{e:#}"));
            }
        }
        if self.drop_rows {
            self.values.truncate(start);
        }
    }

    /// Streams every row from now on (the header first) to `sink`.
    pub fn stream_to(&mut self, mut sink: Box<dyn RowSink + Send>) -> anyhow::Result<()> {
        let mut header = self.columns.join(",");
        header.push('\n');
        sink.write_line(&header)?;
        sink.flush()?;
        self.stream = Some(Box::new(Stream {
            precision: sink.precision(),
            sink,
            error: None,
            line: String::new(),
            scratch: String::new(),
        }));
        Ok(())
    }

    /// Keeps no rows in memory from now on (statistics and the stream go on):
    /// memory stays flat however long the run.
    pub fn drop_rows(&mut self) {
        self.drop_rows = true;
    }

    /// The stream's first write error, if one happened (the run stops on it:
    /// nothing it computes after could be kept).
    pub fn stream_error(&self) -> Option<&str> {
        self.stream.as_ref().and_then(|s| s.error.as_deref())
    }

    /// Takes the stream back (to finish it), with the first write error, if any.
    pub fn take_stream(&mut self) -> (Option<Box<dyn RowSink + Send>>, Option<String>) {
        match self.stream.take() {
            Some(s) => (Some(s.sink), s.error),
            None => (None, None),
        }
    }

    /// Rows recorded (kept or not).
    pub fn recorded(&self) -> usize {
        self.recorded
    }

    /// The statistics of a named column.
    pub fn stats(&self, name: &str) -> Option<&ColumnStats> {
        self.column_index(name).and_then(|j| self.stats.get(j))
    }

    /// An empty table with these columns.
    pub fn new(columns: Vec<String>) -> Self {
        let stats = vec![ColumnStats::new(None); columns.len()];
        Self {
            columns,
            stats,
            ..Self::default()
        }
    }

    /// Reserves room for `rows` more rows.
    pub fn reserve_rows(&mut self, rows: usize) {
        self.values.reserve(rows * self.columns.len());
    }

    /// Column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Appends one row; it must have one value per column.
    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        let start = self.values.len();
        self.values.extend_from_slice(row);
        self.took_row(start);
    }

    /// Keeps the first `rows` rows (in memory; statistics are not rewound).
    pub fn truncate(&mut self, rows: usize) {
        self.values.truncate(rows * self.columns.len());
        self.recorded = self.recorded.min(rows);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.values
            .len()
            .checked_div(self.columns.len())
            .unwrap_or(0)
    }

    /// True when no row has been recorded.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.columns.len();
        &self.values[i * n..(i + 1) * n]
    }

    /// Index of a named column.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// All values of a named column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.column_index(name)?;
        Some((0..self.len()).map(|i| self.row(i)[j]).collect())
    }

    /// The CSV text, exact: a header line, then one line per row
    /// ([`write_number`]); two runs' texts compare to the last bit.
    pub fn to_csv(&self) -> String {
        self.to_csv_at(CsvPrecision::Exact)
    }

    /// The CSV text with its numbers at `precision`.
    pub fn to_csv_at(&self, precision: CsvPrecision) -> String {
        let mut out = String::with_capacity(self.values.len() * 12 + 256);
        out.push_str(&self.columns.join(","));
        out.push('\n');
        let mut scratch = String::new();
        for i in 0..self.len() {
            push_row_csv_at(&mut out, self.row(i), precision, &mut scratch);
        }
        out
    }
}
