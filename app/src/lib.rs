//! FOA Lab front end: Leptos components by panel, domain state in plain structs, derived
//! values as memos, plots drawn by the generic functions in [`plots`].

pub mod export;
pub mod format;
pub mod model;
pub mod panels;
pub mod plots;
pub mod pointer;
pub mod share;
pub mod state;
pub mod timing;
pub mod worker;

use leptos::prelude::*;
use plots::FreqUnit;
use share::{SharedModel, SharedState};

/// Placeholder "error" of a panel whose computation waits for the first paint.
pub const PENDING: &str = "computing…";

/// A signal that turns true once the browser has painted the page (a zero timeout after the
/// first render): panels with heavy set-up wait for it so the first plot appears quickly.
pub fn after_first_paint() -> ReadSignal<bool> {
    use wasm_bindgen::JsCast;
    let (ready, set_ready) = signal(false);
    Effect::new(move |_| {
        // A frame callback runs just before the browser paints; a timeout set from it runs
        // after that paint.
        let later = move || {
            gloo::timers::callback::Timeout::new(0, move || set_ready.set(true)).forget();
        };
        let cb = wasm_bindgen::closure::Closure::once_into_js(later);
        let scheduled = web_sys::window()
            .and_then(|w| w.request_animation_frame(cb.unchecked_ref()).ok())
            .is_some();
        if !scheduled {
            set_ready.set(true);
        }
    });
    ready
}

/// A signal that is true while the element is on screen (any part of it in the viewport),
/// from an `IntersectionObserver`; always true where the browser has none. Panels gate their
/// recomputation on it, so a slider move re-simulates the plots a person can see and the rest
/// catch up when scrolled to.
pub fn on_screen(node: NodeRef<leptos::html::Section>) -> ReadSignal<bool> {
    use wasm_bindgen::JsCast;
    let (shown, set_shown) = signal(true);
    Effect::new(move |_| {
        let Some(el) = node.get() else { return };
        let cb = wasm_bindgen::closure::Closure::<dyn FnMut(js_sys::Array)>::new(
            move |entries: js_sys::Array| {
                for e in entries.iter() {
                    if let Ok(entry) = e.dyn_into::<web_sys::IntersectionObserverEntry>() {
                        set_shown.set(entry.is_intersecting());
                    }
                }
            },
        );
        if let Ok(obs) = web_sys::IntersectionObserver::new(cb.as_ref().unchecked_ref()) {
            obs.observe(&el);
            // The observer lives as long as the page (panels are never unmounted).
            cb.forget();
            std::mem::forget(obs);
        }
    });
    shown
}

/// A panel's inputs, taken over only once the page has painted and while the panel is on
/// screen: a memo over the returned signal recomputes for the plots a person can see, and an
/// off-screen panel catches up when scrolled to.
pub fn visible_inputs<K>(
    section: NodeRef<leptos::html::Section>,
    inputs: impl Fn() -> K + Send + Sync + 'static,
) -> RwSignal<Option<K>>
where
    K: Clone + PartialEq + Send + Sync + 'static,
{
    let ready = after_first_paint();
    let shown = on_screen(section);
    let key = RwSignal::new(None::<K>);
    Effect::new(move |_| {
        if ready.get() && shown.get() {
            let k = inputs();
            if key.with_untracked(|old| old.as_ref() != Some(&k)) {
                key.set(Some(k));
            }
        }
    });
    key
}

/// localStorage key of the saved work (the same text as a share link's fragment).
pub const STORAGE_KEY: &str = "foa-lab-state";

/// The state the panels share and a link or a reload restores, as signals provided to every
/// panel through the context.
#[derive(Clone, Copy)]
pub struct Shared {
    /// Plant damping coefficient, s⁻¹.
    pub damping: RwSignal<f64>,
    /// Frequency unit of the Bode plots.
    pub freq_unit: RwSignal<FreqUnit>,
    /// Length unit of the deflection plots.
    pub length_unit: RwSignal<plots::LengthUnit>,
    /// Cost function of the control panel.
    pub cost: RwSignal<String>,
    /// Decoupler of the control panel.
    pub decoupler: RwSignal<String>,
    /// Lead-lag coefficients.
    pub coeffs: RwSignal<[f64; 4]>,
    /// The last identified model.
    pub model: RwSignal<Option<SharedModel>>,
    /// The jig's model every loop panel uses (the model panel edits it).
    pub loop_model: RwSignal<model::ModelParams>,
}

