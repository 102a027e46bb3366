//! Tuning, parsing and identification in a Web Worker, so the page never waits on the
//! optimiser, a fit or a big file. This module holds the messages both sides speak and the
//! worker's side; the page's side (spawn, watchdog, restart) is [`crate::worker_client`].
//!
//! The worker runs a resumable Nelder–Mead search ([`sim_core::control::tune::TuneRun`]) or a model
//! comparison in chunks of about [`CHUNK_MS`] (one model per chunk), reporting progress after
//! each and yielding to its event loop between chunks (a `MessageChannel` round trip), so a
//! `Cancel` that arrives mid-search is seen within one chunk. A single fit or a parse runs in
//! one go and reports progress as it goes; the page cancels those by restarting the worker.
//!
//! Every reply carries the build id ([`BUILD_ID`]), so the page can tell a worker script left
//! in a cache by an older build from its own. The messages are bincode (fixed-width integers,
//! a size limit on decoding). gloo-worker's bridge is not used: it gives no way to terminate a
//! worker that hangs or to hear that it died, which the page needs to restart it.
//!
//! plotters draws on the main thread only: the worker sends numbers, the page draws them.

use bincode::Options;
use serde::{Deserialize, Serialize};
use sim_core::control::tune::TuneRun;
use sim_core::identify::models::ModelKind;
use sim_core::numerics::optimise::RunState;

/// Time budget of one chunk of iterations inside the worker, ms.
pub const CHUNK_MS: f64 = 25.0;

/// Least time between two progress reports of a fit, ms.
pub const PROGRESS_MS: f64 = 40.0;

/// The worker's script, as trunk names it (`data-bin="worker"`).
pub const SCRIPT: &str = "./worker.js";

/// Identifies the sources this build was made from (a hash computed by `build.rs`); the page
/// and the worker must agree.
pub const BUILD_ID: &str = env!("FOA_BUILD_ID");

/// Largest message decoded, bytes (a 32 MiB file and its framing).
const MAX_MESSAGE_BYTES: u64 = 40 << 20;

fn codec() -> impl Options {
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_limit(MAX_MESSAGE_BYTES)
}

/// Encodes a message.
pub fn encode<T: Serialize>(v: &T) -> Result<Vec<u8>, String> {
    codec().serialize(v).map_err(|e| e.to_string())
}

/// Decodes a message (hostile bytes give an error, never a huge allocation).
pub fn decode<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    codec().deserialize(bytes).map_err(|e| e.to_string())
}

/// A request from the page: a job number (replies carry it) and what to do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// The page's number for this job.
    pub job: u64,
    /// What to do.
    pub msg: ToWorker,
}

/// A reply from the worker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reply {
    /// The worker's [`BUILD_ID`].
    pub build: String,
    /// The job it answers (0 for `Hello`).
    pub job: u64,
    /// The answer.
    pub msg: FromWorker,
}

