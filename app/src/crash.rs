//! A panic shows a banner instead of a dead page. The hook logs the panic to the console,
//! writes any work still waiting for its save delay, and puts a banner on the page with plain
//! DOM calls (the reactive system may be the thing that broke, and the wasm instance cannot
//! run again after the panic: the banner's Reload button is a plain HTML `onclick`).

/// Installs the panic hook (once, at start-up).
pub fn install() {
    std::panic::set_hook(Box::new(|info| {
        console_error_panic_hook::hook(info);
        let saved = crate::storage::flush_for_crash();
        show_banner(saved);
    }));
}

fn show_banner(saved: bool) {
    let Some(doc) = web_sys::window().and_then(|w| w.document()) else {
        return;
    };
    if doc.get_element_by_id("crash-banner").is_some() {
        return;
    }
    let Ok(banner) = doc.create_element("div") else {
        return;
    };
    banner.set_id("crash-banner");
    let _ = banner.set_attribute("class", "crash");
    let _ = banner.set_attribute("role", "alert");
    let _ = banner.set_attribute("data-testid", "crash-banner");
    let work = if saved {
        "your work is saved"
    } else {
        "your last change may not be saved"
    };
    banner.set_inner_html(&format!(
        "<strong>Something broke; {work}.</strong> The page has stopped responding to changes. \
         <button type=\"button\" data-testid=\"crash-reload\" onclick=\"location.reload()\">Reload</button>"
    ));
    if let Some(body) = doc.body() {
        let _ = body.insert_before(&banner, body.first_child().as_ref());
    }
}

/// Panics on purpose, so the banner can be tested in a real browser
/// (`window.wasmBindings.foa_debug_panic()`).
#[cfg(target_arch = "wasm32")]
#[wasm_bindgen::prelude::wasm_bindgen]
pub fn foa_debug_panic() {
    panic!("a panic asked for by foa_debug_panic (a test)");
}
