//! FMI 2.0 co-simulation export: the twin as a unit for FMI importers
//! (fmpy, OSP's libcosim, Simulink, TwinCAT, Dymola, OpenModelica).
//!
//! This module is the safe half: the variable table (inputs = valve commands
//! and enables, outputs = the signal table, parameters = tunable scene keys),
//! `modelDescription.xml` and the OSP description generated from it, the
//! [`Instance`] the C functions drive (the same [`Stepper`] as `cranetwin
//! run`: hydraulic task and mechanics in lockstep), and the packager. The C
//! ABI (`fmi2Instantiate`, `fmi2DoStep`, …) lives in the `cranetwin-fmu`
//! crate (`fmu/`), a thin layer that catches every panic. docs/fmu.md.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};

use crate::model::{Model, Plant};
use crate::sim::commands::{CommandSources, ReplayLog};
use crate::sim::crane::{StepIo, Stepper};

/// The shared library's name inside the FMU (`binaries/linux64/cranetwin_fmu.so`).
pub const MODEL_IDENTIFIER: &str = "cranetwin_fmu";
/// The scene's name inside `resources/`.
pub const SCENE_RESOURCE: &str = "scene.toml";

/// What a variable is to the importer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set by the importer before each step.
    Input,
    /// Read by the importer.
    Output,
    /// Set before initialisation (fixed afterwards).
    Parameter,
}

/// Where a variable's value lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// A drive's valve command (drive index).
    Command(usize),
    /// A drive's valve enable (drive index).
    Enable(usize),
    /// A signal-table column (index into `Model::signals`).
    Signal(usize),
    /// A tunable scene key (index into the instance's parameter list).
    Parameter(usize),
    /// The tool-point controller's mode: 0 off, 1 hold, 2 compensate.
    ControlMode,
    /// Hold the target inputs instead of the scene's path.
    ControlUseTarget,
    /// The controller's target, one axis, in the path's frame.
    ControlTarget(usize),
}

/// A variable's FMI type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// fmi2Real.
    Real,
    /// fmi2Integer (the controller's mode).
    Integer,
    /// fmi2Boolean (enables).
    Boolean,
}

/// One scalar variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The name (the signal table's column, `<drive>_u`, …).
    pub name: String,
    /// The value reference.
    pub vr: u32,
    /// Input, output or parameter.
    pub causality: Causality,
    /// Its FMI type.
    pub kind: Kind,
    /// Unit as the signal table writes it (`-`: none).
    pub unit: &'static str,
    /// What it is.
    pub description: String,
    /// Where it lives.
    pub source: Source,
}

/// A scene key an importer may tune: name, dotted scene key, unit, meaning.
#[derive(Debug, Clone, PartialEq)]
pub struct Tunable {
    /// The variable's name.
    pub name: String,
    /// The scene key it sets.
    pub key: String,
    /// Its unit.
    pub unit: &'static str,
    /// What it is.
    pub description: String,
    /// The scene's value.
    pub start: f64,
}

/// The tunable parameters of a model: supply pressure, payload and hook
/// mass, the hanging rope's length, each valve's flow coefficient.
pub fn tunables(model: &Model) -> Vec<Tunable> {
    let mut t = vec![Tunable {
        name: "supply_pressure_pa".into(),
        key: "hpu.supply_pressure_pa".into(),
        unit: "Pa",
        description: "supply pressure (ideal HPU) or the pump's compensator setting".into(),
        start: model.hpu.supply_pressure_pa,
    }];
    if let Plant::Crane(c) = &model.plant {
        if let Some(l) = &c.load {
            if let Some(p) = &l.payload {
                t.push(Tunable {
                    name: "payload_mass_kg".into(),
                    key: "payload.mass_kg".into(),
                    unit: "kg",
                    description: "payload mass".into(),
                    start: p.mass_kg,
                });
            }
            t.push(Tunable {
                name: "hook_mass_kg".into(),
                key: "winch.hook_mass_kg".into(),
                unit: "kg",
                description: "hook block mass".into(),
                start: l.hook_mass_kg,
            });
            if matches!(l.start, crate::model::LoadStart::Hanging) {
                t.push(Tunable {
                    name: "rope_length_m".into(),
                    key: "winch.rope_length_m".into(),
                    unit: "m",
                    description: "initial rope length, sheave to hook".into(),
                    start: l.winch.initial_rope_length_m,
                });
            }
        }
        for d in &c.drives {
            let a = &model.actuators[d.actuator];
            t.push(Tunable {
                name: format!("{}_kv_lpm_per_sqrt_bar", d.name),
                key: format!("actuators.{}.valve.kv_lpm_per_sqrt_bar", a.name),
                unit: "-",
                description: format!(
                    "{} valve flow coefficient [L/min/√bar] per metering edge",
                    d.name
                ),
                start: match &a.params {
                    crate::hydraulics::ActuatorParams::Cylinder(c) => c.valve.kv_lpm_per_sqrt_bar,
                    crate::hydraulics::ActuatorParams::Motor(m) => m.valve.kv_lpm_per_sqrt_bar,
                },
            });
        }
    }
    t
}

