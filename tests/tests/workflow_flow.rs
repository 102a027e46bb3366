//! Real-browser tests of the workflow at 1440×900, 1280×800 and 390×844: every step by click
//! and by keyboard (arrows, Home, End), its deep link and Back, no sideways scroll, a
//! screenshot of every step at two sizes; the three guided starts against sim-core natively;
//! the summary bar; a "Try this" exercise graded; the instrument's advice leading to the start
//! that works; and the README's picture of the Control step with its live plots.

use app::workflow::{GuidedStart, Step};
use fantoccini::{key::Key, Client, Locator};
use foa_tests::{
    artifacts_dir, click, control_idle, dist_dir, go_to_step, set_value, testid_attr, testid_text,
    testid_value, wait_for, workspace_root, Driver, StaticServer,
};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

async fn js(c: &Client, script: &str) -> serde_json::Value {
    c.execute(script, vec![]).await.expect("run a script")
}

/// The step the page shows, its address's fragment, the selected tabs and the focused
/// element's id.
async fn where_am_i(c: &Client) -> (String, String, Vec<String>, String) {
    let v = js(
        c,
        "return [document.querySelector('main').dataset.step, location.hash,
                 [...document.querySelectorAll('[role=tab][aria-selected=true]')].map(t => t.id),
                 document.activeElement ? document.activeElement.id : ''];",
    )
    .await;
    let s = |x: &serde_json::Value| x.as_str().unwrap_or_default().to_string();
    (
        s(&v[0]),
        s(&v[1]),
        v[2].as_array()
            .map(|a| a.iter().map(s).collect())
            .unwrap_or_default(),
        s(&v[3]),
    )
}

/// Checks that exactly the panels of `step` are shown, each with a visible heading, and
/// that the page does not scroll sideways.
async fn shows_only(c: &Client, step: Step, size: (u32, u32)) {
    let v = js(
        c,
        "const parts = [...document.querySelectorAll('main > section[data-steps]')];
         return [parts.map(p => [p.dataset.steps, getComputedStyle(p).display !== 'none',
                   !!p.querySelector('h2') && p.querySelector('h2').offsetHeight > 0]),
                 document.documentElement.scrollWidth, window.innerWidth];",
    )
    .await;
    let parts = v[0].as_array().expect("parts");
    assert_eq!(parts.len(), 11, "every panel is on the page");
    let mut shown = 0;
    for p in parts {
        let steps = p[0].as_str().unwrap_or_default();
        let on = steps.split(' ').any(|s| s == step.id());
        assert_eq!(p[1].as_bool(), Some(on), "{steps} on {step:?}");
        if on {
            assert_eq!(p[2].as_bool(), Some(true), "{steps}'s heading is visible");
            shown += 1;
        }
    }
    assert!(shown >= 1, "{step:?} shows a panel");
    let (scroll_w, inner_w) = (v[1].as_f64().unwrap_or(0.0), v[2].as_f64().unwrap_or(0.0));
    assert!(
        scroll_w <= inner_w + 1.0,
        "{step:?} at {size:?} scrolls sideways: {scroll_w} > {inner_w}"
    );
}

