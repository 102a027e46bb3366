//! The `foa` binary end to end: generate synthetic experiments, identify them (real logger
//! files too), decouple, and turn bad input into a message and its documented exit status
//! (2 usage, 3 data, 4 I/O), and a closed pipe into a quiet 0.

mod common;
use common::foa;

use std::process::Command;

#[test]
fn generate_then_identify_gives_json_with_intervals() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = foa(
        &["generate", "--out", "x.csv", "--noise-mm", "0.02"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = foa(&["identify", "x.csv", "--json"], dir.path());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let fit = &v["fits"][0];
    let f = fit["natural_freq_hz"].as_f64().unwrap();
    let want = 171.2f64.sqrt() / std::f64::consts::TAU;
    assert!((f - want).abs() < 0.005 * want, "{f} Hz");
    let z = fit["damping_ratio"].as_f64().unwrap();
    assert!(
        (z - 0.4902 / (2.0 * 171.2f64.sqrt())).abs() < 0.05 * z,
        "ζ {z}"
    );
    for p in fit["parameters"].as_array().unwrap() {
        let (lo, hi, val) = (
            p["ci95_low"].as_f64().unwrap(),
            p["ci95_high"].as_f64().unwrap(),
            p["value"].as_f64().unwrap(),
        );
        assert!(lo < val && val < hi, "{p}");
    }
    assert_eq!(v["recommended"], "second-order");
}

#[test]
fn identify_all_models_and_levels() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = foa(
        &[
            "generate",
            "--kind",
            "levels",
            "--level-a",
            "0.3",
            "--duration-s",
            "25",
            "--out",
            "lv",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let files: Vec<String> = (1..=9).map(|k| format!("lv/x-level-{k}.csv")).collect();
    let mut args = vec!["identify"];
    args.extend(files.iter().map(String::as_str));
    args.extend(["--model", "all"]);
    let (code, out, err) = foa(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    for m in [
        "second-order",
        "nlink-2",
        "asm-poly-2",
        "asm-eigen-2",
        "kelvin-voigt-2",
    ] {
        assert!(out.contains(&format!("model {m}")), "{m} missing:\n{out}");
    }
    assert!(out.contains("mean ± σ over 9 experiments"), "{out}");
    assert!(out.contains("recommended:"), "{out}");
}

#[test]
fn decouple_the_printed_and_an_identified_plant() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = foa(&["decouple", "--json"], dir.path());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let d12 = v["decouplers"][0]["d"][0][1].as_f64().unwrap();
    assert!((d12 + 171.2 / 236.8).abs() < 1e-9, "{d12}");
    foa(
        &["generate", "--out", "x.csv", "--noise-mm", "0.01"],
        dir.path(),
    );
    foa(
        &[
            "generate",
            "--axis",
            "y",
            "--out",
            "y.csv",
            "--noise-mm",
            "0.01",
            "--seed",
            "2",
        ],
        dir.path(),
    );
    let (code, out, err) = foa(
        &["decouple", "--x-step", "x.csv", "--y-step", "y.csv"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("identified from the two experiments"), "{out}");
    assert!(out.contains("simple (eq 2.10)"), "{out}");
}

#[test]
fn bad_input_is_a_message_and_its_documented_status() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.csv"),
        "time_s,x_mm,i_x_a\n0,1,0.2\n0.01,oops,0.2\n",
    )
    .unwrap();
    // Data: 3, with the line and column.
    let (code, _, err) = foa(&["identify", "bad.csv"], dir.path());
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("line 3") && err.contains("x_mm"), "{err}");
    // I/O: 4.
    let (code, _, err) = foa(&["identify", "missing.csv"], dir.path());
    assert_eq!(code, 4, "{err}");
    assert!(err.contains("missing.csv"), "{err}");
    let (code, _, err) = foa(&["identify", "."], dir.path());
    assert_eq!(code, 4, "{err}");
    // Usage: 2, ours and clap's.
    let (code, _, err) = foa(&["generate", "--level-a", "5"], dir.path());
    assert_eq!(code, 2);
    assert!(err.contains("1 A"), "{err}");
    let (code, _, err) = foa(&["identify", "bad.csv", "--model", "nonsense"], dir.path());
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = foa(&["identify", "--no-such-option"], dir.path());
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = foa(&["identify"], dir.path());
    assert_eq!(code, 2, "{err}");
    let (code, out, _) = foa(&["identify", "--help"], dir.path());
    assert_eq!(code, 0);
    assert!(
        out.contains("DATA FORMAT") && out.contains("time_s"),
        "{out}"
    );
    for documented in [
        "EXIT STATUS",
        "2  usage",
        "3  data",
        "4  I/O",
        "decimal commas",
    ] {
        assert!(out.contains(documented), "{documented} missing:\n{out}");
    }
    // A fit the data cannot support is a data error: no X input in the file.
    std::fs::write(
        dir.path().join("no-input.csv"),
        "time_s,x_mm\n0,0\n0.01,1\n0.02,2\n",
    )
    .unwrap();
    let (code, _, err) = foa(&["identify", "no-input.csv"], dir.path());
    assert_eq!(code, 3, "{err}");
}

