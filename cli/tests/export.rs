//! `foa export` end to end: the generated C compiled with the system `cc` and run on a step
//! matches sim-core's difference equation to 1e-9 (floating point) and bit for bit (Q15,
//! whose error against floating point stays within the reported bound); the Rust and Python
//! exports are written; the sampled-data report and rate warnings reach the JSON.

mod common;
use common::foa;

use sim_core::control::digital::{
    CoefficientWord, DiscreteController, Discretisation, Q15Controller,
};
use std::path::Path;
use std::process::Command;

const IAE: &str = "-534.0980,952.1692,16.1885,5.2866";
/// A test program: `samples` samples of a step of `step_m` through the X controller,
/// floating point and Q15.
fn harness(prefix: &str, step_m: f64, samples: usize) -> String {
    format!(
        "#include <stdio.h>\n#include \"{prefix}.h\"\nint main(void)\n{{\n    \
         {prefix}_state s;\n    {prefix}_q15_state q;\n    int k;\n    \
         {prefix}_init(&s);\n    {prefix}_q15_init(&q);\n    \
         for (k = 0; k < {samples}; k++) {{\n        \
         double u = {prefix}_step(&{prefix}_x, &s, {step_m:e});\n        \
         int16_t uq = {prefix}_q15_step(&{prefix}_q15_x, &q, {prefix}_q15_from_m({step_m:e}));\n        \
         printf(\"%.17g %d\\n\", u, (int)uq);\n    }}\n    return 0;\n}}\n"
    )
}

fn have_cc() -> bool {
    Command::new("cc").arg("--version").output().is_ok()
}

