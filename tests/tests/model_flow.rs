//! Real-browser test of the model panel: the read-outs are sim-core's for the preset; an edit
//! reaches the loop (the control panel's cost is the native one of the edited model); a bad
//! number is a message and changes nothing; a preset switch changes the plant and the
//! decoupler; a bad model file is a message.

use app::LoopKey;
use fantoccini::{Client, Locator};
use foa_tests::{
    artifacts_dir, control_idle, dist_dir, look_at, set_value, testid_value, wait_for, Driver,
    StaticServer,
};
use sim_core::jig::JigModel;
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

fn same(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * b.abs()
}

/// The current value of a select or input (its property, not its attribute).
async fn value_of(c: &Client, testid: &str) -> Option<String> {
    c.find(Locator::Css(&format!("[data-testid='{testid}']")))
        .await
        .ok()?
        .prop("value")
        .await
        .ok()?
}

/// Waits until the panel's read-outs are those of `m`.
async fn shows(c: &Client, m: &JigModel, what: &str) {
    let s = m.summary().expect("native summary");
    wait_for(what, T, || async {
        let f = testid_value(c, "model-first-mode-hz").await?;
        let k = testid_value(c, "model-implied-stiffness").await?;
        let ks = testid_value(c, "model-string-stiffness").await?;
        (same(f, s.first_mode_hz?)
            && same(k, s.implied_stiffness_n_per_m)
            && same(ks, s.string_stiffness_n_per_m))
        .then_some(())
    })
    .await;
}

/// Waits until the control panel shows the native cost of `key`.
async fn loop_cost_is(c: &Client, key: &LoopKey) {
    let want = app::LoopEval::compute(key)
        .expect("native loop")
        .evaluation
        .cost;
    wait_for("the control panel's cost of the model", T, || async {
        same(testid_value(c, "ctl-cost-value").await?, want).then_some(())
    })
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn edits_reach_the_loop_and_bad_numbers_are_messages() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1000).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    look_at(&c, "model-title").await;
    let mut m = JigModel::thesis();
    shows(&c, &m, "the thesis model's read-outs").await;
    let start = app::lab::START;
    loop_cost_is(
        &c,
        &LoopKey::thesis(
            sim_core::control::CostKind::Iae,
            sim_core::jig::DecouplerChoice::Printed,
            &start,
        ),
    )
    .await;

    // Edit G_XX's ωn² and coil E₁'s inductance (typed in mH): the model and the loop follow.
    set_value(&c, "model-gxx-w2", "300").await;
    set_value(&c, "model-coil1-l", "40").await;
    m.channels[0].stiffness_per_s2 = 300.0;
    m.coils[0].inductance_h = 40.0 * 1e-3;
    shows(&c, &m, "the edited model's read-outs").await;
    let edited = LoopKey {
        model: m.clone(),
        ..LoopKey::thesis(
            sim_core::control::CostKind::Iae,
            sim_core::jig::DecouplerChoice::Printed,
            &start,
        )
    };
    loop_cost_is(&c, &edited).await;
    assert_eq!(
        value_of(&c, "model-preset").await.as_deref(),
        Some(""),
        "an edited model is shown as custom"
    );

    // A bad number: a message naming the field; the model stays as it was.
    for bad in ["abc", "-5", "1e9"] {
        set_value(&c, "model-length", bad).await;
        let msg = wait_for("the error message", T, || async {
            foa_tests::reveal(&c, "model-error").await;
            c.find(Locator::Css("[data-testid='model-error']"))
                .await
                .ok()?
                .text()
                .await
                .ok()
        })
        .await;
        assert!(msg.contains("Length"), "{msg}");
    }
    set_value(&c, "model-gxx-c", "NaN").await;
    shows(&c, &m, "the model unchanged by bad input").await;
    loop_cost_is(&c, &edited).await;

    // A preset: the string from first principles, with no decoupler.
    set_value(&c, "model-preset", "first-principles").await;
    let (fp, dec) = JigModel::preset(sim_core::jig::PresetId::FirstPrinciples);
    shows(&c, &fp, "the first-principles read-outs").await;
    assert_eq!(
        value_of(&c, "ctl-decoupler").await.as_deref(),
        Some(dec.id())
    );
    let key = LoopKey {
        model: fp.clone(),
        ..LoopKey::thesis(sim_core::control::CostKind::Iae, dec, &start)
    };
    loop_cost_is(&c, &key).await;
    // Eq 5.13 with the uncoupled string is allowed, and the panel says what it does.
    assert!(foa_tests::testid_text(&c, "model-decoupler-note")
        .await
        .is_none());
    set_value(&c, "ctl-decoupler", "printed").await;
    wait_for("the decoupler note", T, || async {
        foa_tests::testid_text(&c, "model-decoupler-note")
            .await
            .filter(|t| t.contains("eq 5.13"))
    })
    .await;
    set_value(&c, "ctl-decoupler", dec.id()).await;
    // Its string can now be edited: a longer string is softer.
    set_value(&c, "model-length", "150").await;
    let mut longer = fp.clone();
    longer.beam.length_m = 0.15;
    shows(&c, &longer, "the longer string's read-outs").await;

    // A bad model file is a message; the model stays.
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path();
    let bad = dir.join("not-a-model.json");
    std::fs::write(&bad, "{\"plant\": \"printed\"}").expect("write");
    foa_tests::pick_file(&c, "model-import", &bad).await;
    wait_for("the file's error", T, || async {
        foa_tests::reveal(&c, "model-error").await;
        let t = c
            .find(Locator::Css("[data-testid='model-error']"))
            .await
            .ok()?
            .text()
            .await
            .ok()?;
        t.contains("not-a-model.json").then_some(())
    })
    .await;
    shows(&c, &longer, "the model unchanged by a bad file").await;
    // A good one (the thesis's model as the panel exports it) loads.
    let good = dir.join("thesis.json");
    std::fs::write(
        &good,
        serde_json::to_string(&JigModel::thesis()).expect("json"),
    )
    .expect("write");
    foa_tests::pick_file(&c, "model-import", &good).await;
    shows(&c, &JigModel::thesis(), "the loaded model").await;
    // The same file picked again (after an edit) loads again.
    set_value(&c, "model-gxx-w2", "250").await;
    let mut edited = JigModel::thesis();
    edited.channels[0].stiffness_per_s2 = 250.0;
    shows(&c, &edited, "the edit after loading").await;
    foa_tests::pick_file(&c, "model-import", &good).await;
    shows(&c, &JigModel::thesis(), "the same file loaded again").await;

    look_at(&c, "model-title").await;
    let panel = c
        .find(Locator::Css("section[aria-labelledby='model-title']"))
        .await
        .expect("panel");
    let shot = panel.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("model-panel.png"), &shot).expect("artifact");
    c.close().await.expect("close");
}
