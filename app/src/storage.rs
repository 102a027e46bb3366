//! Saved work: what is kept where, and the rules that keep it.
//!
//! - `foa-lab-state` holds the work (the same text as a share link's fragment). It is written
//!   only after the user changes something: opening the page, a link, or a damaged link
//!   writes nothing.
//! - `foa-lab-state-previous` holds the work that was saved when a link was opened. The page
//!   offers "Restore your previous work" for as long as it is there.
//! - `foa-lab-state-unreadable` keeps saved text this build cannot read at all, instead of
//!   letting the next save overwrite it.
//!
//! The rules ([`start`]) are plain functions over a [`Store`], so they are tested natively;
//! [`LocalStore`] is the browser's localStorage behind that trait.

use crate::share::{self, Decoded, Fragment, SharedState};

/// The work.
pub const STORAGE_KEY: &str = "foa-lab-state";
/// The work saved before a link was opened.
pub const PREVIOUS_KEY: &str = "foa-lab-state-previous";
/// Saved text that could not be read, kept aside.
pub const UNREADABLE_KEY: &str = "foa-lab-state-unreadable";

/// Why something could not be stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StoreError {
    /// The browser gives the page no storage (blocked by a setting or a private mode).
    Blocked,
    /// The storage is full.
    Full,
    /// Any other refusal, with the browser's words.
    Other(String),
}

impl StoreError {
    /// A sentence for the page.
    pub fn message(&self) -> String {
        match self {
            StoreError::Blocked => {
                "Not saved: this browser does not let the page keep work (local storage is blocked). Use Copy link to keep it.".into()
            }
            StoreError::Full => {
                "Not saved: the browser's storage for this page is full. Free some space (or use Copy link) to keep your work.".into()
            }
            StoreError::Other(e) => format!("Not saved: the browser refused to store the work ({e})."),
        }
    }
}

/// Key–value storage (localStorage in the browser, a map in tests).
pub trait Store {
    /// The value at `key`, if any.
    fn get(&self, key: &str) -> Result<Option<String>, StoreError>;
    /// Writes `value` at `key`.
    fn set(&self, key: &str, value: &str) -> Result<(), StoreError>;
    /// Removes `key`.
    fn remove(&self, key: &str);
}

/// How a message about the start should look.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tone {
    /// Information.
    Note,
    /// Something could not be read or kept.
    Problem,
}

/// What the page starts from.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    /// The state to show.
    pub state: SharedState,
    /// What happened, for the header (empty on an ordinary visit).
    pub messages: Vec<(Tone, String)>,
    /// A place on the page the address pointed at (`#ctl-title`).
    pub anchor: Option<String>,
    /// Whether the address held a state link (then removed from the address bar).
    pub from_link: bool,
    /// Whether storage could not be read at all.
    pub storage_error: Option<StoreError>,
    /// Save the state at once: a link opened where no work was saved (nothing is
    /// overwritten, and a reload keeps what the link showed).
    pub save_now: bool,
    /// A first visit: no link, no saved work (readable or not) and storage that answers. The
    /// page offers its guided starts.
    pub first_open: bool,
}

fn dropped_note(what: &str, d: &Decoded) -> Option<(Tone, String)> {
    (!d.dropped.is_empty()).then(|| {
        (
            Tone::Problem,
            format!(
                "{what}: kept everything except {} — {}.",
                if d.dropped.len() == 1 {
                    "one field".to_string()
                } else {
                    format!("{} fields", d.dropped.len())
                },
                d.dropped.join("; ")
            ),
        )
    })
}

/// The saved work, read (and set aside if unreadable).
fn saved_work(
    store: &dyn Store,
    messages: &mut Vec<(Tone, String)>,
) -> Result<Option<SharedState>, StoreError> {
    let Some(text) = store.get(STORAGE_KEY)? else {
        return Ok(None);
    };
    match share::decode(&text) {
        Ok(d) => {
            messages.extend(dropped_note("Your saved work", &d));
            Ok(Some(d.state))
        }
        Err(e) => {
            let kept = store.set(UNREADABLE_KEY, &text).is_ok();
            messages.push((
                Tone::Problem,
                format!(
                    "Your saved work could not be read ({e}); {}starting from the defaults.",
                    if kept {
                        format!("it is kept aside under the key “{UNREADABLE_KEY}”, ")
                    } else {
                        String::new()
                    }
                ),
            ));
            Ok(None)
        }
    }
}

