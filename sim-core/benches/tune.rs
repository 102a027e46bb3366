//! Criterion benchmarks of controller tuning on the two-axis loop (16 states), 10 s at
//! 1 kHz per evaluation. Run: `cargo bench -p sim-core --bench tune`.

use criterion::{criterion_group, criterion_main, Criterion};
use sim_core::control::tune::{TuneSpec, Tuner};
use sim_core::control::{thesis_table_5_6, CostKind};
use sim_core::numerics::optimise::Flow;
use std::hint::black_box;

const START: [f64; 4] = [20.0, 100.0, 40.0, 400.0];

fn benches(c: &mut Criterion) {
    let lp = sim_core::jig::JigModel::thesis()
        .thesis_loop(
            sim_core::jig::DecouplerChoice::Printed,
            thesis_table_5_6()[0].controller,
        )
        .expect("loop");
    let tuner = Tuner::new(lp.clone(), TuneSpec::default()).expect("tuner");
    c.bench_function("one cost evaluation (IAE, 10 s at 1 kHz, 16 states)", |b| {
        b.iter(|| black_box(tuner.cost(&START)))
    });
    let mut group = c.benchmark_group("tune");
    group.sample_size(10);
    for cost in [
        CostKind::Ise,
        CostKind::Iae,
        CostKind::Itse,
        CostKind::Itae,
        CostKind::Hinf,
    ] {
        let spec = TuneSpec {
            cost,
            ..TuneSpec::default()
        };
        group.bench_function(format!("{cost:?} from the standard start"), |b| {
            b.iter(|| {
                let mut t = Tuner::new(lp.clone(), spec).expect("tuner");
                black_box(t.tune(&START, 0, 1, |_| Flow::Continue).expect("tune"))
            })
        });
    }
    group.finish();
}

criterion_group!(tune, benches);
criterion_main!(tune);
