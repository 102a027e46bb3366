//! Real-browser test of the files real loggers write: a semicolon-separated file with decimal
//! commas, a 100 Hz file whose time stamps jitter by ±20 µs (printed with 4 decimals) and a
//! file with absolute time stamps (t₀ = 1000 s) identify to the same fₙ and ζ as the clean
//! sample (0.1 %); a 10 MB file loads without a long task over 200 ms on the page's thread,
//! and its model comparison can be cancelled.

use fantoccini::Client;
use foa_tests::{
    artifacts_dir, click, control_idle, dist_dir, look_at, pick_file, testid_attr, testid_text,
    testid_value, wait_for, workspace_root, Driver, StaticServer,
};
use std::path::PathBuf;
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

/// The clean sample's rows: (time, x mm, y mm, i_x A), and its header comments.
fn clean_rows() -> (Vec<String>, Vec<[f64; 4]>) {
    let text = std::fs::read_to_string(workspace_root().join("public/data/x-step-0.2A.csv"))
        .expect("sample");
    let mut comments = Vec::new();
    let mut rows = Vec::new();
    for line in text.lines() {
        if line.starts_with('#') {
            comments.push(line.to_string());
        } else if let Some(Ok(v)) = line
            .split(',')
            .map(|f| f.parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .ok()
            .map(<[f64; 4]>::try_from)
        {
            rows.push(v);
        }
    }
    (comments, rows)
}

/// The variants a logger might write, each as (file name, text).
fn variants() -> Vec<(&'static str, String)> {
    let (comments, rows) = clean_rows();
    let head = comments.join("\n");
    let mut semicolon = format!("\u{feff}{head}\r\ntime_s;x_mm;y_mm;i_x_a\r\n");
    for r in &rows {
        let f: Vec<String> = r.iter().map(|v| format!("{v}").replace('.', ",")).collect();
        semicolon.push_str(&f.join(";"));
        semicolon.push_str("\r\n");
    }
    // ±20 µs of jitter printed with 4 decimals (as the user's logger) and with 5 (where the
    // jitter shows in the file).
    let jittered = |decimals: usize| {
        let mut out = format!("{head}\ntime_s,x_mm,y_mm,i_x_a\n");
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        for r in &rows {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            let t = r[0] + (u - 0.5) * 40e-6;
            out.push_str(&format!("{t:.decimals$},{},{},{}\n", r[1], r[2], r[3]));
        }
        out
    };
    let mut shifted = format!("{head}\ntime_s,x_mm,y_mm,i_x_a\n");
    for r in &rows {
        shifted.push_str(&format!("{},{},{},{}\n", 1000.0 + r[0], r[1], r[2], r[3]));
    }
    vec![
        ("logger-semicolon.csv", semicolon),
        ("logger-jitter-4dp.csv", jittered(4)),
        ("logger-jitter-5dp.csv", jittered(5)),
        ("logger-t0-1000.csv", shifted),
    ]
}

fn write_temp(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).expect("write");
    p
}

async fn load(c: &Client, path: &std::path::Path) -> String {
    pick_file(c, "ident-file", path).await;
    let name = path
        .file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .to_string();
    wait_for(&format!("{name} loaded"), T, || async {
        (testid_attr(c, "ident-state", "data-value").await? == "idle").then_some(())?;
        testid_text(c, "ident-loaded")
            .await
            .filter(|t| t.starts_with("Loaded"))
    })
    .await
}