/// Decides what the page starts from, given the address's fragment and the store. Writes
/// only to keep work safe: the saved work is copied to [`PREVIOUS_KEY`] when a link is
/// opened, and unreadable saved text to [`UNREADABLE_KEY`]. [`STORAGE_KEY`] is never written.
pub fn start(hash: &str, store: &dyn Store) -> Start {
    let mut messages = Vec::new();
    let mut anchor = None;
    let mut from_link = false;
    let mut link_state = None;
    match share::classify(hash) {
        Fragment::Empty => {}
        Fragment::Anchor(a) => anchor = Some(a.to_string()),
        Fragment::State(f) => {
            from_link = true;
            match share::decode(f) {
                Ok(d) => {
                    messages.push((Tone::Note, "Opened the shared state from the link.".into()));
                    messages.extend(dropped_note("The link", &d));
                    link_state = Some(d.state);
                }
                Err(e) => messages.push((
                    Tone::Problem,
                    format!("This link could not be opened: {e}."),
                )),
            }
        }
    }
    let (saved, storage_error) = match saved_work(store, &mut messages) {
        Ok(s) => (s, None),
        Err(e) => (None, Some(e)),
    };
    let save_now = link_state.is_some() && saved.is_none() && storage_error.is_none();
    let first_open =
        !from_link && saved.is_none() && storage_error.is_none() && messages.is_empty();
    let state = match (link_state, saved) {
        (Some(link), Some(saved)) => {
            if link != saved {
                // The saved work stays where it is until the user changes something; a copy
                // is kept for "Restore your previous work" beyond that.
                if let Ok(Some(t)) = store.get(STORAGE_KEY) {
                    let _ = store.set(PREVIOUS_KEY, &t);
                }
            }
            link
        }
        (Some(link), None) => link,
        (None, Some(saved)) => {
            // Work kept for restore that is the same as the work shown offers nothing.
            if previous(store).as_ref() == Some(&saved) {
                store.remove(PREVIOUS_KEY);
            }
            if from_link {
                messages.push((
                    Tone::Note,
                    "Your saved work is shown; it has not been changed.".into(),
                ));
            }
            saved
        }
        (None, None) => {
            if from_link {
                messages.push((Tone::Note, "Showing the defaults.".into()));
            }
            SharedState::default()
        }
    };
    Start {
        state,
        messages,
        anchor,
        from_link,
        storage_error,
        save_now,
        first_open,
    }
}

/// The work kept under [`PREVIOUS_KEY`], if it is there and readable.
pub fn previous(store: &dyn Store) -> Option<SharedState> {
    let text = store.get(PREVIOUS_KEY).ok().flatten()?;
    share::decode(&text).ok().map(|d| d.state)
}