#[test]
fn files_are_capped_by_reading_and_must_be_utf8() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = b"# \xe9t\xe9\ntime_s,x_mm\n0,1\n".to_vec();
    bytes[2] = b'e';
    bytes.extend_from_slice(b"0.01,2\n0.02,\xff\n");
    std::fs::write(dir.path().join("latin1.csv"), &bytes).unwrap();
    let (code, _, err) = foa(&["identify", "latin1.csv"], dir.path());
    assert_eq!(code, 3, "{err}");
    let offset = bytes.iter().position(|b| *b == 0xe9).unwrap();
    assert!(
        err.contains("not UTF-8")
            && err.contains(&format!("byte offset {offset}"))
            && err.contains("line 1"),
        "{err}"
    );
    std::fs::write(dir.path().join("utf16.csv"), [0xFF, 0xFE, b't', 0]).unwrap();
    let (code, _, err) = foa(&["identify", "utf16.csv"], dir.path());
    assert_eq!(code, 3, "{err}");
    assert!(
        err.contains("UTF-16") && err.contains("byte offset 0"),
        "{err}"
    );
    // Over 32 MiB: refused whatever the file claims to be.
    let big = "time_s,x_mm\n".to_string() + &"0,0\n".repeat(9_000_000);
    std::fs::write(dir.path().join("big.csv"), big).unwrap();
    let (code, _, err) = foa(&["identify", "big.csv"], dir.path());
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("32 MiB"), "{err}");
}

#[cfg(unix)]
#[test]
fn endless_inputs_are_capped_by_reading() {
    let (code, _, err) = foa(&["identify", "/dev/zero"], std::path::Path::new("/"));
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("32 MiB"), "{err}");
    // A FIFO has no size to look at: a writer that never stops.
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("logger.fifo");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !matches!(made, Ok(s) if s.success()) {
        eprintln!("no mkfifo here; skipped");
        return;
    }
    let path = fifo.clone();
    let writer = std::thread::spawn(move || {
        use std::io::Write;
        let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&path) else {
            return;
        };
        let _ = f.write_all(b"time_s,x_mm\n");
        let chunk = "0,0\n".repeat(16_384);
        while f.write_all(chunk.as_bytes()).is_ok() {}
    });
    let (code, _, err) = foa(&["identify", "logger.fifo"], dir.path());
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("32 MiB"), "{err}");
    writer.join().unwrap();
}

