//! The analysis panel for the control panel's current controller: the X axis's loop gain
//! (with the Y loop closed) and its closed loop on a Bode plot with the margins marked, the
//! closed loop's poles and the loop's zeros, and the phase portrait of the tip's response to
//! the disturbance.

use crate::format::sig;
use crate::plots::Canvas;
use crate::plots::{
    draw_db_curves, draw_fan, draw_loop_bode, draw_nichols, draw_nyquist, draw_phase_portrait,
    draw_pole_zero, draw_root_locus, draw_two_series, LoopMarks,
};
use crate::pointer::Readout;
use crate::worker::{FromWorker, ToWorker};
use crate::worker_client::WorkerClient;
use leptos::html;
use leptos::prelude::*;
use plotters::prelude::IntoDrawingArea;
use plotters::style::RGBColor;
use sim_core::analysis::loop_shape::{
    locus_gains, nichols_m_contour, root_locus, LocusForm, LoopShape, MContour,
};
use sim_core::analysis::margins::Margins;
use sim_core::control::loop_analysis::{
    gang_of_four_on, LoopAnalysis, ResponseAnalysis, ResponseSpectra,
};
use sim_core::control::robust::{RobustReport, Spread};
use sim_core::lti::freq::logspace;
use sim_core::numerics::spectrum::SpectrumPlan;
use sim_core::{Bode, Complex64};

/// Points of the Bode grid (0.1 to 1000 rad/s).
pub const BODE_POINTS: usize = 400;

/// What the panel shows.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisView {
    /// L(s) of the X axis.
    pub open: Bode,
    /// L/(1 + L).
    pub closed: Bode,
    /// Margins of L.
    pub margins: Margins,
    /// Poles of the whole closed loop.
    pub poles: Vec<Complex64>,
    /// Zeros of L.
    pub zeros: Vec<Complex64>,
    /// Time responses after the disturbance: t (s), X and Y (mm), control currents of the X
    /// and Y coil pairs (A); empty for an unstable loop.
    pub responses: [Vec<f64>; 5],
    /// Largest control force k_F·|i_c| over the response, N (eqs 1.2, 4.13).
    pub peak_control_force_n: Option<f64>,
    /// The control forces k_F·i_c of the X and Y coil pairs over the response, N (eqs 4.13,
    /// 5.12); empty for an unstable loop.
    pub forces_n: [Vec<f64>; 2],
    /// L(jω) on the Bode grid as (Re, Im), for the Nyquist plot.
    pub nyquist: (Vec<f64>, Vec<f64>),
    /// Tip X (mm) and its velocity (mm/s) after the disturbance, for the phase portrait;
    /// empty for an unstable loop.
    pub portrait: (Vec<f64>, Vec<f64>),
}

/// The responses' spectra, computed in a worker ([`spectra_view`]): the FFT stays out of the
/// page's wasm (a 600 KB budget), and the plot follows a slider move by a worker's turn.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct SpectraView {
    /// Amplitude spectra of the X and Y responses (mean removed, Hann window) up to
    /// [`SPECTRUM_MAX_HZ`]: frequency (Hz), X and Y amplitudes (mm); empty when unstable.
    pub spectrum: [Vec<f64>; 3],
    /// Frequency of the X response's strongest spectral peak, Hz.
    pub peak_hz: Option<f64>,
}

/// The loop-shaping section's numbers (computed in a worker while the section is open).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShapingView {
    /// Ms, Mt and the disk margins of L.
    pub shape: LoopShape,
    /// The Gang of Four S, T, PS, CS on the Bode grid.
    pub gang: [Bode; 4],
    /// The gains of the root locus (k multiplies L).
    pub gains: Vec<f64>,
    /// The closed-loop poles of 1 + k·L = 0 at each gain.
    pub locus: Vec<Vec<Complex64>>,
    /// The range of the grid's gains over which every closed-loop pole is in the left
    /// half-plane, when k = 1 is among them (the run of stable gains around 1).
    pub stable_gains: Option<(f64, f64)>,
    /// Constant-|T| contours of the Nichols chart: (M in dB, polylines of (deg, dB)).
    pub contours: Vec<MContour>,
    /// What the locus of the X loop gain L is computed from (the page follows a drag with it).
    pub locus_form: LocusForm,
}

/// The loop at a gain multiplier k dragged to on the root locus.
#[derive(Debug, Clone, PartialEq)]
pub struct LocusPoint {
    /// k.
    pub gain: f64,
    /// The closed-loop poles of 1 + k·L = 0.
    pub poles: Vec<Complex64>,
}

impl LocusPoint {
    /// The poles of 1 + `gain`·L = 0 for the view's L.
    pub fn of(v: &ShapingView, gain: f64) -> Result<Self, String> {
        let poles = v.locus_form.poles(gain).map_err(|e| e.to_string())?;
        Ok(Self { gain, poles })
    }

    /// Poles in the right half-plane.
    pub fn unstable_poles(&self) -> usize {
        self.poles.iter().filter(|p| p.re >= 0.0).count()
    }

    /// The least damping ratio ζ = −Re p/|p| over the oscillatory poles (`None`: none).
    pub fn least_damping(&self) -> Option<f64> {
        self.poles
            .iter()
            .filter(|p| p.im.abs() > 1e-9 * p.norm())
            .map(|p| -p.re / p.norm())
            .min_by(f64::total_cmp)
    }
}

/// The |T| contours drawn on the Nichols chart, dB.
pub const M_CONTOURS_DB: [f64; 8] = [-12.0, -6.0, -3.0, -1.0, 0.0, 1.0, 3.0, 6.0];

/// Gains of the root locus.
pub const LOCUS_GAINS: usize = 41;

/// The loop-shaping view of the loop `le` evaluates, from its analysis `v` (L on the Bode
/// grid): sim-core's [`axis_loop_shape`] and the Gang of Four from L and C there.
pub fn loop_shaping(le: &crate::LoopEval, v: &AnalysisView) -> Result<ShapingView, String> {
    let e = |e: sim_core::SimError| e.to_string();
    let mut lp = le.tuner.template.clone();
    let c = le
        .tuner
        .spec
        .structure
        .controller(&le.key.coeffs)
        .map_err(e)?;
    lp.controllers = [c, c];
    let l = lp.axis_loop_gain(0).map_err(e)?;
    let shape = LoopShape::of_loop_gain(&l).map_err(e)?;
    let gains = locus_gains(LOCUS_GAINS);
    let locus = root_locus(&l, &gains).map_err(e)?;
    let stable: Vec<bool> = locus.iter().map(|p| p.iter().all(|z| z.re < 0.0)).collect();
    let stable_gains = gains
        .iter()
        .position(|k| *k == 1.0)
        .filter(|i| stable[*i])
        .map(|i| {
            let lo = (0..=i).rev().take_while(|j| stable[*j]).last().unwrap_or(i);
            let hi = (i..gains.len())
                .take_while(|j| stable[*j])
                .last()
                .unwrap_or(i);
            (gains[lo], gains[hi])
        });
    let (p0, p1) = v
        .open
        .phase_deg
        .iter()
        .filter(|p| p.is_finite())
        .fold((-180.0f64, -180.0f64), |(a, b), p| (a.min(*p), b.max(*p)));
    let phases = sim_core::lti::freq::linspace(p0 - 10.0, p1 + 10.0, 721);
    let contours = M_CONTOURS_DB
        .iter()
        .map(|m| {
            Ok(MContour {
                m_db: *m,
                lines: nichols_m_contour(10f64.powf(m / 20.0), &phases)?,
            })
        })
        .collect::<sim_core::Result<Vec<_>>>()
        .map_err(e)?;
    let ct = c.transfer_function().map_err(e)?;
    let gang = gang_of_four_on(&v.open.omega_rad_s, &v.nyquist, &ct).map_err(e)?;
    Ok(ShapingView {
        shape,
        gang,
        gains,
        locus,
        stable_gains,
        contours,
        locus_form: LocusForm::of(&l).map_err(e)?,
    })
}