async fn navigate_every_step(c: &Client, size: (u32, u32), shots: bool) {
    // By click: each tab shows its step, with its deep link.
    for step in Step::ALL {
        go_to_step(c, step.id()).await;
        let (shown, hash, selected, _) = where_am_i(c).await;
        assert_eq!(shown, step.id());
        assert_eq!(hash, format!("#{}", step.id()));
        assert_eq!(selected, [format!("nav-{}", step.id())]);
        shows_only(c, step, size).await;
        if shots {
            // The step's panels compute once shown: give them a moment before the picture.
            tokio::time::sleep(Duration::from_millis(700)).await;
            let png = c.screenshot().await.expect("screenshot");
            std::fs::write(
                artifacts_dir().join(format!("step-{}-{}x{}.png", step.id(), size.0, size.1)),
                png,
            )
            .expect("write the step's screenshot");
        }
    }
    // By keyboard: the focused tab's arrows move along the steps (wrapping), Home and End
    // go to the ends, and the focus follows.
    go_to_step(c, Step::Learn.id()).await;
    let mut at = Step::Learn;
    for _ in 0..Step::ALL.len() {
        c.active_element()
            .await
            .expect("the focused tab")
            .send_keys(&Key::Right.to_string())
            .await
            .expect("press →");
        at = at.moved(1);
        let (shown, _, selected, focused) = where_am_i(c).await;
        assert_eq!(shown, at.id(), "→ moves to the next step");
        assert_eq!(selected, [format!("nav-{}", at.id())]);
        assert_eq!(focused, format!("nav-{}", at.id()), "the focus follows");
    }
    assert_eq!(at, Step::Learn, "→ wraps around");
    for (key, want) in [
        (Key::Left, Step::Thesis),
        (Key::Home, Step::Learn),
        (Key::End, Step::Thesis),
    ] {
        c.active_element()
            .await
            .expect("the focused tab")
            .send_keys(&key.to_string())
            .await
            .expect("press a key");
        assert_eq!(where_am_i(c).await.0, want.id());
        shows_only(c, want, size).await;
    }
    // Tab leaves the tab list for the next control (the tabs are one stop, a roving tabindex).
    let tabbable = js(
        c,
        "return [...document.querySelectorAll('[role=tab]')].filter(t => t.tabIndex === 0).length;",
    )
    .await;
    assert_eq!(tabbable.as_i64(), Some(1));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_step_by_click_and_by_keyboard_at_three_sizes() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    for (size, shots) in [
        ((1440, 900), true),
        ((1280, 800), false),
        ((390, 844), true),
    ] {
        let c = driver.browser(size.0, size.1).await;
        c.goto(&server.url()).await.expect("open the app");
        control_idle(&c).await;
        // A first visit offers the guided starts.
        wait_for("the welcome", T, || async {
            (testid_attr(&c, "welcome", "hidden").await.is_none()).then_some(())
        })
        .await;
        click(&c, "welcome-close").await;
        navigate_every_step(&c, size, shots).await;
        if size.0 == 1440 {
            // A deep link opens its step, also after a reload; Back returns to the step
            // before.
            c.goto(&format!("{}#decouple", server.url()))
                .await
                .expect("a step's link");
            wait_for("the decouple step", T, || async {
                (where_am_i(&c).await.0 == "decouple").then_some(())
            })
            .await;
            c.refresh().await.expect("reload");
            control_idle(&c).await;
            assert_eq!(where_am_i(&c).await.0, "decouple");
            go_to_step(&c, "analysis").await;
            c.back().await.expect("Back");
            wait_for("Back to the decouple step", T, || async {
                (where_am_i(&c).await.0 == "decouple").then_some(())
            })
            .await;
            // An anchor inside a panel opens the panel's step.
            c.goto(&format!("{}#acc-title", server.url()))
                .await
                .expect("an anchor");
            c.refresh().await.expect("reload");
            control_idle(&c).await;
            wait_for("the anchor's step", T, || async {
                (where_am_i(&c).await.0 == "instrument").then_some(())
            })
            .await;
        }
        println!("{size:?}: every step by click and by keyboard, no sideways scroll");
        c.close().await.expect("close session");
    }
}

