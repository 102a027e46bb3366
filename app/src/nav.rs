//! The workflow's chrome: the step navigation with its deep links, the summary bar, the
//! welcome with its guided starts, the "Try this" exercises and the one-sentence advice a
//! failing panel gives. What the steps, starts and exercises are lives in [`crate::workflow`].

use crate::share::Edit;
use crate::workflow::{
    controller_label, decoupler_label, exercises_of, Exercise, GuidedStart, Step, Verdict,
};
use crate::Shared;
use leptos::prelude::*;
use wasm_bindgen::JsCast;

/// Where the user is in the work, provided through the context.
#[derive(Clone, Copy)]
pub struct Guide {
    /// The step shown.
    pub step: RwSignal<Step>,
    /// The welcome (the guided starts) is open.
    pub welcome: RwSignal<bool>,
}

/// The step the page remembers between visits (not part of the work or of links).
const STEP_KEY: &str = "foa-lab-step";

fn document() -> Option<web_sys::Document> {
    web_sys::window().and_then(|w| w.document())
}

fn by_testid(testid: &str) -> Option<web_sys::Element> {
    document()?
        .query_selector(&format!("[data-testid='{testid}']"))
        .ok()
        .flatten()
}

impl Guide {
    /// The guide from the context (a fresh one for a panel used on its own).
    pub fn from_context() -> Self {
        use_context::<Guide>().unwrap_or_else(|| Self {
            step: RwSignal::new(Step::Control),
            welcome: RwSignal::new(false),
        })
    }

    /// Shows `step`, with its deep link in the address (a new history entry, so Back returns
    /// to the step before).
    pub fn go(&self, step: Step) {
        if self.step.get_untracked() != step {
            self.step.set(step);
            if let Some(w) = web_sys::window() {
                if let Ok(h) = w.history() {
                    let _ = h.push_state_with_url(
                        &wasm_bindgen::JsValue::NULL,
                        "",
                        Some(&format!("#{}", step.id())),
                    );
                }
                if let Ok(Some(s)) = w.local_storage() {
                    let _ = s.set_item(STEP_KEY, step.id());
                }
            }
        }
    }

    /// Loads a guided start: its state (the user chose it), its step, and for "Identify my
    /// jig" the sample pair.
    pub fn load(&self, start: GuidedStart, shared: Shared) -> Result<(), String> {
        let next = start.state(&untrack(|| shared.snapshot()));
        shared.apply(Edit::Whole(Box::new(next)))?;
        self.welcome.set(false);
        self.go(start.step());
        if start == GuidedStart::Identify {
            // After the step has been drawn, as a person's click on "Load the sample pair".
            gloo::timers::callback::Timeout::new(0, || {
                if let Some(b) = by_testid("cross-samples")
                    .and_then(|e| e.dyn_into::<web_sys::HtmlElement>().ok())
                {
                    b.click();
                }
            })
            .forget();
        }
        Ok(())
    }
}

/// The step to open: the address's deep link, else the one last shown, else Control.
pub fn first_step(anchor: Option<&str>) -> Step {
    anchor
        .and_then(Step::from_fragment)
        .or_else(|| {
            let s = web_sys::window()?.local_storage().ok()??;
            Step::from_fragment(&s.get_item(STEP_KEY).ok()??)
        })
        .unwrap_or(Step::Control)
}

/// Follows the address: Back and Forward between steps, a typed `#analysis`, and an anchor
/// inside a panel (`#ctl-title`), which opens the panel's step and scrolls to it.
pub fn follow_address(guide: Guide, anchor: Option<String>) {
    let from_hash = move || {
        let hash = web_sys::window()?.location().hash().ok()?;
        Step::from_fragment(&hash)
    };
    if let Some(w) = web_sys::window() {
        let cb = wasm_bindgen::closure::Closure::<dyn FnMut()>::new(move || {
            if let Some(s) = from_hash() {
                guide.step.set(s);
            }
        });
        for ev in ["popstate", "hashchange"] {
            let _ = w.add_event_listener_with_callback(ev, cb.as_ref().unchecked_ref());
        }
        cb.forget();
    }
    let Some(anchor) = anchor.filter(|a| Step::from_fragment(a).is_none()) else {
        return;
    };
    let ready = crate::after_first_paint();
    Effect::new(move |_| {
        if !ready.get() {
            return;
        }
        let Some(el) = document().and_then(|d| d.get_element_by_id(&anchor)) else {
            return;
        };
        let step = el
            .closest("[data-steps]")
            .ok()
            .flatten()
            .and_then(|p| p.get_attribute("data-steps"))
            .and_then(|s| s.split(' ').next().and_then(Step::from_fragment));
        if let Some(s) = step {
            guide.step.set(s);
        }
        // Once the step is drawn.
        gloo::timers::callback::Timeout::new(0, move || el.scroll_into_view()).forget();
    });
}

