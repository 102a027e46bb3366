//! Real-browser accessibility check: axe-core (from npm; the test command installs it)
//! injected into the page, run at 1440×900 on every step on first open (the welcome open),
//! after a fit of the sample step and with the analysis panel's sections open; no violation of serious or
//! critical impact may remain.

use app::workflow::Step;
use fantoccini::Client;
use foa_tests::{
    control_idle, dist_dir, go_to_step, look_at, workspace_root, Driver, StaticServer,
};
use std::time::Duration;

/// axe-core's script: `AXE_CORE_JS`, else where the test command installs it.
fn axe_source() -> String {
    let path = std::env::var("AXE_CORE_JS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|_| {
            workspace_root().join(".tools/axe-core/node_modules/axe-core/axe.min.js")
        });
    std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "axe-core is not at {} ({e}): run `bash scripts/test.sh`, which installs it",
            path.display()
        )
    })
}

/// The serious and critical violations axe finds on the page: (rule, impact, help, the first
/// few elements' selectors).
async fn violations(c: &Client, axe: &str) -> Vec<String> {
    c.execute(axe, vec![]).await.expect("inject axe-core");
    let v = c
        .execute_async(
            "const done = arguments[arguments.length - 1];
             axe.run(document, { resultTypes: ['violations'] }).then(r => done(
               r.violations
                 .filter(v => v.impact === 'serious' || v.impact === 'critical')
                 .map(v => v.id + ' (' + v.impact + '): ' + v.help + ' — ' +
                   v.nodes.slice(0, 4).map(n => n.target.join(' ')).join(', ') +
                   (v.nodes.length > 4 ? ' and ' + (v.nodes.length - 4) + ' more' : ''))
             )).catch(e => done(['axe failed: ' + e]));",
            vec![],
        )
        .await
        .expect("run axe-core");
    v.as_array()
        .expect("a list")
        .iter()
        .filter_map(|x| x.as_str().map(str::to_string))
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn no_serious_or_critical_violations() {
    let axe = axe_source();
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1440, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    // Every step (axe checks what is shown: each step in turn).
    let mut first = Vec::new();
    for step in Step::ALL {
        go_to_step(&c, step.id()).await;
        tokio::time::sleep(Duration::from_millis(300)).await;
        first.extend(
            violations(&c, &axe)
                .await
                .into_iter()
                .map(|v| format!("{}: {v}", step.label())),
        );
    }
    // The page has an icon, and it loads.
    let icon = c
        .execute_async(
            "const done = arguments[arguments.length - 1];
             const l = document.querySelector('link[rel=icon]');
             if (!l) { done(0); } else { fetch(l.href).then(r => done(r.status)).catch(() => done(-1)); }",
            vec![],
        )
        .await
        .expect("fetch the icon");
    assert_eq!(icon.as_i64(), Some(200), "the favicon");
    // A fit of the sample step: its tables, intervals and plots.
    foa_tests::fit_the_sample_step(&c).await;
    let mut fitted = violations(&c, &axe).await;
    go_to_step(&c, "control").await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    fitted.extend(violations(&c, &axe).await);
    look_at(&c, "ana-title").await;
    for section in ["ana-shaping", "ana-robust"] {
        foa_tests::open_section(&c, section).await;
    }
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let open = violations(&c, &axe).await;
    let all: Vec<String> = first
        .iter()
        .map(|v| format!("on first open, {v}"))
        .chain(fitted.iter().map(|v| format!("after a fit: {v}")))
        .chain(open.iter().map(|v| format!("sections open: {v}")))
        .collect();
    assert!(all.is_empty(), "axe-core found:\n{}", all.join("\n"));
    println!(
        "axe-core: no serious or critical violations on first open, after a fit or with the \
         sections open"
    );
    c.close().await.expect("close session");
}