/// A request to the worker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ToWorker {
    /// Start a search (a running one is replaced).
    Tune {
        /// The jig's model.
        model: Box<sim_core::jig::JigModel>,
        /// Cost.
        cost: sim_core::control::CostKind,
        /// Decoupler.
        decoupler: sim_core::jig::DecouplerChoice,
        /// Start point.
        theta: [f64; 4],
    },
    /// A live re-tune after the plant changed ([`crate::lab::retune`]: a warm start, few
    /// iterations), answered by `Done`; a newer one replaces it.
    Retune {
        /// The jig's model as it is now.
        model: Box<sim_core::jig::JigModel>,
        /// Cost.
        cost: sim_core::control::CostKind,
        /// Decoupler.
        decoupler: sim_core::jig::DecouplerChoice,
        /// The last optimum.
        theta: [f64; 4],
    },
    /// A robust search: the cost's 90th percentile over 40 draws of the model's fit
    /// ([`crate::lab::robust_tune`]), answered by `Done` when it ends.
    RobustTune {
        /// The jig's model (its identified channels carry their covariance).
        model: Box<sim_core::jig::JigModel>,
        /// Cost.
        cost: sim_core::control::CostKind,
        /// Decoupler.
        decoupler: sim_core::jig::DecouplerChoice,
        /// Start point.
        theta: [f64; 4],
    },
    /// Stop the running search or comparison and report its best point.
    Cancel,
    /// Table 5.6 recomputed: each cost tuned from `theta`, and the printed controllers
    /// evaluated, in the loop with this decoupler (answered when all five are done).
    Compare {
        /// The jig's model.
        model: Box<sim_core::jig::JigModel>,
        /// Decoupler.
        decoupler: sim_core::jig::DecouplerChoice,
        /// Start point of every search.
        theta: [f64; 4],
    },
    /// The instrument's trade-off: the bandwidth tuned under each of
    /// [`crate::lab::tradeoff_limits`] from `theta` (answered when every point is done).
    Tradeoff {
        /// The jig's model.
        model: Box<sim_core::jig::JigModel>,
        /// Decoupler.
        decoupler: sim_core::jig::DecouplerChoice,
        /// Start point.
        theta: [f64; 4],
    },
    /// Fit every input-driven model and rank them, one model per chunk.
    CompareModels {
        /// The data.
        experiment: Box<sim_core::identify::data::Experiment>,
        /// Estimator.
        method: crate::lab::FitMethod,
    },
    /// Fit a model to an experiment (identification).
    Fit {
        /// The data.
        experiment: Box<sim_core::identify::data::Experiment>,
        /// Model.
        model: ModelKind,
        /// Estimator.
        method: crate::lab::FitMethod,
    },
    /// Fit the 2×2 plant (section 4.2) to an X-step and a Y-step experiment.
    FitCross {
        /// The experiment driving X.
        x_step: Box<sim_core::identify::data::Experiment>,
        /// The experiment driving Y.
        y_step: Box<sim_core::identify::data::Experiment>,
        /// Model of every channel.
        model: ModelKind,
        /// Estimator.
        method: crate::lab::FitMethod,
    },
    /// Read an experiment file (the page only reads the bytes).
    Parse {
        /// The file's text.
        text: String,
        /// Its name.
        name: String,
    },
    /// The bench step: the controller at a sample rate and its exports.
    Bench {
        /// The jig's model.
        model: Box<sim_core::jig::JigModel>,
        /// Decoupler.
        decoupler: sim_core::jig::DecouplerChoice,
        /// Lead-lag coefficients.
        coeffs: [f64; 4],
        /// Sample rate, Hz.
        rate_hz: f64,
        /// Discretisation.
        method: crate::lab::BenchMethod,
        /// Q15 coefficient word.
        word: sim_core::control::digital::CoefficientWord,
    },
    /// A share of the Monte Carlo over the model's fit uncertainty
    /// ([`crate::lab::robust_run`]): answered twice, with the curves
    /// ([`FromWorker::RobustFans`]) and then with the margins too ([`FromWorker::RobustDrawn`]).
    RobustPart {
        /// The jig's model (its identified channels carry their covariance).
        model: Box<sim_core::jig::JigModel>,
        /// Decoupler of the nominal model.
        decoupler: sim_core::jig::DecouplerChoice,
        /// Lead-lag coefficients.
        coeffs: [f64; 4],
        /// Which share of the draws.
        part: sim_core::control::robust::Part,
    },
    /// The reproduction report (the thesis's numbers beside ours): it solves beam models and
    /// closed loops, so it is computed here and its code stays out of the page.
    Reproduce,
    /// Panic (tests of the page's recovery).
    DebugPanic,
    /// Never answer again (tests of the watchdog).
    DebugHang,
    /// The report of shares of the draws ([`FromWorker::RobustFans`] or
    /// [`FromWorker::RobustDrawn`] bytes, one a share), answered by
    /// [`FromWorker::Robustness`]. The page only passes the bytes on, so the report's code
    /// stays in the worker.
    MergeRobust(Vec<serde_bytes::ByteBuf>),
    /// The analysis panel's loop-shaping section for this loop
    /// ([`crate::panels::analysis::shaping_of`]).
    Shaping {
        /// The jig's model.
        model: Box<sim_core::jig::JigModel>,
        /// Cost function (the loop evaluation's).
        cost: sim_core::control::CostKind,
        /// Decoupler.
        decoupler: sim_core::jig::DecouplerChoice,
        /// Lead-lag coefficients.
        coeffs: [f64; 4],
    },
    /// An acceleration profile's CSV text for the accelerometer panel (files are read here,
    /// so the readers stay out of the page).
    ParseProfile(String),
    /// The analysis panel's response spectra ([`crate::panels::analysis::spectra_view`]): the
    /// X and Y deflections (mm) sampled every `dt_s`.
    Spectra {
        /// X deflection, mm.
        x_mm: Vec<f64>,
        /// Y deflection, mm.
        y_mm: Vec<f64>,
        /// Sample interval, s.
        dt_s: f64,
    },
}

