//! The bench panel: the control panel's controller at a sample rate (the thesis ran it on a
//! dSPACE board at the sensor's 100 Hz), discretised by Tustin (optionally pre-warped) or
//! ZOH, with its difference equation, the sampled-data loop's margins and settling time
//! beside the continuous loop's, a warning when the rate is too slow, the Q15 fixed-point
//! realisation's error, and the controller as C, Rust or a python-control script.

use crate::format::sig;
use crate::lab::{BenchMethod, BenchView};
use crate::worker::{FromWorker, ToWorker};
use crate::worker_client::WorkerClient;
use leptos::html;
use leptos::prelude::*;
use sim_core::control::digital::CoefficientWord;

/// The "Discretisation" picker's choice (the pre-warp frequency is a field of its own).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum DiscretisationPick {
    /// Tustin pre-warped at the pre-warp field's frequency (the picker's default).
    #[default]
    TustinPrewarp,
    /// Tustin (bilinear), not pre-warped.
    Tustin,
    /// Zero-order hold.
    Zoh,
}

impl DiscretisationPick {
    /// Every choice, in the picker's order.
    pub const ALL: [DiscretisationPick; 3] = [
        DiscretisationPick::TustinPrewarp,
        DiscretisationPick::Tustin,
        DiscretisationPick::Zoh,
    ];

    /// The picker's option value ("tustin-prewarp", "tustin", "zoh").
    pub fn id(self) -> &'static str {
        match self {
            DiscretisationPick::TustinPrewarp => "tustin-prewarp",
            DiscretisationPick::Tustin => "tustin",
            DiscretisationPick::Zoh => "zoh",
        }
    }

    /// The picker's option text.
    pub fn label(self) -> &'static str {
        match self {
            DiscretisationPick::TustinPrewarp => "Tustin, pre-warped",
            DiscretisationPick::Tustin => "Tustin",
            DiscretisationPick::Zoh => "zero-order hold",
        }
    }

    /// The choice of an option value ([`DiscretisationPick::id`]), `None` for any other text.
    pub fn parse(id: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.id() == id)
    }

    /// Whether the choice uses the pre-warp frequency.
    pub fn prewarps(self) -> bool {
        match self {
            DiscretisationPick::TustinPrewarp => true,
            DiscretisationPick::Tustin | DiscretisationPick::Zoh => false,
        }
    }

    /// The bench step's method, pre-warped at `prewarp_hz` if the choice is.
    pub fn method(self, prewarp_hz: f64) -> BenchMethod {
        match self {
            DiscretisationPick::TustinPrewarp => BenchMethod::TustinPrewarp(prewarp_hz),
            DiscretisationPick::Tustin => BenchMethod::Tustin,
            DiscretisationPick::Zoh => BenchMethod::Zoh,
        }
    }
}

/// The coefficient words the "Q15 coefficients" picker offers, in its order (32-bit first,
/// the default).
pub const WORDS: [CoefficientWord; 2] = [CoefficientWord::I32, CoefficientWord::I16];

/// The word of a "Q15 coefficients" option value (its bits: "32" or "16"), `None` for any
/// other text.
pub fn word_of(value: &str) -> Option<CoefficientWord> {
    let bits: u32 = value.parse().ok()?;
    WORDS.into_iter().find(|w| w.bits() == bits)
}

fn db(gm: f64) -> String {
    if gm.is_finite() {
        format!("{} dB", sig(20.0 * gm.log10(), 4))
    } else {
        "∞".into()
    }
}

fn exact(v: f64) -> String {
    v.to_string()
}

/// How long the bench's inputs rest before the worker is asked, ms.
pub const BENCH_REST_MS: u32 = 150;