impl Shared {
    fn new(s: &SharedState) -> Self {
        Self {
            damping: RwSignal::new(s.damping_coeff_per_s),
            freq_unit: RwSignal::new(if s.freq_unit == "rad" {
                FreqUnit::RadPerS
            } else {
                FreqUnit::Hz
            }),
            length_unit: RwSignal::new(if s.length_unit == "m" {
                plots::LengthUnit::M
            } else {
                plots::LengthUnit::Mm
            }),
            cost: RwSignal::new(s.cost.clone()),
            decoupler: RwSignal::new(s.decoupler.clone()),
            coeffs: RwSignal::new(s.coeffs),
            model: RwSignal::new(s.model.clone()),
            loop_model: RwSignal::new(s.loop_model.clone()),
        }
    }

    /// The shared state from the context, or a fresh default one (a panel used on its own).
    pub fn from_context() -> Self {
        use_context::<Shared>().unwrap_or_else(|| Self::new(&SharedState::default()))
    }

    /// The current values as a plain struct (tracked: an effect calling this re-runs on change).
    pub fn snapshot(&self) -> SharedState {
        SharedState {
            damping_coeff_per_s: self.damping.get(),
            freq_unit: match self.freq_unit.get() {
                FreqUnit::Hz => "hz".into(),
                FreqUnit::RadPerS => "rad".into(),
            },
            length_unit: self.length_unit.get().symbol().into(),
            cost: self.cost.get(),
            decoupler: self.decoupler.get(),
            coeffs: self.coeffs.get(),
            model: self.model.get(),
            loop_model: self.loop_model.get(),
        }
    }
}

/// The control panel's loop evaluated once for every panel that shows it: the control panel's
/// read-outs and step plot, the analysis panel's poles and phase portrait.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopEval {
    /// Model, cost function, decoupler and coefficients this was computed for.
    pub key: LoopKey,
    /// The tuner of that setup (its template loop and spec).
    pub tuner: sim_core::tune::Tuner,
    /// Metrics, poles and cost of the coefficients.
    pub evaluation: sim_core::tune::Evaluation,
    /// The step-disturbance response (deflections and control currents); `None` for an
    /// unstable loop.
    pub trajectory: Option<sim_core::tune::Trajectory>,
}

impl LoopEval {
    /// Evaluates the loop of a model, cost, decoupler and coefficients.
    pub fn compute(key: &LoopKey) -> Result<Self, String> {
        let tuner = panels::control::tuner(&key.model, &key.cost, &key.decoupler)?;
        let (evaluation, trajectory) = tuner
            .evaluate_with_trajectory(&key.coeffs)
            .map_err(|e| e.to_string())?;
        Ok(Self {
            key: key.clone(),
            tuner,
            evaluation,
            trajectory,
        })
    }
}

/// What a loop evaluation depends on.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopKey {
    /// The jig's model.
    pub model: model::ModelParams,
    /// Cost function name.
    pub cost: String,
    /// Decoupler name.
    pub decoupler: String,
    /// Lead-lag coefficients.
    pub coeffs: [f64; 4],
}

impl LoopKey {
    /// The key of the thesis's model (the default).
    pub fn thesis(cost: &str, decoupler: &str, coeffs: &[f64; 4]) -> Self {
        Self {
            model: model::ModelParams::thesis(),
            cost: cost.into(),
            decoupler: decoupler.into(),
            coeffs: *coeffs,
        }
    }
}

impl Shared {
    /// The current [`LoopKey`] (tracked).
    pub fn loop_key(&self) -> LoopKey {
        LoopKey {
            model: self.loop_model.get(),
            cost: self.cost.get(),
            decoupler: self.decoupler.get(),
            coeffs: self.coeffs.get(),
        }
    }
}

/// The shared [`LoopEval`] memo, provided through the context.
#[derive(Clone, Copy)]
pub struct SharedLoop(pub Memo<Result<LoopEval, String>>);

impl SharedLoop {
    fn new(shared: Shared) -> Self {
        Self(Memo::new(move |_| {
            let key = shared.loop_key();
            timing::timed("loop", || LoopEval::compute(&key))
        }))
    }

    /// The memo from the context, or a fresh one over [`Shared::from_context`].
    pub fn from_context() -> Self {
        use_context::<SharedLoop>().unwrap_or_else(|| Self::new(Shared::from_context()))
    }
}

fn storage() -> Option<web_sys::Storage> {
    web_sys::window().and_then(|w| w.local_storage().ok().flatten())
}

