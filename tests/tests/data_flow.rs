//! Real-browser test of loading data by drag and drop: a dropped CSV is read and previewed;
//! a dropped bad file gives a message and keeps what was loaded.

use fantoccini::Client;
use foa_tests::{dist_dir, testid_text, wait_for, workspace_root, Driver, StaticServer};
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

/// Drops a file with `name` and `text` on the drop zone, as a person dragging it from the
/// desktop would (a DataTransfer holding one File).
async fn drop_file(c: &Client, name: &str, text: &str) {
    c.execute(
        "const dt = new DataTransfer();
         dt.items.add(new File([arguments[1]], arguments[0], { type: 'text/csv' }));
         const zone = document.querySelector(\"[data-testid='ident-drop']\");
         zone.dispatchEvent(new DragEvent('dragover', { dataTransfer: dt, bubbles: true, cancelable: true }));
         zone.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));",
        vec![name.into(), text.into()],
    )
    .await
    .expect("drop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn drop_a_csv_then_a_bad_one() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1000).await;
    c.goto(&server.url()).await.expect("open the app");
    let text = std::fs::read_to_string(workspace_root().join("public/data/y-step-0.2A.csv"))
        .expect("sample");
    drop_file(&c, "my-run.csv", &text).await;
    // The file names itself in a `# name:` comment; the panel shows that name.
    let exp = sim_core::identify::data::parse_experiment(
        &text,
        "my-run.csv",
        &sim_core::identify::data::ImportOptions::default(),
    )
    .expect("native parse");
    let loaded = wait_for("the dropped file", T, || async {
        testid_text(&c, "ident-loaded")
            .await
            .filter(|t| t.contains(&exp.name))
    })
    .await;
    assert!(
        loaded.contains(&format!("{} samples", exp.len())),
        "{loaded}"
    );
    let rows: Vec<_> = c
        .find_all(fantoccini::Locator::Css(
            "[data-testid='ident-preview-row']",
        ))
        .await
        .expect("preview rows");
    assert_eq!(rows.len(), 6.min(exp.len()));

    drop_file(&c, "broken.csv", "time_s,x_mm\n0,1\nabc,2\n").await;
    let msg = wait_for("the error", T, || testid_text(&c, "ident-error")).await;
    assert!(msg.contains("broken.csv"), "{msg}");
    let still = testid_text(&c, "ident-loaded").await.unwrap_or_default();
    assert!(still.contains(&exp.name), "the good data was lost: {still}");
    c.close().await.expect("close");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn compare_all_models_recommends_as_sim_core_does() {
    let text = std::fs::read_to_string(workspace_root().join("public/data/x-step-0.2A.csv"))
        .expect("sample");
    let exp = sim_core::identify::data::parse_experiment(
        &text,
        "x-step-0.2A.csv",
        &sim_core::identify::data::ImportOptions::default(),
    )
    .expect("native parse");
    let native =
        app::lab::compare_models(&exp, app::lab::FitMethod::Lm).expect("native comparison");
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1000).await;
    c.goto(&server.url()).await.expect("open the app");
    drop_file(&c, "x-step-0.2A.csv", &text).await;
    wait_for("the data", T, || async {
        testid_text(&c, "ident-loaded")
            .await
            .filter(|t| t.contains(&exp.name))
    })
    .await;
    foa_tests::reveal(&c, "ident-compare").await;
    c.find(fantoccini::Locator::Css("[data-testid='ident-compare']"))
        .await
        .expect("compare button")
        .click()
        .await
        .expect("compare");
    let rec = wait_for("the recommendation", T, || {
        foa_tests::testid_attr(&c, "ident-recommended", "data-value")
    })
    .await;
    assert_eq!(rec, native.recommended.label());
    for row in &native.rows {
        let fit = c
            .find(fantoccini::Locator::Css(&format!(
                "[data-testid='ident-compare-{}'] td[data-value]",
                row.model
            )))
            .await
            .expect("row")
            .attr("data-value")
            .await
            .ok()
            .flatten()
            .and_then(|v| v.parse::<f64>().ok())
            .expect("fit %");
        assert!(
            (fit - row.mean_fit_percent).abs() <= 1e-6 * row.mean_fit_percent.abs(),
            "{}: {fit} vs {}",
            row.model,
            row.mean_fit_percent
        );
    }
    c.close().await.expect("close");
}
