//! Real logger files: the clean sample experiment and the variants loggers write (semicolons
//! with decimal commas, jittering timestamps printed with four decimals, absolute times) are
//! identified alike; a 10 MB file parses quickly.

#![cfg(not(target_arch = "wasm32"))]

use sim_core::identify::data::{parse_experiment_report, ImportOptions, ParsedExperiment};
use sim_core::identify::fit::{fit_experiment, FitOptions, Method};
use sim_core::identify::models::ModelKind;

const CLEAN: &str = include_str!("../../public/data/x-step-0.2A.csv");

/// A deterministic value in ±1 per sample.
fn wobble(k: usize) -> f64 {
    let h = (k as u64 + 7).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
    2.0 * (h as f64 / (1u64 << 53) as f64) - 1.0
}

/// Rewrites every data row's time with `time(k, t)` (k the row index, t its time).
fn retime(text: &str, time: impl Fn(usize, f64) -> String) -> String {
    let mut out = String::new();
    let mut k = 0;
    let mut header = false;
    for line in text.lines() {
        if line.starts_with('#') || !header {
            header |= !line.starts_with('#');
            out.push_str(line);
        } else {
            let (t, rest) = line.split_once(',').expect("a data row");
            let t: f64 = t.parse().expect("a time");
            out.push_str(&time(k, t));
            out.push(',');
            out.push_str(rest);
            k += 1;
        }
        out.push('\n');
    }
    out
}

/// The file as a European spreadsheet writes it: semicolons and decimal commas, CRLF.
fn semicolon_decimal_comma(text: &str) -> String {
    text.lines()
        .map(|l| {
            if l.starts_with('#') {
                l.to_string()
            } else {
                l.replace(',', ";").replace('.', ",")
            }
        })
        .collect::<Vec<_>>()
        .join("\r\n")
}

/// The variants of the clean file, by name.
pub fn variants(clean: &str) -> Vec<(&'static str, String)> {
    vec![
        ("semicolon/decimal comma", semicolon_decimal_comma(clean)),
        (
            "±20 µs jitter, 4 decimals",
            // 45 µs off the printed grid, so the jitter shows in the fourth decimal.
            retime(clean, |k, t| {
                format!("{:.4}", t + 45e-6 + 20e-6 * wobble(k))
            }),
        ),
        (
            "t₀ = 1000 s",
            retime(clean, |_, t| format!("{}", 1000.0 + t)),
        ),
    ]
}

fn parse(text: &str) -> ParsedExperiment {
    match parse_experiment_report(text, "x-step", &ImportOptions::default()) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn variants_of_the_sample_file_identify_alike() {
    let clean = parse(CLEAN);
    assert!(
        clean.report.notes().is_empty(),
        "{:?}",
        clean.report.notes()
    );
    let all: Vec<(&str, ParsedExperiment)> = std::iter::once(("clean", clean))
        .chain(variants(CLEAN).into_iter().map(|(n, t)| (n, parse(&t))))
        .collect();
    for method in [Method::LevenbergMarquardt, Method::NelderMead] {
        let opts = FitOptions {
            method,
            ..FitOptions::default()
        };
        let fits: Vec<(f64, f64)> = all
            .iter()
            .map(|(name, p)| {
                let r = fit_experiment(&p.experiment, ModelKind::SecondOrder, &opts)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                assert_eq!(r.grid.samples, 6001, "{name}");
                assert!((r.grid.dt_s - 0.01).abs() < 1e-7, "{name}: {:?}", r.grid);
                (r.natural_freq_hz.expect("fₙ"), r.damping_ratio.expect("ζ"))
            })
            .collect();
        let (f0, z0) = fits[0];
        for ((name, p), (f, z)) in all.iter().zip(&fits).skip(1) {
            println!(
                "{method:?} {name}: fₙ {f:.6} Hz ({:+.2e}), ζ {z:.6} ({:+.2e}); notes {:?}",
                f / f0 - 1.0,
                z / z0 - 1.0,
                p.report.notes()
            );
            assert!(
                (f / f0 - 1.0).abs() < 1e-3,
                "{method:?} {name}: fₙ {f} vs {f0}"
            );
            assert!(
                (z / z0 - 1.0).abs() < 1e-3,
                "{method:?} {name}: ζ {z} vs {z0}"
            );
            assert!(
                !p.report.notes().is_empty(),
                "{name}: a note says what was read"
            );
        }
    }
}

/// A logger file of about 10 MB: 300,000 rows at 1 kHz with three channels.
fn ten_megabytes() -> String {
    let mut s = String::from("# logger\ntime_s;x_mm;y_mm;i_x_a\n");
    let mut k = 0usize;
    while s.len() < 10_000_000 {
        let t = 1000.0 + k as f64 * 1e-3 + 2e-6 * wobble(k);
        let x = 1.5 * (1.0 - (-0.3 * t).exp() * (13.0 * t).cos());
        let row = format!(
            "{t:.4};{x:.5};{:.5};{}\n",
            0.1 * x,
            if k < 150_000 { "0,2" } else { "0" }
        );
        s.push_str(&row.replace('.', ","));
        k += 1;
    }
    s
}

#[test]
fn a_ten_megabyte_file_parses() {
    let text = ten_megabytes();
    let t0 = std::time::Instant::now();
    let p = parse(&text);
    let elapsed = t0.elapsed();
    println!(
        "{:.1} MB, {} rows in {:.0} ms: {:?}",
        text.len() as f64 / 1e6,
        p.report.rows,
        elapsed.as_secs_f64() * 1e3,
        p.report.notes()
    );
    assert!(p.report.rows > 250_000);
    assert!(p.experiment.len() <= sim_core::identify::data::MAX_FIT_SAMPLES);
    assert!(p.report.decimation.is_some() && p.report.decimal_comma);
    assert!(p.experiment.uniform_dt_s().is_some());
}

/// The timing of the 10 MB parse in an optimised build (`cargo test --release -p sim-core
/// --test real_files -- --ignored --nocapture`): best of five.
#[test]
#[ignore]
fn ten_megabyte_parse_time() {
    let text = ten_megabytes();
    let best = (0..5)
        .map(|_| {
            let t0 = std::time::Instant::now();
            let p = parse(&text);
            assert!(p.report.rows > 250_000);
            t0.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    println!("10 MB logger file: best of 5 parses {:.0} ms", best * 1e3);
    assert!(best < 1.0, "{best} s");
}
