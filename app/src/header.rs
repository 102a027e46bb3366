//! The header bar: copy a link to the current state, where the work is kept and whether it
//! was saved, "Restore your previous work" after a link replaced it, and a warning when
//! another tab saved newer work. The rules of what is kept are in [`crate::storage`].

use crate::share::{self, Edit};
use crate::storage::{self, LocalStore, Store, StoreError, Tone, PREVIOUS_KEY, STORAGE_KEY};
use crate::Shared;
use leptos::prelude::*;
use wasm_bindgen::JsCast;

/// Reads the address and the saved work ([`storage::start`]); a state link is removed from
/// the address bar (so a reload shows the latest work), an anchor is left in place.
pub fn start_from_address() -> storage::Start {
    let window = web_sys::window();
    let hash = window
        .as_ref()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default();
    let start = storage::start(&hash, &LocalStore);
    if start.from_link {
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
    }
    start
}

/// Whether the work reached storage.
#[derive(Debug, Clone, PartialEq, Eq)]
enum SaveState {
    /// Nothing changed since the page opened: nothing written.
    Unchanged,
    /// The last change is written.
    Saved,
    /// Writing failed.
    Failed(StoreError),
    /// Held back: another tab saved newer work and the user has not chosen.
    Held,
}

impl SaveState {
    fn tag(&self) -> &'static str {
        match self {
            SaveState::Unchanged => "unchanged",
            SaveState::Saved => "saved",
            SaveState::Failed(StoreError::Full) => "full",
            SaveState::Failed(StoreError::Blocked) => "blocked",
            SaveState::Failed(StoreError::Other(_)) => "failed",
            SaveState::Held => "held",
        }
    }
}

