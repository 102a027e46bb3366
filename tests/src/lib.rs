//! Harness for FOA Lab's real-browser tests: a loopback static server for `dist/`, a
//! chromedriver process (killed with its Chromium descendants, by PID, on drop),
//! and a WebDriver session on headless Chromium with a fresh profile.

use fantoccini::{Client, ClientBuilder, Locator};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The workspace root (parent of this crate).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Where tests leave screenshots and other artifacts.
pub fn artifacts_dir() -> PathBuf {
    let d = workspace_root().join("tests").join("artifacts");
    let _ = std::fs::create_dir_all(&d);
    d
}

fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript",
        Some("wasm") => "application/wasm",
        Some("css") => "text/css",
        Some("csv") => "text/csv",
        Some("json") => "application/json",
        Some("png") => "image/png",
        Some("svg") => "image/svg+xml",
        _ => "application/octet-stream",
    }
}

/// Serves a directory on 127.0.0.1 from a background thread until dropped.
pub struct StaticServer {
    server: std::sync::Arc<tiny_http::Server>,
    port: u16,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl StaticServer {
    /// Starts serving `root` on a free loopback port.
    pub fn start(root: PathBuf) -> Self {
        let server = std::sync::Arc::new(
            tiny_http::Server::http("127.0.0.1:0").expect("bind a loopback port"),
        );
        let port = server
            .server_addr()
            .to_ip()
            .map(|a| a.port())
            .expect("server has an IP address");
        let s = server.clone();
        let thread = std::thread::spawn(move || {
            for req in s.incoming_requests() {
                let url = req
                    .url()
                    .split(['?', '#'])
                    .next()
                    .unwrap_or("/")
                    .to_string();
                let rel = url.trim_start_matches('/');
                let rel = if rel.is_empty() { "index.html" } else { rel };
                let safe = !rel.split('/').any(|c| c == ".." || c.is_empty());
                let path = root.join(rel);
                let resp = if safe && path.is_file() {
                    match std::fs::read(&path) {
                        Ok(bytes) => {
                            let header = tiny_http::Header::from_bytes(
                                &b"Content-Type"[..],
                                content_type(&path).as_bytes(),
                            )
                            .expect("valid header");
                            tiny_http::Response::from_data(bytes).with_header(header)
                        }
                        Err(_) => tiny_http::Response::from_data(b"read error".to_vec())
                            .with_status_code(500),
                    }
                } else {
                    tiny_http::Response::from_data(b"not found".to_vec()).with_status_code(404)
                };
                let _ = req.respond(resp);
            }
        });
        Self {
            server,
            port,
            thread: Some(thread),
        }
    }

    /// Base URL, e.g. `http://127.0.0.1:40123/`.
    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/", self.port)
    }
}

impl Drop for StaticServer {
    fn drop(&mut self) {
        self.server.unblock();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

/// A chromedriver process; dropping it kills the driver and every browser it started.
pub struct Driver {
    child: Child,
    port: u16,
    _profile: tempfile::TempDir,
}

impl Driver {
    /// Starts chromedriver and waits until it accepts connections.
    pub fn start() -> Self {
        let port = free_port();
        let bin = std::env::var("CHROMEDRIVER").unwrap_or_else(|_| "chromedriver".into());
        let child = Command::new(&bin)
            .arg(format!("--port={port}"))
            .arg("--allowed-ips=127.0.0.1")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {bin}: {e} (install chromium-driver)"));
        let deadline = Instant::now() + Duration::from_secs(20);
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(Instant::now() < deadline, "chromedriver did not start");
            std::thread::sleep(Duration::from_millis(50));
        }
        Self {
            child,
            port,
            _profile: tempfile::tempdir().expect("temp dir"),
        }
    }

    /// Opens a headless Chromium session with a fresh profile directory.
    pub async fn browser(&self, width: u32, height: u32) -> Client {
        let profile = tempfile::Builder::new()
            .prefix("foa-chrome-")
            .tempdir_in(self._profile.path())
            .expect("profile dir")
            .keep();
        let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
        let caps = serde_json::json!({
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": chromium,
                "args": [
                    "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                    "--disable-background-networking", "--disable-component-update",
                    "--disable-sync", "--no-first-run", "--disable-extensions",
                    format!("--user-data-dir={}", profile.display()),
                    format!("--window-size={width},{height}"),
                ]
            }
        });
        let caps = match caps {
            serde_json::Value::Object(m) => m,
            _ => unreachable!("capabilities are an object"),
        };
        ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
            .capabilities(caps)
            .connect(&format!("http://127.0.0.1:{}", self.port))
            .await
            .expect("WebDriver session")
    }
}

