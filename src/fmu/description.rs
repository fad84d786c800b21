//! What the FMU declares: the variable table and the tunable parameters,
//! `modelDescription.xml`, the OSP description and the GUID.
#[allow(clippy::wildcard_imports)]
use super::*;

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
                    // not `rope_length_m`: that is the output (the length now)
                    name: "initial_rope_length_m".into(),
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
                kind: if s.flag { Kind::Boolean } else { Kind::Real },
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
    // FMI 2.0 §2.2.7: every name unique (importers refuse the model otherwise)
    let mut names: Vec<&str> = v.iter().map(|x| x.name.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        bail!(
            "two FMU variables are named `{}` (an output and a parameter?): rename one",
            w[0]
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
        "N·m" | "N.m" | "N m" | "Nm" => (r#"kg="1" m="2" s="-2""#, 1.0),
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
pub(super) fn xml(s: &str) -> String {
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
        // FMI 2.0 §2.2.7: a Boolean or Integer is never continuous
        let (variability, extra) = if v.kind != Kind::Real && v.causality != Causality::Parameter {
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
            // a valve command outside [-1, 1] is refused: said in the bounds
            Source::Command(_) => {
                let _ = write!(x, r#"<Real start="0" min="-1" max="1"{unit}/>"#);
            }
            Source::ControlTarget(_) => {
                let _ = write!(x, r#"<Real start="0"{unit}/>"#);
            }
            Source::Parameter(i) => {
                let _ = write!(x, r#"<Real start="{}"{unit}/>"#, real_text(tun[i].start));
            }
            Source::Signal(_) if v.kind == Kind::Boolean => {
                let _ = write!(x, r#"<Boolean/>"#);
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

/// `OspModelDescription.xml`: OSP-IS variable groups, in the schema's order
/// (Generic, Force, …, LinearDisplacement, …): the valve commands as one
/// generic group, the rope's tension as a force, the tool point's and the
/// hook's positions as linear displacements. No mechanical port: an OSP-IS
/// port pairs a force with a velocity at one point, and the FMU has no such
/// pair (its tool point is driven by the valves, not by a force).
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
    let _ = writeln!(x, r#"    <Generic name="valve_commands">"#);
    for v in vars
        .iter()
        .filter(|v| matches!(v.source, Source::Command(_)))
    {
        let _ = writeln!(x, r#"      <Variable ref="{}"/>"#, xml(&v.name));
    }
    let _ = writeln!(x, "    </Generic>");
    if has("rope_tension_n") {
        group(&mut x, "Force", "rope_tension", &["rope_tension_n"], "N");
    }
    if has("tool_x_m") {
        group(
            &mut x,
            "LinearDisplacement",
            "tool_point_position",
            &["tool_x_m", "tool_y_m", "tool_z_m"],
            "m",
        );
    }
    if has("hook_x_m") {
        group(
            &mut x,
            "LinearDisplacement",
            "hook_position",
            &["hook_x_m", "hook_y_m", "hook_z_m"],
            "m",
        );
    }
    let _ = writeln!(x, "  </VariableGroups>");
    let _ = writeln!(x, "</OspModelDescription>");
    Ok(x)
}
