//! The recorded signals of a run: named columns sampled at the output interval,
//! stored row-major. The simulation owns one table and appends to it.

use std::fmt::Write as _;

use crate::hydraulics::ActuatorSample;

/// Appends one number in the CSV's form: Rust's shortest round-trip digits,
/// so equal bits give equal text and the text reads back to the same bits;
/// plain decimals in 1e-5 ≤ |v| < 1e16, exponent form outside (a tiny value
/// printed as a plain decimal would be hundreds of zeros).
pub fn write_number(out: &mut String, v: f64) {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-5..1e16).contains(&a) {
        let _ = write!(out, "{v:e}");
    } else {
        let _ = write!(out, "{v}");
    }
}

/// Appends a row as a CSV line.
pub fn push_row_csv(out: &mut String, row: &[f64]) {
    for (j, v) in row.iter().enumerate() {
        if j > 0 {
            out.push(',');
        }
        write_number(out, *v);
    }
    out.push('\n');
}

/// How a signals CSV writes its numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CsvPrecision {
    /// Shortest round-trip digits (up to 17): the text reads back to the same
    /// bits, so two runs compare to the last bit.
    Exact,
    /// Each value rounded to this many significant digits (correctly, as a
    /// decimal), then written as [`write_number`] writes that value.
    Significant(u8),
}

impl CsvPrecision {
    /// The fewest and most significant digits [`CsvPrecision::Significant`] takes.
    pub const DIGITS: std::ops::RangeInclusive<u8> = 3..=17;
    /// The files' default: 15 significant digits (`f64::DIGITS`, C's
    /// `DBL_DIG`: a decimal of up to 15 digits survives the trip through a
    /// double, so none of them is noise of the binary form). A 3600 s working
    /// cycle: 173 MB instead of 187 MB exact (ARCHITECTURE.md, "Signals stream").
    pub const DEFAULT_DIGITS: u8 = f64::DIGITS as u8;
}

impl Default for CsvPrecision {
    fn default() -> Self {
        Self::Significant(Self::DEFAULT_DIGITS)
    }
}

/// Appends a row as a CSV line at `precision`; `scratch` is reused between calls.
fn push_row_csv_at(out: &mut String, row: &[f64], precision: CsvPrecision, scratch: &mut String) {
    let CsvPrecision::Significant(digits) = precision else {
        return push_row_csv(out, row);
    };
    for (j, v) in row.iter().enumerate() {
        if j > 0 {
            out.push(',');
        }
        write_rounded(out, *v, digits, scratch);
    }
    out.push('\n');
}

