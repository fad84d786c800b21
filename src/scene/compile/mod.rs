//! Scene → model: applies the documented defaults, checks every value and
//! reports each problem at its place in the file. The only builder of a Model.

use super::{Diagnostic, Locator, Seg};
use crate::command::{CommandProgram, ValveCommand};
use crate::hydraulics::{
    ActuatorParams, CylinderParams, EndStopParams, FrictionParams, HpuParams, Integrator,
    MotorParams, PortLimits, PumpParams, ValveParams,
};
use crate::key_path;
use crate::mechanics::geometry;
use crate::model::FollowTarget;
use crate::model::signals;
use crate::model::{
    ActuatorModel, BenchModel, BodyModel, BrakeModel, CRANE_DRIVES, CameraKind, CameraModel,
    CraneModel, DeckModel, DriveModel, LoadModel, LoadStart, Mechanism, Model, Pair, PayloadModel,
    Plant, RenderModel, RopeModel, SolverModel, WinchModel,
};
use crate::scene::schema::{
    ActuatorKindSpec, ActuatorSpec, BodySpec, BrakeSpec, CommandSpec, CraneSpec, IntegratorSpec,
    PairSpec, ProgramSpec, SceneFile,
};
use crate::scene::schema::{
    CameraKindSpec, FollowTargetSpec, HpuModelSpec, LoadStartSpec, SeaKindSpec,
};

/// The most hydraulic steps per mechanics step.
pub const MAX_SUBSTEPS: u32 = 1000;

/// The most points a command table may have.
pub const MAX_TABLE_POINTS: usize = 100_000;

/// Collects diagnostics while reading values.
struct Checker<'l, 'a> {
    loc: &'l Locator<'a>,
    diags: Vec<Diagnostic>,
    /// The scene file's folder: files a scene names are relative to it.
    base_dir: &'l std::path::Path,
}

mod actuators;
mod bounds;
mod control;
mod plant;
mod world;

use actuators::{actuator, crane_role};
pub use bounds::{BOUNDS, bounds_of};
use control::control;
use plant::{crane, load, pump};
pub use world::default_cameras;
use world::{render, sea, supply_vessel};

impl Checker<'_, '_> {
    fn error(&mut self, path: Vec<Seg>, message: impl Into<String>) {
        self.diags.push(self.loc.diagnostic(&path, message));
    }

    /// Checks `v` with `ok` and the key's bounds. A value that fails is
    /// reported and replaced by a safe stand-in (the default when it is valid,
    /// else the lowest bound), so nothing is ever built from an invalid value.
    fn checked(
        &mut self,
        path: Vec<Seg>,
        v: f64,
        default: f64,
        ok: fn(f64) -> bool,
        what: &str,
    ) -> f64 {
        let bounds = bounds_of(&path);
        let in_bounds = |x: f64| bounds.is_none_or(|(lo, hi, _)| (lo..=hi).contains(&x));
        let stand_in = if ok(default) && in_bounds(default) {
            default
        } else {
            bounds.map_or(1.0, |(lo, hi, _)| if ok(lo) { lo } else { hi })
        };
        if !ok(v) {
            self.error(
                path,
                format!("must be {what}, got {}", crate::output::number(v)),
            );
            return stand_in;
        }
        if let Some((lo, hi, why)) = bounds
            && !(lo..=hi).contains(&v)
        {
            self.error(
                path,
                format!("{} is out of range: {why}", crate::output::number(v)),
            );
            return stand_in;
        }
        v
    }

    /// A finite value > 0 within the key's bounds.
    fn positive(&mut self, path: Vec<Seg>, value: Option<f64>, default: f64) -> f64 {
        let v = value.unwrap_or(default);
        self.checked(
            path,
            v,
            default,
            |v| v.is_finite() && v > 0.0,
            "a finite number > 0",
        )
    }

    /// A finite value ≥ 0 within the key's bounds.
    fn non_negative(&mut self, path: Vec<Seg>, value: Option<f64>, default: f64) -> f64 {
        let v = value.unwrap_or(default);
        self.checked(
            path,
            v,
            default,
            |v| v.is_finite() && v >= 0.0,
            "a finite number ≥ 0",
        )
    }

