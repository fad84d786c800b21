//! Cost of one hydraulic substep: one cylinder and the slew motor (RK4 and Euler).

use cranetwin::hydraulics::{
    ActuatorParams, ActuatorState, CylinderParams, HpuParams, Integrator, MotorParams,
    advance_actuator,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn substep(c: &mut Criterion) {
    let hpu = HpuParams::default();
    let cases = [
        (
            "cylinder",
            ActuatorParams::Cylinder(CylinderParams::with_geometry(0.28, 0.18, 3.07)),
            1.2,
        ),
        (
            "slew_motor",
            ActuatorParams::Motor(MotorParams::default()),
            0.3,
        ),
    ];
    for (name, params, position) in cases {
        for integrator in [Integrator::Rk4, Integrator::Euler] {
            let mut state = ActuatorState::at_rest(&params, 80.0e5, 40.0e5);
            c.bench_function(&format!("hydraulic_substep/{name}/{integrator:?}"), |b| {
                b.iter(|| {
                    advance_actuator(
                        &params,
                        &hpu,
                        integrator,
                        &mut state,
                        black_box(0.6),
                        black_box(position),
                        black_box(0.01),
                        1.0e-4,
                        1,
                    );
                    black_box(&state);
                })
            });
        }
    }
}

criterion_group!(benches, substep);
criterion_main!(benches);
