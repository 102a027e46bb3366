//! Real-browser test of sharing and keeping work: change the plant, the cost, the decoupler and
//! a coefficient and the model's G_XX; the work survives a reload; "Copy link" gives a short link that opens the
//! same numbers in a fresh browser profile; a garbage link gives a message and the defaults.

use fantoccini::{Client, Locator};
use foa_tests::{
    artifacts_dir, control_idle, dist_dir, set_value, testid_attr, testid_text, wait_for, Driver,
    StaticServer,
};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

/// The numbers the test compares across reloads and browsers.
async fn readings(c: &Client) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for id in ["damping-ratio", "ctl-cost-value", "model-first-mode-hz"] {
        let v = wait_for(id, T, || async {
            testid_attr(c, id, "data-value")
                .await
                .filter(|v| !v.is_empty())
        })
        .await;
        out.push((id.to_string(), v));
    }
    for id in ["settling-time-s", "peak-freq-hz", "ctl-settling-s"] {
        out.push((
            id.to_string(),
            testid_attr(c, id, "data-value").await.unwrap_or_default(),
        ));
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn work_survives_a_reload_and_a_link_reproduces_it_elsewhere() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let a = driver.browser(1280, 1000).await;
    a.goto(&server.url()).await.expect("open the app");
    control_idle(&a).await;
    let defaults = readings(&a).await;

    set_value(&a, "damping-number", "2.4902").await;
    set_value(&a, "ctl-cost", "itae").await;
    set_value(&a, "ctl-decoupler", "simple").await;
    set_value(&a, "ctl-a1", "25").await;
    set_value(&a, "model-gxx-w2", "300").await;
    let changed = wait_for("the new numbers", T, || async {
        let r = readings(&a).await;
        (r[0] != defaults[0] && r[1] != defaults[1] && r[2] != defaults[2]).then_some(r)
    })
    .await;

    // Reload: the same numbers, from localStorage.
    a.refresh().await.expect("reload");
    control_idle(&a).await;
    assert_eq!(readings(&a).await, changed, "work lost on reload");

    let link = foa_tests::copy_link(&a).await;
    println!("share link: {} characters", link.len());
    assert!(link.len() <= 2000, "link of {} characters", link.len());
    a.close().await.expect("close A");

    // A fresh profile opens the link: the same numbers and pickers.
    let b = driver.browser(1280, 1000).await;
    b.goto(&link).await.expect("open the link");
    control_idle(&b).await;
    assert_eq!(
        readings(&b).await,
        changed,
        "the link did not reproduce the state"
    );
    let msg = testid_text(&b, "link-message").await.unwrap_or_default();
    assert!(msg.contains("Opened"), "message: {msg}");
    foa_tests::reveal(&b, "ctl-cost").await;
    let cost = b
        .find(Locator::Css("[data-testid='ctl-cost']"))
        .await
        .expect("cost picker")
        .prop("value")
        .await
        .ok()
        .flatten();
    assert_eq!(cost.as_deref(), Some("itae"));
    // The fragment is gone from the address bar, so a reload shows the latest work.
    let url = b.current_url().await.expect("url");
    assert!(url.fragment().is_none(), "{url}");
    b.close().await.expect("close B");

    // A garbage link in another fresh profile: a message, the defaults, a working page.
    let c = driver.browser(1280, 1000).await;
    c.goto(&format!("{}#v1.not-a-real-state!!", server.url()))
        .await
        .expect("open a garbage link");
    control_idle(&c).await;
    let msg = wait_for("the error message", T, || testid_text(&c, "link-message")).await;
    assert!(msg.contains("could not be opened"), "message: {msg}");
    assert_eq!(readings(&c).await, defaults);
    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("share-bad-link.png"), &shot).expect("artifact");
    c.close().await.expect("close C");
}