/// The element an event happened in, or its nearest ancestor, that carries `attr`, with
/// that attribute's value.
fn target_with(ev: &web_sys::Event, attr: &str) -> Option<(web_sys::Element, String)> {
    let el = ev
        .target()?
        .dyn_into::<web_sys::Element>()
        .ok()?
        .closest(&format!("[{attr}]"))
        .ok()??;
    let v = el.get_attribute(attr)?;
    Some((el, v))
}

/// Marks the tab of `step` selected and makes it the one tab stop of the list (a roving
/// tabindex), and says whether the welcome is open.
fn sync_tabs(step: Step, welcome: bool) {
    let Some(d) = document() else { return };
    for s in Step::ALL {
        if let Some(t) = d.get_element_by_id(&format!("nav-{}", s.id())) {
            let on = s == step;
            let _ = t.set_attribute("aria-selected", if on { "true" } else { "false" });
            let _ = t.set_attribute("tabindex", if on { "0" } else { "-1" });
        }
    }
    if let Some(b) = by_testid("nav-starts") {
        let _ = b.set_attribute("aria-expanded", if welcome { "true" } else { "false" });
    }
}

/// The tab list and the "Guided starts" button, as HTML: the chrome is text with one
/// delegated handler per area (`data-go`, `data-start`, `data-check` name what a click does)
/// rather than a Leptos view per button, because the page's wasm has a 600 KB budget and
/// every view type costs code.
fn nav_html() -> String {
    let tabs: String = Step::ALL
        .iter()
        .map(|s| {
            format!(
                "<button role=\"tab\" id=\"nav-{0}\" data-testid=\"nav-{0}\" data-go=\"{0}\" aria-controls=\"steps\" aria-selected=\"false\" tabindex=\"-1\">{1}</button>",
                s.id(),
                s.label()
            )
        })
        .collect();
    format!("<div role=\"tablist\" aria-label=\"Steps\">{tabs}</div><button class=\"starts\" data-testid=\"nav-starts\" data-starts=\"\" aria-expanded=\"false\">Guided starts</button>")
}

/// The summary bar: each item a jump to the step that sets it.
fn summary_html(shared: &Shared) -> String {
    use crate::html::esc;
    let items = [
        (
            "plant",
            "Plant",
            Step::Model,
            shared.loop_model.with(|m| m.provenance.describe()),
        ),
        (
            "decoupler",
            "Decoupler",
            Step::Decouple,
            decoupler_label(shared.decoupler.get()).to_string(),
        ),
        (
            "controller",
            "Controller",
            Step::Control,
            controller_label(&shared.coeffs.get()),
        ),
        (
            "cost",
            "Cost",
            Step::Control,
            shared.cost.get().label().to_string(),
        ),
    ];
    items
        .iter()
        .map(|(id, label, to, text)| {
            format!(
                "<button data-testid=\"summary-{id}\" data-go=\"{}\" title=\"{1}\"><b>{label}</b> {1}</button>",
                to.id(),
                esc(text)
            )
        })
        .collect()
}

/// The step navigation (a tab list: arrows, Home and End move between steps) and the
/// summary bar of the current plant, decoupler, controller and cost (each a jump to its step).
#[component]
pub fn StepNav(guide: Guide, shared: Shared) -> impl IntoView {
    Effect::new(move |_| sync_tabs(guide.step.get(), guide.welcome.get()));
    let on_key = move |ev: web_sys::KeyboardEvent| {
        if target_with(&ev, "role").is_none_or(|(_, r)| r != "tab") {
            return;
        }
        let now = guide.step.get_untracked();
        let to = match ev.key().as_str() {
            "ArrowRight" | "ArrowDown" => now.moved(1),
            "ArrowLeft" | "ArrowUp" => now.moved(-1),
            "Home" => Step::ALL[0],
            "End" => Step::ALL[Step::ALL.len() - 1],
            _ => return,
        };
        ev.prevent_default();
        guide.go(to);
        if let Some(e) = document()
            .and_then(|d| d.get_element_by_id(&format!("nav-{}", to.id())))
            .and_then(|e| e.dyn_into::<web_sys::HtmlElement>().ok())
        {
            let _ = e.focus();
        }
    };
    let on_click = move |ev: web_sys::MouseEvent| {
        if let Some(s) = target_with(&ev, "data-go").and_then(|(_, v)| Step::from_fragment(&v)) {
            guide.go(s);
        } else if target_with(&ev, "data-starts").is_some() {
            guide.welcome.update(|w| *w = !*w);
        }
    };
    view! {
        <nav class="steps" aria-label="Steps of the work" on:keydown=on_key on:click=on_click inner_html=nav_html()></nav>
        <div class="summary" data-testid="summary" aria-label="The current set-up" on:click=on_click
            inner_html=move || summary_html(&shared)></div>
    }
}

