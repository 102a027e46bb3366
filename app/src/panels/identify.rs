//! The identification panel: load a step-response file (a sample dataset or your own CSV),
//! pick a model and an estimator, fit (eq 4.3), and see the measured and fitted responses,
//! the residuals and every parameter with its 95% interval.

use super::identify_common::{fetch_text, picked_file, read_file, UseRecord};
use crate::format::sig;
use crate::lab::{CompareProgress, FitMethod, FitProgress, LoadedFile, MODELS};
use crate::plots::draw_fit;
use crate::plots::Canvas;
use crate::share::Edit;
use crate::worker::{FromWorker, ToWorker};
use crate::worker_client::{Lost, WorkerClient};
use leptos::html;
use leptos::prelude::*;
use plotters::prelude::IntoDrawingArea;
use sim_core::identify::data::Experiment;
use sim_core::identify::fit::{Comparison, FitReport};
use sim_core::identify::models::ModelKind;

/// The synthetic sample files shipped in `public/data/`.
pub const SAMPLES: [(&str, &str); 4] = [
    ("x-step-0.2A.csv", "X step, 0.2 A held 30 s (synthetic)"),
    (
        "x-sweep-0.05A.csv",
        "X sine sweep, 0.05 A, 0.2 to 10 Hz over 50 s (synthetic)",
    ),
    ("y-step-0.2A.csv", "Y step, 0.2 A held 30 s (synthetic)"),
    ("x-pulse-0.5A.csv", "X pulse, 0.5 A for 0.1 s (synthetic)"),
];

