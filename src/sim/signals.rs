//! The recorded signals of a run: named columns sampled at the output interval,
//! stored row-major. The simulation owns one table and appends to it.

/// A table of signals; column 0 is `t`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Signals {
    columns: Vec<String>,
    values: Vec<f64>,
}

use crate::hydraulics::ActuatorSample;

/// One quantity of a drive (an actuator's first unit reports for the drive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Valve command u_cmd [-].
    Command,
    /// Metering opening u [-].
    Opening,
    /// Chamber/line A pressure [Pa].
    PressureA,
    /// Chamber/line B pressure [Pa].
    PressureB,
    /// Flow into A [m³/s].
    FlowA,
    /// Flow out of B [m³/s].
    FlowB,
    /// Stroke [m] (motor: slew angle [rad]).
    Position,
    /// Stroke rate [m/s] (motor: [rad/s]).
    Velocity,
    /// Piston force [N] (motor: torque at the king [N·m]).
    Force,
}

/// The per-drive columns in order: suffix, quantity, unit (linear, rotary), meaning.
pub const DRIVE_COLUMNS: [(&str, Quantity, &str, &str, &str); 9] = [
    ("u_cmd", Quantity::Command, "-", "-", "valve command"),
    ("u", Quantity::Opening, "-", "-", "spool metering opening"),
    (
        "p_a",
        Quantity::PressureA,
        "Pa",
        "Pa",
        "chamber/line A pressure",
    ),
    (
        "p_b",
        Quantity::PressureB,
        "Pa",
        "Pa",
        "chamber/line B pressure",
    ),
    ("q_a", Quantity::FlowA, "m3/s", "m3/s", "flow into A"),
    ("q_b", Quantity::FlowB, "m3/s", "m3/s", "flow out of B"),
    (
        "x",
        Quantity::Position,
        "m",
        "rad",
        "stroke (motor: slew angle)",
    ),
    (
        "v",
        Quantity::Velocity,
        "m/s",
        "rad/s",
        "stroke rate (motor: slew rate)",
    ),
    (
        "f",
        Quantity::Force,
        "N",
        "N.m",
        "piston force (motor: torque at the king)",
    ),
];

/// Where a signal's value comes from in an [`Observation`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalSource {
    /// Simulated time [s].
    Time,
    /// Boom angle θ1 [deg].
    BoomAngleDeg,
    /// Jib angle φ [deg].
    JibAngleDeg,
    /// Slew angle [deg].
    SlewAngleDeg,
    /// A quantity of drive `.0`.
    Drive(usize, Quantity),
    /// Vessel heave [m].
    VesselHeave,
    /// Vessel roll [deg].
    VesselRollDeg,
    /// Vessel pitch [deg].
    VesselPitchDeg,
    /// Tool point world coordinate `.0` (0 x, 1 y, 2 z) [m].
    ToolPoint(usize),
}

/// One recorded signal: its column name, unit, meaning and source.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalModel {
    /// Column name.
    pub name: String,
    /// SI unit.
    pub unit: &'static str,
    /// What it is.
    pub description: String,
    /// How it is read.
    pub source: SignalSource,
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
    /// Vessel heave [m].
    pub vessel_heave_m: f64,
    /// Vessel roll [rad].
    pub vessel_roll_rad: f64,
    /// Vessel pitch [rad].
    pub vessel_pitch_rad: f64,
    /// Tool point in the world [m].
    pub tool_point_m: [f64; 3],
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
            SignalSource::VesselHeave => self.vessel_heave_m,
            SignalSource::VesselRollDeg => self.vessel_roll_rad.to_degrees(),
            SignalSource::VesselPitchDeg => self.vessel_pitch_rad.to_degrees(),
            SignalSource::ToolPoint(k) => self.tool_point_m[k],
        }
    }

    /// The drives in use.
    pub fn drives(&self) -> &[DriveObservation] {
        &self.drives[..self.drive_count]
    }
}

