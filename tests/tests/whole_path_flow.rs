//! The user's whole path in a real browser, on a plant that is not the thesis's: `foa
//! generate` writes an X-step and a Y-step file from a plant with ωn² and the cross gains
//! changed by tens of per cent; the page reads both, fits the 2×2 plant (section 4.2) and uses
//! it as the plant; the decouple panel's D is eq 2.10 of the fitted numbers; Optimise gives
//! what `foa tune --model` gives natively on the same model file; the analysis, jig and
//! accelerometer panels show sim-core's numbers on that model; a link opens the same numbers
//! in a fresh profile; a reload keeps them; and the CLI's model file opens in the page.

use fantoccini::{Client, Locator};
use foa_tests::{
    artifacts_dir, click, control_idle, dist_dir, input_value, look_at, pick_file, set_value,
    testid_attr, testid_text, testid_value, wait_for, Driver, StaticServer,
};
use sim_core::jig::{DecouplerChoice, JigModel, ModelFile};
use std::path::{Path, PathBuf};
use std::time::Duration;

const T: Duration = Duration::from_secs(90);

/// The `foa` binary the workspace's native tests built beside this test (scripts/test.sh
/// runs them first).
fn foa_bin() -> PathBuf {
    let exe = std::env::current_exe().expect("the test's path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>");
    let bin = dir.join(format!("foa{}", std::env::consts::EXE_SUFFIX));
    assert!(
        bin.exists(),
        "{} is missing: build it first (cargo build -p foa-cli)",
        bin.display()
    );
    bin
}