/// The welcome: three guided starts, each a state that loads in one click.
#[component]
pub fn Welcome(guide: Guide, shared: Shared) -> impl IntoView {
    let error = RwSignal::new(None::<String>);
    let cards: String = GuidedStart::ALL
        .iter()
        .map(|g| {
            format!(
                "<article><h3>{0}</h3><p>{1}</p><button data-testid=\"start-{2}\" data-start=\"{2}\">Start: {0}</button></article>",
                g.title(),
                g.lines(),
                g.id()
            )
        })
        .collect();
    let html = format!(
        "<h2 id=\"welcome-title\">Where would you like to start?</h2><p>Each start replaces the current set-up (copy a link first to keep it). The steps above lead through the work: data, model, decoupling, control, analysis, the instrument and the thesis check; each has a few things to try.</p><div class=\"cards\">{cards}</div><button data-testid=\"welcome-close\" data-close=\"\">Close</button>"
    );
    let on_click = move |ev: web_sys::MouseEvent| {
        if let Some((_, id)) = target_with(&ev, "data-start") {
            if let Some(g) = GuidedStart::ALL.into_iter().find(|g| g.id() == id) {
                error.set(guide.load(g, shared).err());
            }
        } else if target_with(&ev, "data-close").is_some() {
            guide.welcome.set(false);
        }
    };
    view! {
        <section class="welcome" data-testid="welcome" aria-labelledby="welcome-title" hidden=move || !guide.welcome.get()>
            <div on:click=on_click inner_html=html></div>
            <p class="error" role="alert">{move || error.get()}</p>
        </section>
    }
}

/// A read-out's value for an exercise: its `data-value`, or an input's or picker's value.
fn value_of(testid: &str) -> Option<String> {
    let el = by_testid(testid)?;
    el.get_attribute("data-value")
        .or_else(|| js_sys::Reflect::get(&el, &"value".into()).ok()?.as_string())
}

fn values(e: &Exercise) -> Vec<Option<String>> {
    e.reads().into_iter().map(value_of).collect()
}

/// Every step's "Try this" items, each step's in an `<aside data-steps>` the stylesheet shows
/// on its step.
fn tries_html() -> String {
    use crate::html::esc;
    Step::ALL
        .iter()
        .map(|s| {
            let items: String = exercises_of(*s)
                .map(|e| {
                    format!(
                        "<details data-testid=\"try-{0}\" data-ex=\"{0}\"><summary>{1}</summary><button data-testid=\"try-{0}-check\" data-check=\"{0}\">Check</button><span role=\"status\" data-testid=\"try-{0}-result\" data-done=\"false\"></span></details>",
                        e.id,
                        esc(e.task)
                    )
                })
                .collect();
            format!(
                "<aside class=\"try\" data-steps=\"{0}\" data-testid=\"try-{0}\" aria-label=\"Try this: {1}\"><h2>Try this</h2>{items}</aside>",
                s.id(),
                s.label()
            )
        })
        .collect()
}

/// The steps' "Try this" items: each remembers the read-outs when opened and grades the
/// change on "Check".
#[component]
pub fn TryThis() -> impl IntoView {
    use crate::workflow::EXERCISES;
    // The read-outs when each exercise was opened, by its place in the table.
    let before = StoredValue::new(vec![None::<Vec<Option<String>>>; EXERCISES.len()]);
    let exercise = |id: &str| EXERCISES.iter().enumerate().find(|(_, e)| e.id == id);
    let on_click = move |ev: web_sys::MouseEvent| {
        if let Some((_, id)) = target_with(&ev, "data-check") {
            let Some((k, e)) = exercise(&id) else { return };
            let now = values(e);
            let verdict = before.with_value(|b| e.check(b[k].as_ref().unwrap_or(&now), &now));
            if let Some(out) = by_testid(&format!("try-{}-result", e.id)) {
                let (done, text) = match verdict {
                    Verdict::Done(m) => ("true", m),
                    Verdict::NotYet(m) => ("false", m),
                };
                out.set_text_content(Some(&text));
                let _ = out.set_attribute("data-done", done);
            }
        } else if let Some((d, id)) = target_with(&ev, "data-ex") {
            // A click on the summary of a closed item opens it: remember where things stand.
            let opening =
                target_with(&ev, "data-check").is_none() && d.get_attribute("open").is_none();
            if let (true, Some((k, e))) = (opening, exercise(&id)) {
                before.update_value(|b| b[k] = Some(values(e)));
            }
        }
    };
    view! { <div class="tries" on:click=on_click inner_html=tries_html()></div> }
}

/// The sentence a panel shows when the current model or controller makes it fail, with the
/// start that works; nothing when `why` is `None`.
#[component]
pub fn Advice(testid: &'static str, why: Signal<Option<String>>) -> impl IntoView {
    let guide = Guide::from_context();
    let shared = Shared::from_context();
    let error = RwSignal::new(None::<String>);
    view! {
        <Show when=move || why.with(Option::is_some)>
            <p class="advice" data-testid=testid>
                {move || why.get().unwrap_or_default()}" "
                <button data-testid=format!("{testid}-start") on:click=move |_| {
                    error.set(guide.load(GuidedStart::Design, shared).err());
                }>"Load “Design an accelerometer”"</button>
                {move || error.get()}
            </p>
        </Show>
    }
}
