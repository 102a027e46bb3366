//! `foa generate --kind sweep` and `foa identify --frequency-domain` end to end.

mod common;
use common::foa;

#[test]
fn a_generated_sweep_is_identified_in_the_frequency_domain() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = foa(
        &[
            "generate", "--kind", "sweep", "--out", "s.csv", "--seed", "4",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(dir.path().join("s.csv")).unwrap();
    assert!(
        csv.contains("# name: X sweep 0.05 A 0.2 to 10 Hz (synthetic)"),
        "{csv:.200}"
    );
    assert_eq!(csv.lines().filter(|l| !l.starts_with('#')).count(), 6002);
    let (code, out, err) = foa(
        &[
            "identify",
            "s.csv",
            "--frequency-domain",
            "--json",
            "--etfe-points",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let fit = &v["fits"][0];
    assert_eq!(fit["model"], "second-order");
    assert_eq!(fit["domain"], "frequency");
    let f = fit["natural_freq_hz"].as_f64().unwrap();
    let want = 171.2f64.sqrt() / std::f64::consts::TAU;
    assert!((f - want).abs() < 0.005 * want, "{f} Hz");
    let z = fit["damping_ratio"].as_f64().unwrap();
    assert!(
        (z - 0.4902 / (2.0 * 171.2f64.sqrt())).abs() < 0.15 * z,
        "ζ {z}"
    );
    for (p, truth) in fit["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .zip([3.197, 0.4902, 171.2])
    {
        let (lo, hi, val) = (
            p["ci95_low"].as_f64().unwrap(),
            p["ci95_high"].as_f64().unwrap(),
            p["value"].as_f64().unwrap(),
        );
        assert!(lo < val && val < hi, "{p}");
        assert!((val - truth).abs() < 0.05 * truth, "{p}");
        // A label a person reads beside the name a program reads.
        assert_eq!(
            p["label"],
            sim_core::identify::models::ModelKind::param_label(p["name"].as_str().unwrap())
        );
        assert!(p["label"].as_str().unwrap().contains('('), "{p}");
    }
    assert!(fit["freq_fit_percent"].as_f64().unwrap() > 90.0, "{fit}");
    assert!(fit["bins_used"].as_u64().unwrap() > 50, "{fit}");
    let points = fit["etfe"].as_array().unwrap();
    assert_eq!(points.len(), 1024);
    let used: Vec<_> = points.iter().filter(|p| p["used"] == true).collect();
    assert_eq!(used.len() as u64, fit["bins_used"].as_u64().unwrap());
    for p in &used {
        let c = p["coherence"].as_f64().unwrap();
        assert!((0.8..=1.0).contains(&c), "{p}");
        assert!(p["magnitude"].as_f64().unwrap() > 0.0, "{p}");
        assert!(p["fitted_etfe_magnitude"].as_f64().unwrap() > 0.0, "{p}");
    }
    // Without --etfe-points the points are left out; the text form names the fit.
    let (code, out, _) = foa(
        &["identify", "s.csv", "--frequency-domain", "--json"],
        dir.path(),
    );
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["fits"][0]["etfe"].is_null());
    let (code, out, err) = foa(
        &[
            "identify",
            "s.csv",
            "--frequency-domain",
            "--segments",
            "3",
            "--residuals-csv",
            "r.csv",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("fitted in the frequency domain") && out.contains("95% CI"),
        "{out}"
    );
    let r = std::fs::read_to_string(dir.path().join("r.csv")).unwrap();
    assert_eq!(r.lines().count(), 6002);
}

#[test]
fn a_shaped_sweep_is_generated_and_identified() {
    // The printed channel without its cross channels (a sweep shaped from G_XX alone would
    // drive the printed G_YX hard at its own 3.1 Hz resonance): 0.01 A at the resonance,
    // up to 1 A away from it.
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "generate",
        "--preset",
        "uncoupled",
        "--kind",
        "sweep",
        "--resonance-hz",
        "2.08",
        "--damping-ratio",
        "0.0187",
        "--seed",
        "3",
        "--out",
        "s.csv",
    ];
    let (code, _, err) = foa(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(dir.path().join("s.csv")).unwrap();
    assert!(
        csv.contains("# name: X shaped sweep 0.01 A 0.2 to 10 Hz (synthetic)"),
        "{csv:.200}"
    );
    // The current is turned down at the resonance and up to 1 A away from it.
    let currents: Vec<(f64, f64)> = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[3])
        })
        .collect();
    let peak = |from: f64, to: f64| {
        currents
            .iter()
            .filter(|(t, _)| (from..to).contains(t))
            .map(|(_, i)| i.abs())
            .fold(0.0, f64::max)
    };
    // f(t) = 0.2·50^(t/50): 2.08 Hz at 29.9 s.
    assert!(peak(29.8, 30.0) < 0.0115, "{}", peak(29.8, 30.0));
    // At the start r = 0.1: 0.01·|D|/(2ζ) = 0.26 A.
    assert!((0.25..0.27).contains(&peak(0.0, 5.0)), "{}", peak(0.0, 5.0));
    assert!(peak(45.0, 50.0) > 0.9 && peak(0.0, 60.0) <= 1.0);
    let (code, out, err) = foa(
        &["identify", "s.csv", "--frequency-domain", "--json"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    for (p, truth) in v["fits"][0]["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .zip([3.197, 0.4902, 171.2])
    {
        let val = p["value"].as_f64().unwrap();
        assert!((val - truth).abs() < 0.01 * truth, "{p}");
    }
    assert!(
        v["fits"][0]["record_bins_used"].as_u64().unwrap() > 400,
        "{out:.400}"
    );
    // On the printed plant the same sweep takes the tip out of the aperture: a message.
    let printed: Vec<&str> = std::iter::once("generate")
        .chain(args[3..].iter().copied())
        .collect();
    let (code, _, err) = foa(&printed, dir.path());
    assert_eq!(code, 2);
    assert!(err.contains("aperture"), "{err}");
    // A damping ratio without a resonance is refused by the argument parser.
    let (code, _, err) = foa(
        &["generate", "--kind", "sweep", "--damping-ratio", "0.02"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
}

#[test]
fn bad_sweep_requests_are_messages() {
    let dir = tempfile::tempdir().unwrap();
    // Too much current at the resonance; a band above the Nyquist frequency: usage (2).
    let (code, _, err) = foa(
        &["generate", "--kind", "sweep", "--level-a", "0.3"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("aperture"), "{err}");
    let (code, _, err) = foa(
        &["generate", "--kind", "sweep", "--f1-hz", "60"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("Nyquist"), "{err}");
    foa(
        &["generate", "--kind", "sweep", "--out", "s.csv"],
        dir.path(),
    );
    for args in [
        &[
            "identify",
            "s.csv",
            "--frequency-domain",
            "--model",
            "nlink-2",
        ][..],
        &["identify", "s.csv", "--frequency-domain", "--method", "nm"],
        &["identify", "s.csv", "--frequency-domain", "--segments", "1"],
        &[
            "identify",
            "s.csv",
            "--frequency-domain",
            "--min-coherence",
            "2",
        ],
        &["identify", "s.csv", "--etfe-points"],
    ] {
        let (code, _, err) = foa(args, dir.path());
        assert_eq!(code, 2, "{args:?}: {err}");
    }
    // A step record has too little coherent power to fit in the frequency domain: data (3).
    foa(
        &[
            "generate",
            "--out",
            "x.csv",
            "--duration-s",
            "10",
            "--hold-s",
            "5",
        ],
        dir.path(),
    );
    let (code, _, err) = foa(
        &["identify", "x.csv", "--frequency-domain", "--input", "y"],
        dir.path(),
    );
    assert_eq!(code, 3, "{err}");
}

#[test]
fn a_sweep_fit_is_written_as_the_plant_of_a_model_file() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = foa(
        &[
            "generate", "--kind", "sweep", "--out", "s.csv", "--seed", "4",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = foa(
        &[
            "identify",
            "s.csv",
            "--frequency-domain",
            "--out",
            "m.json",
            "--plant",
            "both",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("model written to m.json"), "{err}");
    let file = sim_core::jig::ModelFile::from_json(
        &std::fs::read_to_string(dir.path().join("m.json")).unwrap(),
    )
    .expect("the model file reads");
    let sim_core::jig::model::Origin::Identified(id) = &file.model.provenance.origin else {
        panic!("{:?}", file.model.provenance)
    };
    assert_eq!(
        id.estimator,
        sim_core::jig::model::Estimator::FrequencyDomain
    );
    // Both direct channels are the sweep's fit: ωn² near the printed plant's 171.2 s⁻².
    for k in [0, 3] {
        let w2 = file.model.channels[k].stiffness_per_s2;
        assert!((w2 - 171.2).abs() < 0.05 * 171.2, "{w2}");
    }
    assert_eq!(file.model.channels[0], file.model.channels[3]);
    // A 2×2 plant needs two step files, not a sweep.
    let (code, _, err) = foa(
        &[
            "identify",
            "s.csv",
            "--frequency-domain",
            "--out",
            "m2.json",
            "--plant",
            "2x2",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("two step files"), "{err}");
}
