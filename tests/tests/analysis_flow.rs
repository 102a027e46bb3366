//! Real-browser test of the analysis panel: margins and the stability verdict of the control
//! panel's controller as sim-core computes them, updated when a coefficient is typed.

use app::lab::START;
use app::panels::analysis::analyse;
use fantoccini::Locator;
use foa_tests::{
    artifacts_dir, chart_maps, dist_dir, look_at, point_at, set_value, testid_attr, testid_value,
    wait_for, Driver, StaticServer,
};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

/// Drags on the root locus as a person would (press at the loop's own pole, move along a
/// branch, release) and checks the page's gain k and its poles against sim-core natively for
/// the point the page saw last; then moves the gain slider.
async fn drag_on_the_locus(c: &fantoccini::Client, v: &app::panels::analysis::ShapingView) {
    use fantoccini::actions::{InputSource, MouseActions, PointerAction, MOUSE_BUTTON_LEFT};
    let maps = wait_for("the locus's chart", T, || chart_maps(c, "ana-locus")).await;
    let m = &maps[0];
    // Canvas pixels to the viewport's CSS pixels.
    let rect: Vec<f64> = c
        .execute(
            "const el = document.querySelector(\"[data-testid='ana-locus']\");
             el.scrollIntoView({block: 'center'});
             const r = el.getBoundingClientRect();
             return [r.left, r.top, r.width / el.width, r.height / el.height];",
            vec![],
        )
        .await
        .expect("the canvas's place")
        .as_array()
        .expect("numbers")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect();
    let to_view = |z: sim_core::Complex64| {
        let px = m.px.0 + (z.re - m.x.0) / (m.x.1 - m.x.0) * (m.px.1 - m.px.0);
        let py = m.py.0 + (z.im - m.y.0) / (m.y.1 - m.y.0) * (m.py.1 - m.py.0);
        (rect[0] + px * rect[2], rect[1] + py * rect[3])
    };
    let inside = |z: &&sim_core::Complex64| {
        z.re > m.x.0.min(m.x.1)
            && z.re < m.x.0.max(m.x.1)
            && z.im > m.y.0.min(m.y.1)
            && z.im < m.y.0.max(m.y.1)
    };
    // From the highest pole at k = 1 to that branch's pole three grid gains up.
    let one = v.gains.iter().position(|k| *k == 1.0).expect("k = 1");
    let top = |poles: &[sim_core::Complex64]| {
        poles
            .iter()
            .filter(inside)
            .copied()
            .max_by(|a, b| a.im.total_cmp(&b.im))
            .expect("a pole in view")
    };
    let (from, to) = (to_view(top(&v.locus[one])), to_view(top(&v.locus[one + 3])));
    let mv = |(x, y): (f64, f64)| PointerAction::MoveTo {
        duration: Some(Duration::from_millis(50)),
        x: x.round(),
        y: y.round(),
    };
    let mid = (0.5 * (from.0 + to.0), 0.5 * (from.1 + to.1));
    let drag = MouseActions::new("mouse".into())
        .then(mv(from))
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        })
        .then(mv(mid))
        .then(mv(to))
        .then(PointerAction::Up {
            button: MOUSE_BUTTON_LEFT,
        });
    c.perform_actions(drag).await.expect("drag on the locus");
    c.release_actions().await.expect("release");
    let got = wait_for("the dragged gain", T, || async {
        testid_attr(c, "ana-locus-k", "data-value")
            .await?
            .parse::<f64>()
            .ok()
    })
    .await;
    // The point the page saw last (the pointer read-out) gives sim-core's gain natively.
    let (x, y) = (
        testid_attr(c, "ana-pointer", "data-x")
            .await
            .and_then(|v| v.parse::<f64>().ok())
            .expect("x"),
        testid_attr(c, "ana-pointer", "data-y")
            .await
            .and_then(|v| v.parse::<f64>().ok())
            .expect("y"),
    );
    let per = |p: (f64, f64), r: (f64, f64)| ((p.1 - p.0) / (r.1 - r.0)).abs();
    let want = v
        .locus_form
        .gain_nearest(
            &v.gains,
            &v.locus,
            sim_core::Complex64::new(x, y),
            (per(m.px, m.x), per(m.py, m.y)),
        )
        .expect("native gain");
    assert!(same(got, want), "dragged to k = {got}, natively {want}");
    // The marked poles are as near the pointer as any point of the drawn locus (on screen).
    let weight = (per(m.px, m.x), per(m.py, m.y));
    let dist = |poles: &[sim_core::Complex64]| {
        poles
            .iter()
            .map(|p| (weight.0 * (p.re - x)).hypot(weight.1 * (p.im - y)))
            .fold(f64::INFINITY, f64::min)
    };
    let at_got = dist(&v.locus_form.poles(got).expect("poles"));
    let grid = v
        .locus
        .iter()
        .map(|p| dist(p))
        .fold(f64::INFINITY, f64::min);
    assert!(
        at_got <= grid + 1e-9,
        "k = {got} puts a pole {at_got} px from the pointer, the drawn locus {grid} px"
    );
    let at = app::panels::analysis::LocusPoint::of(v, got).expect("native poles");
    let unstable = testid_attr(c, "ana-locus-k", "data-unstable").await;
    assert_eq!(unstable, Some(at.unstable_poles().to_string()));
    let zeta = testid_attr(c, "ana-locus-k", "data-zeta").await;
    assert_eq!(
        zeta,
        Some(
            at.least_damping()
                .map(|z| z.to_string())
                .unwrap_or_default()
        )
    );
    println!(
        "root locus dragged to k = {got:.4}: {} pole(s) in the RHP, least damping {:?}",
        at.unstable_poles(),
        at.least_damping()
    );
    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("root-locus-drag.png"), &shot).expect("artifact");
    // The slider: k = 10^1.5, the poles sim-core gives there.
    c.execute(
        "const el = document.querySelector(\"[data-testid='ana-locus-k-slider']\");
         el.value = '1.5';
         el.dispatchEvent(new Event('input', { bubbles: true }));",
        vec![],
    )
    .await
    .expect("move the slider");
    let k = 10f64.powf(1.5);
    wait_for("the slider's gain", T, || async {
        let g = testid_attr(c, "ana-locus-k", "data-value")
            .await?
            .parse::<f64>()
            .ok()?;
        same(g, k).then_some(())
    })
    .await;
    let at = app::panels::analysis::LocusPoint::of(v, k).expect("native poles");
    assert_eq!(
        testid_attr(c, "ana-locus-k", "data-unstable").await,
        Some(at.unstable_poles().to_string())
    );
    foa_tests::click(c, "ana-locus-reset").await;
    wait_for("k back to 1", T, || async {
        testid_attr(c, "ana-locus-k", "data-value")
            .await
            .filter(|v| v.is_empty())
            .map(|_| ())
    })
    .await;
}

