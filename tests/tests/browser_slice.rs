//! Real-browser test of the first vertical slice: both plots draw, the damping slider moves
//! with the keyboard, and the read-outs show what sim-core computes natively.

use app::state::PlantParams;
use fantoccini::{key::Key, Client, Locator};
use foa_tests::{
    artifacts_dir, dist_dir, testid_attr, testid_text, wait_for, workspace_root, Driver,
    StaticServer,
};
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

/// Expected (peak Hz, settling s) for damping `c`, computed natively by the same code path.
fn expected(c: f64) -> (f64, f64) {
    let p = PlantParams {
        damping_coeff_per_s: c,
        ..PlantParams::default()
    };
    let o = p.overview().expect("overview");
    (
        o.resonant_peak_hz.expect("resonant peak"),
        o.step_info
            .and_then(|i| i.settling_time_s)
            .expect("settled"),
    )
}

async fn number(c: &Client, testid: &str) -> Option<f64> {
    testid_attr(c, testid, "data-value").await?.parse().ok()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

/// True when the canvas has any non-white pixel.
async fn canvas_has_ink(c: &Client, testid: &str) -> bool {
    let js = format!(
        "const c = document.querySelector(\"[data-testid='{testid}']\");
         if (!c) return false;
         const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
         let ink = 0;
         for (let i = 0; i < d.length; i += 4) {{ if (d[i] < 200 || d[i+1] < 200 || d[i+2] < 200) ink++; }}
         return ink;"
    );
    c.execute(&js, vec![])
        .await
        .ok()
        .and_then(|v| v.as_u64())
        .map(|n| n > 2000)
        .unwrap_or(false)
}

async fn canvas_png(c: &Client, testid: &str) -> String {
    let js = format!(
        "return document.querySelector(\"[data-testid='{testid}']\").toDataURL('image/png');"
    );
    c.execute(&js, vec![])
        .await
        .expect("toDataURL")
        .as_str()
        .unwrap_or_default()
        .to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slider_redraws_plots_with_sim_core_numbers() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1100).await;
    let t_load = std::time::Instant::now();
    // The Learn step, by its deep link: the eq 5.5 plant and the string's modes.
    c.goto(&format!("{}#learn", server.url()))
        .await
        .expect("open the app");

    // Both plots draw.
    wait_for("both canvases to draw", T, || async {
        let a = testid_attr(&c, "step-plot", "data-draws")
            .await?
            .parse::<u32>()
            .ok()?;
        (a >= 1).then_some(())
    })
    .await;
    let first_plot_ms = t_load.elapsed().as_secs_f64() * 1e3;
    assert!(canvas_has_ink(&c, "step-plot").await, "step plot is blank");
    assert!(canvas_has_ink(&c, "bode-plot").await, "Bode plot is blank");
    let page_ms: f64 = testid_attr(&c, "step-plot", "data-first-draw-ms")
        .await
        .and_then(|v| v.parse().ok())
        .expect("the page's first-draw time");
    println!(
        "first plot drawn {page_ms:.0} ms after navigation (page clock); the driver saw it after {first_plot_ms:.0} ms"
    );
    assert!(page_ms < 2000.0, "first plot after {page_ms} ms");

    // Initial numbers are the printed plant's, as computed natively.
    let (pk0, ts0) = expected(0.4902);
    let pk = wait_for("peak read-out", T, || number(&c, "peak-freq-hz")).await;
    let ts = wait_for("settling read-out", T, || number(&c, "settling-time-s")).await;
    assert!(close(pk, pk0, 1e-9), "peak {pk} Hz vs native {pk0}");
    assert!(close(ts, ts0, 1e-9), "settling {ts} s vs native {ts0}");
    let text = testid_text(&c, "peak-freq-hz").await.unwrap_or_default();
    assert!(text.contains("Hz"), "peak read-out without unit: {text}");

    // The reproduction table lists every check sim-core makes, with our values.
    let report = sim_core::report::reproduction::reproduction_report().expect("report");
    // (It is computed after the first paint, so wait for its rows.)
    wait_for("the reproduction table", T, || async {
        let rows = c
            .find_all(Locator::Css(
                "[data-testid='repro-table'] tbody tr[data-testid]",
            ))
            .await
            .ok()?;
        (rows.len() == report.len()).then_some(())
    })
    .await;
    for (k, item) in report.iter().enumerate() {
        let cell = c
            .find(Locator::Css(&format!(
                "[data-testid='repro-row-{k}'] td[data-value]"
            )))
            .await
            .expect("row with a value");
        let ours: f64 = cell
            .attr("data-value")
            .await
            .ok()
            .flatten()
            .and_then(|v| v.parse().ok())
            .expect("numeric value");
        assert!(
            ours == item.ours || close(ours, item.ours, 1e-12),
            "row {k}: {ours} vs {}",
            item.ours
        );
    }

    let step_before = canvas_png(&c, "step-plot").await;
    let bode_before = canvas_png(&c, "bode-plot").await;
    let draws_before: u32 = testid_attr(&c, "step-plot", "data-draws")
        .await
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);

    // Move the slider with the keyboard, as a person would: focus it and press → 20 times.
    foa_tests::reveal(&c, "damping-slider").await;
    let slider = c
        .find(Locator::Css("[data-testid='damping-slider']"))
        .await
        .expect("slider");
    let presses = 20;
    for _ in 0..presses {
        slider
            .send_keys(&char::from(Key::Right).to_string())
            .await
            .expect("key press");
    }
    let value: f64 = wait_for("slider value to move", T, || async {
        let v: f64 = slider.prop("value").await.ok()??.parse().ok()?;
        (v > 0.4902 + 0.5 * presses as f64 * 0.05).then_some(v)
    })
    .await;
    assert!(
        (value - (0.4902 + presses as f64 * 0.05)).abs() < 1e-9,
        "slider moved to {value}"
    );

    let (pk1, ts1) = expected(value);
    wait_for("read-outs to update", T, || async {
        let pk = number(&c, "peak-freq-hz").await?;
        let ts = number(&c, "settling-time-s").await?;
        (close(pk, pk1, 1e-9) && close(ts, ts1, 1e-9)).then_some(())
    })
    .await;
    assert!(
        ts1 < ts0 * 0.5,
        "more damping must settle faster: {ts1} vs {ts0}"
    );
    assert!(
        pk1 < pk0,
        "more damping lowers the resonant frequency: {pk1} vs {pk0}"
    );

    // Both plots were redrawn with different content.
    let draws_after: u32 = testid_attr(&c, "step-plot", "data-draws")
        .await
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    assert!(draws_after > draws_before, "plots were not redrawn");
    assert_ne!(
        canvas_png(&c, "step-plot").await,
        step_before,
        "step plot unchanged"
    );
    assert_ne!(
        canvas_png(&c, "bode-plot").await,
        bode_before,
        "Bode plot unchanged"
    );

    // The timing read-out measured the changes.
    let count: usize = testid_attr(&c, "redraw-timing", "data-count")
        .await
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let p95: f64 = testid_attr(&c, "redraw-timing", "data-p95-ms")
        .await
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN);
    println!("redraw p95 {p95:.2} ms over {count} slider changes");
    assert!(count >= 1 && p95.is_finite(), "no redraw timings recorded");
    assert!(p95 < 100.0, "slider redraw p95 {p95} ms is far too slow");

    // A typed value outside the range gives a clear message and keeps the last good state.
    foa_tests::reveal(&c, "damping-number").await;
    let num = c
        .find(Locator::Css("[data-testid='damping-number']"))
        .await
        .expect("number input");
    num.clear().await.expect("clear");
    num.send_keys(&format!("-5{}", char::from(Key::Enter)))
        .await
        .expect("type");
    let msg = wait_for("input error", T, || testid_text(&c, "input-error")).await;
    assert!(msg.contains("between"), "unclear error message: {msg}");
    let ts_kept = number(&c, "settling-time-s").await.unwrap_or(f64::NAN);
    assert!(close(ts_kept, ts1, 1e-12), "bad input changed the state");

    // The string panel: pick the third mode, then take the tip magnet off, as a person would;
    // the frequency read-out follows sim-core's cantilever modes and the drawing changes.
    use sim_core::physics::beam::{cantilever_modes, BeamProperties};
    let with_tip = cantilever_modes(&BeamProperties::thesis_table_5_1(), 4).expect("modes");
    let mut bare_props = BeamProperties::thesis_table_5_1();
    bare_props.tip_mass_kg = 0.0;
    bare_props.tip_inertia_kg_m2 = 0.0;
    let bare = cantilever_modes(&bare_props, 4).expect("modes");
    let f1 = wait_for("mode read-out", T, || number(&c, "mode-freq-hz")).await;
    assert!(
        close(f1, with_tip[0].freq_hz, 1e-12),
        "mode 1 {f1} Hz vs {}",
        with_tip[0].freq_hz
    );
    assert!(canvas_has_ink(&c, "mode-plot").await, "mode plot is blank");
    let mode_before = canvas_png(&c, "mode-plot").await;
    foa_tests::reveal(&c, "mode-3").await;
    c.find(Locator::Css("[data-testid='mode-3']"))
        .await
        .expect("mode 3 button")
        .click()
        .await
        .expect("click mode 3");
    wait_for("mode 3 frequency", T, || async {
        let f = number(&c, "mode-freq-hz").await?;
        close(f, with_tip[2].freq_hz, 1e-12).then_some(())
    })
    .await;
    assert_ne!(
        canvas_png(&c, "mode-plot").await,
        mode_before,
        "mode plot unchanged"
    );
    foa_tests::reveal(&c, "tip-mass").await;
    c.find(Locator::Css("[data-testid='tip-mass']"))
        .await
        .expect("tip-mass box")
        .click()
        .await
        .expect("click tip mass");
    wait_for("bare-string mode 3 frequency", T, || async {
        let f = number(&c, "mode-freq-hz").await?;
        close(f, bare[2].freq_hz, 1e-12).then_some(())
    })
    .await;
    let lambda = number(&c, "mode-lambda").await.unwrap_or(f64::NAN);
    assert!(
        (lambda - 7.854_757_438).abs() < 1e-8,
        "bare third root {lambda}"
    );

    // Screenshot for the README (the real app, from this run) and as an artifact.
    num.clear().await.expect("clear");
    num.send_keys(&format!("0.4902{}", char::from(Key::Enter)))
        .await
        .expect("type");
    wait_for("reset to the printed damping", T, || async {
        let ts = number(&c, "settling-time-s").await?;
        close(ts, ts0, 1e-9).then_some(())
    })
    .await;
    let png = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("plant-panel.png"), &png).expect("write artifact");
    let docs = workspace_root().join("docs");
    let _ = std::fs::create_dir_all(&docs);
    std::fs::write(docs.join("screenshot.png"), &png).expect("write README screenshot");
    eprintln!("closing session");
    c.close().await.expect("close session");
    eprintln!("session closed");
}
