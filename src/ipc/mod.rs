//! The twin's public iceoryx2 services for external control (hardware in the
//! loop): the `#[repr(C)]` message layouts of `docs/ipc.md`, their service
//! names, and command validation. Layout changes bump [`LAYOUT_VERSION`].

pub mod ads;
pub mod control;
pub mod opcua;
pub mod plc;
pub mod ports;

/// A control system outside the twin that drives it, step by step: the
/// iceoryx2 services ([`control::ExternalControl`]) or a PLC over ADS
/// ([`ads::AdsLink`]). The stepper calls it at every step: for the commands,
/// with the state it observed, and for the pacing after the step.
pub trait Link {
    /// True when the state at a step's start is handed over before that
    /// step's commands are taken (a PLC reads its inputs, computes, then
    /// writes its outputs): [`Link::publish_state`] is then called before
    /// [`Link::commands`], with the commands that brought the crane there.
    /// Otherwise after, with the commands just taken.
    fn state_first(&self) -> bool {
        false
    }
    /// The valve commands for the step starting at `t` (main, knuckle, slew,
    /// winch); it may wait for them (lockstep) and ends the run with an error
    /// when the link fails.
    fn commands(&mut self, step: u64, t: f64) -> anyhow::Result<[f64; VALVES]>;
    /// The commands in force, without taking or waiting for new ones (the
    /// last row of a run, which starts no step).
    fn in_force(&self) -> [f64; VALVES];
    /// What the tool-point controller is to do, if anything new.
    fn take_tool_point(&mut self) -> Option<crate::control::Remote> {
        None
    }
    /// Whether the state of step `step` is to be handed over (a link with a
    /// slower cycle than the step skips the others' observation).
    fn state_due(&self, _step: u64) -> bool {
        true
    }
    /// The state of step `step` (sent when it is due).
    fn publish_state(&mut self, msg: StateMsg) -> anyhow::Result<()>;
    /// After step `step`: real-time pacing, if the link runs at the wall clock.
    fn pace(&mut self, step: u64);
    /// True when the run is paced to the wall clock.
    fn is_realtime(&self) -> bool;
    /// Commands refused so far.
    fn rejected(&self) -> u64 {
        0
    }
    /// The run stopped on an error at `step` (a link with an event channel says so).
    fn report_error(&self, _step: u64, _t: f64) {}
    /// A landing at `t` with its approach speed normal to the deck [m/s].
    fn report_landing(&self, _step: u64, _t: f64, _normal_speed_m_s: f64) {}
    /// An impact on a structure at `t` with its approach speed [m/s].
    fn report_impact(&self, _step: u64, _t: f64, _speed_m_s: f64) {}
    /// The pacing's statistics, for the report.
    fn pacer(&self) -> &control::Pacer;
    /// Lines the report adds (the link's own statistics), if any.
    fn report(&self) -> Vec<String> {
        Vec::new()
    }
    /// Forces mode: the actuator forces the link's controller computed (per
    /// drive, what the signal `NAME_f` reports: each cylinder's piston force
    /// [N], the slew's net torque at the king, the winch's at the drum [N·m])
    /// in place of the twin's hydraulics; `None` (the default): the twin's
    /// own hydraulics drive.
    fn plant_forces(&self) -> Option<[f64; VALVES]> {
        None
    }
}

use iceoryx2::prelude::*;

/// Version of every message layout below; a message with another is rejected.
pub const LAYOUT_VERSION: u32 = 3;

/// Valves in a command and actuators in a state message: the crane's drives,
/// in the order of [`crate::model::CRANE_DRIVES`].
pub const VALVES: usize = crate::model::CRANE_DRIVES.len();

/// The name of valve `i` (its drive's name).
pub fn valve_name(i: usize) -> &'static str {
    crate::model::CRANE_DRIVES[i].name
}