/// Highest frequency of the spectrum plot, Hz (the 100 Hz sensor's Nyquist frequency).
pub const SPECTRUM_MAX_HZ: f64 = 50.0;

/// Amplitudes in dB re 1 unit (after `scale`), floored 120 dB below the largest so that a
/// zero (a perfectly decoupled axis) stays on the plot.
fn amplitude_db(a: &[f64], b: &[f64], scale: f64) -> (Vec<f64>, Vec<f64>) {
    let top = a
        .iter()
        .chain(b)
        .fold(0.0f64, |m, v| m.max(v.abs() * scale));
    let floor = if top > 0.0 { top * 1e-6 } else { 1e-300 };
    let db = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .map(|x| 20.0 * (x.abs() * scale).max(floor).log10())
            .collect()
    };
    (db(a), db(b))
}

thread_local! {
    /// The spectra's window and transform for the responses' length (the same move after
    /// move): made once, not per move.
    static PLAN: std::cell::RefCell<Option<SpectrumPlan>> = const { std::cell::RefCell::new(None) };
}

/// [`ResponseSpectra::of`] the deflections `x`, `y` (mm), with the kept plan when it fits.
fn spectra(x: &[f64], y: &[f64], dt_s: f64) -> sim_core::Result<ResponseSpectra> {
    PLAN.with_borrow_mut(|plan| {
        let plan = match plan.take() {
            Some(p) if ResponseSpectra::plan_fits(&p, x.len()) => plan.insert(p),
            _ => plan.insert(ResponseSpectra::plan(x.len())?),
        };
        ResponseSpectra::with_plan(plan, x, y, dt_s, SPECTRUM_MAX_HZ)
    })
}

/// The analysis of the control panel's setup and coefficients.
pub fn analyse(key: &crate::LoopKey) -> Result<AnalysisView, String> {
    analyse_loop(&crate::LoopEval::compute(key)?)
}

/// The analysis of an evaluated loop (shared with the control panel, so its evaluation and
/// step response are not computed twice): sim-core's [`LoopAnalysis`] of the X axis and
/// [`ResponseAnalysis`] and [`ResponseSpectra`] of the evaluation's response, with the
/// deflections in mm.
pub fn analyse_loop(le: &crate::LoopEval) -> Result<AnalysisView, String> {
    use crate::timing::timed;
    let e = |e: sim_core::SimError| e.to_string();
    let (tuner, coeffs) = (&le.tuner, &le.key.coeffs);
    let mut lp = tuner.template.clone();
    let c = tuner.spec.structure.controller(coeffs).map_err(e)?;
    lp.controllers = [c, c];
    let omega = logspace(-1.0, 3.0, BODE_POINTS);
    let la = timed("loop analysis", || LoopAnalysis::of_axis(&lp, 0, &omega)).map_err(e)?;
    let mm = |v: &[f64]| v.iter().map(|x| x * 1e3).collect::<Vec<f64>>();
    let kf = tuner.template.reading.force_per_control_current_n_per_a;
    let (mut portrait, mut responses, mut forces_n, mut peak_control_force_n) = Default::default();
    if let Some(tr) = &le.trajectory {
        let r = ResponseAnalysis::of(tr, kf);
        portrait = (mm(&r.portrait.0), mm(&r.portrait.1));
        if let Some(peak) = r.peak_control_force_n {
            let (ix, iy) = &tr.control_current_a;
            responses = [
                tr.t_s.clone(),
                mm(&tr.x_m),
                mm(&tr.y_m),
                ix.clone(),
                iy.clone(),
            ];
            forces_n = r.control_force_n;
            peak_control_force_n = Some(peak);
        }
    }
    Ok(AnalysisView {
        open: la.open,
        closed: la.closed,
        margins: la.margins,
        poles: le.evaluation.poles.clone(),
        zeros: la.zeros,
        responses,
        peak_control_force_n,
        forces_n,
        nyquist: la.nyquist,
        portrait,
    })
}

/// The spectra of the X and Y deflections `x_mm`, `y_mm` sampled every `dt_s` (what the
/// worker answers [`crate::worker::ToWorker::Spectra`] with); empty for fewer than 9 samples.
pub fn spectra_view(x_mm: &[f64], y_mm: &[f64], dt_s: f64) -> SpectraView {
    if x_mm.len() <= 8 {
        return SpectraView::default();
    }
    spectra(x_mm, y_mm, dt_s)
        .map(|s| SpectraView {
            spectrum: [s.freq_hz, s.x, s.y],
            peak_hz: s.x_peak_hz,
        })
        .unwrap_or_default()
}

/// The shaping view of `key`'s loop (what the worker computes for the section).
pub fn shaping_of(key: &crate::LoopKey) -> Result<ShapingView, String> {
    let le = crate::LoopEval::compute(key)?;
    loop_shaping(&le, &analyse_loop(&le)?)
}

/// A number with its exact value in `data-value` ("inf" for ∞), `unit` after it.
fn shape_cell(v: f64, unit: &str) -> String {
    if v.is_finite() {
        format!(
            "<td class=\"num\" data-value=\"{v}\">{}{unit}</td>",
            sig(v, 4)
        )
    } else {
        "<td class=\"num\" data-value=\"inf\">∞</td>".into()
    }
}

/// The uncertainty section's table: P(stable) and each figure's spread over the draws (the
/// worst, the 5th percentile on the bad side, the median), each row with a test id.
/// The Monte Carlo as shown: the report (its margins pending until both workers finish)
/// and the page's times from the request, ms.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustShown {
    /// The merged report.
    pub report: Box<RobustReport>,
    /// Until the report of every worker's curves came back from the merging worker.
    pub fan_ms: f64,
    /// Until the report with every margin came back (`None` while they are computed).
    pub total_ms: Option<f64>,
    /// The longest first stage inside a worker, ms (the rest of `fan_ms` is messages, the
    /// merge and waiting for a core).
    pub worker_ms: f64,
    /// When every worker's curves were in, before the merge, ms from the request.
    pub fans_in_ms: f64,
    /// Which request of the section's this answers (1, 2, …).
    pub request: u32,
}

