//! Real-browser test of the exports: after a fit, the model's JSON, the data-and-fit CSV and
//! the plot's PNG are offered as downloads whose contents are sim-core's numbers; the control
//! panel's controller JSON and response CSV likewise.

use fantoccini::{Client, Locator};
use foa_tests::{
    dist_dir, testid_attr, testid_text, wait_for, workspace_root, Driver, StaticServer,
};
use sim_core::identify::data::{parse_experiment, ImportOptions};
use sim_core::identify::fit::{fit_experiment, FitOptions};
use sim_core::identify::models::ModelKind;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

/// Replaces anchor clicks by a recorder, so downloads can be read back in the page.
async fn capture_downloads(c: &Client) {
    c.execute(
        "window.__downloads = [];
         HTMLAnchorElement.prototype.click = function () {
           window.__downloads.push([this.download, this.href]);
         };",
        vec![],
    )
    .await
    .expect("install the recorder");
}

/// The last download's (file name, text); PNGs come back as their data URL.
async fn last_download(c: &Client) -> (String, String) {
    let v = c
        .execute_async(
            "const done = arguments[arguments.length - 1];
             const [name, href] = window.__downloads[window.__downloads.length - 1];
             if (href.startsWith('data:')) { done([name, href]); return; }
             fetch(href).then(r => r.text()).then(t => done([name, t]));",
            vec![],
        )
        .await
        .expect("read the download");
    let a = v.as_array().expect("pair");
    (
        a[0].as_str().unwrap_or_default().to_string(),
        a[1].as_str().unwrap_or_default().to_string(),
    )
}

async fn click(c: &Client, testid: &str) {
    foa_tests::reveal(c, testid).await;
    c.find(Locator::Css(&format!("[data-testid='{testid}']")))
        .await
        .expect(testid)
        .click()
        .await
        .expect("click");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn exports_carry_sim_core_numbers() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1100).await;
    c.goto(&server.url()).await.expect("open the app");
    capture_downloads(&c).await;

    let text = std::fs::read_to_string(workspace_root().join("public/data/x-step-0.2A.csv"))
        .expect("sample");
    let exp = parse_experiment(&text, "x-step-0.2A.csv", &ImportOptions::default()).expect("parse");
    let native = fit_experiment(&exp, ModelKind::SecondOrder, &FitOptions::default()).expect("fit");

    foa_tests::reveal(&c, "ident-sample").await;
    c.find(Locator::Css("[data-testid='ident-sample']"))
        .await
        .expect("sample picker")
        .select_by_value("x-step-0.2A.csv")
        .await
        .expect("pick");
    wait_for("the sample", T, || async {
        testid_text(&c, "ident-loaded")
            .await?
            .contains("6001 samples")
            .then_some(())
    })
    .await;
    click(&c, "ident-run").await;
    // The read-out carries an empty data-value until the worker's report arrives.
    wait_for("the fit", T, || async {
        testid_attr(&c, "ident-fn-hz", "data-value")
            .await
            .filter(|v| !v.is_empty())
    })
    .await;

    click(&c, "ident-export-json").await;
    let (name, json) = last_download(&c).await;
    assert_eq!(name, "foa-model.json");
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    let params = v["params"].as_array().expect("params");
    assert_eq!(params.len(), native.params.len());
    for (p, want) in params.iter().zip(&native.params) {
        let got = p["value"].as_f64().expect("value");
        assert!(
            (got - want.value).abs() <= 1e-6 * want.value.abs(),
            "{}: {got} vs {}",
            want.name,
            want.value
        );
    }

    click(&c, "ident-export-csv").await;
    let (name, csv) = last_download(&c).await;
    assert_eq!(name, "foa-fit.csv");
    assert_eq!(csv.lines().count(), exp.t_s.len() + 1);
    assert!(csv.starts_with("time_s,measured_m,fitted_m,residual_m"));

    click(&c, "ident-export-png").await;
    let (name, png) = last_download(&c).await;
    assert_eq!(name, "foa-fit.png");
    assert!(png.starts_with("data:image/png;base64,") && png.len() > 5000);

    click(&c, "ctl-export-json").await;
    let (name, json) = last_download(&c).await;
    assert_eq!(name, "foa-controller.json");
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    let want = app::lab::tuner(
        &sim_core::jig::JigModel::thesis(),
        sim_core::control::CostKind::Iae,
        sim_core::jig::DecouplerChoice::Printed,
    )
    .expect("tuner")
    .evaluate(&app::lab::START)
    .expect("evaluate");
    let cost = v["evaluation"]["cost"].as_f64().expect("cost");
    assert!(
        (cost - want.cost).abs() <= 1e-12 * want.cost,
        "{cost} vs {}",
        want.cost
    );

    click(&c, "ctl-export-csv").await;
    let (name, csv) = last_download(&c).await;
    assert_eq!(name, "foa-response.csv");
    assert_eq!(csv.lines().count(), 10_002, "header and 10 001 samples");
    let status = testid_text(&c, "ctl-export-status")
        .await
        .unwrap_or_default();
    assert!(status.contains("foa-response.csv"), "{status}");
    c.close().await.expect("close");
}
