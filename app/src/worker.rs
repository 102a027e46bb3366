//! Tuning and identification in a Web Worker (gloo-worker), so the page never waits on the
//! optimiser or a fit. The worker
//! runs a resumable Nelder–Mead search ([`sim_core::tune::TuneRun`]) in chunks of about
//! [`CHUNK_MS`], reporting progress after each and yielding to its event loop between chunks
//! (a `MessageChannel` round trip), so a `Cancel` that arrives mid-search is seen within one
//! chunk.
//!
//! plotters draws on the main thread only: the worker sends numbers, the page draws them.

use gloo::worker::{HandlerId, Worker, WorkerScope};
use serde::{Deserialize, Serialize};
use sim_core::identify::solve::RunState;
use sim_core::tune::TuneRun;

/// Time budget of one chunk of iterations inside the worker, ms.
pub const CHUNK_MS: f64 = 25.0;

/// Least time between two progress reports of a fit, ms.
pub const PROGRESS_MS: f64 = 40.0;

/// Sends a fit's progress to the page, at most every [`PROGRESS_MS`]. A worker's
/// `postMessage` is delivered while the fit goes on, so the page sees it live.
struct FitReporter<'a> {
    scope: &'a WorkerScope<TuneWorker>,
    id: HandlerId,
    last_ms: Option<f64>,
}

impl sim_core::identify::solve::Observer for FitReporter<'_> {
    fn observe(
        &mut self,
        iteration: usize,
        cost: f64,
        theta: &[f64],
    ) -> sim_core::identify::solve::Flow {
        let now = now_ms();
        if self.last_ms.is_none_or(|t| now - t >= PROGRESS_MS) {
            self.last_ms = Some(now);
            self.scope.respond(
                self.id,
                FromWorker::FitProgress(crate::panels::identify::FitProgress {
                    iteration,
                    ssr_m2: cost,
                    theta: theta.to_vec(),
                }),
            );
        }
        sim_core::identify::solve::Flow::Continue
    }
}

/// The worker's script, as trunk names it (`data-bin="worker"`).
pub const SCRIPT: &str = "./worker.js";

/// A request to the worker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ToWorker {
    /// Start a search (a running one is replaced).
    Tune {
        /// The jig's model.
        model: Box<crate::model::ModelParams>,
        /// Cost name (ise, iae, itse, itae, hinf).
        cost: String,
        /// Decoupler name (printed, simple, none).
        decoupler: String,
        /// Start point.
        theta: [f64; 4],
    },
    /// Stop the running search and report its best point.
    Cancel,
    /// Table 5.6 recomputed: each cost tuned from `theta`, and the printed controllers
    /// evaluated, in the loop with this decoupler (answered when all five are done).
    Compare {
        /// The jig's model.
        model: Box<crate::model::ModelParams>,
        /// Decoupler name (printed, simple, none).
        decoupler: String,
        /// Start point of every search.
        theta: [f64; 4],
    },
    /// Fit every input-driven model and rank them (answered when all are done).
    CompareModels {
        /// The data.
        experiment: Box<sim_core::identify::data::Experiment>,
        /// Estimator name (lm or nm).
        method: String,
    },
    /// Fit a model to an experiment (identification; answered at once).
    Fit {
        /// The data.
        experiment: Box<sim_core::identify::data::Experiment>,
        /// Model name (as `ModelKind::parse` reads it).
        model: String,
        /// Estimator name (lm or nm).
        method: String,
    },
}

/// What the worker reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FromWorker {
    /// After each chunk.
    Progress {
        /// Iterations so far.
        iteration: usize,
        /// Best (normalised) cost so far.
        best_cost: f64,
    },
    /// The search ended.
    Done {
        /// The best coefficients.
        theta: Vec<f64>,
        /// True when stopped by `Cancel`.
        cancelled: bool,
        /// Longest chunk inside the worker, ms.
        longest_chunk_ms: f64,
    },
    /// The search could not start or failed.
    Failed(String),
    /// The fit's report, with its time inside the worker (ms).
    Fitted(Box<sim_core::identify::fit::FitReport>, f64),
    /// The fit failed.
    FitFailed(String),
    /// A fit's progress: at its first iteration, then every [`PROGRESS_MS`], and at its end.
    FitProgress(crate::panels::identify::FitProgress),
    /// A model comparison's progress, after every fit.
    CompareProgress(crate::panels::identify::CompareProgress),
    /// The model comparison, with its time inside the worker (ms).
    ModelsCompared(Box<sim_core::identify::fit::Comparison>, f64),
    /// The five-cost comparison, with its time inside the worker (ms).
    Compared(Vec<sim_core::tune::ComparisonRow>, f64),
}

