//! Real-browser test of the jig panel: play animates the tip, pause holds it, and the tip shown
//! at the paused time is sim-core's sampled-data run at that time.

use app::lab::START;
use app::panels::jig::{frame_at, jig_run, Push};
use fantoccini::{Client, Locator};
use foa_tests::{artifacts_dir, dist_dir, look_at, testid_attr, wait_for, Driver, StaticServer};
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

async fn num(c: &Client, id: &str, attr: &str) -> Option<f64> {
    testid_attr(c, id, attr).await?.parse().ok()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn play_pause_and_the_tip_is_sim_core_s() {
    let run = jig_run(
        &sim_core::jig::JigModel::thesis(),
        sim_core::jig::DecouplerChoice::Printed,
        &START,
        Push::X,
    )
    .expect("native run");
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1000).await;
    c.goto(&server.url()).await.expect("open the app");
    look_at(&c, "jig-title").await;
    wait_for("the first frame", T, || num(&c, "jig-t", "data-value")).await;
    foa_tests::reveal(&c, "jig-play").await;
    let play = c
        .find(Locator::Css("[data-testid='jig-play']"))
        .await
        .expect("play");
    play.click().await.expect("play");
    wait_for("the animation to run", T, || async {
        (num(&c, "jig-t", "data-value").await? > 0.5).then_some(())
    })
    .await;
    play.click().await.expect("pause");
    let t1 = num(&c, "jig-t", "data-value").await.expect("t");
    tokio::time::sleep(Duration::from_millis(300)).await;
    let t2 = num(&c, "jig-t", "data-value").await.expect("t");
    assert_eq!(t1, t2, "paused, yet the time moved");
    let frames = num(&c, "jig-top", "data-frames").await.expect("frames");
    assert!(frames >= 5.0, "only {frames} frames drawn");
    let want = frame_at(&run, t2 + 1e-9).expect("native frame");
    let x = num(&c, "jig-tip", "data-x-mm").await.expect("x");
    assert!(
        (x - want.x_mm).abs() <= 1e-6 * want.x_mm.abs().max(1e-3),
        "tip {x} mm vs native {} mm at {t2} s",
        want.x_mm
    );
    look_at(&c, "jig-title").await;
    let panel = c
        .find(Locator::Css("section[aria-labelledby='jig-title']"))
        .await
        .expect("panel");
    let shot = panel.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("jig-panel.png"), &shot).expect("artifact");
    c.close().await.expect("close");
}
