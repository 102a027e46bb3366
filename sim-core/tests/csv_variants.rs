//! Property tests of the experiment parser on the files real loggers write: random valid data
//! written in random styles (separator, decimal comma, byte-order mark, CRLF, comments,
//! jittering and absolute timestamps) parses to the same numbers as the plain file; random
//! damaged text is an error, never a panic.
//!
//! Cases per property: `FOA_CSV_CASES` (default 200, for CI in debug). The long run:
//! `FOA_CSV_CASES=1000000 cargo test --release -p sim-core --test csv_variants`.

#![cfg(not(target_arch = "wasm32"))]

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use sim_core::identify::data::{parse_experiment_report, ImportOptions, MAX_FIT_SAMPLES};

fn cases() -> u32 {
    std::env::var("FOA_CSV_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200)
}

fn runner() -> TestRunner {
    TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    })
}

/// Random valid data: the sample interval, the number of decimals of the values, and rows
/// of x (mm), optionally y (cm) and the X current (A).
#[derive(Debug, Clone)]
struct Data {
    dt: f64,
    decimals: usize,
    y: bool,
    input: bool,
    rows: Vec<(f64, f64, f64)>,
}

/// How the file is written.
#[derive(Debug, Clone)]
struct Style {
    sep: char,
    decimal_comma: bool,
    bom: bool,
    crlf: bool,
    /// Comment lines before the header, and after which rows one more comes.
    comments_before: usize,
    comment_after: Option<usize>,
    /// Jitter as a fraction of dt, one value in ±1 per row.
    jitter: f64,
    wobble: Vec<f64>,
    t0: f64,
    name: bool,
}

fn data() -> impl Strategy<Value = Data> {
    (
        prop_oneof![Just(0.001), Just(0.01), Just(0.02), Just(0.1), 1e-3f64..1.0],
        0usize..7,
        any::<bool>(),
        any::<bool>(),
        prop::collection::vec((-100.0f64..100.0, -10.0f64..10.0, -1.0f64..1.0), 3..60),
    )
        .prop_map(|(dt, decimals, y, input, rows)| Data {
            dt,
            decimals,
            y,
            input,
            rows,
        })
}

fn style() -> impl Strategy<Value = Style> {
    (
        prop_oneof![Just(','), Just(';'), Just('\t')],
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        0usize..3,
        prop::option::of(0usize..60),
        prop_oneof![Just(0.0), 0.0f64..0.025],
        prop::collection::vec(-1.0f64..1.0, 60),
        prop_oneof![Just(0.0), 0.0f64..10_000.0, Just(1000.0)],
        any::<bool>(),
    )
        .prop_map(
            |(sep, dc, bom, crlf, comments_before, comment_after, jitter, wobble, t0, name)| {
                Style {
                    sep,
                    decimal_comma: dc && sep != ',',
                    bom,
                    crlf,
                    comments_before,
                    comment_after,
                    jitter,
                    wobble,
                    t0,
                    name,
                }
            },
        )
}

/// The plain file: commas, times k·dt exactly, no comments.
fn plain(d: &Data) -> String {
    let mut s = header(d, ',');
    s.push('\n');
    for (k, r) in d.rows.iter().enumerate() {
        s.push_str(&row(d, format!("{}", k as f64 * d.dt), r, ',', false));
        s.push('\n');
    }
    s
}

fn header(d: &Data, sep: char) -> String {
    let mut h = vec!["time_s", "x_mm"];
    if d.y {
        h.push("y_cm");
    }
    if d.input {
        h.push("i_x_a");
    }
    h.join(&sep.to_string())
}

fn row(d: &Data, time: String, r: &(f64, f64, f64), sep: char, comma: bool) -> String {
    let p = d.decimals;
    let mut f = vec![time, format!("{:.p$}", r.0)];
    if d.y {
        f.push(format!("{:.p$}", r.1));
    }
    if d.input {
        f.push(format!("{:.p$}", r.2));
    }
    let line = f.join(&sep.to_string());
    if comma {
        line.replace('.', ",")
    } else {
        line
    }
}

/// The same data in `style`.
fn styled(d: &Data, st: &Style) -> String {
    let nl = if st.crlf { "\r\n" } else { "\n" };
    let mut s = String::new();
    if st.bom {
        s.push('\u{feff}');
    }
    if st.name {
        s.push_str("# name: styled");
        s.push_str(nl);
    }
    for _ in 0..st.comments_before {
        s.push_str("# logger 1.0; channels: x, y");
        s.push_str(nl);
    }
    s.push_str(&header(d, st.sep));
    s.push_str(nl);
    // Times to 0.1 % of dt.
    let decimals = (3.0 - d.dt.log10()).ceil().max(0.0) as usize;
    for (k, r) in d.rows.iter().enumerate() {
        let t = st.t0 + k as f64 * d.dt + st.jitter * d.dt * st.wobble[k];
        s.push_str(&row(
            d,
            format!("{t:.decimals$}"),
            r,
            st.sep,
            st.decimal_comma,
        ));
        s.push_str(nl);
        if st.comment_after == Some(k) {
            s.push_str("# a note in the middle");
            s.push_str(nl);
        }
    }
    s
}

