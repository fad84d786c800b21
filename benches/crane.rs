//! Real-time factor of the default crane scene headless, and where the time
//! goes: rapier alone, hydraulics inline, and the full lockstep over iceoryx2.

use std::path::Path;
use std::time::Instant;

use cranetwin::hydraulics::task::{HydraulicLink, TaskConfig, UnitInput};
use cranetwin::mechanics::{Mechanics, still_vessel_pose};
use cranetwin::model::{Model, Plant};
use cranetwin::sim::{RunOptions, crane};

fn load(scene: &str) -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(scene);
    match cranetwin::scene::load(&path) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

fn report(what: &str, sim_s: f64, wall_s: f64) {
    println!(
        "{what:<44} {:>9.2} µs/step  real-time factor {:>7.1}×",
        wall_s / (sim_s / 1e-3) * 1e6,
        sim_s / wall_s
    );
}

fn main() {
    let model = load("scenes/default.toml");
    let Plant::Crane(crane_model) = &model.plant else {
        panic!("default scene is a crane scene")
    };
    let sim_s = 20.0;
    let steps = (sim_s / model.solver.mechanics_step_s) as u64;

    // rapier alone, no forces (the crane rests on its end stops only through joints)
    let mut m = Mechanics::new(
        crane_model,
        model.solver.mechanics_step_s,
        still_vessel_pose(),
    )
    .expect("builds");
    let t0 = Instant::now();
    for _ in 0..steps {
        m.step();
    }
    report("rapier step alone", sim_s, t0.elapsed().as_secs_f64());

    // hydraulics + rapier in one thread
    let t0 = Instant::now();
    crane::run_inline_steps(&model, steps).expect("runs");
    report(
        "rapier + hydraulics inline (one thread)",
        sim_s,
        t0.elapsed().as_secs_f64(),
    );

    // the lockstep round trip alone
    let config = TaskConfig {
        hpu: model.hpu,
        integrator: model.solver.integrator,
        dt_s: model.solver.hydraulic_step_s,
        substeps: 0,
    };
    let mut link = HydraulicLink::start(config, Vec::new()).expect("link");
    let n = 200_000u64;
    let t0 = Instant::now();
    for k in 0..n {
        link.exchange(k, &[] as &[UnitInput]).expect("exchange");
    }
    let rt = t0.elapsed().as_secs_f64() / n as f64;
    println!(
        "{:<44} {:>9.2} µs",
        "lockstep round trip (empty task)",
        rt * 1e6
    );
    drop(link);

    // the product path: task thread over iceoryx2, signals recorded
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
        stream_only: false,
    };
    cranetwin::sim::run(&model, &mut options)
        .map_err(|(_, e)| e)
        .expect("runs");
    report(
        "full run: lockstep task thread + signals",
        sim_s,
        t0.elapsed().as_secs_f64(),
    );
}
