//! The control panel: the lead-lag of eq 4.4 on both axes of the two-axis loop (figure 5.7,
//! the printed preset under the documented loop reading), evaluated for the coefficients
//! typed in, or optimised by Nelder–Mead on ISE, IAE, ITSE, ITAE or H∞ with live progress and
//! cancel. Searches run in a Web Worker, so the page keeps responding (and the optimiser stays
//! out of the page's wasm).

use crate::format::sig;
use crate::plots::Canvas;
use crate::plots::{draw_time_response, draw_tradeoff, StepMarks};
use crate::share::Edit;
use crate::timing::now_ms;
use crate::worker::{FromWorker, ToWorker};
use crate::worker_client::{Lost, WorkerClient};
use leptos::html;
use leptos::prelude::LocalStorage;
use leptos::prelude::*;
use plotters::prelude::IntoDrawingArea;
use sim_core::control::tune::{ComparisonRow, Evaluation};
use sim_core::control::CostKind;
use sim_core::jig::DecouplerChoice;

#[derive(Clone, Copy)]
struct Live {
    state: RwSignal<SearchState>,
    iteration: RwSignal<usize>,
    best_cost: RwSignal<f64>,
    coeffs: RwSignal<[f64; 4]>,
    started_ms: RwSignal<f64>,
    total_ms: RwSignal<Option<f64>>,
    longest_chunk_ms: RwSignal<f64>,
    error: RwSignal<Option<String>>,
    /// Where searches run: "worker" (a Web Worker), or "none" when the page could not
    /// start one.
    engine: RwSignal<&'static str>,
    /// The last five-cost comparison and its time, ms.
    comparison: RwSignal<Option<(Vec<ComparisonRow>, f64)>>,
    /// Searches minimise the cost's 90th percentile over draws of the model's fit.
    robust: RwSignal<bool>,
    /// A change of the plant re-tunes from the last optimum in the worker.
    live_retune: RwSignal<bool>,
    /// The last instrument trade-off and its time, ms.
    tradeoff: RwSignal<Option<(Vec<sim_core::control::tune::TradeoffPoint>, f64)>>,
    bridge: StoredValue<Option<WorkerClient>, LocalStorage>,
    shared: crate::Shared,
}

/// Takes an optimiser's coefficients through the same checks as a typed value.
fn set_coeffs(live: Live, theta: &[f64]) {
    if let [a, b, c, d] = theta[..] {
        if let Err(e) = live.shared.apply(Edit::Coeffs([a, b, c, d])) {
            live.error
                .set(Some(format!("the search's result was not kept: {e}")));
        }
    }
}

/// Where the panel's search is (its id is the `ctl-state` read-out's `data-value`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchState {
    /// Nothing running.
    Idle,
    /// A search is running.
    Running,
    /// The five-cost comparison is running.
    Comparing,
    /// The instrument's trade-off sweep is running.
    Sweeping,
    /// The last search ended at its stopping rule.
    Done,
    /// The last search was cancelled.
    Cancelled,
    /// The last search failed.
    Failed,
}

impl SearchState {
    /// The read-out's word.
    pub fn id(self) -> &'static str {
        match self {
            SearchState::Idle => "idle",
            SearchState::Running => "running",
            SearchState::Comparing => "comparing",
            SearchState::Sweeping => "sweeping",
            SearchState::Done => "done",
            SearchState::Cancelled => "cancelled",
            SearchState::Failed => "failed",
        }
    }

    /// True while a search or comparison runs.
    pub fn busy(self) -> bool {
        matches!(
            self,
            SearchState::Running | SearchState::Comparing | SearchState::Sweeping
        )
    }
}