/// The sim-core numbers of a start's state.
fn native_instrument(start: GuidedStart) -> sim_core::instrument::accelerometer::Instrument {
    let s = start.state(&app::share::SharedState::default());
    app::panels::accelerometer::simulate(
        &s.loop_model,
        s.decoupler,
        &s.coeffs,
        &app::panels::accelerometer::MotionInput::default(),
    )
    .expect("the start's instrument")
    .0
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_guided_starts_load_what_sim_core_computes() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1440, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;

    // "Design an accelerometer": the instrument reads true.
    click(&c, "start-design").await;
    assert_eq!(where_am_i(&c).await.0, "instrument");
    let want = native_instrument(GuidedStart::Design);
    let scale = wait_for("the design's scale factor", T, || async {
        let v = testid_value(&c, "acc-scale").await?;
        close(v, want.scale_factor, 1e-6).then_some(v)
    })
    .await;
    let band = testid_value(&c, "acc-bandwidth-hz").await;
    assert!((scale - 1.0).abs() <= 0.05, "scale factor {scale}");
    match (band, want.bandwidth_hz) {
        (Some(b), Some(w)) => {
            assert!(close(b, w, 1e-6), "{b} vs {w}");
            assert!(b >= 2.0, "bandwidth {b} Hz");
        }
        (None, None) => {}
        other => panic!("bandwidth {other:?}"),
    }
    assert!(testid_text(&c, "acc-advice").await.is_none(), "no advice");
    let plant = testid_text(&c, "summary-plant").await.unwrap_or_default();
    assert!(plant.contains("First principles"), "{plant}");
    let cost = testid_text(&c, "summary-cost").await.unwrap_or_default();
    assert!(
        cost.contains(sim_core::control::CostKind::Bandwidth.label()),
        "{cost}"
    );
    println!("design start: scale factor {scale}, bandwidth {band:?} Hz (sim-core {want:?})");

    // The summary bar jumps to its step.
    click(&c, "summary-controller").await;
    assert_eq!(where_am_i(&c).await.0, "control");

    // "Explore the thesis jig": the printed plant's loop, as sim-core evaluates it.
    click(&c, "nav-starts").await;
    click(&c, "start-thesis").await;
    assert_eq!(where_am_i(&c).await.0, "control");
    let s = GuidedStart::Thesis.state(&app::share::SharedState::default());
    let native = app::LoopEval::compute(&app::LoopKey {
        model: s.loop_model.clone(),
        cost: s.cost,
        decoupler: s.decoupler,
        coeffs: s.coeffs,
    })
    .expect("the thesis loop");
    let cost = native.evaluation.cost;
    wait_for("the thesis loop's cost", T, || async {
        close(testid_value(&c, "ctl-cost-value").await?, cost, 1e-9).then_some(())
    })
    .await;
    let ts = native.evaluation.settling_time_s;
    assert_eq!(testid_value(&c, "ctl-settling-s").await, ts);
    // Its instrument does not read true: the panel says so and offers the start that works.
    go_to_step(&c, "instrument").await;
    let thesis = native_instrument(GuidedStart::Thesis);
    wait_for("the thesis instrument", T, || async {
        close(
            testid_value(&c, "acc-scale").await?,
            thesis.scale_factor,
            1e-6,
        )
        .then_some(())
    })
    .await;
    let advice = wait_for("the advice", T, || testid_text(&c, "acc-advice")).await;
    assert!(advice.contains("% of the true acceleration"), "{advice}");
    click(&c, "acc-advice-start").await;
    wait_for("the design's scale factor", T, || async {
        close(
            testid_value(&c, "acc-scale").await?,
            want.scale_factor,
            1e-6,
        )
        .then_some(())
    })
    .await;
    wait_for("the advice to go", T, || async {
        testid_text(&c, "acc-advice").await.is_none().then_some(())
    })
    .await;
    println!(
        "thesis start: cost {cost}, settling {ts:?} s; its instrument reads {} (advice shown)",
        thesis.scale_factor
    );

    // "Identify my jig": the data step with the sample pair loaded.
    click(&c, "nav-starts").await;
    click(&c, "start-identify").await;
    assert_eq!(where_am_i(&c).await.0, "data");
    let data = workspace_root().join("public/data");
    for (axis, file) in [("x", "x-step-0.2A.csv"), ("y", "y-step-0.2A.csv")] {
        let text = std::fs::read_to_string(data.join(file)).expect("the sample");
        let e = sim_core::identify::data::parse_experiment(&text, file, &Default::default())
            .expect("the sample parses");
        let line = wait_for(&format!("the sample {file}"), T, || async {
            testid_text(&c, &format!("cross-loaded-{axis}"))
                .await
                .filter(|t| t.contains(file))
        })
        .await;
        assert!(line.contains(&format!("{} samples", e.len())), "{line}");
    }
    c.close().await.expect("close session");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_exercise_is_graded_and_the_control_step_is_pictured() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1440, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    click(&c, "welcome-close").await;
    go_to_step(&c, "learn").await;
    let before = wait_for("the settling time", T, || {
        testid_value(&c, "settling-time-s")
    })
    .await;
    c.find(Locator::Css("[data-testid='try-halve-damping'] summary"))
        .await
        .expect("the exercise")
        .click()
        .await
        .expect("open it");
    click(&c, "try-halve-damping-check").await;
    let not_yet = testid_text(&c, "try-halve-damping-result")
        .await
        .unwrap_or_default();
    assert!(not_yet.starts_with("Not yet"), "{not_yet}");
    let c0 = foa_tests::input_value(&c, "damping-number").await;
    set_value(&c, "damping-number", &(c0 / 2.0).to_string()).await;
    let after = wait_for("the new settling time", T, || async {
        testid_value(&c, "settling-time-s")
            .await
            .filter(|v| *v != before)
    })
    .await;
    click(&c, "try-halve-damping-check").await;
    assert_eq!(
        testid_attr(&c, "try-halve-damping-result", "data-done")
            .await
            .as_deref(),
        Some("true")
    );
    let done = testid_text(&c, "try-halve-damping-result")
        .await
        .unwrap_or_default();
    let s4 = |v: f64| {
        let t = app::format::sig(v, 4);
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    };
    assert!(
        done.contains(&format!(
            "settling time went from {} s to {} s",
            s4(before),
            s4(after)
        )),
        "{done}"
    );
    println!("exercise: {done}");

    // The Control step at 1440×900: sliders, the step response, the Bode plot and the phase
    // portrait on one screen, after a slider move.
    go_to_step(&c, "control").await;
    let on_screen = js(
        &c,
        "const seen = id => { const r = document.querySelector(`[data-testid='${id}']`).getBoundingClientRect();
                             return r.width > 0 && r.top >= 0 && r.bottom <= innerHeight + 1 && r.left >= 0 && r.right <= innerWidth + 1; };
         return ['ctl-slider-a1', 'ctl-plot', 'ana-bode', 'ana-portrait'].map(seen);",
    )
    .await;
    let shown: Vec<bool> = on_screen
        .as_array()
        .expect("four answers")
        .iter()
        .map(|v| v.as_bool().unwrap_or(false))
        .collect();
    assert_eq!(
        shown,
        [true, true, true, true],
        "the α slider, the step response, the Bode plot and the phase portrait are all on screen"
    );
    let slider = c
        .find(Locator::Css("[data-testid='ctl-slider-a1']"))
        .await
        .expect("the α₁ slider");
    for _ in 0..5 {
        slider.send_keys(&Key::Right.to_string()).await.expect("→");
    }
    tokio::time::sleep(Duration::from_millis(800)).await;
    js(&c, "window.scrollTo(0, 0);").await;
    let png = c.screenshot().await.expect("screenshot");
    std::fs::write(workspace_root().join("docs/control-step.png"), &png).expect("docs picture");
    std::fs::write(artifacts_dir().join("control-step-1440x900.png"), &png).expect("artifact");
    c.close().await.expect("close session");
}
