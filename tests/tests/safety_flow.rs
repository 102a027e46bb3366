//! Real-browser tests of "saved work is sacred": damaged links, section anchors and good
//! links never overwrite the saved work (a good link offers it back); a value outside the
//! limits is refused at the input and nothing bad is saved; saved texts of earlier builds
//! open; full storage and a second tab are told, not silent; a panic shows the banner; a
//! worker that dies or hangs is restarted and the buttons work again.

use fantoccini::{Client, Locator};
use foa_tests::{
    artifacts_dir, click, control_idle, dist_dir, look_at, set_value, testid_attr, testid_text,
    testid_value, wait_for, Driver, StaticServer,
};
use std::time::{Duration, Instant};

const T: Duration = Duration::from_secs(60);

/// The saved text, straight from localStorage.
async fn saved(c: &Client) -> Option<String> {
    c.execute("return localStorage.getItem('foa-lab-state');", vec![])
        .await
        .ok()?
        .as_str()
        .map(str::to_string)
}

/// α₁…α₄ and the cost picker as the page shows them.
async fn work(c: &Client) -> (Vec<String>, String) {
    let mut coeffs = Vec::new();
    for k in 1..=4 {
        let v = c
            .find(Locator::Css(&format!("[data-testid='ctl-a{k}']")))
            .await
            .expect("coefficient box")
            .prop("value")
            .await
            .ok()
            .flatten()
            .unwrap_or_default();
        coeffs.push(v);
    }
    foa_tests::reveal(c, "ctl-cost").await;
    let cost = c
        .find(Locator::Css("[data-testid='ctl-cost']"))
        .await
        .expect("cost picker")
        .prop("value")
        .await
        .ok()
        .flatten()
        .unwrap_or_default();
    (coeffs, cost)
}

