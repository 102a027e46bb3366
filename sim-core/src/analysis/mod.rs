//! Step metrics (MATLAB R2021b `stepinfo` definitions), the cost integrals of eqs 4.9–4.12, and
//! a one-call overview of a SISO system for the app's first panel.

pub mod band;
pub mod discrete;
pub mod hinf;
pub mod loop_shape;
pub mod margins;

use crate::error::{ensure_finite, Result, SimError};
use crate::lti::freq::{logspace, Bode};
use crate::lti::ss::StateSpace;
use crate::lti::tf::{PeakGain, TransferFunction};
use crate::lti::{Continuous, Lti};
use crate::sim::{step_response, ExactStep, SimResult};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Thresholds of the step metrics (the defaults are MATLAB's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepInfoOptions {
    /// Settling band as a fraction of |y_final − y_init| (0.02 = 2%).
    pub settling_threshold: f64,
    /// Rise-time limits as fractions of y_final − y_init (0.1 to 0.9).
    pub rise_limits: (f64, f64),
}

impl Default for StepInfoOptions {
    fn default() -> Self {
        Self {
            settling_threshold: 0.02,
            rise_limits: (0.1, 0.9),
        }
    }
}

/// Step-response metrics with MATLAB R2021b `stepinfo` definitions.
///
/// Times that the response does not reach within the simulated horizon are `None`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepInfo {
    /// Initial value y(0).
    pub y_init: f64,
    /// Steady-state value.
    pub y_final: f64,
    /// Time from the first crossing of 10% to the first crossing of 90% of the change, s.
    pub rise_time_s: Option<f64>,
    /// Last time |y − y_final| leaves the band of 2% of |y_final − y_init|, s.
    pub settling_time_s: Option<f64>,
    /// Older definition: last time |y − y_final| exceeds 2% of its own peak, s.
    pub transient_time_s: Option<f64>,
    /// Smallest value once the response has risen (after the 90% crossing).
    pub settling_min: Option<f64>,
    /// Largest value once the response has risen.
    pub settling_max: Option<f64>,
    /// Overshoot beyond y_final in the direction of the change, % of |y_final − y_init|.
    pub overshoot_pct: f64,
    /// Undershoot below y_init against the direction of the change, %.
    pub undershoot_pct: f64,
    /// Largest |y|.
    pub peak: f64,
    /// Time of the largest |y|, s.
    pub peak_time_s: f64,
}

/// Metrics from samples alone, crossings interpolated linearly between samples (as MATLAB does
/// for data). `y_final` is the known steady state (for LTI data, the DC gain).
pub fn step_info_sampled(
    t_s: &[f64],
    y: &[f64],
    y_final: f64,
    opts: StepInfoOptions,
) -> Result<StepInfo> {
    compute(t_s, y, y_final, opts, None)
}

/// Metrics of the unit-step response of channel (output, input) of `sys`, sampled on
/// `samples` points over `[0, horizon_s]` and then refined on the exact response, so
/// crossings and extremes are accurate to ~1e-12 s rather than to the grid.
pub fn step_info(
    sys: &StateSpace<Continuous>,
    output: usize,
    input: usize,
    horizon_s: f64,
    samples: usize,
    opts: StepInfoOptions,
) -> Result<StepInfo> {
    if !sys.is_stable()? {
        return Err(SimError::Unstable(
            "step metrics need a stable system (the response has no final value)".into(),
        ));
    }
    let y_final = sys.dc_gain()?[(output, input)];
    let r = step_response(sys, input, horizon_s, samples)?;
    let exact = ExactStep::new(sys, output, input)?;
    compute(&r.t_s, r.output(output)?, y_final, opts, Some(&exact))
}

