//! `foa robust`: Monte Carlo over an identified model file's fit uncertainty, against
//! sim-core natively on the same file.

mod common;
use common::foa;

use sim_core::control::robust::{robust, RobustOptions};
use sim_core::control::LeadLag;
use sim_core::jig::file::ModelFile;
use sim_core::jig::DecouplerChoice;

#[test]
fn robust_reads_the_fit_uncertainty_of_a_model_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert_eq!(foa(&["generate", "--seed", "3", "--out", "x.csv"], d).0, 0);
    let (code, _, err) = foa(&["identify", "x.csv", "--out", "m.json"], d);
    assert_eq!(code, 0, "{err}");
    // The model file carries the fit's covariance.
    let text = std::fs::read_to_string(d.join("m.json")).unwrap();
    let file = ModelFile::from_json(&text).expect("model file");
    assert!(text.contains("\"covariance\""), "{text:.300}");
    let args = [
        "robust",
        "--model",
        "m.json",
        "--controller",
        "20,100,40,400",
        "--draws",
        "40",
        "--json",
    ];
    let (code, out, err) = foa(&args, d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let c = LeadLag {
        a1: 20.0,
        a2: 100.0,
        a3: 40.0,
        a4: 400.0,
    };
    let native = robust(
        &file.model,
        file.decoupler.unwrap_or(DecouplerChoice::Printed),
        c,
        &RobustOptions {
            draws: 40,
            ..RobustOptions::default()
        },
    )
    .expect("native");
    assert_eq!(v["stable_draws"], native.stable_draws);
    assert_eq!(v["p_stable"], native.p_stable);
    let alpha = native.disk_alpha.expect("stable draws");
    assert_eq!(v["disk_alpha"]["median"], alpha.median);
    assert_eq!(v["disk_alpha"]["worst"], alpha.worst);
    assert_eq!(v["channels"][0], "gxx");
    assert_eq!(
        v["fan"]["p95"].as_array().unwrap().len(),
        RobustOptions::default().samples
    );
    for (band, want) in [
        ("loop_gain_db", &native.loop_gain_db),
        ("instrument_db", &native.instrument_db),
    ] {
        let got: Vec<f64> = v[band]["median"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(got, want.median, "{band}");
    }
    assert_eq!(
        v["bandwidth_hz"]["median"],
        native.bandwidth_hz.expect("a bandwidth").median
    );
    // The text form names the numbers; a preset has no uncertainty: a message, status 3.
    let (code, out, _) = foa(&args[..args.len() - 1], d);
    assert_eq!(code, 0);
    assert!(
        out.contains("P(stable)") && out.contains("balanced disk margin"),
        "{out}"
    );
    let (code, _, err) = foa(&["robust", "--controller", "20,100,40,400"], d);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("identify"), "{err}");
    let (code, _, err) = foa(
        &[
            "robust",
            "--model",
            "m.json",
            "--controller",
            "20,100,40,400",
            "--draws",
            "0",
        ],
        d,
    );
    assert_eq!(code, 3, "{err}");
}

#[test]
fn tune_minimises_the_cost_quantile_over_the_fit_draws_as_sim_core_does() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert_eq!(foa(&["generate", "--seed", "3", "--out", "x.csv"], d).0, 0);
    let (code, _, err) = foa(&["identify", "x.csv", "--out", "m.json"], d);
    assert_eq!(code, 0, "{err}");
    let args = [
        "tune",
        "--model",
        "m.json",
        "--robust-draws",
        "12",
        "--quantile",
        "0.8",
        "--horizon-s",
        "2",
        "--max-iterations",
        "60",
        "--json",
    ];
    let (code, out, err) = foa(&args, d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let file = ModelFile::from_json(&std::fs::read_to_string(d.join("m.json")).unwrap()).unwrap();
    let spec = sim_core::control::tune::TuneSpec {
        bias_a: file.model.bias_current_a,
        max_current_a: file.model.driver_max_current_a,
        band_limit_hz: file.model.sensor.sample_rate_hz / 10.0,
        horizon_s: 2.0,
        max_iterations: 60,
        ..sim_core::control::tune::TuneSpec::default()
    };
    let native = sim_core::control::robust::robust_tune(
        &file.model,
        file.decoupler.unwrap_or(DecouplerChoice::Printed),
        spec,
        &sim_core::control::robust::RobustTuneOptions {
            draws: 12,
            seed: 1,
            quantile: 0.8,
        },
        &[20.0, 100.0, 40.0, 400.0],
        &mut sim_core::numerics::optimise::Silent,
    )
    .expect("native");
    assert_eq!(v["quantile"], 0.8);
    assert_eq!(
        v["result"]["quantile_cost"].as_f64(),
        Some(native.quantile_cost)
    );
    assert_eq!(v["result"]["theta"][3].as_f64(), Some(native.theta[3]));
    assert_eq!(v["result"]["p_stable"].as_f64(), Some(native.p_stable));
    assert!(native.quantile_cost <= native.start_quantile_cost);
    // A preset has no fit to draw from: a data error with the reason.
    let (code, _, err) = foa(&["tune", "--robust-draws", "5"], d);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("no fit uncertainty"), "{err}");
}
