//! The reproduction panel: each printed thesis number beside the value sim-core computes.

use crate::format::sig;
use crate::worker::{FromWorker, ToWorker};
use crate::worker_client::WorkerClient;
use leptos::prelude::*;
use sim_core::report::reproduction::{ReproductionItem, Verdict};

/// A value, or "∞" for an unstable loop's settling time (the report's only non-finite value).
fn shown(v: f64, digits: usize) -> String {
    if v == f64::INFINITY {
        "∞ (unstable)".into()
    } else {
        sig(v, digits)
    }
}

/// A table of printed numbers, ours, their ratio and the verdict.
#[component]
pub fn ReproductionPanel() -> impl IntoView {
    // The report solves beam models and closed loops: a worker computes it once the page has
    // painted, and is ended when it has answered.
    let (report, set_report) = signal(None::<Result<Vec<ReproductionItem>, String>>);
    let worker = StoredValue::new_local(None::<WorkerClient>);
    let ready = crate::after_first_paint();
    Effect::new(move |_| {
        if !ready.get() || worker.with_value(Option::is_some) {
            return;
        }
        let client = WorkerClient::spawn(
            move |m| {
                if let FromWorker::Reproduced(r) = m {
                    set_report.set(Some(r));
                    worker.with_value(|w| w.as_ref().map(WorkerClient::close));
                }
            },
            move |why| set_report.set(Some(Err(why.message()))),
        );
        match client {
            Some(c) => {
                c.send(ToWorker::Reproduce);
                worker.set_value(Some(c));
            }
            None => set_report.set(Some(Err(
                "it is computed in a Web Worker, which this browser does not run".into(),
            ))),
        }
    });
    let body = move || {
        match report.get() {
        None => view! {
            <tr>
                <td colspan="7" data-testid="repro-pending">"Computing the report…"</td>
            </tr>
        }
        .into_any(),
        Some(Ok(items)) => items
            .into_iter()
            .enumerate()
            .map(|(k, i)| {
                let (class, word) = match i.verdict {
                    Verdict::Agrees => ("agree", "agrees"),
                    Verdict::Close => ("close", "close"),
                    Verdict::Disagrees => ("disagree", "disagrees"),
                };
                view! {
                    <tr data-testid=format!("repro-row-{k}") class=class>
                        <td>{i.source}</td>
                        <td title=i.note.clone()>{i.quantity}</td>
                        <td class="num">{sig(i.printed, 5)}</td>
                        <td class="num" data-value=i.ours.to_string()>{shown(i.ours, 5)}</td>
                        <td class="num">{shown(i.ratio, 4)}</td>
                        <td>{i.unit}</td>
                        <td>{word}</td>
                    </tr>
                }
            })
            .collect_view()
            .into_any(),
        Some(Err(e)) => view! {
            <tr>
                <td colspan="7" class="error" role="alert">{format!("The report could not be computed: {e}")}</td>
            </tr>
        }
        .into_any(),
    }
    };
    view! {
        <section class="panel" data-steps="thesis" aria-labelledby="repro-title">
            <h2 id="repro-title">"Reproduction: the thesis's numbers beside ours"</h2>
            <p class="explain">
                "Every number below is recomputed from first principles (beam theory with the "
                "Table 5.1 properties, the printed plants of eqs 5.5–5.8). Within 0.5% counts as "
                "agreeing, within 5% as close. Hover a quantity for how it was computed and what a "
                "disagreement suggests."
            </p>
            <table class="repro" data-testid="repro-table">
                <thead>
                    <tr>
                        <th>"source"</th><th>"quantity"</th><th>"printed"</th><th>"ours"</th>
                        <th>"ratio"</th><th>"unit"</th><th>"verdict"</th>
                    </tr>
                </thead>
                <tbody>{body}</tbody>
            </table>
        </section>
    }
}
