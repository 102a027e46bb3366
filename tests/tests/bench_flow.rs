//! Real-browser test of the bench panel: the control panel's controller at 100 Hz (Tustin
//! pre-warped at 2 Hz), its difference equation, the sampled-data loop's margins and settling
//! time beside the continuous ones and the Q15 error are sim-core's numbers natively; a slow
//! rate is warned about; the C, Rust and python-control exports are sim-core's text.

use fantoccini::Client;
use foa_tests::{
    artifacts_dir, click, control_idle, dist_dir, look_at, set_value, testid_attr, testid_text,
    wait_for, Driver, StaticServer,
};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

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

/// Every download so far: (file name, text).
async fn downloads(c: &Client) -> Vec<(String, String)> {
    let v = c
        .execute_async(
            "const done = arguments[arguments.length - 1];
             Promise.all(window.__downloads.map(([n, h]) => fetch(h).then(r => r.text()).then(t => [n, t])))
               .then(done);",
            vec![],
        )
        .await
        .expect("read the downloads");
    v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|p| {
                    let p = p.as_array()?;
                    Some((p[0].as_str()?.to_string(), p[1].as_str()?.to_string()))
                })
                .collect()
        })
        .unwrap_or_default()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    a == b || (a - b).abs() <= rel * b.abs().max(1e-12)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_controller_at_100_hz_matches_sim_core_and_exports() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    look_at(&c, "bench-title").await;
    let model = sim_core::jig::JigModel::thesis();
    let word = sim_core::control::digital::CoefficientWord::I32;
    // A tuned controller (IAE, no decoupler), typed into the control panel.
    let tuner = app::lab::tuner(
        &model,
        sim_core::control::CostKind::Iae,
        sim_core::jig::DecouplerChoice::None,
    )
    .expect("tuner");
    let theta: [f64; 4] = tuner
        .start(&app::lab::START)
        .and_then(|mut run| {
            while run.advance(200) == sim_core::numerics::optimise::RunState::Running {}
            run.finish(false)
        })
        .expect("native tuning")
        .best
        .theta
        .try_into()
        .expect("four coefficients");
    set_value(&c, "ctl-decoupler", "none").await;
    for (k, v) in theta.iter().enumerate() {
        set_value(&c, &format!("ctl-a{}", k + 1), &format!("{v:?}")).await;
    }
    let native = app::lab::bench(
        &model,
        sim_core::jig::DecouplerChoice::None,
        &theta,
        100.0,
        app::lab::BenchMethod::TustinPrewarp(2.0),
        word,
    )
    .expect("native bench");
    let value = |id: &'static str| {
        let c = &c;
        async move { testid_attr(c, id, "data-value").await?.parse::<f64>().ok() }
    };
    let want_pm = native.report.sampled.margins[0].phase_margin_deg;
    let pm = wait_for("the sampled loop of the tuned controller", T, || async {
        value("bench-sampled-pm-x")
            .await
            .filter(|v| close(*v, want_pm, 1e-9))
    })
    .await;
    // wasm's libm and the native one differ in the last bits.
    assert!(
        close(pm, native.report.sampled.margins[0].phase_margin_deg, 1e-9),
        "{pm}"
    );
    let pm_c = value("bench-continuous-pm-x").await.expect("continuous");
    assert!(close(
        pm_c,
        native.report.continuous.margins[0].phase_margin_deg,
        1e-9
    ));
    if let Some(t) = native.report.sampled.settling_time_s {
        let shown = value("bench-sampled-settling-s").await.expect("settling");
        assert!(close(shown, t, 1e-9), "{shown} vs {t}");
    }
    let q = value("bench-q15-error").await.expect("Q15");
    assert!(close(q, native.q15[0].max_step_error_a, 1e-6), "{q}");
    let b = testid_attr(&c, "bench-coeffs", "data-b")
        .await
        .unwrap_or_default();
    let b: Vec<f64> = b
        .trim_matches(['[', ']'])
        .split(',')
        .filter_map(|v| v.trim().parse().ok())
        .collect();
    assert_eq!(b.len(), native.report.controllers[0].b.len());
    for (x, y) in b.iter().zip(&native.report.controllers[0].b) {
        assert!(close(*x, *y, 1e-12), "{x} vs {y}");
    }
    println!(
        "bench at 100 Hz: X phase margin {pm:.3}° sampled vs {pm_c:.3}° continuous; Q15 error {q:.3e} A"
    );

    // The downloads are sim-core's text.
    capture_downloads(&c).await;
    click(&c, "bench-export-c").await;
    click(&c, "bench-export-rust").await;
    click(&c, "bench-export-python").await;
    let files = wait_for("the downloads", T, || async {
        let d = downloads(&c).await;
        (d.len() == 4).then_some(d)
    })
    .await;
    // The worker's files are sim-core's, to the character.
    for (got, want) in files.iter().zip(&native.files) {
        assert_eq!(got.0, want.0);
        assert_eq!(got.1, want.2, "{}", got.0);
    }

    // A rate too slow for this loop (ZOH): said so, as sim-core says it.
    let (rate, slow) = [10.0, 5.0, 3.0, 2.0, 1.0]
        .into_iter()
        .find_map(|r| {
            let b = app::lab::bench(
                &model,
                sim_core::jig::DecouplerChoice::None,
                &theta,
                r,
                app::lab::BenchMethod::Zoh,
                word,
            )
            .ok()?;
            (!b.report.warnings.is_empty()).then_some((r, b))
        })
        .expect("a rate with a warning");
    set_value(&c, "bench-method", "zoh").await;
    set_value(&c, "bench-rate", &rate.to_string()).await;
    let first = slow.report.warnings[0].message();
    let w = wait_for("the 10 Hz warning", T, || async {
        testid_text(&c, "bench-warnings")
            .await
            .filter(|w| w.contains(&first))
    })
    .await;
    println!("at {rate} Hz: {w}");
    // A bad rate is a message, and the figures stay.
    set_value(&c, "bench-rate", "-3").await;
    let e = wait_for("the rate message", T, || testid_text(&c, "bench-error")).await;
    assert!(e.contains("sample rate"), "{e}");
    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("bench.png"), &shot).expect("artifact");
    c.close().await.expect("close");
}