/// Reacts to the worker's reports.
fn on_worker(live: Live, msg: FromWorker) {
    match msg {
        FromWorker::Progress {
            iteration,
            best_cost,
        } => {
            live.iteration.set(iteration);
            live.best_cost.set(best_cost);
        }
        FromWorker::Done {
            theta,
            cancelled,
            longest_chunk_ms,
        } => {
            set_coeffs(live, &theta);
            live.longest_chunk_ms.set(longest_chunk_ms);
            live.total_ms
                .set(Some(now_ms() - live.started_ms.get_untracked()));
            live.state.set(if cancelled {
                SearchState::Cancelled
            } else {
                SearchState::Done
            });
        }
        FromWorker::Failed(e) => {
            live.error.set(Some(e));
            live.state.set(SearchState::Failed);
        }
        FromWorker::Compared(rows, ms) => {
            live.comparison.set(Some((rows, ms)));
            live.state.set(SearchState::Idle);
        }
        FromWorker::TradedOff(points, ms) => {
            live.tradeoff.set(Some((points, ms)));
            live.state.set(SearchState::Idle);
        }
        // Fits and files are the identification panel's (its own worker).
        FromWorker::Hello
        | FromWorker::Fitted(..)
        | FromWorker::CrossFitted(..)
        | FromWorker::FitFailed(_)
        | FromWorker::ModelsCompared(..)
        | FromWorker::ModelsCancelled { .. }
        | FromWorker::FitProgress(_)
        | FromWorker::CompareProgress(_)
        | FromWorker::Parsed(..)
        | FromWorker::ParseFailed(_)
        | FromWorker::Bench(_)
        | FromWorker::SweepSeen(_)
        | FromWorker::Reproduced(_)
        | FromWorker::RobustFans(..)
        | FromWorker::RobustDrawn(_)
        | FromWorker::Robustness(_)
        | FromWorker::Shaped(_)
        | FromWorker::ProfileParsed(_)
        | FromWorker::Spectra(_) => {}
    }
}

/// The worker lost the running job (it crashed, hung or was stale, and was restarted).
fn on_lost(live: Live, why: Lost) {
    live.error.set(Some(why.message()));
    live.state.set(if why == Lost::Cancelled {
        SearchState::Cancelled
    } else {
        SearchState::Failed
    });
}

/// The worker bridge, spawned on first use; `None` when the browser has no Web Workers.
fn bridge(live: Live) -> bool {
    if live.bridge.with_value(Option::is_none) {
        let client =
            WorkerClient::spawn(move |m| on_worker(live, m), move |why| on_lost(live, why));
        live.bridge.set_value(client);
    }
    let spawned = live
        .bridge
        .with_value(|b| b.as_ref().is_some_and(WorkerClient::usable));
    live.engine.set(if spawned { "worker" } else { "none" });
    spawned
}