/// PIDs of every descendant of `root`, read from /proc (children before their parents are
/// listed last, so killing in order leaves no orphans behind).
fn descendants(root: u32) -> Vec<u32> {
    let mut parent_of: Vec<(u32, u32)> = Vec::new();
    if let Ok(entries) = std::fs::read_dir("/proc") {
        for e in entries.flatten() {
            let Some(pid) = e.file_name().to_str().and_then(|n| n.parse::<u32>().ok()) else {
                continue;
            };
            // /proc/PID/stat: "pid (comm) state ppid ..."; comm may contain spaces.
            if let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) {
                if let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) {
                    if let Some(ppid) = rest.split_whitespace().nth(1).and_then(|p| p.parse().ok())
                    {
                        parent_of.push((pid, ppid));
                    }
                }
            }
        }
    }
    let mut out = Vec::new();
    let mut frontier = vec![root];
    while let Some(p) = frontier.pop() {
        for &(child, ppid) in &parent_of {
            if ppid == p && !out.contains(&child) {
                out.push(child);
                frontier.push(child);
            }
        }
    }
    out
}

impl Drop for Driver {
    fn drop(&mut self) {
        // Kill chromedriver and the browsers it started, each by its own PID.
        let root = self.child.id();
        let mut pids = descendants(root);
        pids.push(root);
        for sig in ["-TERM", "-KILL"] {
            let live: Vec<String> = pids
                .iter()
                .filter(|p| Path::new(&format!("/proc/{p}")).exists())
                .map(|p| p.to_string())
                .collect();
            if live.is_empty() {
                break;
            }
            let _ = Command::new("kill")
                .arg(sig)
                .args(&live)
                .stderr(Stdio::null())
                .status();
            std::thread::sleep(Duration::from_millis(300));
        }
        let _ = self.child.wait();
    }
}