/// The state to start from: a link's fragment first (then removed from the address bar, so a
/// reload shows the latest work), else the saved work, else the defaults; with a message when
/// something could not be read.
fn initial_state() -> (SharedState, Option<String>) {
    let window = web_sys::window();
    let hash = window
        .as_ref()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default();
    if hash.len() > 1 {
        if let Some(w) = &window {
            if let Ok(h) = w.history() {
                let path = w.location().pathname().unwrap_or_default();
                let search = w.location().search().unwrap_or_default();
                let _ = h.replace_state_with_url(
                    &wasm_bindgen::JsValue::NULL,
                    "",
                    Some(&format!("{path}{search}")),
                );
            }
        }
        return match share::decode(&hash) {
            Ok(s) => (s, Some("Opened the shared state from the link.".into())),
            Err(e) => (
                SharedState::default(),
                Some(format!(
                    "This link could not be opened: {e}. Showing the defaults."
                )),
            ),
        };
    }
    match storage().and_then(|s| s.get_item(STORAGE_KEY).ok().flatten()) {
        Some(saved) => match share::decode(&saved) {
            Ok(s) => (s, None),
            Err(e) => (
                SharedState::default(),
                Some(format!(
                    "Your saved work could not be read ({e}); starting from the defaults."
                )),
            ),
        },
        None => (SharedState::default(), None),
    }
}

/// The header bar: copy a link to the current state; messages about opened links.
#[component]
fn ShareBar(shared: Shared, message: Option<String>) -> impl IntoView {
    let fragment = Memo::new(move |_| share::encode(&shared.snapshot()));
    // Keep the work: every change is saved as the same text a link carries, a quarter second
    // after the last change (a slider drag writes once, not on every move).
    let pending = StoredValue::new_local(None::<gloo::timers::callback::Timeout>);
    Effect::new(move |_| {
        let f = fragment.get();
        let save = gloo::timers::callback::Timeout::new(250, move || {
            if let Some(s) = storage() {
                let _ = s.set_item(STORAGE_KEY, &f);
            }
        });
        // Replacing the pending timeout cancels it.
        pending.set_value(Some(save));
    });
    // Leaving the page writes at once whatever is still pending.
    if let Some(w) = web_sys::window() {
        let flush = wasm_bindgen::closure::Closure::<dyn FnMut()>::new(move || {
            if let Some(s) = storage() {
                let _ = s.set_item(STORAGE_KEY, &fragment.get_untracked());
            }
        });
        use wasm_bindgen::JsCast;
        let _ = w.add_event_listener_with_callback("pagehide", flush.as_ref().unchecked_ref());
        flush.forget();
    }
    let url = RwSignal::new(String::new());
    let copied = RwSignal::new(None::<String>);
    let copy = move |_| {
        let Some(w) = web_sys::window() else { return };
        let loc = w.location();
        let base = format!(
            "{}{}",
            loc.origin().unwrap_or_default(),
            loc.pathname().unwrap_or_default()
        );
        let link = format!("{base}#{}", fragment.get_untracked());
        url.set(link.clone());
        let _ = w.navigator().clipboard().write_text(&link);
        copied.set(Some(format!(
            "Link copied ({} characters); it is also in the box to copy by hand.",
            link.len()
        )));
    };
    let is_error = message.as_deref().is_some_and(|m| m.contains("could not"));
    view! {
        <div class="share">
            <button data-testid="share-copy" on:click=copy>"Copy link"</button>
            <input
                data-testid="share-url"
                aria-label="Link to the current state"
                readonly=true
                prop:value=move || url.get()
            />
            <span data-testid="share-status" role="status">{move || copied.get().unwrap_or_default()}</span>
            {message.map(|m| {
                let class = if is_error { "error" } else { "note" };
                view! { <p class=class role="alert" data-testid="link-message">{m}</p> }
            })}
        </div>
    }
}

/// The whole page.
#[component]
pub fn App() -> impl IntoView {
    let (initial, message) = initial_state();
    let shared = Shared::new(&initial);
    provide_context(shared);
    provide_context(SharedLoop::new(shared));
    view! {
        <header class="top">
            <h1>"FOA Lab"</h1>
            <p class="tagline">
                "Model, identify and control a two-axis fibre-optic accelerometer analogue."
            </p>
            <ShareBar shared=shared message=message />
        </header>
        <main>
            <panels::plant::PlantPanel />
            <panels::model::ModelPanel />
            <panels::beam::BeamPanel />
            <panels::jig::JigPanel />
            <panels::identify::IdentifyPanel />
            <panels::decouple::DecouplePanel />
            <panels::control::ControlPanel />
            <panels::analysis::AnalysisPanel />
            <panels::accelerometer::AccelerometerPanel />
            <panels::reproduction::ReproductionPanel />
        </main>
        <footer>
            <p>
                "Equation numbers refer to the thesis “Modelling, System Identification and Control of a Fibre Optic Accelerometer”."
            </p>
        </footer>
    }
}

/// Entry point for the browser build.
pub fn run() {
    console_error_panic_hook::set_once();
    leptos::mount::mount_to_body(App);
}
