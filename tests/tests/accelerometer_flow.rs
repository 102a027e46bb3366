//! Real-browser test of the accelerometer panel: scale factor, bandwidth and the run's error
//! as sim-core computes them, for the default sine and for a step a user sets up.

use app::lab::START;
use app::panels::accelerometer::{simulate, MotionInput, MotionKind};
use fantoccini::Locator;
use foa_tests::{
    artifacts_dir, dist_dir, look_at, set_value, testid_attr, testid_value, wait_for, Driver,
    StaticServer,
};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

fn same(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * b.abs()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_instrument_reads_what_sim_core_predicts() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1000).await;
    c.goto(&server.url()).await.expect("open the app");
    // The string from first principles, picked in the model panel as a person would.
    let (fp, _) = sim_core::jig::JigModel::preset(sim_core::jig::PresetId::FirstPrinciples);
    look_at(&c, "model-title").await;
    set_value(&c, "model-preset", "first-principles").await;
    let fp_mode = fp
        .summary()
        .expect("summary")
        .first_mode_hz
        .expect("a mode");
    wait_for("the first-principles model", T, || async {
        same(testid_value(&c, "model-first-mode-hz").await?, fp_mode).then_some(())
    })
    .await;
    let mut m = MotionInput::default();
    for step in 0..2 {
        let (ins, run) =
            simulate(&fp, sim_core::jig::DecouplerChoice::None, &START, &m).expect("native run");
        look_at(&c, "acc-title").await;
        wait_for("the instrument's numbers", T, || async {
            let s = testid_value(&c, "acc-scale").await?;
            let e = testid_value(&c, "acc-rms-error").await?;
            (same(s, ins.scale_factor) && same(e, run.rms_error_m_s2)).then_some(())
        })
        .await;
        if let Some(bw) = ins.bandwidth_hz {
            let got = testid_value(&c, "acc-bandwidth-hz")
                .await
                .expect("bandwidth");
            assert!(same(got, bw), "{got} vs {bw}");
        }
        if step == 0 {
            set_value(&c, "acc-kind", "step").await;
            set_value(&c, "acc-amp", "2").await;
            m.kind = MotionKind::Step;
            m.amplitude_m_s2 = 2.0;
        }
    }
    // A loaded profile, as a person picks a file: the numbers are sim-core's for it.
    let sample = foa_tests::workspace_root().join("public/data/accel-bump-and-step.csv");
    let text = std::fs::read_to_string(&sample).expect("sample profile");
    let profile_input = MotionInput {
        kind: MotionKind::Profile,
        profile: Some(
            sim_core::instrument::accelerometer::Profile::parse_csv(&text).expect("parses"),
        ),
        ..m.clone()
    };
    let (_, want) = simulate(
        &fp,
        sim_core::jig::DecouplerChoice::None,
        &START,
        &profile_input,
    )
    .expect("native run");
    foa_tests::pick_file(&c, "acc-profile-file", &sample).await;
    wait_for("the profile's run", T, || async {
        let e = testid_value(&c, "acc-rms-error").await?;
        same(e, want.rms_error_m_s2).then_some(())
    })
    .await;
    let note = foa_tests::testid_text(&c, "acc-profile-note")
        .await
        .unwrap_or_default();
    assert!(note.contains("1201 samples"), "{note}");
    // A damaged profile: a message naming the line, and the loaded one stays.
    let tmp = tempfile::tempdir().expect("temp dir");
    let bad = tmp.path().join("foa-bad-profile.csv");
    std::fs::write(&bad, "time_s,acceleration_m_s2\n0,0\n0.1,zero\n").expect("write");
    foa_tests::pick_file(&c, "acc-profile-file", &bad).await;
    let msg = wait_for("the profile error", T, || async {
        foa_tests::testid_text(&c, "acc-error")
            .await
            .filter(|t| !t.is_empty())
    })
    .await;
    assert!(msg.contains("line 3"), "{msg}");
    assert!(same(
        testid_value(&c, "acc-rms-error").await.expect("kept"),
        want.rms_error_m_s2
    ));
    set_value(&c, "acc-kind", "sine").await;

    // Bad input: a message, and the last good run stays on screen.
    set_value(&c, "acc-duration", "abc").await;
    wait_for("the input error", T, || async {
        testid_attr(&c, "acc-error", "role").await
    })
    .await;
    assert!(testid_value(&c, "acc-scale").await.is_some());
    let panel = c
        .find(Locator::Css("section[aria-labelledby='acc-title']"))
        .await
        .expect("panel");
    let shot = panel.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("accelerometer-panel.png"), &shot).expect("artifact");
    c.close().await.expect("close");
}