/// Waits until the saved text is no longer `before` and the page says it saved.
async fn wait_saved_after(c: &Client, before: Option<String>) {
    wait_for("the work to be saved", T, || {
        let before = before.clone();
        async move {
            (testid_attr(c, "save-status", "data-state").await? == "saved").then_some(())?;
            (saved(c).await != before).then_some(())
        }
    })
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn links_never_overwrite_saved_work() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    // Opening the page writes nothing.
    assert_eq!(saved(&c).await, None, "the first visit saved something");

    // Some work: a cost and a typed coefficient.
    set_value(&c, "ctl-cost", "itae").await;
    set_value(&c, "ctl-a1", "25").await;
    wait_saved_after(&c, None).await;
    let mine = work(&c).await;
    assert_eq!(mine.1, "itae");
    assert_eq!(mine.0[0], "25");
    let text = saved(&c).await.expect("saved text");

    // A link cut short, a garbage link, a truncated one, a section anchor: the saved work is
    // shown, the saved text is unchanged, and nothing is offered to restore (nothing was
    // replaced).
    let good = app::share::encode(&app::share::SharedState {
        cost: sim_core::control::CostKind::Ise,
        ..app::share::SharedState::default()
    });
    for hash in [
        "#v1.garbage".to_string(),
        format!("#{}", &good[..good.len() / 2]),
        format!("#v1.{}", "A".repeat(40)),
        "#ctl-title".into(),
    ] {
        c.goto(&format!("{}{hash}", server.url()))
            .await
            .expect("open");
        // goto with only a new fragment does not reload the page.
        c.refresh().await.expect("reload");
        control_idle(&c).await;
        assert_eq!(work(&c).await, mine, "{hash}: the saved work is not shown");
        let msg = testid_text(&c, "link-message").await.unwrap_or_default();
        if hash == "#ctl-title" {
            assert!(msg.is_empty(), "an anchor gave a message: {msg}");
        } else {
            assert!(msg.contains("could not be opened"), "{hash}: {msg}");
            assert!(msg.contains("saved work is shown"), "{hash}: {msg}");
        }
        // Back to the plain address: still the work.
        c.goto(&server.url()).await.expect("open");
        c.refresh().await.expect("reload");
        control_idle(&c).await;
        assert_eq!(work(&c).await, mine, "{hash}: the work was lost");
        assert_eq!(saved(&c).await.as_deref(), Some(text.as_str()), "{hash}");
    }

    // A good link shows its state and keeps mine for restore; my change saves the link's
    // work over it, and "Restore your previous work" brings mine back.
    c.goto(&format!("{}#{good}", server.url()))
        .await
        .expect("open the link");
    c.refresh().await.expect("reload");
    control_idle(&c).await;
    assert_eq!(work(&c).await.1, "ise");
    assert_eq!(
        saved(&c).await.as_deref(),
        Some(text.as_str()),
        "the link overwrote the work"
    );
    wait_for("the restore offer", T, || testid_text(&c, "restore-offer")).await;
    set_value(&c, "ctl-a2", "777").await;
    wait_saved_after(&c, Some(text.clone())).await;
    assert_ne!(saved(&c).await.as_deref(), Some(text.as_str()));
    c.refresh().await.expect("reload");
    control_idle(&c).await;
    assert_eq!(work(&c).await.0[1], "777");
    click(&c, "restore-previous").await;
    wait_for("the work restored", T, || async {
        (work(&c).await == mine).then_some(())
    })
    .await;
    let restored = app::share::encode(&app::share::decode(&text).expect("text").state);
    wait_for("the restored work saved", T, || async {
        (saved(&c).await.as_deref() == Some(restored.as_str())).then_some(())
    })
    .await;
    c.refresh().await.expect("reload");
    control_idle(&c).await;
    assert_eq!(work(&c).await, mine, "the restored work was not kept");
    assert!(testid_text(&c, "restore-offer").await.is_none());
    c.close().await.expect("close");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn refused_values_stay_out_and_old_saved_texts_open() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    set_value(&c, "ctl-a1", "30").await;
    wait_saved_after(&c, None).await;
    let before = saved(&c).await;

    // α₁ = 2e6 is outside what a link may carry: refused at the box, the box shows the kept
    // value, nothing is saved, and a reload is clean.
    set_value(&c, "ctl-a1", "2e6").await;
    let msg = wait_for("the refusal", T, || testid_text(&c, "ctl-error")).await;
    assert!(msg.contains("not taken") && msg.contains("α1"), "{msg}");
    assert_eq!(work(&c).await.0[0], "30");
    tokio::time::sleep(Duration::from_millis(600)).await;
    assert_eq!(saved(&c).await, before, "a refused value reached storage");
    c.refresh().await.expect("reload");
    control_idle(&c).await;
    assert!(testid_text(&c, "link-message").await.is_none());
    assert_eq!(work(&c).await.0[0], "30");

    // A model field outside its range is refused the same way.
    set_value(&c, "model-gxx-w2", "-5").await;
    let msg = wait_for("the model refusal", T, || testid_text(&c, "model-error")).await;
    assert!(!msg.is_empty());

    // Saved texts written by earlier builds open as they were.
    for (build, text) in app::share::GOLDEN_TEXTS {
        c.execute(
            "localStorage.setItem('foa-lab-state', arguments[0]);",
            vec![(*text).into()],
        )
        .await
        .expect("set the saved text");
        c.refresh().await.expect("reload");
        control_idle(&c).await;
        let want = app::share::decode(text).expect("golden text").state;
        let (coeffs, cost) = work(&c).await;
        assert_eq!(cost, want.cost.id(), "{build}");
        let shown: Vec<f64> = coeffs
            .iter()
            .map(|v| v.parse().unwrap_or(f64::NAN))
            .collect();
        assert_eq!(shown, want.coeffs.to_vec(), "{build}");
        assert!(
            testid_text(&c, "link-message").await.is_none(),
            "{build}: a message on a good saved text"
        );
    }
    c.close().await.expect("close");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn full_storage_and_a_second_tab_are_told() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    set_value(&c, "ctl-a1", "21").await;
    wait_saved_after(&c, None).await;

    // A second tab of the same browser, then a change in the first.
    let first = c.window().await.expect("window");
    let second = c.new_window(true).await.expect("new tab").handle;
    c.switch_to_window(second.clone()).await.expect("switch");
    c.goto(&server.url()).await.expect("open in the second tab");
    control_idle(&c).await;
    assert_eq!(work(&c).await.0[0], "21");
    c.switch_to_window(first.clone()).await.expect("switch");
    let before = saved(&c).await;
    set_value(&c, "ctl-a1", "22").await;
    wait_saved_after(&c, before).await;
    let theirs = saved(&c).await;
    // The second tab is told, and holds its own change back.
    c.switch_to_window(second.clone()).await.expect("switch");
    wait_for("the other-tab warning", T, || testid_text(&c, "other-tab")).await;
    set_value(&c, "ctl-a3", "55").await;
    wait_for("the held save", T, || async {
        (testid_attr(&c, "save-status", "data-state").await? == "held").then_some(())
    })
    .await;
    assert_eq!(
        saved(&c).await,
        theirs,
        "the second tab clobbered the first's work"
    );
    click(&c, "other-tab-load").await;
    wait_for("the other tab's work", T, || async {
        (work(&c).await.0[0] == "22").then_some(())
    })
    .await;
    assert!(testid_text(&c, "other-tab").await.is_none());
    c.close_window().await.expect("close the second tab");
    c.switch_to_window(first).await.expect("switch");

    // Full storage (filled to the last character): a change that needs more room than the
    // last save gets a visible note, not silence.
    c.execute(
        "let k = 0;
         for (const size of [1 << 20, 1 << 14, 1 << 10, 64, 8, 1]) {
           const junk = 'x'.repeat(size);
           try { for (;; k++) localStorage.setItem('junk' + k, junk); } catch (e) {}
         }
         return k;",
        vec![],
    )
    .await
    .expect("fill storage");
    set_value(&c, "ctl-a1", "12.345678901234567").await;
    let note = wait_for("the not-saved note", T, || async {
        (testid_attr(&c, "save-status", "data-state").await? == "full").then_some(())?;
        testid_text(&c, "save-status").await
    })
    .await;
    assert!(note.contains("Not saved"), "{note}");
    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("safety-storage-full.png"), &shot).expect("artifact");
    c.execute("localStorage.clear();", vec![])
        .await
        .expect("clear");
    c.close().await.expect("close");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dead_or_hung_worker_is_restarted_and_a_panic_shows_the_banner() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1280, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;

    // Load a sample and fit it: the identification panel's worker is up.
    look_at(&c, "ident-title").await;
    set_value(&c, "ident-sample", "x-step-0.2A.csv").await;
    wait_for("the loaded data", T, || async {
        testid_text(&c, "ident-loaded")
            .await
            .filter(|t| t.starts_with("Loaded"))
    })
    .await;
    click(&c, "ident-run").await;
    let f0 = wait_for("a fit", T, || testid_value(&c, "ident-fn-hz")).await;

    // The workers panic: each is restarted; the job in flight is reported; fitting and
    // optimising work again.
    let n = c
        .execute(
            "return window.wasmBindings.foa_debug_worker('panic');",
            vec![],
        )
        .await
        .expect("the worker hook")
        .as_u64()
        .unwrap_or(0);
    assert!(
        n >= 2,
        "{n} workers (the control and identification panels each have one)"
    );
    let msg = wait_for("the crash report", T, || testid_text(&c, "ident-error")).await;
    assert!(
        msg.contains("crashed") && msg.contains("restarted"),
        "{msg}"
    );
    click(&c, "ident-run").await;
    wait_for("a fit after the restart", T, || async {
        (testid_attr(&c, "ident-state", "data-value").await? == "idle"
            && testid_text(&c, "ident-error").await.is_none())
        .then_some(())
    })
    .await;
    assert_eq!(testid_value(&c, "ident-fn-hz").await, Some(f0));
    look_at(&c, "ctl-title").await;
    click(&c, "ctl-run").await;
    wait_for("a search after the restart", T, || async {
        (testid_attr(&c, "ctl-state", "data-value").await? == "done").then_some(())
    })
    .await;

    // A worker that hangs is restarted by the watchdog.
    let t0 = Instant::now();
    c.execute("window.wasmBindings.foa_debug_worker('hang');", vec![])
        .await
        .expect("hang");
    let msg = wait_for("the watchdog", Duration::from_secs(30), || {
        testid_text(&c, "ctl-error")
    })
    .await;
    println!(
        "hung worker restarted after {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(msg.contains("stopped answering"), "{msg}");
    click(&c, "ctl-run").await;
    wait_for("a search after the watchdog", T, || async {
        (testid_attr(&c, "ctl-state", "data-value").await? == "done").then_some(())
    })
    .await;

    // A panic on the page: the banner, and the work kept.
    set_value(&c, "ctl-a1", "33").await;
    let _ = c
        .execute("window.wasmBindings.foa_debug_panic();", vec![])
        .await;
    let banner = wait_for("the crash banner", T, || testid_text(&c, "crash-banner")).await;
    assert!(
        banner.contains("Something broke") && banner.contains("work is saved"),
        "{banner}"
    );
    let shot = c.screenshot().await.expect("screenshot");
    std::fs::write(artifacts_dir().join("safety-crash-banner.png"), &shot).expect("artifact");
    click(&c, "crash-reload").await;
    control_idle(&c).await;
    assert_eq!(
        work(&c).await.0[0],
        "33",
        "the work before the panic was lost"
    );
    c.close().await.expect("close");
}