/// The five-cost comparison (Table 5.6) for a decoupler and start point.
pub fn compare(
    model: &crate::model::ModelParams,
    decoupler: &str,
    theta: &[f64; 4],
) -> Result<Vec<sim_core::tune::ComparisonRow>, String> {
    let tuner = crate::panels::control::tuner(model, "iae", decoupler)?;
    sim_core::tune::table_5_6(&tuner.template, theta, tuner.spec).map_err(|e| e.to_string())
}

/// The worker for a panel, spawned once into `slot` with `on_message` as its callback; false
/// (and nothing spawned) when the browser has no Web Workers, so the caller works on the page.
pub fn ensure_spawned(
    slot: leptos::prelude::StoredValue<
        Option<gloo::worker::WorkerBridge<TuneWorker>>,
        leptos::prelude::LocalStorage,
    >,
    on_message: impl Fn(FromWorker) + 'static,
) -> bool {
    use gloo::worker::Spawnable;
    use leptos::prelude::{SetValue, WithValue};
    if slot.with_value(Option::is_some) {
        return true;
    }
    let has_workers = web_sys::window()
        .map(|w| js_sys::Reflect::has(&w, &"Worker".into()).unwrap_or(false))
        .unwrap_or(false);
    if has_workers {
        let b = TuneWorker::spawner()
            .as_module(false)
            .callback(on_message)
            .spawn(SCRIPT);
        slot.set_value(Some(b));
    }
    has_workers
}

fn now_ms() -> f64 {
    js_sys::Date::now()
}

/// The tuning worker.
pub struct TuneWorker {
    run: Option<(TuneRun, HandlerId)>,
    per_chunk: usize,
    longest_ms: f64,
    cancel: bool,
    /// Bumped for each new search, so a stale scheduled chunk does nothing.
    generation: u64,
    /// The zero-delay yield between chunks (`None` until first used, or where the worker has
    /// no `MessageChannel`: then a zero timeout).
    yielder: Option<Yielder>,
}

/// Yields to the worker's event loop and comes back with a `Step`, through a `MessageChannel`
/// round trip: a task like a zero timeout, without the 4 ms clamp browsers put on chained
/// timeouts (a search of a few hundred ms has a dozen chunks). Generations queue in order, so
/// a stale step still carries its own.
struct Yielder {
    channel: web_sys::MessageChannel,
    pending: std::rc::Rc<std::cell::RefCell<std::collections::VecDeque<u64>>>,
    _on_message: wasm_bindgen::closure::Closure<dyn FnMut()>,
}

impl Yielder {
    fn new(scope: WorkerScope<TuneWorker>) -> Option<Self> {
        use wasm_bindgen::JsCast;
        let channel = web_sys::MessageChannel::new().ok()?;
        let pending = std::rc::Rc::new(std::cell::RefCell::new(std::collections::VecDeque::new()));
        let queue = pending.clone();
        let on_message = wasm_bindgen::closure::Closure::<dyn FnMut()>::new(move || {
            if let Some(g) = queue.borrow_mut().pop_front() {
                scope.send_message(Step(g));
            }
        });
        channel
            .port1()
            .set_onmessage(Some(on_message.as_ref().unchecked_ref()));
        Some(Self {
            channel,
            pending,
            _on_message: on_message,
        })
    }

    fn post(&self, generation: u64) -> bool {
        self.pending.borrow_mut().push_back(generation);
        let ok = self
            .channel
            .port2()
            .post_message(&wasm_bindgen::JsValue::NULL)
            .is_ok();
        if !ok {
            self.pending.borrow_mut().pop_back();
        }
        ok
    }
}

/// The worker's internal message: run the next chunk of search `generation`.
pub struct Step(u64);

impl TuneWorker {
    fn finish(&mut self, scope: &WorkerScope<Self>, cancelled: bool) {
        if let Some((run, id)) = self.run.take() {
            let out = match run.finish(cancelled) {
                Ok(r) => FromWorker::Done {
                    theta: r.best.theta,
                    cancelled,
                    longest_chunk_ms: self.longest_ms,
                },
                Err(e) => FromWorker::Failed(e.to_string()),
            };
            scope.respond(id, out);
        }
    }

