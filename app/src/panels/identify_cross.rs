//! The identification panel's 2×2 part (section 4.2): an X-step and a Y-step experiment,
//! the four channels G_XX, G_XY, G_YX, G_YY fitted in the worker, each shown measured against
//! fitted with its residuals and intervals, the G(0), RGA and eq 2.10 decoupler they make,
//! and "Use as the plant" for all four.

use super::decouple::{analyse as decouple_view, DecoupleForm};
use super::identify_common::{fetch_text, picked_file, read_file, UseRecord};
use crate::format::sig;
use crate::html::{esc, matrix, num_cell};
use crate::lab::{CompareProgress, FitMethod, LoadedFile, MODELS};
use crate::plots::draw_fit;
use crate::plots::Canvas;
use crate::worker::{FromWorker, ToWorker};
use crate::worker_client::{Lost, WorkerClient};
use leptos::html;
use leptos::prelude::*;
use plotters::prelude::IntoDrawingArea;
use sim_core::control::decouple::StaticForm;
use sim_core::identify::data::{Experiment, InputKind};
use sim_core::identify::fit::{FitReport, CROSS_CHANNELS};
use sim_core::identify::models::ModelKind;
use sim_core::jig::JigModel;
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

fn loaded_line(e: &Option<Experiment>, file: &str, axis: &str) -> String {
    match e {
        Some(e) => format!(
            "{axis} experiment: {file} (“{}”), {} samples every {} s.",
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
    // The files waiting to be read, (to X, name, text); the front one is in the worker, which
    // answers one job at a time (a second send would drop the first's answer).
    let pending = StoredValue::new(VecDeque::<(bool, String, String)>::new());
    let worker = StoredValue::new_local(None::<WorkerClient>);
    let send_front = move || {
        if let Some((name, text)) =
            pending.with_value(|q| q.front().map(|(_, n, t)| (n.clone(), t.clone())))
        {
            worker.with_value(|w| {
                if let Some(w) = w {
                    w.send(ToWorker::Parse { text, name })
                }
            });
        }
    };
    // The file names of the X and the Y experiment.
    let files = RwSignal::new([String::new(), String::new()]);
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
            let (to_x, file, _) = pending
                .try_update_value(|q| q.pop_front())
                .flatten()
                .unwrap_or((true, String::new(), String::new()));
            send_front();
            files.update(|f| f[usize::from(!to_x)] = file);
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
        FromWorker::ParseFailed(e) => {
            pending.update_value(|q| {
                q.pop_front();
            });
            send_front();
            error.set(Some(e));
        }
        FromWorker::FitFailed(e) | FromWorker::Failed(e) => {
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
        // A file read replaces a running fit (its answer would be dropped).
        busy.set(false);
        pending.update_value(|q| q.push_back((to_x, name, text)));
        if pending.with_value(VecDeque::len) == 1 {
            let first = pending.with_value(|q| q.front().map(|(_, n, t)| (n.clone(), t.clone())));
            if let Some((name, text)) = first {
                if !send(ToWorker::Parse { text, name }) {
                    pending.update_value(VecDeque::clear);
                }
            }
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
    // Plain closures, not memos: they are cheap, and a memo of a new type costs the page
    // kilobytes of reactive code.
    let candidate = move || -> Option<Result<JigModel, String>> {
        let r = result.get()?;
        Some(
            shared
                .loop_model
                .get()
                .with_cross_fit(&r.fits, r.inputs(), r.method.estimator())
                .map_err(|e| e.to_string()),
        )
    };
    let use_fit = move |_| {
        let Some(Ok(next)) = untrack(candidate) else {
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
    let canvas = NodeRef::<html::Canvas>::new();
    let (draws, set_draws) = signal(0u32);
    // The four fits on one canvas, a 2×2 grid in the matrix's order.
    Effect::new(move |_| {
        let unit = shared.length_unit.get();
        let (Some(r), Some(c)) = (result.get(), canvas.get()) else {
            return;
        };
        let drawn = Canvas::new(c)
            .ok_or_else(|| "the browser gave no 2D context for the 2×2 fit canvas".to_string())
            .and_then(|b| {
                let root = b.into_drawing_area();
                let cells = root.split_evenly((2, 2));
                // Grid order G_XX, G_XY / G_YX, G_YY is CROSS_CHANNELS's order.
                for (((name, from_x, _), f), area) in CROSS_CHANNELS.iter().zip(&r.fits).zip(&cells)
                {
                    let t = if *from_x { &r.x.t_s } else { &r.y.t_s };
                    let measured: Vec<f64> = f
                        .fitted
                        .iter()
                        .zip(&f.residuals)
                        .map(|(a, b)| a + b)
                        .collect();
                    let caption = format!("{name}: {} % fit", sig(f.fit_percent, 4));
                    draw_fit(area, t, &measured, &f.fitted, &caption, unit)?;
                }
                Ok(())
            });
        if let Err(e) = drawn {
            error.set(Some(e));
        }
        set_draws.update(|n| *n += 1);
    });
    // Everything read-only is one HTML text (numbers and escaped names): a table of views per
    // cell would cost the page tens of kilobytes of generated rendering code.
    let body = move || {
        let mut h = String::new();
        let [fx, fy] = files.get();
        for (e, file, axis) in [(x_exp.get(), fx, "x"), (y_exp.get(), fy, "y")] {
            h += &format!(
                "<p class=\"explain\" data-testid=\"cross-loaded-{axis}\">{}</p>",
                esc(&loaded_line(&e, &file, &axis.to_ascii_uppercase()))
            );
        }
        let state = if busy.get() {
            match progress.get() {
                Some(p) => format!("fitting in the worker… {} of 4 channels done", p.done),
                None => "fitting in the worker…".into(),
            }
        } else {
            String::new()
        };
        h += &format!(
            "<p role=\"status\" data-testid=\"cross-state\" data-value=\"{}\">{state}</p>",
            if busy.get() { "fitting" } else { "idle" }
        );
        let n = notes.get();
        if !n.is_empty() {
            h += "<ul class=\"notes\" data-testid=\"cross-notes\">";
            for l in n {
                h += &format!("<li>{}</li>", esc(&l));
            }
            h += "</ul>";
        }
        if let Some(e) = error.get() {
            h += &format!(
                "<p class=\"error\" role=\"alert\" data-testid=\"cross-error\">{}</p>",
                esc(&e)
            );
        }
        if let Some(r) = result.get() {
            h += &fits_table(&r);
            let model = candidate();
            let coupling = match &model {
                Some(Ok(m)) => decouple_view(m, DecoupleForm::Computed(StaticForm::Simple)).ok(),
                _ => None,
            };
            if let Some(v) = coupling {
                h += "<div class=\"matrices\">";
                for (id, caption, m) in [
                    ("cross-g0", "G(0) of the fits, mm/A", v.dc_gain),
                    ("cross-rga", "Relative gain array", v.rga),
                    ("cross-d", "Decoupler D (eq 2.10)", v.decoupler),
                ] {
                    h += &matrix(id, caption, Some(&m));
                }
                h += "</div>";
            }
            if let Some(Err(e)) = model {
                h += &format!(
                    "<p class=\"error\" data-testid=\"cross-use-refused\">Not usable as the plant: {}</p>",
                    esc(&e)
                );
            }
        }
        h
    };
    view! {
            <section class="subpanel" data-testid="cross" aria-labelledby="cross-title">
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
    {crate::html::picker(
                        "cross-model",
                        MODELS.iter().filter(|(m, _)| *m != ModelKind::FreeDecay).map(|(m, label)| (m.label(), label.to_string())).collect(),
                        Signal::derive(move || model.get().label()),
                        Callback::new(move |v: String| if let Ok(m) = ModelKind::parse(&v) { model.set(m) }),
                    )}
                    <label for="cross-method">"Estimator"</label>
    {crate::html::picker(
                        "cross-method",
                        crate::html::items([FitMethod::Lm, FitMethod::Nm], |m| m.id().into(), |m| m.label().into()),
                        Signal::derive(move || method.get().id().to_string()),
                        Callback::new(move |v: String| if let Some(m) = FitMethod::parse(&v) { method.set(m) }),
                    )}
                    <button data-testid="cross-run" on:click=run
                        disabled=move || busy.get() || x_exp.with(Option::is_none) || y_exp.with(Option::is_none)>"Identify 2×2"</button>
                    <button data-testid="cross-cancel" disabled=move || !busy.get() on:click=move |_| {
                        worker.with_value(|w| if let Some(w) = w { w.cancel_hard() });
                    }>"Cancel"</button>
                </div>
                <div inner_html=body></div>
                <canvas node_ref=canvas data-testid="cross-plot" data-draws=move || draws.get().to_string()
                    hidden=move || result.with(Option::is_none)
                    width="960" height="760" aria-label="The four channels: measured and fitted, with residuals"></canvas>
                <div class="controls">
                    <button data-testid="cross-use" disabled=move || !matches!(candidate(), Some(Ok(_))) on:click=use_fit>"Use as the plant (all four channels)"</button>
                    <button data-testid="cross-undo" disabled=move || !record.can_undo() on:click=move |_| record.undo_last("cross")>"Undo"</button>
                </div>
                {record.status_view("cross")}
            </section>
        }
}

/// The four fits: channel, experiment, fit, fₙ, ζ, and k, c, ωn² with their 95 % intervals
/// (row `cross-fit-gxx` …; the parameters' cells carry `data-value`).
fn fits_table(r: &CrossResult) -> String {
    let mut h = format!(
        "<table class=\"repro\" data-testid=\"cross-fits\"><caption>{} fits by {} in {} ms; 95% intervals in brackets</caption>\
         <thead><tr><th>channel</th><th>experiment</th><th>fit</th><th>fₙ</th><th>ζ</th><th>k (mm·s⁻²/A)</th><th>c (s⁻¹)</th><th>ωn² (s⁻²)</th></tr></thead><tbody>",
        r.fits[0].model,
        esc(r.method.label()),
        sig(r.elapsed_ms, 3)
    );
    for ((name, ..), f) in CROSS_CHANNELS.iter().zip(&r.fits) {
        let id = name.replace('_', "").to_ascii_lowercase();
        h += &format!(
            "<tr data-testid=\"cross-fit-{id}\" data-fit=\"{}\" data-converged=\"{}\"><td>{name}</td><td>{}</td><td class=\"num\">{} %</td><td class=\"num\">{}</td><td class=\"num\">{}</td>",
            f.fit_percent,
            f.converged,
            esc(&f.experiment),
            sig(f.fit_percent, 4),
            f.natural_freq_hz.map_or("—".into(), |v| format!("{} Hz", sig(v, 5))),
            f.damping_ratio.map_or("—".into(), |v| sig(v, 4)),
        );
        for (key, scale) in [
            ("gain_m_s2_per_unit", 1e3),
            ("damping_coeff_per_s", 1.0),
            ("omega_sq_rad2_s2", 1.0),
        ] {
            let p = f.params.iter().find(|p| p.name == key);
            let ci = p
                .and_then(|p| p.ci95)
                .map(|(a, b)| format!(" [{}, {}]", sig(a * scale, 4), sig(b * scale, 4)))
                .unwrap_or_default();
            h += &num_cell(p.map(|p| p.value * scale), 5, &ci);
        }
        h += "</tr>";
    }
    h + "</tbody></table>"
}