async fn identify(c: &Client) -> (f64, f64) {
    let before = testid_attr(c, "ident-progress", "data-updates").await;
    click(c, "ident-run").await;
    wait_for("the fit", T, || async {
        (testid_attr(c, "ident-state", "data-value").await? == "idle").then_some(())?;
        let _ = &before;
        Some((
            testid_value(c, "ident-fn-hz").await?,
            testid_value(c, "ident-zeta").await?,
        ))
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn logger_files_identify_like_the_clean_one() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    look_at(&c, "ident-title").await;

    let clean = workspace_root().join("public/data/x-step-0.2A.csv");
    load(&c, &clean).await;
    let (f0, z0) = identify(&c).await;
    // The same numbers natively.
    let text = std::fs::read_to_string(&clean).expect("sample");
    let native = app::lab::load_file(&text, "x-step-0.2A.csv").expect("native read");
    let r = app::lab::fit(
        &native.experiment,
        sim_core::identify::models::ModelKind::SecondOrder,
        app::lab::FitMethod::Lm,
    )
    .expect("native fit");
    // wasm's libm and the native one differ in the last bits.
    let close = |a: f64, b: Option<f64>| b.is_some_and(|b| (a - b).abs() <= 1e-9 * b.abs());
    assert!(
        close(f0, r.natural_freq_hz),
        "{f0} vs {:?}",
        r.natural_freq_hz
    );

    let tmp = tempfile::tempdir().expect("temp dir");
    for (name, text) in variants() {
        let path = write_temp(&tmp, name, &text);
        load(&c, &path).await;
        let notes = testid_text(&c, "ident-notes").await.unwrap_or_default();
        println!("{name}: {notes}");
        let (f, z) = identify(&c).await;
        let (df, dz) = ((f - f0).abs() / f0, (z - z0).abs() / z0);
        println!(
            "{name}: fn {f} Hz (clean {f0}, {:.2e}), zeta {z} (clean {z0}, {:.2e})",
            df, dz
        );
        assert!(
            df < 1e-3 && dz < 1e-3,
            "{name}: fn {f} vs {f0}, zeta {z} vs {z0}"
        );
        // The browser reads it as the CLI and sim-core do.
        let native = app::lab::load_file(&text, name).expect("native read");
        let r = app::lab::fit(
            &native.experiment,
            sim_core::identify::models::ModelKind::SecondOrder,
            app::lab::FitMethod::Lm,
        )
        .expect("native fit");
        assert!(
            close(f, r.natural_freq_hz),
            "{name}: {f} vs {:?}",
            r.natural_freq_hz
        );
        if name.contains("t0") {
            assert!(notes.contains("shifted"), "{name}: {notes}");
        }
        if name.contains("5dp") {
            assert!(notes.contains("jitter"), "{name}: {notes}");
        }
    }
    c.close().await.expect("close");
}

/// A 10 MB logger file: 1 kHz for a long run of a lightly damped step response.
fn big_file() -> String {
    let mut out = String::from("# name: long 1 kHz run\ntime_s;x_mm;i_x_a\n");
    let (wn, zeta): (f64, f64) = (2.0 * std::f64::consts::PI * 2.08, 0.0187);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let mut k = 0u64;
    while out.len() < 10_200_000 {
        let t = k as f64 * 1e-3;
        let x = 3.7
            * (1.0 - (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin()));
        out.push_str(&format!("{t:.3};{x:.6};0,2\n").replace('.', ","));
        k += 1;
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_ten_megabyte_file_keeps_the_page_free_and_its_comparison_cancels() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    look_at(&c, "ident-title").await;
    let text = big_file();
    let mb = text.len() as f64 / 1e6;
    let tmp = tempfile::tempdir().expect("temp dir");
    let path = write_temp(&tmp, "long-run-10MB.csv", &text);
    c.execute(
        "window.__longTasks = [];
         new PerformanceObserver(l => l.getEntries().forEach(e => window.__longTasks.push(e.duration)))
           .observe({ type: 'longtask' });",
        vec![],
    )
    .await
    .expect("long-task observer");
    let t0 = std::time::Instant::now();
    let loaded = load(&c, &path).await;
    let secs = t0.elapsed().as_secs_f64();
    let longest = c
        .execute("return Math.max(0, ...window.__longTasks);", vec![])
        .await
        .expect("long tasks")
        .as_f64()
        .unwrap_or(f64::NAN);
    let notes = testid_text(&c, "ident-notes").await.unwrap_or_default();
    println!("{mb:.1} MB file read in {secs:.2} s; longest main-thread task {longest:.0} ms; {loaded}; {notes}");
    assert!(longest <= 200.0, "a long task of {longest} ms on the page");

    // Compare all models by Nelder–Mead (the slow estimator), then cancel after the first
    // fit: the page says so and the buttons work again.
    foa_tests::set_value(&c, "ident-method", "nm").await;
    click(&c, "ident-compare").await;
    wait_for("the comparison's first fit", T, || async {
        (testid_attr(&c, "ident-state", "data-value").await? == "fitting").then_some(())?;
        (testid_attr(&c, "ident-progress", "data-compare-done")
            .await?
            .parse::<usize>()
            .ok()?
            >= 1)
            .then_some(())
    })
    .await;
    click(&c, "ident-cancel").await;
    let msg = wait_for("the cancel", Duration::from_secs(10), || async {
        (testid_attr(&c, "ident-state", "data-value").await? == "idle").then_some(())?;
        testid_text(&c, "ident-error").await
    })
    .await;
    assert!(msg.to_lowercase().contains("cancel"), "{msg}");
    let done = testid_attr(&c, "ident-progress", "data-compare-done").await;
    println!("comparison cancelled after {done:?} of 5 fits: {msg}");
    foa_tests::set_value(&c, "ident-method", "lm").await;
    let (f, z) = identify(&c).await;
    println!("10 MB file: fn {f} Hz, zeta {z}");
    // The file holds its current from the first sample to the last (the step at t = 0).
    assert!((f - 2.08).abs() / 2.08 < 1e-3, "fn {f}");
    assert!((z - 0.0187).abs() / 0.0187 < 0.02, "zeta {z}");
    let fit = testid_text(&c, "ident-fit-pct").await.unwrap_or_default();
    let fit: f64 = fit.trim_end_matches(" %").parse().unwrap_or(f64::NAN);
    assert!(fit > 95.0, "fit {fit} %");
    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("files-big.png"), &shot).expect("artifact");
    c.close().await.expect("close");
}
