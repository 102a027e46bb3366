//! The open-loop plant panel: step response and Bode diagram of G_XX (eq 5.5), redrawn live as
//! the damping coefficient changes.

use crate::format::sig;
use crate::plots::Canvas;
use crate::plots::{draw_bode, draw_time_response, FreqUnit, LengthUnit, StepMarks};
use crate::state::{parse_damping, PlantParams, DAMPING_MAX, DAMPING_MIN, DAMPING_STEP};
use crate::timing::RedrawStats;
use leptos::html;
use leptos::prelude::*;
use plotters::prelude::IntoDrawingArea;
use sim_core::SisoOverview;
use web_sys::HtmlCanvasElement;

use crate::pointer::{Pointer, Readout};
use crate::timing::now_ms;

fn draw_all(
    (step_canvas, step_pointer): (&HtmlCanvasElement, Pointer),
    (bode_canvas, bode_pointer): (&HtmlCanvasElement, Pointer),
    o: &SisoOverview,
    unit: FreqUnit,
) -> Result<(), String> {
    let step_root = Canvas::new(step_canvas.clone())
        .ok_or("the browser gave no 2D context for the step-response canvas")?
        .into_drawing_area();
    let marks = StepMarks {
        y_final: o.step_info.map(|i| i.y_final),
        band: o.step_info.map(|i| 0.02 * (i.y_final - i.y_init).abs()),
        settling_time_s: o.step_info.and_then(|i| i.settling_time_s),
    };
    let y = o.step.y.first().map(Vec::as_slice).unwrap_or(&[]);
    step_pointer.keep(draw_time_response(
        &step_root,
        &o.step.t_s,
        y,
        "y, unit-step response",
        &marks,
    ))?;
    let bode_root = Canvas::new(bode_canvas.clone())
        .ok_or("the browser gave no 2D context for the Bode canvas")?
        .into_drawing_area();
    bode_pointer.keep(draw_bode(
        &bode_root,
        "Bode diagram",
        &o.bode,
        unit,
        Some(o.peak.omega_rad_s),
        &[],
    ))
}

/// A labelled pair of radio buttons choosing a unit: each option is (value, test id, label).
fn unit_toggle<T: Copy + PartialEq + Send + Sync + 'static>(
    legend: &'static str,
    name: &'static str,
    unit: RwSignal<T>,
    options: [(T, &'static str, &'static str); 2],
) -> impl IntoView {
    view! {
        <fieldset class="unit">
            <legend>{legend}</legend>
            {options.map(|(value, testid, label)| view! {
                <label>
                    <input
                        type="radio"
                        name=name
                        data-testid=testid
                        prop:checked=move || unit.get() == value
                        on:change=move |_| unit.set(value)
                    />
                    {label}
                </label>
            }).to_vec()}
        </fieldset>
    }
}

