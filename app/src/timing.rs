//! Redraw timing read-out: the last duration and the 95th percentile over a window.

use std::collections::VecDeque;

/// Milliseconds since page load, from the browser's high-resolution clock (0 outside a
/// browser).
pub fn now_ms() -> f64 {
    #[cfg(target_arch = "wasm32")]
    {
        thread_local! {
            // The clock, looked up once (each part of an update reads it twice).
            static CLOCK: Option<web_sys::Performance> =
                web_sys::window().and_then(|w| w.performance());
        }
        CLOCK.with(|c| c.as_ref().map(|p| p.now()).unwrap_or(0.0))
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        0.0
    }
}

thread_local! {
    static PARTS: std::cell::RefCell<Vec<(&'static str, f64)>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Runs `f`, adding its duration under `name` to the breakdown of the current update.
pub fn timed<R>(name: &'static str, f: impl FnOnce() -> R) -> R {
    let t0 = now_ms();
    let r = f();
    let dt = now_ms() - t0;
    PARTS.with(|p| p.borrow_mut().push((name, dt)));
    r
}

/// Takes the breakdown collected since the last call, as "name ms, …" (summed by name).
pub fn take_breakdown() -> String {
    let parts = PARTS.with(|p| std::mem::take(&mut *p.borrow_mut()));
    let mut sums: Vec<(&'static str, f64)> = Vec::new();
    for (n, v) in parts {
        match sums.iter_mut().find(|(m, _)| *m == n) {
            Some(s) => s.1 += v,
            None => sums.push((n, v)),
        }
    }
    sums.iter()
        .map(|(n, v)| format!("{n} {v:.1}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Resolves after every reactive effect that the current update wakes, directly or through
/// other effects, has run: Leptos runs effects as tasks on wasm-bindgen's microtask queue;
/// each resolved-promise await puts this task at the back of that queue, behind the effects
/// woken before it. Four rounds cover the deepest chain here (coefficients → an on-screen
/// panel taking over its inputs → its memo → its plot).
pub async fn after_effects() {
    for _ in 0..4 {
        let _ = wasm_bindgen_futures::JsFuture::from(js_sys::Promise::resolve(
            &wasm_bindgen::JsValue::NULL,
        ))
        .await;
    }
}

/// A rolling window of redraw durations in milliseconds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RedrawStats {
    window: VecDeque<f64>,
}

/// How many redraws the percentile covers.
pub const WINDOW: usize = 200;

impl RedrawStats {
    /// Records one duration.
    pub fn push(&mut self, ms: f64) {
        if !ms.is_finite() || ms < 0.0 {
            return;
        }
        if self.window.len() == WINDOW {
            self.window.pop_front();
        }
        self.window.push_back(ms);
    }

    /// Most recent duration.
    pub fn last(&self) -> Option<f64> {
        self.window.back().copied()
    }

    /// Number of recorded durations.
    pub fn count(&self) -> usize {
        self.window.len()
    }

    /// 95th percentile (nearest-rank).
    pub fn p95(&self) -> Option<f64> {
        if self.window.is_empty() {
            return None;
        }
        let mut v: Vec<f64> = self.window.iter().copied().collect();
        v.sort_by(f64::total_cmp);
        let rank = ((0.95 * v.len() as f64).ceil() as usize).clamp(1, v.len());
        Some(v[rank - 1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p95_nearest_rank() {
        let mut s = RedrawStats::default();
        for k in 1..=100 {
            s.push(k as f64);
        }
        assert_eq!(s.p95(), Some(95.0));
        assert_eq!(s.last(), Some(100.0));
        s.push(f64::NAN);
        assert_eq!(s.count(), 100);
    }
}
