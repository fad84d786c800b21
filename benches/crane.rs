//! Real-time factor of crane scenes headless, and where the time goes:
//! mechanics (the reduced chain and the hoist), the sea,
//! hydraulics (the units' substeps) and the lockstep
//! exchange, for the default scene (with its sea) and a Test #2 scene; then
//! whether long runs keep their speed and whether runs side by side do.
//!
//! `cargo bench --bench crane` (`CRANETWIN_BENCH_ONLY=contacts`: the
//! contacts' cost alone); `CRANETWIN_BENCH_LONG=1` makes the long run
//! 3600 s instead of 600 s. The long run is timed in 60 s slices, each beside
//! a fresh run's first 60 s, so a drifting machine speed cancels.

#[path = "../tests/support/rapier_crane.rs"]
mod rapier_crane;

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use cranetwin::hydraulics::task::{
    HydraulicLink, MAX_UNITS, Placement, TaskConfig, TaskUnit, UnitInput, UnitOutput, advance_units,
};
use cranetwin::mechanics::{BaseMotion, Mechanics, still_vessel_pose};
use cranetwin::model::{Mechanism, Model, Plant};
use cranetwin::sim::RunOptions;
use cranetwin::sim::crane::{StepIo, Stepper};

fn load(scene: &str) -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(scene);
    match cranetwin::scene::load(&path) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

fn per_step_us(wall_s: f64, steps: u64) -> f64 {
    wall_s / steps as f64 * 1e6
}

/// Seconds `stepper` takes for `steps` steps of its scene's commands.
fn steps_s(stepper: &mut Stepper, steps: u64) -> f64 {
    let t0 = Instant::now();
    for _ in 0..steps {
        stepper.step(&mut StepIo::default()).expect("steps");
    }
    t0.elapsed().as_secs_f64()
}

/// The product path: `sim::run` with signals recorded (in memory).
fn full_run_s(model: &Model, sim_s: f64) -> f64 {
    let t0 = Instant::now();
    let mut progress = |_f: f64| {};
    let mut options = RunOptions {
        duration_s: sim_s,
        progress: &mut progress,
        frames: None,
        external: None,
        replay: None,
        state: Default::default(),
        interrupt: None,
        sink: None,
        stream_only: true,
        placement: None,
    };
    cranetwin::sim::run(model, &mut options)
        .map_err(|(_, e)| e)
        .expect("runs");
    t0.elapsed().as_secs_f64()
}

