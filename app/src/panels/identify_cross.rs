//! The identification panel's 2×2 part (section 4.2): an X-step and a Y-step experiment,
//! the four channels G_XX, G_XY, G_YX, G_YY fitted in the worker, each shown measured against
//! fitted with its residuals and intervals, the G(0), RGA and eq 2.10 decoupler they make,
//! and "Use as the plant" for all four.

use super::decouple::{analyse as decouple_view, matrix_view, DecoupleForm};
use super::identify::{fetch_text, picked_file, read_file, UseRecord};
use crate::format::sig;
use crate::lab::{CompareProgress, FitMethod, LoadedFile, MODELS};
use crate::plots::draw_fit;
use crate::worker::{FromWorker, ToWorker};
use crate::worker_client::{Lost, WorkerClient};
use leptos::html;
use leptos::prelude::*;
use plotters::prelude::IntoDrawingArea;
use plotters_canvas::CanvasBackend;
use sim_core::control::decouple::StaticForm;
use sim_core::identify::data::{Experiment, InputKind};
use sim_core::identify::fit::{FitReport, CROSS_CHANNELS};
use sim_core::identify::models::ModelKind;
use std::collections::VecDeque;

/// The sample pair shipped in `public/data/`: an X step and a Y step of the virtual jig.
const SAMPLE_PAIR: (&str, &str) = ("x-step-0.2A.csv", "y-step-0.2A.csv");

/// The four fits with the experiments they came from (the plots need their time axes).
#[derive(Clone, PartialEq)]
struct CrossResult {
    fits: [FitReport; 4],
    x: Experiment,
    y: Experiment,
    method: FitMethod,
    elapsed_ms: f64,
}

impl CrossResult {
    /// The input kinds of the X and the Y experiment.
    fn inputs(&self) -> (InputKind, InputKind) {
        let kind = |i: &Option<(InputKind, Vec<f64>)>| i.as_ref().map_or(InputKind::Step, |i| i.0);
        (kind(&self.x.input_x), kind(&self.y.input_y))
    }
}

fn loaded_line(e: &Option<Experiment>, axis: &str) -> String {
    match e {
        Some(e) => format!(
            "{axis} experiment: “{}”, {} samples every {} s.",
            e.name,
            e.len(),
            e.uniform_dt_s().map_or("—".into(), |d| sig(d, 4))
        ),
        None => format!("{axis} experiment: none loaded."),
    }
}

