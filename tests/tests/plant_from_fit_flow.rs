//! Real-browser test of "use the fit as the plant": identify the sample X step, put the fit
//! in as the plant's G_XX, and the control loop evaluates on it (the numbers match sim-core
//! natively on the same model); the decoupler follows the identified plant; a reload keeps
//! it; Undo brings back the model before.

use fantoccini::Locator;
use foa_tests::{
    artifacts_dir, chart_maps, click, control_idle, dist_dir, input_value, look_at, point_at,
    set_value, testid_attr, testid_text, testid_value, wait_for, workspace_root, Driver,
    StaticServer,
};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

/// Picks a sample file, waits until it is read, fits it by `method` and returns fₙ.
async fn load_and_fit(c: &fantoccini::Client, sample: &str, method: &str) -> f64 {
    look_at(c, "ident-title").await;
    set_value(c, "ident-sample", sample).await;
    wait_for("the loaded data", T, || async {
        (testid_attr(c, "ident-state", "data-value").await? == "idle").then_some(())?;
        testid_text(c, "ident-loaded")
            .await
            .filter(|t| t.starts_with("Loaded"))
    })
    .await;
    set_value(c, "ident-method", method).await;
    click(c, "ident-run").await;
    wait_for("the fit", T, || async {
        (testid_attr(c, "ident-state", "data-value").await? == "idle").then_some(())?;
        testid_value(c, "ident-fn-hz").await
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fit_becomes_the_plant_every_panel_uses() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    load_and_fit(&c, "x-step-0.2A.csv", "lm").await;

    // The same fit natively, and the model it makes.
    let text = std::fs::read_to_string(workspace_root().join("public/data/x-step-0.2A.csv"))
        .expect("sample");
    let exp = app::lab::load_file(&text, "x-step-0.2A.csv")
        .expect("native read")
        .experiment;
    let fit = app::lab::fit(
        &exp,
        sim_core::identify::models::ModelKind::SecondOrder,
        app::lab::FitMethod::Lm,
    )
    .expect("native fit");
    let kind = exp.input_x.as_ref().expect("an X input").0;
    let thesis = sim_core::jig::JigModel::thesis();
    let want = (thesis)
        .with_fitted_channels(
            &fit,
            kind,
            sim_core::jig::model::Estimator::StepLeastSquares,
            &[sim_core::jig::model::ChannelId::Gxx],
        )
        .expect("the plant");

    click(&c, "ident-use-channel").await;
    let status = wait_for("the use status", T, || testid_text(&c, "ident-use-status")).await;
    println!("{status}");
    assert!(
        status.contains("G_XX") && status.contains("eq 2.10"),
        "{status}"
    );
    let gain = input_value(&c, "model-gxx-gain").await;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1e-300);
    assert!(
        (gain - want.channels[0].gain).abs() <= 1e-6 * want.channels[0].gain.abs(),
        "{gain} vs {}",
        want.channels[0].gain
    );
    // The control loop runs on it: the cost the page shows is sim-core's on that model.
    let native = app::LoopEval::compute(&app::LoopKey {
        model: want.clone(),
        cost: sim_core::control::CostKind::Iae,
        decoupler: sim_core::jig::DecouplerChoice::Simple,
        coeffs: app::lab::START,
    })
    .expect("native loop");
    look_at(&c, "ctl-title").await;
    let shown = wait_for("the loop on the new plant", T, || async {
        let v = testid_value(&c, "ctl-cost-value").await?;
        close(v, native.evaluation.cost).then_some(v)
    })
    .await;
    println!(
        "IAE on the identified plant: {shown} (sim-core natively {})",
        native.evaluation.cost
    );
    foa_tests::reveal(&c, "ctl-decoupler").await;
    let decoupler = c
        .find(Locator::Css("[data-testid='ctl-decoupler']"))
        .await
        .expect("decoupler")
        .prop("value")
        .await
        .ok()
        .flatten();
    assert_eq!(decoupler.as_deref(), Some("simple"));
    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("plant-from-fit.png"), &shot).expect("artifact");

    // The fit's own uncertainty: 200 draws in the worker, opened as a person would, give
    // sim-core's numbers for this model natively (its covariance travels with the plant).
    let robust = app::lab::robustness(
        &want,
        sim_core::jig::DecouplerChoice::Simple,
        &app::lab::START,
    )
    .expect("native draws");
    look_at(&c, "ana-title").await;
    c.find(Locator::Css("[data-testid='ana-robust'] summary"))
        .await
        .expect("the uncertainty section")
        .click()
        .await
        .expect("open it");
    let p = wait_for("the draws", T, || async {
        testid_attr(&c, "ana-robust-pstable", "data-value")
            .await?
            .parse::<f64>()
            .ok()
    })
    .await;
    let ms = testid_attr(&c, "ana-robust-ms", "data-value")
        .await
        .and_then(|v| v.parse::<f64>().ok());
    let Some(ms) = ms else {
        let html = c
            .execute(
                "return document.querySelector(\"[data-testid='ana-robust']\").innerHTML;",
                vec![],
            )
            .await;
        panic!("no time in the uncertainty section: {html:?}");
    };
    assert_eq!(p, robust.p_stable);
    // The margins follow the curves.
    let total = wait_for("the draws' margins", T, || async {
        testid_attr(&c, "ana-robust-total-ms", "data-value")
            .await?
            .parse::<f64>()
            .ok()
    })
    .await;
    println!(
        "200 draws in {} workers: curves and P(stable) {ms:.0} ms, margins {total:.0} ms; \
         P(stable) {p} (sim-core natively {})",
        app::lab::ROBUST_WORKERS,
        robust.p_stable
    );
    let disk = testid_attr(&c, "ana-robust-disk", "data-value")
        .await
        .and_then(|v| v.parse::<f64>().ok())
        .expect("the disk margin's median");
    let want_disk = robust.disk_alpha.expect("stable draws").median;
    assert!(
        (disk - want_disk).abs() <= 1e-6 * want_disk.abs(),
        "{disk} vs {want_disk}"
    );
    for plot in ["ana-robust-fan", "ana-robust-loop", "ana-robust-instrument"] {
        wait_for(plot, T, || foa_tests::chart_maps(&c, plot)).await;
    }
    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("robust-from-fit.png"), &shot).expect("artifact");
    // With the workers started, each change of the loop draws again: the time a person waits
    // for the curves (the first answer above included starting three workers). Five changes
    // of α₁, each equal to sim-core's P(stable) natively.
    let mut warm = Vec::new();
    for (k, a1) in [21.0, 22.0, 23.0, 24.0, 25.0].into_iter().enumerate() {
        let before: u32 = testid_attr(&c, "ana-robust-ms", "data-request")
            .await
            .and_then(|v| v.parse().ok())
            .expect("the request number");
        look_at(&c, "ctl-title").await;
        foa_tests::set_value(&c, "ctl-a1", &a1.to_string()).await;
        look_at(&c, "ana-title").await;
        let total = wait_for(&format!("the draws after change {k}"), T, || async {
            let r: u32 = testid_attr(&c, "ana-robust-ms", "data-request")
                .await?
                .parse()
                .ok()?;
            let t = testid_attr(&c, "ana-robust-total-ms", "data-value").await?;
            (r > before).then_some(t)
        })
        .await;
        let fan = testid_attr(&c, "ana-robust-ms", "data-value")
            .await
            .and_then(|v| v.parse::<f64>().ok())
            .expect("the curves' time");
        let inside = testid_attr(&c, "ana-robust-ms", "data-worker-ms")
            .await
            .and_then(|v| v.parse::<f64>().ok())
            .expect("the time inside the workers");
        let fans_in = testid_attr(&c, "ana-robust-ms", "data-fans-in-ms")
            .await
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN);
        println!("curves {fan} ms: inside a worker {inside}, every share in at {fans_in}");
        let mut theta = app::lab::START;
        theta[0] = a1;
        let native = app::lab::robustness(&want, sim_core::jig::DecouplerChoice::Simple, &theta)
            .expect("native draws");
        let p = testid_attr(&c, "ana-robust-pstable", "data-value")
            .await
            .and_then(|v| v.parse::<f64>().ok());
        assert_eq!(p, Some(native.p_stable), "α₁ = {a1}");
        warm.push((fan, inside, total.parse::<f64>().unwrap_or(f64::NAN)));
    }
    println!(
        "200 draws with the workers running (curves, of them inside a worker, margins), ms: {warm:?}"
    );
    let mut fans: Vec<f64> = warm.iter().map(|w| w.0).collect();
    fans.sort_by(f64::total_cmp);
    // The aim is 100 ms (met here: see the README); the bound leaves room for a
    // loaded CI machine.
    assert!(fans[2] <= 150.0, "the curves' median time {} ms", fans[2]);
    look_at(&c, "ctl-title").await;
    foa_tests::set_value(&c, "ctl-a1", &app::lab::START[0].to_string()).await;

    // A robust search: the IAE's 90th percentile over 40 draws of the fit, in the worker,
    // gives sim-core's controller natively.
    let native_robust = app::lab::robust_tune(
        &want,
        sim_core::control::CostKind::Iae,
        sim_core::jig::DecouplerChoice::Simple,
        &app::lab::START,
        &mut sim_core::numerics::optimise::Silent,
    )
    .expect("native robust search");
    look_at(&c, "ctl-title").await;
    click(&c, "ctl-robust").await;
    click(&c, "ctl-run").await;
    wait_for("the robust search", T, || async {
        (testid_attr(&c, "ctl-state", "data-value").await? == "done").then_some(())
    })
    .await;
    let total = testid_attr(&c, "ctl-time-ms", "data-value")
        .await
        .unwrap_or_default();
    println!("robust search in the browser: {total} ms, from the start's 90th percentile {} to {} natively", native_robust.start_quantile_cost, native_robust.quantile_cost);
    for (k, want_a) in native_robust.theta.iter().enumerate() {
        let a = input_value(&c, &format!("ctl-a{}", k + 1)).await;
        assert!(
            (a - want_a).abs() <= 0.05 * want_a.abs().max(1e-3),
            "α{}: {a} vs {want_a}",
            k + 1
        );
    }
    click(&c, "ctl-robust").await;
    for (k, v) in app::lab::START.iter().enumerate() {
        set_value(&c, &format!("ctl-a{}", k + 1), &v.to_string()).await;
    }

    // A reload keeps the plant.
    tokio::time::sleep(Duration::from_millis(600)).await;
    c.refresh().await.expect("reload");
    control_idle(&c).await;
    let gain_after = input_value(&c, "model-gxx-gain").await;
    assert!(
        (gain_after - gain).abs() <= 1e-9 * gain.abs(),
        "{gain_after} vs {gain}"
    );

    // The link carries the identified plant into a fresh profile: the same plant, decoupler
    // and loop numbers there.
    let link = foa_tests::copy_link(&c).await;
    let other = driver.browser(1280, 900).await;
    other.goto(&link).await.expect("open the link");
    control_idle(&other).await;
    let gain_there = input_value(&other, "model-gxx-gain").await;
    assert!(
        (gain_there - gain).abs() <= 1e-9 * gain.abs(),
        "{gain_there} vs {gain}"
    );
    look_at(&other, "ctl-title").await;
    wait_for("the loop in the fresh profile", T, || async {
        let v = testid_value(&other, "ctl-cost-value").await?;
        close(v, native.evaluation.cost).then_some(())
    })
    .await;
    other.close().await.expect("close the fresh profile");

    // Undo (in the same visit): the model before.
    load_and_fit(&c, "x-step-0.2A.csv", "lm").await;
    click(&c, "ident-use-both").await;
    wait_for("both axes", T, || async {
        testid_text(&c, "ident-use-status")
            .await
            .filter(|s| s.contains("G_XX and G_YY"))
    })
    .await;
    assert!(close(input_value(&c, "model-gyy-gain").await, gain));
    click(&c, "ident-undo").await;
    wait_for("the undo", T, || async {
        testid_text(&c, "ident-use-status")
            .await
            .filter(|s| s.contains("previous model"))
    })
    .await;
    assert!(close(
        input_value(&c, "model-gyy-gain").await,
        thesis.channels[3].gain
    ));
    assert!(close(input_value(&c, "model-gxx-gain").await, gain));
    c.close().await.expect("close");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sine_sweep_is_identified_in_the_frequency_domain_and_used_as_the_plant() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    let f = load_and_fit(&c, "x-sweep-0.05A.csv", "sweep").await;
    // sim-core natively on the same file.
    let text = std::fs::read_to_string(workspace_root().join("public/data/x-sweep-0.05A.csv"))
        .expect("sample");
    let exp = app::lab::load_file(&text, "x-sweep-0.05A.csv")
        .expect("native read")
        .experiment;
    let (native, seen) =
        app::lab::fit_sweep_watched(&exp, &mut sim_core::numerics::optimise::Silent)
            .expect("native sweep fit");
    let want = native.natural_freq_hz.expect("fₙ");
    println!("sweep fit in the browser: fₙ = {f} Hz (sim-core natively {want} Hz)");
    assert!((f - want).abs() <= 1e-9 * want, "{f} vs {want}");
    // The printed channel is 2.08 Hz.
    assert!((f - 2.08).abs() < 0.01, "{f}");
    let bins = testid_attr(&c, "ident-etfe", "data-bins-used").await;
    assert_eq!(bins, Some(seen.bins_used.to_string()));
    let record_bins = testid_attr(&c, "ident-etfe", "data-record-bins").await;
    assert_eq!(record_bins, Some(seen.record_bins_used.to_string()));
    assert!(seen.record_bins_used > 400, "{}", seen.record_bins_used);
    println!(
        "ETFE: {}",
        testid_text(&c, "ident-etfe").await.unwrap_or_default()
    );
    // The frequency response is drawn: magnitude and phase on a log axis, the axes covering
    // the estimate's bins and the fitted model, and the pointer reads the resonance's
    // frequency back off it.
    let maps = wait_for("the ETFE plot's charts", T, || {
        chart_maps(&c, "ident-etfe-plot")
    })
    .await;
    assert_eq!(maps.len(), 2);
    assert!(maps[0].x_log && maps[1].x_log);
    // The page's default unit is Hz.
    let tau = std::f64::consts::TAU;
    let lo_hz = seen.etfe.first().map(|e| e.0 / tau).expect("bins");
    let hi_hz = seen.etfe.last().map(|e| e.0 / tau).expect("bins");
    assert!(maps[0].x.0 <= lo_hz && maps[0].x.1 >= hi_hz, "{maps:?}");
    let peak_db = seen
        .etfe
        .iter()
        .map(|e| e.1)
        .chain(seen.fitted.mag_db.iter().copied().filter(|v| v.is_finite()))
        .fold(f64::MIN, f64::max);
    assert!(maps[0].y.1 >= peak_db, "{} < {peak_db}", maps[0].y.1);
    let (fx, _) = point_at(&c, "ident-etfe-plot", 0, 0.5, 0.5).await;
    let shown = testid_attr(&c, "ident-pointer", "data-x")
        .await
        .and_then(|v| v.parse::<f64>().ok())
        .expect("the read-out");
    assert!((shown - fx).abs() <= 1e-9 * fx, "{shown} vs {fx}");
    click(&c, "ident-use-channel").await;
    let status = wait_for("the use status", T, || testid_text(&c, "ident-use-status")).await;
    assert!(status.contains("G_XX"), "{status}");
    let kind = exp.input_x.as_ref().expect("an X input").0;
    let model = (sim_core::jig::JigModel::thesis())
        .with_fitted_channels(
            &native,
            kind,
            sim_core::jig::model::Estimator::FrequencyDomain,
            &[sim_core::jig::model::ChannelId::Gxx],
        )
        .expect("the plant");
    let gain = input_value(&c, "model-gxx-w2").await;
    assert!(
        (gain - model.channels[0].stiffness_per_s2).abs()
            <= 1e-6 * model.channels[0].stiffness_per_s2,
        "{gain}"
    );
    c.close().await.expect("close");
}