/// Appends `v` rounded to `digits` significant digits (correctly, as a
/// decimal), written as [`write_number`] writes the rounded value.
///
/// The fast way rounds the shortest round-trip digits of `v` as a decimal
/// string. That gives the correctly rounded result except when those digits
/// end in a 5 just past the cut (then the exact binary value decides): no
/// midpoint between two `digits`-digit decimals can lie strictly between `v`
/// and its shortest digits, or it would be a shorter (or closer) decimal
/// that reads back to `v`. And up to 15 digits (`f64::DIGITS`) the rounded
/// decimal is itself the shortest form of the double it reads back to. Ties
/// and 16–17 digits take [`write_rounded_exactly`].
fn write_rounded(out: &mut String, v: f64, digits: u8, scratch: &mut String) {
    if !v.is_finite() || v == 0.0 {
        return write_number(out, v);
    }
    scratch.clear();
    let _ = write!(scratch, "{:e}", v.abs());
    let (mantissa, exponent) = scratch.split_once('e').unwrap_or((scratch.as_str(), "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let mut d = [0u8; 24];
    let mut n = 0;
    for c in mantissa.bytes().filter(u8::is_ascii_digit) {
        if n < d.len() {
            d[n] = c - b'0';
            n += 1;
        }
    }
    let keep = usize::from(digits);
    if n <= keep {
        // already short enough: its shortest digits, as `write_number` places them
        return write_decimal(out, v < 0.0, &d[..n], exponent);
    }
    if keep > f64::DIGITS as usize || (d[keep] == 5 && n == keep + 1) {
        return write_rounded_exactly(out, v, digits, scratch);
    }
    let mut exponent = exponent;
    if d[keep] >= 5 {
        // round up, carrying
        let mut i = keep;
        loop {
            if i == 0 {
                // 9…9 → 10…0
                d[0] = 1;
                d[1..keep].fill(0);
                exponent += 1;
                break;
            }
            i -= 1;
            if d[i] == 9 {
                d[i] = 0;
            } else {
                d[i] += 1;
                break;
            }
        }
    }
    let mut len = keep;
    while len > 1 && d[len - 1] == 0 {
        len -= 1;
    }
    write_decimal(out, v < 0.0, &d[..len], exponent);
}

/// The slow, exact way of [`write_rounded`]: the exact binary value rounded
/// by the formatter, read back, written shortest.
fn write_rounded_exactly(out: &mut String, v: f64, digits: u8, scratch: &mut String) {
    let decimals = usize::from(digits.max(1) - 1);
    scratch.clear();
    let _ = write!(scratch, "{v:.decimals$e}");
    write_number(out, scratch.parse().unwrap_or(v));
}

/// Writes `±d₀.d₁d₂… × 10^exponent` (digits without trailing zeros) as
/// [`write_number`] writes the double of that decimal: a plain decimal in
/// 1e-5 ≤ |v| < 1e16, the exponent form outside.
fn write_decimal(out: &mut String, negative: bool, d: &[u8], exponent: i32) {
    let digit = |x: u8| char::from(b'0' + x);
    if negative {
        out.push('-');
    }
    if (-5..16).contains(&exponent) {
        if exponent < 0 {
            out.push_str("0.");
            for _ in 0..(-exponent - 1) {
                out.push('0');
            }
            out.extend(d.iter().map(|&x| digit(x)));
        } else {
            let whole = exponent as usize + 1;
            for i in 0..whole {
                out.push(d.get(i).map_or('0', |&x| digit(x)));
            }
            if d.len() > whole {
                out.push('.');
                out.extend(d[whole..].iter().map(|&x| digit(x)));
            }
        }
    } else {
        out.push(digit(d[0]));
        if d.len() > 1 {
            out.push('.');
            out.extend(d[1..].iter().map(|&x| digit(x)));
        }
        let _ = write!(out, "e{exponent}");
    }
}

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

/// Where rows go as they are recorded: a CSV file written as the run goes.
pub trait RowSink: std::fmt::Debug {
    /// Takes one CSV line (with its newline).
    fn write_line(&mut self, line: &str) -> anyhow::Result<()>;
    /// Completes the output (flushed and in place under its final name).
    fn finish(self: Box<Self>) -> anyhow::Result<()>;
    /// How the lines' numbers are to be written.
    fn precision(&self) -> CsvPrecision {
        CsvPrecision::default()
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
    /// Net outflow of A through its relief and check valves [m³/s].
    ReliefA,
    /// The same for B [m³/s].
    ReliefB,
    /// The holding brake's torque over the step just ended [N·m] (0: released).
    Brake,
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
    /// A quantity of the hoist (crane with a winch).
    Load(LoadQuantity),
    /// A quantity of the supply line (pump HPU).
    Supply(SupplyQuantity),
    /// Tool-point control: target world coordinate `.0` [m].
    Target(usize),
    /// Tool-point control: error along axis `.0` of the path's frame [m].
    TrackingError(usize),
    /// Tool-point control: the error's norm [m].
    TrackingErrorNorm,
    /// Tool-point control: the command vector's scale (1: not saturated).
    ControlScale,
}

/// Quantities of the hoist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadQuantity {
    /// Unstretched rope length [m].
    RopeLength,
    /// Rope tension [N].
    RopeTension,
    /// Hook world coordinate (0 x, 1 y, 2 z) [m].
    Hook(usize),
    /// Hook coordinate in the crane vessel's frame [m].
    HookVessel(usize),
    /// 1 while the payload (or hook) touches a deck, else 0.
    Contact,
}

/// Quantities of the supply line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupplyQuantity {
    /// Supply pressure [Pa].
    Pressure,
    /// Pump flow [m³/s].
    PumpFlow,
    /// Flow drawn by all valves [m³/s].
    Demand,
    /// Main relief flow [m³/s].
    Relief,
    /// Hydraulic power p_s·Q_pump [W].
    Power,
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
    /// Touching a deck.
    pub contact: bool,
    /// Landings so far.
    pub landings: usize,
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
    /// The run summary reports when this column first reaches this value
    /// (cylinder strokes: 5 mm short of full stroke).
    pub watch_at_least: Option<f64>,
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
    /// Vessel heave [m].
    pub vessel_heave_m: f64,
    /// Vessel roll [rad].
    pub vessel_roll_rad: f64,
    /// Vessel pitch [rad].
    pub vessel_pitch_rad: f64,
    /// Tool point in the world [m].
    pub tool_point_m: [f64; 3],
    /// The hoist, with a winch.
    pub load: Option<LoadObservation>,
    /// The supply line.
    pub supply: crate::hydraulics::task::SupplyOutput,
    /// The tool-point controller, with a `[control]` table.
    pub control: Option<crate::control::ControlObservation>,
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
        watch_at_least: None,
    }
}