/// The long version of tests/sea.rs's JONSWAP check, through the run's own
/// path: 3 h of the default crane vessel (its capytaine table) in the sea of
/// the default scene's kind (Hs 2 m, Tp 8 s, 120°, long-crested, 128
/// components), sampled at every 1 ms mechanics step by the `SeaSampler`;
/// each DOF's standard deviation against `√∫|X|²·S dω` from the same table
/// and spectrum. Prints the ratios and the sampler's cost per step.
fn sea_statistics() {
    use cranetwin::sea::{
        DOF_NAMES, HullResponse, JONSWAP_BAND, JonswapParams, RaoTable, SeaModel, WaveField,
        jonswap_shape,
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/rao/crane_vessel.4");
    let table = RaoTable::read(&path, 1.0).expect("table");
    let (hs, tp, beta) = (2.0, 8.0, 120f64.to_radians());
    let field = WaveField::jonswap(&JonswapParams {
        hs_m: hs,
        tp_s: tp,
        gamma: 3.3,
        direction_rad: beta,
        spreading_s: 0.0,
        components: 128,
        seed: 3,
    });
    let sea = SeaModel::new(field, HullResponse::Table(Arc::new(table.clone())), 0.0);
    let dt = 1e-3;
    let steps = (3.0 * 3600.0 / dt) as u64;
    let mut sampler = sea.sampler(dt);
    let mut sum2 = [0.0; 6];
    let t0 = Instant::now();
    for k in 0..steps {
        let d = sampler.at(&sea, k).vessel[0].dofs();
        for (s, v) in sum2.iter_mut().zip(d) {
            *s += v * v;
        }
    }
    let per_step_ns = t0.elapsed().as_secs_f64() / steps as f64 * 1e9;
    let wp = std::f64::consts::TAU / tp;
    let (lo, hi) = (JONSWAP_BAND.0 * wp, JONSWAP_BAND.1 * wp);
    let m = 20_000;
    let dw = (hi - lo) / m as f64;
    let shape: Vec<(f64, f64)> = (0..m)
        .map(|i| {
            let w = lo + (i as f64 + 0.5) * dw;
            (w, jonswap_shape(w, wp, 3.3))
        })
        .collect();
    let m0: f64 = shape.iter().map(|(_, s)| s * dw).sum();
    let scale = (hs / 4.0).powi(2) / m0;
    let ratios: Vec<String> = sum2
        .iter()
        .enumerate()
        .map(|(d, sum)| {
            let var_f: f64 = shape
                .iter()
                .map(|&(w, s)| {
                    let x = table.at(w, beta)[d];
                    (x.0 * x.0 + x.1 * x.1) * s * scale * dw
                })
                .sum();
            format!(
                "{} {:.4}",
                DOF_NAMES[d],
                (sum / steps as f64).sqrt() / var_f.sqrt()
            )
        })
        .collect();
    println!(
        "\nsea statistics, 3 h JONSWAP (Hs 2 m, Tp 8 s, 120°, 128 components) of the crane vessel's table at every 1 ms step: σ time / σ frequency domain: {}; the sampler {per_step_ns:.0} ns a step",
        ratios.join(", ")
    );
}

/// The FMU's path over `sim_s` of `scene`: an importer's loop of `fmi2DoStep`
/// at the model's default communication step (one mechanics step) reading
/// every output after each step when `read_outputs` (what a co-simulation
/// master does), through the same [`cranetwin::fmu::Instance`] the C ABI
/// wraps. Seconds of stepping (the scene's compile before, as in
/// [`full_run_s`], not counted).
fn fmu_run_s(scene: &str, sim_s: f64, read_outputs: bool) -> f64 {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(scene);
    let text = std::fs::read_to_string(&path).expect("scene");
    let mut fmu = cranetwin::fmu::Instance::new(&text, &path).expect("instance");
    fmu.exit_initialisation().expect("initialises");
    let outputs: Vec<u32> = fmu
        .variables()
        .iter()
        .filter(|v| v.causality == cranetwin::fmu::Causality::Output)
        .map(|v| v.vr)
        .collect();
    let h = fmu.step_s();
    let steps = (sim_s / h).round() as u64;
    let mut sum = 0.0;
    let t0 = Instant::now();
    for k in 0..steps {
        fmu.do_step(k as f64 * h, h).expect("steps");
        if read_outputs {
            for &vr in &outputs {
                sum += fmu.get_real(vr).expect("output");
            }
        }
    }
    std::hint::black_box(sum);
    t0.elapsed().as_secs_f64()
}

/// The FMU against the CLI's path on the same scene and span, interleaved
/// over rounds (the machine's speed drifts) and compared by medians.
fn fmu_against_cli(scene: &str, sim_s: f64) {
    let model = load(scene);
    let (mut cli, mut bare, mut read) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..5 {
        cli.push(full_run_s(&model, sim_s));
        bare.push(fmu_run_s(scene, sim_s, false));
        read.push(fmu_run_s(scene, sim_s, true));
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (cli, bare, read) = (median(&mut cli), median(&mut bare), median(&mut read));
    println!(
        "\nFMU against the CLI, {scene} {sim_s} s (medians of 5, interleaved): CLI path {cli:.3} s, FMU doStep at the mechanics step {bare:.3} s ({:.2}× the CLI's time), the same reading every output after each step {read:.3} s ({:.2}×)",
        bare / cli,
        read / cli
    );
}

fn split(scene: &str, sim_s: f64) {
    let model = load(scene);
    let Plant::Crane(crane_model) = &model.plant else {
        panic!("{scene} is a crane scene")
    };
    let dt = model.solver.mechanics_step_s;
    let steps = (sim_s / dt) as u64;
    println!(
        "\n{scene}: {sim_s} s simulated, {steps} steps of {} ms",
        dt * 1e3
    );

    // the inline run: the whole step with the units computed in this thread
    // (one CPU, no recording)
    let model_arc = Arc::new(model.clone());
    let mut stepper =
        Stepper::placed(Arc::clone(&model_arc), Placement::SimThread).expect("shared stepper");
    let inline_s = steps_s(&mut stepper, steps);
    // its claim on a CPU ends with it: the runs below may spread
    drop(stepper);

    // mechanics alone: the chain (and hoist) stepped on the scene's moving
    // vessel (its motion precomputed)
    let motions: Vec<BaseMotion> = (0..=steps)
        .map(|k| BaseMotion::from_motion(&model.sea.vessel_motion_rates(k as f64 * dt)))
        .collect();
    let supply: Vec<_> = (0..=steps)
        .map(|k| model.sea.supply_pose(k as f64 * dt))
        .collect();
    let mut mech = Mechanics::new(crane_model, dt, motions[0], supply[0]).expect("mechanics");
    let units: Vec<_> = crane_model.units().collect();
    // stiff feedback holds the initial pose (the winch is left free)
    let x0: Vec<f64> = units.iter().map(|u| mech.unit_kinematics(u).0).collect();
    let t0 = Instant::now();
    for k in 0..steps as usize {
        let hold: Vec<f64> = units
            .iter()
            .enumerate()
            .map(|(i, u)| match u.mechanism {
                Mechanism::Winch => 0.0,
                _ => {
                    let (x, v) = mech.unit_kinematics(u);
                    3.0e7 * (x0[i] - x) - 1.0e7 * v
                }
            })
            .collect();
        mech.apply(units.iter().copied(), &hold);
        mech.set_vessel_motion(motions[k + 1]);
        if let Some(p) = supply[k + 1] {
            mech.set_supply_pose(p);
        }
        mech.step(k as f64 * dt);
    }
    let mech_s = t0.elapsed().as_secs_f64();

    // the sea alone: both hulls' motions (the crane vessel's with its rates),
    // once per step, as the stepper samples them
    let mut sampler = model.sea.sampler(dt);
    let t0 = Instant::now();
    let mut sink = 0.0;
    for k in 0..steps {
        let s = sampler.at(&model.sea, k);
        sink += s.vessel[0].heave_m + s.supply.map_or(0.0, |p| p.pose.translation.z);
    }
    let sea_s = t0.elapsed().as_secs_f64();
    assert!(sink.is_finite());

    // hydraulics alone: every unit's step from typical inputs (valve half open,
    // moving at 1 cm/s, 100/50 bar), as the task computes it
    let config = TaskConfig {
        hpu: model.hpu,
        integrator: model.solver.integrator,
        dt_s: model.solver.hydraulic_step_s,
        substeps: model.solver.substeps,
    };
    let units: Vec<_> = crane_model
        .units()
        .map(|u| TaskUnit {
            params: model.actuators[crane_model.drives[u.drive].actuator].params,
            count: u.count as u32,
        })
        .collect();
    let input = UnitInput {
        command: 0.5,
        position: 0.5,
        velocity: 0.01,
        end_position: 0.50001,
        end_velocity: 0.01,
        state: [0.5, 0.0, 100.0e5, 50.0e5],
    };
    let inputs = vec![input; units.len()];
    let mut out = [UnitOutput::default(); MAX_UNITS];
    let t0 = Instant::now();
    let mut sink = 0.0;
    for _ in 0..steps {
        let supply = advance_units(
            &config,
            &units,
            &inputs,
            model.hpu.supply_pressure_pa,
            &mut out,
        );
        sink += out[0].force + supply.pressure_pa;
    }
    let hyd_s = t0.elapsed().as_secs_f64();
    assert!(sink.is_finite());

    // the exchange alone (an empty task): computed in the sim's thread on one
    // CPU, and the round trip to the task thread on a CPU of its own
    let config = TaskConfig {
        substeps: 0,
        ..config
    };
    let round_trip = |placement| {
        let mut link = HydraulicLink::start_placed(config, Vec::new(), placement).expect("link");
        let n = 100_000u64;
        let t0 = Instant::now();
        for k in 0..n {
            link.exchange(k, &[] as &[UnitInput], 0.0)
                .expect("exchange");
        }
        t0.elapsed().as_secs_f64() / n as f64 * 1e6
    };
    let rt_in_sim = round_trip(Placement::SimThread);
    let rt_apart = round_trip(Placement::Thread);

    let full_s = full_run_s(&model, sim_s);
    let full_us = per_step_us(full_s, steps);
    let inline_us = per_step_us(inline_s, steps);
    let hyd_us = per_step_us(hyd_s, steps);
    let mech_us = per_step_us(mech_s, steps);
    let sea_us = per_step_us(sea_s, steps);
    println!(
        "  full run (task thread in lockstep, signals): {full_us:7.2} µs/step  real-time factor {:6.1}×",
        sim_s / full_s
    );
    println!(
        "  inline run (units in this thread, no signals): {inline_us:5.2} µs/step  real-time factor {:6.1}×",
        sim_s / inline_s
    );
    println!(
        "    mechanics alone (chain{})                      {mech_us:7.2} µs",
        if crane_model.load.is_some() {
            " + hoist"
        } else {
            ""
        }
    );
    println!("    sea (vessel motion and rates)                             {sea_us:7.2} µs");
    println!(
        "    hydraulics alone ({} units)                               {hyd_us:7.2} µs",
        units.len()
    );
    println!(
        "    the rest of a step (inline − mechanics − sea − hydraulics) {:7.2} µs",
        inline_us - mech_us - sea_us - hyd_us
    );
    println!(
        "    exchange and recording (full − inline run)                {:7.2} µs  (empty exchange: {rt_in_sim:.2} µs in the sim's thread, {rt_apart:.2} µs to the task thread on a CPU of its own)",
        full_us - inline_us
    );
}

/// The formulations measured on the same crane (the default scene's, no
/// hoist, still water), each stepped under the same feedback forces on its
/// own state: the reduced-coordinate chain the twin uses, the rapier
/// impulse-joint crane it replaced (11 bodies) and a rapier multibody chain
/// (king, boom, jib; Featherstone) with no cylinder bodies. µs per step each.
fn formulations_us(steps: u64) -> (f64, f64, f64) {
    use crate::rapier_crane::RapierCrane;
    let model = load("scenes/default.toml");
    let Plant::Crane(crane) = &model.plant else {
        panic!("crane")
    };
    let crane = crane.without_hoist();
    let units: Vec<_> = crane.units().collect();
    let mut chain = Mechanics::new(&crane, 1e-3, still_vessel_pose(), None).expect("chain");
    let mut rapier = RapierCrane::new(&crane, 1e-3, still_vessel_pose()).expect("rapier");
    let x0: Vec<f64> = units.iter().map(|u| chain.unit_kinematics(u).0).collect();
    let law = |k: u64, i: usize, (x, v): (f64, f64)| {
        3.0e7 * (x0[i] + 0.1 * (k as f64 * 1e-3).sin() - x) - 1.0e7 * v
    };
    let t0 = Instant::now();
    for k in 0..steps {
        let f: Vec<f64> = (0..units.len())
            .map(|i| law(k, i, chain.unit_kinematics(&units[i])))
            .collect();
        chain.apply(units.iter().copied(), &f);
        chain.step(k as f64 * 1e-3);
    }
    let chain_us = t0.elapsed().as_secs_f64() / steps as f64 * 1e6;
    let t0 = Instant::now();
    for k in 0..steps {
        let f: Vec<f64> = (0..units.len())
            .map(|i| law(k, i, rapier.unit_kinematics(&units[i])))
            .collect();
        rapier.apply(units.iter().copied(), &f);
        rapier.step();
    }
    let rapier_us = t0.elapsed().as_secs_f64() / steps as f64 * 1e6;
    (chain_us, rapier_us, multibody_chain_us(steps))
}

/// A rapier reduced-coordinate multibody chain (3 DOF, Featherstone), with no
/// cylinder bodies (they would be force elements), driven by joint torques.
/// Returns µs per step.
fn multibody_chain_us(steps: u64) -> f64 {
    use rapier3d_f64::glamx::{DQuat, DVec3};
    use rapier3d_f64::prelude::*;
    let mut world = PhysicsWorld::new();
    world.gravity = DVec3::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = 1e-3;
    world.integration_parameters.num_solver_iterations = 4;
    let vessel = world
        .bodies
        .insert(RigidBodyBuilder::kinematic_position_based().build());
    let body = |at: DVec3, rot: f64, m: f64, com: DVec3, i: DVec3| {
        RigidBodyBuilder::dynamic()
            .translation(at)
            .rotation(DQuat::from_rotation_y(rot).to_scaled_axis())
            .additional_mass_properties(MassProperties::new(com, m, i))
            .can_sleep(false)
            .build()
    };
    let king = world.bodies.insert(body(
        DVec3::new(-25.0, -6.0, 6.0),
        0.0,
        9548.9,
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(15537.6, 14993.2, 7026.7),
    ));
    let boom = world.bodies.insert(body(
        DVec3::new(-25.0, -6.0, 12.64),
        0.26,
        12778.2,
        DVec3::new(8.04, 0.1, 0.86),
        DVec3::new(7114.7, 438927.0, 437213.6),
    ));
    let jib = world.bodies.insert(body(
        DVec3::new(-7.7, -6.0, 8.0),
        0.0,
        5344.6,
        DVec3::new(4.3, 0.09, 1.33),
        DVec3::new(1911.4, 38034.9, 37329.2),
    ));
    let pin = |a1: DVec3, axis: DVec3| {
        RevoluteJointBuilder::new(axis)
            .local_anchor1(a1)
            .local_anchor2(DVec3::ZERO)
            .contacts_enabled(false)
    };
    for (a, b, j) in [
        (vessel, king, pin(DVec3::new(-25.0, -6.0, 6.0), DVec3::Z)),
        (king, boom, pin(DVec3::new(0.0, 0.0, 6.64), DVec3::Y)),
        (boom, jib, pin(DVec3::new(17.94, 0.0, 0.0), DVec3::Y)),
    ] {
        world
            .multibody_joints
            .insert(a, b, j, true)
            .expect("a chain");
    }
    let t0 = Instant::now();
    for k in 0..steps {
        for h in [king, boom, jib] {
            let b = &mut world.bodies[h];
            b.reset_torques(false);
            b.add_torque(DVec3::new(0.0, 1e5 * ((k % 7) as f64 - 3.0), 0.0), false);
        }
        world.step();
    }
    t0.elapsed().as_secs_f64() / steps as f64 * 1e6
}

/// The hoist alone (no crane), its container hanging 10 m above the crane
/// vessel's deck under a sheave 25 m up (`hanging`) or resting on the deck
/// with the rope slack: µs per hoist step with the vessels' structures and
/// with none (no contacts at all: the rope, gravity and the body's step).
fn contacts_us(hanging: bool, with_structures: bool, steps: u64) -> f64 {
    use cranetwin::mechanics::Pose;
    use cranetwin::mechanics::load::{Deck, Hoist};
    use glam::DVec3;
    let winch = if hanging {
        "[winch]\nrope_length_m = 7.9\n"
    } else {
        "[winch]\nstart = \"on_deck\"\nslack_m = 20.0\n"
    };
    let dir = std::env::temp_dir().join(format!("cranetwin-bench-contacts-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let path = dir.join("hoist.toml");
    std::fs::write(
        &path,
        format!("[scene]\nname = \"hoist\"\nduration_s = 1.0\n[crane]\n{winch}[payload]\n"),
    )
    .expect("write");
    let model = cranetwin::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&dir);
    let Plant::Crane(crane) = &model.plant else {
        panic!("crane")
    };
    let deck = Pose::IDENTITY;
    let tool = DVec3::new(-20.0, 0.0, 25.0);
    let world = with_structures
        .then_some(crane.structures.as_deref())
        .flatten()
        .map(|s| Arc::new(cranetwin::mechanics::collide::World::new(s, 0.0)));
    let load = crane.load.as_ref().expect("hoist");
    let dt = model.solver.mechanics_step_s;
    let mut hoist = Hoist::new(
        load,
        (dt, crane.solver_iterations),
        tool,
        (deck, &crane.deck),
        None,
        world,
    )
    .expect("hoist");
    // the winch brake holds the hanging load (released: the drum runs free)
    let brake = hanging.then_some(1.0e9);
    let step = |hoist: &mut Hoist, k: u64| {
        hoist.apply(tool, DVec3::ZERO, 0.0);
        hoist.set_next_deck_pose(Deck::Own, deck);
        hoist.step(k as f64 * dt, brake);
    };
    // settled first (a hanging load's stretch, a resting one's contacts)
    for k in 0..2000 {
        step(&mut hoist, k);
    }
    let z = hoist.hook_m().z;
    assert!(
        (z > 16.0) == hanging,
        "the hook at {z} m: hanging {hanging}"
    );
    let t0 = Instant::now();
    for k in 0..steps {
        step(&mut hoist, 2000 + k);
    }
    per_step_us(t0.elapsed().as_secs_f64(), steps)
}

/// The contacts' cost per hoist step, side by side in one run.
fn contacts() {
    let n = 200_000;
    for round in 0..2 {
        let far = contacts_us(true, true, n);
        let far_none = contacts_us(true, false, n);
        let rest = contacts_us(false, true, n);
        println!(
            "contacts, µs per hoist step (round {round}): hanging 10 m above the deck {far:.3} (without structures {far_none:.3}: the contacts add {:.3}), resting on the deck {rest:.3} (adds {:.3})",
            far - far_none,
            rest - far_none
        );
    }
}

fn main() {
    contacts();
    if std::env::var("CRANETWIN_BENCH_ONLY").is_ok_and(|v| v == "contacts") {
        return;
    }
    let (chain, rapier, multibody) = formulations_us(20_000);
    println!(
        "mechanics formulations, µs/step: reduced chain (the twin's) {chain:.2}, rapier impulse joints (11 bodies) {rapier:.2}, rapier multibody (3 DOF, no cylinder bodies) {multibody:.2}"
    );
    split("scenes/default.toml", 20.0);
    split("scenes/thesis_test2_main.toml", 20.0);
    fmu_against_cli("scenes/default.toml", 60.0);
    sea_statistics();

    // long runs: the real-time factor must not fall with run length
    let model = load("scenes/default.toml");
    let long = if std::env::var_os("CRANETWIN_BENCH_LONG").is_some() {
        3600.0
    } else {
        600.0
    };
    // The long run in slices of 60 s, each followed by a fresh run's first 60 s
    // (a new stepper): both sampled over the same minutes, so the machine's
    // drift (a VM's host) cancels. Both in the sim's thread (one CPU each in
    // turn); what is compared is the step's cost with run length.
    let model_arc = Arc::new(model.clone());
    let slice_steps = (60.0 / model.solver.mechanics_step_s) as u64;
    let mut long_stepper =
        Stepper::placed(Arc::clone(&model_arc), Placement::SimThread).expect("long stepper");
    let (mut long_s, mut fresh_s) = (0.0, 0.0);
    let mut slices = Vec::new();
    for _ in 0..(long / 60.0) as u64 {
        let slice = steps_s(&mut long_stepper, slice_steps);
        let mut fresh =
            Stepper::placed(Arc::clone(&model_arc), Placement::SimThread).expect("fresh stepper");
        let first = steps_s(&mut fresh, slice_steps);
        drop(fresh);
        slices.push(first / slice);
        (long_s, fresh_s) = (long_s + slice, fresh_s + first);
    }
    let (lo, hi) = slices
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &r| (lo.min(r), hi.max(r)));
    println!(
        "\nlong run: {long} s at {:.1}×, the first 60 s (fresh runs interleaved) at {:.1}×: {:.1} % of the 60 s speed (slices {:.0}–{:.0} %)",
        long / long_s,
        long / fresh_s,
        100.0 * fresh_s / long_s,
        100.0 * lo,
        100.0 * hi
    );

    // two runs side by side, each in its own thread: each keeps its solo speed?
    // Five rounds of a solo run then a pair (the machine's speed drifts), the
    // medians compared.
    let mut solos = Vec::new();
    let mut pairs = Vec::new();
    for _ in 0..5 {
        solos.push(full_run_s(&model, 120.0));
        std::thread::scope(|s| {
            let a = s.spawn(|| full_run_s(&model, 120.0));
            let b = s.spawn(|| full_run_s(&model, 120.0));
            pairs.push(a.join().expect("a"));
            pairs.push(b.join().expect("b"));
        });
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (solo, pair) = (median(&mut solos), median(&mut pairs));
    println!(
        "side by side: solo {solo:.2} s (median of 5; sim and task on a core each), two at once {pair:.2} s each (median of 10; {:.2}–{:.2} s): {:.0} % of solo speed each, {:.0} % together (each run then on one core, its task's steps computed in its sim thread)",
        pairs[0],
        pairs[pairs.len() - 1],
        100.0 * solo / pair,
        200.0 * solo / pair
    );
}
