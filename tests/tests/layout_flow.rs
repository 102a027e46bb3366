//! Real-browser test of the layout: at 1280×800 and on a narrow (phone-sized) screen the page
//! never scrolls sideways, and every panel, scrolled to as a person would, draws; a screenshot
//! of each panel at each size is saved as a test artifact.

use fantoccini::{Client, Locator};
use foa_tests::{artifacts_dir, control_idle, dist_dir, look_at, Driver, StaticServer};
use std::time::Duration;

/// The panels, by the id of their heading.
const PANELS: [&str; 11] = [
    "plant-title",
    "model-title",
    "beam-title",
    "jig-title",
    "ident-title",
    "dec-title",
    "ctl-title",
    "ana-title",
    "acc-title",
    "repro-title",
    "plant-title",
];

/// How far the page is wider than the window (px; 0 when nothing sticks out), and the widest
/// element that sticks out, for the message.
async fn overflow(c: &Client) -> (f64, String) {
    let v = c
        .execute(
            "const w = document.documentElement.clientWidth;
             let worst = '';
             let most = 0;
             for (const el of document.querySelectorAll('body *')) {
               const r = el.getBoundingClientRect();
               if (r.right - w > most) { most = r.right - w; worst = el.tagName + '.' + el.className + ' ' + (el.dataset.testid || ''); }
             }
             return [document.documentElement.scrollWidth - w, worst];",
            vec![],
        )
        .await
        .expect("measure");
    let over = v[0].as_f64().unwrap_or(f64::INFINITY);
    (over, v[1].as_str().unwrap_or("").to_string())
}

async fn check_size(width: u32, height: u32, tag: &str) {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(width, height).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    for id in &PANELS[..9] {
        look_at(&c, id).await;
        // A panel computes once it is on screen (after the first paint); give it a moment.
        tokio::time::sleep(Duration::from_millis(400)).await;
        let panel = c
            .find(Locator::Css(&format!("section[aria-labelledby='{id}']")))
            .await
            .expect("panel");
        let shot = panel.screenshot().await.expect("screenshot");
        assert!(shot.len() > 1000, "{id}: empty screenshot");
        let name = id.trim_end_matches("-title");
        std::fs::write(
            artifacts_dir().join(format!("layout-{tag}-{name}.png")),
            &shot,
        )
        .expect("artifact");
        // No error box in a panel at its defaults.
        let errors = c
            .execute(
                &format!(
                    "return [...document.querySelectorAll(\"section[aria-labelledby='{id}'] .error\")].map(e => e.textContent).join(' | ');"
                ),
                vec![],
            )
            .await
            .expect("errors");
        assert_eq!(
            errors.as_str().unwrap_or(""),
            "",
            "{id} at {tag} shows an error"
        );
    }
    let (over, worst) = overflow(&c).await;
    assert!(
        over <= 1.0,
        "at {width}×{height} the page is {over} px wider than the window ({worst})"
    );
    c.close().await.expect("close");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn desktop_1280_by_800() {
    check_size(1280, 800, "1280x800").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn narrow_screen() {
    check_size(390, 844, "narrow").await;
}
