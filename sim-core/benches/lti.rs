//! Criterion benchmarks of the linear-systems hot paths on the two-axis closed loop
//! (16 states: 2×2 plant of eqs 5.5–5.8 in block form, two lead-lag controllers, four RL
//! coils). Run: `cargo bench -p sim-core --bench lti`.

use criterion::{criterion_group, criterion_main, Criterion};
use sim_core::fixtures::two_axis_benchmark_loop;
use sim_core::{hinf_norm, lti::freq::logspace, Lti, SimWorkspace};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let cl = two_axis_benchmark_loop().expect("loop builds");
    assert_eq!(cl.nstates(), 16);
    let dt = 1e-3;
    let steps = 10_000;
    let d = cl.c2d_zoh(dt).expect("c2d");
    let mut ws = SimWorkspace::new(&d);
    let u = [0.03, 0.0];
    c.bench_function("sim 10 s at 1 kHz, 16 states, dense workspace", |b| {
        b.iter(|| {
            ws.reset();
            let mut acc = 0.0;
            for _ in 0..steps {
                acc += ws.step(&d, &u)[0];
            }
            black_box(acc)
        })
    });
    let modal = sim_core::sim::modal::ModalForm::new(&cl).expect("diagonalisable");
    let mut fast = modal.discretise(dt).expect("modal c2d");
    c.bench_function("sim 10 s at 1 kHz, 16 states, modal stepper", |b| {
        b.iter(|| {
            fast.reset();
            let mut acc = 0.0;
            for _ in 0..steps {
                acc += fast.step(&u)[0];
            }
            black_box(acc)
        })
    });
    c.bench_function("modal form + discretisation, 16 states", |b| {
        b.iter(|| {
            let m = sim_core::sim::modal::ModalForm::new(&cl).expect("modal");
            black_box(m.discretise(dt).expect("c2d"))
        })
    });
    c.bench_function("c2d zoh 16 states", |b| {
        b.iter(|| black_box(cl.c2d_zoh(dt).expect("c2d")))
    });
    let omega = logspace(-2.0, 3.0, 1000);
    c.bench_function("freq response 1000 points, 2x2, 16 states", |b| {
        b.iter(|| black_box(cl.freq_response(&omega).expect("freq")))
    });
    c.bench_function("freq response 1000 points, 2x2, 16 states, modal", |b| {
        b.iter(|| black_box(modal.freq_response(&omega).expect("freq")))
    });
    let h32 = nalgebra::DMatrix::from_fn(32, 32, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
    c.bench_function("eigenvalues of a 32x32 matrix", |b| {
        b.iter(|| black_box(sim_core::numerics::linalg::eigenvalues(&h32).expect("eig")))
    });
    c.bench_function("hinf norm, 2x2, 16 states", |b| {
        b.iter(|| black_box(hinf_norm(&cl, 1e-8).expect("hinf")))
    });
}

criterion_group!(lti, benches);
criterion_main!(lti);