#[test]
fn styled_files_parse_to_the_numbers_of_the_plain_file() {
    runner()
        .run(&(data(), style()), |(d, st)| {
            let opts = ImportOptions::default();
            let want = parse_experiment_report(&plain(&d), "plain", &opts)
                .map_err(|e| TestCaseError::fail(format!("plain: {e}")))?;
            prop_assert!(want.report.notes().is_empty(), "{:?}", want.report.notes());
            let text = styled(&d, &st);
            let got = parse_experiment_report(&text, "plain", &opts)
                .map_err(|e| TestCaseError::fail(format!("{e}\n{text:?}")))?;
            let (a, b) = (&want.experiment, &got.experiment);
            prop_assert_eq!(&b.name, if st.name { "styled" } else { "plain" });
            // The values exactly (the same digits), the times on a grid within the jitter.
            prop_assert_eq!(&a.x_m, &b.x_m);
            prop_assert_eq!(&a.y_m, &b.y_m);
            prop_assert_eq!(&a.input_x, &b.input_x);
            prop_assert_eq!(a.len(), b.len());
            let dt = b
                .uniform_dt_s()
                .ok_or_else(|| TestCaseError::fail("not uniform"))?;
            // Jitter of up to 2.5 % of dt moves the fitted dt by as much for three rows, and a
            // time by twice that at most.
            prop_assert!((dt - d.dt).abs() <= 0.03 * d.dt, "dt {} vs {}", dt, d.dt);
            for (ta, tb) in a.t_s.iter().zip(&b.t_s) {
                prop_assert!((ta - tb).abs() <= 0.1 * d.dt, "{} vs {}", ta, tb);
            }
            if st.jitter == 0.0 && st.t0 == 0.0 {
                for (ta, tb) in a.t_s.iter().zip(&b.t_s) {
                    prop_assert!((ta - tb).abs() <= 1e-3 * d.dt, "{} vs {}", ta, tb);
                }
            }
            let r = &got.report;
            prop_assert_eq!(r.bom, st.bom);
            prop_assert_eq!(r.crlf, st.crlf);
            prop_assert_eq!(r.decimal_comma, st.decimal_comma && text.contains(','));
            prop_assert_eq!(r.rows, d.rows.len());
            prop_assert!(r.resampling.is_none(), "{:?}", r);
            Ok(())
        })
        .expect("styled files read as the plain one");
}

/// Damaged text built from the pieces of real files.
fn damaged() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        Just(","),
        Just(";"),
        Just("\t"),
        Just("\""),
        Just("\n"),
        Just("\r\n"),
        Just("\r"),
        Just("#"),
        Just("# name: x"),
        Just("\u{feff}"),
        Just(" "),
        Just("time_s"),
        Just("x_mm"),
        Just("y_cm"),
        Just("raw_x"),
        Just("i_x_a"),
        Just("u_y"),
        Just("0"),
        Just("0,5"),
        Just("1.5"),
        Just("-2"),
        Just("1e308"),
        Just("1e-300"),
        Just("NaN"),
        Just("inf"),
        Just("1.2,3"),
        Just("1000"),
        Just("0.01"),
        Just("0,01"),
        Just("é"),
    ];
    prop::collection::vec(piece, 0..120).prop_map(|p| p.concat())
}

/// Text with a good header and rows of random numbers, times perhaps irregular.
fn irregular() -> impl Strategy<Value = String> {
    (
        prop_oneof![Just(","), Just(";"), Just("\t")],
        prop::collection::vec((0.0f64..3.0, -5.0f64..5.0), 2..80),
    )
        .prop_map(|(sep, rows)| {
            let mut s = format!("time_s{sep}x_mm\n");
            let mut t = 0.0;
            for (dt, x) in rows {
                t += dt;
                s.push_str(&format!("{t:.3}{sep}{x}\n"));
            }
            s
        })
}

fn holds(text: &str) -> Result<(), TestCaseError> {
    match parse_experiment_report(text, "fuzz", &ImportOptions::default()) {
        Ok(p) => {
            let e = &p.experiment;
            prop_assert!(e.len() >= 2 && e.len() <= MAX_FIT_SAMPLES);
            prop_assert!(e.validate().is_ok());
            prop_assert!(e.uniform_dt_s().is_some(), "{:?}", e.t_s);
            prop_assert_eq!(e.t_s[0], 0.0);
            prop_assert_eq!(p.report.grid.samples, e.len());
            prop_assert!(!p.report.notes().iter().any(|n| n.is_empty()));
        }
        Err(sim_core::SimError::Data { message, .. }) => prop_assert!(!message.is_empty()),
        Err(other) => prop_assert!(false, "unexpected error kind {:?}", other),
    }
    Ok(())
}

#[test]
fn damaged_files_are_errors_never_panics() {
    runner()
        .run(&damaged(), |text| holds(&text))
        .expect("the parser held");
    runner()
        .run(&irregular(), |text| holds(&text))
        .expect("the parser held on irregular times");
}