/// Full-precision value for `data-value` attributes (shortest round-trip form), empty if none.
fn exact(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// Step response and Bode plot of the thesis's identified plant with a live damping slider.
#[component]
pub fn PlantPanel() -> impl IntoView {
    let shared = crate::Shared::from_context();
    let params = Memo::new(move |_| PlantParams {
        damping_coeff_per_s: shared.damping.get(),
        ..PlantParams::default()
    });
    let (input_error, set_input_error) = signal(None::<String>);
    let (plot_error, set_plot_error) = signal(None::<String>);
    let freq_unit = shared.freq_unit;
    let (draws, set_draws) = signal(0u32);
    // performance.now() at the first draw: ms since the navigation started.
    let first_draw_ms = RwSignal::new(None::<f64>);
    let stats = RwSignal::new(RedrawStats::default());
    let pending_since = StoredValue::new(None::<f64>);
    let overview = Memo::new(move |_| params.get().overview());
    let step_canvas = NodeRef::<html::Canvas>::new();
    let bode_canvas = NodeRef::<html::Canvas>::new();
    let readout = Readout::new();
    let (step_pointer, bode_pointer) = (readout.pointer(), readout.pointer());
    let length_unit = shared.length_unit;

    Effect::new(move |_| {
        let ov = overview.get();
        let unit = freq_unit.get();
        let (Some(sc), Some(bc)) = (step_canvas.get(), bode_canvas.get()) else {
            return;
        };
        let result = match &ov {
            Ok(o) => draw_all((&sc, step_pointer), (&bc, bode_pointer), o, unit),
            Err(_) => Ok(()),
        };
        set_plot_error.set(result.err());
        if first_draw_ms.get_untracked().is_none() {
            first_draw_ms.set(Some(now_ms()));
        }
        set_draws.update(|n| *n += 1);
        if let Some(t0) = pending_since.get_value() {
            let dt = now_ms() - t0;
            stats.update(|s| s.push(dt));
            pending_since.set_value(None);
        }
    });

    let apply = move |text: String| match parse_damping(&text) {
        Ok(v) => {
            pending_since.set_value(Some(now_ms()));
            set_input_error.set(shared.apply(crate::share::Edit::Damping(v)).err());
        }
        Err(e) => set_input_error.set(Some(e)),
    };

    let peak_hz = move || overview.get().ok().and_then(|o| o.resonant_peak_hz);
    let info = move || overview.get().ok().and_then(|o| o.step_info);
    let settling = move || info().and_then(|i| i.settling_time_s);
    let overshoot = move || info().map(|i| i.overshoot_pct);
    let sim_error = move || overview.get().err().map(|e| e.to_string());

    view! {
        <section class="panel" data-steps="learn" aria-labelledby="plant-title">
            <h2 id="plant-title">"Open-loop plant"</h2>
            <p class="explain">
                "The string's X axis as the thesis identified it from step responses: "
                "G(s) below (eq 5.5), a lightly damped resonance near 2 Hz. "
                "Move the damping coefficient c and watch the step response settle faster and "
                "the resonant peak flatten. The settling time uses a 2% band around the final "
                "value (MATLAB stepinfo definition)."
            </p>
            <div class="eq" tabindex="0" inner_html=crate::math::PLANT></div>
            <div class="controls">
                <label for="damping">"Damping coefficient c (s⁻¹)"</label>
                <input
                    id="damping"
                    data-testid="damping-slider"
                    type="range"
                    min=DAMPING_MIN.to_string()
                    max=DAMPING_MAX.to_string()
                    step=DAMPING_STEP.to_string()
                    prop:value=move || params.get().damping_coeff_per_s.to_string()
                    on:input=move |ev| apply(event_target_value(&ev))
                />
                <input
                    id="damping-number"
                    aria-label="Damping coefficient c, typed (s⁻¹)"
                    data-testid="damping-number"
                    type="number"
                    min=DAMPING_MIN.to_string()
                    max=DAMPING_MAX.to_string()
                    step="any"
                    prop:value=move || params.get().damping_coeff_per_s.to_string()
                    on:change=move |ev| apply(event_target_value(&ev))
                />
                {unit_toggle("Frequency unit", "freq-unit", freq_unit,
                    [(FreqUnit::Hz, "unit-hz", "Hz"), (FreqUnit::RadPerS, "unit-rad", "rad/s")])}
                {unit_toggle("Length unit (deflection plots)", "length-unit", length_unit,
                    [(LengthUnit::Mm, "unit-mm", "mm"), (LengthUnit::M, "unit-m", "m")])}
            </div>
            <Show when=move || input_error.get().is_some()>
                <p class="error" role="alert" data-testid="input-error">
                    {move || input_error.get().unwrap_or_default()}
                </p>
            </Show>
            <Show when=move || sim_error().is_some() || plot_error.get().is_some()>
                <p class="error" role="alert" data-testid="sim-error">
                    {move || sim_error().or(plot_error.get()).unwrap_or_default()}
                </p>
            </Show>
            <dl class="readouts">
                <dt>"Damping ratio ζ"</dt>
                <dd data-testid="damping-ratio" data-value=move || params.get().damping_ratio().to_string()>
                    {move || sig(params.get().damping_ratio(), 4)}
                </dd>
                <dt>"Resonant peak"</dt>
                <dd data-testid="peak-freq-hz" data-value=move || exact(peak_hz())>
                    {move || match peak_hz() {
                        Some(f) => format!("{} Hz ({} rad/s)", sig(f, 5), sig(f * std::f64::consts::TAU, 5)),
                        None => "none: the gain is largest at DC".to_string(),
                    }}
                </dd>
                <dt>"Settling time (2%)"</dt>
                <dd data-testid="settling-time-s" data-value=move || exact(settling())>
                    {move || match settling() {
                        Some(t) => format!("{} s", sig(t, 5)),
                        None => "not settled within the horizon".to_string(),
                    }}
                </dd>
                <dt>"Overshoot"</dt>
                <dd data-testid="overshoot-pct" data-value=move || exact(overshoot())>
                    {move || overshoot().map(|v| format!("{} %", sig(v, 4))).unwrap_or_else(|| "—".into())}
                </dd>
            </dl>
            <div class="plots">
                <canvas
                    node_ref=step_canvas
                    data-testid="step-plot"
                    data-draws=move || draws.get().to_string()
                    data-first-draw-ms=move || first_draw_ms.get().map(|v| v.to_string()).unwrap_or_default()
                    data-charts=move || step_pointer.charts_json()
                    on:pointermove=move |ev| step_pointer.moved(ev)
                    on:pointerleave=move |_| step_pointer.left()
                    width="560"
                    height="400"
                    aria-label="Step response plot"
                ></canvas>
                {bode_pointer.canvas(bode_canvas, "bode-plot", (560, 400), "Bode plot", draws)}
            </div>
            {readout.view("plant-pointer")}
            <p class="timing" data-testid="redraw-timing"
                data-last-ms=move || exact(stats.get().last())
                data-p95-ms=move || exact(stats.get().p95())
                data-count=move || stats.get().count().to_string()>
                {move || {
                    let s = stats.get();
                    match (s.last(), s.p95()) {
                        (Some(l), Some(p)) => format!(
                            "Recompute + redraw: last {l:.1} ms, p95 {p:.1} ms over {} changes",
                            s.count()
                        ),
                        _ => "Recompute + redraw time appears after the first change.".to_string(),
                    }
                }}
            </p>
        </section>
    }
}