fn signal(
    name: impl Into<String>,
    unit: &'static str,
    description: impl Into<String>,
    source: SignalSource,
) -> SignalModel {
    SignalModel {
        name: name.into(),
        unit,
        description: description.into(),
        source,
    }
}

/// The columns of drive `d` named `name`.
fn drive_signals(d: usize, name: &str, rotary: bool) -> impl Iterator<Item = SignalModel> + '_ {
    DRIVE_COLUMNS
        .iter()
        .map(move |(suffix, q, lin, rot, what)| {
            signal(
                format!("{name}_{suffix}"),
                if rotary { rot } else { lin },
                format!("`{name}` {what}"),
                SignalSource::Drive(d, *q),
            )
        })
}

/// The signal table of a bench: time and its one actuator.
pub fn bench_table(name: &str) -> Vec<SignalModel> {
    std::iter::once(signal("t", "s", "simulated time", SignalSource::Time))
        .chain(drive_signals(0, name, false))
        .collect()
}

/// The signal table of a crane: time, joint angles, each drive (command order),
/// vessel motion and the tool point.
pub fn crane_table(drives: &[(String, bool)]) -> Vec<SignalModel> {
    let mut t = vec![
        signal("t", "s", "simulated time", SignalSource::Time),
        signal(
            "boom_angle_deg",
            "deg",
            "boom angle θ1 above the king's horizontal",
            SignalSource::BoomAngleDeg,
        ),
        signal(
            "jib_angle_deg",
            "deg",
            "jib angle φ relative to the boom",
            SignalSource::JibAngleDeg,
        ),
        signal(
            "slew_angle_deg",
            "deg",
            "slew angle of the king relative to the vessel",
            SignalSource::SlewAngleDeg,
        ),
    ];
    for (d, (name, rotary)) in drives.iter().enumerate() {
        t.extend(drive_signals(d, name, *rotary));
    }
    t.extend([
        signal(
            "vessel_heave_m",
            "m",
            "vessel heave",
            SignalSource::VesselHeave,
        ),
        signal(
            "vessel_roll_deg",
            "deg",
            "vessel roll",
            SignalSource::VesselRollDeg,
        ),
        signal(
            "vessel_pitch_deg",
            "deg",
            "vessel pitch",
            SignalSource::VesselPitchDeg,
        ),
        signal(
            "tool_x_m",
            "m",
            "tool point x (world)",
            SignalSource::ToolPoint(0),
        ),
        signal(
            "tool_y_m",
            "m",
            "tool point y (world)",
            SignalSource::ToolPoint(1),
        ),
        signal(
            "tool_z_m",
            "m",
            "tool point z (world)",
            SignalSource::ToolPoint(2),
        ),
    ]);
    t
}

impl Signals {
    /// An empty table with the columns of a signal table.
    pub fn for_table(table: &[SignalModel]) -> Self {
        Self::new(table.iter().map(|s| s.name.clone()).collect())
    }

    /// Appends the row the signal table reads from an observation.
    pub fn push_observation(&mut self, table: &[SignalModel], obs: &Observation) {
        debug_assert_eq!(table.len(), self.columns.len());
        self.values.extend(table.iter().map(|s| obs.read(s.source)));
    }

    /// An empty table with these columns.
    pub fn new(columns: Vec<String>) -> Self {
        Self {
            columns,
            values: Vec::new(),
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
        self.values.extend_from_slice(row);
    }

    /// Keeps the first `rows` rows.
    pub fn truncate(&mut self, rows: usize) {
        self.values.truncate(rows * self.columns.len());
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

    /// The CSV text: a header line, then one line per row. Numbers use Rust's
    /// shortest round-trip formatting, so equal bits give equal text.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.values.len() * 12 + 256);
        out.push_str(&self.columns.join(","));
        out.push('\n');
        for i in 0..self.len() {
            for (j, v) in self.row(i).iter().enumerate() {
                if j > 0 {
                    out.push(',');
                }
                out.push_str(&format!("{v}"));
            }
            out.push('\n');
        }
        out
    }
}