fn same(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * b.abs()
}

/// The exact values (`data-value`, "inf" for ∞) of the number cells of the table row `id`.
async fn row_values(c: &fantoccini::Client, id: &str) -> Vec<f64> {
    let v = c
        .execute(
            "return [...document.querySelectorAll(`[data-testid='${arguments[0]}'] td.num`)].map(td => td.dataset.value);",
            vec![id.into()],
        )
        .await
        .expect("read the row");
    v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str())
                .map(|x| {
                    if x == "inf" {
                        f64::INFINITY
                    } else {
                        x.parse().unwrap_or(f64::NAN)
                    }
                })
                .collect()
        })
        .unwrap_or_default()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn margins_follow_the_controller() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1000).await;
    c.goto(&server.url()).await.expect("open the app");
    let mut theta = START;
    for step in 0..2 {
        let key = app::LoopKey::thesis(
            sim_core::control::CostKind::Iae,
            sim_core::jig::DecouplerChoice::Printed,
            &theta,
        );
        let want = analyse(&key).expect("native analysis");
        look_at(&c, "ana-title").await;
        wait_for(&format!("the margins of {theta:?}"), T, || async {
            let pm = testid_value(&c, "ana-pm").await?;
            let gm = testid_value(&c, "ana-gm").await?;
            (same(pm, want.margins.phase_margin_deg) && same(gm, want.margins.gain_margin))
                .then_some(())
        })
        .await;
        // The loop-shaping section, opened as a person would (it computes only while open):
        // Ms, Mt and the three disk margins, sim-core's numbers.
        if step == 0 {
            assert!(
                row_values(&c, "ana-ms").await.is_empty(),
                "computed while closed"
            );
            foa_tests::open_section(&c, "ana-shaping").await;
        }
        let want_view = app::panels::analysis::loop_shaping(
            &app::LoopEval::compute(&key).expect("native loop"),
            &want,
        )
        .expect("native shaping");
        let want_shape = want_view.shape;
        wait_for("the loop-shaping table", T, || async {
            let ms = row_values(&c, "ana-ms").await;
            ms.first()
                .filter(|m| same(**m, want_shape.ms.norm))
                .map(|_| ())
        })
        .await;
        let ms = row_values(&c, "ana-ms").await;
        let mt = row_values(&c, "ana-mt").await;
        assert!(
            same(ms[0], want_shape.ms.norm),
            "Ms {ms:?} vs {:?}",
            want_shape.ms
        );
        assert!(
            same(mt[0], want_shape.mt.norm),
            "Mt {mt:?} vs {:?}",
            want_shape.mt
        );
        for (id, d) in ["ana-disk-t", "ana-disk-balanced", "ana-disk-s"]
            .iter()
            .zip(&want_shape.disk)
        {
            let got = row_values(&c, id).await;
            assert_eq!(got.len(), 3, "{id}: {got:?}");
            for (g, w) in got
                .iter()
                .zip([d.alpha, d.gain_margin_db, d.phase_margin_deg])
            {
                assert!(same(*g, w), "{id}: {got:?} vs {d:?}");
            }
        }
        println!(
            "loop shaping in the page for {theta:?}: Ms {:.4}, Mt {:.4}, balanced disk α {:.4} ({:.2} dB, {:.2}°)",
            ms[0], mt[0], want_shape.disk[1].alpha, want_shape.disk[1].gain_margin_db, want_shape.disk[1].phase_margin_deg
        );
        // The root locus's stable gains, and the locus and Nichols chart drawn.
        let (lo, hi) = want_view.stable_gains.expect("stable at k = 1");
        let got = (
            testid_attr(&c, "ana-locus-stable", "data-low").await,
            testid_attr(&c, "ana-locus-stable", "data-high").await,
        );
        assert_eq!(got, (Some(lo.to_string()), Some(hi.to_string())));
        for id in ["ana-locus", "ana-nichols"] {
            wait_for(&format!("the charts of {id}"), T, || chart_maps(&c, id)).await;
        }
        println!("root locus: stable for k from {lo} to {hi} of the grid");
        if step == 0 {
            drag_on_the_locus(&c, &want_view).await;
        }
        // The Gang of Four is drawn: four curves on a log axis over the Bode grid.
        let maps = wait_for("the Gang of Four's charts", T, || {
            chart_maps(&c, "ana-gang")
        })
        .await;
        assert!(
            maps[0].x_log && maps[0].desc.1 == "magnitude (dB)",
            "{maps:?}"
        );
        let rhp = testid_value(&c, "ana-rhp").await.expect("verdict");
        assert_eq!(rhp as usize, want.margins.closed_loop_rhp_poles);
        // The spectra come from a worker, a moment after the rest.
        let r = &want.responses;
        let want_peak = app::panels::analysis::spectra_view(&r[1], &r[2], r[0][1] - r[0][0])
            .peak_hz
            .expect("a peak");
        wait_for("the spectrum's peak", T, || async {
            let peak = testid_value(&c, "ana-spectrum-peak-hz").await?;
            same(peak, want_peak).then_some(())
        })
        .await;
        if step == 0 {
            theta[0] = 60.0;
            set_value(&c, "ctl-a1", "60").await;
        }
    }
    let draws_of = || async {
        testid_attr(&c, "ana-bode", "data-draws")
            .await
            .and_then(|v| v.parse::<u32>().ok())
            .unwrap_or(0)
    };
    let draws = draws_of().await;
    assert!(draws >= 2, "redrawn {draws} times");
    let nyquist: u32 = testid_attr(&c, "ana-nyquist", "data-draws")
        .await
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    assert!(nyquist >= 2, "Nyquist plot drawn {nyquist} times");
    // The peak control force is sim-core's for the last coefficients.
    let want = analyse(&app::LoopKey::thesis(
        sim_core::control::CostKind::Iae,
        sim_core::jig::DecouplerChoice::Printed,
        &theta,
    ))
    .expect("native analysis");
    let force = testid_value(&c, "ana-peak-force-n").await.expect("force");
    assert!(
        same(force, want.peak_control_force_n.expect("stable")),
        "{force}"
    );
    // Off screen the panel does not recompute; scrolled to, it catches up.
    look_at(&c, "ctl-title").await;
    theta[0] = 45.0;
    set_value(&c, "ctl-a1", "45").await;
    let off_screen = c
        .execute(
            "const r = document.querySelector(\"section[aria-labelledby='ana-title']\").getBoundingClientRect(); return r.top >= window.innerHeight || r.bottom <= 0;",
            vec![],
        )
        .await
        .expect("layout")
        .as_bool()
        .unwrap_or(false);
    if off_screen {
        tokio::time::sleep(std::time::Duration::from_millis(300)).await;
        assert_eq!(draws_of().await, draws, "redrawn while off screen");
    }
    let want = analyse(&app::LoopKey::thesis(
        sim_core::control::CostKind::Iae,
        sim_core::jig::DecouplerChoice::Printed,
        &theta,
    ))
    .expect("native analysis");
    look_at(&c, "ana-title").await;
    wait_for("the margins after scrolling back", T, || async {
        let pm = testid_value(&c, "ana-pm").await?;
        same(pm, want.margins.phase_margin_deg).then_some(())
    })
    .await;
    assert!(draws_of().await > draws, "not redrawn when shown");
    // The pointer read-out: the values under the pointer on the spectrum and the Bode plot.
    for (id, chart) in [("ana-spectrum", 0), ("ana-bode", 1)] {
        let (x, y) = point_at(&c, id, chart, 0.3, 0.6).await;
        wait_for(&format!("the read-out over {id}"), T, || async {
            let gx = testid_attr(&c, "ana-pointer", "data-x")
                .await?
                .parse::<f64>()
                .ok()?;
            let gy = testid_attr(&c, "ana-pointer", "data-y")
                .await?
                .parse::<f64>()
                .ok()?;
            (same(gx, x) && same(gy, y)).then_some(())
        })
        .await;
    }
    let text = foa_tests::testid_text(&c, "ana-pointer")
        .await
        .unwrap_or_default();
    assert!(text.contains("phase (deg)"), "{text}");

    // The length toggle: deflections in m are the mm ones over 1000.
    let in_mm = chart_maps(&c, "ana-xy").await.expect("charts")[0].clone();
    assert_eq!(in_mm.desc.1, "tip deflection (mm)");
    foa_tests::click(&c, "unit-m").await;
    let in_m = wait_for("the plots in m", T, || async {
        chart_maps(&c, "ana-xy")
            .await
            .map(|m| m[0].clone())
            .filter(|m| m.desc.1 == "tip deflection (m)")
    })
    .await;
    assert!(same(in_m.y.0, in_mm.y.0 * 1e-3) && same(in_m.y.1, in_mm.y.1 * 1e-3));
    let portrait = chart_maps(&c, "ana-portrait").await.expect("charts");
    assert_eq!(portrait[0].desc.0, "x (m)");

    look_at(&c, "ana-title").await;
    let panel = c
        .find(Locator::Css("section[aria-labelledby='ana-title']"))
        .await
        .expect("panel");
    let shot = panel.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("analysis-panel.png"), &shot).expect("artifact");
    c.close().await.expect("close");
}