/// The header bar.
#[component]
pub fn ShareBar(shared: Shared, start: storage::Start) -> impl IntoView {
    let fragment = Memo::new(move |_| share::encode(&shared.snapshot()));
    let initial = fragment.get_untracked();
    let changed = StoredValue::new(false);
    let last_written = StoredValue::new(None::<String>);
    let save_state = RwSignal::new(match &start.storage_error {
        Some(e) => SaveState::Failed(e.clone()),
        None => SaveState::Unchanged,
    });
    // Newer work another tab saved (its text), while the user has not chosen.
    let other_tab = RwSignal::new(None::<String>);
    let previous_there = RwSignal::new(storage::previous(&LocalStore).is_some());
    let notice = RwSignal::new(None::<(Tone, String)>);

    let write = move |f: &str| {
        if other_tab.with_untracked(Option::is_some) {
            save_state.set(SaveState::Held);
            return;
        }
        match LocalStore.set(STORAGE_KEY, f) {
            Ok(()) => {
                last_written.set_value(Some(f.to_string()));
                storage::pending_for_crash(None);
                save_state.set(SaveState::Saved);
            }
            Err(e) => save_state.set(SaveState::Failed(e)),
        }
    };

    if start.save_now {
        write(&initial);
    }
    // Keep the work: a change is saved a quarter second after the last one (a slider drag
    // writes once). Nothing is written until the user changes something, so opening a page,
    // a link or a damaged link never overwrites saved work.
    let pending = StoredValue::new_local(None::<gloo::timers::callback::Timeout>);
    Effect::new(move |_| {
        let f = fragment.get();
        if !changed.get_value() && f == initial {
            return;
        }
        changed.set_value(true);
        storage::pending_for_crash(Some(f.clone()));
        let save = gloo::timers::callback::Timeout::new(250, move || write(&f));
        // Replacing the pending timeout cancels it.
        pending.set_value(Some(save));
    });
    if let Some(w) = web_sys::window() {
        // Leaving the page writes at once whatever is still pending.
        let flush = wasm_bindgen::closure::Closure::<dyn FnMut()>::new(move || {
            if changed.get_value() {
                write(&fragment.get_untracked());
            }
        });
        let _ = w.add_event_listener_with_callback("pagehide", flush.as_ref().unchecked_ref());
        flush.forget();
        // Another tab wrote: never overwrite its newer work silently.
        let on_storage = wasm_bindgen::closure::Closure::<dyn FnMut(web_sys::StorageEvent)>::new(
            move |e: web_sys::StorageEvent| match e.key().as_deref() {
                Some(STORAGE_KEY) => {
                    let Some(theirs) = e.new_value() else { return };
                    let ours = fragment.get_untracked();
                    if theirs != ours && last_written.with_value(|l| l.as_deref() != Some(&theirs))
                    {
                        other_tab.set(Some(theirs));
                    }
                }
                Some(PREVIOUS_KEY) | None => {
                    previous_there.set(storage::previous(&LocalStore).is_some());
                }
                _ => {}
            },
        );
        let _ = w.add_event_listener_with_callback("storage", on_storage.as_ref().unchecked_ref());
        on_storage.forget();
    }
    let restore = move |_| match storage::previous(&LocalStore) {
        Some(s) => match shared.apply(Edit::Whole(Box::new(s))) {
            Ok(()) => {
                LocalStore.remove(PREVIOUS_KEY);
                previous_there.set(false);
                notice.set(Some((Tone::Note, "Your previous work is back.".into())));
            }
            Err(e) => notice.set(Some((Tone::Problem, format!("Could not restore it: {e}")))),
        },
        None => {
            previous_there.set(false);
            notice.set(Some((
                Tone::Problem,
                "Your previous work is no longer there.".into(),
            )));
        }
    };
    let forget = move |_| {
        LocalStore.remove(PREVIOUS_KEY);
        previous_there.set(false);
    };
    let take_theirs = move |_| {
        let Some(text) = other_tab.get_untracked() else {
            return;
        };
        match share::decode(&text) {
            Ok(d) => {
                other_tab.set(None);
                last_written.set_value(Some(text));
                if let Err(e) = shared.apply(Edit::Whole(Box::new(d.state))) {
                    notice.set(Some((Tone::Problem, e)));
                }
            }
            Err(e) => {
                other_tab.set(None);
                notice.set(Some((
                    Tone::Problem,
                    format!("The other tab's work could not be read: {e}"),
                )));
            }
        }
    };
    let keep_mine = move |_| {
        other_tab.set(None);
        write(&fragment.get_untracked());
    };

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
    let class = |t: Tone| match t {
        Tone::Note => "note",
        Tone::Problem => "error",
    };
    let messages = start.messages.clone();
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
            <span data-testid="save-status" role="status" data-state=move || save_state.get().tag()
                class=move || if matches!(save_state.get(), SaveState::Failed(_)) { "save-status alert-bar" } else { "save-status" }>
                {move || match save_state.get() {
                    SaveState::Unchanged => String::new(),
                    SaveState::Saved => "Saved in this browser.".into(),
                    SaveState::Failed(e) => e.message(),
                    SaveState::Held => "Not saved: another tab has newer work (choose below).".into(),
                }}
            </span>
            {(!messages.is_empty()).then(|| {
                let is_problem = messages.iter().any(|(t, _)| *t == Tone::Problem);
                let text = messages.iter().map(|(_, m)| m.as_str()).collect::<Vec<_>>().join(" ");
                view! { <p class=if is_problem { "error" } else { "note" } role="alert" data-testid="link-message">{text}</p> }
            })}
            <Show when=move || previous_there.get()>
                <p class="note" data-testid="restore-offer">
                    "Your work from before this link is kept. "
                    <button data-testid="restore-previous" on:click=restore>"Restore your previous work"</button>
                    " "
                    <button data-testid="forget-previous" on:click=forget>"Forget it"</button>
                </p>
            </Show>
            <Show when=move || other_tab.with(Option::is_some)>
                <p class="alert-bar" role="alert" data-testid="other-tab">
                    "Another tab saved newer work. This tab holds its changes back until you choose: "
                    <button data-testid="other-tab-load" on:click=take_theirs>"Load the other tab's work"</button>
                    " "
                    <button data-testid="other-tab-keep" on:click=keep_mine>"Keep this tab's work"</button>
                </p>
            </Show>
            {move || notice.get().map(|(t, m)| view! { <p class=class(t) role="status" data-testid="header-notice">{m}</p> })}
        </div>
    }
}