/// One valve's command.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct ValveCommandMsg {
    /// Valve command u_cmd in [−1, 1].
    pub command: f64,
    /// 1: valve enabled; 0: disabled (driven with 0, the thesis' uDcvEnable).
    pub enabled: u32,
    /// Zero.
    pub reserved: u32,
}

/// Controller → twin, service `cranetwin/INSTANCE/commands`.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("cranetwin.CommandMsg.v3")]
#[repr(C)]
pub struct CommandMsg {
    /// Must equal [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// Lockstep mode: mechanics steps to advance with this command (0 counts as 1).
    pub steps: u32,
    /// Sender's sequence number, increasing.
    pub sequence: u64,
    /// Sender's time stamp [ns], any epoch; echoed in the state.
    pub sender_time_ns: u64,
    /// Valves of main, knuckle, slew, winch (a crane without a winch ignores its valve).
    pub valves: [ValveCommandMsg; VALVES],
}

/// One actuator's state (a pair reports its first cylinder).
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct ActuatorStateMsg {
    /// Command applied [-].
    pub command: f64,
    /// Spool opening [-].
    pub opening: f64,
    /// Chamber/line A pressure [Pa].
    pub pressure_a_pa: f64,
    /// Chamber/line B pressure [Pa].
    pub pressure_b_pa: f64,
    /// Flow into A [m³/s].
    pub flow_a_m3_s: f64,
    /// Flow out of B [m³/s].
    pub flow_b_m3_s: f64,
    /// Stroke [m] (slew: angle [rad]).
    pub position: f64,
    /// Stroke rate [m/s] (slew: rate [rad/s]).
    pub velocity: f64,
    /// Piston force [N] (slew: torque at the king [N·m]).
    pub force: f64,
}

/// Twin → controller, service `cranetwin/INSTANCE/state`.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("cranetwin.StateMsg.v3")]
#[repr(C)]
pub struct StateMsg {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// 1 while the watchdog holds the valves neutral.
    pub watchdog_tripped: u32,
    /// Mechanics step index.
    pub step: u64,
    /// Simulated time [s].
    pub sim_time_s: f64,
    /// Sequence number of the command in force (0: none yet).
    pub command_sequence: u64,
    /// Its sender time stamp [ns].
    pub command_sender_time_ns: u64,
    /// Commands rejected so far.
    pub rejected_commands: u64,
    /// main, knuckle, slew, winch (zeros without a winch).
    pub actuators: [ActuatorStateMsg; VALVES],
    /// Boom angle θ1 [rad].
    pub boom_angle_rad: f64,
    /// Jib angle φ [rad].
    pub jib_angle_rad: f64,
    /// Slew angle [rad].
    pub slew_angle_rad: f64,
    /// Tool point in the world [m].
    pub tool_point_m: [f64; 3],
    /// Crane vessel surge, forward [m].
    pub vessel_surge_m: f64,
    /// Crane vessel sway, to port [m].
    pub vessel_sway_m: f64,
    /// Crane vessel heave [m].
    pub vessel_heave_m: f64,
    /// Crane vessel roll [rad].
    pub vessel_roll_rad: f64,
    /// Crane vessel pitch [rad].
    pub vessel_pitch_rad: f64,
    /// Crane vessel yaw (heading change, bow to port) [rad].
    pub vessel_yaw_rad: f64,
    /// 1 when the crane has a hoist (the fields below up to `landings` are valid).
    pub has_hoist: u32,
    /// 1 while the payload (or hook) touches a deck.
    pub payload_contact: u32,
    /// Unstretched rope length [m].
    pub rope_length_m: f64,
    /// Rope tension [N].
    pub rope_tension_n: f64,
    /// Hook in the world [m].
    pub hook_m: [f64; 3],
    /// Hook in the crane vessel's frame [m].
    pub hook_vessel_m: [f64; 3],
    /// Landings so far.
    pub landings: u64,
    /// Supply-line pressure [Pa] (the constant supply with an ideal HPU).
    pub supply_pressure_pa: f64,
    /// Pump flow [m³/s] (ideal HPU: what the valves draw).
    pub pump_flow_m3_s: f64,
}