/// The variable table of a crane model: inputs (per drive its command and
/// enable), outputs (every signal-table column but `t`), parameters.
pub fn variables(model: &Model) -> Result<Vec<Variable>> {
    let Plant::Crane(c) = &model.plant else {
        bail!("an FMU needs a crane scene; this is a hydraulics bench");
    };
    let mut v = Vec::new();
    let mut vr = 0u32;
    let mut push = |v: &mut Vec<Variable>, mut x: Variable| {
        x.vr = vr;
        vr += 1;
        v.push(x);
    };
    for (i, d) in c.drives.iter().enumerate() {
        push(
            &mut v,
            Variable {
                name: format!("{}_command", d.name),
                vr: 0,
                causality: Causality::Input,
                kind: Kind::Real,
                unit: "-",
                description: format!(
                    "{} valve command in [-1, 1], held over each step (replaces the scene's program)",
                    d.name
                ),
                source: Source::Command(i),
            },
        );
        push(
            &mut v,
            Variable {
                name: format!("{}_enable", d.name),
                vr: 0,
                causality: Causality::Input,
                kind: Kind::Boolean,
                unit: "-",
                description: format!(
                    "{} valve enabled (false: neutral, the command is ignored)",
                    d.name
                ),
                source: Source::Enable(i),
            },
        );
    }
    if let Some(control) = &model.control {
        push(
            &mut v,
            Variable {
                name: "control_mode".into(),
                vr: 0,
                causality: Causality::Input,
                kind: Kind::Integer,
                unit: "-",
                description: format!(
                    "tool-point controller: 0 off, 1 hold (vessel frame), 2 compensate (world or supply deck); the frame is the scene's ({:?})",
                    control.frame
                ),
                source: Source::ControlMode,
            },
        );
        push(
            &mut v,
            Variable {
                name: "control_use_target".into(),
                vr: 0,
                causality: Causality::Input,
                kind: Kind::Boolean,
                unit: "-",
                description:
                    "true: the controller holds control_target_*_m instead of the scene's path"
                        .into(),
                source: Source::ControlUseTarget,
            },
        );
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            push(
                &mut v,
                Variable {
                    name: format!("control_target_{axis}_m"),
                    vr: 0,
                    causality: Causality::Input,
                    kind: Kind::Real,
                    unit: "m",
                    description: format!(
                        "controller target {axis} in the scene's control frame (with control_use_target)"
                    ),
                    source: Source::ControlTarget(k),
                },
            );
        }
    }
    for (i, s) in model.signals.iter().enumerate() {
        if s.name == "t" {
            continue;
        }
        push(
            &mut v,
            Variable {
                name: s.name.clone(),
                vr: 0,
                causality: Causality::Output,
                kind: Kind::Real,
                unit: s.unit,
                description: s.description.clone(),
                source: Source::Signal(i),
            },
        );
    }
    for (i, t) in tunables(model).into_iter().enumerate() {
        push(
            &mut v,
            Variable {
                name: t.name,
                vr: 0,
                causality: Causality::Parameter,
                kind: Kind::Real,
                unit: t.unit,
                description: t.description,
                source: Source::Parameter(i),
            },
        );
    }
    Ok(v)
}

