//! The running FMU: an [`Instance`] the C functions drive, its inputs and
//! parameters, outputs, steps and saved states.
#[allow(clippy::wildcard_imports)]
use super::*;

/// An FMU instance: the scene, its parameters until initialisation, then the
/// running twin.
pub struct Instance {
    scene_text: String,
    scene_path: PathBuf,
    vars: Vec<Variable>,
    tunables: Vec<Tunable>,
    params: Vec<f64>,
    commands: Vec<f64>,
    enables: Vec<bool>,
    /// The drives' names (the command log's columns).
    names: Vec<String>,
    /// The controller's inputs (scenes with `[control]`).
    control: Option<ControlInputs>,
    /// Their values after instantiation (the scene's mode; `fmi2Reset`).
    control_start: Option<ControlInputs>,
    dt_s: f64,
    running: Option<Running>,
    /// Initialisation is over (`fmi2ExitInitializationMode`): the fixed
    /// parameters are fixed.
    parameters_fixed: bool,
}

/// The tool-point controller's inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ControlInputs {
    mode: crate::control::Mode,
    /// The scene's control frame (the inputs do not change it).
    frame: crate::control::Frame,
    use_target: bool,
    target_m: [f64; 3],
}

/// The twin once initialised.
struct Running {
    model: Arc<Model>,
    stepper: Stepper,
    /// The outputs of the state at the current time with the current inputs.
    outputs: Option<Vec<f64>>,
}

/// A saved instance state (`fmi2GetFMUstate`).
pub struct SavedState {
    snapshot: crate::sim::crane::Snapshot,
    commands: Vec<f64>,
    enables: Vec<bool>,
    control: Option<ControlInputs>,
}

impl Instance {
    /// An instance of the scene in `resources` (the FMU's resources folder);
    /// `guid` must be the FMU's.
    pub fn from_resources(resources: &Path, guid_expected: &str) -> Result<Self> {
        let path = resources.join(SCENE_RESOURCE);
        let text = crate::output::read_text_limited(&path, crate::scene::MAX_SCENE_BYTES)?;
        let g = guid(&text);
        if g != guid_expected {
            bail!(
                "the GUID {guid_expected} is not this FMU's ({g}): modelDescription.xml and resources/{SCENE_RESOURCE} do not belong together"
            );
        }
        Self::new(&text, &path)
    }

    /// An instance of scene text (`path` for messages and relative files).
    pub fn new(text: &str, path: &Path) -> Result<Self> {
        let model = crate::scene::load_str(text, path)?;
        let vars = variables(&model)?;
        let tunables = tunables(&model);
        let Plant::Crane(c) = &model.plant else {
            bail!("an FMU needs a crane scene");
        };
        let n = c.drives.len();
        let control_start = model.control.as_ref().map(|c| ControlInputs {
            mode: c.mode,
            frame: c.frame,
            use_target: false,
            target_m: [0.0; 3],
        });
        Ok(Self {
            scene_text: text.to_string(),
            scene_path: path.to_path_buf(),
            params: tunables.iter().map(|t| t.start).collect(),
            tunables,
            vars,
            commands: vec![0.0; n],
            enables: vec![true; n],
            names: c.drives.iter().map(|d| d.name.clone()).collect(),
            control: control_start,
            control_start,
            dt_s: model.solver.mechanics_step_s,
            running: None,
            parameters_fixed: false,
        })
    }

    /// The variables.
    pub fn variables(&self) -> &[Variable] {
        &self.vars
    }

    /// The mechanics step [s]: a communication step is a whole number of them.
    pub fn step_s(&self) -> f64 {
        self.dt_s
    }

    fn var(&self, vr: u32) -> Result<&Variable> {
        self.vars
            .get(vr as usize)
            .filter(|v| v.vr == vr)
            .ok_or_else(|| anyhow!("no variable with value reference {vr}"))
    }

