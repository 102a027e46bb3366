//! What the identification panel's two parts (single-axis and 2×2) share: reading a file the
//! user picked or a sample, and "Use as the plant" with its Undo stack and status. Both parts
//! import this; neither imports the other's module for it.

use crate::format::sig;
use crate::share::Edit;
use leptos::prelude::*;
use wasm_bindgen::JsCast;

pub(crate) async fn fetch_text(url: &str) -> Result<String, String> {
    let window = web_sys::window().ok_or("no window")?;
    let resp = wasm_bindgen_futures::JsFuture::from(window.fetch_with_str(url))
        .await
        .map_err(|_| format!("could not fetch {url}"))?;
    let resp: web_sys::Response = resp.dyn_into().map_err(|_| "not a response".to_string())?;
    if !resp.ok() {
        return Err(format!("{url}: HTTP {}", resp.status()));
    }
    let text = resp.text().map_err(|_| "no body".to_string())?;
    wasm_bindgen_futures::JsFuture::from(text)
        .await
        .ok()
        .and_then(|v| v.as_string())
        .ok_or_else(|| format!("{url}: the body is not text"))
}

/// The file a file input's `change` event carries, with the input cleared so that picking the
/// same file again (e.g. after fixing it) fires `change` again.
pub(crate) fn picked_file(ev: &leptos::ev::Event) -> Option<web_sys::File> {
    let input: web_sys::HtmlInputElement = ev.target()?.dyn_into().ok()?;
    let file = input.files()?.get(0)?;
    input.set_value("");
    Some(file)
}

/// The text of a file the user picked (files over the reader's limit are refused before
/// they are read).
pub(crate) async fn read_file(file: web_sys::File) -> Result<String, String> {
    let limit = sim_core::identify::data::MAX_FILE_BYTES as f64;
    if file.size() > limit {
        return Err(format!(
            "{} is {:.1} MB; files over {:.0} MB are refused",
            file.name(),
            file.size() / 1e6,
            limit / 1e6
        ));
    }
    wasm_bindgen_futures::JsFuture::from(file.text())
        .await
        .ok()
        .and_then(|v| v.as_string())
        .ok_or_else(|| format!("{} could not be read as text", file.name()))
}

/// "Use as the plant" for the panel's fits (one channel, both axes, or the 2×2): the plant
/// every loop panel uses, an Undo stack of the models before, and what happened.
#[derive(Clone, Copy)]
pub struct UseRecord {
    shared: crate::Shared,
    undo: RwSignal<Vec<(sim_core::jig::JigModel, sim_core::jig::DecouplerChoice)>>,
    /// The last use's message, or why it was refused.
    pub status: RwSignal<Option<Result<String, String>>>,
    /// Which part of the panel the last status belongs to ("ident" or "cross").
    last: RwSignal<&'static str>,
}

impl UseRecord {
    /// An empty record for the panel.
    pub(crate) fn new(shared: crate::Shared) -> Self {
        Self {
            shared,
            undo: RwSignal::new(Vec::new()),
            status: RwSignal::new(None),
            last: RwSignal::new("ident"),
        }
    }

    /// Makes `next` the plant. The decoupler follows the identified plant (eq 2.10) rather
    /// than the printed numbers; the model before goes on the Undo stack.
    pub fn adopt_from(self, part: &'static str, next: sim_core::jig::JigModel, message: String) {
        use sim_core::jig::DecouplerChoice;
        let before = self.shared.loop_model.get_untracked();
        let decoupler_before = self.shared.decoupler.get_untracked();
        let decoupler = if decoupler_before == DecouplerChoice::Printed {
            DecouplerChoice::Simple
        } else {
            decoupler_before
        };
        self.last.set(part);
        let applied = self.shared.apply(Edit::Preset(Box::new(next), decoupler));
        self.status.set(Some(applied.map(|()| {
            self.undo.update(|u| u.push((before, decoupler_before)));
            if decoupler != decoupler_before {
                format!("{message} The decoupler is now eq 2.10 from this plant.")
            } else {
                message
            }
        })));
    }

    /// [`UseRecord::adopt_from`] for the single-axis part.
    pub fn adopt(self, next: sim_core::jig::JigModel, message: String) {
        self.adopt_from("ident", next, message)
    }

    /// Puts the model before the last use back (the message shows in `part`).
    pub fn undo_last(self, part: &'static str) {
        self.last.set(part);
        let Some((m, d)) = self.undo.with_untracked(|u| u.last().cloned()) else {
            return;
        };
        match self.shared.apply(Edit::Preset(Box::new(m), d)) {
            Ok(()) => {
                self.undo.update(|u| {
                    u.pop();
                });
                self.status
                    .set(Some(Ok("The previous model is back.".into())));
            }
            Err(e) => self.status.set(Some(Err(e))),
        }
    }

    /// True when there is a model to go back to.
    pub fn can_undo(self) -> bool {
        !self.undo.with(Vec::is_empty)
    }

    /// The status of the last use if it belongs to `part` (its test ids are
    /// `{part}-use-status` and `{part}-use-unstable`), with a warning when the control
    /// panel's controller does not hold the plant now in use.
    pub fn status_view(self, part: &'static str) -> impl IntoView {
        let shared_loop = crate::SharedLoop::from_context().0;
        let mine = move || self.last.get() == part;
        // The largest closed-loop pole real part, when the loop is unstable.
        let unstable = move || {
            if !mine() || !self.status.with(|s| matches!(s, Some(Ok(_)))) {
                return None;
            }
            shared_loop.with(|l| {
                l.as_ref().ok().filter(|l| !l.evaluation.stable).map(|l| {
                    l.evaluation
                        .poles
                        .iter()
                        .map(|p| p.re)
                        .fold(f64::MIN, f64::max)
                })
            })
        };
        view! {
            {move || self.status.get().filter(|_| mine()).map(|s| match s {
                Ok(m) => view! { <p class="note" role="status" data-testid=format!("{part}-use-status")>{m}</p> }.into_any(),
                Err(e) => view! { <p class="error" role="alert" data-testid=format!("{part}-use-status")>{e}</p> }.into_any(),
            })}
            {move || unstable().map(|re| view! {
                <p class="error" role="alert" data-testid=format!("{part}-use-unstable")>
                    {format!("The control panel's controller does not hold this plant (a closed-loop pole at Re s = {} s⁻¹). ", sig(re, 4))}
                    <a href="#ctl-title">"Optimise it in the Control panel."</a>
                </p>
            })}
        }
    }
}