    fn schedule(&mut self, scope: &WorkerScope<Self>, generation: u64) {
        if self.yielder.is_none() {
            self.yielder = Yielder::new(scope.clone());
        }
        if self.yielder.as_ref().is_some_and(|y| y.post(generation)) {
            return;
        }
        let scope = scope.clone();
        gloo::timers::callback::Timeout::new(0, move || scope.send_message(Step(generation)))
            .forget();
    }
}

impl Worker for TuneWorker {
    type Message = Step;
    type Input = ToWorker;
    type Output = FromWorker;

    fn create(_scope: &WorkerScope<Self>) -> Self {
        Self {
            run: None,
            per_chunk: 2,
            longest_ms: 0.0,
            cancel: false,
            generation: 0,
            yielder: None,
        }
    }

    fn update(&mut self, scope: &WorkerScope<Self>, Step(generation): Self::Message) {
        if generation != self.generation {
            return;
        }
        if self.cancel {
            self.finish(scope, true);
            return;
        }
        let Some((run, id)) = self.run.as_mut() else {
            return;
        };
        let t0 = now_ms();
        let state = run.advance(self.per_chunk);
        let dt = now_ms() - t0;
        self.longest_ms = self.longest_ms.max(dt);
        self.per_chunk = if dt > 0.0 {
            ((self.per_chunk as f64) * CHUNK_MS / dt).clamp(1.0, 400.0) as usize
        } else {
            self.per_chunk * 2
        };
        let p = run.progress();
        scope.respond(
            *id,
            FromWorker::Progress {
                iteration: p.iteration,
                best_cost: p.best_cost,
            },
        );
        if state == RunState::Running {
            self.schedule(scope, generation);
        } else {
            self.finish(scope, false);
        }
    }

    fn received(&mut self, scope: &WorkerScope<Self>, msg: Self::Input, id: HandlerId) {
        match msg {
            ToWorker::Tune {
                model,
                cost,
                decoupler,
                theta,
            } => {
                let started = crate::panels::control::tuner(&model, &cost, &decoupler)
                    .and_then(|t| t.start(&theta).map_err(|e| e.to_string()));
                match started {
                    Ok(run) => {
                        self.generation += 1;
                        self.run = Some((run, id));
                        self.cancel = false;
                        self.per_chunk = 2;
                        self.longest_ms = 0.0;
                        self.schedule(scope, self.generation);
                    }
                    Err(e) => scope.respond(id, FromWorker::Failed(e)),
                }
            }
            ToWorker::CompareModels { experiment, method } => {
                let t0 = now_ms();
                let mut report = |p| scope.respond(id, FromWorker::CompareProgress(p));
                let out = match crate::panels::identify::compare_models_reporting(
                    &experiment,
                    &method,
                    &mut report,
                ) {
                    Ok(c) => FromWorker::ModelsCompared(Box::new(c), now_ms() - t0),
                    Err(e) => FromWorker::FitFailed(e),
                };
                scope.respond(id, out);
            }
            ToWorker::Compare {
                model,
                decoupler,
                theta,
            } => {
                let t0 = now_ms();
                let out = match compare(&model, &decoupler, &theta) {
                    Ok(rows) => FromWorker::Compared(rows, now_ms() - t0),
                    Err(e) => FromWorker::Failed(e),
                };
                scope.respond(id, out);
            }
            ToWorker::Fit {
                experiment,
                model,
                method,
            } => {
                let t0 = now_ms();
                let mut reporter = FitReporter {
                    scope,
                    id,
                    last_ms: None,
                };
                let out = match crate::panels::identify::fit_watched(
                    &experiment,
                    &model,
                    &method,
                    &mut reporter,
                ) {
                    Ok(r) => {
                        scope.respond(
                            id,
                            FromWorker::FitProgress(crate::panels::identify::final_progress(&r)),
                        );
                        FromWorker::Fitted(Box::new(r), now_ms() - t0)
                    }
                    Err(e) => FromWorker::FitFailed(e),
                };
                scope.respond(id, out);
            }
            ToWorker::Cancel => {
                self.cancel = true;
                if self.run.is_some() {
                    // Finish now rather than at the next chunk: the answer is prompt.
                    self.finish(scope, true);
                    self.generation += 1;
                }
            }
        }
    }
}