/// What the worker reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FromWorker {
    /// The worker started (its build id is in the [`Reply`]).
    Hello,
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
    FitProgress(crate::lab::FitProgress),
    /// A model comparison's progress, after every fit.
    CompareProgress(crate::lab::CompareProgress),
    /// The 2×2 fit's four reports (G_XX, G_XY, G_YX, G_YY), with its time inside the
    /// worker (ms).
    CrossFitted(Box<[sim_core::identify::fit::FitReport; 4]>, f64),
    /// The model comparison, with its time inside the worker (ms).
    ModelsCompared(Box<sim_core::identify::fit::Comparison>, f64),
    /// The model comparison stopped by `Cancel` (after `done` fits).
    ModelsCancelled {
        /// Fits done.
        done: usize,
    },
    /// The five-cost comparison, with its time inside the worker (ms).
    Compared(Vec<sim_core::control::tune::ComparisonRow>, f64),
    /// The merged report of [`ToWorker::MergeRobust`], or why there is none.
    Robustness(Result<Box<sim_core::control::robust::RobustReport>, String>),
    /// The reproduction report, or why it could not be computed.
    Reproduced(Result<Vec<sim_core::report::reproduction::ReproductionItem>, String>),
    /// The instrument's trade-off, with its time inside the worker (ms).
    TradedOff(Vec<sim_core::control::tune::TradeoffPoint>, f64),
    /// A file read, with its import notes and the time inside the worker (ms).
    Parsed(Box<crate::lab::LoadedFile>, f64),
    /// A file that could not be read.
    ParseFailed(String),
    /// What a frequency-domain fit's ETFE looked like (sent before its `Fitted`).
    SweepSeen(Box<crate::lab::SweepSummary>),
    /// The bench step, or why it could not be computed.
    Bench(Result<Box<crate::lab::BenchView>, String>),
    /// A share's curves (the first stage): its encoded `RobustDraws` and the time inside the
    /// worker (ms).
    RobustFans(serde_bytes::ByteBuf, f64),
    /// A share's every number (its encoded `RobustDraws`), or why there is none.
    RobustDrawn(Result<serde_bytes::ByteBuf, String>),
    /// The loop-shaping section's view, or why there is none.
    Shaped(Result<Box<crate::panels::analysis::ShapingView>, String>),
    /// The profile read, or why it could not be.
    ProfileParsed(Result<Box<sim_core::instrument::accelerometer::Profile>, String>),
    /// The response spectra.
    Spectra(Box<crate::panels::analysis::SpectraView>),
}

impl FromWorker {
    /// True for a message that ends the job it answers.
    pub fn ends_job(&self) -> bool {
        !matches!(
            self,
            FromWorker::Hello
                | FromWorker::Progress { .. }
                | FromWorker::FitProgress(_)
                | FromWorker::CompareProgress(_)
                | FromWorker::SweepSeen(_)
                | FromWorker::RobustFans(..)
        )
    }
}

