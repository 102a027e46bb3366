//! The string panel: the bent shape of each cantilever mode (Euler–Bernoulli, eqs 2.4 and
//! B.105–B.106, with the tip-mass frequency equation), with and without the 4 g tip magnet.

use crate::format::sig;
use crate::plots::draw_mode_shape;
use crate::plots::Canvas;
use leptos::html;
use leptos::prelude::*;
use plotters::prelude::IntoDrawingArea;
use sim_core::physics::beam::{cantilever_modes, BeamProperties, CantileverMode};

/// Modes offered in the selector.
const MODES: usize = 4;
/// Points along the string in a drawing.
const POINTS: usize = 240;

/// The Table 5.1 string, with its tip magnet or bare.
fn properties(with_tip: bool) -> BeamProperties {
    let mut p = BeamProperties::thesis_table_5_1();
    if !with_tip {
        p.tip_mass_kg = 0.0;
        p.tip_inertia_kg_m2 = 0.0;
    }
    p
}

/// Mode shapes of the string, drawn one at a time.
#[component]
pub fn BeamPanel() -> impl IntoView {
    let (mode, set_mode) = signal(1usize);
    let (with_tip, set_with_tip) = signal(true);
    let (draws, set_draws) = signal(0u32);
    let (plot_error, set_plot_error) = signal(None::<String>);
    let modes = Memo::new(move |_| {
        cantilever_modes(&properties(with_tip.get()), MODES).map_err(|e| e.to_string())
    });
    let current = move || -> Option<CantileverMode> {
        modes
            .get()
            .ok()
            .and_then(|m| m.get(mode.get().saturating_sub(1)).copied())
    };
    let canvas = NodeRef::<html::Canvas>::new();

    Effect::new(move |_| {
        let Some(c) = canvas.get() else { return };
        let tip = with_tip.get();
        let result = match current() {
            Some(m) => {
                let (xi, phi) = m.normalised_shape(POINTS);
                let caption = format!("mode {}: {} Hz", mode.get(), sig(m.freq_hz, 4));
                Canvas::new(c.clone())
                    .ok_or_else(|| "the browser gave no 2D context for the mode canvas".to_string())
                    .and_then(|b| {
                        draw_mode_shape(
                            &b.into_drawing_area(),
                            &xi,
                            &phi,
                            properties(tip).length_m,
                            &caption,
                            tip,
                        )
                    })
            }
            None => Err(modes.get().err().unwrap_or_else(|| "no such mode".into())),
        };
        set_plot_error.set(result.err());
        set_draws.update(|n| *n += 1);
    });

    let freq = move || current().map(|m| m.freq_hz);
    let lambda = move || current().map(|m| m.lambda);
    view! {
        <section class="panel" data-steps="learn" aria-labelledby="beam-title">
            <h2 id="beam-title">"The string's modes"</h2>
            <p class="explain">
                "The Table 5.1 steel string (0.8 mm, 120 mm) clamped at the top, as an "
                "Euler–Bernoulli cantilever. With the 4 g tip magnet the frequency equation "
                "changes and the tip barely moves in the higher modes. The thesis measured "
                "2.06 Hz for the first mode; beam theory with the printed properties does not "
                "give that (see the reproduction report)."
            </p>
            <div class="controls">
                <fieldset class="unit">
                    <legend>"Mode"</legend>
                    {(1..=MODES)
                        .map(|k| {
                            view! {
                                <label>
                                    <input
                                        type="radio"
                                        name="mode-number"
                                        data-testid=format!("mode-{k}")
                                        checked=k == 1
                                        on:change=move |_| set_mode.set(k)
                                    />
                                    {k.to_string()}
                                </label>
                            }
                        })
                        .collect_view()}
                </fieldset>
                <label>
                    <input
                        type="checkbox"
                        data-testid="tip-mass"
                        checked=true
                        on:change=move |ev| set_with_tip.set(event_target_checked(&ev))
                    />
                    " 4 g tip magnet"
                </label>
            </div>
            <Show when=move || plot_error.get().is_some()>
                <p class="error" role="alert" data-testid="mode-error">
                    {move || plot_error.get().unwrap_or_default()}
                </p>
            </Show>
            <dl class="readouts">
                <dt>"Natural frequency"</dt>
                <dd data-testid="mode-freq-hz" data-value=move || freq().map(|f| f.to_string()).unwrap_or_default()>
                    {move || freq().map(|f| format!("{} Hz", sig(f, 5))).unwrap_or_else(|| "—".into())}
                </dd>
                <dt>"Root λ = βL"</dt>
                <dd data-testid="mode-lambda" data-value=move || lambda().map(|f| f.to_string()).unwrap_or_default()>
                    {move || lambda().map(|f| sig(f, 6)).unwrap_or_else(|| "—".into())}
                </dd>
            </dl>
            <div class="plots">
                <canvas
                    node_ref=canvas
                    data-testid="mode-plot"
                    data-draws=move || draws.get().to_string()
                    width="360"
                    height="460"
                    aria-label="Mode shape of the string"
                ></canvas>
            </div>
        </section>
    }
}