/// The summary's "full stroke": within this of the stroke [m].
pub const FULL_STROKE_TOLERANCE_M: f64 = 0.005;

/// What a drive moves, for its columns' units and meanings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveKind {
    /// A cylinder (a bench's, or a crane's pair): strokes and forces.
    Cylinder,
    /// The slew motor: the king's angle and the torque on it.
    Slew,
    /// The winch motor: the drum's angle and the torque on it.
    Winch,
}

impl DriveKind {
    /// Angles rather than strokes.
    pub fn rotary(self) -> bool {
        self != DriveKind::Cylinder
    }

    /// The meaning of its position, rate and force columns.
    fn meanings(self) -> [&'static str; 3] {
        match self {
            DriveKind::Cylinder => [
                "stroke",
                "stroke rate",
                "piston force on the rod (friction and end stops included)",
            ],
            DriveKind::Slew => [
                "slew angle of the king relative to the vessel",
                "slew rate",
                "torque on the king (bearing damping included)",
            ],
            DriveKind::Winch => [
                "drum angle hauled in since t = 0",
                "drum rate (positive hauling in)",
                "torque on the drum (bearing damping included)",
            ],
        }
    }
}

/// One drive's identity in a signal table.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveColumns {
    /// Actuator name (the column prefix).
    pub name: String,
    /// What it moves.
    pub kind: DriveKind,
    /// A cylinder's stroke [m], for the summary's full-stroke time.
    pub stroke_m: Option<f64>,
    /// It has port relief and check valves (two more columns).
    pub relief: bool,
    /// It has a holding brake (one more column).
    pub brake: bool,
}

/// The relief columns of a drive with port limits: suffix, quantity, meaning.
pub const RELIEF_COLUMNS: [(&str, Quantity, &str); 2] = [
    (
        "q_relief_a",
        Quantity::ReliefA,
        "flow out of A through its relief (negative: refill through its check valve)",
    ),
    (
        "q_relief_b",
        Quantity::ReliefB,
        "flow out of B through its relief (negative: refill through its check valve)",
    ),
];

/// The columns of drive `d`.
fn drive_signals(d: usize, drive: &DriveColumns) -> impl Iterator<Item = SignalModel> + '_ {
    let relief = RELIEF_COLUMNS
        .iter()
        .take(if drive.relief {
            RELIEF_COLUMNS.len()
        } else {
            0
        })
        .map(move |(suffix, q, what)| {
            let name = &drive.name;
            signal(
                format!("{name}_{suffix}"),
                "m3/s",
                format!("`{name}` {what}"),
                SignalSource::Drive(d, *q),
            )
        });
    let brake = drive.brake.then(|| {
        let name = &drive.name;
        signal(
            format!("{name}_brake_n_m"),
            "N.m",
            format!(
                "`{name}` holding brake's torque over the step just ended (0: released; at its holding torque: slipping)"
            ),
            SignalSource::Drive(d, Quantity::Brake),
        )
    });
    let [position, rate, force] = drive.kind.meanings();
    DRIVE_COLUMNS
        .iter()
        .map(move |(suffix, q, lin, rot, what)| {
            let name = &drive.name;
            let what = match q {
                Quantity::Position => position,
                Quantity::Velocity => rate,
                Quantity::Force => force,
                _ => what,
            };
            let mut s = signal(
                format!("{name}_{suffix}"),
                if drive.kind.rotary() { rot } else { lin },
                format!("`{name}` {what}"),
                SignalSource::Drive(d, *q),
            );
            if *q == Quantity::Position {
                s.watch_at_least = drive.stroke_m.map(|x| x - FULL_STROKE_TOLERANCE_M);
            }
            s
        })
        .chain(relief)
        .chain(brake)
}

/// The signal table of a bench: time and its one actuator.
pub fn bench_table(drive: &DriveColumns) -> Vec<SignalModel> {
    std::iter::once(signal("t", "s", "simulated time", SignalSource::Time))
        .chain(drive_signals(0, drive))
        .collect()
}

/// Three columns `{prefix}_{x,y,z}_m` of a vector quantity.
fn xyz(
    prefix: &str,
    what: &str,
    source: impl Fn(usize) -> SignalSource,
) -> impl Iterator<Item = SignalModel> {
    ["x", "y", "z"]
        .into_iter()
        .enumerate()
        .map(move |(k, axis)| {
            signal(
                format!("{prefix}_{axis}_m"),
                "m",
                format!("{what} {axis}"),
                source(k),
            )
        })
        .collect::<Vec<_>>()
        .into_iter()
}