fn now_ms() -> f64 {
    js_sys::Date::now()
}

/// Sends an optimiser's progress to the page at most every [`PROGRESS_MS`] (a fit, a robust
/// search, a trade-off sweep: each runs in one go). A worker's `postMessage` is delivered
/// while the work goes on, so the page sees it live and its watchdog hears the worker is
/// alive. `message` makes the progress message of (iteration, cost, parameters).
struct Reporter<F> {
    job: u64,
    /// When the last message went (`None`: the first iteration sends one at once).
    last_ms: Option<f64>,
    message: F,
}

impl<F: FnMut(usize, f64, &[f64]) -> FromWorker> sim_core::numerics::optimise::Observer
    for Reporter<F>
{
    fn observe(
        &mut self,
        iteration: usize,
        cost: f64,
        theta: &[f64],
    ) -> sim_core::numerics::optimise::Flow {
        let now = now_ms();
        if self.last_ms.is_none_or(|t| now - t >= PROGRESS_MS) {
            self.last_ms = Some(now);
            post(self.job, (self.message)(iteration, cost, theta));
        }
        sim_core::numerics::optimise::Flow::Continue
    }
}

/// A fit's reporter: [`FromWorker::FitProgress`] from the first iteration on.
fn fit_reporter(job: u64) -> Reporter<impl FnMut(usize, f64, &[f64]) -> FromWorker> {
    Reporter {
        job,
        last_ms: None,
        message: |iteration, cost, theta: &[f64]| {
            FromWorker::FitProgress(crate::lab::FitProgress {
                iteration,
                ssr_m2: cost,
                theta: theta.to_vec(),
            })
        },
    }
}

/// A search's reporter: [`FromWorker::Progress`], the first [`PROGRESS_MS`] after `t0_ms`.
fn search_reporter(job: u64, t0_ms: f64) -> Reporter<impl FnMut(usize, f64, &[f64]) -> FromWorker> {
    Reporter {
        job,
        last_ms: Some(t0_ms),
        message: |iteration, best_cost, _: &[f64]| FromWorker::Progress {
            iteration,
            best_cost,
        },
    }
}

/// A model comparison in progress: one model fitted per chunk.
struct ModelsRun {
    experiment: sim_core::identify::data::Experiment,
    method: crate::lab::FitMethod,
    models: Vec<ModelKind>,
    rows: Vec<sim_core::identify::fit::ModelSummary>,
    started_ms: f64,
}

enum Active {
    Tune(Box<TuneRun>),
    Models(Box<ModelsRun>),
}

/// The worker's state between messages.
pub struct TuneWorker {
    active: Option<(Active, u64)>,
    per_chunk: usize,
    longest_ms: f64,
    /// Bumped for each new run, so a stale scheduled chunk does nothing.
    generation: u64,
}

impl Default for TuneWorker {
    fn default() -> Self {
        Self {
            active: None,
            per_chunk: 2,
            longest_ms: 0.0,
            generation: 0,
        }
    }
}

impl TuneWorker {
    fn finish_tune(&mut self, run: TuneRun, job: u64, cancelled: bool) {
        let out = match run.finish(cancelled) {
            Ok(r) => FromWorker::Done {
                theta: r.best.theta,
                cancelled,
                longest_chunk_ms: self.longest_ms,
            },
            Err(e) => FromWorker::Failed(e.to_string()),
        };
        post(job, out);
    }

    fn start(&mut self, active: Active, job: u64) {
        self.generation += 1;
        self.active = Some((active, job));
        self.per_chunk = 2;
        self.longest_ms = 0.0;
        schedule(self.generation);
    }