/// Evaluate or optimise the loop's controller.
#[component]
pub fn ControlPanel() -> impl IntoView {
    let shared = crate::Shared::from_context();
    let (cost, decoupler) = (shared.cost, shared.decoupler);
    let live = Live {
        state: RwSignal::new(SearchState::Idle),
        iteration: RwSignal::new(0),
        best_cost: RwSignal::new(f64::NAN),
        coeffs: shared.coeffs,
        started_ms: RwSignal::new(0.0),
        total_ms: RwSignal::new(None),
        longest_chunk_ms: RwSignal::new(0.0),
        error: RwSignal::new(None),
        engine: RwSignal::new("worker"),
        comparison: RwSignal::new(None),
        tradeoff: RwSignal::new(None),
        robust: RwSignal::new(false),
        live_retune: RwSignal::new(false),
        bridge: StoredValue::new_local(None),
        shared,
    };
    let canvas = NodeRef::<html::Canvas>::new();
    let (draws, set_draws) = signal(0u32);
    // Start the worker once the page has painted, so the first search does not wait for it
    // to load.
    let ready = crate::after_first_paint();
    Effect::new(move |_| {
        if ready.get() {
            bridge(live);
        }
    });

    // The evaluation of the coefficients shown (recomputed when they or the setup change,
    // not during a search).
    let stats = RwSignal::new(crate::timing::RedrawStats::default());
    let breakdown = RwSignal::new(String::new());
    let export_status = RwSignal::new(None::<String>);
    let shared_loop = crate::SharedLoop::from_context().0;
    let evaluation = Memo::new(move |_| -> Result<Evaluation, String> {
        shared_loop.with(|r| {
            r.as_ref()
                .map(|l| l.evaluation.clone())
                .map_err(Clone::clone)
        })
    });
    let readout = crate::pointer::Readout::new();
    let pointer = readout.pointer();
    let length_unit = shared.length_unit;
    Effect::new(move |_| {
        let Some(c) = canvas.get() else { return };
        let unit = length_unit.get();
        let result = crate::timing::timed("control plot", || {
            shared_loop.with(|r| {
                let Ok(l) = r else { return Ok(()) };
                let ev = &l.evaluation;
                let Some(sim_core::control::tune::Trajectory {
                    t_s: ts, x_m: x, ..
                }) = &l.trajectory
                else {
                    return Ok(());
                };
                {
                    let scaled: Vec<f64> = x.iter().map(|v| v * unit.per_m()).collect();
                    let marks = StepMarks {
                        y_final: Some(ev.steady_state_error_m * unit.per_m()),
                        band: None,
                        settling_time_s: ev.settling_time_s,
                    };
                    Canvas::new(c.clone())
                        .ok_or_else(|| "the browser gave no 2D context".to_string())
                        .and_then(|b| {
                            pointer.keep(draw_time_response(
                                &b.into_drawing_area(),
                                ts,
                                &scaled,
                                &format!("tip X ({})", unit.symbol()),
                                &marks,
                            ))
                        })
                }
            })
        });
        if let Err(e) = result {
            live.error.set(Some(e));
        }
        set_draws.update(|n| *n += 1);
    });

    // The trade-off's curve, drawn when a sweep comes in.
    let trade_canvas = NodeRef::<html::Canvas>::new();
    let trade_pointer = readout.pointer();
    let (trade_draws, set_trade_draws) = signal(0u32);
    Effect::new(move |_| {
        let Some(c) = trade_canvas.get() else { return };
        live.tradeoff.with(|t| {
            let Some((points, _)) = t else { return };
            let limits: Vec<f64> = points.iter().map(|p| p.max_current_a).collect();
            let bands: Vec<Option<f64>> = points.iter().map(|p| p.band_hz).collect();
            let peaks: Vec<f64> = points.iter().map(|p| p.best.peak_current_a).collect();
            let r = Canvas::new(c)
                .ok_or_else(|| "the browser gave no 2D context".to_string())
                .and_then(|b| {
                    trade_pointer.keep(draw_tradeoff(
                        &b.into_drawing_area(),
                        &limits,
                        &bands,
                        &peaks,
                    ))
                });
            if let Err(e) = r {
                live.error.set(Some(e));
            }
            set_trade_draws.update(|n| *n += 1);
        });
    });

    // Live re-tuning: each change of the plant (or of the cost or decoupler) asks the worker
    // for a short search from the current coefficients; a newer request replaces a running
    // one, whose late answer is dropped. Turning it on re-tunes for the plant as it is.
    Effect::new(move |_| {
        let on = live.live_retune.get();
        let (model, cost, decoupler) = (shared.loop_model.get(), cost.get(), decoupler.get());
        if !on
            || matches!(
                live.state.get_untracked(),
                SearchState::Comparing | SearchState::Sweeping
            )
        {
            return;
        }
        if !bridge(live) {
            live.error.set(Some(
                "live re-tuning runs in a Web Worker, which this page could not start".into(),
            ));
            return;
        }
        live.error.set(None);
        live.state.set(SearchState::Running);
        live.started_ms.set(now_ms());
        live.total_ms.set(None);
        let theta = live.coeffs.get_untracked();
        live.bridge.with_value(|b| {
            if let Some(b) = b {
                b.send(ToWorker::Retune {
                    model: Box::new(model),
                    cost,
                    decoupler,
                    theta,
                });
            }
        });
    });
    let optimise = move |_| {
        if live.state.get_untracked().busy() {
            return;
        }
        live.error.set(None);
        let robust = live.robust.get_untracked();
        if bridge(live) {
            live.state.set(SearchState::Running);
            live.longest_chunk_ms.set(0.0);
            live.total_ms.set(None);
            live.started_ms.set(now_ms());
            live.iteration.set(0);
            let (model, cost, decoupler, theta) = (
                Box::new(shared.loop_model.get_untracked()),
                cost.get_untracked(),
                decoupler.get_untracked(),
                live.coeffs.get_untracked(),
            );
            live.bridge.with_value(|b| {
                if let Some(b) = b {
                    b.send(match robust {
                        true => ToWorker::RobustTune {
                            model,
                            cost,
                            decoupler,
                            theta,
                        },
                        false => ToWorker::Tune {
                            model,
                            cost,
                            decoupler,
                            theta,
                        },
                    });
                }
            });
            return;
        }
        live.error.set(Some(
            "searches run in a Web Worker, which this page could not start (reloading the page starts a fresh one; your work is kept)".into(),
        ));
    };
    // A typed value enters the state only if a link could carry it; otherwise the box shows
    // the kept value again and the message says what was refused.
    let set_coeff = move |k: usize, ev: leptos::ev::Event| {
        let text = event_target_value(&ev);
        let refused = match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => shared.apply(Edit::Coeff(k, v)).err(),
            _ => Some(format!("α{} must be a number", k + 1)),
        };
        match refused {
            None => live.error.set(None),
            Some(e) => {
                let kept = live.coeffs.get_untracked()[k];
                if let Some(input) = ev.target().and_then(|t| {
                    wasm_bindgen::JsCast::dyn_into::<web_sys::HtmlInputElement>(t).ok()
                }) {
                    input.set_value(&kept.to_string());
                }
                live.error.set(Some(format!(
                    "“{}” was not taken: {e}. α{} stays {kept}.",
                    text.trim(),
                    k + 1
                )));
            }
        }
    };
    let ev = move || evaluation.get().ok();
    let eval_error = move || evaluation.get().err();
    view! {
        <section class="panel" data-steps="control" aria-labelledby="ctl-title">
            <h2 id="ctl-title">"Control"</h2>
            <p class="explain">
                "The lead-lag C(s) = (s² + α₁s + α₂)/(s² + α₃s + α₄) (eq 4.4) on both axes of the "
                "two-axis loop (figure 5.7: controllers → decoupler → coils → plant of eqs 5.5–5.8, "
                "0.03 N step on X). Optimise by Nelder–Mead on ISE, IAE, ITSE, ITAE (eqs 4.9–4.12, "
                "10 s) or H∞ (eq 4.8), or for the instrument: Bandwidth, the widest band of a reading within ±3 dB "
                "under the current limit and the aperture; unstable candidates are rejected by their poles. The printed "
                "Table 5.6 controllers are unstable in this loop (see the reproduction report)."
            </p>
            <div class="eq" tabindex="0" inner_html=crate::math::LEAD_LAG></div>
            <div class="eq" tabindex="0" inner_html=crate::math::COSTS></div>
            <div class="controls ctl-main">
                <label for="ctl-cost">"Cost"</label>
                {crate::html::picker(
                    "ctl-cost",
                    crate::html::items([CostKind::Iae, CostKind::Ise, CostKind::Itse, CostKind::Itae, CostKind::Hinf, CostKind::Bandwidth], |k| k.id().into(), |k| k.label().into()),
                    Signal::derive(move || cost.get().id().to_string()),
                    Callback::new(move |v: String| {
                        let r = CostKind::parse(&v).map_err(|e| e.to_string()).and_then(|c| shared.apply(Edit::Cost(c)));
                        if let Err(e) = r { live.error.set(Some(e)) }
                    }),
                )}
                <label for="ctl-decoupler">"Decoupler"</label>
                {crate::html::picker(
                    "ctl-decoupler",
                    crate::html::items(
                        [DecouplerChoice::Printed, DecouplerChoice::Simple, DecouplerChoice::None],
                        |d| d.id().into(),
                        |d| crate::workflow::decoupler_label(d).into(),
                    ),
                    Signal::derive(move || decoupler.get().id().to_string()),
                    Callback::new(move |v: String| {
                        let r = DecouplerChoice::parse(&v).map_err(|e| e.to_string()).and_then(|d| shared.apply(Edit::Decoupler(d)));
                        if let Err(e) = r { live.error.set(Some(e)) }
                    }),
                )}
                {(0..4)
                    .map(|k| {
                        view! {
                            <input
                                type="range"
                                data-testid=format!("ctl-slider-a{}", k + 1)
                                aria-label=format!("α{}, logarithmic slider from 10⁻² to 10⁵", k + 1)
                                min="-2"
                                max="5"
                                step="0.01"
                                prop:value=move || live.coeffs.get()[k].abs().max(1e-2).log10().to_string()
                                on:input=move |ev| {
                                    if let Ok(v) = event_target_value(&ev).parse::<f64>() {
                                        // Every on-screen panel that depends on the controller
                                        // (this one, analysis, accelerometer, jig) recomputes
                                        // and redraws in effects queued as microtasks; this
                                        // times the update from the input to the last of them
                                        // (the browser's paint of the frame follows).
                                        let t0 = now_ms();
                                        crate::timing::take_breakdown();
                                        if let Err(e) = shared.apply(Edit::Coeff(k, 10f64.powf(v))) {
                                            live.error.set(Some(e));
                                        }
                                        wasm_bindgen_futures::spawn_local(async move {
                                            crate::timing::after_effects().await;
                                            stats.update(|s| s.push(now_ms() - t0));
                                            breakdown.set(crate::timing::take_breakdown());
                                        });
                                    }
                                }
                            />
                            <label for=format!("ctl-a{}", k + 1)>{format!("α{}", k + 1)}</label>
                            <input
                                id=format!("ctl-a{}", k + 1)
                                data-testid=format!("ctl-a{}", k + 1)
                                type="number"
                                step="any"
                                prop:value=move || live.coeffs.get()[k].to_string()
                                on:change=move |ev| set_coeff(k, ev)
                            />
                        }
                    })
                    .collect_view()}
                <label title="Minimise the cost's 90th percentile over 40 draws of the identified channels from their fit's covariance (a model identified from your data)">
                    <input type="checkbox" data-testid="ctl-robust" prop:checked=move || live.robust.get() on:change=move |ev| live.robust.set(event_target_checked(&ev))/>
                    " robust to your fit"
                </label>
                <label title="Each change of the plant re-tunes the controller from its last optimum in the worker (60 iterations)">
                    <input type="checkbox" data-testid="ctl-live-retune" prop:checked=move || live.live_retune.get() on:change=move |ev| live.live_retune.set(event_target_checked(&ev))/>
                    " re-tune live"
                </label>
                <button data-testid="ctl-run" on:click=optimise disabled=move || live.state.get().busy()>"Optimise"</button>
                <button data-testid="ctl-cancel" on:click=move |_| {
                    if live.state.get_untracked() == SearchState::Running {
                        live.bridge.with_value(|b| {
                            if let Some(b) = b {
                                b.send(ToWorker::Cancel);
                            }
                        });
                    }
                }>"Cancel"</button>
            </div>
            <Show when=move || live.error.get().is_some() || eval_error().is_some()>
                <p class="error" role="alert" data-testid="ctl-error">
                    {move || live.error.get().or(eval_error()).unwrap_or_default()}
                </p>
            </Show>
            <dl class="readouts" inner_html=move || {
                use crate::html::esc;
                let dd = |id: &str, value: String, text: String| {
                    format!("<dd data-testid=\"{id}\" data-value=\"{}\">{}</dd>", esc(&value), esc(&text))
                };
                let e = ev();
                let mut h = String::from("<dt>Search</dt>");
                let state = live.state.get().id();
                h += &dd("ctl-state", state.into(), format!("{state} — iteration {}, best cost {}", live.iteration.get(), sig(live.best_cost.get(), 5)));
                h += "<dt>Runs in</dt>";
                let engine = live.engine.get();
                h += &dd("ctl-engine", engine.into(), if engine == "worker" { "a Web Worker (the page stays free)" } else { "nowhere: the page could not start a Web Worker" }.into());
                h += "<dt>Search time</dt>";
                let total = live.total_ms.get();
                let chunk = live.longest_chunk_ms.get();
                h += &format!(
                    "<dd data-testid=\"ctl-time-ms\" data-value=\"{}\" data-chunk-ms=\"{chunk}\">{}</dd>",
                    total.map(|v| v.to_string()).unwrap_or_default(),
                    total.map(|v| format!("{} ms (longest chunk {} ms)", sig(v, 4), sig(chunk, 3))).unwrap_or_else(|| "—".into())
                );
                h += "<dt>Closed loop</dt>";
                h += &dd("ctl-stable", e.as_ref().map(|e| e.stable.to_string()).unwrap_or_default(), match &e {
                    Some(e) if e.stable => "stable".to_string(),
                    Some(e) => format!("unstable (a pole at Re s = {})", sig(e.poles.iter().map(|p| p.re).fold(f64::MIN, f64::max), 4)),
                    None => "—".into(),
                });
                h += "<dt>Cost</dt>";
                let band_cost = cost.get() == CostKind::Bandwidth;
                h += &dd("ctl-cost-value", e.as_ref().map(|e| e.cost.to_string()).unwrap_or_default(), e.as_ref().map(|e| format!("{}{}", sig(e.cost, 5), match band_cost {
                    true if e.cost <= 0.0 => " (−band in Hz, credited up to a tenth of the sensor's rate)",
                    true => " (infeasible: excess over the limits)",
                    false => "",
                })).unwrap_or_else(|| "—".into()));
                h += "<dt>Instrument band (±3 dB)</dt>";
                let band = e.as_ref().filter(|e| e.stable).map(|e| e.instrument_band_hz);
                h += &dd("ctl-band-hz", band.flatten().map(|b| b.to_string()).unwrap_or_default(), match band {
                    Some(Some(b)) if b > 0.0 => format!("{} Hz", sig(b, 4)),
                    Some(Some(_)) => "none: the DC reading is off by more than 3 dB".into(),
                    Some(None) if band_cost => "above 1 kHz".into(),
                    _ => "— (computed for the Bandwidth cost)".into(),
                });
                h += "<dt>Settling time (2%)</dt>";
                let ts = e.as_ref().and_then(|e| e.settling_time_s);
                h += &dd("ctl-settling-s", ts.map(|v| v.to_string()).unwrap_or_default(), ts.map(|v| format!("{} s", sig(v, 4))).unwrap_or_else(|| "not within 10 s".into()));
                let stable = e.as_ref().filter(|e| e.stable);
                h += "<dt>Peak deflection</dt>";
                h += &format!("<dd data-testid=\"ctl-peak-mm\">{}</dd>", stable.map(|e| format!("{} mm{}", sig(e.peak_deflection_m * 1e3, 4), if e.leaves_aperture { " (leaves the aperture)" } else { "" })).unwrap_or_else(|| "—".into()));
                h += "<dt>Peak coil current</dt>";
                h + &format!("<dd>{}</dd>", stable.map(|e| format!("{} A", sig(e.peak_current_a, 4))).unwrap_or_else(|| "—".into()))
            }></dl>
            <p class="timing" data-testid="ctl-redraw-timing"
                data-p95-ms=move || stats.get().p95().map(|v| v.to_string()).unwrap_or_default()
                data-count=move || stats.get().count().to_string()
                data-last-ms=move || stats.get().last().map(|v| v.to_string()).unwrap_or_default()
                data-breakdown=move || breakdown.get()>
                {move || match stats.get().p95() {
                    Some(p) => format!("Slider: input to every on-screen plot re-simulated and redrawn, p95 {p:.1} ms over {} moves (then the browser paints)", stats.get().count()),
                    None => "Move an α slider: the loop is re-simulated and redrawn live.".into(),
                }}
            </p>
            <div class="controls">
                <button data-testid="ctl-compare" disabled=move || live.state.get().busy() on:click=move |_| {
                    live.error.set(None);
                    live.state.set(SearchState::Comparing);
                    let (d, th) = (decoupler.get_untracked(), live.coeffs.get_untracked());
                    let model = shared.loop_model.get_untracked();
                    if bridge(live) {
                        live.bridge.with_value(|b| {
                            if let Some(b) = b {
                                b.send(ToWorker::Compare { model: Box::new(model), decoupler: d, theta: th });
                            }
                        });
                    } else {
                        let t0 = now_ms();
                        let out = match crate::lab::compare(&model, d, &th) {
                            Ok(rows) => FromWorker::Compared(rows, now_ms() - t0),
                            Err(e) => FromWorker::Failed(e),
                        };
                        on_worker(live, out);
                    }
                }>"Compare the five costs (Table 5.6)"</button>
                <span role="status">{move || match (live.state.get(), live.comparison.get()) {
                    (SearchState::Comparing, _) => "tuning all five in the worker…".to_string(),
                    (SearchState::Sweeping, _) => "tuning the band under each current limit in the worker…".to_string(),
                    (_, Some((_, ms))) => format!("five searches in {} ms", sig(ms, 3)),
                    _ => String::new(),
                }}</span>
            </div>
            <Show when=move || live.comparison.get().is_some()>
                <table class="repro" data-testid="ctl-compare-table">
                    <thead><tr>
                        <th>"cost"</th><th>"printed α₁…α₄ (Table 5.6)"</th><th>"printed settling"</th><th>"printed, in this loop"</th>
                        <th>"ours α₁…α₄"</th><th>"our cost"</th><th>"our settling"</th>
                    </tr></thead>
                    <tbody>
                        {move || live.comparison.get().map(|(rows, _)| rows.into_iter().map(|r| {
                            let name = r.cost.id();
                            let coeffs = |e: &Evaluation| e.theta.iter().map(|v| sig(*v, 4)).collect::<Vec<_>>().join(", ");
                            let settle = |e: &Evaluation| if !e.stable { "unstable".to_string() } else {
                                e.settling_time_s.map(|t| format!("{} s", sig(t, 3))).unwrap_or_else(|| "> 10 s".into())
                            };
                            view! {
                                <tr data-testid=format!("ctl-compare-{name}")>
                                    <td>{r.cost.label()}</td>
                                    <td class="num">{coeffs(&r.printed)}</td>
                                    <td class="num">{format!("{} s", sig(r.printed_settling_time_s, 3))}</td>
                                    <td class="num">{settle(&r.printed)}</td>
                                    <td class="num">{coeffs(&r.tuned)}</td>
                                    <td class="num" data-value=r.tuned.cost.to_string()>{sig(r.tuned.cost, 5)}</td>
                                    <td class="num">{settle(&r.tuned)}</td>
                                </tr>
                            }
                        }).collect_view())}
                    </tbody>
                </table>
            </Show>
            <div class="controls">
                <button data-testid="ctl-tradeoff" disabled=move || live.state.get().busy() on:click=move |_| {
                    live.error.set(None);
                    let (d, th) = (decoupler.get_untracked(), live.coeffs.get_untracked());
                    let model = shared.loop_model.get_untracked();
                    // Five searches take seconds: only off the page.
                    if !bridge(live) {
                        live.error.set(Some("the trade-off runs in a Web Worker, which this page could not start".into()));
                        return;
                    }
                    live.state.set(SearchState::Sweeping);
                    live.bridge.with_value(|b| if let Some(b) = b {
                        b.send(ToWorker::Tradeoff { model: Box::new(model), decoupler: d, theta: th });
                    });
                }>"Instrument trade-off: band vs coil current"</button>
                <span role="status">{move || live.tradeoff.get().map(|(p, ms)| format!("{} limits in {} ms", p.len(), sig(ms, 3)))}</span>
            </div>
            <table class="repro" data-testid="ctl-tradeoff-table"
                on:click=move |ev| {
                    use wasm_bindgen::JsCast;
                    let k = ev.target().and_then(|t| t.dyn_into::<web_sys::Element>().ok()).and_then(|el| el.get_attribute("data-use")).and_then(|k| k.parse::<usize>().ok());
                    let theta = k.and_then(|k| live.tradeoff.with_untracked(|t| t.as_ref().and_then(|(p, _)| p.get(k).map(|p| p.best.theta.clone()))));
                    if let Some(theta) = theta { set_coeffs(live, &theta) }
                }
                inner_html=move || live.tradeoff.get().map(|(points, _)| {
                    let mut h = String::from("<caption>The widest band over which the X reading stays within ±3 dB, tuned (cost “Bandwidth”) under each drivers' current limit, from the current controller</caption><tr><th>limit</th><th>band</th><th>peak coil current</th><th>peak tip</th><th>α₁…α₄</th><th></th></tr>");
                    for (k, p) in points.iter().enumerate() {
                        let e = &p.best;
                        h += &format!(
                            "<tr data-testid=\"ctl-tradeoff-{k}\" data-theta=\"{}\"><td class=\"num\" data-value=\"{}\">{} A</td><td class=\"num\" data-value=\"{}\">{}</td><td class=\"num\" data-value=\"{}\">{} A</td><td class=\"num\">{} mm</td><td class=\"num\">{}</td><td><button data-use=\"{k}\">use</button></td></tr>",
                            e.theta.iter().map(f64::to_string).collect::<Vec<_>>().join(","),
                            p.max_current_a, sig(p.max_current_a, 3),
                            p.band_hz.map(|b| b.to_string()).unwrap_or_default(), p.band_hz.map(|b| format!("{} Hz", sig(b, 4))).unwrap_or_else(|| "infeasible".into()),
                            e.peak_current_a, sig(e.peak_current_a, 4),
                            sig(e.peak_deflection_m * 1e3, 3),
                            e.theta.iter().map(|v| sig(*v, 4)).collect::<Vec<_>>().join(", "),
                        );
                    }
                    h
                }).unwrap_or_default()></table>
            <div class="plots" hidden=move || live.tradeoff.with(Option::is_none)>
                {trade_pointer.canvas(trade_canvas, "ctl-tradeoff-plot", (520, 300), "The instrument's trade-off: band against the drivers' current limit and the peak coil current", trade_draws)}
            </div>
            <div class="controls exports">
                <button data-testid="ctl-export-json" on:click=move |_| {
                    let doc = ev().map(|e| serde_json::json!({
                        "structure": "lead-lag (eq 4.4): C(s) = (s² + α₁s + α₂)/(s² + α₃s + α₄)",
                        "coefficients": e.theta,
                        "cost_function": cost.get_untracked().id(),
                        "decoupler": decoupler.get_untracked().id(),
                        "model": shared.loop_model.get_untracked(),
                        "evaluation": e,
                    }));
                    let res = doc.and_then(|d| serde_json::to_string_pretty(&d).ok())
                        .ok_or_else(|| "no evaluation to export".to_string())
                        .and_then(|j| crate::export::download_text("foa-controller.json", "application/json", &j));
                    export_status.set(Some(res.map(|_| "controller exported as foa-controller.json".to_string()).unwrap_or_else(|e| e)));
                }>"Controller (JSON)"</button>
                <button data-testid="ctl-export-csv" on:click=move |_| {
                    let res = shared_loop
                        .with_untracked(|r| match r {
                            Ok(l) => l.trajectory.as_ref().map(|tr| {
                                let (ix, iy) = &tr.control_current_a;
                                if ix.len() == tr.t_s.len() {
                                    crate::export::columns_csv(&["time_s", "x_m", "y_m", "control_current_x_a", "control_current_y_a"], &[&tr.t_s, &tr.x_m, &tr.y_m, ix, iy])
                                } else {
                                    crate::export::columns_csv(&["time_s", "x_m", "y_m"], &[&tr.t_s, &tr.x_m, &tr.y_m])
                                }
                            }).ok_or_else(|| "the loop is unstable: no response to export".to_string()),
                            Err(e) => Err(e.clone()),
                        })
                        .and_then(|csv| crate::export::download_text("foa-response.csv", "text/csv", &csv));
                    export_status.set(Some(res.map(|_| "response exported as foa-response.csv".to_string()).unwrap_or_else(|e| e)));
                }>"Response (CSV)"</button>
                <button data-testid="ctl-export-png" on:click=move |_| {
                    let Some(c) = canvas.get_untracked() else { return };
                    let res = crate::export::download_canvas_png(&c, "foa-response.png");
                    export_status.set(Some(res.map(|_| "plot exported as foa-response.png".to_string()).unwrap_or_else(|e| e)));
                }>"Plot (PNG)"</button>
                <span data-testid="ctl-export-status" role="status">{move || export_status.get().unwrap_or_default()}</span>
            </div>
            <div class="plots">
                {pointer.canvas(canvas, "ctl-plot", (560, 360), "Closed-loop response of X to the disturbance", draws)}
            </div>
            {readout.view("ctl-pointer")}
        </section>
    }
}