/// Runs `foa` in `dir`; returns its standard output (and fails the test on an error).
fn foa(args: &[&str], dir: &Path) -> String {
    let out = std::process::Command::new(foa_bin())
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run foa");
    assert!(
        out.status.success(),
        "foa {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

/// The page's plant channels (model panel), in the model's order.
async fn shown_channels(c: &Client) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for ch in ["gxx", "gyx", "gxy", "gyy"] {
        out.push([
            input_value(c, &format!("model-{ch}-gain")).await,
            input_value(c, &format!("model-{ch}-c")).await,
            input_value(c, &format!("model-{ch}-w2")).await,
        ]);
    }
    out
}

/// Waits until the model panel shows `m`'s channels (to the digits a number box keeps).
async fn shows_channels(c: &Client, m: &JigModel, what: &str) {
    wait_for(what, T, || async {
        let shown = shown_channels(c).await;
        shown
            .iter()
            .zip(&m.channels)
            .all(|(s, ch)| {
                close(s[0], ch.gain, 1e-9)
                    && close(s[1], ch.damping_per_s, 1e-9)
                    && close(s[2], ch.stiffness_per_s2, 1e-9)
            })
            .then_some(())
    })
    .await;
}

/// The exact values of a 2×2 fit row's cells (k in mm·s⁻²/A, c, ωn²).
async fn fit_row(c: &Client, channel: &str) -> Vec<f64> {
    let v = c
        .execute(
            "return Array.from(document.querySelectorAll(\"[data-testid='cross-fit-\" + arguments[0] + \"'] td[data-value]\")).map(e => e.dataset.value);",
            vec![serde_json::json!(channel)],
        )
        .await
        .expect("the row's cells");
    v.as_array()
        .map(|a| {
            a.iter()
                .map(|s| s.as_str().and_then(|s| s.parse().ok()).unwrap_or(f64::NAN))
                .collect()
        })
        .unwrap_or_default()
}

/// The numbers the loop panels show, and what sim-core computes natively for the same
/// model, decoupler and controller.
struct LoopNumbers {
    cost: f64,
    gain_margin: f64,
    phase_margin_deg: f64,
    scale_factor: f64,
    jig: app::panels::jig::JigRun,
}

fn native_numbers(model: &JigModel, coeffs: [f64; 4]) -> LoopNumbers {
    let key = app::LoopKey {
        model: model.clone(),
        cost: sim_core::control::CostKind::Iae,
        decoupler: DecouplerChoice::Simple,
        coeffs,
    };
    let ev = app::LoopEval::compute(&key).expect("native loop");
    let ana = app::panels::analysis::analyse(&key).expect("native analysis");
    let (ins, _) = app::panels::accelerometer::simulate(
        model,
        DecouplerChoice::Simple,
        &coeffs,
        &app::panels::accelerometer::MotionInput::default(),
    )
    .expect("native accelerometer");
    let run = app::panels::jig::jig_run(
        model,
        DecouplerChoice::Simple,
        &coeffs,
        app::panels::jig::Push::X,
    )
    .expect("native jig");
    LoopNumbers {
        cost: ev.evaluation.cost,
        gain_margin: ana.margins.gain_margin,
        phase_margin_deg: ana.margins.phase_margin_deg,
        scale_factor: ins.scale_factor,
        jig: run,
    }
}

/// Waits until every loop panel shows `want` (each panel is scrolled into view, since panels
/// off screen wait to be seen).
async fn shows_numbers(c: &Client, want: &LoopNumbers, what: &str) {
    look_at(c, "ctl-title").await;
    wait_for(&format!("{what}: the control cost"), T, || async {
        close(testid_value(c, "ctl-cost-value").await?, want.cost, 1e-9).then_some(())
    })
    .await;
    look_at(c, "ana-title").await;
    wait_for(&format!("{what}: the margins"), T, || async {
        let gm = testid_value(c, "ana-gm").await?;
        let pm = testid_value(c, "ana-pm").await?;
        let same = |a: f64, b: f64| (a == b) || close(a, b, 1e-9);
        (same(gm, want.gain_margin) && same(pm, want.phase_margin_deg)).then_some(())
    })
    .await;
    look_at(c, "acc-title").await;
    wait_for(&format!("{what}: the scale factor"), T, || async {
        close(testid_value(c, "acc-scale").await?, want.scale_factor, 1e-9).then_some(())
    })
    .await;
    look_at(c, "jig-title").await;
    // The time slider, dragged as a person does (an `input` event).
    c.execute(
        "const e = document.querySelector(\"[data-testid='jig-time']\"); e.value = '0.5'; e.dispatchEvent(new Event('input', { bubbles: true }));",
        vec![],
    )
    .await
    .expect("move the time slider");
    wait_for(&format!("{what}: the jig's tip at 0.5 s"), T, || async {
        let t = testid_value(c, "jig-t").await?;
        let x: f64 = testid_attr(c, "jig-tip", "data-x-mm").await?.parse().ok()?;
        let f = app::panels::jig::frame_at(&want.jig, t + 1e-9)?;
        ((t - 0.5).abs() < 0.02 && (x - f.x_mm).abs() <= 1e-6 * f.x_mm.abs().max(1e-3))
            .then_some(())
    })
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn from_two_generated_files_to_a_shared_tuned_loop() {
    // A plant that is not the thesis's, and its two experiments written by `foa generate`.
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    let mut truth = JigModel::thesis();
    truth.channels[0].stiffness_per_s2 = 220.0;
    truth.channels[3].stiffness_per_s2 = 300.0;
    truth.channels[1].gain = 2200.0;
    truth.channels[2].gain = 4200.0;
    std::fs::write(
        dir.join("truth.json"),
        ModelFile::new(truth.clone()).to_json().expect("json"),
    )
    .expect("write");
    for axis in ["x", "y"] {
        foa(
            &[
                "generate",
                "--model",
                "truth.json",
                "--axis",
                axis,
                "--noise-mm",
                "0.02",
                "--out",
                &format!("{axis}-step.csv"),
            ],
            dir,
        );
    }
    // The CLI's own 2×2 fit of the same files, as a model file.
    foa(
        &[
            "identify",
            "x-step.csv",
            "y-step.csv",
            "--plant",
            "2x2",
            "--out",
            "cli-model.json",
        ],
        dir,
    );
    let cli_file = ModelFile::from_json(
        &std::fs::read_to_string(dir.join("cli-model.json")).expect("the CLI's model file"),
    )
    .expect("reads");

    // The page: both files, the 2×2 fit.
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 1000).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    look_at(&c, "cross-title").await;
    // The files the wrong way round first: a message that names the experiment and why.
    pick_file(&c, "cross-x-file", &dir.join("y-step.csv")).await;
    pick_file(&c, "cross-y-file", &dir.join("x-step.csv")).await;
    wait_for("the swapped pair read", T, || async {
        testid_text(&c, "cross-loaded-y")
            .await
            .filter(|t| t.contains("x-step.csv"))
    })
    .await;
    click(&c, "cross-run").await;
    let refused = wait_for("the refusal", T, || testid_text(&c, "cross-error")).await;
    println!("swapped files: {refused}");
    assert!(
        refused.contains("drives Y, not X") && refused.contains("Y experiment"),
        "{refused}"
    );
    assert!(c
        .find(Locator::Css("[data-testid='cross-fits']"))
        .await
        .is_err());
    pick_file(&c, "cross-x-file", &dir.join("x-step.csv")).await;
    wait_for("the X file", T, || async {
        testid_text(&c, "cross-loaded-x")
            .await
            .filter(|t| t.contains("x-step.csv"))
    })
    .await;
    pick_file(&c, "cross-y-file", &dir.join("y-step.csv")).await;
    wait_for("the Y file", T, || async {
        testid_text(&c, "cross-loaded-y")
            .await
            .filter(|t| t.contains("y-step.csv"))
    })
    .await;
    click(&c, "cross-run").await;
    wait_for("the 2×2 fit", T, || async {
        (testid_attr(&c, "cross-state", "data-value").await? == "idle").then_some(())?;
        testid_attr(&c, "cross-fit-gyy", "data-fit").await
    })
    .await;

    // The same fit natively: the page's four channels are sim-core's.
    let read = |name: &str| {
        let text = std::fs::read_to_string(dir.join(name)).expect("the file");
        app::lab::load_file(&text, name)
            .expect("native read")
            .experiment
    };
    let (ex, ey) = (read("x-step.csv"), read("y-step.csv"));
    let fits = app::lab::fit_cross(
        &ex,
        &ey,
        sim_core::identify::models::ModelKind::SecondOrder,
        app::lab::FitMethod::Lm,
        &mut |_, _| {},
    )
    .expect("native 2×2 fit");
    for ((name, ..), f) in sim_core::identify::fit::CROSS_CHANNELS.iter().zip(&fits) {
        let id = name.replace('_', "").to_ascii_lowercase();
        let shown = fit_row(&c, &id).await;
        let want = [
            f.params[0].value * 1e3,
            f.params[1].value,
            f.params[2].value,
        ];
        assert_eq!(shown.len(), 3, "{name}: {shown:?}");
        for (s, w) in shown.iter().zip(want) {
            assert!(close(*s, w, 1e-9), "{name}: page {s} vs sim-core {w}");
        }
        println!(
            "{name}: fit {:.2} %, k {:.1} mm·s⁻²/A, c {:.4} s⁻¹, ωn² {:.2} s⁻²",
            f.fit_percent, want[0], want[1], want[2]
        );
    }
    let fitted = JigModel::thesis()
        .with_cross_fit(
            &fits,
            (
                sim_core::identify::data::InputKind::CurrentA,
                sim_core::identify::data::InputKind::CurrentA,
            ),
            sim_core::jig::model::Estimator::StepLeastSquares,
        )
        .expect("the fitted plant");
    // The fit finds the plant the files came from, and the CLI's fit is the same numbers.
    for ((got, want), cli) in fitted
        .channels
        .iter()
        .zip(&truth.channels)
        .zip(&cli_file.model.channels)
    {
        assert!(
            close(got.stiffness_per_s2, want.stiffness_per_s2, 0.02),
            "{got:?} vs {want:?}"
        );
        assert!(close(got.gain, want.gain, 0.05), "{got:?} vs {want:?}");
        assert!(
            close(got.gain, cli.gain, 1e-9)
                && close(got.stiffness_per_s2, cli.stiffness_per_s2, 1e-9),
            "page {got:?} vs CLI {cli:?}"
        );
    }
    // G(0) and D of the fitted numbers, before they are used.
    let dc = |k: usize| fitted.channels[k].gain / fitted.channels[k].stiffness_per_s2;
    let (d12, d21) = (-dc(2) / dc(0), -dc(1) / dc(3));
    let cell = |id: &'static str| {
        let c = &c;
        async move { testid_value(c, id).await.unwrap_or(f64::NAN) }
    };
    assert!(close(cell("cross-g0-01").await, dc(2), 1e-9));
    assert!(close(cell("cross-d-01").await, d12, 1e-9));
    assert!(close(cell("cross-d-10").await, d21, 1e-9));
    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("identify-2x2.png"), &shot).expect("artifact");
    // The README's picture of the 2×2 fit: the section itself, in a window tall enough.
    c.set_window_size(1280, 2000).await.expect("resize");
    look_at(&c, "cross-title").await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    foa_tests::reveal(&c, "cross").await;
    let section = c
        .find(Locator::Css("[data-testid='cross']"))
        .await
        .expect("the 2×2 section")
        .screenshot()
        .await
        .expect("the section's screenshot");
    std::fs::write(
        foa_tests::workspace_root().join("docs/identify-2x2.png"),
        &section,
    )
    .expect("docs/identify-2x2.png");
    c.set_window_size(1280, 1000).await.expect("resize");

    // Use as the plant: the model panel shows it, the decoupler follows it.
    click(&c, "cross-use").await;
    let status = wait_for("the use", T, || testid_text(&c, "cross-use-status")).await;
    println!("{status}");
    assert!(status.contains("four channels"), "{status}");
    shows_channels(&c, &fitted, "the fitted plant in the model panel").await;
    let provenance = testid_text(&c, "model-provenance")
        .await
        .unwrap_or_default();
    assert!(
        provenance.contains(ex.name.trim_end_matches(" (synthetic)"))
            && provenance.contains(ey.name.trim_end_matches(" (synthetic)")),
        "{provenance}"
    );
    look_at(&c, "dec-title").await;
    set_value(&c, "dec-form", "simple").await;
    wait_for("the decouple panel's D", T, || async {
        let a = testid_value(&c, "dec-d-01").await?;
        let b = testid_value(&c, "dec-d-10").await?;
        (close(a, d12, 1e-9) && close(b, d21, 1e-9)).then_some(())
    })
    .await;

    // Optimise (IAE, eq 2.10 decoupler) against `foa tune --model` on the CLI's file of the
    // same plant.
    look_at(&c, "ctl-title").await;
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
    click(&c, "ctl-run").await;
    wait_for("the search", T, || async {
        (testid_attr(&c, "ctl-state", "data-value").await? == "done").then_some(())
    })
    .await;
    let mut coeffs = [0.0; 4];
    for (k, v) in coeffs.iter_mut().enumerate() {
        *v = input_value(&c, &format!("ctl-a{}", k + 1)).await;
    }
    let tuned: serde_json::Value = serde_json::from_str(&foa(
        &[
            "tune",
            "--model",
            "cli-model.json",
            "--cost",
            "iae",
            "--decoupler",
            "simple",
            "--json",
        ],
        dir,
    ))
    .expect("foa tune --json");
    let native_theta: Vec<f64> = tuned["best"]["theta"]
        .as_array()
        .expect("theta")
        .iter()
        .filter_map(|v| v.as_f64())
        .collect();
    let native_cost = tuned["best"]["cost"].as_f64().expect("cost");
    println!(
        "Optimise in the page: {coeffs:?}; foa tune --model: {native_theta:?} (cost {native_cost})"
    );
    for (k, (p, n)) in coeffs.iter().zip(&native_theta).enumerate() {
        assert!(
            (p - n).abs() <= 0.05 * n.abs().max(1e-3),
            "α{}: page {p} vs foa tune {n}",
            k + 1
        );
    }
    let want = native_numbers(&fitted, coeffs);
    assert!(
        close(want.cost, native_cost, 0.02),
        "page cost {} vs foa tune {native_cost}",
        want.cost
    );
    shows_numbers(&c, &want, "the tuned loop").await;
    println!(
        "on the fitted plant: IAE {}, GM {}, PM {}°, scale factor {}",
        want.cost, want.gain_margin, want.phase_margin_deg, want.scale_factor
    );

    // The link, in a fresh profile: the same plant and numbers.
    tokio::time::sleep(Duration::from_millis(600)).await;
    let link = foa_tests::copy_link(&c).await;
    let other = driver.browser(1280, 1000).await;
    other.goto(&link).await.expect("open the link");
    control_idle(&other).await;
    shows_channels(&other, &fitted, "the plant in the fresh profile").await;
    shows_numbers(&other, &want, "the fresh profile").await;
    other.close().await.expect("close the fresh profile");

    // A reload keeps it all.
    c.refresh().await.expect("reload");
    control_idle(&c).await;
    shows_channels(&c, &fitted, "the plant after a reload").await;
    shows_numbers(&c, &want, "after a reload").await;

    // The CLI's model file opens in the page as the same plant (one format for both).
    look_at(&c, "model-title").await;
    pick_file(&c, "model-import", &dir.join("cli-model.json")).await;
    shows_channels(&c, &cli_file.model, "the CLI's model file in the page").await;
    c.close().await.expect("close");
}