    /// Runs the next chunk of run `generation`.
    pub fn step(&mut self, generation: u64) {
        if generation != self.generation {
            return;
        }
        let Some((active, job)) = self.active.take() else {
            return;
        };
        match active {
            Active::Tune(mut run) => {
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
                post(
                    job,
                    FromWorker::Progress {
                        iteration: p.iteration,
                        best_cost: p.best_cost,
                    },
                );
                if state == RunState::Running {
                    self.active = Some((Active::Tune(run), job));
                    schedule(generation);
                } else {
                    self.finish_tune(*run, job, false);
                }
            }
            Active::Models(mut run) => {
                let k = run.rows.len();
                let Some(&model) = run.models.get(k) else {
                    return;
                };
                let mut reporter = fit_reporter(job);
                let fitted =
                    crate::lab::fit_kind_watched(&run.experiment, model, run.method, &mut reporter);
                match fitted {
                    Ok(r) => {
                        post(
                            job,
                            FromWorker::CompareProgress(crate::lab::CompareProgress {
                                done: k + 1,
                                total: run.models.len(),
                                model: r.model,
                                fit_percent: r.fit_percent,
                            }),
                        );
                        run.rows
                            .push(sim_core::identify::fit::model_summary(model, vec![r]));
                    }
                    Err(e) => {
                        post(job, FromWorker::FitFailed(e));
                        return;
                    }
                }
                if run.rows.len() < run.models.len() {
                    self.active = Some((Active::Models(run), job));
                    schedule(generation);
                } else {
                    let ms = now_ms() - run.started_ms;
                    let out = match sim_core::identify::fit::rank(run.rows) {
                        Ok(c) => FromWorker::ModelsCompared(Box::new(c), ms),
                        Err(e) => FromWorker::FitFailed(e.to_string()),
                    };
                    post(job, out);
                }
            }
        }
    }