/// The workers' answers to the latest request: each stage's shares, passed on to the merging
/// worker once all are in (the page never decodes them).
#[derive(Debug, Default)]
struct PartsInFlight {
    started_ms: f64,
    fan_ms: Option<f64>,
    fans: Vec<Option<serde_bytes::ByteBuf>>,
    full: Vec<Option<serde_bytes::ByteBuf>>,
    /// A merge of this request's shares was asked for and not answered yet.
    merging: bool,
    /// The longest first stage inside a worker, ms.
    worker_ms: f64,
    /// When every worker's curves were in, ms from the request.
    fans_in_ms: f64,
    /// Requests so far (this one's number).
    request: u32,
}

/// What a worker's answer asks the panel to do.
enum Next {
    /// Have the merging worker make the report of these shares.
    Merge(Vec<serde_bytes::ByteBuf>),
    /// Show this.
    Show(Result<RobustShown, String>),
}

impl PartsInFlight {
    fn start(&mut self, now_ms: f64) {
        let n = crate::lab::ROBUST_WORKERS;
        let request = self.request + 1;
        *self = PartsInFlight {
            request,
            started_ms: now_ms,
            fan_ms: None,
            fans: vec![None; n],
            full: vec![None; n],
            merging: false,
            worker_ms: 0.0,
            fans_in_ms: 0.0,
        };
    }

    /// Worker `i`'s message (`i` = [`crate::lab::ROBUST_WORKERS`] is the merging worker).
    fn heard(&mut self, i: usize, m: FromWorker) -> Option<Next> {
        let now = js_sys::Date::now();
        let full = match m {
            FromWorker::RobustFans(bytes, ms) => {
                self.worker_ms = self.worker_ms.max(ms);
                *self.fans.get_mut(i)? = Some(bytes);
                false
            }
            FromWorker::RobustDrawn(Ok(bytes)) => {
                *self.full.get_mut(i)? = Some(bytes);
                true
            }
            FromWorker::RobustDrawn(Err(e)) => return Some(Next::Show(Err(e))),
            FromWorker::Robustness(r) => {
                if !std::mem::take(&mut self.merging) {
                    return None; // an earlier request's report
                }
                return Some(Next::Show(r.map(|report| {
                    let fan_ms = *self.fan_ms.get_or_insert(now - self.started_ms);
                    let total_ms = (!report.margins_pending).then_some(now - self.started_ms);
                    RobustShown {
                        report,
                        fan_ms,
                        total_ms,
                        worker_ms: self.worker_ms,
                        fans_in_ms: self.fans_in_ms,
                        request: self.request,
                    }
                })));
            }
            _ => return None,
        };
        // The curves are merged once, before the margins (a late stage-one share after the
        // other worker's full one changes nothing).
        if !full && self.full.iter().any(Option::is_some) {
            return None;
        }
        let parts: Vec<serde_bytes::ByteBuf> = if full { &self.full } else { &self.fans }
            .iter()
            .cloned()
            .collect::<Option<_>>()?;
        self.merging = true;
        if !full {
            self.fans_in_ms = now - self.started_ms;
        }
        Some(Next::Merge(parts))
    }
}

fn robust_html(shown: &RobustShown) -> String {
    let (r, fan_ms) = (&shown.report, shown.fan_ms);
    let total = match shown.total_ms {
        Some(ms) => format!(
            "; the margins after <span data-testid=\"ana-robust-total-ms\" data-value=\"{ms}\">{} \
             ms</span>",
            sig(ms, 3)
        ),
        None => "; the margins are being computed".into(),
    };
    let mut h = format!(
        "<p>With the current controller and decoupler, <b data-testid=\"ana-robust-pstable\" \
         data-value=\"{}\">{} of {}</b> draws of the identified channels ({}) give a stable \
         loop (P = {}){}. The curves took <span data-testid=\"ana-robust-ms\" \
         data-value=\"{fan_ms}\" data-worker-ms=\"{}\" data-fans-in-ms=\"{}\" data-request=\"{}\">{} ms</span> in {} workers{total}.</p><table \
         data-testid=\"ana-robust-table\"><caption>Over the stable draws</caption><tr>\
         <th>figure</th><th>worst</th><th>5 %</th><th>median</th></tr>",
        r.p_stable,
        r.stable_draws,
        r.draws,
        r.channels
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", "),
        sig(r.p_stable, 3),
        if r.non_physical_draws > 0 {
            format!(
                ", {} of them not a string (ωn² ≤ 0 or c < 0)",
                r.non_physical_draws
            )
        } else {
            String::new()
        },
        shown.worker_ms,
        shown.fans_in_ms,
        shown.request,
        sig(fan_ms, 3),
        crate::lab::ROBUST_WORKERS,
    );
    let rows: [(&str, &str, Option<Spread>, &str); 5] = [
        ("ana-robust-gm", "gain margin", r.gain_margin_db, " dB"),
        ("ana-robust-pm", "phase margin", r.phase_margin_deg, "°"),
        (
            "ana-robust-disk",
            "balanced disk margin α",
            r.disk_alpha,
            "",
        ),
        ("ana-robust-ms-peak", "Ms = ‖S‖∞", r.ms, ""),
        (
            "ana-robust-band",
            "accelerometer bandwidth",
            r.bandwidth_hz,
            " Hz",
        ),
    ];
    for (id, name, s, unit) in rows {
        let cell = |v: f64| {
            if v.is_finite() {
                format!("<td class=\"num\">{}{unit}</td>", sig(v, 4))
            } else {
                "<td class=\"num\">∞</td>".into()
            }
        };
        h += &match s {
            Some(s) => format!(
                "<tr data-testid=\"{id}\" data-value=\"{}\"><td>{name}</td>{}{}{}</tr>",
                s.median,
                cell(s.worst),
                cell(s.p05),
                cell(s.median)
            ),
            None if r.margins_pending => format!(
                "<tr data-testid=\"{id}\"><td>{name}</td><td colspan=\"3\">computing…</td></tr>"
            ),
            None => {
                format!("<tr data-testid=\"{id}\"><td>{name}</td><td colspan=\"3\">—</td></tr>")
            }
        };
    }
    h + "</table>"
}

/// The root locus's read-out at the dragged gain (`data-value` k, `data-unstable` the poles
/// in the right half-plane, `data-zeta` the least damping).
fn locus_html(d: Option<&Result<LocusPoint, String>>) -> String {
    match d {
        None => "<span data-testid=\"ana-locus-k\" data-value=\"\">Drag along the locus (or move \
                 the slider) to see the poles at k·L (○).</span>"
            .into(),
        Some(Err(e)) => format!(
            "<span data-testid=\"ana-locus-k\" data-value=\"\" role=\"alert\">{}</span>",
            crate::html::esc(e)
        ),
        Some(Ok(d)) => {
            let zeta = d.least_damping();
            format!(
                "<span data-testid=\"ana-locus-k\" data-value=\"{}\" data-unstable=\"{}\" \
                 data-zeta=\"{}\">k = {} ({} dB): {}{}</span>",
                d.gain,
                d.unstable_poles(),
                zeta.map(|z| z.to_string()).unwrap_or_default(),
                sig(d.gain, 4),
                sig(20.0 * d.gain.log10(), 3),
                match d.unstable_poles() {
                    0 => "stable".to_string(),
                    n => format!("unstable, {n} pole(s) in the right half-plane"),
                },
                zeta.map(|z| format!(", least damping ζ = {}", sig(z, 3)))
                    .unwrap_or_default(),
            )
        }
    }
}

