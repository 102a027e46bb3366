//! Real-browser test of the identification flow, as a person would take it: pick a sample
//! dataset, identify, read the parameters (checked against sim-core run natively on the same
//! file), then load a broken CSV and see a message while the loaded data stay.

use fantoccini::{Client, Locator};
use foa_tests::{
    artifacts_dir, click, dist_dir, set_value, testid_attr, testid_text, wait_for, workspace_root,
    Driver, StaticServer,
};
use sim_core::identify::data::{parse_experiment, ImportOptions};
use sim_core::identify::fit::{fit_experiment, FitOptions, Method};
use sim_core::identify::models::ModelKind;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

async fn canvas_ink(c: &Client, testid: &str) -> u64 {
    let js = format!(
        "const c = document.querySelector(\"[data-testid='{testid}']\");
         if (!c) return 0;
         const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
         let ink = 0;
         for (let i = 0; i < d.length; i += 4) {{ if (d[i] < 200 || d[i+1] < 200 || d[i+2] < 200) ink++; }}
         return ink;"
    );
    c.execute(&js, vec![])
        .await
        .ok()
        .and_then(|v| v.as_u64())
        .unwrap_or(0)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sample_data_identify_and_a_bad_file() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1100).await;
    c.goto(&server.url()).await.expect("open the app");

    // The same file, identified natively by the same code.
    let path = workspace_root().join("public/data/x-step-0.2A.csv");
    let text = std::fs::read_to_string(&path).expect("sample file");
    let exp = parse_experiment(&text, "x-step-0.2A.csv", &ImportOptions::default()).expect("parse");
    let native = fit_experiment(&exp, ModelKind::SecondOrder, &FitOptions::default()).expect("fit");

    foa_tests::reveal(&c, "ident-sample").await;
    let select = c
        .find(Locator::Css("[data-testid='ident-sample']"))
        .await
        .expect("sample picker");
    select
        .select_by_value("x-step-0.2A.csv")
        .await
        .expect("pick the sample");
    let loaded = wait_for("the sample to load", T, || async {
        let t = testid_text(&c, "ident-loaded").await?;
        t.contains("6001 samples").then_some(t)
    })
    .await;
    assert!(loaded.contains("synthetic"), "{loaded}");
    click(&c, "ident-run").await;
    let f: f64 = wait_for("fₙ read-out", T, || async {
        testid_attr(&c, "ident-fn-hz", "data-value")
            .await?
            .parse()
            .ok()
    })
    .await;
    let want = native.natural_freq_hz.expect("fₙ");
    assert!(close(f, want, 1e-6), "browser {f} Hz vs native {want} Hz");
    assert!(
        (f - 2.0825).abs() < 0.01,
        "{f} Hz is not the printed plant's mode"
    );
    for p in &native.params {
        let cell = c
            .find(Locator::Css(&format!(
                "[data-testid='ident-param-{}'] td[data-value]",
                p.name
            )))
            .await
            .expect("parameter row");
        let v: f64 = cell
            .attr("data-value")
            .await
            .ok()
            .flatten()
            .and_then(|s| s.parse().ok())
            .expect("numeric parameter");
        assert!(close(v, p.value, 1e-6), "{}: {v} vs {}", p.name, p.value);
    }
    wait_for("the fit plot to draw", T, || async {
        let n: u32 = testid_attr(&c, "ident-plot", "data-draws")
            .await?
            .parse()
            .ok()?;
        (n >= 1).then_some(())
    })
    .await;
    assert!(
        canvas_ink(&c, "ident-plot").await > 2000,
        "fit plot is blank"
    );
    // The progress line ends on the fit's last iteration and cost.
    let progress = |attr: &'static str| {
        let c = &c;
        async move {
            testid_attr(c, "ident-progress", attr)
                .await
                .and_then(|v| v.parse::<f64>().ok())
        }
    };
    assert_eq!(
        progress("data-iteration").await,
        Some(native.iterations as f64)
    );
    let ssr = progress("data-ssr").await.expect("SSR shown");
    assert!(close(ssr, native.error_norm_m.powi(2), 1e-6), "{ssr}");

    // Nelder–Mead (the thesis's estimator): reports from inside the run, then its end.
    let nm = fit_experiment(
        &exp,
        ModelKind::SecondOrder,
        &FitOptions {
            method: Method::NelderMead,
            ..FitOptions::default()
        },
    )
    .expect("native NM fit");
    set_value(&c, "ident-method", "nm").await;
    click(&c, "ident-run").await;
    wait_for("the Nelder–Mead fit", T, || async {
        let it = progress("data-iteration").await?;
        let idle = testid_attr(&c, "ident-state", "data-value").await? == "idle";
        (idle && it == nm.iterations as f64).then_some(())
    })
    .await;
    let updates = progress("data-updates").await.expect("updates");
    assert!(updates >= 2.0, "{updates} progress reports");
    let ssr = progress("data-ssr").await.expect("SSR shown");
    assert!(close(ssr, nm.error_norm_m.powi(2), 1e-6), "{ssr}");
    let line = testid_text(&c, "ident-progress").await.unwrap_or_default();
    assert!(
        line.contains(&format!("Iteration {}", nm.iterations)),
        "{line}"
    );
    println!(
        "Nelder–Mead fit: {} iterations, {updates} progress reports",
        nm.iterations
    );

    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("identify-panel.png"), &shot).expect("artifact");

    // A broken file: a clear message naming the line and column; the loaded data stay.
    let dir = tempfile::tempdir().expect("temp dir");
    let bad = dir.path().join("broken.csv");
    std::fs::write(&bad, "time_s,x_mm,i_x_a\n0,0,0.2\n0.01,oops,0.2\n").expect("write");
    foa_tests::pick_file(&c, "ident-file", &bad).await;
    let msg = wait_for("the error message", T, || testid_text(&c, "ident-error")).await;
    assert!(
        msg.contains("line 3") && msg.contains("x_mm"),
        "unclear message: {msg}"
    );
    let still = testid_text(&c, "ident-loaded").await.unwrap_or_default();
    assert!(
        still.contains("6001 samples"),
        "the loaded data were lost: {still}"
    );
    c.close().await.expect("close session");
}
