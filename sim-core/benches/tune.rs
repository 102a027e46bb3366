//! Criterion benchmarks of controller tuning on the two-axis loop (16 states), 10 s at
//! 1 kHz per evaluation, the uncertainty fan and the live re-tune step. Run:
//! `cargo bench -p sim-core --bench tune`.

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
    // The uncertainty fan: 200 draws of G_XX from a step fit's covariance, each closed,
    // checked, its margins, disk margin and Ms found and its disturbance response simulated.
    let model = {
        use sim_core::identify::fit::{fit_experiment, FitOptions};
        use sim_core::jig::virtual_jig::{Excitation, Jig};
        let m = sim_core::jig::JigModel::thesis();
        let e = Jig::from_model(&m, 5e-5, 5)
            .and_then(|j| j.run("X step", true, Excitation::THESIS_STEP, 60.0))
            .expect("experiment");
        let f = fit_experiment(
            &e,
            sim_core::identify::models::ModelKind::SecondOrder,
            &FitOptions::default(),
        )
        .expect("fit");
        m.with_fitted_channels(
            &f,
            sim_core::identify::data::InputKind::CurrentA,
            sim_core::jig::model::Estimator::StepLeastSquares,
            &[sim_core::jig::model::ChannelId::Gxx],
        )
        .expect("model")
    };
    // The standard start holds the printed plant (the printed controllers do not under eq
    // 5.13's decoupler: every draw would stop at its poles).
    let start = sim_core::control::LeadLag {
        a1: START[0],
        a2: START[1],
        a3: START[2],
        a4: START[3],
    };
    let mut group = c.benchmark_group("robust");
    group.sample_size(10);
    group.bench_function("uncertainty fan, 200 draws (16-state loop)", |b| {
        b.iter(|| {
            black_box(
                sim_core::control::robust::robust(
                    &model,
                    sim_core::jig::DecouplerChoice::Printed,
                    start,
                    &sim_core::control::robust::RobustOptions::default(),
                )
                .expect("robust"),
            )
        })
    });
    // The first stage alone: what the page draws before the margins (its curves, P(stable)).
    group.bench_function("the curves' stage, 200 draws (16-state loop)", |b| {
        b.iter(|| {
            black_box(
                sim_core::control::robust::RobustRun::new(
                    &model,
                    sim_core::jig::DecouplerChoice::Printed,
                    start,
                    &sim_core::control::robust::RobustOptions::default(),
                    sim_core::control::robust::Part::WHOLE,
                )
                .expect("robust")
                .fans(),
            )
        })
    });
    group.finish();
    // The live re-tune step: the page's re-tune after a drag of a plant parameter (60
    // iterations of the search from the last optimum, the tuner rebuilt for the new plant).
    let spec = |m: &sim_core::jig::JigModel| TuneSpec {
        cost: CostKind::Iae,
        bias_a: m.bias_current_a,
        max_current_a: m.driver_max_current_a,
        band_limit_hz: m.sensor.sample_rate_hz / 10.0,
        ..TuneSpec::default()
    };
    let base = sim_core::jig::JigModel::thesis();
    let template = |m: &sim_core::jig::JigModel| {
        m.loop_template(sim_core::jig::DecouplerChoice::Printed)
            .expect("template")
    };
    let optimum = Tuner::new(template(&base), spec(&base))
        .and_then(|mut t| t.tune(&START, 0, 1, |_| Flow::Continue))
        .expect("optimum")
        .best
        .theta;
    let mut moved = base.clone();
    moved.channels[0].stiffness_per_s2 *= 1.02;
    let mut group = c.benchmark_group("live re-tune");
    group.sample_size(10);
    group.bench_function(
        "60 iterations from the optimum after ωn² of G_XX moves 2 % (IAE, 16 states)",
        |b| {
            b.iter(|| {
                black_box(
                    Tuner::new(template(&moved), spec(&moved))
                        .and_then(|t| t.retune(&optimum, 60))
                        .expect("re-tune"),
                )
            })
        },
    );
    group.finish();
}

criterion_group!(tune, benches);
criterion_main!(tune);
