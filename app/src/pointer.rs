//! Read-out of the values under the pointer on a plot. Each plot function returns the
//! [`ChartMap`]s of what it drew; a panel keeps them in a [`Pointer`] and hands its canvas's
//! pointer events to it, and the read-out line below the plots shows the axes' values there.

use crate::format::sig;
use crate::plots::{ChartMap, Charts};
use leptos::prelude::*;
use wasm_bindgen::JsCast;

/// The chart under canvas pixel (`px`, `py`) and the data point there, if any.
pub fn locate(charts: &[ChartMap], px: f64, py: f64) -> Option<(usize, f64, f64)> {
    charts
        .iter()
        .enumerate()
        .find_map(|(k, c)| c.data_at(px, py).map(|(x, y)| (k, x, y)))
}

/// The read-out's text: each axis's description and its value there.
pub fn describe(map: &ChartMap, x: f64, y: f64) -> String {
    format!(
        "{} = {}, {} = {}",
        map.desc.0,
        sig(x, 5),
        map.desc.1,
        sig(y, 5)
    )
}

/// The pixel of `canvas` under a pointer event, in the canvas's own pixels (the canvas may be
/// drawn smaller than its size by CSS).
fn canvas_pixel(ev: &web_sys::PointerEvent) -> Option<(f64, f64)> {
    let canvas: web_sys::HtmlCanvasElement = ev.target()?.dyn_into().ok()?;
    let r = canvas.get_bounding_client_rect();
    if r.width() <= 0.0 || r.height() <= 0.0 {
        return None;
    }
    Some((
        (f64::from(ev.client_x()) - r.left()) * f64::from(canvas.width()) / r.width(),
        (f64::from(ev.client_y()) - r.top()) * f64::from(canvas.height()) / r.height(),
    ))
}

/// A panel's read-out line: what is under the pointer on any of its plots.
#[derive(Clone, Copy)]
pub struct Readout {
    at: RwSignal<Option<(String, f64, f64)>>,
}

impl Default for Readout {
    fn default() -> Self {
        Self::new()
    }
}

impl Readout {
    /// Empty.
    pub fn new() -> Self {
        Self {
            at: RwSignal::new(None),
        }
    }

    /// A [`Pointer`] for one of the panel's canvases.
    pub fn pointer(&self) -> Pointer {
        Pointer {
            charts: RwSignal::new(Vec::new()),
            at: self.at,
            on_drag: None,
        }
    }

    /// The read-out line (`data-x`, `data-y` hold the exact values).
    pub fn view(&self, testid: &'static str) -> impl IntoView {
        let at = self.at;
        view! {
            <p class="pointer" data-testid=testid
                data-x=move || at.get().map(|a| a.1.to_string()).unwrap_or_default()
                data-y=move || at.get().map(|a| a.2.to_string()).unwrap_or_default()>
                {move || at.get().map(|a| a.0).unwrap_or_else(|| "Point at a plot to read its values.".into())}
            </p>
        }
    }
}

/// One canvas's charts, reporting to its panel's [`Readout`].
#[derive(Clone, Copy)]
pub struct Pointer {
    charts: RwSignal<Charts>,
    at: RwSignal<Option<(String, f64, f64)>>,
    /// Called with each pointer event of a drag (the button pressed, then each move while
    /// it is held), for a plot a person drags on.
    on_drag: Option<Callback<web_sys::PointerEvent>>,
}

impl Pointer {
    /// Keeps the charts a drawing returned (an error keeps the old ones and is passed on).
    pub fn keep<E>(&self, drawn: Result<Charts, E>) -> Result<(), E> {
        let charts = drawn?;
        if self.charts.with_untracked(|c| c != &charts) {
            self.charts.set(charts);
        }
        Ok(())
    }

    /// The charts as JSON, for the canvas's `data-charts` attribute (what the browser tests
    /// point at).
    pub fn charts_json(&self) -> String {
        self.charts
            .with(|c| serde_json::to_string(c).unwrap_or_default())
    }

    /// Handles a pointer moving over the canvas.
    pub fn moved(&self, ev: web_sys::PointerEvent) {
        let found = canvas_pixel(&ev).and_then(|(px, py)| {
            self.charts.with_untracked(|cs| {
                locate(cs, px, py).map(|(k, x, y)| (describe(&cs[k], x, y), x, y))
            })
        });
        self.at.set(found);
    }