    /// Handles one request.
    pub fn received(&mut self, Request { job, msg }: Request) {
        match msg {
            ToWorker::Tune {
                model,
                cost,
                decoupler,
                theta,
            } => {
                let started = crate::lab::tuner(&model, cost, decoupler)
                    .and_then(|t| t.start(&theta).map_err(|e| e.to_string()));
                match started {
                    Ok(run) => self.start(Active::Tune(Box::new(run)), job),
                    Err(e) => post(job, FromWorker::Failed(e)),
                }
            }
            ToWorker::CompareModels { experiment, method } => self.start(
                Active::Models(Box::new(ModelsRun {
                    experiment: *experiment,
                    method,
                    models: crate::lab::comparison_models(),
                    rows: Vec::new(),
                    started_ms: now_ms(),
                })),
                job,
            ),
            ToWorker::Compare {
                model,
                decoupler,
                theta,
            } => {
                let t0 = now_ms();
                let out = match crate::lab::compare(&model, decoupler, &theta) {
                    Ok(rows) => FromWorker::Compared(rows, now_ms() - t0),
                    Err(e) => FromWorker::Failed(e),
                };
                post(job, out);
            }
            ToWorker::Retune {
                model,
                cost,
                decoupler,
                theta,
            } => {
                let t0 = now_ms();
                let out = match crate::lab::retune(&model, cost, decoupler, &theta) {
                    Ok(theta) => FromWorker::Done {
                        theta,
                        cancelled: false,
                        longest_chunk_ms: now_ms() - t0,
                    },
                    Err(e) => FromWorker::Failed(e),
                };
                post(job, out);
            }
            ToWorker::RobustTune {
                model,
                cost,
                decoupler,
                theta,
            } => {
                let t0 = now_ms();
                let mut relay = search_reporter(job, t0);
                let out = match crate::lab::robust_tune(&model, cost, decoupler, &theta, &mut relay)
                {
                    Ok(r) => FromWorker::Done {
                        theta: r.theta,
                        cancelled: false,
                        longest_chunk_ms: now_ms() - t0,
                    },
                    Err(e) => FromWorker::Failed(e),
                };
                post(job, out);
            }
            ToWorker::Tradeoff {
                model,
                decoupler,
                theta,
            } => {
                let t0 = now_ms();
                let mut reporter = search_reporter(job, t0);
                let out = match crate::lab::tradeoff(&model, decoupler, &theta, |_, p| {
                    sim_core::numerics::optimise::Observer::observe(
                        &mut reporter,
                        p.iteration,
                        p.best_cost,
                        &p.best,
                    )
                }) {
                    Ok(points) => FromWorker::TradedOff(points, now_ms() - t0),
                    Err(e) => FromWorker::Failed(e),
                };
                post(job, out);
            }
            ToWorker::Fit {
                experiment,
                model,
                method,
            } => {
                let t0 = now_ms();
                let mut reporter = fit_reporter(job);
                let fitted =
                    if method == crate::lab::FitMethod::Sweep && model == ModelKind::SecondOrder {
                        crate::lab::fit_sweep_watched(&experiment, &mut reporter).map(|(r, s)| {
                            post(job, FromWorker::SweepSeen(Box::new(s)));
                            r
                        })
                    } else {
                        crate::lab::fit_watched(&experiment, model, method, &mut reporter)
                    };
                let out = match fitted {
                    Ok(r) => {
                        post(job, FromWorker::FitProgress(crate::lab::final_progress(&r)));
                        FromWorker::Fitted(Box::new(r), now_ms() - t0)
                    }
                    Err(e) => FromWorker::FitFailed(e),
                };
                post(job, out);
            }
            ToWorker::FitCross {
                x_step,
                y_step,
                model,
                method,
            } => {
                let t0 = now_ms();
                // Four fits in a row; each one's progress keeps the page's watchdog fed.
                let out =
                    match crate::lab::fit_cross(&x_step, &y_step, model, method, &mut |k, r| {
                        post(
                            job,
                            FromWorker::CompareProgress(crate::lab::CompareProgress {
                                done: k,
                                total: 4,
                                model: r.model,
                                fit_percent: r.fit_percent,
                            }),
                        )
                    }) {
                        Ok(fits) => FromWorker::CrossFitted(Box::new(fits), now_ms() - t0),
                        Err(e) => FromWorker::FitFailed(e),
                    };
                post(job, out);
            }
            ToWorker::Parse { text, name } => {
                let t0 = now_ms();
                let out = match crate::lab::load_file(&text, &name) {
                    Ok(f) => FromWorker::Parsed(Box::new(f), now_ms() - t0),
                    Err(e) => FromWorker::ParseFailed(e),
                };
                post(job, out);
            }
            ToWorker::Cancel => {
                if let Some((active, job)) = self.active.take() {
                    self.generation += 1;
                    match active {
                        Active::Tune(run) => self.finish_tune(*run, job, true),
                        Active::Models(run) => post(
                            job,
                            FromWorker::ModelsCancelled {
                                done: run.rows.len(),
                            },
                        ),
                    }
                }
            }
            ToWorker::Bench {
                model,
                decoupler,
                coeffs,
                rate_hz,
                method,
                word,
            } => post(
                job,
                FromWorker::Bench(
                    crate::lab::bench(&model, decoupler, &coeffs, rate_hz, method, word)
                        .map(Box::new),
                ),
            ),
            ToWorker::RobustPart {
                model,
                decoupler,
                coeffs,
                part,
            } => {
                let t0 = now_ms();
                let r = crate::lab::robust_run(&model, decoupler, &coeffs, part).and_then(|run| {
                    if let Ok(bytes) = encode(&run.fans()) {
                        post(
                            job,
                            FromWorker::RobustFans(
                                serde_bytes::ByteBuf::from(bytes),
                                now_ms() - t0,
                            ),
                        );
                    }
                    run.finish()
                        .map_err(|e| e.to_string())
                        .and_then(|d| encode(&d))
                        .map(serde_bytes::ByteBuf::from)
                });
                post(job, FromWorker::RobustDrawn(r));
            }
            ToWorker::MergeRobust(parts) => {
                let r = parts
                    .iter()
                    .map(|b| decode::<sim_core::control::robust::RobustDraws>(b))
                    .collect::<Result<Vec<_>, String>>()
                    .and_then(|p| {
                        sim_core::control::robust::RobustReport::from_parts(
                            &crate::lab::ROBUST_OPTIONS,
                            &p,
                        )
                        .map_err(|e| e.to_string())
                    })
                    .map(Box::new);
                post(job, FromWorker::Robustness(r));
            }
            ToWorker::Shaping {
                model,
                cost,
                decoupler,
                coeffs,
            } => post(
                job,
                FromWorker::Shaped(
                    crate::panels::analysis::shaping_of(&crate::LoopKey {
                        model: *model,
                        cost,
                        decoupler,
                        coeffs,
                    })
                    .map(Box::new),
                ),
            ),
            ToWorker::ParseProfile(text) => post(
                job,
                FromWorker::ProfileParsed(
                    sim_core::instrument::accelerometer::Profile::parse_csv(&text)
                        .map(Box::new)
                        .map_err(|e| e.to_string()),
                ),
            ),
            ToWorker::Spectra { x_mm, y_mm, dt_s } => post(
                job,
                FromWorker::Spectra(Box::new(crate::panels::analysis::spectra_view(
                    &x_mm, &y_mm, dt_s,
                ))),
            ),
            ToWorker::Reproduce => post(
                job,
                FromWorker::Reproduced(
                    sim_core::report::reproduction::reproduction_report()
                        .map_err(|e| e.to_string()),
                ),
            ),
            ToWorker::DebugPanic => panic!("a worker panic asked for by a test"),
            #[allow(clippy::empty_loop)]
            ToWorker::DebugHang => loop {},
        }
    }
}