/// The loop-shaping table: Ms, Mt, the three disk margins and the root locus's stable
/// gains, each row with a test id.
fn shape_html(view: Option<&ShapingView>) -> String {
    let Some(v) = view else {
        return String::new();
    };
    let sh = &v.shape;
    let at = |w: Option<f64>| match w {
        Some(w) if w.is_finite() => format!(" at {} rad/s", sig(w, 4)),
        Some(_) => " as ω → ∞".into(),
        None => " (the closed loop is unstable)".into(),
    };
    let mut h = String::from(
        "<table data-testid=\"ana-shape\"><caption>Sensitivity peaks and disk margins of the X \
         loop (python-control's <code>disk_margins</code> conventions; a disk margin α \
         tolerates any simultaneous gain and phase change in its disk)</caption>\
         <tr><th>peak</th><th>value</th><th>where</th></tr>",
    );
    for (id, name, p) in [
        ("ana-ms", "Ms = ‖S‖∞", &sh.ms),
        ("ana-mt", "Mt = ‖T‖∞", &sh.mt),
    ] {
        h += &format!(
            "<tr data-testid=\"{id}\"><td>{name}</td>{}<td>{}</td></tr>",
            shape_cell(p.norm, ""),
            at(p.peak_omega_rad_s)
        );
    }
    h += "<tr><th>disk (skew σ)</th><th>α</th><th>gain range</th><th>gain margin</th><th>phase margin</th></tr>";
    for (id, name, d) in [
        ("ana-disk-t", "T-based (σ = −1)", &sh.disk[0]),
        ("ana-disk-balanced", "balanced (σ = 0)", &sh.disk[1]),
        ("ana-disk-s", "S-based (σ = 1)", &sh.disk[2]),
    ] {
        let (lo, hi) = d.gain_range;
        let hi = if hi.is_finite() {
            sig(hi, 4)
        } else {
            "∞".into()
        };
        h += &format!(
            "<tr data-testid=\"{id}\"><td>{name}</td>{}<td>{} … {hi}</td>{}{}</tr>",
            shape_cell(d.alpha, ""),
            sig(lo, 4),
            shape_cell(d.gain_margin_db, " dB"),
            shape_cell(d.phase_margin_deg, "°")
        );
    }
    h += &match v.stable_gains {
        Some((lo, hi)) => format!(
            "<tr data-testid=\"ana-locus-stable\" data-low=\"{lo}\" data-high=\"{hi}\"><td>root locus</td><td colspan=\"4\">stable for gain multipliers k from {} to {} of the grid 0.01…100</td></tr>",
            sig(lo, 3),
            sig(hi, 3)
        ),
        None => "<tr data-testid=\"ana-locus-stable\"><td>root locus</td><td colspan=\"4\">unstable at k = 1</td></tr>".into(),
    };
    h + "</table>"
}

/// The numbers the panel's read-outs show.
struct Readouts {
    margins: Margins,
    peak_control_force_n: Option<f64>,
    spectrum_peak_hz: Option<f64>,
}

fn db(v: f64) -> String {
    if v.is_finite() {
        format!("{} dB", sig(20.0 * v.log10(), 4))
    } else {
        "∞".into()
    }
}

/// The panel's read-out list (margins, force, spectrum peak, verdict); dashes without a loop.
fn readouts_html(v: Option<&Readouts>) -> String {
    use crate::html::Readout;
    let m = v.map(|v| &v.margins);
    let at = |w: Option<f64>| {
        w.map(|w| format!(" at {} rad/s", sig(w, 4)))
            .unwrap_or_default()
    };
    let value = |x: Option<f64>| x.map(|x| x.to_string());
    crate::html::readouts(&[
        Readout {
            label: "Gain margin",
            testid: "ana-gm",
            value: value(m.map(|m| m.gain_margin)),
            text: m
                .map(|m| format!("{}{}", db(m.gain_margin), at(m.gain_margin_omega_rad_s)))
                .unwrap_or_default(),
        },
        Readout {
            label: "Phase margin",
            testid: "ana-pm",
            value: value(m.map(|m| m.phase_margin_deg)),
            text: m
                .map(|m| {
                    if m.phase_margin_deg.is_finite() {
                        format!(
                            "{}°{}",
                            sig(m.phase_margin_deg, 4),
                            at(m.phase_margin_omega_rad_s)
                        )
                    } else {
                        "∞ (no gain crossover)".into()
                    }
                })
                .unwrap_or_default(),
        },
        Readout {
            label: "Delay margin",
            testid: "ana-dm",
            value: None,
            text: m
                .map(|m| {
                    if m.delay_margin_s.is_finite() {
                        format!("{} ms", sig(m.delay_margin_s * 1e3, 4))
                    } else {
                        "∞".into()
                    }
                })
                .unwrap_or_default(),
        },
        Readout {
            label: "Peak control force k_F·|i_c|",
            testid: "ana-peak-force-n",
            value: value(v.and_then(|v| v.peak_control_force_n)),
            text: v
                .and_then(|v| v.peak_control_force_n)
                .map(|f| format!("{} N", sig(f, 4)))
                .unwrap_or_default(),
        },
        Readout {
            label: "Strongest frequency in the X response",
            testid: "ana-spectrum-peak-hz",
            value: value(v.and_then(|v| v.spectrum_peak_hz)),
            text: v
                .and_then(|v| v.spectrum_peak_hz)
                .map(|f| format!("{} Hz", sig(f, 4)))
                .unwrap_or_default(),
        },
        Readout {
            label: "Closed loop (Nyquist)",
            testid: "ana-rhp",
            value: m.map(|m| m.closed_loop_rhp_poles.to_string()),
            text: m
                .map(|m| match m.closed_loop_rhp_poles {
                    0 => "stable".to_string(),
                    n => format!("unstable: {n} pole(s) in the right half-plane"),
                })
                .unwrap_or_default(),
        },
    ])
}