    /// Compiles the model with the parameters set and starts the twin
    /// (`fmi2ExitInitializationMode`); a second call does nothing.
    pub fn initialise(&mut self) -> Result<()> {
        if self.running.is_some() {
            return Ok(());
        }
        let model = if self
            .params
            .iter()
            .zip(&self.tunables)
            .all(|(p, t)| *p == t.start)
        {
            crate::scene::load_str(&self.scene_text, &self.scene_path)?
        } else {
            let mut doc: toml_edit::DocumentMut = self.scene_text.parse().context("scene")?;
            for (p, t) in self.params.iter().zip(&self.tunables) {
                crate::sweep::set_key(&mut doc, &t.key, &toml::Value::Float(*p))
                    .map_err(|e| anyhow!("parameter {}: {e}", t.name))?;
            }
            crate::scene::load_str(&doc.to_string(), &self.scene_path)
                .map_err(|e| anyhow!("the parameters make the scene invalid: {e}"))?
        };
        let model = Arc::new(model);
        // the importer's thread is left where it is: the task thread floats
        let stepper = Stepper::placed(
            Arc::clone(&model),
            crate::hydraulics::task::Placement::SimThread,
        )?;
        self.running = Some(Running {
            model,
            stepper,
            outputs: None,
        });
        self.apply_control();
        Ok(())
    }

    /// Ends initialisation (`fmi2ExitInitializationMode`): the twin starts
    /// (if outputs read during initialisation have not started it already)
    /// and its parameters are fixed from here on (FMI 2.0: variability
    /// `fixed`); setting one is refused and leaves the instance as it was.
    pub fn exit_initialisation(&mut self) -> Result<()> {
        self.initialise()?;
        self.parameters_fixed = true;
        Ok(())
    }

    /// True once initialised.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// Simulated time [s].
    pub fn time_s(&self) -> f64 {
        self.running.as_ref().map_or(0.0, |r| r.stepper.time_s())
    }

    /// Sets a Real input (any time) or parameter (before initialisation).
    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<()> {
        let v = self.var(vr)?.clone();
        if v.kind != Kind::Real {
            bail!("`{}` is {:?}, not Real", v.name, v.kind);
        }
        if !value.is_finite() {
            bail!("`{}` = {value}: not a finite number", v.name);
        }
        match v.source {
            Source::Command(i) => {
                if !(-1.0..=1.0).contains(&value) {
                    bail!("`{}` = {value}: a valve command is within [-1, 1]", v.name);
                }
                if self.commands[i] != value {
                    self.commands[i] = value;
                    self.invalidate();
                }
            }
            Source::Parameter(i) => {
                if self.parameters_fixed {
                    bail!(
                        "`{}` is a fixed parameter: set it before fmi2ExitInitializationMode \
                         (or fmi2Reset and initialise again); the instance goes on unchanged",
                        v.name
                    );
                }
                if self.params[i] != value {
                    // outputs read during initialisation came from the old value:
                    // the twin is built again with the new one
                    self.running = None;
                    self.params[i] = value;
                }
            }
            Source::ControlTarget(k) => {
                let ci = self.control_inputs(&v.name)?;
                if ci.target_m[k] != value {
                    ci.target_m[k] = value;
                    if ci.use_target {
                        self.apply_control();
                    }
                }
            }
            _ => bail!("`{}` is an output: it cannot be set", v.name),
        }
        Ok(())
    }

    /// Sets a Boolean input.
    pub fn set_boolean(&mut self, vr: u32, value: bool) -> Result<()> {
        let v = self.var(vr)?.clone();
        match v.source {
            Source::Enable(i) => {
                if self.enables[i] != value {
                    self.enables[i] = value;
                    self.invalidate();
                }
                Ok(())
            }
            Source::ControlUseTarget => {
                let ci = self.control_inputs(&v.name)?;
                if ci.use_target != value {
                    ci.use_target = value;
                    self.apply_control();
                }
                Ok(())
            }
            _ => bail!("`{}` is not a Boolean input", v.name),
        }
    }