fn run_c(dir: &Path, prefix: &str, step_m: f64, samples: usize) -> Vec<(f64, i16)> {
    std::fs::write(dir.join("main.c"), harness(prefix, step_m, samples)).unwrap();
    let out = Command::new("cc")
        .current_dir(dir)
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-ffp-contract=off",
            "main.c",
            &format!("{prefix}.c"),
            "-o",
            "step",
            "-lm",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Command::new(dir.join("step")).output().unwrap();
    assert!(run.status.success());
    String::from_utf8(run.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            let mut it = l.split_whitespace();
            (
                it.next().unwrap().parse().unwrap(),
                it.next().unwrap().parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn generated_c_matches_the_discrete_simulation() {
    if !have_cc() {
        eprintln!("SKIPPED: no system `cc` on PATH, the generated C was not compiled");
        return;
    }
    for (method, extra, bits) in [
        ("tustin", vec!["--prewarp-hz", "3"], "32"),
        ("tustin", vec![], "16"),
        ("zoh", vec![], "32"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let mut args = vec![
            "export",
            "--controller",
            IAE,
            "--decoupler",
            "none",
            "--rate-hz",
            "100",
            "--method",
            method,
            "--format",
            "c",
            "--coefficient-bits",
            bits,
            "--prefix",
            "bench",
            "--out",
            "bench.c",
            "--json",
        ];
        args.extend(extra.iter().copied());
        let (code, out, err) = foa(&args, dir.path());
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let ctrl: DiscreteController =
            serde_json::from_value(v["report"]["controllers"][0].clone()).unwrap();
        // The JSON's controller is sim-core's.
        let theta = [-534.0980, 952.1692, 16.1885, 5.2866];
        let lp = sim_core::jig::JigModel::thesis()
            .thesis_loop(
                sim_core::jig::DecouplerChoice::Printed,
                sim_core::control::LeadLag {
                    a1: theta[0],
                    a2: theta[1],
                    a3: theta[2],
                    a4: theta[3],
                },
            )
            .unwrap();
        let m = match (method, extra.is_empty()) {
            ("zoh", _) => Discretisation::Zoh,
            (_, true) => Discretisation::Tustin { prewarp_hz: None },
            _ => Discretisation::Tustin {
                prewarp_hz: Some(3.0),
            },
        };
        let want = lp.discrete_controllers(0.01, m).unwrap();
        assert_eq!(ctrl, want[0]);
        let word = if bits == "16" {
            CoefficientWord::I16
        } else {
            CoefficientWord::I32
        };
        let q = Q15Controller::new(&ctrl, 0.02, 1.0, word).unwrap();
        // The step of the reported Q15 error: the C must reproduce that error.
        let report = q.report(&ctrl, None).unwrap();
        let (step_m, samples) = (report.step_amplitude_m, report.samples);
        let rows = run_c(dir.path(), "bench", step_m, samples);
        assert_eq!(rows.len(), samples);
        let float = ctrl.step_response(step_m, samples);
        let mut qs = q.state();
        let e_q = q.quantise_input(step_m);
        let mut max_float = 0.0f64;
        let mut max_q15 = 0.0f64;
        for (k, ((u_c, uq_c), u)) in rows.iter().zip(&float).enumerate() {
            max_float = max_float.max((u_c - u).abs());
            let uq = q.step(&mut qs, e_q);
            assert_eq!(*uq_c, uq, "Q15 sample {k}: C {uq_c}, sim-core {uq}");
            max_q15 = max_q15.max((q.output_a(*uq_c) - u).abs());
        }
        assert!(max_float <= 1e-9, "{method}: C vs sim-core {max_float:e}");
        // The C's Q15 error against the floating point is the reported one (the JSON's too).
        let json_err = v["q15"][0]["max_step_error_a"].as_f64().unwrap();
        assert_eq!(json_err, report.max_step_error_a);
        assert!(
            max_q15 <= report.max_step_error_a * (1.0 + 1e-9),
            "{method} {bits}: {max_q15} vs reported {}",
            report.max_step_error_a
        );
        eprintln!(
            "{method} {:?} {bits}-bit: C vs sim-core {max_float:e}, Q15 error {max_q15:e} A (reported {:e} A)",
            extra,
            report.max_step_error_a
        );
    }
}

#[test]
fn rust_and_python_exports_and_rate_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = foa(
        &[
            "export",
            "--controller",
            IAE,
            "--decoupler",
            "none",
            "--format",
            "rust",
            "--out",
            "ctrl.rs",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("sampled"), "{out}");
    let rs = std::fs::read_to_string(dir.path().join("ctrl.rs")).unwrap();
    assert!(rs.contains("pub fn step(&mut self, e_m: f64) -> f64"));
    let (code, _, err) = foa(
        &[
            "export",
            "--controller",
            IAE,
            "--decoupler",
            "none",
            "--format",
            "python",
            "--rate-hz",
            "4",
            "--out",
            "loop.py",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("warning:"), "a 4 Hz rate warns: {err}");
    let py = std::fs::read_to_string(dir.path().join("loop.py")).unwrap();
    assert!(py.contains("import control as ct"));
    // A model file: the printed preset as JSON builds the same loop as --preset.
    let preset = sim_core::jig::ModelFile::new(sim_core::jig::JigModel::thesis())
        .to_json()
        .unwrap();
    std::fs::write(dir.path().join("m.json"), preset).unwrap();
    let run = |extra: &[&str]| {
        let mut a = vec![
            "export",
            "--controller",
            IAE,
            "--format",
            "rust",
            "--out",
            "m.rs",
            "--json",
        ];
        a.extend_from_slice(extra);
        let (code, out, err) = foa(&a, dir.path());
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        v["report"].clone()
    };
    assert_eq!(run(&["--model", "m.json"]), run(&[]));
    // Bad arguments are usage errors; a bad model file is a data error.
    for bad in [
        vec!["--rate-hz", "0"],
        vec!["--prewarp-hz", "60"],
        vec!["--prefix", "9x"],
        vec!["--coefficient-bits", "8"],
    ] {
        let mut a = vec!["export", "--controller", IAE, "--out", "x.c"];
        a.extend(bad.iter().copied());
        let (code, _, err) = foa(&a, dir.path());
        assert_eq!(code, 2, "{bad:?}: {err}");
    }
    std::fs::write(dir.path().join("bad.json"), "{\"version\": 1}").unwrap();
    let (code, _, _) = foa(
        &[
            "export",
            "--controller",
            IAE,
            "--model",
            "bad.json",
            "--out",
            "x.c",
        ],
        dir.path(),
    );
    assert_eq!(code, 3);
}