/// Bode, margins, pole-zero map and phase portrait of the current loop.
#[component]
pub fn AnalysisPanel() -> impl IntoView {
    let shared = crate::Shared::from_context();
    let shared_loop = crate::SharedLoop::from_context().0;
    let section = NodeRef::<html::Section>::new();
    let key = crate::visible_inputs(section, move || shared.loop_key());
    let analysis = Memo::new(move |_| {
        let Some(key) = key.get() else {
            return Err(crate::PENDING.to_string());
        };
        // The control panel's evaluation of the same setup when it has it (it always has,
        // but a mismatch is computed afresh rather than trusted).
        crate::timing::timed("analysis", || {
            shared_loop
                .with_untracked(|l| match l {
                    Ok(l) if l.key == key => Some(analyse_loop(l)),
                    _ => None,
                })
                .unwrap_or_else(|| analyse(&key))
        })
    });
    let bode_canvas = NodeRef::<html::Canvas>::new();
    let pz_canvas = NodeRef::<html::Canvas>::new();
    let pp_canvas = NodeRef::<html::Canvas>::new();
    let ny_canvas = NodeRef::<html::Canvas>::new();
    let xy_canvas = NodeRef::<html::Canvas>::new();
    let ic_canvas = NodeRef::<html::Canvas>::new();
    let sp_canvas = NodeRef::<html::Canvas>::new();
    let (draws, set_draws) = signal(0u32);
    let (plot_error, set_plot_error) = signal(None::<String>);
    let readout = Readout::new();
    let fc_canvas = NodeRef::<html::Canvas>::new();
    let gang_canvas = NodeRef::<html::Canvas>::new();
    let locus_canvas = NodeRef::<html::Canvas>::new();
    let nichols_canvas = NodeRef::<html::Canvas>::new();
    let (gang_draws, set_gang_draws) = signal(0u32);
    let [p_bode, p_pz, p_pp, p_ny, p_xy, p_ic, p_fc, p_sp, p_gang, p_locus, p_nichols, p_fan, p_lband, p_iband] =
        [(); 14].map(|_| readout.pointer());
    // Uncertainty from the model's own fit: 200 draws in a worker, asked while the section is
    // open, once the inputs have rested (a drag asks once, at its end).
    let robust_open = RwSignal::new(false);
    let robust = RwSignal::new(None::<Result<RobustShown, String>>);
    let robust_workers = StoredValue::new_local(Vec::<WorkerClient>::new());
    let robust_parts = StoredValue::new_local(PartsInFlight::default());
    let robust_pending = StoredValue::new_local(None::<gloo::timers::callback::Timeout>);
    Effect::new(move |_| {
        if !robust_open.get() {
            return;
        }
        let Some(k) = key.get() else { return };
        if robust_workers.with_value(Vec::is_empty) {
            // The draws are dealt to two workers, one a core (sim-core's `Part`); a third
            // merges their shares into the report.
            let clients: Option<Vec<WorkerClient>> = (0..=crate::lab::ROBUST_WORKERS)
                .map(|i| {
                    WorkerClient::spawn(
                        move |m| {
                            let next = robust_parts.try_update_value(|p| p.heard(i, m)).flatten();
                            match next {
                                Some(Next::Merge(parts)) => robust_workers.with_value(|w| {
                                    if let Some(merger) = w.get(crate::lab::ROBUST_WORKERS) {
                                        merger.send(ToWorker::MergeRobust(parts));
                                    }
                                }),
                                Some(Next::Show(shown)) => robust.set(Some(shown)),
                                None => {}
                            }
                        },
                        move |why| robust.set(Some(Err(why.message()))),
                    )
                })
                .collect();
            robust_workers.set_value(clients.unwrap_or_default());
        }
        if !robust_workers.with_value(|w| !w.is_empty() && w.iter().all(WorkerClient::usable)) {
            robust.set(Some(Err(
                "the draws run in Web Workers, which this page could not start".into(),
            )));
            return;
        }
        let ask = move || {
            robust_parts.update_value(|p| p.start(js_sys::Date::now()));
            robust_workers.with_value(|w| {
                for (i, w) in w.iter().take(crate::lab::ROBUST_WORKERS).enumerate() {
                    w.send(ToWorker::RobustPart {
                        model: Box::new(k.model.clone()),
                        decoupler: k.decoupler,
                        coeffs: k.coeffs,
                        part: sim_core::control::robust::Part {
                            index: i,
                            of: crate::lab::ROBUST_WORKERS,
                        },
                    });
                }
            })
        };
        robust_pending.set_value(Some(gloo::timers::callback::Timeout::new(150, ask)));
    });
    let fan_canvas = NodeRef::<html::Canvas>::new();
    let lband_canvas = NodeRef::<html::Canvas>::new();
    let iband_canvas = NodeRef::<html::Canvas>::new();
    let (robust_draws, set_robust_draws) = signal(0u32);
    Effect::new(move |_| {
        let unit = shared.freq_unit.get();
        let length = shared.length_unit.get();
        let (Some(fc), Some(lc), Some(ic)) =
            (fan_canvas.get(), lband_canvas.get(), iband_canvas.get())
        else {
            return;
        };
        robust.with(|r| {
            let Some(Ok(RobustShown { report: r, .. })) = r else {
                return;
            };
            let area = |c| {
                Canvas::new(c)
                    .map(|b| b.into_drawing_area())
                    .ok_or_else(|| "the browser gave no 2D context".to_string())
            };
            let scaled = |v: &[f64]| v.iter().map(|x| x * length.per_m()).collect::<Vec<_>>();
            let y_desc = format!("X deflection ({})", length.symbol());
            let res = p_fan
                .keep(area(fc).and_then(|a| {
                    draw_fan(
                        &a,
                        &r.fan.x,
                        (
                            &scaled(&r.fan.p05),
                            &scaled(&r.fan.median),
                            &scaled(&r.fan.p95),
                        ),
                        ("time (s)", &y_desc),
                        "median after the 0.03 N step",
                    )
                }))
                .and_then(|_| {
                    let lin =
                        |v: &[f64]| v.iter().map(|d| 10f64.powf(d / 20.0)).collect::<Vec<_>>();
                    let mut out = Ok(());
                    for (c, p, band, title) in [
                        (
                            lc,
                            p_lband,
                            &r.loop_gain_db,
                            "|L| of the X loop over the draws",
                        ),
                        (
                            ic,
                            p_iband,
                            &r.instrument_db,
                            "The accelerometer's |â/a| over the draws",
                        ),
                    ] {
                        let (lo, mid, hi) = (lin(&band.p05), lin(&band.median), lin(&band.p95));
                        out = out.and_then(|_| {
                            p.keep(area(c).and_then(|a| {
                                draw_db_curves(
                                    &a,
                                    (title, "magnitude (dB)"),
                                    &band.x,
                                    &[
                                        (&hi, RGBColor(150, 180, 230), "95 %"),
                                        (&mid, RGBColor(0, 90, 200), "median"),
                                        (&lo, RGBColor(150, 180, 230), "5 %"),
                                    ],
                                    unit,
                                )
                            }))
                        });
                    }
                    out
                });
            set_plot_error.set(res.err());
            set_robust_draws.update(|n| *n += 1);
        });
    });
    // The loop-shaping section: computed and drawn only while it is open (three H∞ norms and
    // a plot a move are more than the slider's frame can spare with every panel on screen).
    let shaping_open = RwSignal::new(false);
    let shaping = RwSignal::new(None::<Result<ShapingView, String>>);
    let shaping_worker = StoredValue::new_local(None::<WorkerClient>);
    Effect::new(move |_| {
        if !shaping_open.get() {
            return;
        }
        let Some(k) = key.get() else { return };
        if shaping_worker.with_value(Option::is_none) {
            let client = WorkerClient::spawn(
                move |m| {
                    if let FromWorker::Shaped(r) = m {
                        shaping.set(Some(r.map(|v| *v)));
                    }
                },
                move |why| shaping.set(Some(Err(why.message()))),
            );
            shaping_worker.set_value(client);
        }
        let sent = shaping_worker.with_value(|w| match w {
            Some(w) if w.usable() => {
                w.send(ToWorker::Shaping {
                    model: Box::new(k.model),
                    cost: k.cost,
                    decoupler: k.decoupler,
                    coeffs: k.coeffs,
                });
                true
            }
            _ => false,
        });
        if !sent {
            shaping.set(Some(Err(
                "loop shaping runs in a Web Worker, which this page could not start".into(),
            )));
        }
    });
    // A gain multiplier k dragged to on the root locus (or set by its slider): the loop's
    // poles at k·L, a what-if (the lead-lag of eq 4.4 has no gain of its own to change).
    let locus_k = RwSignal::new(None::<f64>);
    let locus_at = Memo::new(move |_| {
        let k = locus_k.get()?;
        shaping.with(|s| match s {
            Some(Ok(v)) => Some(LocusPoint::of(v, k)),
            _ => None,
        })
    });
    let drag_locus = move |ev: web_sys::PointerEvent| {
        let Some((at, weight)) = p_locus.data_under(&ev) else {
            return;
        };
        let k = shaping.with_untracked(|s| match s {
            Some(Ok(v)) => v
                .locus_form
                .gain_nearest(&v.gains, &v.locus, Complex64::new(at.0, at.1), weight)
                .ok(),
            _ => None,
        });
        if let Some(k) = k {
            locus_k.set(Some(k));
        }
    };
    let p_locus = p_locus.with_drag(Callback::new(drag_locus));
    Effect::new(move |_| {
        let unit = shared.freq_unit.get();
        let Some(gc) = gang_canvas.get() else { return };
        let (lc, nc) = (locus_canvas.get(), nichols_canvas.get());
        shaping.with(|s| {
            let Some(Ok(v)) = s else { return };
            let [gs, gt, gps, gcs] = &v.gang;
            let r = p_gang.keep(
                Canvas::new(gc)
                    .map(|b| b.into_drawing_area())
                    .ok_or_else(|| "the browser gave no 2D context".to_string())
                    .and_then(|a| {
                        draw_db_curves(
                            &a,
                            ("Gang of Four (PS in m/A, CS in A/m)", "magnitude (dB)"),
                            &gs.omega_rad_s,
                            &[
                                (&gs.mag, RGBColor(0, 90, 200), "S: disturbance → output"),
                                (&gt.mag, RGBColor(200, 80, 0), "T: noise → output"),
                                (&gps.mag, RGBColor(0, 140, 70), "PS: load → output"),
                                (&gcs.mag, RGBColor(120, 120, 120), "CS: noise → control"),
                            ],
                            unit,
                        )
                    }),
            );
            let r = r
                .and_then(|_| {
                    let c = lc.ok_or("no canvas for the root locus")?;
                    let area = Canvas::new(c)
                        .map(|b| b.into_drawing_area())
                        .ok_or("the browser gave no 2D context")?;
                    let one = v.gains.iter().position(|k| *k == 1.0).unwrap_or(0);
                    let now = v.locus.get(one).map(Vec::as_slice).unwrap_or(&[]);
                    locus_at.with(|d| {
                        let dragged = match d {
                            Some(Ok(d)) => d.poles.as_slice(),
                            _ => &[],
                        };
                        p_locus.keep(draw_root_locus(&area, &v.locus, now, dragged))
                    })
                })
                .and_then(|_| {
                    let c = nc.ok_or("no canvas for the Nichols chart")?;
                    let area = Canvas::new(c)
                        .map(|b| b.into_drawing_area())
                        .ok_or("the browser gave no 2D context")?;
                    analysis.with_untracked(|a| match a {
                        Ok(a) => p_nichols.keep(draw_nichols(
                            &area,
                            &a.open.phase_deg,
                            &a.open.mag_db,
                            &v.contours,
                        )),
                        Err(e) => Err(e.clone()),
                    })
                });
            set_plot_error.set(r.err());
            set_gang_draws.update(|n| *n += 1);
        });
    });
    // The view is read in place (a clone of it per reader would copy every curve).
    Effect::new(move |_| {
        analysis.track();
        let unit = shared.freq_unit.get();
        let length = shared.length_unit.get();
        let (Some(bc), Some(pc), Some(qc), Some(nc), Some(xc), Some(ic), Some(fc)) = (
            bode_canvas.get(),
            pz_canvas.get(),
            pp_canvas.get(),
            ny_canvas.get(),
            xy_canvas.get(),
            ic_canvas.get(),
            fc_canvas.get(),
        ) else {
            return;
        };
        analysis.with_untracked(|a| {
            let Ok(v) = a else { return };
            let area = |c: web_sys::HtmlCanvasElement| {
                Canvas::new(c)
                    .map(|b| b.into_drawing_area())
                    .ok_or_else(|| "the browser gave no 2D context".to_string())
            };
            let marks = LoopMarks {
                gain_crossover_rad_s: v.margins.phase_margin_omega_rad_s,
                phase_crossover_rad_s: v.margins.gain_margin_omega_rad_s,
            };
            // The view holds deflections in mm; the plots show them in the chosen unit.
            let k = length.per_m() / 1e3;
            let scaled = |v: &[f64]| v.iter().map(|x| x * k).collect::<Vec<f64>>();
            let u = length.symbol();
            use crate::timing::timed;
            let r = timed("bode plot", || {
                p_bode.keep(
                    area(bc).and_then(|a| draw_loop_bode(&a, &v.open, &v.closed, unit, &marks)),
                )
            })
            .and_then(|_| {
                timed("pole-zero plot", || {
                    p_pz.keep(area(pc).and_then(|a| draw_pole_zero(&a, &v.poles, &v.zeros)))
                })
            })
            .and_then(|_| {
                timed("portrait plot", || {
                    let (x, xd) = (scaled(&v.portrait.0), scaled(&v.portrait.1));
                    p_pp.keep(area(qc).and_then(|a| draw_phase_portrait(&a, &x, &xd, u)))
                })
            })
            .and_then(|_| {
                timed("nyquist plot", || {
                    p_ny.keep(area(nc).and_then(|a| draw_nyquist(&a, &v.nyquist.0, &v.nyquist.1)))
                })
            })
            .and_then(|_| {
                timed("response plots", || {
                    let [t, x, y, ix, iy] = &v.responses;
                    let desc = format!("tip deflection ({u})");
                    p_xy.keep(area(xc).and_then(|a| {
                        draw_two_series(
                            &a,
                            t,
                            &scaled(x),
                            &scaled(y),
                            ("time (s)", &desc),
                            ("X", "Y"),
                        )
                    }))?;
                    p_ic.keep(area(ic).and_then(|a| {
                        draw_two_series(
                            &a,
                            t,
                            ix,
                            iy,
                            ("time (s)", "control current (A)"),
                            ("i_c X", "i_c Y"),
                        )
                    }))?;
                    let [fx, fy] = &v.forces_n;
                    p_fc.keep(area(fc).and_then(|a| {
                        draw_two_series(
                            &a,
                            t,
                            fx,
                            fy,
                            ("time (s)", "control force k_F·i_c (N)"),
                            ("X", "Y"),
                        )
                    }))
                })
            });
            set_plot_error.set(r.err());
            set_draws.update(|n| *n += 1);
        });
    });
    // The spectra: the responses go to a worker once the loop has rested 120 ms (a drag asks
    // once, at its end, so its frames carry no spectrum work), and the answer is drawn here.
    let spectra = RwSignal::new(None::<SpectraView>);
    let spectra_worker = StoredValue::new_local(None::<WorkerClient>);
    let spectra_pending = StoredValue::new_local(None::<gloo::timers::callback::Timeout>);
    let (spectrum_draws, set_spectrum_draws) = signal(0u32);
    let (rested, set_rested) = signal(0u32);
    Effect::new(move |_| {
        analysis.track();
        let t = gloo::timers::callback::Timeout::new(120, move || set_rested.update(|n| *n += 1));
        spectra_pending.set_value(Some(t));
    });
    Effect::new(move |_| {
        rested.track();
        let request = analysis.with_untracked(|a| match a {
            Ok(v) if v.responses[0].len() > 8 => {
                let t = &v.responses[0];
                Some((v.responses[1].clone(), v.responses[2].clone(), t[1] - t[0]))
            }
            _ => None,
        });
        let Some((x_mm, y_mm, dt_s)) = request else {
            spectra.set(None);
            return;
        };
        if spectra_worker.with_value(Option::is_none) {
            let client = WorkerClient::spawn(
                move |m| {
                    if let FromWorker::Spectra(v) = m {
                        spectra.set(Some(*v));
                    }
                },
                move |why| set_plot_error.set(Some(why.message())),
            );
            spectra_worker.set_value(client);
        }
        spectra_worker.with_value(|w| match w {
            Some(w) if w.usable() => w.send(ToWorker::Spectra { x_mm, y_mm, dt_s }),
            _ => set_plot_error.set(Some(
                "the spectra are computed in a Web Worker, which this page could not start".into(),
            )),
        });
    });
    Effect::new(move |_| {
        let unit = shared.freq_unit.get();
        let length = shared.length_unit.get();
        let Some(sc) = sp_canvas.get() else { return };
        spectra.with(|v| {
            let Some(v) = v else { return };
            let [f, ax, ay] = &v.spectrum;
            let fx: Vec<f64> = f.iter().map(|f| unit.from_hz(*f)).collect();
            let (dx, dy) = amplitude_db(ax, ay, length.per_m() / 1e3);
            let desc = format!("amplitude (dB re 1 {})", length.symbol());
            let r = Canvas::new(sc)
                .map(|b| b.into_drawing_area())
                .ok_or_else(|| "the browser gave no 2D context".to_string())
                .and_then(|a| {
                    p_sp.keep(draw_two_series(
                        &a,
                        &fx,
                        &dx,
                        &dy,
                        (unit.label(), &desc),
                        ("X", "Y"),
                    ))
                });
            if let Err(e) = r {
                set_plot_error.set(Some(e));
            }
            set_spectrum_draws.update(|n| *n += 1);
        });
    });
    // What the read-outs show, without the curves.
    let ok = move || {
        analysis.with(|a| {
            a.as_ref().ok().map(|v| Readouts {
                margins: v.margins.clone(),
                peak_control_force_n: v.peak_control_force_n,
                spectrum_peak_hz: spectra.with(|s| s.as_ref().and_then(|s| s.peak_hz)),
            })
        })
    };
    let err = move || {
        analysis
            .with(|a| a.as_ref().err().cloned())
            .filter(|e| e != crate::PENDING)
            .or(plot_error.get())
    };
    view! {
        <section class="panel" data-steps="control analysis" aria-labelledby="ana-title" node_ref=section>
            <h2 id="ana-title">"Analysis"</h2>
            <p class="explain">
                "For the control panel's controller: the X axis's loop gain L = C·P (P from the "
                "controller's output to the tip, through the decoupler, coils and plant, with the Y "
                "loop closed) and the closed loop L/(1 + L). Gain and phase margins are found "
                "exactly at the crossings (MATLAB margin conventions); the verdict counts Nyquist "
                "encirclements, so it is right for open-loop-unstable loops. The pole-zero map "
                "shows the whole loop's poles (×) and L's zeros (○); the Nyquist plot is L(jω) with the critical point −1 (the closed loop is stable when the curve's encirclements of −1 match L's right-half-plane poles); the phase portrait is the "
                "tip's path in (x, ẋ) after the 0.03 N step; the time responses show both tips and the control "
                "currents and forces k_F·i_c that hold them; the spectrum is the responses' amplitude "
                "spectrum (FFT, Hann window, mean removed), whose peaks are the loop's lightly damped modes."
            </p>
            <Show when=move || err().is_some()>
                <p class="error" role="alert" data-testid="ana-error">{move || err().unwrap_or_default()}</p>
            </Show>
            <dl class="readouts" inner_html=move || readouts_html(ok().as_ref())></dl>
            <details data-testid="ana-shaping" on:toggle=move |ev| {
                let open = event_target::<web_sys::HtmlDetailsElement>(&ev).open();
                shaping_open.set(open);
            }>
                <summary>"Loop shaping: the Gang of Four, sensitivity peaks and disk margins"</summary>
                <p class="error" role="alert">{move || shaping.with(|s| s.as_ref().and_then(|r| r.as_ref().err().cloned())).unwrap_or_default()}</p>
                <div inner_html=move || shaping.with(|s| shape_html(s.as_ref().and_then(|r| r.as_ref().ok())))></div>
                <div class="plots">
                    {p_gang.canvas(gang_canvas, "ana-gang", (640, 380), "Gang of Four: S, T, PS and CS of the X loop", gang_draws)}
                    <figure class="locus">
                        {p_locus.canvas(locus_canvas, "ana-locus", (420, 420), "Root locus of the X loop against a gain multiplier: drag along it to see the poles at another gain", gang_draws)}
                        <figcaption>
                            <label>"gain multiplier k "
                                <input type="range" data-testid="ana-locus-k-slider" min="-2" max="2" step="0.01"
                                    aria-label="gain multiplier k, log scale from 0.01 to 100"
                                    prop:value=move || locus_k.get().unwrap_or(1.0).log10().to_string()
                                    on:input=move |ev| {
                                        if let Ok(v) = event_target_value(&ev).parse::<f64>() {
                                            locus_k.set(Some(10f64.powf(v)));
                                        }
                                    }/>
                            </label>
                            <button data-testid="ana-locus-reset" on:click=move |_| locus_k.set(None)>"k = 1"</button>
                            <span inner_html=move || locus_at.with(|d| locus_html(d.as_ref()))></span>
                        </figcaption>
                    </figure>
                    {p_nichols.canvas(nichols_canvas, "ana-nichols", (520, 420), "Nichols chart of the X loop with constant closed-loop gain contours", gang_draws)}
                </div>
            </details>
            <details data-testid="ana-robust" on:toggle=move |ev| {
                robust_open.set(event_target::<web_sys::HtmlDetailsElement>(&ev).open());
            }>
                <summary>"Uncertainty from your fit: 200 draws of the identified model"</summary>
                <div inner_html=move || robust.with(|r| match r {
                    None => "<p>Drawing…</p>".to_string(),
                    Some(Ok(shown)) => robust_html(shown),
                    Some(Err(e)) => format!("<p class=\"error\" role=\"alert\" data-testid=\"ana-robust-error\">{}</p>", crate::html::esc(e)),
                })></div>
                <div class="plots">
                    {p_fan.canvas(fan_canvas, "ana-robust-fan", (520, 300), "The X deflection after the disturbance: median and 5–95 % band over the draws", robust_draws)}
                    {p_lband.canvas(lband_canvas, "ana-robust-loop", (520, 300), "The X loop gain's 5th, 50th and 95th percentiles over the draws", robust_draws)}
                    {p_iband.canvas(iband_canvas, "ana-robust-instrument", (520, 300), "The accelerometer's response: 5th, 50th and 95th percentiles over the draws", robust_draws)}
                </div>
            </details>
            <div class="plots">
                {p_bode.canvas(bode_canvas, "ana-bode", (640, 420), "Bode plot of the loop gain and the closed loop, with margins", draws)}
                {p_pz.canvas(pz_canvas, "ana-pz", (420, 420), "Pole-zero map", draws)}
                {p_xy.canvas(xy_canvas, "ana-xy", (520, 300), "Tip deflections X and Y after the disturbance", draws)}
                {p_ic.canvas(ic_canvas, "ana-currents", (520, 300), "Control currents of the X and Y coil pairs after the disturbance", draws)}
                {p_fc.canvas(fc_canvas, "ana-forces", (520, 300), "Control forces of the X and Y coil pairs after the disturbance", draws)}
                {p_ny.canvas(ny_canvas, "ana-nyquist", (420, 420), "Nyquist plot of the loop gain with the critical point −1", draws)}
                {p_pp.canvas(pp_canvas, "ana-portrait", (420, 420), "Phase portrait of the tip", draws)}
                {p_sp.canvas(sp_canvas, "ana-spectrum", (520, 300), "Amplitude spectra of the X and Y responses", spectrum_draws)}
            </div>
            {readout.view("ana-pointer")}
        </section>
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_start_controller_is_analysed_consistently() {
        let v = analyse(&crate::LoopKey::thesis(
            sim_core::control::CostKind::Iae,
            sim_core::jig::DecouplerChoice::Printed,
            &crate::lab::START,
        ))
        .unwrap();
        assert_eq!(v.open.omega_rad_s.len(), BODE_POINTS);
        // The X response's spectral peak is a lightly damped closed-loop mode.
        let tr0 = &v.responses[0];
        let sv = spectra_view(&v.responses[1], &v.responses[2], tr0[1] - tr0[0]);
        let [f, ax, ay] = &sv.spectrum;
        assert!(f.len() == ax.len() && f.len() == ay.len() && f.len() > 100);
        assert!(*f.last().unwrap() <= SPECTRUM_MAX_HZ);
        let peak = sv.peak_hz.unwrap();
        let nearest = v
            .poles
            .iter()
            .filter(|p| p.im > 0.0 && -p.re / p.norm() < 0.3)
            .map(|p| (p.im / std::f64::consts::TAU - peak).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 0.1,
            "peak {peak} Hz is {nearest} Hz from any light mode"
        );
        let (dx, dy) = amplitude_db(ax, ay, 1.0);
        assert!(dx.iter().chain(&dy).all(|d| d.is_finite()));
        let stable = v.poles.iter().all(|p| p.re < 0.0);
        assert_eq!(stable, v.margins.closed_loop_rhp_poles == 0);
        // At the gain crossover |L| = 1.
        if let Some(w) = v.margins.phase_margin_omega_rad_s {
            let k = v.open.omega_rad_s.iter().position(|&x| x >= w).unwrap();
            assert!(v.open.mag_db[k].abs() < 1.0, "{}", v.open.mag_db[k]);
        }
        assert!(!v.portrait.0.is_empty() || !stable);
        // The time responses are the shared evaluation's, the force k_F times the peak current.
        let le = crate::LoopEval::compute(&crate::LoopKey::thesis(
            sim_core::control::CostKind::Iae,
            sim_core::jig::DecouplerChoice::Printed,
            &crate::lab::START,
        ))
        .unwrap();
        let tr = le.trajectory.as_ref().unwrap();
        assert_eq!(v.responses[0], tr.t_s);
        assert!((v.responses[1][500] - 1e3 * tr.x_m[500]).abs() < 1e-12);
        let kf = le.tuner.template.reading.force_per_control_current_n_per_a;
        let want = (le.evaluation.peak_current_a - le.tuner.spec.bias_a) * kf.abs();
        let got = v.peak_control_force_n.unwrap();
        let [fx, _] = &v.forces_n;
        assert!((fx[500] - kf * tr.control_current_a.0[500]).abs() <= 1e-15);
        assert!((got - want).abs() <= 1e-9 * want, "{got} vs {want}");
        // The curves, margins and zeros are sim-core's loop analysis of the same loop (which
        // checks them against L evaluated directly), the portrait its response analysis in mm.
        let mut lp = le.tuner.template.clone();
        let c = le.tuner.spec.structure.controller(&le.key.coeffs).unwrap();
        lp.controllers = [c, c];
        let omega = logspace(-1.0, 3.0, BODE_POINTS);
        let la = LoopAnalysis::of_axis(&lp, 0, &omega).unwrap();
        assert_eq!(
            (&v.open, &v.closed, &v.nyquist),
            (&la.open, &la.closed, &la.nyquist)
        );
        assert_eq!((&v.margins, &v.zeros), (&la.margins, &la.zeros));
        // The loop-shaping view: sim-core's shape of the same loop, and its Gang of Four.
        let sv = loop_shaping(&le, &v).unwrap();
        assert_eq!(
            sv.shape,
            sim_core::control::loop_analysis::axis_loop_shape(&lp, 0).unwrap()
        );
        let one = sv.gains.iter().position(|k| *k == 1.0).unwrap();
        assert_eq!(sv.locus[one].len(), lp.axis_loop_gain(0).unwrap().nstates());
        let (lo, hi) = sv
            .stable_gains
            .expect("the start controller holds the loop");
        assert!(lo <= 1.0 && hi >= 1.0);
        assert_eq!(sv.contours.len(), M_CONTOURS_DB.len());
        let c = lp.controllers[0].transfer_function().unwrap();
        assert_eq!(sv.gang, la.gang_of_four(&c).unwrap());
        let r = ResponseAnalysis::of(tr, kf);
        assert_eq!(v.portrait.1[500], r.portrait.1[500] * 1e3);
    }
}