    /// A finite value within the key's bounds.
    fn finite(&mut self, path: Vec<Seg>, value: Option<f64>, default: f64) -> f64 {
        let v = value.unwrap_or(default);
        self.checked(path, v, default, f64::is_finite, "a finite number")
    }

    /// A required value.
    fn required(&mut self, path: Vec<Seg>, value: Option<f64>, what: &str) -> Option<f64> {
        if value.is_none() {
            self.error(path, format!("missing: {what}"));
        }
        value
    }

    /// A valve command in [−1, 1] (0 stands in for an invalid one).
    fn command_value(&mut self, path: Vec<Seg>, value: f64) -> f64 {
        if !(value.is_finite() && (-1.0..=1.0).contains(&value)) {
            self.error(
                path,
                format!(
                    "valve command must be a finite number in [-1, 1], got {}",
                    crate::output::number(value)
                ),
            );
            return 0.0;
        }
        value
    }

    /// `b / a` must be a whole number ≥ 1; returns it.
    fn ratio(&mut self, path: Vec<Seg>, big: f64, small: f64, what: &str) -> u64 {
        if !(big.is_finite() && small.is_finite() && big > 0.0 && small > 0.0) {
            return 1;
        }
        let r = big / small;
        let n = r.round();
        if n < 1.0 || (r - n).abs() > 1e-9 * n {
            self.error(
                path,
                format!("{what} ({big} s / {small} s = {r}) must be a whole number ≥ 1"),
            );
            return 1;
        }
        n as u64
    }
}