/// Controller → twin, service `cranetwin/INSTANCE/toolpoint`: where the
/// tool point should be (the twin's resolved-rate controller of `[control]`
/// moves main, knuckle and slew to it). The target at time t is
/// `position_m + velocity_m_s · (t − t_received)` until the next message.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("cranetwin.ToolPointMsg.v3")]
#[repr(C)]
pub struct ToolPointMsg {
    /// Must equal [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// 0 off (the valve commands drive), 1 hold (vessel frame), 2 compensate (world or supply vessel).
    pub mode: u32,
    /// 0 vessel, 1 world, 2 supply vessel's deck, 3 world horizontally riding
    /// the supply deck's heave.
    pub frame: u32,
    /// Zero.
    pub reserved: u32,
    /// Sender's sequence number, increasing.
    pub sequence: u64,
    /// Sender's time stamp [ns], any epoch.
    pub sender_time_ns: u64,
    /// Target position in the frame [m].
    pub position_m: [f64; 3],
    /// Target velocity in the frame [m/s] (feedforward; the target moves with it).
    pub velocity_m_s: [f64; 3],
}

/// What the twin's scene offers a tool-point message.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ToolPointSupport {
    /// The scene has a `[control]` table (a controller to command).
    pub controller: bool,
    /// The scene has a supply vessel (frames 2 and 3).
    pub supply_vessel: bool,
}

/// What a valid tool-point request asks of the controller (the iceoryx2
/// service's message, or the ADS link's tool-point symbols).
pub fn remote(m: &ToolPointMsg) -> crate::control::Remote {
    use crate::control::{Frame, Mode, Remote};
    Remote::Set {
        mode: match m.mode {
            0 => Mode::Off,
            1 => Mode::Hold,
            _ => Mode::Compensate,
        },
        frame: match m.frame {
            0 => Frame::Vessel,
            1 => Frame::World,
            2 => Frame::SupplyDeck,
            _ => Frame::SupplyHeave,
        },
        position_m: m.position_m,
        velocity_m_s: m.velocity_m_s,
    }
}

/// Checks a tool-point message before it may move anything.
pub fn validate_tool_point(m: &ToolPointMsg, support: ToolPointSupport) -> Result<(), Rejection> {
    if m.layout_version != LAYOUT_VERSION {
        return Err(Rejection::LayoutVersion(m.layout_version));
    }
    if !support.controller {
        return Err(Rejection::NoController);
    }
    if m.mode > 2 || m.frame > 3 {
        return Err(Rejection::BadModeOrFrame(m.mode, m.frame));
    }
    let fits = match m.mode {
        0 => true,
        1 => m.frame == 0,
        _ => m.frame >= 1,
    };
    if !fits || (m.frame >= 2 && !support.supply_vessel) {
        return Err(Rejection::BadModeOrFrame(m.mode, m.frame));
    }
    let finite = m
        .position_m
        .iter()
        .chain(&m.velocity_m_s)
        .all(|v| v.is_finite());
    if !finite
        || m.position_m.iter().any(|v| v.abs() > 1.0e4)
        || m.velocity_m_s.iter().any(|v| v.abs() > 100.0)
    {
        return Err(Rejection::BadTarget);
    }
    Ok(())
}

/// Event kinds.
pub mod event {
    /// No valid command within the watchdog time: valves neutral.
    pub const WATCHDOG_TRIPPED: u32 = 1;
    /// Valid commands again: control resumed.
    pub const WATCHDOG_CLEARED: u32 = 2;
    /// A command was rejected (value: the reason code, see docs/ipc.md).
    pub const COMMAND_REJECTED: u32 = 3;
    /// The run stopped on an error.
    pub const ERROR: u32 = 4;
    /// The payload landed on a deck (value: approach speed normal to the deck [m/s]).
    pub const LANDING: u32 = 5;
    /// No valid tool-point message within the watchdog time: the target stops
    /// where it is (value: seconds since the last one).
    pub const TOOL_POINT_WATCHDOG_TRIPPED: u32 = 6;
    /// The load or a crane link struck a structure (value: the approach
    /// speed along the contact's normal [m/s]).
    pub const IMPACT: u32 = 7;
}