/// Root of `f` on `[a, b]` where `f(a)` and `f(b)` differ in sign, by the Illinois variant of
/// regula falsi (superlinear, bracketing, no allocation). Written here rather than taken from a
/// crate because it runs inside per-frame analysis and needs to stop on a fallible `f`.
pub fn bracketed_root(
    mut f: impl FnMut(f64) -> Result<f64>,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
) -> Result<f64> {
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    if fa.signum() == fb.signum() {
        return Err(SimError::InvalidArgument("root is not bracketed".into()));
    }
    let mut side = 0i32;
    let mut c = a;
    for _ in 0..100 {
        c = (a * fb - b * fa) / (fb - fa);
        if !(c > a.min(b) && c < a.max(b)) {
            c = 0.5 * (a + b);
        }
        let fc = f(c)?;
        if fc == 0.0 || (b - a).abs() <= 1e-14 * c.abs().max(1e-300) {
            return Ok(c);
        }
        if fc.signum() == fb.signum() {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    Ok(c)
}

/// Where `y` crosses `level` between samples k and k+1: exact when an evaluator is given.
fn crossing(t: &[f64], y: &[f64], k: usize, level: f64, exact: Option<&ExactStep>) -> Result<f64> {
    let (t0, t1, y0, y1) = (t[k], t[k + 1], y[k] - level, y[k + 1] - level);
    match exact {
        Some(ex) if y0 != 0.0 && y1 != 0.0 && y0.signum() != y1.signum() => {
            bracketed_root(|tt| Ok(ex.value(tt)? - level), t0, t1, y0, y1)
        }
        _ => {
            if y1 == y0 {
                Ok(t0)
            } else {
                Ok(t0 + (t1 - t0) * (0.0 - y0) / (y1 - y0))
            }
        }
    }
}

/// Refines an extreme at sample k on the exact response (the slope changes sign around it).
fn refine_extreme(t: &[f64], y: &[f64], k: usize, exact: Option<&ExactStep>) -> Result<(f64, f64)> {
    let (Some(ex), true) = (exact, k > 0 && k + 1 < t.len()) else {
        return Ok((t[k], y[k]));
    };
    let (sl, sr) = (ex.slope(t[k - 1])?, ex.slope(t[k + 1])?);
    if sl == 0.0 || sr == 0.0 || sl.signum() == sr.signum() {
        return Ok((t[k], y[k]));
    }
    let tt = bracketed_root(|x| ex.slope(x), t[k - 1], t[k + 1], sl, sr)?;
    Ok((tt, ex.value(tt)?))
}

fn compute(
    t: &[f64],
    y: &[f64],
    y_final: f64,
    opts: StepInfoOptions,
    exact: Option<&ExactStep>,
) -> Result<StepInfo> {
    if t.len() != y.len() || t.len() < 2 {
        return Err(SimError::Dimension(
            "step metrics need matching time and value arrays of at least 2 samples".into(),
        ));
    }
    ensure_finite("step response", y.iter())?;
    ensure_finite("time", t.iter())?;
    if !y_final.is_finite() {
        return Err(SimError::Unstable("the final value is not finite".into()));
    }
    let y_init = y[0];
    let delta = y_final - y_init;
    if delta == 0.0 {
        return Err(SimError::InvalidArgument(
            "the response does not change (y_final = y_init)".into(),
        ));
    }
    let sgn = delta.signum();
    let last = t.len() - 1;

    // Rise time: first crossings of the two limits, in the direction of the change.
    let first_cross = |frac: f64| -> Result<Option<(usize, f64)>> {
        let level = y_init + frac * delta;
        for k in 0..last {
            if sgn * (y[k] - level) < 0.0 && sgn * (y[k + 1] - level) >= 0.0 {
                return Ok(Some((k, crossing(t, y, k, level, exact)?)));
            }
        }
        Ok(None)
    };
    let lo = first_cross(opts.rise_limits.0)?;
    let hi = first_cross(opts.rise_limits.1)?;
    let rise_time_s = match (lo, hi) {
        (Some((_, a)), Some((_, b))) => Some(b - a),
        _ => None,
    };
    let (settling_min, settling_max) = match hi {
        Some((k, _)) => {
            let tail = &y[k + 1..];
            (
                tail.iter().copied().reduce(f64::min),
                tail.iter().copied().reduce(f64::max),
            )
        }
        None => (None, None),
    };

    // Extremes in the direction of the change (overshoot) and against it (undershoot).
    let k_hi = (0..=last)
        .max_by(|&a, &b| (sgn * y[a]).total_cmp(&(sgn * y[b])))
        .unwrap_or(0);
    let k_lo = (0..=last)
        .min_by(|&a, &b| (sgn * y[a]).total_cmp(&(sgn * y[b])))
        .unwrap_or(0);
    let (_, y_hi) = refine_extreme(t, y, k_hi, exact)?;
    let (_, y_lo) = refine_extreme(t, y, k_lo, exact)?;
    let overshoot_pct = (100.0 * sgn * (y_hi - y_final) / delta.abs()).max(0.0);
    let undershoot_pct = (100.0 * -sgn * (y_lo - y_init) / delta.abs()).max(0.0);
    let k_abs = (0..=last)
        .max_by(|&a, &b| y[a].abs().total_cmp(&y[b].abs()))
        .unwrap_or(0);
    let (peak_time_s, peak_val) = refine_extreme(t, y, k_abs, exact)?;

    // Last exit from a band around y_final.
    let last_exit = |band: f64| -> Result<Option<f64>> {
        match (0..=last).rev().find(|&k| (y[k] - y_final).abs() > band) {
            None => Ok(Some(t[0])),
            Some(k) if k == last => Ok(None),
            Some(k) => {
                let level = y_final + band * (y[k] - y_final).signum();
                Ok(Some(crossing(t, y, k, level, exact)?))
            }
        }
    };
    let settling_time_s = last_exit(opts.settling_threshold * delta.abs())?;
    let peak_err = (y_hi - y_final)
        .abs()
        .max((y_lo - y_final).abs())
        .max(delta.abs());
    let transient_time_s = last_exit(opts.settling_threshold * peak_err)?;

    Ok(StepInfo {
        y_init,
        y_final,
        rise_time_s,
        settling_time_s,
        transient_time_s,
        settling_min,
        settling_max,
        overshoot_pct,
        undershoot_pct,
        peak: peak_val.abs(),
        peak_time_s,
    })
}

/// The four integral performance measures of an error signal (eqs 4.9–4.12), by the
/// trapezoidal rule over the samples given:
/// ISE = ∫e² dt, IAE = ∫|e| dt, ITSE = ∫t·e² dt, ITAE = ∫t·|e| dt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CostIntegrals {
    /// Integral of squared error (eq 4.9).
    pub ise: f64,
    /// Integral of absolute error (eq 4.10).
    pub iae: f64,
    /// Integral of time-weighted squared error (eq 4.11).
    pub itse: f64,
    /// Integral of time-weighted absolute error (eq 4.12).
    pub itae: f64,
}

impl CostIntegrals {
    /// Integrates the error samples `e` at times `t_s`.
    pub fn from_error(t_s: &[f64], e: &[f64]) -> Result<Self> {
        if t_s.len() != e.len() {
            return Err(SimError::Dimension("time and error lengths differ".into()));
        }
        ensure_finite("error signal", e.iter())?;
        let mut c = Self {
            ise: 0.0,
            iae: 0.0,
            itse: 0.0,
            itae: 0.0,
        };
        for k in 1..t_s.len() {
            let h = 0.5 * (t_s[k] - t_s[k - 1]);
            let (e0, e1, t0, t1) = (e[k - 1], e[k], t_s[k - 1], t_s[k]);
            c.ise += h * (e0 * e0 + e1 * e1);
            c.iae += h * (e0.abs() + e1.abs());
            c.itse += h * (t0 * e0 * e0 + t1 * e1 * e1);
            c.itae += h * (t0 * e0.abs() + t1 * e1.abs());
        }
        Ok(c)
    }
}

/// A horizon that shows the whole transient: 12 slowest time constants, between 1 s and 1000 s.
pub fn suggest_horizon_s(sys: &impl Lti) -> Result<f64> {
    let slowest = sys
        .poles()?
        .iter()
        .map(|p| -p.re)
        .filter(|&s| s > 0.0)
        .fold(f64::INFINITY, f64::min);
    Ok(if slowest.is_finite() {
        (12.0 / slowest).clamp(1.0, 1000.0)
    } else {
        10.0
    })
}

/// Everything the first panel shows about a SISO plant, in one call.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SisoOverview {
    /// Unit-step response over the suggested horizon.
    pub step: SimResult,
    /// Bode data on a log grid covering the poles (the peak frequency is on the grid).
    pub bode: Bode,
    /// Largest gain over frequency.
    pub peak: PeakGain,
    /// Frequency of a resonant peak above DC, Hz (`None` when the gain is largest at DC).
    pub resonant_peak_hz: Option<f64>,
    /// Step metrics (exactly refined), `None` if the plant is unstable.
    pub step_info: Option<StepInfo>,
}

