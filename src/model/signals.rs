//! The signal table's description: every recorded column's name, unit,
//! meaning and source, built once with the model (the recording is `sim`'s).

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
    /// DOF `.0` of the crane vessel (0–5: surge, sway, heave [m]; roll, pitch, yaw [deg]).
    Vessel(usize),
    /// DOF `.0` of the supply vessel, in its own frame (units as [`SignalSource::Vessel`]).
    SupplyVessel(usize),
    /// The wave elevation at the crane vessel's origin [m].
    WaveElevation,
    /// The wave elevation at the supply vessel's origin [m].
    SupplyWaveElevation,
    /// Tool point world coordinate `.0` (0 x, 1 y, 2 z) [m].
    ToolPoint(usize),
    /// The crane's links' clearance to the crane vessel's structures [m].
    CraneClearance,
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
    /// 1 while the payload (or hook) touches a deck or is carried by another
    /// structure, else 0.
    Contact,
    /// The load's clearance to the structures that are not decks or hulls [m].
    Clearance,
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
    /// A 0/1 flag, not a measure (an FMU's Boolean output; 1 in the CSV is true).
    pub flag: bool,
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
        flag: false,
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
    /// A supply vessel (its six values and the wave at its origin).
    pub supply_vessel: bool,
}

/// The six DOF columns of a hull (`prefix` `vessel` or `supply`), the wave
/// elevation at its origin after them.
fn hull_signals(
    prefix: &str,
    whose: &str,
    dof: fn(usize) -> SignalSource,
    elevation: SignalSource,
) -> Vec<SignalModel> {
    const DOF: [(&str, &str, &str, &str); 6] = [
        ("surge", "m", "surge, forward", "m"),
        ("sway", "m", "sway, to port", "m"),
        ("heave", "m", "heave, up", "m"),
        ("roll", "deg", "roll, port side up", "deg"),
        ("pitch", "deg", "pitch, bow down", "deg"),
        ("yaw", "deg", "yaw, bow to port", "deg"),
    ];
    let mut out: Vec<SignalModel> = DOF
        .iter()
        .enumerate()
        .map(|(k, &(name, unit, what, suffix))| {
            signal(
                format!("{prefix}_{name}_{suffix}"),
                unit,
                format!("{whose} {what} (its own frame, at its waterline origin)"),
                dof(k),
            )
        })
        .collect();
    let wave = if prefix == "vessel" {
        "wave_elevation_m".to_string()
    } else {
        format!("{prefix}_wave_elevation_m")
    };
    out.push(signal(
        wave,
        "m",
        format!("wave elevation at the {whose}'s origin (the incident wave its motion answers)"),
        elevation,
    ));
    out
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
    t.extend(hull_signals(
        "vessel",
        "crane vessel",
        SignalSource::Vessel,
        SignalSource::WaveElevation,
    ));
    if extras.supply_vessel {
        t.extend(hull_signals(
            "supply",
            "supply vessel",
            SignalSource::SupplyVessel,
            SignalSource::SupplyWaveElevation,
        ));
    }
    t.extend([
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
        signal(
            "crane_clearance_m",
            "m",
            "closest distance of the crane's links to the crane vessel's structures (not its pedestal and boom rest; 0: touching)",
            SignalSource::CraneClearance,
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
        t.push(SignalModel {
            flag: true,
            ..signal(
                "payload_contact",
                "-",
                "1 while the payload (or hook) touches a deck, or rests on or presses against another structure",
                SignalSource::Load(L::Contact),
            )
        });
        t.push(signal(
            "load_clearance_m",
            "m",
            "closest distance of the hook and payload to the vessels' structures other than decks and hulls (0: touching)",
            SignalSource::Load(L::Clearance),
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