/// The variable table as docs/fmu.md shows it (a test checks the file
/// against this for the default scene).
pub fn variable_table_markdown(model: &Model) -> Result<String> {
    let mut s =
        String::from("| name | causality | type | unit | description |\n|---|---|---|---|---|\n");
    for v in variables(model)? {
        let causality = match v.causality {
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Parameter => "parameter",
        };
        let _ = writeln!(
            s,
            "| `{}` | {causality} | {} | {} | {} |",
            v.name,
            match v.kind {
                Kind::Real => "Real",
                Kind::Integer => "Integer",
                Kind::Boolean => "Boolean",
            },
            v.unit,
            v.description.replace('|', "\\|")
        );
    }
    Ok(s)
}

/// A stable GUID of a scene's FMU: the scene text and the format, hashed.
pub fn guid(scene_text: &str) -> String {
    let a = crate::output::fnv1a(scene_text.as_bytes(), crate::output::FNV_OFFSET);
    let b = crate::output::fnv1a(
        format!("cranetwin {} fmi2", env!("CARGO_PKG_VERSION")).as_bytes(),
        a,
    );
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// SI base-unit exponents and factor of the units the signal table uses
/// (kg, m, s, rad; factor to SI).
fn base_unit(unit: &str) -> Option<(&'static str, f64)> {
    Some(match unit {
        "s" => (r#"s="1""#, 1.0),
        "m" => (r#"m="1""#, 1.0),
        "m/s" => (r#"m="1" s="-1""#, 1.0),
        "m/s2" => (r#"m="1" s="-2""#, 1.0),
        "rad" => (r#"rad="1""#, 1.0),
        "rad/s" => (r#"rad="1" s="-1""#, 1.0),
        "deg" => (r#"rad="1""#, std::f64::consts::PI / 180.0),
        "deg/s" => (r#"rad="1" s="-1""#, std::f64::consts::PI / 180.0),
        "Pa" => (r#"kg="1" m="-1" s="-2""#, 1.0),
        "N" => (r#"kg="1" m="1" s="-2""#, 1.0),
        "N·m" | "N m" | "Nm" => (r#"kg="1" m="2" s="-2""#, 1.0),
        "m3/s" => (r#"m="3" s="-1""#, 1.0),
        "m3" => (r#"m="3""#, 1.0),
        "W" => (r#"kg="1" m="2" s="-3""#, 1.0),
        "kg" => (r#"kg="1""#, 1.0),
        _ => return None,
    })
}

/// The scene's controller mode as the `control_mode` input's number.
fn mode_number(model: &Model) -> i32 {
    match model.control.as_ref().map(|c| c.mode) {
        None | Some(crate::control::Mode::Off) => 0,
        Some(crate::control::Mode::Hold) => 1,
        Some(crate::control::Mode::Compensate) => 2,
    }
}

/// XML text with `& < > " '` escaped and control characters dropped.
fn xml(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out
}

fn real_text(v: f64) -> String {
    let mut s = String::new();
    crate::sim::signals::write_number(&mut s, v);
    s
}

/// `modelDescription.xml` of a model compiled from `scene_text`.
pub fn model_description(model: &Model, scene_text: &str) -> Result<String> {
    let vars = variables(model)?;
    let tun = tunables(model);
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" author="cranetwin" version="{}" generationTool="cranetwin {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        xml(&model.name),
        guid(scene_text),
        xml(model.description.trim()),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#
    );
    let mut units: Vec<&str> = vars
        .iter()
        .map(|v| v.unit)
        .filter(|u| base_unit(u).is_some())
        .collect();
    units.sort_unstable();
    units.dedup();
    if !units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in &units {
            if let Some((exp, factor)) = base_unit(u) {
                let f = if factor == 1.0 {
                    String::new()
                } else {
                    format!(r#" factor="{}""#, real_text(factor))
                };
                let _ = writeln!(
                    x,
                    r#"    <Unit name="{}"><BaseUnit {exp}{f}/></Unit>"#,
                    xml(u)
                );
            }
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0" stopTime="{}" stepSize="{}"/>"#,
        real_text(model.duration_s),
        real_text(model.solver.mechanics_step_s)
    );
    let _ = writeln!(x, "  <ModelVariables>");
    let mut outputs = Vec::new();
    for (k, v) in vars.iter().enumerate() {
        let (causality, variability, extra) = match v.causality {
            Causality::Input => ("input", "continuous", ""),
            Causality::Output => ("output", "continuous", r#" initial="calculated""#),
            Causality::Parameter => ("parameter", "fixed", r#" initial="exact""#),
        };
        let (variability, extra) = if v.kind != Kind::Real && v.causality == Causality::Input {
            ("discrete", extra)
        } else {
            (variability, extra)
        };
        let _ = writeln!(x, r#"    <!-- index {} -->"#, k + 1);
        let _ = write!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{}" causality="{causality}" variability="{variability}"{extra} description="{}">"#,
            xml(&v.name),
            v.vr,
            xml(&v.description)
        );
        let unit = base_unit(v.unit)
            .map(|_| format!(r#" unit="{}""#, xml(v.unit)))
            .unwrap_or_default();
        match v.source {
            Source::Enable(_) => {
                let _ = write!(x, r#"<Boolean start="true"/>"#);
            }
            Source::ControlUseTarget => {
                let _ = write!(x, r#"<Boolean start="false"/>"#);
            }
            Source::ControlMode => {
                let _ = write!(x, r#"<Integer start="{}"/>"#, mode_number(model));
            }
            Source::Command(_) | Source::ControlTarget(_) => {
                let _ = write!(x, r#"<Real start="0"{unit}/>"#);
            }
            Source::Parameter(i) => {
                let _ = write!(x, r#"<Real start="{}"{unit}/>"#, real_text(tun[i].start));
            }
            Source::Signal(_) => {
                let _ = write!(x, r#"<Real{unit}/>"#);
            }
        }
        let _ = writeln!(x, "</ScalarVariable>");
        if v.causality == Causality::Output {
            outputs.push(k + 1);
        }
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let _ = writeln!(x, "    <Outputs>");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
    }
    let _ = writeln!(x, "    </Outputs>");
    let _ = writeln!(x, "    <InitialUnknowns>");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
    }
    let _ = writeln!(x, "    </InitialUnknowns>");
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    Ok(x)
}

/// `OspModelDescription.xml`: OSP's variable groups (the valve commands as
/// one group, the tool point and hook positions as linear positions, the
/// rope's tension as a force).
pub fn osp_model_description(model: &Model) -> Result<String> {
    let vars = variables(model)?;
    let has = |n: &str| vars.iter().any(|v| v.name == n);
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="utf-8"?>"#);
    let _ = writeln!(
        x,
        r#"<OspModelDescription xmlns="https://open-simulation-platform.com/OspModelDescription/1.0.0" version="1.0">"#
    );
    let _ = writeln!(x, "  <UnitDefinitions>");
    let _ = writeln!(x, r#"    <Unit name="m"><BaseUnit m="1"/></Unit>"#);
    let _ = writeln!(
        x,
        r#"    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>"#
    );
    let _ = writeln!(x, "  </UnitDefinitions>");
    let _ = writeln!(x, "  <VariableGroups>");
    let group = |x: &mut String, kind: &str, name: &str, vars: &[&str], unit: &str| {
        let _ = writeln!(x, r#"    <{kind} name="{name}">"#);
        for v in vars {
            let _ = writeln!(x, r#"      <Variable ref="{v}" unit="{unit}"/>"#);
        }
        let _ = writeln!(x, "    </{kind}>");
    };
    if has("tool_x_m") {
        let _ = writeln!(x, r#"    <LinearMechanicalPort name="tool_point">"#);
        group(
            &mut x,
            "Position",
            "tool_point_position",
            &["tool_x_m", "tool_y_m", "tool_z_m"],
            "m",
        );
        let _ = writeln!(x, "    </LinearMechanicalPort>");
    }
    if has("hook_x_m") {
        group(
            &mut x,
            "Position",
            "hook_position",
            &["hook_x_m", "hook_y_m", "hook_z_m"],
            "m",
        );
    }
    if has("rope_tension_n") {
        group(&mut x, "Force", "rope_tension", &["rope_tension_n"], "N");
    }
    let _ = writeln!(x, r#"    <Generic name="valve_commands">"#);
    for v in vars
        .iter()
        .filter(|v| matches!(v.source, Source::Command(_)))
    {
        let _ = writeln!(x, r#"      <Variable ref="{}"/>"#, xml(&v.name));
    }
    let _ = writeln!(x, "    </Generic>");
    let _ = writeln!(x, "  </VariableGroups>");
    let _ = writeln!(x, "</OspModelDescription>");
    Ok(x)
}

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
                if self
                    .running
                    .as_ref()
                    .is_some_and(|r| r.stepper.step_index() > 0)
                {
                    bail!(
                        "`{}` is a parameter: it cannot change once the twin has stepped",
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
    pub fn get_boolean(&self, vr: u32) -> Result<bool> {
        let v = self.var(vr)?;
        match v.source {
            Source::Enable(i) => Ok(self.enables[i]),
            Source::ControlUseTarget => Ok(self.control.is_some_and(|c| c.use_target)),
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
            Source::Signal(i) => {
                let held = self.held();
                let r = self.running.as_mut().ok_or_else(|| {
                    anyhow!("outputs exist after initialisation (fmi2ExitInitializationMode)")
                })?;
                if r.outputs.is_none() {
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
        }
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
        Ok(())
    }

    /// Back to the state after instantiation (`fmi2Reset`).
    pub fn reset(&mut self) {
        self.running = None;
        self.params = self.tunables.iter().map(|t| t.start).collect();
        self.commands.iter_mut().for_each(|u| *u = 0.0);
        self.enables.iter_mut().for_each(|e| *e = true);
        self.control = self.control_start;
    }
}

/// Where the FMU's shared library is: `CRANETWIN_FMU_LIB`, else beside the
/// running executable (`target/release/libcranetwin_fmu.so` next to
/// `target/release/cranetwin`).
pub fn library_path() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("CRANETWIN_FMU_LIB") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().context("cannot find the running executable")?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    for d in [dir, dir.parent().unwrap_or(dir)] {
        let p = d.join(format!("lib{MODEL_IDENTIFIER}.so"));
        if p.is_file() {
            return Ok(p);
        }
    }
    bail!(
        "the FMU library lib{MODEL_IDENTIFIER}.so is not beside {}: build it with `cargo build --release -p cranetwin-fmu` (or set CRANETWIN_FMU_LIB)",
        exe.display()
    )
}

/// `cranetwin fmu SCENE -o FILE.fmu`: packages the scene with the library;
/// writes `STEM_OspModelDescription.xml` beside it. Returns the files written.
pub fn package(scene: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    let text = crate::output::read_text_limited(scene, crate::scene::MAX_SCENE_BYTES)?;
    let model = crate::scene::load_str(&text, scene)?;
    if out.extension().is_none_or(|e| e != "fmu") {
        bail!("{}: an FMU file ends in .fmu", out.display());
    }
    crate::output::probe_writable(out)?;
    let lib = library_path()?;
    let lib_bytes =
        std::fs::read(&lib).with_context(|| format!("cannot read {}", lib.display()))?;
    let description = model_description(&model, &text)?;
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    // fixed times and permissions: the same scene and library give the same bytes
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let mut add = |name: &str, bytes: &[u8], mode: u32| -> Result<()> {
        use std::io::Write;
        zip.start_file(name, opts.unix_permissions(mode))
            .with_context(|| format!("zip {name}"))?;
        zip.write_all(bytes)
            .with_context(|| format!("zip {name}"))?;
        Ok(())
    };
    add("modelDescription.xml", description.as_bytes(), 0o644)?;
    add(
        &format!("binaries/linux64/{MODEL_IDENTIFIER}.so"),
        &lib_bytes,
        0o755,
    )?;
    add(
        &format!("resources/{SCENE_RESOURCE}"),
        text.as_bytes(),
        0o644,
    )?;
    add(
        "documentation/index.html",
        format!(
            "<html><body><h1>{}</h1><p>{}</p><p>cranetwin {} FMI 2.0 co-simulation unit; see docs/fmu.md of the cranetwin repository.</p></body></html>\n",
            xml(&model.name),
            xml(model.description.trim()),
            env!("CARGO_PKG_VERSION")
        )
        .as_bytes(),
        0o644,
    )?;
    let bytes = zip.finish().context("zip")?.into_inner();
    crate::output::write_atomic(out, &bytes)?;
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("crane");
    let osp = out.with_file_name(format!("{stem}_OspModelDescription.xml"));
    crate::output::write_atomic(&osp, osp_model_description(&model)?.as_bytes())?;
    Ok(vec![out.to_path_buf(), osp])
}
