//! Real-browser scan of every number the page shows: each text a person reads, on every
//! step (each opened by its tab), on first open, after a fit of the sample step, after Optimise and with the
//! analysis panel's loop-shaping section open, has at most six significant digits and no
//! exponent below 10⁻⁹ (round-off shown as a number, like a tip at 7·10⁻¹⁷ mm). Exact values
//! are in the elements' `data-value` attributes and the exports, not in their text.

use fantoccini::Client;
use foa_tests::{
    click, control_idle, dist_dir, look_at, testid_attr, wait_for, Driver, StaticServer,
};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

/// Every text node with a digit, outside inputs, with the test id of its nearest element
/// that has one (or its tag).
async fn texts(c: &Client) -> Vec<(String, String)> {
    let v = c
        .execute(
            "const out = [];
             const walk = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
             for (let n = walk.nextNode(); n; n = walk.nextNode()) {
               const el = n.parentElement;
               if (!el || !/[0-9]/.test(n.textContent) || el.closest('input, select, textarea, option, script, style')) continue;
               const owner = el.closest('[data-testid]');
               out.push([owner ? owner.dataset.testid : el.tagName, n.textContent]);
             }
             return out;",
            vec![],
        )
        .await
        .expect("read the page's texts");
    v.as_array()
        .expect("pairs")
        .iter()
        .filter_map(|p| Some((p[0].as_str()?.to_string(), p[1].as_str()?.to_string())))
        .collect()
}

/// The numbers of `text` that break the rule: more than six significant digits, or an
/// exponent below −9.
fn unreadable(text: &str) -> Vec<String> {
    let mut bad = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        // A number starts at a digit not preceded by a letter, '_' or a digit (a name like
        // G_XX or α1 is not a number).
        let starts = chars[i].is_ascii_digit()
            && (i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '_'));
        if !starts {
            i += 1;
            continue;
        }
        let begin = i;
        while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.' || chars[i] == ',') {
            i += 1;
        }
        let mantissa: String = chars[begin..i].iter().collect();
        let mut exponent = None;
        if i + 1 < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
            let mut j = i + 1;
            if j < chars.len() && (chars[j] == '-' || chars[j] == '+') {
                j += 1;
            }
            let e0 = j;
            while j < chars.len() && chars[j].is_ascii_digit() {
                j += 1;
            }
            if j > e0 {
                exponent = chars[i + 1..j]
                    .iter()
                    .collect::<String>()
                    .parse::<i32>()
                    .ok();
                i = j;
            }
        }
        // A thousands separator is a comma before exactly three digits; any other comma ends
        // the number (a list "1.5, 2.5").
        let number = mantissa.trim_end_matches(['.', ',']);
        let digits: String = number.chars().filter(char::is_ascii_digit).collect();
        let significant = digits.trim_start_matches('0').len();
        let value = number.replace(',', "").parse::<f64>().unwrap_or(0.0)
            * 10f64.powi(exponent.unwrap_or(0));
        if significant > 6 || (value != 0.0 && value.abs() < 1e-9) {
            bad.push(chars[begin..i].iter().collect());
        }
    }
    bad
}

async fn scan(c: &Client, when: &str) -> usize {
    // Every step in turn: a panel computes once it is on screen; give it a moment.
    for step in app::workflow::Step::ALL {
        foa_tests::go_to_step(c, step.id()).await;
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
    let all = texts(c).await;
    let bad: Vec<String> = all
        .iter()
        .flat_map(|(id, t)| {
            unreadable(t)
                .into_iter()
                .map(move |n| format!("{id}: {n} in “{}”", t.trim()))
        })
        .collect();
    assert!(
        bad.is_empty(),
        "{when}: unreadable numbers:\n{}",
        bad.join("\n")
    );
    println!(
        "{when}: {} texts with numbers, every one readable",
        all.len()
    );
    all.len()
}

#[test]
fn the_rule_reads_numbers_as_a_person_does() {
    assert!(unreadable("k = 3190.9 mm·s⁻²/A, G_XX ωn² = 170.96").is_empty());
    assert!(unreadable("b = [0.911053, -1.64835], 12,345 samples").is_empty());
    assert_eq!(
        unreadable("tip 0.0000000000000000700 mm"),
        ["0.0000000000000000700"]
    );
    assert_eq!(unreadable("x = 7e-17 mm"), ["7e-17"]);
    assert_eq!(unreadable("0.91105306"), ["0.91105306"]);
    assert!(unreadable("1.5e-3 A, 2e6 Pa").is_empty());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_number_on_the_page_is_readable() {
    let server = StaticServer::start(dist_dir());
    let driver = Driver::start();
    let c = driver.browser(1440, 900).await;
    c.goto(&server.url()).await.expect("open the app");
    control_idle(&c).await;
    scan(&c, "first open").await;
    // A fit of the sample step.
    foa_tests::fit_the_sample_step(&c).await;
    scan(&c, "after a fit").await;
    // Optimise, and the loop-shaping section.
    look_at(&c, "ctl-title").await;
    click(&c, "ctl-run").await;
    wait_for("the search", T, || async {
        (testid_attr(&c, "ctl-state", "data-value").await? == "done").then_some(())
    })
    .await;
    look_at(&c, "ana-title").await;
    foa_tests::open_section(&c, "ana-shaping").await;
    wait_for("the loop-shaping table", T, || {
        testid_attr(&c, "ana-locus-stable", "data-testid")
    })
    .await;
    scan(&c, "after Optimise, loop shaping open").await;
    c.close().await.expect("close session");
}
