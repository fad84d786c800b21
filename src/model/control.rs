//! The tool-point controller's settings as the scene gives them (the
//! controller itself, its filters and statistics, is `crate::control`'s).

/// What the controller does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// Nothing: the valves follow the other sources (the reference run).
    Off,
    /// Follow the path in the vessel frame (classic position hold when it is one point).
    Hold,
    /// Hold the path fixed in the world or on the supply vessel's deck.
    Compensate,
}

/// What compensates vertically (with a winch).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Vertical {
    /// Slew, boom and jib hold all three axes.
    #[default]
    Arms,
    /// The winch holds the hook's height (the rope's length follows the
    /// tool point's height above the target); slew, boom and jib hold the
    /// horizontal and keep the tool point's height in the vessel. The
    /// winch's own command (a program's, the operator's) moves the hook's
    /// target up or down at the speed it asks for.
    Winch,
}

/// The frame the path is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Frame {
    /// The crane vessel's frame.
    Vessel,
    /// The world.
    World,
    /// The supply vessel's frame (a point on its deck).
    SupplyDeck,
    /// The world horizontally, riding the supply deck vertically: a path
    /// point `p` (world coordinates, the supply vessel in calm water) is
    /// targeted at `p + ẑ·h`, `h` the height the supply vessel's motion gives
    /// the point of its frame that lies at `p` in calm water. For a set-down:
    /// the load follows the deck's heave under it without chasing the deck's
    /// sway and surge (which would ask the slew and the pump for far more).
    SupplyHeave,
}

/// A change of the controller's frame during a run: from `t_s` on it holds
/// where its target then is, in `frame`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameSwitch {
    /// When [s].
    pub t_s: f64,
    /// The frame from then on.
    pub frame: Frame,
}

/// A point of the tool-point path at a time [s, m].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Waypoint {
    /// Time [s].
    pub t_s: f64,
    /// Position in the path's frame [m].
    pub position_m: [f64; 3],
}

/// The compiled `[control]` table.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControlModel {
    /// The mode.
    pub mode: Mode,
    /// The path's frame.
    pub frame: Frame,
    /// The path (piecewise linear, held before the first and after the last
    /// point); empty: the tool point where it starts.
    pub path: Vec<Waypoint>,
    /// With a value, each path segment is traversed rest to rest at this
    /// acceleration [m/s²] (a hydraulic crane cannot step its speed at a
    /// corner); without, at constant speed.
    pub path_accel_m_s2: Option<f64>,
    /// Position gain K_p [1/s].
    pub position_gain_per_s: f64,
    /// Base damping of the least squares [m].
    pub damping_m: f64,
    /// MRU latency [s].
    pub mru_latency_s: f64,
    /// MRU translation noise (surge, sway, heave), standard deviation [m] (white, per mechanics step).
    pub mru_noise_m: f64,
    /// MRU angle noise (roll, pitch, yaw), standard deviation [rad].
    pub mru_noise_rad: f64,
    /// Tracking statistics count from this time on (after the ramp-in), and
    /// never before `engage_s` [s].
    pub measure_from_s: f64,
    /// ... and until this time [s] (infinite: to the end).
    pub measure_until_s: f64,
    /// A change of frame during the run (hold in the world, then land
    /// relative to the supply deck).
    pub switch: Option<FrameSwitch>,
    /// The controller takes the valves from this time on [s]; before it the
    /// other command sources drive them (a lift's programs). Without a path,
    /// the target is where the tool point is at this time.
    pub engage_s: f64,
    /// Over this long after `engage_s` the target blends smoothly from the
    /// tool point held in the vessel frame to the frame's target [s] (0: a
    /// step).
    pub engage_ramp_s: f64,
    /// Dynamic pressure feedback gain: command per load-pressure deviation
    /// from its low-passed value, as a share of the supply pressure [-].
    pub pressure_feedback: f64,
    /// Share of the slew motor's oil compression flow the feedforward
    /// supplies, from the measured rate of its chamber pressures [-] (0: none).
    pub slew_compression_feedforward: f64,
    /// Share of the slew's weight load the controller models [-] (0: none; 1:
    /// the crane's and the payload's weight on the tilted king axis, see
    /// [`slew_weight_torque_n_m`]): its compression flow is fed forward and
    /// the pressure feedback leaves it alone.
    pub slew_weight_model: f64,
    /// Share of the pump's largest flow the drives the controller commands
    /// may ask together [-] (0: no limit; without a pump none): beyond it
    /// every drive's rate is scaled down alike.
    pub pump_flow_share: f64,
    /// What compensates vertically.
    pub vertical: Vertical,
    /// With the vertical on the winch: gain on the rope length's error
    /// [1/s] (the drum's encoder gives the length).
    pub rope_gain_per_s: f64,
}

impl ControlModel {
    /// The same table with the controller off (the uncompensated reference).
    pub fn off(&self) -> Self {
        Self {
            mode: Mode::Off,
            ..self.clone()
        }
    }
}
