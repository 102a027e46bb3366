//! The page's side of the Web Worker: spawn it, send jobs, hear its replies, and keep it
//! alive. A worker that dies (its `error` event: a panic inside it, a failed load), stops
//! answering a job for [`WATCHDOG_MS`], or turns out to be from another build (a cached old
//! `worker.js`) is terminated and started afresh; the running job is reported as failed with
//! a sentence saying why, so the panel's buttons work again.

use crate::worker::{decode, encode, FromWorker, Reply, Request, ToWorker, BUILD_ID, SCRIPT};
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::closure::Closure;
use wasm_bindgen::JsCast;

/// Longest silence of the worker during a job before it is restarted, ms. Every job reports
/// progress far more often (a fit every 40 ms, a search every chunk, a comparison per fit).
pub const WATCHDOG_MS: f64 = 8000.0;

/// Why a job ended without its answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Lost {
    /// The worker crashed.
    Crashed(String),
    /// It stopped answering.
    Hung,
    /// It is from another build (a fresh copy is being loaded).
    Stale(String),
    /// Fresh copies were from another build too: the worker is given up until a reload.
    GaveUp(String),
    /// The user cancelled a job the worker cannot stop by itself.
    Cancelled,
}

impl Lost {
    /// A sentence for the panel.
    pub fn message(&self) -> String {
        match self {
            Lost::Crashed(e) => format!(
                "The worker crashed ({e}); it was restarted. Your work is kept: run it again."
            ),
            Lost::Hung => format!(
                "The worker stopped answering for {} s; it was restarted. Run it again.",
                WATCHDOG_MS / 1000.0
            ),
            Lost::Stale(b) => format!(
                "The worker script is from another build ({b}, the page is {BUILD_ID}): an old copy in the browser's cache. It was reloaded; if this repeats, reload the page."
            ),
            Lost::GaveUp(b) => format!(
                "The worker keeps loading from another build ({b}; the page is {BUILD_ID}). Reload the page; until then searches, fits and the other worker jobs are off (your work is kept)."
            ),
            Lost::Cancelled => "Cancelled.".into(),
        }
    }
}

struct Inner {
    worker: Option<web_sys::Worker>,
    on_message: Rc<dyn Fn(FromWorker)>,
    on_lost: Rc<dyn Fn(Lost)>,
    /// The job running now, if any.
    busy: Option<u64>,
    next_job: u64,
    last_heard_ms: f64,
    /// Whether the worker said hello (its wasm is running and listening). Requests sent
    /// before wait in `queue`: a worker drops messages that arrive before it listens.
    ready: bool,
    queue: Vec<Vec<u8>>,
    /// Restarts so far (a stale build is retried with fresh URLs, then given up on).
    restarts: u32,
    stale_retries: u32,
    /// No worker any more (stale copies kept coming): the panels work without one.
    gave_up: bool,
    _closures: Vec<Closure<dyn FnMut(web_sys::Event)>>,
    _watchdog: Option<gloo::timers::callback::Interval>,
}

/// A worker the page owns (cheap to clone: one shared handle).
#[derive(Clone)]
pub struct WorkerClient(Rc<RefCell<Inner>>);

fn now_ms() -> f64 {
    js_sys::Date::now()
}

/// Posts encoded bytes, handing the buffer over rather than copying it.
fn post(w: &web_sys::Worker, bytes: &[u8]) -> Result<(), wasm_bindgen::JsValue> {
    let array = js_sys::Uint8Array::from(bytes);
    let transfer = js_sys::Array::of1(&array.buffer());
    w.post_message_with_transfer(&array, &transfer)
}

thread_local! {
    /// Every live client, for the test hooks below.
    static CLIENTS: RefCell<Vec<std::rc::Weak<RefCell<Inner>>>> = const { RefCell::new(Vec::new()) };
}