/// Twin → controller, service `cranetwin/INSTANCE/events`.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("cranetwin.EventMsg.v3")]
#[repr(C)]
pub struct EventMsg {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// One of [`event`].
    pub kind: u32,
    /// Mechanics step index.
    pub step: u64,
    /// Simulated time [s].
    pub sim_time_s: f64,
    /// Kind-specific value (rejection reason code; trip: seconds since the last valid command).
    pub value: f64,
}

/// Why a command was rejected; the code goes into [`EventMsg::value`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Rejection {
    /// Another layout version.
    #[error("layout version {0} (expected {LAYOUT_VERSION})")]
    LayoutVersion(u32),
    /// NaN or infinite command.
    #[error("non-finite command for `{0}`")]
    NonFinite(&'static str),
    /// Outside [−1, 1].
    #[error("command for `{0}` outside [-1, 1]")]
    OutOfRange(&'static str),
    /// `enabled` not 0 or 1.
    #[error("enable flag of `{0}` is neither 0 nor 1")]
    BadEnable(&'static str),
    /// A tool-point message to a scene without `[control]`.
    #[error("tool-point message: the scene has no [control] controller")]
    NoController,
    /// An unknown mode or frame, or a mode that does not fit the frame.
    #[error(
        "tool-point message: mode {0} with frame {1} (hold: vessel 0; compensate: world 1, or with a supply vessel its deck 2 or its heave 3)"
    )]
    BadModeOrFrame(u32, u32),
    /// A non-finite or absurd target.
    #[error("tool-point message: target position or velocity not finite or beyond 10 km / 100 m/s")]
    BadTarget,
    /// Lockstep: the queue of commands waiting for their steps is full (a
    /// controller sending far ahead of the twin); the command is dropped.
    #[error("the lockstep queue holds {0} commands waiting for their steps: dropped")]
    QueueFull(usize),
}

impl Rejection {
    /// The numeric code of docs/ipc.md.
    pub fn code(&self) -> f64 {
        match self {
            Rejection::LayoutVersion(_) => 1.0,
            Rejection::NonFinite(_) => 2.0,
            Rejection::OutOfRange(_) => 3.0,
            Rejection::BadEnable(_) => 4.0,
            Rejection::NoController => 5.0,
            Rejection::BadModeOrFrame(..) => 6.0,
            Rejection::BadTarget => 7.0,
            Rejection::QueueFull(_) => 8.0,
        }
    }
}

/// Checks a command before it may move anything.
pub fn validate(cmd: &CommandMsg) -> Result<(), Rejection> {
    if cmd.layout_version != LAYOUT_VERSION {
        return Err(Rejection::LayoutVersion(cmd.layout_version));
    }
    for (i, v) in cmd.valves.iter().enumerate() {
        let name = valve_name(i);
        if !v.command.is_finite() {
            return Err(Rejection::NonFinite(name));
        }
        if !(-1.0..=1.0).contains(&v.command) {
            return Err(Rejection::OutOfRange(name));
        }
        if v.enabled > 1 {
            return Err(Rejection::BadEnable(name));
        }
    }
    Ok(())
}

/// A valid instance name: 1–32 of `A-Z a-z 0-9 _ -`.
pub fn validate_instance(name: &str) -> Result<(), String> {
    if name.is_empty()
        || name.len() > 32
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(format!(
            "instance name `{name}` must be 1 to 32 characters of A-Z, a-z, 0-9, `_` and `-`"
        ));
    }
    Ok(())
}