/// Load two experiments, fit the 2×2 plant, inspect it, use it.
#[component]
pub fn CrossFitSection(record: UseRecord) -> impl IntoView {
    let shared = crate::Shared::from_context();
    let x_exp = RwSignal::new(None::<Experiment>);
    let y_exp = RwSignal::new(None::<Experiment>);
    let notes = RwSignal::new(Vec::<String>::new());
    // Which slot each file read in the worker fills, in the order they were sent.
    let pending = StoredValue::new(VecDeque::<bool>::new());
    let model = RwSignal::new(ModelKind::SecondOrder);
    let method = RwSignal::new(FitMethod::Lm);
    let result = RwSignal::new(None::<CrossResult>);
    let busy = RwSignal::new(false);
    let progress = RwSignal::new(None::<CompareProgress>);
    let error = RwSignal::new(None::<String>);
    let started_with = StoredValue::new(None::<(Experiment, Experiment, FitMethod)>);
    let on_result = move |msg: FromWorker| match msg {
        FromWorker::CompareProgress(p) => progress.set(Some(p)),
        FromWorker::FitProgress(_) => {}
        FromWorker::Parsed(f, _) => {
            let LoadedFile {
                experiment,
                notes: n,
            } = *f;
            let to_x = pending
                .try_update_value(|q| q.pop_front())
                .flatten()
                .unwrap_or(true);
            let axis = if to_x { "X" } else { "Y" };
            notes.update(|all| {
                all.retain(|l| !l.starts_with(axis));
                all.extend(n.into_iter().map(|l| format!("{axis}: {l}")));
            });
            if to_x {
                x_exp.set(Some(experiment))
            } else {
                y_exp.set(Some(experiment))
            }
            error.set(None);
        }
        FromWorker::CrossFitted(fits, ms) => {
            busy.set(false);
            if let Some((x, y, method)) = started_with.get_value() {
                result.set(Some(CrossResult {
                    fits: *fits,
                    x,
                    y,
                    method,
                    elapsed_ms: ms,
                }));
                error.set(None);
            }
        }
        FromWorker::ParseFailed(e) | FromWorker::FitFailed(e) | FromWorker::Failed(e) => {
            pending.update_value(|q| {
                q.pop_front();
            });
            busy.set(false);
            error.set(Some(e));
        }
        _ => {}
    };
    let on_lost = move |why: Lost| {
        pending.update_value(VecDeque::clear);
        busy.set(false);
        error.set(Some(why.message()));
    };
    let worker = StoredValue::new_local(None::<WorkerClient>);
    let send = move |msg: ToWorker| -> bool {
        if worker.with_value(Option::is_none) {
            worker.set_value(WorkerClient::spawn(on_result, on_lost));
        }
        worker.with_value(|w| match w {
            Some(w) if w.usable() => {
                w.send(msg);
                true
            }
            _ => {
                error.set(Some("This browser runs no Web Workers; the 2×2 fit needs one, so that the page never freezes.".into()));
                false
            }
        })
    };
    let load_text = move |to_x: bool, text: String, name: String| {
        pending.update_value(|q| q.push_back(to_x));
        if !send(ToWorker::Parse { text, name }) {
            pending.update_value(VecDeque::clear);
        }
    };
    let on_file = move |to_x: bool| {
        move |ev: leptos::ev::Event| {
            if let Some(file) = picked_file(&ev) {
                let name = file.name();
                leptos::task::spawn_local(async move {
                    match read_file(file).await {
                        Ok(text) => load_text(to_x, text, name),
                        Err(e) => error.set(Some(e)),
                    }
                });
            }
        }
    };
    let load_samples = move |_| {
        leptos::task::spawn_local(async move {
            for (to_x, f) in [(true, SAMPLE_PAIR.0), (false, SAMPLE_PAIR.1)] {
                match fetch_text(&format!("public/data/{f}")).await {
                    Ok(text) => load_text(to_x, text, f.to_string()),
                    Err(e) => error.set(Some(e)),
                }
            }
        });
    };
    let run = move |_| {
        let (Some(x), Some(y)) = (x_exp.get_untracked(), y_exp.get_untracked()) else {
            error.set(Some("load an X-step and a Y-step experiment first".into()));
            return;
        };
        // The same checks the worker makes, at once: which experiment and why.
        if let Err(e) = sim_core::identify::fit::check_cross_pair(&x, &y) {
            error.set(Some(e.to_string()));
            return;
        }
        error.set(None);
        progress.set(None);
        started_with.set_value(Some((x.clone(), y.clone(), method.get_untracked())));
        busy.set(true);
        if !send(ToWorker::FitCross {
            x_step: Box::new(x),
            y_step: Box::new(y),
            model: model.get_untracked(),
            method: method.get_untracked(),
        }) {
            busy.set(false);
        }
    };
    // The plant the four fits make (the rest of the current model kept), and its coupling.
    let candidate = Memo::new(move |_| {
        let r = result.get()?;
        let base = shared.loop_model.get();
        Some(
            base.with_cross_fit(&r.fits, r.inputs(), r.method.estimator())
                .map_err(|e| e.to_string()),
        )
    });
    let coupling = Memo::new(move |_| {
        candidate.with(|c| match c {
            Some(Ok(m)) => decouple_view(m, DecoupleForm::Computed(StaticForm::Simple)).ok(),
            _ => None,
        })
    });
    let use_fit = move |_| {
        let Some(Ok(next)) = candidate.get_untracked() else {
            return;
        };
        let names = result
            .with_untracked(|r| r.as_ref().map(|r| format!("{} + {}", r.x.name, r.y.name)))
            .unwrap_or_default();
        record.adopt_from(
            "cross",
            next,
            format!("The plant's four channels are now the 2×2 fit to {names}; every loop panel uses it."),
        );
    };
    let canvases: [NodeRef<html::Canvas>; 4] = std::array::from_fn(|_| NodeRef::new());
    let (draws, set_draws) = signal(0u32);
    Effect::new(move |_| {
        let unit = shared.length_unit.get();
        let Some(r) = result.get() else { return };
        for (k, ((name, from_x, _), f)) in CROSS_CHANNELS.iter().zip(&r.fits).enumerate() {
            let Some(c) = canvases[k].get() else { continue };
            let t = if *from_x { &r.x.t_s } else { &r.y.t_s };
            let measured: Vec<f64> = f
                .fitted
                .iter()
                .zip(&f.residuals)
                .map(|(a, b)| a + b)
                .collect();
            let caption = format!(
                "{name} from {}: {} % fit",
                f.experiment,
                sig(f.fit_percent, 4)
            );
            let drawn = CanvasBackend::with_canvas_object(c)
                .ok_or_else(|| "the browser gave no 2D context for a 2×2 fit canvas".to_string())
                .and_then(|b| {
                    draw_fit(
                        &b.into_drawing_area(),
                        t,
                        &measured,
                        &f.fitted,
                        &caption,
                        unit,
                    )
                });
            if let Err(e) = drawn {
                error.set(Some(e));
            }
        }
        set_draws.update(|n| *n += 1);
    });
    let channel_rows = move || {
        result.get().map(|r| {
            CROSS_CHANNELS
                .iter()
                .zip(r.fits)
                .map(|((name, ..), f)| {
                    let cell = |key: &str, scale: f64| {
                        let p = f.params.iter().find(|p| p.name == key);
                        let value = p.map(|p| p.value * scale);
                        let ci = p.and_then(|p| p.ci95).map(|(a, b)| format!(" [{}, {}]", sig(a * scale, 4), sig(b * scale, 4)));
                        view! {
                            <td class="num" data-value=value.map(|v| v.to_string()).unwrap_or_default()>
                                {value.map(|v| sig(v, 5)).unwrap_or_else(|| "—".into())}{ci.unwrap_or_default()}
                            </td>
                        }
                    };
                    view! {
                        <tr data-testid=format!("cross-fit-{}", name.replace('_', "").to_ascii_lowercase())
                            data-fit=f.fit_percent.to_string() data-converged=f.converged.to_string()>
                            <td>{*name}</td>
                            <td>{f.experiment.clone()}</td>
                            <td class="num">{format!("{} %", sig(f.fit_percent, 4))}</td>
                            <td class="num">{f.natural_freq_hz.map(|v| format!("{} Hz", sig(v, 5))).unwrap_or_else(|| "—".into())}</td>
                            <td class="num">{f.damping_ratio.map(|v| sig(v, 4)).unwrap_or_else(|| "—".into())}</td>
                            {cell("gain_m_s2_per_unit", 1e3)}
                            {cell("damping_coeff_per_s", 1.0)}
                            {cell("omega_sq_rad2_s2", 1.0)}
                        </tr>
                    }
                })
                .collect_view()
        })
    };
    view! {
        <div class="subpanel" data-testid="cross">
            <h3 id="cross-title">"2×2 plant from an X step and a Y step (section 4.2)"</h3>
            <p class="explain">
                "The X experiment gives G_XX and G_YX, the Y experiment G_XY and G_YY (G_XY from input Y "
                "to output X, as in eq 2.10). Both must record both axes at one rate."
            </p>
            <div class="controls">
                <label for="cross-x-file">"X-step CSV"</label>
                <input id="cross-x-file" data-testid="cross-x-file" type="file" accept=".csv,text/csv" on:change=on_file(true) />
                <label for="cross-y-file">"Y-step CSV"</label>
                <input id="cross-y-file" data-testid="cross-y-file" type="file" accept=".csv,text/csv" on:change=on_file(false) />
                <button data-testid="cross-samples" on:click=load_samples>"Load the sample pair"</button>
                <label for="cross-model">"Model"</label>
                <select id="cross-model" data-testid="cross-model" on:change=move |ev| {
                    if let Ok(m) = ModelKind::parse(&event_target_value(&ev)) { model.set(m) }
                }>
                    {MODELS.iter().filter(|(m, _)| *m != ModelKind::FreeDecay)
                        .map(|(m, label)| view! { <option value=m.label()>{*label}</option> })
                        .collect_view()}
                </select>
                <label for="cross-method">"Estimator"</label>
                <select id="cross-method" data-testid="cross-method" on:change=move |ev| {
                    if let Some(m) = FitMethod::parse(&event_target_value(&ev)) { method.set(m) }
                }>
                    {[FitMethod::Lm, FitMethod::Nm].iter()
                        .map(|m| view! { <option value=m.id()>{m.label()}</option> })
                        .collect_view()}
                </select>
                <button data-testid="cross-run" on:click=run
                    disabled=move || busy.get() || x_exp.with(Option::is_none) || y_exp.with(Option::is_none)>"Identify 2×2"</button>
                <button data-testid="cross-cancel" disabled=move || !busy.get() on:click=move |_| {
                    worker.with_value(|w| if let Some(w) = w { w.cancel_hard() });
                }>"Cancel"</button>
                <span data-testid="cross-state" data-value=move || if busy.get() { "fitting" } else { "idle" } role="status">
                    {move || busy.get().then(|| match progress.get() {
                        Some(p) => format!("fitting in the worker… {} of 4 channels done", p.done),
                        None => "fitting in the worker…".to_string(),
                    })}
                </span>
            </div>
            <p class="explain" data-testid="cross-loaded-x">{move || loaded_line(&x_exp.get(), "X")}</p>
            <p class="explain" data-testid="cross-loaded-y">{move || loaded_line(&y_exp.get(), "Y")}</p>
            <Show when=move || !notes.with(Vec::is_empty)>
                <ul class="notes" data-testid="cross-notes">{move || notes.get().into_iter().map(|n| view! { <li>{n}</li> }).collect_view()}</ul>
            </Show>
            <Show when=move || error.with(Option::is_some)>
                <p class="error" role="alert" data-testid="cross-error">{move || error.get().unwrap_or_default()}</p>
            </Show>
            <Show when=move || result.with(Option::is_some)>
                <table class="repro" data-testid="cross-fits">
                    <caption>{move || result.get().map(|r| format!("{} fits of {} in {} ms; 95% intervals in brackets", r.fits[0].model, r.method.label(), sig(r.elapsed_ms, 3)))}</caption>
                    <thead><tr><th>"channel"</th><th>"experiment"</th><th>"fit"</th><th>"fₙ"</th><th>"ζ"</th><th>"k (mm·s⁻²/A)"</th><th>"c (s⁻¹)"</th><th>"ωn² (s⁻²)"</th></tr></thead>
                    <tbody>{channel_rows}</tbody>
                </table>
                <div class="plots" data-testid="cross-plots" data-draws=move || draws.get().to_string()>
                    {CROSS_CHANNELS.iter().zip(canvases).map(|((name, ..), c)| view! {
                        <canvas node_ref=c data-testid=format!("cross-plot-{}", name.replace('_', "").to_ascii_lowercase())
                            width="380" height="300" aria-label=format!("{name}: measured and fitted, with residuals")></canvas>
                    }).collect_view()}
                </div>
                <div class="matrices">
                    <figure><figcaption>"G(0) of the fits, mm/A"</figcaption>{matrix_view("cross-g0", move || coupling.get().map(|v| v.dc_gain))}</figure>
                    <figure><figcaption>"Relative gain array"</figcaption>{matrix_view("cross-rga", move || coupling.get().map(|v| v.rga))}</figure>
                    <figure><figcaption>"Decoupler D (eq 2.10)"</figcaption>{matrix_view("cross-d", move || coupling.get().map(|v| v.decoupler))}</figure>
                </div>
                <div class="controls">
                    <button data-testid="cross-use" disabled=move || !matches!(candidate.get(), Some(Ok(_))) on:click=use_fit>"Use as the plant (all four channels)"</button>
                    <button data-testid="cross-undo" disabled=move || !record.can_undo() on:click=move |_| record.undo_last("cross")>"Undo"</button>
                    {move || match candidate.get() {
                        Some(Err(e)) => Some(view! { <span class="error" data-testid="cross-use-refused">{format!("Not usable as the plant: {e}")}</span> }),
                        _ => None,
                    }}
                </div>
            </Show>
            {record.status_view("cross")}
        </div>
    }
}