/// Sample rate, method and the files for the bench.
#[component]
pub fn BenchPanel() -> impl IntoView {
    let shared = crate::Shared::from_context();
    let rate_hz = RwSignal::new(100.0f64);
    let method = RwSignal::new(DiscretisationPick::default());
    let prewarp_hz = RwSignal::new(2.0f64);
    let word = RwSignal::new(CoefficientWord::I32);
    let input_error = RwSignal::new(None::<String>);
    let status = RwSignal::new(None::<String>);
    let section = NodeRef::<html::Section>::new();
    let key = crate::visible_inputs(section, move || {
        (
            shared.loop_model.get(),
            shared.decoupler.get(),
            shared.coeffs.get(),
            rate_hz.get(),
            method.get().method(prewarp_hz.get()),
            word.get(),
        )
    });
    // Computed in the worker (the exporters stay out of the page's wasm); the latest request
    // wins, a stale answer is dropped by its job number.
    let result = RwSignal::new(Err::<BenchView, String>(crate::PENDING.into()));
    let worker = StoredValue::new_local(None::<WorkerClient>);
    // A slider drag changes the coefficients every frame, and a bench step costs the worker
    // tens of milliseconds, which on a machine of few cores it takes from the page's own
    // redraw: the request waits until the inputs have rested (a drag asks once, at its end).
    let pending = StoredValue::new_local(None::<gloo::timers::callback::Timeout>);
    Effect::new(move |_| {
        let Some((model, decoupler, coeffs, rate_hz, method, word)) = key.get() else {
            return;
        };
        if worker.with_value(Option::is_none) {
            let client = WorkerClient::spawn(
                move |m| {
                    if let FromWorker::Bench(r) = m {
                        result.set(r.map(|b| *b));
                    }
                },
                move |why| result.set(Err(why.message())),
            );
            worker.set_value(client);
        }
        let usable = worker.with_value(|w| w.as_ref().is_some_and(WorkerClient::usable));
        if !usable {
            result.set(Err(
                "The bench step needs a Web Worker, which this browser does not run.".into(),
            ));
            return;
        }
        let ask = move || {
            worker.with_value(|w| {
                if let Some(w) = w {
                    w.send(ToWorker::Bench {
                        model: Box::new(model),
                        decoupler,
                        coeffs,
                        rate_hz,
                        method,
                        word,
                    });
                }
            })
        };
        // Replacing the pending request cancels it.
        pending.set_value(Some(gloo::timers::callback::Timeout::new(
            BENCH_REST_MS,
            ask,
        )));
    });
    let b = move || result.get().ok();
    let positive = |text: &str, what: &str, lo: f64, hi: f64| -> Result<f64, String> {
        match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && (lo..=hi).contains(&v) => Ok(v),
            _ => Err(format!("{what} must be a number from {lo} to {hi}")),
        }
    };
    let download = move |files: Result<Vec<crate::lab::BenchFile>, String>| {
        let r = files.and_then(|fs| {
            for (name, mime, text) in &fs {
                crate::export::download_text(name, mime, text)?;
            }
            Ok(fs
                .iter()
                .map(|f| f.0.clone())
                .collect::<Vec<_>>()
                .join(" and "))
        });
        status.set(Some(match r {
            Ok(names) => format!("exported {names}"),
            Err(e) => e,
        }));
    };
    let figures = move |sampled: bool| {
        b().map(|b| {
            let f = if sampled { &b.report.sampled } else { &b.report.continuous };
            let id = if sampled { "sampled" } else { "continuous" };
            view! {
                <tr data-testid=format!("bench-{id}")>
                    <td>{if sampled { format!("sampled at {} Hz", sig(b.rate_hz, 4)) } else { "continuous".to_string() }}</td>
                    <td data-testid=format!("bench-{id}-stable") data-value=f.stable.to_string()>{if f.stable { "stable" } else { "unstable" }}</td>
                    <td class="num" data-testid=format!("bench-{id}-pm-x") data-value=exact(f.margins[0].phase_margin_deg)>{format!("{}°", sig(f.margins[0].phase_margin_deg, 4))}</td>
                    <td class="num" data-testid=format!("bench-{id}-gm-x") data-value=exact(f.margins[0].gain_margin)>{db(f.margins[0].gain_margin)}</td>
                    <td class="num">{format!("{}°", sig(f.margins[1].phase_margin_deg, 4))}</td>
                    <td class="num">{db(f.margins[1].gain_margin)}</td>
                    <td class="num" data-testid=format!("bench-{id}-settling-s") data-value=f.settling_time_s.map(exact).unwrap_or_default()>
                        {f.settling_time_s.map(|t| format!("{} s", sig(t, 4))).unwrap_or_else(|| "—".into())}
                    </td>
                </tr>
            }
        })
    };
    view! {
        <section class="panel" data-steps="analysis" aria-labelledby="bench-title" node_ref=section>
            <h2 id="bench-title">"Bench: the controller on a microcontroller"</h2>
            <p class="explain">
                "The control panel's lead-lag (eq 4.4) as a difference equation at a sample rate — "
                "the thesis ran it on a dSPACE board at the sensor's 100 Hz — by Tustin's bilinear "
                "map (optionally pre-warped so the response is exact at one frequency) or a "
                "zero-order hold; the two-axis loop re-evaluated with the controller sampled (the "
                "plant stays continuous between samples), beside the continuous loop; the Q15 "
                "fixed-point version's error; and the controller as C, Rust or a python-control "
                "script that rebuilds this loop and prints the same figures."
            </p>
            <div class="controls">
                <label for="bench-rate">"Sample rate (Hz)"</label>
                <input id="bench-rate" data-testid="bench-rate" type="number" step="any" min="1" max="100000"
                    prop:value=move || rate_hz.get().to_string()
                    on:change=move |ev| match positive(&event_target_value(&ev), "the sample rate", 1.0, 1e5) {
                        Ok(v) => { rate_hz.set(v); input_error.set(None); }
                        Err(e) => input_error.set(Some(e)),
                    } />
                <label for="bench-method">"Discretisation"</label>
                {crate::html::picker(
                    "bench-method",
                    crate::html::items(DiscretisationPick::ALL, |m| m.id().into(), |m| m.label().into()),
                    Signal::derive(move || method.get().id().to_string()),
                    Callback::new(move |v: String| if let Some(m) = DiscretisationPick::parse(&v) { method.set(m) }),
                )}
                <label for="bench-prewarp">"Pre-warp at (Hz)"</label>
                <input id="bench-prewarp" data-testid="bench-prewarp" type="number" step="any" min="0.01"
                    disabled=move || !method.get().prewarps()
                    prop:value=move || prewarp_hz.get().to_string()
                    on:change=move |ev| match positive(&event_target_value(&ev), "the pre-warp frequency", 0.01, 1e4) {
                        Ok(v) => { prewarp_hz.set(v); input_error.set(None); }
                        Err(e) => input_error.set(Some(e)),
                    } />
                <label for="bench-word">"Q15 coefficients"</label>
                {crate::html::picker(
                    "bench-word",
                    crate::html::items(WORDS, |w| w.bits().to_string(), |w| format!("{}-bit", w.bits())),
                    Signal::derive(move || word.get().bits().to_string()),
                    Callback::new(move |v: String| if let Some(w) = word_of(&v) { word.set(w) }),
                )}
            </div>
            {move || input_error.get().or_else(|| result.get().err().filter(|e| e != crate::PENDING)).map(|e| view! {
                <p class="error" role="alert" data-testid="bench-error">{e}</p>
            })}
            {move || b().map(|b| {
                let warnings = b.report.warnings.clone();
                (!warnings.is_empty()).then(|| view! {
                    <ul class="error" data-testid="bench-warnings">
                        {warnings.into_iter().map(|w| view! { <li data-testid="bench-warning">{w.message()}</li> }).collect_view()}
                    </ul>
                })
            })}
            <dl class="readouts">
                <dt>"Difference equation (each axis)"</dt>
                <dd data-testid="bench-coeffs"
                    data-b=move || b().map(|b| format!("{:?}", b.report.controllers[0].b)).unwrap_or_default()
                    data-a=move || b().map(|b| format!("{:?}", b.report.controllers[0].a)).unwrap_or_default()>
                    {move || b().map(|b| {
                        let c = &b.report.controllers[0];
                        let list = |v: &[f64]| v.iter().map(|x| sig(*x, 6)).collect::<Vec<_>>().join(", ");
                        format!("u[k] = Σ bᵢ·e[k−i] − Σ aᵢ·u[k−i] (i ≥ 1) with b = [{}], a = [{}]", list(&c.b), list(&c.a))
                    }).unwrap_or_else(|| "—".into())}
                </dd>
                <dt>"Loop crossover (continuous)"</dt>
                <dd data-testid="bench-crossover-hz" data-value=move || b().and_then(|b| b.report.crossover_hz).map(exact).unwrap_or_default()>
                    {move || b().and_then(|b| b.report.crossover_hz).map(|f| format!("{} Hz", sig(f, 4))).unwrap_or_else(|| "—".into())}
                </dd>
                <dt>"Q15 step error (X)"</dt>
                <dd data-testid="bench-q15-error" data-value=move || b().map(|b| exact(b.q15[0].max_step_error_a)).unwrap_or_default()>
                    {move || b().map(|b| {
                        let q = &b.q15[0];
                        format!("{} A ({} % of the peak), worst coefficient error {}, DC gain {} → {} A/m{}",
                            sig(q.max_step_error_a, 3), sig(100.0 * q.max_step_error_relative, 3),
                            sig(q.worst_coefficient_error, 3), sig(q.dc_gain_float_a_per_m, 6), sig(q.dc_gain_fixed_a_per_m, 6),
                            if q.quantised_poles_stable { "" } else { "; the quantised poles are unstable" })
                    }).unwrap_or_else(|| "—".into())}
                </dd>
            </dl>
            <table class="repro" data-testid="bench-table">
                <thead><tr><th>"loop"</th><th>"closed loop"</th><th>"X phase margin"</th><th>"X gain margin"</th><th>"Y phase margin"</th><th>"Y gain margin"</th><th>"X settling (2%)"</th></tr></thead>
                <tbody>{move || figures(false)}{move || figures(true)}</tbody>
            </table>
            <div class="controls exports">
                <button data-testid="bench-export-c" on:click=move |_| download(result.get_untracked().map(|b| b.files[..2].to_vec()))>"C (header and source, double and Q15)"</button>
                <button data-testid="bench-export-rust" on:click=move |_| download(result.get_untracked().map(|b| b.files[2..3].to_vec()))>"Rust"</button>
                <button data-testid="bench-export-python" on:click=move |_| download(result.get_untracked().map(|b| b.files[3..].to_vec()))>"python-control script"</button>
                <span data-testid="bench-export-status" role="status">{move || status.get().unwrap_or_default()}</span>
            </div>
        </section>
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pickers_keep_their_values_and_map_typed() {
        let ids: Vec<_> = DiscretisationPick::ALL.iter().map(|m| m.id()).collect();
        assert_eq!(ids, ["tustin-prewarp", "tustin", "zoh"]);
        let labels: Vec<_> = DiscretisationPick::ALL.iter().map(|m| m.label()).collect();
        assert_eq!(labels, ["Tustin, pre-warped", "Tustin", "zero-order hold"]);
        for m in DiscretisationPick::ALL {
            assert_eq!(DiscretisationPick::parse(m.id()), Some(m));
        }
        assert_eq!(DiscretisationPick::parse("Tustin"), None);
        assert_eq!(
            DiscretisationPick::default(),
            DiscretisationPick::TustinPrewarp
        );
        assert_eq!(
            DiscretisationPick::TustinPrewarp.method(2.5),
            BenchMethod::TustinPrewarp(2.5)
        );
        assert_eq!(DiscretisationPick::Tustin.method(2.5), BenchMethod::Tustin);
        assert_eq!(DiscretisationPick::Zoh.method(2.5), BenchMethod::Zoh);
        assert!(DiscretisationPick::TustinPrewarp.prewarps());
        assert!(!DiscretisationPick::Tustin.prewarps() && !DiscretisationPick::Zoh.prewarps());
        // The word picker: values "32" (first, the default) and "16".
        let values: Vec<_> = WORDS.iter().map(|w| w.bits().to_string()).collect();
        assert_eq!(values, ["32", "16"]);
        assert_eq!(WORDS[0], CoefficientWord::default());
        assert_eq!(word_of("16"), Some(CoefficientWord::I16));
        assert_eq!(word_of("32"), Some(CoefficientWord::I32));
        assert_eq!(word_of("8"), None);
        assert_eq!(word_of("16-bit"), None);
    }
}