    /// Reads a Boolean.
    pub fn get_boolean(&mut self, vr: u32) -> Result<bool> {
        let v = self.var(vr)?.clone();
        match v.source {
            Source::Enable(i) => Ok(self.enables[i]),
            Source::ControlUseTarget => Ok(self.control.is_some_and(|c| c.use_target)),
            Source::Signal(i) if v.kind == Kind::Boolean => Ok(self.output(i)? != 0.0),
            _ => bail!("`{}` is not a Boolean", v.name),
        }
    }

    /// Gives the running controller the control inputs.
    fn apply_control(&mut self) {
        let (Some(ci), Some(r)) = (self.control, self.running.as_mut()) else {
            return;
        };
        if let Some(c) = r.stepper.controller_mut() {
            c.set_mode(ci.mode);
            c.set_target(ci.use_target.then_some(ci.target_m));
        }
        r.outputs = None;
    }

    fn control_inputs(&mut self, name: &str) -> Result<&mut ControlInputs> {
        self.control
            .as_mut()
            .ok_or_else(|| anyhow!("`{name}`: the scene has no [control]"))
    }

    /// Sets an Integer input (`control_mode`).
    pub fn set_integer(&mut self, vr: u32, value: i32) -> Result<()> {
        use crate::control::{Frame, Mode};
        let v = self.var(vr)?.clone();
        if v.source != Source::ControlMode {
            bail!("`{}` is not an Integer input", v.name);
        }
        let frame = self.control.map(|c| c.frame);
        let mode = match (value, frame) {
            (0, _) => Mode::Off,
            (1, Some(Frame::Vessel)) => Mode::Hold,
            (2, Some(Frame::World | Frame::SupplyDeck | Frame::SupplyHeave)) => Mode::Compensate,
            (1 | 2, f) => bail!(
                "control_mode {value}: the scene's control frame is {f:?} (hold is for the vessel frame, compensate for the world or the supply deck)"
            ),
            _ => bail!("control_mode {value}: 0 off, 1 hold, 2 compensate"),
        };
        let ci = self.control_inputs(&v.name)?;
        if ci.mode != mode {
            ci.mode = mode;
            self.apply_control();
        }
        Ok(())
    }

    /// Reads an Integer.
    pub fn get_integer(&self, vr: u32) -> Result<i32> {
        let v = self.var(vr)?;
        match (v.source, self.control) {
            (Source::ControlMode, Some(c)) => Ok(match c.mode {
                crate::control::Mode::Off => 0,
                crate::control::Mode::Hold => 1,
                crate::control::Mode::Compensate => 2,
            }),
            _ => bail!("`{}` is not an Integer", v.name),
        }
    }

    fn invalidate(&mut self) {
        if let Some(r) = self.running.as_mut() {
            r.outputs = None;
        }
    }

    /// The commands the twin applies from now on: the inputs, neutral where
    /// disabled, as a one-entry command log (the replay source of `cranetwin
    /// run --replay`: a controller of the scene still acts after it).
    fn held(&self) -> ReplayLog {
        let mut log = ReplayLog::new(self.names.clone());
        let u: Vec<f64> = self
            .commands
            .iter()
            .zip(&self.enables)
            .map(|(u, e)| if *e { *u } else { 0.0 })
            .collect();
        log.record(0, &u);
        log
    }

    /// Reads a Real: an input or parameter as set, an output of the current
    /// state with the current inputs (computed once per change).
    pub fn get_real(&mut self, vr: u32) -> Result<f64> {
        let v = self.var(vr)?.clone();
        match v.source {
            Source::Command(i) => Ok(self.commands[i]),
            Source::Parameter(i) => Ok(self.params[i]),
            Source::Enable(_) | Source::ControlUseTarget | Source::ControlMode => {
                bail!("`{}` is {:?}, not Real", v.name, v.kind)
            }
            Source::ControlTarget(k) => Ok(self.control.map_or(0.0, |c| c.target_m[k])),
            Source::Signal(_) if v.kind != Kind::Real => {
                bail!("`{}` is {:?}, not Real", v.name, v.kind)
            }
            Source::Signal(i) => self.output(i),
        }
    }

