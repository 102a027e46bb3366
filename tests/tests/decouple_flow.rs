//! Real-browser test of the decoupling panel: the matrices and the coupling left match
//! sim-core for each decoupler a user picks, and the plot redraws.

use app::panels::decouple::analyse;
use fantoccini::Locator;
use foa_tests::{
    artifacts_dir, dist_dir, testid_attr, testid_value, wait_for, Driver, StaticServer,
};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1e-12)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn decoupler_choices_show_sim_core_numbers() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1000).await;
    c.goto(&server.url()).await.expect("open the app");
    for form in ["simple", "none", "inverse", "printed"] {
        let (kind, _, _) = app::panels::decouple::FORMS
            .iter()
            .find(|(_, id, _)| *id == form)
            .expect("a form the page offers");
        let want = analyse(&sim_core::jig::JigModel::thesis(), *kind).expect("native analysis");
        foa_tests::reveal(&c, "dec-form").await;
        c.find(Locator::Css("[data-testid='dec-form']"))
            .await
            .expect("decoupler picker")
            .select_by_value(form)
            .await
            .expect("pick");
        wait_for(&format!("the {form} numbers"), T, || async {
            let x = testid_value(&c, "dec-dc-x").await?;
            let d01 = testid_value(&c, "dec-d-01").await?;
            (close(x, want.dc_after.0) && close(d01, want.decoupler[0][1])).then_some(())
        })
        .await;
        let rga = testid_value(&c, "dec-rga-00").await.expect("RGA");
        assert!(close(rga, want.rga[0][0]), "{rga} vs {}", want.rga[0][0]);
        let g = testid_value(&c, "dec-g0-10").await.expect("G(0)");
        assert!(close(g, want.dc_gain[1][0]));
    }
    let draws: u32 = testid_attr(&c, "dec-plot", "data-draws")
        .await
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    assert!(draws >= 4, "the plot redrew {draws} times");
    let panel = c
        .find(Locator::Css("section[aria-labelledby='dec-title']"))
        .await
        .expect("panel");
    let shot = panel.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("decouple-panel.png"), &shot).expect("artifact");
    c.close().await.expect("close");
}