#[cfg(target_arch = "wasm32")]
mod runtime {
    use super::*;
    use std::cell::RefCell;
    use wasm_bindgen::closure::Closure;
    use wasm_bindgen::JsCast;

    thread_local! {
        static WORKER: RefCell<TuneWorker> = RefCell::new(TuneWorker::default());
        static YIELDER: RefCell<Option<Yielder>> = const { RefCell::new(None) };
    }

    fn global() -> web_sys::DedicatedWorkerGlobalScope {
        js_sys::global().unchecked_into()
    }

    /// Posts a reply to the page.
    pub fn post(job: u64, msg: FromWorker) {
        let reply = Reply {
            build: BUILD_ID.to_string(),
            job,
            msg,
        };
        let bytes = match encode(&reply) {
            Ok(b) => b,
            Err(e) => match encode(&Reply {
                build: BUILD_ID.to_string(),
                job,
                msg: FromWorker::Failed(format!("the worker could not encode its answer: {e}")),
            }) {
                Ok(b) => b,
                Err(_) => return,
            },
        };
        let array = js_sys::Uint8Array::from(&bytes[..]);
        let _ = global().post_message(&array);
    }

    /// Yields to the worker's event loop and comes back with a step, through a
    /// `MessageChannel` round trip: a task like a zero timeout, without the 4 ms clamp browsers
    /// put on chained timeouts. Generations queue in order, so a stale step carries its own.
    struct Yielder {
        channel: web_sys::MessageChannel,
        pending: std::rc::Rc<RefCell<std::collections::VecDeque<u64>>>,
        _on_message: Closure<dyn FnMut()>,
    }

