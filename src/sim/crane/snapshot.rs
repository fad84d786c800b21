//! The twin's state as a value ([`Snapshot`]) and its file: magic, format
//! version, the fingerprint of the dynamics it belongs to, a checksum.
#[allow(clippy::wildcard_imports)]
use super::*;

/// The twin's state as a value: everything that evolves (the sea and the
/// command programs are functions of time).
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Step index (the state at the start of this step).
    pub step: u64,
    /// Hydraulic unit states.
    pub hydraulics: Vec<[f64; 4]>,
    /// Supply-line pressure [Pa].
    pub supply_pressure_pa: f64,
    /// Per drive, the steps its command has been neutral (holding brakes).
    pub brake_neutral_steps: Vec<u64>,
    /// The tool-point controller, with `[control]`.
    pub controller: Option<crate::control::Controller>,
    /// What the controller gave at the last step.
    pub control_obs: Option<crate::control::ControlObservation>,
    /// The commands of the last step, one per drive.
    pub last_commands: Vec<f64>,
    /// The mechanics' bytes ([`Mechanics::save`]).
    pub mechanics: Vec<u8>,
}

/// The first bytes of a state file.
pub const SNAPSHOT_MAGIC: &[u8; 16] = b"cranetwin-state\n";
/// The state file format's version; another is refused.
pub const SNAPSHOT_VERSION: u32 = 8;

/// A fingerprint of everything in a model that shapes its dynamics (not its
/// name, cameras or duration): a state file is only valid for the same one.
pub fn dynamics_fingerprint(model: &Model) -> u64 {
    let text = format!(
        "{:?}{:?}{:?}{:?}{:?}",
        model.solver, model.hpu, model.actuators, model.plant, model.sea
    );
    crate::output::fnv1a(text.as_bytes(), crate::output::FNV_OFFSET)
}

#[derive(serde::Serialize, serde::Deserialize)]
struct SnapshotFile {
    fingerprint: u64,
    step: u64,
    mechanics_step_s: f64,
    hydraulics: Vec<[f64; 4]>,
    supply_pressure_pa: f64,
    brake_neutral_steps: Vec<u64>,
    controller: Option<crate::control::Controller>,
    control_obs: Option<crate::control::ControlObservation>,
    last_commands: Vec<f64>,
    mechanics: Vec<u8>,
}

impl Snapshot {
    /// Simulated time of the state [s].
    pub fn time_s(&self, model: &Model) -> f64 {
        self.step as f64 * model.solver.mechanics_step_s
    }

    /// The state file: magic, format version, the state with the model's
    /// fingerprint (postcard), then a checksum of everything before it
    /// (FNV-1a 64, little-endian: any changed byte is detected, and a random
    /// damage escapes it with a probability of 2⁻⁶⁴).
    pub fn to_bytes(&self, model: &Model) -> Result<Vec<u8>> {
        let mut out = SNAPSHOT_MAGIC.to_vec();
        out.extend_from_slice(&SNAPSHOT_VERSION.to_le_bytes());
        let body = postcard::to_allocvec(&SnapshotFile {
            fingerprint: dynamics_fingerprint(model),
            step: self.step,
            mechanics_step_s: model.solver.mechanics_step_s,
            hydraulics: self.hydraulics.clone(),
            supply_pressure_pa: self.supply_pressure_pa,
            brake_neutral_steps: self.brake_neutral_steps.clone(),
            controller: self.controller.clone(),
            control_obs: self.control_obs,
            last_commands: self.last_commands.clone(),
            mechanics: self.mechanics.clone(),
        })
        .map_err(|e| anyhow!("cannot encode the state: {e}"))?;
        out.extend_from_slice(&body);
        let sum = crate::output::fnv1a(&out, crate::output::FNV_OFFSET);
        out.extend_from_slice(&sum.to_le_bytes());
        Ok(out)
    }

    /// Reads a state file for `model`; another format version or a state of
    /// another scene is refused with what differs.
    pub fn from_bytes(bytes: &[u8], model: &Model) -> Result<Self> {
        let head = SNAPSHOT_MAGIC.len();
        if bytes.len() < head + 4 || &bytes[..head] != SNAPSHOT_MAGIC {
            return Err(anyhow!("not a cranetwin state file"));
        }
        let mut v = [0u8; 4];
        v.copy_from_slice(&bytes[head..head + 4]);
        let version = u32::from_le_bytes(v);
        if version != SNAPSHOT_VERSION {
            return Err(anyhow!(
                "state file format version {version}; this cranetwin reads version {SNAPSHOT_VERSION}"
            ));
        }
        let Some(end) = bytes.len().checked_sub(8).filter(|e| *e >= head + 4) else {
            return Err(anyhow!("the state file is truncated (no checksum)"));
        };
        let mut sum = [0u8; 8];
        sum.copy_from_slice(&bytes[end..]);
        if u64::from_le_bytes(sum) != crate::output::fnv1a(&bytes[..end], crate::output::FNV_OFFSET)
        {
            return Err(anyhow!(
                "the state file is damaged: its checksum does not match its contents (changed or truncated since it was written)"
            ));
        }
        let f: SnapshotFile = postcard::from_bytes(&bytes[head + 4..end])
            .map_err(|e| anyhow!("the state file is damaged: {e}"))?;
        if f.fingerprint != dynamics_fingerprint(model)
            || f.mechanics_step_s != model.solver.mechanics_step_s
        {
            return Err(anyhow!(
                "the state was saved from another scene (or one whose crane, hydraulics, steps or sea differ); it can only resume the scene it came from"
            ));
        }
        Ok(Self {
            step: f.step,
            hydraulics: f.hydraulics,
            supply_pressure_pa: f.supply_pressure_pa,
            brake_neutral_steps: f.brake_neutral_steps,
            controller: f.controller,
            control_obs: f.control_obs,
            last_commands: f.last_commands,
            mechanics: f.mechanics,
        })
    }
}