/// Step response, Bode data, resonant peak and step metrics of `g`.
pub fn siso_overview(
    g: &TransferFunction,
    step_samples: usize,
    freq_points: usize,
) -> Result<SisoOverview> {
    let ss = g.to_ss()?;
    let horizon = suggest_horizon_s(g)?;
    let step = step_response(&ss, 0, horizon, step_samples)?;
    let peak = g.peak_gain()?;
    let mags: Vec<f64> = g
        .poles()?
        .iter()
        .map(|p| p.norm())
        .filter(|&m| m > 0.0)
        .collect();
    let lo = mags.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = mags.iter().copied().fold(0.0, f64::max);
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (1.0, 1.0) };
    let mut omega = logspace(
        (lo / 100.0).log10(),
        (hi * 100.0).log10(),
        freq_points.max(2),
    );
    if peak.omega_rad_s > 0.0 && peak.omega_rad_s.is_finite() {
        let pos = omega.partition_point(|&w| w < peak.omega_rad_s);
        omega.insert(pos, peak.omega_rad_s);
    }
    let bode = g.freq_response(&omega)?.bode(0, 0)?;
    let resonant_peak_hz = (peak.omega_rad_s > 0.0 && peak.omega_rad_s.is_finite())
        .then(|| peak.omega_rad_s / (2.0 * PI));
    let step_info = match step_info(&ss, 0, 0, horizon, step_samples, StepInfoOptions::default()) {
        Ok(info) => Some(info),
        Err(SimError::Unstable(_)) => None,
        Err(e) => return Err(e),
    };
    Ok(SisoOverview {
        step,
        bode,
        peak,
        resonant_peak_hz,
        step_info,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_metrics_match_closed_form() {
        // 1/(s+1): rise time ln(9), settling time ln(50), no overshoot.
        let g = TransferFunction::from_coeffs(&[1.0], &[1.0, 1.0]).unwrap();
        let info = step_info(&g.to_ss().unwrap(), 0, 0, 10.0, 101, Default::default()).unwrap();
        assert!((info.rise_time_s.unwrap() - 9f64.ln()).abs() < 1e-10);
        assert!((info.settling_time_s.unwrap() - 50f64.ln()).abs() < 1e-10);
        assert_eq!(info.overshoot_pct, 0.0);
    }

    #[test]
    fn second_order_overshoot_matches_closed_form() {
        let (wn, zeta) = (3.0f64, 0.2f64);
        let g = TransferFunction::second_order(wn * wn, 2.0 * zeta * wn, wn * wn).unwrap();
        let info = step_info(&g.to_ss().unwrap(), 0, 0, 20.0, 400, Default::default()).unwrap();
        let os = 100.0 * (-zeta * PI / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(
            (info.overshoot_pct - os).abs() < 1e-8,
            "{} vs {os}",
            info.overshoot_pct
        );
        let tp = PI / (wn * (1.0 - zeta * zeta).sqrt());
        assert!((info.peak_time_s - tp).abs() < 1e-9);
    }

    #[test]
    fn unsettled_horizon_gives_none() {
        let g = TransferFunction::from_coeffs(&[1.0], &[1.0, 1.0]).unwrap();
        let info = step_info(&g.to_ss().unwrap(), 0, 0, 2.0, 50, Default::default()).unwrap();
        assert_eq!(info.settling_time_s, None);
    }

    #[test]
    fn costs_of_exponential() {
        // e = exp(-t): ISE = 1/2, IAE = 1, ITSE = 1/4, ITAE = 1.
        let t = crate::lti::freq::linspace(0.0, 40.0, 40001);
        let e: Vec<f64> = t.iter().map(|t| (-t).exp()).collect();
        let c = CostIntegrals::from_error(&t, &e).unwrap();
        assert!((c.ise - 0.5).abs() < 1e-6 && (c.iae - 1.0).abs() < 1e-6);
        assert!((c.itse - 0.25).abs() < 1e-6 && (c.itae - 1.0).abs() < 1e-6);
    }

    #[test]
    fn overview_of_thesis_plant() {
        let g = TransferFunction::second_order(3197.0, 0.4902, 171.2).unwrap();
        let o = siso_overview(&g, 2000, 400).unwrap();
        let f = o.resonant_peak_hz.unwrap();
        assert!((f - (171.2f64 - 0.4902f64.powi(2) / 2.0).sqrt() / (2.0 * PI)).abs() < 1e-10);
        let ts = o.step_info.unwrap().settling_time_s.unwrap();
        // Envelope estimate 4/(ζωn) = 8/c ≈ 16.3 s; the exact value sits near it.
        assert!(ts > 10.0 && ts < 20.0, "{ts}");
        assert!(o.bode.mag_db.iter().all(|v| v.is_finite()));
    }
}