/// A copy of the built site whose worker answers with another build's id, as an old
/// `worker.js` left in a cache would.
/// The copy lives in a temporary folder removed when the returned guard drops.
fn site_with_a_stale_worker() -> tempfile::TempDir {
    let src = dist_dir();
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().to_path_buf();
    fn copy(from: &std::path::Path, to: &std::path::Path) {
        std::fs::create_dir_all(to).expect("dir");
        for e in std::fs::read_dir(from).expect("read dist").flatten() {
            let p = e.path();
            if p.is_dir() {
                copy(&p, &to.join(e.file_name()));
            } else {
                std::fs::copy(&p, to.join(e.file_name())).expect("copy");
            }
        }
    }
    copy(&src, &dir);
    let js = std::fs::read_to_string(dir.join("worker.js")).expect("worker.js");
    // Every reply starts with the build id (bincode: an 8-byte length, then the text): change
    // its first character.
    let patch = "(() => { const post = self.postMessage.bind(self);
        self.postMessage = (m, t) => { if (m instanceof Uint8Array && m.length > 9) m[8] ^= 1; post(m, t); }; })();\n";
    std::fs::write(dir.join("worker.js"), format!("{patch}{js}")).expect("patch");
    tmp
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_from_another_build_is_given_up_and_the_page_says_so() {
    let site = site_with_a_stale_worker();
    let server = StaticServer::start(site.path().to_path_buf());
    let driver = Driver::start();
    let c = driver.browser(1280, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    let msg = wait_for("the stale-build report", T, || async {
        testid_text(&c, "ctl-error")
            .await
            .filter(|m| m.contains("another build"))
    })
    .await;
    println!("{msg}");
    // A search says why it cannot run, and the work is untouched.
    let before = foa_tests::input_value(&c, "ctl-a1").await;
    click(&c, "ctl-run").await;
    let msg = wait_for("the search's message", T, || async {
        testid_text(&c, "ctl-error")
            .await
            .filter(|m| m.contains("Web Worker") || m.contains("another build"))
    })
    .await;
    println!("{msg}");
    assert_ne!(
        testid_attr(&c, "ctl-state", "data-value").await.as_deref(),
        Some("running")
    );
    assert_eq!(foa_tests::input_value(&c, "ctl-a1").await, before);
    // Identification says why it is off.
    look_at(&c, "ident-title").await;
    set_value(&c, "ident-sample", "x-step-0.2A.csv").await;
    let msg = wait_for("the identification message", T, || {
        testid_text(&c, "ident-error")
    })
    .await;
    assert!(
        msg.contains("another build") || msg.contains("Web Workers"),
        "{msg}"
    );
    c.close().await.expect("close");
}