impl WorkerClient {
    /// Spawns the worker; `None` when the browser has no Web Workers (the caller then works
    /// on the page). `on_message` hears every reply to this client's current job;
    /// `on_lost` hears that the job ended without one.
    pub fn spawn(
        on_message: impl Fn(FromWorker) + 'static,
        on_lost: impl Fn(Lost) + 'static,
    ) -> Option<Self> {
        let has_workers = web_sys::window()
            .map(|w| js_sys::Reflect::has(&w, &"Worker".into()).unwrap_or(false))
            .unwrap_or(false);
        if !has_workers {
            return None;
        }
        let client = Self(Rc::new(RefCell::new(Inner {
            worker: None,
            on_message: Rc::new(on_message),
            on_lost: Rc::new(on_lost),
            busy: None,
            next_job: 1,
            last_heard_ms: now_ms(),
            ready: false,
            queue: Vec::new(),
            restarts: 0,
            stale_retries: 0,
            gave_up: false,
            _closures: Vec::new(),
            _watchdog: None,
        })));
        client
            .start_worker(SCRIPT, &format!("build={BUILD_ID}"))
            .ok()?;
        let weak = Rc::downgrade(&client.0);
        let watchdog = gloo::timers::callback::Interval::new(1000, move || {
            let Some(inner) = weak.upgrade() else { return };
            let hung = {
                let i = inner.borrow();
                i.busy.is_some() && now_ms() - i.last_heard_ms > WATCHDOG_MS
            };
            if hung {
                WorkerClient(inner).restart(Lost::Hung);
            }
        });
        client.0.borrow_mut()._watchdog = Some(watchdog);
        CLIENTS.with(|c| c.borrow_mut().push(Rc::downgrade(&client.0)));
        Some(client)
    }