/// The service name of `topic` (`commands`, `state`, `events`) for an instance.
pub fn service_name(instance: &str, topic: &str) -> String {
    format!("cranetwin/{instance}/{topic}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok_command() -> CommandMsg {
        CommandMsg {
            layout_version: LAYOUT_VERSION,
            steps: 1,
            sequence: 1,
            sender_time_ns: 0,
            valves: [ValveCommandMsg {
                command: 0.5,
                enabled: 1,
                reserved: 0,
            }; VALVES],
        }
    }

    #[test]
    fn tool_point_garbage_is_rejected() {
        let all = ToolPointSupport {
            controller: true,
            supply_vessel: true,
        };
        let ok = ToolPointMsg {
            layout_version: LAYOUT_VERSION,
            mode: 1,
            frame: 0,
            position_m: [1.0, 2.0, 3.0],
            velocity_m_s: [0.5, 0.0, 0.0],
            ..ToolPointMsg::default()
        };
        assert_eq!(validate_tool_point(&ok, all), Ok(()));
        let none = ToolPointSupport::default();
        assert_eq!(validate_tool_point(&ok, none), Err(Rejection::NoController));
        for (mode, frame) in [(1, 1), (2, 0), (3, 0), (0, 4), (1, 3)] {
            let m = ToolPointMsg { mode, frame, ..ok };
            assert_eq!(
                validate_tool_point(&m, all),
                Err(Rejection::BadModeOrFrame(mode, frame))
            );
        }
        let m = ToolPointMsg {
            mode: 2,
            frame: 2,
            ..ok
        };
        assert!(validate_tool_point(&m, all).is_ok());
        let no_supply = ToolPointSupport {
            controller: true,
            supply_vessel: false,
        };
        assert!(validate_tool_point(&m, no_supply).is_err());
        let heave = ToolPointMsg { frame: 3, ..m };
        assert!(validate_tool_point(&heave, all).is_ok());
        assert!(validate_tool_point(&heave, no_supply).is_err());
        let m = ToolPointMsg {
            position_m: [f64::NAN, 0.0, 0.0],
            ..ok
        };
        assert_eq!(validate_tool_point(&m, all), Err(Rejection::BadTarget));
        let m = ToolPointMsg {
            velocity_m_s: [0.0, 1e3, 0.0],
            ..ok
        };
        assert_eq!(validate_tool_point(&m, all), Err(Rejection::BadTarget));
        let m = ToolPointMsg {
            layout_version: 1,
            ..ok
        };
        assert_eq!(
            validate_tool_point(&m, all),
            Err(Rejection::LayoutVersion(1))
        );
    }

    #[test]
    fn garbage_is_rejected() {
        assert_eq!(validate(&ok_command()), Ok(()));
        let mut c = ok_command();
        c.layout_version = 1;
        assert_eq!(validate(&c), Err(Rejection::LayoutVersion(1)));
        let mut c = ok_command();
        c.valves[1].command = f64::NAN;
        assert_eq!(validate(&c), Err(Rejection::NonFinite("knuckle")));
        let mut c = ok_command();
        c.valves[2].command = -1.5;
        assert_eq!(validate(&c), Err(Rejection::OutOfRange("slew")));
        let mut c = ok_command();
        c.valves[0].enabled = 7;
        assert_eq!(validate(&c), Err(Rejection::BadEnable("main")));
    }

    #[test]
    fn layouts_are_stable() {
        // docs/ipc.md documents these sizes; a change must bump LAYOUT_VERSION
        assert_eq!(std::mem::size_of::<CommandMsg>(), 88);
        assert_eq!(
            std::mem::size_of::<StateMsg>(),
            48 + 4 * 72 + 12 * 8 + 8 + 11 * 8
        );
        assert_eq!(std::mem::size_of::<EventMsg>(), 32);
        assert_eq!(std::mem::size_of::<ToolPointMsg>(), 80);
        assert!(validate_instance("rig-1_A").is_ok());
        assert!(validate_instance("a/b").is_err() && validate_instance("").is_err());
    }
}