/// Compiles a parsed scene; every problem found is returned, in file order.
pub fn compile(
    file: &SceneFile,
    loc: &Locator<'_>,
    base_dir: &std::path::Path,
) -> Result<Model, Vec<Diagnostic>> {
    let mut c = Checker {
        loc,
        diags: Vec::new(),
        base_dir,
    };

    let duration_s = c.positive(
        key_path!["scene", "duration_s"],
        Some(file.scene.duration_s),
        0.0,
    );

    // solver
    let s = &file.solver;
    let hydraulic_step_s = c.positive(
        key_path!["solver", "hydraulic_step_s"],
        s.hydraulic_step_s,
        1.0e-4,
    );
    let mechanics_step_s = c.positive(
        key_path!["solver", "mechanics_step_s"],
        s.mechanics_step_s,
        1.0e-3,
    );
    let output_interval_s = c.positive(
        key_path!["solver", "output_interval_s"],
        s.output_interval_s,
        0.01,
    );
    let substeps = c.ratio(
        key_path!["solver", "mechanics_step_s"],
        mechanics_step_s,
        hydraulic_step_s,
        "mechanics step / hydraulic step",
    );
    let hydraulic_steps_per_output = c.ratio(
        key_path!["solver", "output_interval_s"],
        output_interval_s,
        hydraulic_step_s,
        "output interval / hydraulic step",
    );
    let mechanics_steps_per_output = if file.crane.is_some() {
        c.ratio(
            key_path!["solver", "output_interval_s"],
            output_interval_s,
            mechanics_step_s,
            "output interval / mechanics step",
        )
    } else {
        1
    };
    let substeps = u32::try_from(substeps).unwrap_or_else(|_| {
        c.error(
            key_path!["solver", "mechanics_step_s"],
            "too many hydraulic steps per mechanics step",
        );
        1
    });
    let integrator = match s.integrator {
        Some(IntegratorSpec::Euler) => Integrator::Euler,
        Some(IntegratorSpec::Rk4) | None => Integrator::Rk4,
    };
    if substeps > MAX_SUBSTEPS {
        c.error(
            key_path!["solver", "hydraulic_step_s"],
            format!(
                "{substeps} hydraulic steps per mechanics step; at most {MAX_SUBSTEPS} (a finer hydraulic step than the error budget needs only costs time)"
            ),
        );
    }
    if file.scene.name.trim().is_empty() {
        c.error(key_path!["scene", "name"], "the scene needs a name");
    }
    if file.crane.is_some() && mechanics_step_s > crate::model::MECHANICS_STEP_WARN_S {
        tracing::warn!(
            "mechanics step {} ms is above 2 ms: the coupled crane is within ~1 mm of stroke of the converged solution up to 5 ms, ~3 mm at 10 ms, and diverges at about 25 ms",
            mechanics_step_s * 1e3
        );
    }

    // hpu
    let mut hpu = HpuParams {
        supply_pressure_pa: c.positive(
            key_path!["hpu", "supply_pressure_pa"],
            file.hpu.supply_pressure_pa,
            HpuParams::default().supply_pressure_pa,
        ),
        tank_pressure_pa: c.non_negative(
            key_path!["hpu", "tank_pressure_pa"],
            file.hpu.tank_pressure_pa,
            HpuParams::default().tank_pressure_pa,
        ),
        pump: None,
    };
    hpu.pump = pump(&mut c, file, hpu.supply_pressure_pa);
    if hpu.tank_pressure_pa >= hpu.supply_pressure_pa {
        c.error(
            key_path!["hpu", "tank_pressure_pa"],
            format!(
                "tank pressure {} Pa must be below supply pressure {} Pa",
                crate::output::number(hpu.tank_pressure_pa),
                crate::output::number(hpu.supply_pressure_pa)
            ),
        );
    }

    // actuators
    if file.actuators.is_empty() && file.crane.is_none() {
        c.error(
            key_path!["actuators"],
            "a scene needs at least one [actuators.NAME] table",
        );
    }
    let mut actuators = Vec::with_capacity(file.actuators.len());
    if file.crane.is_some() {
        for name in file.actuators.keys() {
            if !CRANE_DRIVES.iter().any(|r| r.name == name.as_str()) {
                let names: Vec<String> = CRANE_DRIVES
                    .iter()
                    .map(|r| format!("`{}`", r.name))
                    .collect();
                c.error(
                    key_path!["actuators", name.as_str()],
                    format!(
                        "a crane scene's actuators are {}, not `{name}`",
                        names.join(", ")
                    ),
                );
            }
        }
        let absent = ActuatorSpec::default();
        if file.winch.is_none() && file.actuators.contains_key("winch") {
            c.error(
                key_path!["actuators", "winch"],
                "the `winch` actuator needs a [winch] table (drum, rope and hook)",
            );
        }
        for role in CRANE_DRIVES
            .iter()
            .filter(|r| !r.optional || file.winch.is_some())
        {
            let name = role.name;
            let spec = file.actuators.get(name).unwrap_or(&absent);
            if let Some(a) = actuator(&mut c, name, spec, crane_role(name), hpu.supply_pressure_pa)
            {
                actuators.push(a);
            }
        }
    }
    for (name, spec) in file.actuators.iter().filter(|_| file.crane.is_none()) {
        if !valid_name(name) {
            c.error(
                key_path!["actuators", name.as_str()],
                format!("actuator name `{name}` must be lower-case letters, digits and `_`, starting with a letter"),
            );
        }
        if let Some(a) = actuator(&mut c, name, spec, None, hpu.supply_pressure_pa) {
            actuators.push(a);
        }
    }

    // a relief opens above the tank pressure (it relieves to tank)
    for a in &actuators {
        if let Some(l) = a.params.limits()
            && l.relief_pressure_pa <= hpu.tank_pressure_pa
        {
            c.error(
                key_path!["actuators", a.name.as_str(), "relief", "relief_pressure_pa"],
                format!(
                    "{} Pa is not above the tank pressure ({} Pa): a relief valve relieves to tank, so it could never close",
                    crate::output::number(l.relief_pressure_pa),
                    crate::output::number(hpu.tank_pressure_pa)
                ),
            );
        }
    }

    // plant
    let plant = match (&file.bench, &file.crane) {
        (Some(_), Some(_)) => {
            c.error(
                key_path!["crane"],
                "a scene has either [bench] or [crane], not both",
            );
            None
        }
        (None, None) => {
            c.error(
                key_path!["scene"],
                "a scene needs a [bench] or a [crane] table",
            );
            None
        }
        (Some(b), None) => {
            let index = actuators.iter().position(|a| a.name == b.actuator);
            match index {
                None => {
                    c.error(
                        key_path!["bench", "actuator"],
                        format!("no actuator named `{}` in [actuators]", b.actuator),
                    );
                    None
                }
                Some(i) => {
                    if !matches!(actuators[i].params, ActuatorParams::Cylinder(_)) {
                        c.error(
                            key_path!["bench", "actuator"],
                            "the bench drives a cylinder, not a motor",
                        );
                    }
                    if actuators.len() > 1 {
                        c.error(
                            key_path!["actuators"],
                            "a bench scene has exactly one actuator",
                        );
                    }
                    Some(Plant::Bench(BenchModel {
                        actuator: i,
                        mass_kg: c.positive(key_path!["bench", "mass_kg"], Some(b.mass_kg), 0.0),
                        load_force_n: c.finite(
                            key_path!["bench", "load_force_n"],
                            Some(b.load_force_n),
                            0.0,
                        ),
                        initial_stroke_m: {
                            let x = c.non_negative(
                                key_path!["bench", "initial_stroke_m"],
                                b.initial_stroke_m,
                                0.0,
                            );
                            if let ActuatorParams::Cylinder(cyl) = &actuators[i].params
                                && x > cyl.stroke_m
                            {
                                c.error(
                                    key_path!["bench", "initial_stroke_m"],
                                    format!(
                                        "{x} m is beyond the cylinder's stroke of {} m",
                                        cyl.stroke_m
                                    ),
                                );
                            }
                            x
                        },
                        initial_velocity_m_s: c.finite(
                            key_path!["bench", "initial_velocity_m_s"],
                            b.initial_velocity_m_s,
                            0.0,
                        ),
                    }))
                }
            }
        }
        (None, Some(spec)) => crane(&mut c, spec, &actuators).map(|m| Plant::Crane(Box::new(m))),
    };

    let render = render(&mut c, file);
    let mut sea = sea(&mut c, file);
    let hoist = load(&mut c, file);
    let control = control(&mut c, file, sea.ramp_s);
    let supply = supply_vessel(&mut c, file);
    let mut plant = plant;
    if let Some(Plant::Crane(crane)) = plant.as_mut() {
        crane.load = hoist;
        if let Some((deck, response, placement)) = supply {
            crane.supply_deck = Some(deck);
            sea = sea.with_supply(response, placement);
        }
        crane.structures = Some(std::sync::Arc::new(crate::assets::structures(
            crane.supply_deck.as_ref(),
        )));
    } else if file.winch.is_some() || file.supply_vessel.is_some() {
        c.error(
            key_path!["scene"],
            "[winch] and [supply_vessel] need a crane scene",
        );
    }

    c.diags.sort_by_key(|d| (d.line, d.column));
    match plant {
        Some(plant) if c.diags.is_empty() => Ok(Model {
            signals: {
                let columns = |a: &ActuatorModel, kind| signals::DriveColumns {
                    name: a.name.clone(),
                    kind,
                    brake: a.brake.is_some(),
                    stroke_m: match &a.params {
                        ActuatorParams::Cylinder(c) => Some(c.stroke_m),
                        ActuatorParams::Motor(_) => None,
                    },
                    relief: a.params.limits().is_some(),
                };
                match &plant {
                    Plant::Bench(b) => signals::bench_table(&columns(
                        &actuators[b.actuator],
                        signals::DriveKind::Cylinder,
                    )),
                    Plant::Crane(crane) => signals::crane_table(
                        &crane
                            .drives
                            .iter()
                            .map(|d| {
                                columns(
                                    &actuators[d.actuator],
                                    match d.mechanism {
                                        Mechanism::Cylinders(_) => signals::DriveKind::Cylinder,
                                        Mechanism::Slew => signals::DriveKind::Slew,
                                        Mechanism::Winch => signals::DriveKind::Winch,
                                    },
                                )
                            })
                            .collect::<Vec<_>>(),
                        signals::TableExtras {
                            pump: hpu.pump.is_some(),
                            load: crane.load.is_some(),
                            control: control.is_some(),
                            supply_vessel: crane.supply_deck.is_some(),
                        },
                    ),
                }
            },
            name: file.scene.name.clone(),
            description: file.scene.description.clone(),
            duration_s,
            solver: SolverModel {
                hydraulic_step_s,
                mechanics_step_s,
                output_interval_s,
                substeps,
                hydraulic_steps_per_output,
                mechanics_steps_per_output,
                integrator,
            },
            hpu,
            actuators,
            plant,
            render,
            sea,
            control,
        }),
        _ => Err(c.diags),
    }
}

fn valid_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|ch| ch.is_ascii_lowercase())
        && chars.all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_')
}
