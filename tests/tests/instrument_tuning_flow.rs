//! Real-browser test of tuning for the instrument: the "Bandwidth" cost's search and the
//! trade-off of band against coil current, each against sim-core natively, and a trade-off
//! point taken as the controller, as a person would.

use app::lab::{tuner, START};
use fantoccini::Locator;
use foa_tests::{
    artifacts_dir, click, control_idle, dist_dir, look_at, set_value, testid_attr, testid_value,
    wait_for, Driver, StaticServer,
};
use sim_core::control::CostKind;
use sim_core::jig::{DecouplerChoice, JigModel, PresetId};
use sim_core::numerics::optimise::RunState;
use std::time::Duration;

const T: Duration = Duration::from_secs(120);

/// wasm's libm and the native one differ in the last bits, and a search amplifies that.
fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-12)
}

async fn cell(c: &fantoccini::Client, row: &str, col: usize) -> Option<f64> {
    let td = c
        .find(Locator::Css(&format!(
            "[data-testid='{row}'] td:nth-child({col})"
        )))
        .await
        .ok()?;
    td.attr("data-value").await.ok().flatten()?.parse().ok()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_bandwidth_cost_and_the_tradeoff_match_sim_core() {
    let (fp, _) = JigModel::preset(PresetId::FirstPrinciples);
    let decoupler = DecouplerChoice::None;
    // Native: the search the page runs, to its end.
    let mut run = tuner(&fp, CostKind::Bandwidth, decoupler)
        .expect("tuner")
        .start(&START)
        .expect("start");
    while run.advance(50) == RunState::Running {}
    let native = run.finish(false).expect("finish").best;
    let native_band = native.instrument_band_hz.expect("a band");
    assert!(native.cost < 0.0, "{native:?}");

    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1000).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    look_at(&c, "model-title").await;
    set_value(&c, "model-preset", "first-principles").await;
    look_at(&c, "ctl-title").await;
    foa_tests::reveal(&c, "ctl-cost").await;
    c.find(Locator::Css("[data-testid='ctl-cost']"))
        .await
        .expect("cost picker")
        .select_by_value("bandwidth")
        .await
        .expect("pick the bandwidth");
    // The start point's band is shown before any search.
    for (k, v) in START.iter().enumerate() {
        set_value(&c, &format!("ctl-a{}", k + 1), &v.to_string()).await;
    }
    click(&c, "ctl-run").await;
    wait_for("the search to finish", T, || async {
        (testid_attr(&c, "ctl-state", "data-value").await? == "done").then_some(())
    })
    .await;
    let band = wait_for("the band", T, || async {
        testid_attr(&c, "ctl-band-hz", "data-value")
            .await?
            .parse::<f64>()
            .ok()
    })
    .await;
    let cost = testid_attr(&c, "ctl-cost-value", "data-value")
        .await
        .and_then(|v| v.parse::<f64>().ok())
        .expect("cost");
    println!("browser: band {band} Hz, cost {cost}; native band {native_band} Hz");
    assert!(close(band, native_band, 0.02), "{band} vs {native_band}");
    assert!(
        close(cost, -band.min(fp.sensor.sample_rate_hz / 10.0), 1e-9),
        "the cost is minus the band credited: {cost} vs {band}"
    );

    // The trade-off, from the tuned controller. Its searches are local and wasm's libm
    // differs from the native one in the last bits, which a chain of searches amplifies: each
    // row is checked by evaluating its own controller natively under its limit, and the
    // sweep's promises (the band never falls as the limit grows; no row's controller does
    // better under another row's limit) are checked on those evaluations.
    click(&c, "ctl-tradeoff").await;
    let n = app::lab::TRADEOFF_POINTS;
    wait_for("the trade-off table", T, || async {
        (testid_attr(&c, "ctl-state", "data-value").await? == "idle").then_some(())?;
        cell(&c, &format!("ctl-tradeoff-{}", n - 1), 1).await
    })
    .await;
    let base = tuner(&fp, CostKind::Bandwidth, decoupler).expect("tuner");
    let mut rows = Vec::new();
    for (k, &want_limit) in app::lab::tradeoff_limits(&fp).iter().enumerate() {
        let row = format!("ctl-tradeoff-{k}");
        let limit = cell(&c, &row, 1).await.expect("limit");
        assert!(close(limit, want_limit, 1e-12), "{limit} vs {want_limit}");
        let theta: Vec<f64> = testid_attr(&c, &row, "data-theta")
            .await
            .expect("the row's controller")
            .split(',')
            .map(|v| v.parse().expect("a number"))
            .collect();
        let t = sim_core::control::tune::Tuner::new(
            base.template.clone(),
            sim_core::control::tune::TuneSpec {
                max_current_a: limit,
                ..base.spec
            },
        )
        .expect("tuner at the limit");
        let ev = t.evaluate(&theta).expect("native evaluation");
        let got = cell(&c, &row, 2).await;
        if ev.cost <= 0.0 {
            let want = ev.instrument_band_hz.expect("a band");
            let got = got.expect("a band");
            assert!(close(got, want, 1e-6), "limit {limit}: {got} vs {want}");
            let peak = cell(&c, &row, 3).await.expect("peak");
            assert!(close(peak, ev.peak_current_a, 1e-6), "{peak} vs {ev:?}");
            assert!(peak <= limit + 1e-9, "{peak} over {limit}");
        } else {
            assert_eq!(got, None, "limit {limit}: infeasible natively, {ev:?}");
        }
        rows.push((t, theta, ev.cost));
    }
    println!(
        "trade-off in the browser: {:?} (minus the credited band, Hz, or the excess)",
        rows.iter().map(|r| r.2).collect::<Vec<_>>()
    );
    for (i, (t, _, own)) in rows.iter().enumerate() {
        for (j, (_, theta, _)) in rows.iter().enumerate() {
            let other = t.cost(theta);
            assert!(
                other >= own - 1e-6 * own.abs(),
                "row {j}'s controller beats row {i}'s under its limit: {other} vs {own}"
            );
        }
    }
    for w in rows.windows(2) {
        assert!(w[1].2 <= w[0].2 + 1e-9, "the band fell as the limit grew");
    }
    // The curve: its axes hold every limit and every feasible band (log₁₀ Hz).
    let maps = wait_for("the trade-off curve", T, || {
        foa_tests::chart_maps(&c, "ctl-tradeoff-plot")
    })
    .await;
    let m = &maps[0];
    let limits = app::lab::tradeoff_limits(&fp);
    for (k, limit) in limits.iter().enumerate() {
        let row = format!("ctl-tradeoff-{k}");
        if let Some(band) = cell(&c, &row, 2).await {
            assert!(
                m.x.0 <= *limit
                    && *limit <= m.x.1
                    && m.y.0 <= band.log10()
                    && band.log10() <= m.y.1,
                "limit {limit} A, band {band} Hz outside the curve's axes {m:?}"
            );
        }
    }
    c.execute(
        "document.querySelector(\"[data-testid='ctl-tradeoff-plot']\").scrollIntoView({block: 'center'});",
        vec![],
    )
    .await
    .expect("scroll to the curve");
    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("instrument-tradeoff.png"), &shot).expect("artifact");

    // Take the tightest limit's controller: it becomes the loop's, and its band is read out.
    let pick = rows
        .iter()
        .position(|r| r.2 <= 0.0)
        .expect("a feasible point");
    c.find(Locator::Css(&format!(
        "[data-testid='ctl-tradeoff-{pick}'] button[data-use]"
    )))
    .await
    .expect("use button")
    .click()
    .await
    .expect("use");
    let want = rows[pick]
        .0
        .evaluate(&rows[pick].1)
        .expect("evaluation")
        .instrument_band_hz
        .expect("band");
    wait_for("the picked controller's band", T, || async {
        let b = testid_attr(&c, "ctl-band-hz", "data-value")
            .await?
            .parse::<f64>()
            .ok()?;
        close(b, want, 0.02).then_some(())
    })
    .await;
    let a1 = foa_tests::input_value(&c, "ctl-a1").await;
    assert!(
        close(a1, rows[pick].1[0], 1e-6),
        "{a1} vs {:?}",
        rows[pick].1
    );
    // The accelerometer panel reads it (sim-core's scale factor for this controller, once the
    // panel has caught up): within ±3 dB of the truth.
    let th = &rows[pick].1;
    let picked = fp
        .thesis_loop(
            decoupler,
            sim_core::control::LeadLag {
                a1: th[0],
                a2: th[1],
                a3: th[2],
                a4: th[3],
            },
        )
        .expect("the picked loop");
    let want_scale = sim_core::instrument::accelerometer::instrument(&picked)
        .expect("native instrument")
        .scale_factor;
    look_at(&c, "acc-title").await;
    let scale = wait_for("the picked controller's scale factor", T, || async {
        let s = testid_value(&c, "acc-scale").await?;
        close(s, want_scale, 1e-6).then_some(s)
    })
    .await;
    assert!(
        (0.5f64.sqrt()..=2f64.sqrt()).contains(&scale.abs()),
        "scale factor {scale}"
    );
    c.close().await.expect("close session");
}