/// Load, fit, inspect.
#[component]
pub fn IdentifyPanel() -> impl IntoView {
    let (experiment, set_experiment) = signal(None::<Experiment>);
    let (error, set_error) = signal(None::<String>);
    let (model, set_model) = signal(ModelKind::SecondOrder);
    let (method, set_method) = signal(FitMethod::Lm);
    let (report, set_report) = signal(None::<FitReport>);
    let shared = crate::Shared::from_context();
    let (elapsed_ms, set_elapsed_ms) = signal(None::<f64>);
    let (draws, set_draws) = signal(0u32);
    let (fitting, set_fitting) = signal(false);
    let (export_status, set_export_status) = signal(None::<String>);
    let (comparison, set_comparison) = signal(None::<(Comparison, f64)>);
    let fit_progress = RwSignal::new(None::<FitProgress>);
    let progress_updates = RwSignal::new(0usize);
    let compare_progress = RwSignal::new(None::<CompareProgress>);
    let (notes, set_notes) = signal(Vec::<String>::new());
    // The last frequency-domain fit's ETFE, while its report is shown.
    let sweep = RwSignal::new(None::<crate::lab::SweepSummary>);
    // The file being read in the worker, if any.
    let (loading, set_loading) = signal(None::<String>);
    // True while the job is a model comparison (it stops between fits when cancelled).
    let comparing = RwSignal::new(false);
    let on_result = move |msg: FromWorker| {
        match msg {
            FromWorker::FitProgress(p) => {
                fit_progress.set(Some(p));
                progress_updates.update(|n| *n += 1);
                return;
            }
            FromWorker::CompareProgress(p) => {
                compare_progress.set(Some(p));
                return;
            }
            FromWorker::SweepSeen(s) => {
                sweep.set(Some(*s));
                return;
            }
            _ => {}
        }
        set_fitting.set(false);
        set_loading.set(None);
        comparing.set(false);
        match msg {
            FromWorker::Fitted(r, ms) => {
                set_elapsed_ms.set(Some(ms));
                let kept = shared.apply(Edit::IdentifiedModel(Some(crate::share::SharedModel {
                    model: r.model,
                    experiment: r.experiment.clone(),
                    params: r
                        .params
                        .iter()
                        .map(|p| (p.name.clone(), p.value, String::new()))
                        .collect(),
                    fit_percent: r.fit_percent,
                })));
                set_report.set(Some(*r));
                set_error.set(
                    kept.err()
                        .map(|e| format!("the fit is shown but not kept: {e}")),
                );
            }
            FromWorker::ModelsCompared(c, ms) => {
                set_comparison.set(Some((*c, ms)));
                set_error.set(None);
            }
            FromWorker::ModelsCancelled { done } => {
                set_error.set(Some(format!("Comparison cancelled after {done} fits.")));
            }
            FromWorker::Parsed(f, _ms) => {
                let LoadedFile {
                    experiment: e,
                    notes,
                } = *f;
                set_experiment.set(Some(e));
                set_notes.set(notes);
                set_report.set(None);
                set_error.set(None);
            }
            // Keep what was loaded before: a bad file loses no work.
            FromWorker::ParseFailed(e) | FromWorker::FitFailed(e) | FromWorker::Failed(e) => {
                set_error.set(Some(e))
            }
            _ => {}
        }
    };
    let on_lost = move |why: Lost| {
        comparing.set(false);
        set_fitting.set(false);
        set_loading.set(None);
        set_error.set(Some(why.message()));
    };
    let worker = StoredValue::new_local(None::<WorkerClient>);
    let ensure_worker = move || {
        if worker.with_value(Option::is_none) {
            worker.set_value(WorkerClient::spawn(on_result, on_lost));
        }
        worker.with_value(|w| w.as_ref().is_some_and(WorkerClient::usable))
    };
    let canvas = NodeRef::<html::Canvas>::new();

    // Files are read and fitted in the worker only: a big file or a long fit on the page
    // would freeze it.
    let no_worker = move || {
        set_error.set(Some(
            "This browser runs no Web Workers; identification needs one, so that a big file or a long fit cannot freeze the page.".into(),
        ))
    };
    let load_text = move |text: String, name: String| {
        set_error.set(None);
        if !ensure_worker() {
            no_worker();
            return;
        }
        set_loading.set(Some(name.clone()));
        worker.with_value(|w| {
            if let Some(w) = w {
                w.send(ToWorker::Parse { text, name });
            }
        });
    };
    let load_sample = move |file: String| {
        if file.is_empty() {
            return;
        }
        leptos::task::spawn_local(async move {
            match fetch_text(&format!("public/data/{file}")).await {
                Ok(text) => load_text(text, file),
                Err(e) => set_error.set(Some(e)),
            }
        });
    };
    let load_file = move |file: web_sys::File| {
        let name = file.name();
        leptos::task::spawn_local(async move {
            match read_file(file).await {
                Ok(text) => load_text(text, name),
                Err(e) => set_error.set(Some(e)),
            }
        });
    };
    let on_file = move |ev: leptos::ev::Event| {
        if let Some(file) = picked_file(&ev) {
            load_file(file);
        }
    };
    let (dragging, set_dragging) = signal(false);
    let on_drop = move |ev: leptos::ev::DragEvent| {
        ev.prevent_default();
        set_dragging.set(false);
        match ev
            .data_transfer()
            .and_then(|d| d.files())
            .and_then(|f| f.get(0))
        {
            Some(file) => load_file(file),
            None => set_error.set(Some(
                "drop a CSV file (nothing readable was dropped)".into(),
            )),
        }
    };
    let run = move |_| {
        let Some(exp) = experiment.get_untracked() else {
            set_error.set(Some("load a dataset first".into()));
            return;
        };
        set_error.set(None);
        set_fitting.set(true);
        fit_progress.set(None);
        sweep.set(None);
        progress_updates.set(0);
        let (m, me) = (model.get_untracked(), method.get_untracked());
        if !ensure_worker() {
            set_fitting.set(false);
            no_worker();
            return;
        }
        worker.with_value(|w| {
            if let Some(w) = w {
                w.send(ToWorker::Fit {
                    experiment: Box::new(exp),
                    model: m,
                    method: me,
                });
            }
        });
    };

    let readout = crate::pointer::Readout::new();
    let pointer = readout.pointer();
    Effect::new(move |_| {
        let unit = shared.length_unit.get();
        let (Some(r), Some(exp), Some(c)) =
            (report.get(), experiment.get_untracked(), canvas.get())
        else {
            return;
        };
        let measured: Vec<f64> = r
            .fitted
            .iter()
            .zip(&r.residuals)
            .map(|(f, e)| f + e)
            .collect();
        let caption = format!("{}: measured (grey) and fitted (blue)", r.model);
        let result = Canvas::new(c.clone())
            .ok_or_else(|| "the browser gave no 2D context for the fit canvas".to_string())
            .and_then(|b| {
                pointer.keep(draw_fit(
                    &b.into_drawing_area(),
                    &exp.t_s,
                    &measured,
                    &r.fitted,
                    &caption,
                    unit,
                ))
            });
        if let Err(e) = result {
            set_error.set(Some(e));
        }
        set_draws.update(|n| *n += 1);
    });
    // A sweep fit's frequency response: the estimate's bins used and the fitted model.
    let etfe_canvas = NodeRef::<html::Canvas>::new();
    let (etfe_draws, set_etfe_draws) = signal(0u32);
    let etfe_pointer = readout.pointer();
    Effect::new(move |_| {
        let unit = shared.freq_unit.get();
        let Some(c) = etfe_canvas.get() else { return };
        sweep.with(|s| {
            let Some(s) = s else { return };
            let result = Canvas::new(c.clone())
                .ok_or_else(|| "the browser gave no 2D context for the Bode canvas".to_string())
                .and_then(|b| {
                    etfe_pointer.keep(crate::plots::draw_bode(
                        &b.into_drawing_area(),
                        "Frequency response per input unit: estimate (dots), fitted model (line)",
                        &s.fitted,
                        unit,
                        None,
                        &s.etfe,
                    ))
                });
            if let Err(e) = result {
                set_error.set(Some(e));
            }
            set_etfe_draws.update(|n| *n += 1);
        });
    });

    // "Use as the plant": the fit becomes the channel it identified (or both direct
    // channels); the model before is kept for Undo.
    let record = UseRecord::new(shared);
    // Which channel the current fit identifies, and of what kind its input is.
    let identified = move || {
        let r = report.get()?;
        let e = experiment.get()?;
        let o = crate::lab::options(&e, method.get());
        let input = if o.input_x { &e.input_x } else { &e.input_y };
        let kind = input.as_ref().map(|(k, _)| *k)?;
        (r.model == ModelKind::SecondOrder).then_some((
            sim_core::jig::model::ChannelId::of(o.input_x, o.output_x),
            kind,
        ))
    };
    let use_fit = move |channels: Vec<sim_core::jig::model::ChannelId>| {
        let (Some(r), Some((_, kind))) = (report.get_untracked(), untrack(identified)) else {
            return;
        };
        let estimator = method.get_untracked().estimator();
        let next = shared
            .loop_model
            .get_untracked()
            .with_fitted_channels(&r, kind, estimator, &channels)
            .map_err(|e| e.to_string());
        let names: Vec<&str> = channels.iter().map(|c| c.name()).collect();
        match next {
            Ok(m) => record.adopt(
                m,
                format!(
                    "The plant's {} {} now the fit to {} (k = {} mm·s⁻²/A, c = {} s⁻¹, ωn² = {} s⁻²); every loop panel uses it.",
                    names.join(" and "),
                    if names.len() > 1 { "are" } else { "is" },
                    r.experiment,
                    sig(r.param("gain_m_s2_per_unit").unwrap_or(f64::NAN) * 1e3, 5),
                    sig(r.param("damping_coeff_per_s").unwrap_or(f64::NAN), 4),
                    sig(r.param("omega_sq_rad2_s2").unwrap_or(f64::NAN), 5),
                ),
            ),
            Err(e) => record.status.set(Some(Err(e))),
        }
    };
    let undo_use = move |_| record.undo_last("ident");
    // The read-only blocks as HTML text (see `crate::html`).
    let readouts_html = move || {
        use crate::html::{esc, num_cell};
        let mut h = String::new();
        let exp = experiment.get();
        h += &format!(
            "<p data-testid=\"ident-loaded\" class=\"explain\">{}</p>",
            esc(&match &exp {
                Some(e) => format!(
                    "Loaded “{}”: {} samples over {} s.",
                    e.name,
                    e.len(),
                    sig(e.t_s.last().copied().unwrap_or(0.0) - e.t_s[0], 4)
                ),
                None => "No dataset loaded.".to_string(),
            })
        );
        let n = notes.get();
        if !n.is_empty() {
            h += "<ul class=\"notes\" data-testid=\"ident-notes\">";
            for l in &n {
                h += &format!("<li>{}</li>", esc(l));
            }
            h += "</ul>";
        }
        if let Some(e) = &exp {
            h += "<table class=\"repro\" data-testid=\"ident-preview\"><caption>First rows, as read (SI units shown in mm)</caption>\
                  <thead><tr><th>t (s)</th><th>x (mm)</th><th>y (mm)</th><th>input X</th><th>input Y</th></tr></thead><tbody>";
            for i in 0..e.len().min(6) {
                h += "<tr data-testid=\"ident-preview-row\">";
                h += &num_cell(Some(e.t_s[i]), 5, "");
                h += &num_cell(e.x_m.as_ref().map(|v| v[i] * 1e3), 5, "");
                h += &num_cell(e.y_m.as_ref().map(|v| v[i] * 1e3), 5, "");
                h += &num_cell(e.input_x.as_ref().map(|(_, v)| v[i]), 5, "");
                h += &num_cell(e.input_y.as_ref().map(|(_, v)| v[i]), 5, "");
                h += "</tr>";
            }
            h += "</tbody></table>";
        }
        if let Some(e) = error.get() {
            h += &format!(
                "<p class=\"error\" role=\"alert\" data-testid=\"ident-error\">{}</p>",
                esc(&e)
            );
        }
        let r = report.get();
        let dd = |id: &str, value: Option<f64>, text: String| {
            format!(
                "<dd data-testid=\"{id}\" data-value=\"{}\">{}</dd>",
                value.map(|v| v.to_string()).unwrap_or_default(),
                esc(&text)
            )
        };
        let dash = || "—".to_string();
        h += "<dl class=\"readouts\"><dt>Natural frequency fₙ</dt>";
        let f = r.as_ref().and_then(|r| r.natural_freq_hz);
        h += &dd(
            "ident-fn-hz",
            f,
            f.map_or_else(dash, |v| format!("{} Hz", sig(v, 5))),
        );
        h += "<dt>Damping ratio ζ</dt>";
        let z = r.as_ref().and_then(|r| r.damping_ratio);
        h += &dd("ident-zeta", z, z.map_or_else(dash, |v| sig(v, 4)));
        h += "<dt>Fit (NRMSE)</dt>";
        let fit = r.as_ref().map(|r| r.fit_percent);
        h += &dd(
            "ident-fit-pct",
            fit,
            fit.map_or_else(dash, |v| format!("{} %", sig(v, 4))),
        );
        h += "<dt>e = ‖W − Ŵ‖₂ (eq 5.4)</dt>";
        let en = r.as_ref().map(|r| r.error_norm_m * 1e3);
        h += &dd(
            "ident-error-norm-mm",
            en,
            en.map_or_else(dash, |v| format!("{} mm", sig(v, 4))),
        );
        if let Some(s) = sweep.get() {
            h += &format!(
                "<dt>Frequency response (ETFE)</dt><dd data-testid=\"ident-etfe\" data-bins-used=\"{}\" data-record-bins=\"{}\" data-coherence=\"{}\" data-freq-fit=\"{}\">{}</dd>",
                s.bins_used,
                s.record_bins_used,
                s.mean_coherence,
                s.freq_fit_percent,
                esc(&format!(
                    "{} of {} bins used, {}–{} Hz (every {} Hz), mean coherence γ² = {}; {} segments, Hann window; frequency-domain fit {} %; refined on {} bins of the whole record's DFT",
                    s.bins_used, s.bins, sig(s.band_hz.0, 3), sig(s.band_hz.1, 3), sig(s.bin_hz, 3),
                    sig(s.mean_coherence, 3), s.segments, sig(s.freq_fit_percent, 4), s.record_bins_used
                ))
            );
        }
        h += "<dt>Sample grid used</dt>";
        h += &match &r {
            Some(r) => format!(
                "<dd data-testid=\"ident-grid\" data-dt-s=\"{}\" data-samples=\"{}\">{} samples every {} s ({} s)</dd>",
                r.grid.dt_s, r.grid.samples, r.grid.samples, sig(r.grid.dt_s, 4), sig(r.grid.duration_s, 4)
            ),
            None => "<dd data-testid=\"ident-grid\" data-dt-s=\"\" data-samples=\"\">—</dd>".into(),
        };
        h += "<dt>Time</dt>";
        let ms = elapsed_ms.get();
        h += &dd(
            "ident-time-ms",
            ms,
            ms.map_or_else(dash, |v| format!("{} ms", sig(v, 3))),
        );
        h + "</dl>"
    };
    let tables_html = move || {
        use crate::html::{esc, num_cell};
        let mut h = String::new();
        let r = report.get();
        h += "<table class=\"repro\" data-testid=\"ident-params\"><thead><tr><th>parameter</th><th>value</th><th>95% interval</th></tr></thead><tbody>";
        for p in r.iter().flat_map(|r| &r.params) {
            let ci = p.ci95.map_or("—".into(), |(a, b)| {
                format!("[{}, {}]", sig(a, 5), sig(b, 5))
            });
            h += &format!(
                "<tr data-testid=\"ident-param-{}\"><td>{}</td>",
                esc(&p.name),
                esc(ModelKind::param_label(&p.name))
            );
            h += &num_cell(Some(p.value), 6, "");
            h += &format!("<td class=\"num\">{ci}</td></tr>");
        }
        h += "</tbody></table>";
        if r.is_none() {
            if let Some(m) = shared.model.get() {
                h += &format!(
                    "<div data-testid=\"ident-shared-model\"><p class=\"explain\">{}</p><table class=\"repro\"><thead><tr><th>parameter</th><th>value</th></tr></thead><tbody>",
                    esc(&format!(
                        "Kept from your last session or a shared link: model “{}” fitted to {} ({} % fit). Load the data and run the fit again to see the overlay and intervals.",
                        m.model.label(), m.experiment, sig(m.fit_percent, 4)
                    ))
                );
                for (name, value, _) in &m.params {
                    h += &format!(
                        "<tr data-testid=\"ident-shared-{}\"><td>{}</td>",
                        esc(name),
                        esc(ModelKind::param_label(name))
                    );
                    h += &num_cell(Some(*value), 6, "");
                    h += "</tr>";
                }
                h += "</tbody></table></div>";
            }
        }
        if let Some((c, ms)) = comparison.get() {
            h += &format!(
                "<p data-testid=\"ident-recommended\" data-value=\"{}\">{}</p>",
                esc(&c.recommended.label()),
                esc(&format!(
                    "Recommended: {} — {} ({} models in {} ms)",
                    c.recommended,
                    c.reason,
                    c.rows.len(),
                    sig(ms, 3)
                ))
            );
            h += "<table class=\"repro\" data-testid=\"ident-compare-table\"><thead><tr><th>model</th><th>fit</th><th>‖W − Ŵ‖₂</th><th>AIC</th><th>fₙ</th><th>ζ</th></tr></thead><tbody>";
            for row in &c.rows {
                h += &format!(
                    "<tr data-testid=\"ident-compare-{}\"><td>{}</td>",
                    esc(&row.model.label()),
                    esc(&row.model.label())
                );
                h += &num_cell(Some(row.mean_fit_percent), 4, " %");
                h += &format!(
                    "<td class=\"num\">{} mm</td>",
                    sig(row.mean_error_m * 1e3, 4)
                );
                h += &num_cell(Some(row.aic), 6, "");
                h += &format!(
                    "<td class=\"num\">{}</td><td class=\"num\">{}</td></tr>",
                    row.natural_freq_hz
                        .map_or("—".into(), |(m, _)| format!("{} Hz", sig(m, 5))),
                    row.damping_ratio.map_or("—".into(), |(m, _)| sig(m, 4))
                );
            }
            h += "</tbody></table>";
        }
        h
    };
    view! {
        <section class="panel" data-steps="data" aria-labelledby="ident-title">
            <h2 id="ident-title">"Identification"</h2>
            <p class="explain">
                "Fit a beam model to a step response by least squares (eq 4.3): Levenberg–Marquardt, "
                "or Nelder–Mead with the thesis's coefficients (eq 2.7). The start point comes from "
                "the data (FFT peak, log decrement of eq 5.2). Intervals are 95%, from the Jacobian. "
                "Files follow the CSV format of "
                <code>"foa identify --help"</code>
                "; the samples are synthetic, from the virtual jig."
            </p>
            <div class="controls">
                <label for="ident-sample">"Sample dataset"</label>
                <select
                    id="ident-sample"
                    data-testid="ident-sample"
                    on:change=move |ev| load_sample(event_target_value(&ev))
                >
                    <option value="">"— choose —"</option>
                    {SAMPLES
                        .iter()
                        .map(|(f, label)| view! { <option value=*f>{*label}</option> })
                        .collect_view()}
                </select>
                <label for="ident-file">"or your CSV"</label>
                <input id="ident-file" data-testid="ident-file" type="file" accept=".csv,text/csv" on:change=on_file />
                <label for="ident-model">"Model"</label>
                {crate::html::picker(
                    "ident-model",
                    MODELS.iter().map(|(m, label)| (m.label(), label.to_string())).collect(),
                    Signal::derive(move || model.get().label()),
                    Callback::new(move |v: String| if let Ok(m) = ModelKind::parse(&v) { set_model.set(m) }),
                )}
                <label for="ident-method">"Estimator"</label>
                {crate::html::picker(
                    "ident-method",
                    crate::html::items(FitMethod::ALL, |m| m.id().into(), |m| m.label().into()),
                    Signal::derive(move || method.get().id().to_string()),
                    Callback::new(move |v: String| if let Some(m) = FitMethod::parse(&v) { set_method.set(m) }),
                )}
                <button data-testid="ident-run" on:click=run disabled=move || experiment.get().is_none() || fitting.get()>"Identify"</button>
                <button data-testid="ident-compare" disabled=move || experiment.get().is_none() || fitting.get() on:click=move |_| {
                    let Some(exp) = experiment.get_untracked() else { return };
                    set_error.set(None);
                    set_fitting.set(true);
                    compare_progress.set(None);
                    comparing.set(true);
                    let me = method.get_untracked();
                    if ensure_worker() {
                        worker.with_value(|w| {
                            if let Some(w) = w {
                                w.send(ToWorker::CompareModels { experiment: Box::new(exp), method: me });
                            }
                        });
                    } else {
                        set_fitting.set(false);
                        comparing.set(false);
                        no_worker();
                    }
                }>"Compare all models"</button>
                <button data-testid="ident-cancel" disabled=move || !fitting.get() && loading.get().is_none() on:click=move |_| {
                    worker.with_value(|w| {
                        if let Some(w) = w {
                            if comparing.get_untracked() && fitting.get_untracked() {
                                // A comparison stops between two fits; a long fit is cut short.
                                w.cancel(1500);
                            } else {
                                w.cancel_hard();
                            }
                        }
                    });
                }>"Cancel"</button>
                <span data-testid="ident-state" data-value=move || if loading.get().is_some() { "reading" } else if fitting.get() { "fitting" } else { "idle" } role="status">
                    {move || match loading.get() {
                        Some(name) => format!("reading {name} in the worker…"),
                        None if fitting.get() => "fitting in the worker…".into(),
                        None => String::new(),
                    }}
                </span>
            </div>
            <p class="timing" data-testid="ident-progress"
                data-iteration=move || fit_progress.get().map(|p| p.iteration.to_string()).unwrap_or_default()
                data-ssr=move || fit_progress.get().map(|p| p.ssr_m2.to_string()).unwrap_or_default()
                data-updates=move || progress_updates.get().to_string()
                data-compare-done=move || compare_progress.get().map(|p| p.done.to_string()).unwrap_or_default()>
                {move || {
                    let names = model.get().param_names();
                    let fit_line = fit_progress.get().map(|p| {
                        let theta: Vec<String> = p.theta.iter().enumerate()
                            .map(|(k, v)| format!("{} = {}", names.get(k).copied().unwrap_or("θ"), sig(*v, 5)))
                            .collect();
                        format!("Iteration {}: sum of squared residuals {} m²; best point {}.",
                            p.iteration, sig(p.ssr_m2, 4), theta.join(", "))
                    });
                    let cmp_line = compare_progress.get().map(|p| format!(
                        "Comparison: {} of {} fits done (last: {}, {} % fit).",
                        p.done, p.total, p.model, sig(p.fit_percent, 4)));
                    [fit_line, cmp_line].into_iter().flatten().collect::<Vec<_>>().join(" ")
                }}
            </p>
            <div
                class=move || if dragging.get() { "drop active" } else { "drop" }
                data-testid="ident-drop"
                on:dragover=move |ev: leptos::ev::DragEvent| { ev.prevent_default(); set_dragging.set(true); }
                on:dragleave=move |_| set_dragging.set(false)
                on:drop=on_drop
            >
                "…or drop a CSV file here (columns time_s and x_mm / y_mm / x_m …, optional inputs; see public/data/README.md)"
            </div>
            <div inner_html=readouts_html></div>
            <Show when=move || identified().is_some() || record.can_undo()>
                <div class="controls" data-testid="ident-use">
                    {move || identified().map(|(ch, _)| {
                        use sim_core::jig::model::ChannelId;
                        let name = ch.name();
                        let direct = matches!(ch, ChannelId::Gxx | ChannelId::Gyy);
                        view! {
                            <button data-testid="ident-use-channel" on:click=move |_| use_fit(vec![ch])>{format!("Use as the plant's {name}")}</button>
                            {direct.then(|| view! {
                                <button data-testid="ident-use-both" on:click=move |_| use_fit(vec![ChannelId::Gxx, ChannelId::Gyy])>"Use for both axes (G_XX and G_YY)"</button>
                            })}
                        }
                    })}
                    <button data-testid="ident-undo" disabled=move || !record.can_undo() on:click=undo_use>"Undo"</button>
                </div>
            </Show>
            {record.status_view("ident")}
            <div inner_html=tables_html></div>
            <super::identify_cross::CrossFitSection record />
            <div class="controls exports">
                <button data-testid="ident-export-json" disabled=move || report.get().is_none() on:click=move |_| {
                    let r = report.get_untracked().and_then(|r| serde_json::to_string_pretty(&r).ok());
                    let res = r.ok_or_else(|| "no fit to export".to_string())
                        .and_then(|j| crate::export::download_text("foa-model.json", "application/json", &j));
                    set_export_status.set(Some(res.map(|_| "model exported as foa-model.json".to_string()).unwrap_or_else(|e| e)));
                }>"Model (JSON)"</button>
                <button data-testid="ident-export-csv" disabled=move || report.get().is_none() on:click=move |_| {
                    let (Some(r), Some(exp)) = (report.get_untracked(), experiment.get_untracked()) else { return };
                    let measured: Vec<f64> = r.fitted.iter().zip(&r.residuals).map(|(f, e)| f + e).collect();
                    let csv = crate::export::columns_csv(
                        &["time_s", "measured_m", "fitted_m", "residual_m"],
                        &[&exp.t_s, &measured, &r.fitted, &r.residuals],
                    );
                    let res = crate::export::download_text("foa-fit.csv", "text/csv", &csv);
                    set_export_status.set(Some(res.map(|_| "data and fit exported as foa-fit.csv".to_string()).unwrap_or_else(|e| e)));
                }>"Data and fit (CSV)"</button>
                <button data-testid="ident-export-png" disabled=move || report.get().is_none() on:click=move |_| {
                    let Some(c) = canvas.get_untracked() else { return };
                    let res = crate::export::download_canvas_png(&c, "foa-fit.png");
                    set_export_status.set(Some(res.map(|_| "plot exported as foa-fit.png".to_string()).unwrap_or_else(|e| e)));
                }>"Plot (PNG)"</button>
                <span data-testid="ident-export-status" role="status">{move || export_status.get().unwrap_or_default()}</span>
            </div>
            <div class="plots">
                {pointer.canvas(canvas, "ident-plot", (760, 420), "Measured and fitted response with residuals", draws)}
                <div style:display=move || if sweep.with(Option::is_some) { "" } else { "none" }>
                    {etfe_pointer.canvas(etfe_canvas, "ident-etfe-plot", (760, 420), "Frequency response of a sweep fit: the estimate's bins and the fitted model", etfe_draws)}
                </div>
            </div>
            {readout.view("ident-pointer")}
        </section>
    }
}
