//! FOA Lab front end: Leptos components by panel, domain state in plain structs, derived
//! values as memos, plots drawn by the generic functions in [`plots`].

pub mod crash;
pub mod export;
pub mod format;
pub mod header;
pub mod html;
pub mod lab;
pub mod math;
pub mod nav;

pub mod panels;
pub mod plots;
pub mod pointer;
pub mod share;
pub mod state;
pub mod storage;
pub mod timing;
pub mod worker;
pub mod worker_client;
pub mod workflow;

use leptos::prelude::*;
use plots::FreqUnit;
use share::{Edit, SharedModel, SharedState};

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
    pub cost: RwSignal<sim_core::control::CostKind>,
    /// Decoupler of the control panel.
    pub decoupler: RwSignal<sim_core::jig::DecouplerChoice>,
    /// Lead-lag coefficients.
    pub coeffs: RwSignal<[f64; 4]>,
    /// The last identified model.
    pub model: RwSignal<Option<SharedModel>>,
    /// The jig's model every loop panel uses (the model panel edits it).
    pub loop_model: RwSignal<sim_core::jig::JigModel>,
}

impl Shared {
    fn new(s: &SharedState) -> Self {
        Self {
            damping: RwSignal::new(s.damping_coeff_per_s),
            freq_unit: RwSignal::new(s.freq_unit),
            length_unit: RwSignal::new(s.length_unit),
            cost: RwSignal::new(s.cost),
            decoupler: RwSignal::new(s.decoupler),
            coeffs: RwSignal::new(s.coeffs),
            model: RwSignal::new(s.model.clone()),
            loop_model: RwSignal::new(s.loop_model.clone()),
        }
    }

    /// The shared state from the context, or a fresh default one (a panel used on its own).
    pub fn from_context() -> Self {
        use_context::<Shared>().unwrap_or_else(|| Self::new(&SharedState::default()))
    }

    /// Applies a user's change if it passes the same checks a link's state must pass
    /// ([`SharedState::apply`]); otherwise nothing changes and the message says why.
    pub fn apply(&self, edit: Edit) -> Result<(), String> {
        let mut next = untrack(|| self.snapshot());
        next.apply(edit)?;
        self.set_all(&next);
        Ok(())
    }