    /// Starts the worker from a small shim that loads `script` (its JS glue and wasm, both
    /// with `query`, so each build's files are fetched under their own URLs and a cached copy
    /// of another build's is passed by).
    fn start_worker(&self, script: &str, query: &str) -> Result<(), String> {
        let href = web_sys::window()
            .and_then(|w| w.location().href().ok())
            .ok_or("no page address")?;
        let js = web_sys::Url::new_with_base(script, &href)
            .map_err(|e| format!("{e:?}"))?
            .href();
        let wasm = js.replace(".js", "_bg.wasm");
        let shim = format!(r#"importScripts("{js}?{query}");wasm_bindgen("{wasm}?{query}");"#);
        let parts = js_sys::Array::of1(&shim.into());
        let opts = web_sys::BlobPropertyBag::new();
        opts.set_type("application/javascript");
        let blob = web_sys::Blob::new_with_str_sequence_and_options(&parts, &opts)
            .map_err(|e| format!("{e:?}"))?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(|e| format!("{e:?}"))?;
        let worker = web_sys::Worker::new(&url).map_err(|e| format!("{e:?}"))?;
        let weak = Rc::downgrade(&self.0);
        let on_message = Closure::<dyn FnMut(web_sys::Event)>::new(move |e: web_sys::Event| {
            let Some(inner) = weak.upgrade() else { return };
            let Ok(e) = e.dyn_into::<web_sys::MessageEvent>() else {
                return;
            };
            let bytes = js_sys::Uint8Array::new(&e.data()).to_vec();
            WorkerClient(inner).heard(decode::<Reply>(&bytes));
        });
        let weak = Rc::downgrade(&self.0);
        let on_error = Closure::<dyn FnMut(web_sys::Event)>::new(move |e: web_sys::Event| {
            let Some(inner) = weak.upgrade() else { return };
            e.prevent_default();
            let what = e
                .dyn_ref::<web_sys::ErrorEvent>()
                .map(|e| e.message())
                .filter(|m| !m.is_empty())
                .unwrap_or_else(|| "an error in the worker".into());
            WorkerClient(inner).restart(Lost::Crashed(what));
        });
        worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
        worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
        let _ = worker
            .add_event_listener_with_callback("messageerror", on_error.as_ref().unchecked_ref());
        let mut inner = self.0.borrow_mut();
        inner.ready = false;
        inner.queue.clear();
        inner.worker = Some(worker);
        inner._closures = vec![on_message, on_error];
        Ok(())
    }

    fn heard(&self, reply: Result<Reply, String>) {
        let (handler, msg) = {
            let mut i = self.0.borrow_mut();
            i.last_heard_ms = now_ms();
            let reply = match reply {
                Ok(r) => r,
                Err(e) => {
                    drop(i);
                    self.restart(Lost::Crashed(format!("an unreadable answer: {e}")));
                    return;
                }
            };
            if reply.build != BUILD_ID {
                drop(i);
                self.restart(Lost::Stale(reply.build));
                return;
            }
            i.stale_retries = 0;
            if matches!(reply.msg, FromWorker::Hello) {
                i.ready = true;
                let queued = std::mem::take(&mut i.queue);
                let worker = i.worker.clone();
                drop(i);
                if let Some(w) = worker {
                    for bytes in queued {
                        if post(&w, &bytes).is_err() {
                            self.restart(Lost::Crashed("it did not take a message".into()));
                            return;
                        }
                    }
                }
                return;
            }
            if i.busy != Some(reply.job) {
                // A hello, or an answer to a job that was cancelled or lost.
                return;
            }
            if reply.msg.ends_job() {
                i.busy = None;
            }
            (i.on_message.clone(), reply.msg)
        };
        handler(msg);
    }

    /// Sends a job (replacing any running one: its late answers are dropped, except that a
    /// `Cancel` goes to the running job).
    pub fn send(&self, msg: ToWorker) {
        if !self.usable() {
            return;
        }
        let (worker, bytes) = {
            let mut i = self.0.borrow_mut();
            let job = if msg == ToWorker::Cancel {
                i.busy.unwrap_or(0)
            } else {
                let j = i.next_job;
                i.next_job += 1;
                i.busy = Some(j);
                j
            };
            i.last_heard_ms = now_ms();
            let bytes = match encode(&Request { job, msg }) {
                Ok(b) if !i.ready => {
                    i.queue.push(b);
                    return;
                }
                other => other,
            };
            (i.worker.clone(), bytes)
        };
        match (worker, bytes) {
            (Some(w), Ok(b)) => {
                if post(&w, &b).is_err() {
                    self.restart(Lost::Crashed("it did not take the message".into()));
                }
            }
            (_, Err(e)) => self.restart(Lost::Crashed(format!("the request did not encode: {e}"))),
            (None, _) => self.restart(Lost::Crashed("it was not running".into())),
        }
    }

    /// True while a job is running.
    pub fn busy(&self) -> bool {
        self.0.borrow().busy.is_some()
    }

    /// Cancels the running job: asks the worker (a search or a comparison stops within a
    /// chunk) and, if the same job still runs after `grace_ms`, restarts the worker.
    pub fn cancel(&self, grace_ms: u32) {
        let Some(job) = self.0.borrow().busy else {
            return;
        };
        self.send(ToWorker::Cancel);
        let me = self.clone();
        gloo::timers::callback::Timeout::new(grace_ms, move || {
            if me.0.borrow().busy == Some(job) {
                me.restart(Lost::Cancelled);
            }
        })
        .forget();
    }

    /// Ends the running job at once by restarting the worker (a fit or a parse cannot stop
    /// by itself); `on_lost(Cancelled)` reports it.
    pub fn cancel_hard(&self) {
        if self.busy() {
            self.restart(Lost::Cancelled);
        }
    }

    /// Terminates the worker, starts a fresh one and reports the running job as lost.
    pub fn restart(&self, why: Lost) {
        let (old, job_lost, on_lost, url) = {
            let mut i = self.0.borrow_mut();
            i.restarts += 1;
            let url = match &why {
                Lost::Stale(_) => {
                    i.stale_retries += 1;
                    // A fresh URL passes a cache that ignored the first one.
                    format!("build={BUILD_ID}&try={}", i.stale_retries)
                }
                _ => format!("build={BUILD_ID}"),
            };
            let lost = i.busy.take().is_some();
            (i.worker.take(), lost, i.on_lost.clone(), url)
        };
        if let Some(w) = old {
            w.terminate();
        }
        let why = match why {
            Lost::Stale(b) if self.0.borrow().stale_retries > 2 => Lost::GaveUp(b),
            other => other,
        };
        if let Lost::GaveUp(_) = why {
            self.0.borrow_mut().gave_up = true;
        } else {
            let _ = self.start_worker(SCRIPT, &url);
        }
        if job_lost || matches!(why, Lost::GaveUp(_)) {
            on_lost(why);
        }
    }

    /// Ends the worker for good once its one job is answered (the page keeps no idle worker
    /// for a panel that asks once); later sends are dropped.
    pub fn close(&self) {
        let mut i = self.0.borrow_mut();
        i.gave_up = true;
        i.busy = None;
        i._watchdog = None;
        if let Some(w) = i.worker.take() {
            w.terminate();
        }
    }

    /// False once the worker was given up (see [`Lost::GaveUp`]).
    pub fn usable(&self) -> bool {
        !self.0.borrow().gave_up
    }

    /// Restarts so far.
    pub fn restarts(&self) -> u32 {
        self.0.borrow().restarts
    }
}

/// Test hook: sends `what` ("panic" or "hang") to every live worker
/// (`window.wasmBindings.foa_debug_worker("panic")`), as if it had broken by itself.
#[cfg(target_arch = "wasm32")]
#[wasm_bindgen::prelude::wasm_bindgen]
pub fn foa_debug_worker(what: &str) -> usize {
    let msg = match what {
        "panic" => ToWorker::DebugPanic,
        "hang" => ToWorker::DebugHang,
        _ => return 0,
    };
    let clients: Vec<WorkerClient> = CLIENTS.with(|c| {
        c.borrow()
            .iter()
            .filter_map(|w| w.upgrade().map(WorkerClient))
            .collect()
    });
    for c in &clients {
        c.send(msg.clone());
    }
    clients.len()
}