#[test]
fn a_closed_pipe_is_a_quiet_exit() {
    use std::io::Read;
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["generate", "--duration-s", "120"][..],
        &["--help"][..],
        &["identify", "--help"][..],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_foa"))
            .args(args)
            .current_dir(dir.path())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run foa");
        // Read a line's worth, then close the pipe as `head -1` does.
        let mut first = [0u8; 16];
        let mut stdout = child.stdout.take().unwrap();
        stdout.read_exact(&mut first).unwrap();
        drop(stdout);
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

/// A deterministic value in ±1 per sample.
fn wobble(k: usize) -> f64 {
    let h = (k as u64 + 3).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
    2.0 * (h as f64 / (1u64 << 53) as f64) - 1.0
}

/// The clean file with each data row's time rewritten.
fn retime(text: &str, time: impl Fn(usize, f64) -> String) -> String {
    let mut out = String::new();
    let (mut k, mut header) = (0, false);
    for line in text.lines() {
        if line.starts_with('#') || !header {
            header |= !line.starts_with('#');
            out.push_str(line);
        } else {
            let (t, rest) = line.split_once(',').unwrap();
            out.push_str(&time(k, t.parse().unwrap()));
            out.push(',');
            out.push_str(rest);
            k += 1;
        }
        out.push('\n');
    }
    out
}

#[test]
fn logger_variants_of_the_sample_identify_like_the_sample() {
    let dir = tempfile::tempdir().unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let clean = std::fs::read_to_string(root.join("public/data/x-step-0.2A.csv")).unwrap();
    let semicolon: String = "\u{feff}".to_string()
        + &clean
            .lines()
            .map(|l| {
                if l.starts_with('#') {
                    l.to_string()
                } else {
                    l.replace(',', ";").replace('.', ",")
                }
            })
            .collect::<Vec<_>>()
            .join("\r\n");
    let files = [
        ("clean.csv", clean.clone()),
        ("semicolon.csv", semicolon),
        (
            "jitter.csv",
            retime(&clean, |k, t| {
                format!("{:.4}", t + 45e-6 + 20e-6 * wobble(k))
            }),
        ),
        ("t0.csv", retime(&clean, |_, t| format!("{}", 1000.0 + t))),
    ];
    for (name, text) in &files {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let names: Vec<&str> = files.iter().map(|f| f.0).collect();
    for method in ["lm", "nm"] {
        let mut args = vec!["identify", "--method", method, "--json"];
        args.extend(&names);
        let (code, out, err) = foa(&args, dir.path());
        assert_eq!(code, 0, "{err}");
        assert!(
            err.is_empty(),
            "JSON mode keeps the notes in the JSON: {err}"
        );
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let fits = v["fits"].as_array().unwrap();
        assert_eq!(fits.len(), 4);
        let get = |k: usize, key: &str| fits[k][key].as_f64().unwrap();
        let (f0, z0) = (get(0, "natural_freq_hz"), get(0, "damping_ratio"));
        for k in 1..4 {
            let (f, z) = (get(k, "natural_freq_hz"), get(k, "damping_ratio"));
            eprintln!(
                "{method} {}: fₙ {:+.2e}, ζ {:+.2e} relative to the clean file",
                names[k],
                f / f0 - 1.0,
                z / z0 - 1.0
            );
            assert!(
                (f / f0 - 1.0).abs() < 1e-3,
                "{method} {}: {f} vs {f0}",
                names[k]
            );
            assert!(
                (z / z0 - 1.0).abs() < 1e-3,
                "{method} {}: {z} vs {z0}",
                names[k]
            );
            assert_eq!(fits[k]["grid"]["samples"], 6001);
            assert!(!fits[k]["import_notes"].as_array().unwrap().is_empty());
        }
        assert!(fits[0]["import_notes"].as_array().unwrap().is_empty());
        assert!((fits[0]["grid"]["dt_s"].as_f64().unwrap() - 0.01).abs() < 1e-12);
        let imports = v["imports"].as_array().unwrap();
        assert_eq!(imports.len(), 4);
        let notes = |k: usize| imports[k]["notes"].to_string();
        assert!(
            notes(1).contains("Semicolon-separated with decimal commas"),
            "{}",
            notes(1)
        );
        assert!(notes(1).contains("byte-order mark"), "{}", notes(1));
        assert!(notes(2).contains("Timestamps jitter"), "{}", notes(2));
        assert!(notes(3).contains("−1000 s"), "{}", notes(3));
        assert_eq!(imports[1]["report"]["separator"], "Semicolon");
        assert_eq!(imports[1]["report"]["bom"], true);
    }
    // In text mode the notes go to standard error, one line each, named by file.
    let (code, out, err) = foa(&["identify", "t0.csv"], dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("t0.csv: Times shifted by −1000 s to start at 0."),
        "{err}"
    );
    assert!(
        out.contains("grid: 6001 samples every 0.01 s over 60 s"),
        "{out}"
    );
}

#[test]
fn tune_and_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = foa(
        &[
            "tune",
            "--cost",
            "ise",
            "--horizon-s",
            "3",
            "--decoupler",
            "none",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["best"]["stable"], true);
    assert!(v["best"]["cost"].as_f64().unwrap() > 0.0);
    assert_eq!(v["best"]["theta"].as_array().unwrap().len(), 4);
    // The printed IAE controller: unstable with the printed decoupler, reported, not hidden.
    let (code, out, err) = foa(
        &[
            "simulate",
            "--controller",
            "-534.0980,952.1692,16.1885,5.2866",
            "--duration-s",
            "3",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("stable         false"), "{out}");
    assert!(out.contains("sampled-data run"), "{out}");
    let (code, _, err) = foa(&["tune", "--start", "30,300,5,0.5"], dir.path());
    assert_eq!(code, 2);
    assert!(err.contains("unstable"), "{err}");
    let (code, _, err) = foa(&["simulate", "--controller", "1,2,3"], dir.path());
    assert_eq!(code, 2);
    assert!(err.contains("four"), "{err}");
}

#[test]
fn first_principles_data_residuals_and_the_force_law() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = foa(
        &[
            "generate",
            "--preset",
            "first-principles",
            "--level-a",
            "0.5",
            "--hold-s",
            "10",
            "--duration-s",
            "20",
            "--out",
            "fp.csv",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = foa(
        &[
            "identify",
            "fp.csv",
            "--model",
            "nlink-3",
            "--json",
            "--residuals-csv",
            "r.csv",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let scale = v["fits"][0]["parameters"][0]["value"].as_f64().unwrap();
    assert!(
        (scale - 1.0).abs() < 0.02,
        "the data are the model's own: scale {scale}"
    );
    assert!(v["fits"][0]["residual_rms_m"].as_f64().unwrap() < 1e-4);
    let csv = std::fs::read_to_string(dir.path().join("r.csv")).unwrap();
    assert!(csv.starts_with("model,experiment,time_s,measured_m,fitted_m,residual_m"));
    assert_eq!(
        csv.lines().count(),
        2002,
        "a row per sample plus the header"
    );
    let (code, _, err) = foa(
        &[
            "generate",
            "--kind",
            "levels",
            "--level-a",
            "0.4",
            "--duration-s",
            "25",
            "--out",
            "lv",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let files: Vec<String> = (1..=9).map(|k| format!("lv/x-level-{k}.csv")).collect();
    let mut args = vec!["force-law"];
    args.extend(files.iter().map(String::as_str));
    args.push("--json");
    let (code, out, err) = foa(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let law: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(law["current_a"].as_array().unwrap().len(), 9);
    assert!(law["normalised_error"].as_f64().unwrap() < 0.01);
}

#[test]
fn table_5_6_comparison_and_the_first_principles_preset() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = foa(
        &[
            "tune",
            "--compare",
            "--horizon-s",
            "1",
            "--max-iterations",
            "40",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let rows: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 5);
    for r in rows {
        assert_eq!(r["printed"]["stable"], false, "{r}");
        assert_eq!(r["tuned"]["stable"], true, "{r}");
    }
    let (code, out, err) = foa(
        &[
            "simulate",
            "--preset",
            "first-principles",
            "--controller",
            "20,100,40,400",
            "--duration-s",
            "2",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("stable         true"), "{out}");
}

#[test]
fn a_model_file_is_the_plant_of_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path();
    // `foa model` writes a preset; `--model` on it gives what `--preset` gives.
    let (code, _, err) = foa(
        &["model", "--preset", "first-principles", "--out", "fp.json"],
        p,
    );
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(p.join("fp.json")).unwrap();
    let file = sim_core::jig::ModelFile::from_json(&text).expect("a model file");
    assert_eq!(
        file.model.matching_preset(),
        Some(sim_core::jig::PresetId::FirstPrinciples)
    );
    let simulate = |plant: &[&str]| {
        let mut a = vec!["simulate", "--controller", "20,100,40,400", "--json"];
        a.extend_from_slice(plant);
        let (code, out, err) = foa(&a, p);
        assert_eq!(code, 0, "{err}");
        out
    };
    assert_eq!(
        simulate(&["--model", "fp.json"]),
        simulate(&["--preset", "first-principles"])
    );
    // An edited model (ωn² of G_XX and the cross gain changed) is a different plant: the
    // virtual jig generates from it, and simulate sees it.
    let mut m = sim_core::jig::JigModel::thesis();
    m.channels[0].stiffness_per_s2 = 230.0;
    m.channels[2].gain = 2000.0;
    let edited = sim_core::jig::ModelFile::new(m).to_json().unwrap();
    std::fs::write(p.join("edited.json"), edited).unwrap();
    assert_ne!(
        simulate(&["--model", "edited.json"]),
        simulate(&["--preset", "thesis"])
    );
    let (code, _, err) = foa(
        &[
            "generate",
            "--model",
            "edited.json",
            "--noise-mm",
            "0",
            "--out",
            "x.csv",
        ],
        p,
    );
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = foa(&["identify", "x.csv", "--json"], p);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f = v["fits"][0]["natural_freq_hz"].as_f64().unwrap();
    let want = 230.0f64.sqrt() / std::f64::consts::TAU;
    assert!((f - want).abs() < 0.005 * want, "{f} vs {want}");
    // A bad model file: a data error (3) naming the field; a missing one: I/O (4).
    let bad = text.replacen("\"length_m\": 0.12", "\"length_m\": 12.0", 1);
    std::fs::write(p.join("bad.json"), bad).unwrap();
    let (code, _, err) = foa(&["tune", "--model", "bad.json"], p);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("bad.json") && err.contains("Length"), "{err}");
    let (code, _, err) = foa(&["tune", "--model", "missing.json"], p);
    assert_eq!(code, 4, "{err}");
}

#[test]
fn a_2x2_plant_identified_from_two_files_is_a_model_file() {
    // A plant that is not the thesis's: ωn² and the cross gains changed by tens of per cent.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path();
    let mut truth = sim_core::jig::JigModel::thesis();
    truth.channels[0].stiffness_per_s2 = 220.0;
    truth.channels[3].stiffness_per_s2 = 300.0;
    truth.channels[1].gain = 2200.0;
    truth.channels[2].gain = 4200.0;
    let text = sim_core::jig::ModelFile::new(truth.clone())
        .to_json()
        .unwrap();
    std::fs::write(p.join("truth.json"), text).unwrap();
    for axis in ["x", "y"] {
        let out = format!("{axis}.csv");
        let (code, _, err) = foa(
            &[
                "generate",
                "--model",
                "truth.json",
                "--axis",
                axis,
                "--noise-mm",
                "0.02",
                "--out",
                &out,
            ],
            p,
        );
        assert_eq!(code, 0, "{err}");
    }
    let (code, _, err) = foa(
        &[
            "identify", "x.csv", "y.csv", "--plant", "2x2", "--out", "m.json",
        ],
        p,
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("model written to m.json: Identified from"),
        "{err}"
    );
    let file =
        sim_core::jig::ModelFile::from_json(&std::fs::read_to_string(p.join("m.json")).unwrap())
            .expect("the model file reads back");
    assert_eq!(file.decoupler, Some(sim_core::jig::DecouplerChoice::Simple));
    for (got, want) in file.model.channels.iter().zip(&truth.channels) {
        assert!(
            (got.stiffness_per_s2 - want.stiffness_per_s2).abs() < 0.02 * want.stiffness_per_s2,
            "{got:?} vs {want:?}"
        );
        assert!(
            (got.gain - want.gain).abs() < 0.05 * want.gain,
            "{got:?} vs {want:?}"
        );
    }
    let sim_core::jig::model::Origin::Identified(id) = &file.model.provenance.origin else {
        panic!("{:?}", file.model.provenance)
    };
    assert_eq!(id.channels.len(), 4);
    // The decoupler of that plant: eq 2.10 from the fitted numbers.
    let (code, out, err) = foa(&["decouple", "--model", "m.json", "--json"], p);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let simple = v["decouplers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| {
            d["form"]
                .as_str()
                .is_some_and(|f| f.to_lowercase().contains("simple"))
        })
        .expect("the simple decoupler");
    let ch = &file.model.channels;
    let dc = |k: usize| ch[k].gain / ch[k].stiffness_per_s2;
    let d12 = simple["d"][0][1].as_f64().unwrap();
    let d21 = simple["d"][1][0].as_f64().unwrap();
    assert!((d12 + dc(2) / dc(0)).abs() < 1e-9, "{d12}");
    assert!((d21 + dc(1) / dc(3)).abs() < 1e-9, "{d21}");
    // Usage errors: two files without 2x2, a model other than second order.
    let (code, _, _) = foa(&["identify", "x.csv", "y.csv", "--out", "n.json"], p);
    assert_eq!(code, 2);
    let (code, _, _) = foa(
        &["identify", "x.csv", "--model", "nlink-2", "--out", "n.json"],
        p,
    );
    assert_eq!(code, 2);
}