    /// Sets every signal whose value differs from `s` (an unchanged one wakes nothing).
    fn set_all(&self, s: &SharedState) {
        fn put<T: PartialEq + Send + Sync + 'static>(sig: RwSignal<T>, v: T) {
            if sig.with_untracked(|old| *old != v) {
                sig.set(v);
            }
        }
        put(self.damping, s.damping_coeff_per_s);
        put(self.freq_unit, s.freq_unit);
        put(self.length_unit, s.length_unit);
        put(self.cost, s.cost);
        put(self.decoupler, s.decoupler);
        put(self.coeffs, s.coeffs);
        put(self.model, s.model.clone());
        put(self.loop_model, s.loop_model.clone());
    }

    /// The current values as a plain struct (tracked: an effect calling this re-runs on change).
    pub fn snapshot(&self) -> SharedState {
        SharedState {
            damping_coeff_per_s: self.damping.get(),
            freq_unit: self.freq_unit.get(),
            length_unit: self.length_unit.get(),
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
    /// The tuner of that setup (its template loop and spec), shared with the memo that built
    /// it: a coefficient move reuses it.
    pub tuner: std::sync::Arc<sim_core::control::tune::Tuner>,
    /// Metrics, poles and cost of the coefficients.
    pub evaluation: sim_core::control::tune::Evaluation,
    /// The step-disturbance response (deflections and control currents); `None` for an
    /// unstable loop.
    pub trajectory: Option<sim_core::control::tune::Trajectory>,
}

impl LoopEval {
    /// Evaluates the loop of a model, cost, decoupler and coefficients.
    pub fn compute(key: &LoopKey) -> Result<Self, String> {
        let tuner = lab::tuner(&key.model, key.cost, key.decoupler)?;
        Self::with_tuner(std::sync::Arc::new(tuner), key)
    }

    /// Evaluates `key`'s coefficients with the tuner already built for its model, cost and
    /// decoupler.
    pub fn with_tuner(
        tuner: std::sync::Arc<sim_core::control::tune::Tuner>,
        key: &LoopKey,
    ) -> Result<Self, String> {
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
    pub model: sim_core::jig::JigModel,
    /// Cost function.
    pub cost: sim_core::control::CostKind,
    /// Decoupler.
    pub decoupler: sim_core::jig::DecouplerChoice,
    /// Lead-lag coefficients.
    pub coeffs: [f64; 4],
}

impl LoopKey {
    /// The key of the thesis's model (the default).
    pub fn thesis(
        cost: sim_core::control::CostKind,
        decoupler: sim_core::jig::DecouplerChoice,
        coeffs: &[f64; 4],
    ) -> Self {
        Self {
            model: sim_core::jig::JigModel::thesis(),
            cost,
            decoupler,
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
        // The tuner (plant, decoupler, loop template) depends on the model, cost and decoupler
        // only: a coefficient move re-evaluates the loop without rebuilding it.
        let tuner = Memo::new(move |_| {
            let (model, cost, decoupler) = (
                shared.loop_model.get(),
                shared.cost.get(),
                shared.decoupler.get(),
            );
            timing::timed("tuner", || lab::tuner(&model, cost, decoupler)).map(std::sync::Arc::new)
        });
        Self(Memo::new(move |_| {
            let key = shared.loop_key();
            let tuner = tuner.get()?;
            timing::timed("loop", || LoopEval::with_tuner(tuner, &key))
        }))
    }

    /// The memo from the context, or a fresh one over [`Shared::from_context`].
    pub fn from_context() -> Self {
        use_context::<SharedLoop>().unwrap_or_else(|| Self::new(Shared::from_context()))
    }
}

/// The whole page: the header, the step navigation with the summary bar, the welcome, then
/// the panels and the exercises. Each panel names its steps in a static `data-steps`; the
/// stylesheet shows those of `<main data-step>` (one reactive attribute for the page, so the
/// wasm carries no wrapper per panel). Every panel stays mounted: a hidden one is off
/// screen, so it stops recomputing and catches up when shown.
#[component]
pub fn App() -> impl IntoView {
    let start = header::start_from_address();
    let shared = Shared::new(&start.state);
    provide_context(shared);
    provide_context(SharedLoop::new(shared));
    let guide = nav::Guide {
        step: RwSignal::new(nav::first_step(start.anchor.as_deref())),
        welcome: RwSignal::new(start.first_open),
    };
    provide_context(guide);
    nav::follow_address(guide, start.anchor.clone());
    view! {
        <header class="top">
            <h1>"FOA Lab"</h1>
            <p class="tagline">
                "Model, identify and control a two-axis fibre-optic accelerometer analogue."
            </p>
            <header::ShareBar shared=shared start=start />
            <nav::StepNav guide=guide shared=shared />
        </header>
        <nav::Welcome guide=guide shared=shared />
        <main id="steps" role="tabpanel" data-step=move || guide.step.get().id()
            aria-labelledby=move || format!("nav-{}", guide.step.get().id())>
            <panels::plant::PlantPanel />
            <panels::beam::BeamPanel />
            <panels::identify::IdentifyPanel />
            <panels::model::ModelPanel />
            <panels::decouple::DecouplePanel />
            <panels::control::ControlPanel />
            <panels::analysis::AnalysisPanel />
            <panels::bench::BenchPanel />
            <panels::accelerometer::AccelerometerPanel />
            <panels::jig::JigPanel />
            <panels::reproduction::ReproductionPanel />
            <nav::TryThis />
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
    crash::install();
    leptos::mount::mount_to_body(App);
}