    /// The data point under a pointer event on this canvas and the chart's pixels per unit
    /// on each axis (for distances as the eye sees them), if it is inside a chart.
    pub fn data_under(&self, ev: &web_sys::PointerEvent) -> Option<((f64, f64), (f64, f64))> {
        let (px, py) = canvas_pixel(ev)?;
        self.charts.with_untracked(|cs| {
            let (k, x, y) = locate(cs, px, py)?;
            let m = &cs[k];
            let per = |p: (f64, f64), v: (f64, f64)| ((p.1 - p.0) / (v.1 - v.0)).abs();
            Some(((x, y), (per(m.px, m.x), per(m.py, m.y))))
        })
    }

    /// The same pointer, its canvas handing drags to `on_drag`.
    pub fn with_drag(self, on_drag: Callback<web_sys::PointerEvent>) -> Self {
        Self {
            on_drag: Some(on_drag),
            ..self
        }
    }

    /// Handles the pointer leaving the canvas.
    pub fn left(&self) {
        self.at.set(None);
    }

    /// The plot's canvas, reporting the pointer to this read-out: `data-draws` counts its
    /// redraws, `data-charts` holds its chart maps.
    pub fn canvas(
        self,
        node: NodeRef<leptos::html::Canvas>,
        testid: &'static str,
        (width, height): (u32, u32),
        label: &'static str,
        draws: ReadSignal<u32>,
    ) -> impl IntoView {
        let drag = self.on_drag;
        view! {
            <canvas node_ref=node data-testid=testid
                data-draws=move || draws.get().to_string()
                data-charts=move || self.charts_json()
                style=drag.map(|_| "touch-action: none; cursor: crosshair")
                on:pointerdown=move |ev| {
                    if let Some(cb) = drag {
                        if let Some(t) = ev.target().and_then(|t| t.dyn_into::<web_sys::Element>().ok()) {
                            let _ = t.set_pointer_capture(ev.pointer_id());
                        }
                        cb.run(ev);
                    }
                }
                on:pointermove=move |ev| {
                    if let Some(cb) = drag.filter(|_| ev.buttons() & 1 == 1) {
                        cb.run(ev.clone());
                    }
                    self.moved(ev)
                }
                on:pointerleave=move |_| self.left()
                width=width.to_string() height=height.to_string()
                aria-label=move || self.charts.with(|c| alt_text(label, c))></canvas>
        }
    }
}

/// A plot's text alternative: what it shows and, once drawn, each chart's axes with the
/// ranges drawn ("…; magnitude (dB) −160 to 20 over frequency (Hz) 0.1 to 200").
pub fn alt_text(label: &str, charts: &[ChartMap]) -> String {
    let mut s = label.to_string();
    for c in charts {
        s += &format!(
            "; {} {} to {} over {} {} to {}",
            c.desc.1,
            sig(c.y.0, 3),
            sig(c.y.1, 3),
            c.desc.0,
            sig(c.x.0, 3),
            sig(c.x.1, 3)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plot_reads_as_its_axes_and_ranges() {
        let m = ChartMap {
            px: (0.0, 1.0),
            py: (1.0, 0.0),
            x: (0.0, 10.0),
            y: (-2.5, 23.456),
            x_log: false,
            desc: ("time (s)".into(), "tip X (mm)".into()),
        };
        assert_eq!(alt_text("Step response", &[]), "Step response");
        assert_eq!(
            alt_text("Step response", &[m]),
            "Step response; tip X (mm) -2.50 to 23.5 over time (s) 0 to 10.0"
        );
    }

    #[test]
    fn a_log_axis_reads_geometrically() {
        let m = ChartMap {
            px: (100.0, 500.0),
            py: (300.0, 20.0),
            x: (0.1, 1000.0),
            y: (-40.0, 20.0),
            x_log: true,
            desc: ("frequency (Hz)".into(), "magnitude (dB)".into()),
        };
        // Halfway across four decades is the middle decade.
        let (x, y) = m.data_at(300.0, 160.0).unwrap();
        assert!((x - 10.0).abs() < 1e-9, "{x}");
        assert!((y + 10.0).abs() < 1e-9, "{y}");
        assert!(m.data_at(99.0, 160.0).is_none());
    }
}
