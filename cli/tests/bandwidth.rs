//! `foa tune --cost bandwidth` and `--tradeoff`: tuning for the instrument, against sim-core
//! natively with the same loop and specification.

mod common;
use common::foa;

use sim_core::control::tune::{bandwidth_tradeoff, TuneSpec, Tuner};
use sim_core::control::CostKind;
use sim_core::jig::{DecouplerChoice, JigModel};
use sim_core::numerics::optimise::Flow;

const START: [f64; 4] = [20.0, 100.0, 40.0, 400.0];

fn native_spec(model: &JigModel) -> TuneSpec {
    TuneSpec {
        cost: CostKind::Bandwidth,
        bias_a: model.bias_current_a,
        max_current_a: model.driver_max_current_a,
        band_limit_hz: model.sensor.sample_rate_hz / 10.0,
        horizon_s: 1.0,
        max_iterations: 40,
        ..TuneSpec::default()
    }
}

#[test]
fn the_bandwidth_cost_tunes_the_instrument_as_sim_core_does() {
    let dir = tempfile::tempdir().unwrap();
    // A PID: its integrator reads the acceleration exactly at DC.
    let args = [
        "tune",
        "--preset",
        "first-principles",
        "--decoupler",
        "none",
        "--cost",
        "bandwidth",
        "--structure",
        "pid",
        "--start",
        "40,200,2,0.005",
        "--horizon-s",
        "1",
        "--max-iterations",
        "40",
        "--json",
    ];
    let (code, out, err) = foa(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["cost_kind"], "bandwidth");
    let model = JigModel::first_principles();
    let lp = model
        .thesis_loop(
            DecouplerChoice::None,
            sim_core::control::thesis_table_5_6()[0].controller,
        )
        .unwrap();
    let spec = TuneSpec {
        structure: sim_core::control::tune::Structure::Pid,
        ..native_spec(&model)
    };
    let mut t = Tuner::new(lp, spec).unwrap();
    let r = t
        .tune(&[40.0, 200.0, 2.0, 0.005], 0, 1, |_| Flow::Continue)
        .unwrap();
    let band = r.best.instrument_band_hz.expect("a band");
    // Credited up to a tenth of the sensor's rate.
    let credited = band.min(model.sensor.sample_rate_hz / 10.0);
    assert!(band > 0.0 && r.best.cost == -credited, "{:?}", r.best);
    assert_eq!(v["best"]["cost"].as_f64(), Some(r.best.cost));
    assert_eq!(v["best"]["instrument_band_hz"].as_f64(), Some(band));
    assert_eq!(v["best"]["theta"][0].as_f64(), Some(r.best.theta[0]));
    // The text output says what the instrument reads.
    let (code, text, err) = foa(&args[..args.len() - 1], dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("reads within ±3 dB up to"), "{text}");
}

#[test]
fn the_tradeoff_sweeps_the_current_limit_as_sim_core_does() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "tune",
        "--preset",
        "first-principles",
        "--decoupler",
        "none",
        "--horizon-s",
        "1",
        "--max-iterations",
        "40",
        "--tradeoff",
        "1.0, 0.4,0.7",
        "--json",
    ];
    let (code, out, err) = foa(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let model = JigModel::first_principles();
    let lp = model
        .thesis_loop(
            DecouplerChoice::None,
            sim_core::control::thesis_table_5_6()[0].controller,
        )
        .unwrap();
    let native = bandwidth_tradeoff(
        &lp,
        native_spec(&model),
        &START,
        &[1.0, 0.4, 0.7],
        |_, _| Flow::Continue,
    )
    .unwrap();
    let points = v["points"].as_array().expect("points");
    assert_eq!(points.len(), 3);
    for (p, n) in points.iter().zip(&native) {
        assert_eq!(p["max_current_a"].as_f64(), Some(n.max_current_a));
        assert_eq!(p["band_hz"].as_f64(), n.band_hz);
        assert_eq!(
            p["best"]["peak_current_a"].as_f64(),
            Some(n.best.peak_current_a)
        );
    }
    assert_eq!(native[0].max_current_a, 0.4);
    // The text table, and a limit under the bias refused with a message.
    let (code, text, err) = foa(&args[..args.len() - 1], dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("peak coil (A)"), "{text}");
    let mut bad = args[..args.len() - 1].to_vec();
    let n = bad.len();
    bad[n - 1] = "0.1,0.5";
    let (code, _, err) = foa(&bad, dir.path());
    assert_ne!(code, 0);
    assert!(err.contains("bias"), "{err}");
    bad[n - 1] = "0.5,lots";
    let (code, _, err) = foa(&bad, dir.path());
    assert_ne!(code, 0);
    assert!(err.contains("'lots'"), "{err}");
}

#[test]
fn an_identified_model_file_is_tuned_for_the_instrument() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert_eq!(foa(&["generate", "--seed", "3", "--out", "x.csv"], d).0, 0);
    let (code, _, err) = foa(&["identify", "x.csv", "--out", "m.json"], d);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = foa(
        &[
            "tune",
            "--model",
            "m.json",
            "--cost",
            "bandwidth",
            "--horizon-s",
            "1",
            "--max-iterations",
            "40",
            "--json",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let file = sim_core::jig::file::ModelFile::from_json(
        &std::fs::read_to_string(d.join("m.json")).unwrap(),
    )
    .unwrap();
    let lp = file
        .model
        .thesis_loop(
            file.decoupler.unwrap_or(DecouplerChoice::Printed),
            sim_core::control::thesis_table_5_6()[0].controller,
        )
        .unwrap();
    let mut t = Tuner::new(lp, native_spec(&file.model)).unwrap();
    let r = t.tune(&START, 0, 1, |_| Flow::Continue).unwrap();
    assert_eq!(v["best"]["cost"].as_f64(), Some(r.best.cost));
    assert_eq!(v["best"]["stable"], true);
}