    /// Output `i` of the signal table at the current state with the current
    /// inputs (computed once per change).
    fn output(&mut self, i: usize) -> Result<f64> {
        let fresh = self.running.as_ref().is_some_and(|r| r.outputs.is_some());
        // the command log the preview needs is built once per change,
        // not for every output read
        let held = (!fresh).then(|| self.held());
        let r = self.running.as_mut().ok_or_else(|| {
            anyhow!("outputs exist after initialisation (fmi2ExitInitializationMode)")
        })?;
        if let Some(held) = held {
            let obs = r
                .stepper
                .preview(CommandSources {
                    replay: Some(&held),
                    ..CommandSources::default()
                })
                .map_err(|e| anyhow!("{e}"))?;
            r.outputs = Some(r.model.signals.iter().map(|s| obs.read(s.source)).collect());
        }
        Ok(r.outputs.as_ref().map_or(f64::NAN, |o| o[i]))
    }

    /// Advances from `t_s` by `h_s`, a whole number of mechanics steps, the
    /// inputs held.
    pub fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<()> {
        let held = self.held();
        let dt = self.dt_s;
        let r = self
            .running
            .as_mut()
            .ok_or_else(|| anyhow!("fmi2DoStep before initialisation"))?;
        let now = r.stepper.time_s();
        if !(t_s.is_finite() && (t_s - now).abs() <= 1e-9 * now.abs().max(1.0)) {
            bail!(
                "fmi2DoStep at t = {t_s} s, but the FMU is at t = {now} s (roll back with fmi2SetFMUstate)"
            );
        }
        let n = h_s / dt;
        if !(h_s.is_finite() && h_s > 0.0 && (n - n.round()).abs() <= 1e-6 && n.round() >= 1.0) {
            bail!("communication step {h_s} s is not a whole number of mechanics steps ({dt} s)");
        }
        let n = n.round() as u64;
        if n > 100_000_000 {
            bail!("communication step {h_s} s is too long (at most 1e8 mechanics steps)");
        }
        r.outputs = None;
        for _ in 0..n {
            let mut io = StepIo {
                sources: CommandSources {
                    replay: Some(&held),
                    ..CommandSources::default()
                },
                ..StepIo::default()
            };
            r.stepper.step(&mut io).map_err(|e| anyhow!("{e}"))?;
        }
        Ok(())
    }

    /// The state (`fmi2GetFMUstate`).
    pub fn save(&self) -> Result<SavedState> {
        let r = self
            .running
            .as_ref()
            .ok_or_else(|| anyhow!("a state exists after initialisation"))?;
        Ok(SavedState {
            snapshot: r.stepper.snapshot()?,
            commands: self.commands.clone(),
            enables: self.enables.clone(),
            control: self.control,
        })
    }

    /// Restores a state (`fmi2SetFMUstate`).
    pub fn restore(&mut self, s: &SavedState) -> Result<()> {
        let r = self
            .running
            .as_mut()
            .ok_or_else(|| anyhow!("a state is set after initialisation"))?;
        r.stepper.restore(&s.snapshot)?;
        r.outputs = None;
        self.commands.clone_from(&s.commands);
        self.enables.clone_from(&s.enables);
        self.control = s.control;
        self.parameters_fixed = true;
        Ok(())
    }

    /// Back to the state after instantiation (`fmi2Reset`).
    pub fn reset(&mut self) {
        self.running = None;
        self.parameters_fixed = false;
        self.params = self.tunables.iter().map(|t| t.start).collect();
        self.commands.iter_mut().for_each(|u| *u = 0.0);
        self.enables.iter_mut().for_each(|e| *e = true);
        self.control = self.control_start;
    }
}