thread_local! {
    /// The latest work not yet written (a change inside the save delay), for a crash to flush.
    static PENDING: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Records the work waiting to be saved (`None` once written).
pub fn pending_for_crash(fragment: Option<String>) {
    PENDING.with(|p| {
        if let Ok(mut p) = p.try_borrow_mut() {
            *p = fragment;
        }
    });
}

/// Writes the work still waiting, if any (the crash banner's promise); true when the work is
/// in storage afterwards.
pub fn flush_for_crash() -> bool {
    let pending = PENDING.with(|p| p.try_borrow().ok().and_then(|p| p.clone()));
    match pending {
        Some(f) => LocalStore.set(STORAGE_KEY, &f).is_ok(),
        None => true,
    }
}

/// The browser's localStorage as a [`Store`].
pub struct LocalStore;

#[cfg(target_arch = "wasm32")]
fn local_storage() -> Result<web_sys::Storage, StoreError> {
    web_sys::window()
        .ok_or(StoreError::Blocked)?
        .local_storage()
        .map_err(|_| StoreError::Blocked)?
        .ok_or(StoreError::Blocked)
}

#[cfg(target_arch = "wasm32")]
fn store_error(e: wasm_bindgen::JsValue) -> StoreError {
    // Read the exception's name as a property: it may come from another realm, where a type
    // check on DOMException fails.
    let field = |k: &str| {
        js_sys::Reflect::get(&e, &k.into())
            .ok()
            .and_then(|v| v.as_string())
            .unwrap_or_default()
    };
    match field("name").as_str() {
        "QuotaExceededError" | "NS_ERROR_DOM_QUOTA_REACHED" => StoreError::Full,
        "SecurityError" => StoreError::Blocked,
        _ => {
            let m = field("message");
            StoreError::Other(if m.is_empty() { format!("{e:?}") } else { m })
        }
    }
}

#[cfg(target_arch = "wasm32")]
impl Store for LocalStore {
    fn get(&self, key: &str) -> Result<Option<String>, StoreError> {
        local_storage()?.get_item(key).map_err(store_error)
    }
    fn set(&self, key: &str, value: &str) -> Result<(), StoreError> {
        local_storage()?.set_item(key, value).map_err(store_error)
    }
    fn remove(&self, key: &str) {
        if let Ok(s) = local_storage() {
            let _ = s.remove_item(key);
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
impl Store for LocalStore {
    fn get(&self, _key: &str) -> Result<Option<String>, StoreError> {
        Err(StoreError::Blocked)
    }
    fn set(&self, _key: &str, _value: &str) -> Result<(), StoreError> {
        Err(StoreError::Blocked)
    }
    fn remove(&self, _key: &str) {}
}

/// A map as a [`Store`], for tests (and a page whose storage is blocked: nothing persists).
#[derive(Debug, Default)]
pub struct MemoryStore {
    map: std::cell::RefCell<std::collections::BTreeMap<String, String>>,
    /// When set, every write fails with this.
    pub refuse_writes: Option<StoreError>,
}

impl Store for MemoryStore {
    fn get(&self, key: &str) -> Result<Option<String>, StoreError> {
        Ok(self.map.borrow().get(key).cloned())
    }
    fn set(&self, key: &str, value: &str) -> Result<(), StoreError> {
        if let Some(e) = &self.refuse_writes {
            return Err(e.clone());
        }
        self.map.borrow_mut().insert(key.into(), value.into());
        Ok(())
    }
    fn remove(&self, key: &str) {
        self.map.borrow_mut().remove(key);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::share::encode;

    fn work() -> SharedState {
        SharedState {
            cost: sim_core::control::CostKind::Itae,
            coeffs: [25.0, 1000.0, 48.0, 3.0],
            ..SharedState::default()
        }
    }

    fn store_with(work: &SharedState) -> MemoryStore {
        let s = MemoryStore::default();
        s.set(STORAGE_KEY, &encode(work)).unwrap();
        s
    }

    #[test]
    fn damaged_links_and_anchors_show_the_saved_work_and_write_nothing() {
        let good = encode(&SharedState::default());
        for hash in [
            "#v1.garbage".to_string(),
            "#ctl-title".into(),
            format!("#{}", &good[..good.len() / 2]),
            "#v1.AAAAAAAAAAAAAAAAAAAA".into(),
            "".into(),
        ] {
            let store = store_with(&work());
            let s = start(&hash, &store);
            assert_eq!(s.state, work(), "{hash}");
            assert_eq!(store.get(STORAGE_KEY).unwrap(), Some(encode(&work())));
            assert_eq!(store.get(PREVIOUS_KEY).unwrap(), None, "{hash}");
            if hash == "#ctl-title" {
                assert_eq!(s.anchor.as_deref(), Some("ctl-title"));
                assert!(s.messages.is_empty(), "{:?}", s.messages);
            }
            if hash.starts_with("#v1") {
                assert!(s
                    .messages
                    .iter()
                    .any(|(t, m)| *t == Tone::Problem && m.contains("could not be opened")));
            }
        }
    }

    #[test]
    fn only_a_first_visit_offers_the_guided_starts() {
        let empty = MemoryStore::default();
        assert!(start("", &empty).first_open);
        // A step's deep link is still a first visit.
        assert!(start("#control", &empty).first_open);
        assert!(!start("", &store_with(&work())).first_open);
        assert!(!start(&format!("#{}", encode(&work())), &empty).first_open);
        assert!(!start("#v1.garbage", &empty).first_open);
        let unreadable = MemoryStore::default();
        unreadable.set(STORAGE_KEY, "not a state").unwrap();
        assert!(!start("", &unreadable).first_open);
    }

    #[test]
    fn a_good_link_keeps_the_saved_work_for_restore() {
        let store = store_with(&work());
        let theirs = SharedState {
            cost: sim_core::control::CostKind::Ise,
            ..SharedState::default()
        };
        let s = start(&format!("#{}", encode(&theirs)), &store);
        assert_eq!(s.state, theirs);
        assert!(s.from_link);
        // Saved work untouched, and a copy for restore.
        assert_eq!(store.get(STORAGE_KEY).unwrap(), Some(encode(&work())));
        assert_eq!(previous(&store), Some(work()));
        assert!(!start(&format!("#{}", encode(&theirs)), &store).save_now);
        // Reopening the page without the link (nothing changed): the saved work, and nothing
        // left to restore.
        let s = start("", &store);
        assert_eq!(s.state, work());
        assert_eq!(previous(&store), None);
        // The same link as the saved work offers nothing to restore.
        let store = store_with(&work());
        start(&format!("#{}", encode(&work())), &store);
        assert_eq!(previous(&store), None);
        // A link in a fresh profile is saved at once (a reload keeps it).
        let fresh = MemoryStore::default();
        assert!(start(&format!("#{}", encode(&theirs)), &fresh).save_now);
    }

    #[test]
    fn unreadable_saved_work_is_set_aside_not_lost() {
        let store = MemoryStore::default();
        store.set(STORAGE_KEY, "v1.this-is-not-deflate").unwrap();
        let s = start("", &store);
        assert_eq!(s.state, SharedState::default());
        assert_eq!(
            store.get(UNREADABLE_KEY).unwrap().as_deref(),
            Some("v1.this-is-not-deflate")
        );
        assert!(s.messages[0].1.contains(UNREADABLE_KEY));
    }

    #[test]
    fn a_saved_state_with_one_bad_field_keeps_the_rest() {
        let mut bad = work();
        bad.coeffs[0] = 2e6; // what an old build let through
        let store = store_with(&bad);
        let s = start("", &store);
        assert_eq!(s.state.cost, sim_core::control::CostKind::Itae);
        assert_eq!(s.state.coeffs, SharedState::default().coeffs);
        assert!(
            s.messages.iter().any(|(_, m)| m.contains("coeffs")),
            "{:?}",
            s.messages
        );
    }
}