/// Polls `f` until it returns `Some`, or panics with `what` after `timeout`.
pub async fn wait_for<T, F, Fut>(what: &str, timeout: Duration, mut f: F) -> T
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Option<T>>,
{
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(v) = f().await {
            return v;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Reads an attribute of the element with `data-testid`, `None` if absent.
pub async fn testid_attr(c: &Client, testid: &str, attr: &str) -> Option<String> {
    let el = c
        .find(Locator::Css(&format!("[data-testid='{testid}']")))
        .await
        .ok()?;
    el.attr(attr).await.ok().flatten()
}

/// The text of the element with `data-testid`.
pub async fn testid_text(c: &Client, testid: &str) -> Option<String> {
    reveal(c, testid).await;
    let el = c
        .find(Locator::Css(&format!("[data-testid='{testid}']")))
        .await
        .ok()?;
    el.text().await.ok()
}

/// Sets the value of the input or select with `data-testid` and fires `change`, as a user's
/// edit would.
pub async fn set_value(c: &Client, testid: &str, value: &str) {
    c.execute(
        "const el = document.querySelector(`[data-testid='${arguments[0]}']`);
         el.value = arguments[1];
         el.dispatchEvent(new Event('change', { bubbles: true }));",
        vec![testid.into(), value.into()],
    )
    .await
    .expect("set a value");
}

/// Waits (up to a minute) until the page is up and the control panel is idle: the point where
/// the browser tests start clicking.
pub async fn control_idle(c: &Client) {
    wait_for(
        "the control panel",
        std::time::Duration::from_secs(60),
        || async { (testid_attr(c, "ctl-state", "data-value").await? == "idle").then_some(()) },
    )
    .await;
}

/// The step to open to see the element matching `css`: its panel's home step (the last its
/// `data-steps` names; the analysis panel is also beside the controller on the Control step,
/// with its sections folded away) when the element is not displayed, or always when `home`;
/// `None` when the page shows that step already or the element is on no step.
async fn step_for(c: &Client, css: &str, home: bool) -> Option<String> {
    let v = c
        .execute(
            "const el = document.querySelector(arguments[0]);
             const p = el && el.closest('[data-steps]');
             if (!p) return '';
             const step = p.dataset.steps.split(' ').pop();
             const shown = el.getClientRects().length > 0;
             const now = document.querySelector('main').dataset.step;
             return ((arguments[1] || !shown) && now !== step) ? step : '';",
            vec![css.into(), home.into()],
        )
        .await
        .ok()?;
    v.as_str().filter(|s| !s.is_empty()).map(str::to_string)
}

/// Opens the step `step` (`control`, `analysis`, …) by clicking its tab, as a person does,
/// and waits until the page shows it.
pub async fn go_to_step(c: &Client, step: &str) {
    c.find(Locator::Css(&format!("[data-testid='nav-{step}']")))
        .await
        .unwrap_or_else(|e| panic!("no tab for the step {step}: {e}"))
        .click()
        .await
        .unwrap_or_else(|e| panic!("cannot click the tab of {step}: {e}"));
    wait_for(
        &format!("the step {step}"),
        Duration::from_secs(10),
        || async {
            let v = c
                .execute(
                    "return document.querySelector('main').dataset.step;",
                    vec![],
                )
                .await
                .ok()?;
            (v.as_str()? == step).then_some(())
        },
    )
    .await;
}

/// Makes the element with `data-testid` visible the way a person would: if it is on another
/// step, clicks that step's tab.
pub async fn reveal(c: &Client, testid: &str) {
    if let Some(step) = step_for(c, &format!("[data-testid='{testid}']"), false).await {
        go_to_step(c, &step).await;
    }
}

/// Opens the step of the panel whose heading has id `title_id` (clicking its tab) and
/// scrolls the panel into view, as a person does before reading it (panels recompute only
/// while on screen); waits for the page to have mounted it (the wasm may still be starting
/// when the page's load event has fired).
pub async fn look_at(c: &Client, title_id: &str) {
    let css = format!("section[aria-labelledby='{title_id}']");
    let exists = format!("return !!document.querySelector(\"{css}\");");
    wait_for(
        &format!("the panel {title_id}"),
        Duration::from_secs(60),
        || async {
            c.execute(&exists, vec![])
                .await
                .ok()?
                .as_bool()?
                .then_some(())
        },
    )
    .await;
    if let Some(step) = step_for(c, &css, true).await {
        go_to_step(c, &step).await;
    }
    c.execute(
        &format!("document.querySelector(\"{css}\").scrollIntoView();"),
        vec![],
    )
    .await
    .expect("scroll to the panel");
}

/// The numeric `data-value` of the element with `data-testid`.
pub async fn testid_value(c: &Client, testid: &str) -> Option<f64> {
    testid_attr(c, testid, "data-value").await?.parse().ok()
}

/// The built site, or a panic that says how to build it.
pub fn dist_dir() -> PathBuf {
    let d = std::env::var("FOA_DIST")
        .map(PathBuf::from)
        .unwrap_or_else(|_| workspace_root().join("dist"));
    assert!(
        d.join("index.html").is_file(),
        "{} has no index.html: build the app first (scripts/test.sh does, or `trunk build --release --config trunk.toml`)",
        d.display()
    );
    d
}

/// The chart maps a canvas exposes in `data-charts` (what its pointer read-out uses).
pub async fn chart_maps(c: &Client, testid: &str) -> Option<Vec<app::plots::ChartMap>> {
    let json = testid_attr(c, testid, "data-charts").await?;
    serde_json::from_str::<Vec<app::plots::ChartMap>>(&json)
        .ok()
        .filter(|m| !m.is_empty())
}

/// Moves a pointer over the canvas `testid` to the point at fractions (`fx`, `fy`) across its
/// chart number `chart` (a `pointermove` at whole client pixels, as a mouse gives), and
/// returns what that chart's map says lies under the pixel the page sees: the value the
/// read-out must show.
pub async fn point_at(c: &Client, testid: &str, chart: usize, fx: f64, fy: f64) -> (f64, f64) {
    let maps = wait_for(
        &format!("the charts of {testid}"),
        std::time::Duration::from_secs(60),
        || chart_maps(c, testid),
    )
    .await;
    let m = &maps[chart];
    let (px, py) = (
        m.px.0 + fx * (m.px.1 - m.px.0),
        m.py.0 + fy * (m.py.1 - m.py.0),
    );
    let got = c
        .execute(
            "const el = document.querySelector(`[data-testid='${arguments[0]}']`);
             const r = el.getBoundingClientRect();
             const cx = Math.round(r.left + arguments[1] * r.width / el.width);
             const cy = Math.round(r.top + arguments[2] * r.height / el.height);
             el.dispatchEvent(new PointerEvent('pointermove', { clientX: cx, clientY: cy, bubbles: true }));
             return [cx, cy, r.left, r.top, r.width, r.height, el.width, el.height];",
            vec![testid.into(), px.into(), py.into()],
        )
        .await
        .expect("move the pointer");
    let v: Vec<f64> = got
        .as_array()
        .expect("numbers")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect();
    let seen = ((v[0] - v[2]) * v[6] / v[4], (v[1] - v[3]) * v[7] / v[5]);
    m.data_at(seen.0, seen.1).expect("inside the chart")
}

/// The number in the input with `data-testid` (its `value` property; NaN when it holds none).
pub async fn input_value(c: &Client, testid: &str) -> f64 {
    reveal(c, testid).await;
    c.find(fantoccini::Locator::Css(&format!(
        "[data-testid='{testid}']"
    )))
    .await
    .unwrap_or_else(|e| panic!("{testid}: {e}"))
    .prop("value")
    .await
    .ok()
    .flatten()
    .and_then(|v| v.parse().ok())
    .unwrap_or(f64::NAN)
}

/// Clicks the element with `data-testid`, as a person would.
pub async fn click(c: &Client, testid: &str) {
    reveal(c, testid).await;
    c.find(Locator::Css(&format!("[data-testid='{testid}']")))
        .await
        .unwrap_or_else(|e| panic!("no {testid}: {e}"))
        .click()
        .await
        .unwrap_or_else(|e| panic!("cannot click {testid}: {e}"));
}

/// Picks the file at `path` in the file input with `data-testid`, as a person would.
pub async fn pick_file(c: &Client, testid: &str, path: &Path) {
    reveal(c, testid).await;
    c.find(Locator::Css(&format!("[data-testid='{testid}']")))
        .await
        .unwrap_or_else(|e| panic!("no {testid}: {e}"))
        .send_keys(&path.to_string_lossy())
        .await
        .unwrap_or_else(|e| panic!("cannot pick {} in {testid}: {e}", path.display()));
}

/// Clicks "Copy link" and returns the link the page shows (`#v1.` + the state).
pub async fn copy_link(c: &Client) -> String {
    click(c, "share-copy").await;
    wait_for("the link", Duration::from_secs(60), || async {
        c.find(Locator::Css("[data-testid='share-url']"))
            .await
            .ok()?
            .prop("value")
            .await
            .ok()
            .flatten()
            .filter(|v| v.contains("#v1."))
    })
    .await
}

/// Opens the `<details>` section with `data-testid` by clicking its summary, as a person
/// would.
pub async fn open_section(c: &Client, testid: &str) {
    reveal(c, testid).await;
    c.find(Locator::Css(&format!("[data-testid='{testid}'] summary")))
        .await
        .unwrap_or_else(|e| panic!("the section {testid}: {e}"))
        .click()
        .await
        .unwrap_or_else(|e| panic!("open {testid}: {e}"));
}

/// Picks the sample step `x-step-0.2A.csv` in the identification panel, runs the fit and
/// waits (up to a minute) for its fₙ.
pub async fn fit_the_sample_step(c: &Client) {
    let t = std::time::Duration::from_secs(60);
    look_at(c, "ident-title").await;
    c.find(Locator::Css("[data-testid='ident-sample']"))
        .await
        .expect("sample picker")
        .select_by_value("x-step-0.2A.csv")
        .await
        .expect("pick the sample");
    wait_for("the sample to load", t, || async {
        testid_text(c, "ident-loaded")
            .await
            .filter(|t| t.contains("6001 samples"))
    })
    .await;
    click(c, "ident-run").await;
    wait_for("the fit", t, || testid_attr(c, "ident-fn-hz", "data-value")).await;
}
