//! Criterion benchmarks of identification on virtual-jig data. Run:
//! `cargo bench -p sim-core --bench identify`.

use criterion::{criterion_group, criterion_main, Criterion};
use sim_core::identify::data::Experiment;
use sim_core::identify::fit::{fit_experiment, fit_models, FitOptions};
use sim_core::identify::models::ModelKind;
use sim_core::identify::sweep::{fit_sweep, SweepOptions};
use sim_core::jig::virtual_jig::{Excitation, Jig};
use sim_core::physics::sensor::PositionSensor;
use sim_core::TransferFunction;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let g = TransferFunction::second_order(3.197, 0.4902, 171.2).expect("plant");
    let sensor = PositionSensor {
        noise_std_m: 5e-5,
        ..PositionSensor::default()
    };
    let jig = Jig::siso(&g, sensor, 7).expect("jig");
    let step = jig
        .run(
            "X step",
            true,
            Excitation::Step {
                level_a: 0.2,
                hold_s: 30.0,
            },
            60.0,
        )
        .expect("step");
    // 1000 samples (10 s) of free decay after the release.
    let start = step.t_s.iter().position(|t| *t >= 30.0).expect("release");
    let decay = Experiment {
        name: "decay".into(),
        t_s: step.t_s[start..start + 1000].to_vec(),
        x_m: Some(step.x_m.as_ref().expect("x")[start..start + 1000].to_vec()),
        y_m: None,
        input_x: None,
        input_y: None,
    };
    let opts = FitOptions::default();
    c.bench_function("free-decay fit, 1000 samples (LM)", |b| {
        b.iter(|| black_box(fit_experiment(&decay, ModelKind::FreeDecay, &opts).expect("fit")))
    });
    c.bench_function("second-order step fit, 6001 samples (LM)", |b| {
        b.iter(|| black_box(fit_experiment(&step, ModelKind::SecondOrder, &opts).expect("fit")))
    });
    // A 60 s logarithmic sweep (0.2–10 Hz over 50 s, 0.05 A) on the printed jig, fitted in
    // the frequency domain: ETFE, start from its peak, LM through the same estimator.
    let sweep = Jig::from_model(&sim_core::jig::JigModel::thesis(), 5e-5, 7)
        .expect("jig")
        .run(
            "X sweep",
            true,
            Excitation::Chirp {
                level_a: 0.05,
                f0_hz: 0.2,
                f1_hz: 10.0,
                duration_s: 50.0,
            },
            60.0,
        )
        .expect("sweep");
    c.bench_function(
        "second-order sweep fit, 60 s at 100 Hz (LM, frequency domain)",
        |b| b.iter(|| black_box(fit_sweep(&sweep, &SweepOptions::default()).expect("fit"))),
    );
    let levels = Jig::from_model(&sim_core::jig::JigModel::thesis(), 5e-5, 3)
        .expect("jig")
        .levels(true, 0.4, 20.0, 25.0)
        .expect("levels");
    let models = [
        ModelKind::SecondOrder,
        ModelKind::NLink { links: 2 },
        ModelKind::AsmPolynomial { modes: 2 },
        ModelKind::AsmEigen { modes: 2 },
        ModelKind::KelvinVoigt { terms: 2 },
    ];
    let mut group = c.benchmark_group("nine step responses");
    group.sample_size(10);
    group.bench_function("every model (5), 2501 samples each (LM)", |b| {
        b.iter(|| black_box(fit_models(&levels, &models, &opts).expect("fits")))
    });
    group.finish();
}

criterion_group!(identify, benches);
criterion_main!(identify);