    impl Yielder {
        fn new() -> Option<Self> {
            let channel = web_sys::MessageChannel::new().ok()?;
            let pending = std::rc::Rc::new(RefCell::new(std::collections::VecDeque::new()));
            let queue = pending.clone();
            let on_message = Closure::<dyn FnMut()>::new(move || {
                let g = queue.borrow_mut().pop_front();
                if let Some(g) = g {
                    WORKER.with(|w| w.borrow_mut().step(g));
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

    /// Runs step `generation` after the worker's event loop has had a turn.
    pub fn schedule(generation: u64) {
        let posted = YIELDER.with(|y| {
            let mut y = y.borrow_mut();
            if y.is_none() {
                *y = Yielder::new();
            }
            y.as_ref().is_some_and(|y| y.post(generation))
        });
        if !posted {
            gloo::timers::callback::Timeout::new(0, move || {
                WORKER.with(|w| w.borrow_mut().step(generation))
            })
            .forget();
        }
    }

    /// The worker's entry point: listen for requests, then say hello.
    pub fn start() {
        let on_message =
            Closure::<dyn FnMut(web_sys::MessageEvent)>::new(move |e: web_sys::MessageEvent| {
                let bytes = js_sys::Uint8Array::new(&e.data()).to_vec();
                match decode::<Request>(&bytes) {
                    Ok(req) => WORKER.with(|w| w.borrow_mut().received(req)),
                    Err(e) => post(
                        0,
                        FromWorker::Failed(format!("the worker could not read a request: {e}")),
                    ),
                }
            });
        global().set_onmessage(Some(on_message.as_ref().unchecked_ref()));
        on_message.forget();
        post(0, FromWorker::Hello);
    }
}

#[cfg(target_arch = "wasm32")]
pub use runtime::start;
#[cfg(target_arch = "wasm32")]
use runtime::{post, schedule};

// Natively (unit tests of the app crate) there is no worker to post to.
#[cfg(not(target_arch = "wasm32"))]
fn post(_job: u64, _msg: FromWorker) {}
#[cfg(not(target_arch = "wasm32"))]
fn schedule(_generation: u64) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_round_trip_and_hostile_bytes_are_errors() {
        let r = Request {
            job: 7,
            msg: ToWorker::Parse {
                text: "time_s,x_mm\n0,1\n".into(),
                name: "a.csv".into(),
            },
        };
        assert_eq!(decode::<Request>(&encode(&r).unwrap()).unwrap(), r);
        // A length prefix claiming 2^60 bytes must not allocate.
        let mut bad = vec![0u8; 8];
        bad[..4].copy_from_slice(&[7, 0, 0, 0]);
        bad.extend_from_slice(&[0xff; 16]);
        assert!(decode::<Request>(&bad).is_err());
        assert!(decode::<Reply>(&[]).is_err());
    }

    #[test]
    fn a_model_with_its_provenance_crosses_to_the_worker() {
        // bincode cannot skip fields: every model the page can hold must survive the wire,
        // whatever its provenance (a preset, edited fields, an identification).
        use sim_core::jig::model::{ChannelFit, ChannelId, Estimator, FieldKey, Identification};
        use sim_core::jig::{JigModel, Provenance};
        let mut edited = JigModel::thesis();
        edited.provenance.mark_edited(FieldKey::Gain(2));
        let identified = JigModel {
            provenance: Provenance::identified(Identification {
                model: sim_core::identify::models::ModelKind::SecondOrder,
                estimator: Estimator::FrequencyDomain,
                experiments: vec!["x.csv".into()],
                channels: vec![ChannelFit {
                    channel: ChannelId::Gxx,
                    experiment: "x.csv".into(),
                    fit_percent: 97.5,
                    params: vec![sim_core::numerics::optimise::ParamEstimate {
                        name: "k".into(),
                        value: 3.2,
                        std_err: None,
                        ci95: Some((3.1, 3.3)),
                    }],
                    covariance: None,
                }],
            }),
            ..JigModel::thesis()
        };
        for model in [JigModel::thesis(), edited, identified] {
            let r = Request {
                job: 1,
                msg: ToWorker::Tune {
                    model: Box::new(model),
                    cost: sim_core::control::CostKind::Itae,
                    decoupler: sim_core::jig::DecouplerChoice::Simple,
                    theta: crate::lab::START,
                },
            };
            assert_eq!(decode::<Request>(&encode(&r).unwrap()).unwrap(), r);
        }
    }
}