/// Optional column groups of a crane's table.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TableExtras {
    /// The pump's supply line.
    pub pump: bool,
    /// The hoist (rope, hook, contact).
    pub load: bool,
    /// Tool-point control (target, error, command scale).
    pub control: bool,
}

/// The signal table of a crane: time, joint angles, each drive (command order),
/// vessel motion and the tool point; then the hoist and the supply line when
/// the crane has them.
pub fn crane_table(drives: &[DriveColumns], extras: TableExtras) -> Vec<SignalModel> {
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
    for (d, drive) in drives.iter().enumerate() {
        t.extend(drive_signals(d, drive));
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
    if extras.load {
        use LoadQuantity as L;
        t.push(signal(
            "rope_length_m",
            "m",
            "unstretched hoist rope length (winch state)",
            SignalSource::Load(L::RopeLength),
        ));
        t.push(signal(
            "rope_tension_n",
            "N",
            "hoist rope tension (0: slack)",
            SignalSource::Load(L::RopeTension),
        ));
        t.extend(xyz("hook", "hook (world)", |k| {
            SignalSource::Load(L::Hook(k))
        }));
        t.extend(xyz(
            "hook_vessel",
            "hook in the crane vessel's frame:",
            |k| SignalSource::Load(L::HookVessel(k)),
        ));
        t.push(signal(
            "payload_contact",
            "-",
            "1 while the payload (or hook) touches a deck",
            SignalSource::Load(L::Contact),
        ));
    }
    if extras.control {
        t.extend(xyz(
            "target",
            "tool-point target (world)",
            SignalSource::Target,
        ));
        t.extend(xyz(
            "err",
            "tool point minus target along the path frame's",
            SignalSource::TrackingError,
        ));
        t.push(signal(
            "track_err_m",
            "m",
            "tracking error norm",
            SignalSource::TrackingErrorNorm,
        ));
        t.push(signal(
            "control_scale",
            "-",
            "scale of the controller's command vector (below 1: saturated)",
            SignalSource::ControlScale,
        ));
    }
    if extras.pump {
        use SupplyQuantity as S;
        let columns: [(&str, &'static str, &str, SupplyQuantity); 5] = [
            ("supply_p_pa", "Pa", "supply-line pressure", S::Pressure),
            ("pump_q_m3_s", "m3/s", "pump flow", S::PumpFlow),
            (
                "supply_demand_m3_s",
                "m3/s",
                "flow drawn from the supply by all valves",
                S::Demand,
            ),
            (
                "supply_q_relief_m3_s",
                "m3/s",
                "main relief flow of the supply line",
                S::Relief,
            ),
            ("hydraulic_power_w", "W", "pump power p_s·Q_pump", S::Power),
        ];
        t.extend(
            columns
                .into_iter()
                .map(|(name, unit, what, q)| signal(name, unit, what, SignalSource::Supply(q))),
        );
    }
    t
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
            if let Err(e) = s.sink.write_line(&s.line) {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast rounding against the formatter's exact one, text for text.
    #[test]
    fn rounding_the_shortest_digits_equals_rounding_the_exact_value() {
        let mut values = vec![
            0.5,
            1.25,
            2.5,
            0.125,
            1.5e-7,
            9.5,
            99.5,
            0.000_015,
            1e-5,
            9.999_999e-6,
            1e16,
            9.999_999_999_999_998e15,
            1.0,
            123_456.5,
            0.1,
            1.0 / 3.0,
            2.0 / 3.0,
            5e-324,
            1e308,
            12_113_483.934_555_642,
            -0.000_044_630_839_928_964_194,
            0.1 + 0.2,
        ];
        // deterministic pseudo-random doubles over the whole range, and over
        // the signals' range (1e-9..1e8)
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for _ in 0..20_000 {
            let v = f64::from_bits(next());
            if v.is_finite() {
                values.push(v);
            }
            let u = (next() >> 11) as f64 / (1u64 << 53) as f64;
            values.push((u * 2.0 - 1.0) * 10f64.powf((next() % 17) as f64 - 9.0));
        }
        let (mut fast, mut exact, mut scratch) = (String::new(), String::new(), String::new());
        for &v in &values {
            for digits in CsvPrecision::DIGITS {
                fast.clear();
                exact.clear();
                write_rounded(&mut fast, v, digits, &mut scratch);
                write_rounded_exactly(&mut exact, v, digits, &mut scratch);
                assert_eq!(fast, exact, "{v:e} to {digits} digits");
            }
        }
    }
}
