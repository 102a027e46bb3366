//! Initial estimates from the data itself: the DC gain from the held step, the damped
//! frequency from the FFT peak (rustfft) of the oscillation, and the damping ratio from the
//! logarithmic decrement of successive peaks (eq 5.2: W(t) = W(0)e^{−ωₙζt}cos ω_d t).

use super::data::Experiment;
use crate::error::{Result, SimError};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// What the data say before any fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InitialEstimate {
    /// Undamped natural frequency, Hz.
    pub natural_freq_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Static displacement per input unit, m (0 for free decay).
    pub dc_gain_m_per_unit: f64,
    /// Displacement at the start of the free-decay segment relative to its final value, m.
    pub w0_m: f64,
    /// Final (resting) value, m.
    pub offset_m: f64,
}

/// Damped frequency (Hz) of the strongest spectral peak of `y` sampled every `dt_s`, from a
/// Hann-windowed, zero-padded FFT with parabolic interpolation of the peak bin.
pub fn fft_peak_hz(y: &[f64], dt_s: f64) -> Option<f64> {
    use crate::numerics::spectrum::{amplitude_spectrum, Window};
    let n = y.len();
    if n < 8 {
        return None;
    }
    let s = amplitude_spectrum(y, dt_s, Window::Hann, 4).ok()?;
    // Skip the bins the mean removal and window leave near DC.
    let len = 2 * (s.freq_hz.len() - 1);
    s.peak_hz((2 * len / n).max(1))
}

/// Damping ratio from the logarithmic decrement of the positive peaks of `y` about its final
/// value: δ = ln(pₖ/pₖ₊₁) averaged, ζ = δ/√(4π² + δ²).
pub fn log_decrement(y: &[f64]) -> Option<f64> {
    let tail = &y[y.len() * 4 / 5..];
    let settle = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
    let peaks: Vec<f64> = y
        .windows(3)
        .filter(|w| w[1] - settle > 0.0 && w[1] >= w[0] && w[1] > w[2])
        .map(|w| w[1] - settle)
        .collect();
    let noise = tail.iter().map(|v| (v - settle).abs()).fold(0.0, f64::max);
    let usable: Vec<f64> = peaks.into_iter().filter(|p| *p > 3.0 * noise).collect();
    if usable.len() < 2 {
        return None;
    }
    let n = usable.len() - 1;
    let delta = (usable[0] / usable[n]).ln() / n as f64;
    (delta.is_finite() && delta > 0.0).then(|| delta / (TAU * TAU + delta * delta).sqrt())
}

/// The estimate for one experiment's output and input axes.
pub fn estimate(exp: &Experiment, output_x: bool, input_x: bool) -> Result<InitialEstimate> {
    exp.validate()?;
    let w = if output_x {
        exp.x_m.as_deref()
    } else {
        exp.y_m.as_deref()
    }
    .ok_or_else(|| SimError::InvalidArgument(format!("'{}' has no such axis", exp.name)))?;
    let dt = exp.uniform_dt_s().ok_or_else(|| {
        SimError::InvalidArgument(format!("'{}' is not uniformly sampled", exp.name))
    })?;
    let input = if input_x { &exp.input_x } else { &exp.input_y };
    // The segment that oscillates freely: after the input's last change (the release), or
    // the whole record for free decay.
    let (seg_start, gain) = match input {
        Some((_, u)) => {
            let last_change = u
                .windows(2)
                .rposition(|p| p[0] != p[1])
                .map(|k| k + 1)
                .unwrap_or(0);
            // The level held before the release, and the displacement it settled to.
            let held = if last_change > 0 {
                u[last_change - 1]
            } else {
                u[0]
            };
            let hold_start = u[..last_change.max(1)]
                .iter()
                .rposition(|v| *v != held)
                .map(|k| k + 1)
                .unwrap_or(0);
            // No change at all: the level is held for the whole record.
            let hold_end = if last_change == 0 {
                w.len()
            } else {
                last_change.max(hold_start + 1)
            };
            let hold = &w[hold_start..hold_end];
            let tail = &hold[hold.len() * 4 / 5..];
            let settled = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
            let after = u[u.len() - 1];
            let gain = if (held - after).abs() > 0.0 {
                let w_end =
                    w[w.len() * 9 / 10..].iter().sum::<f64>() / (w.len() - w.len() * 9 / 10) as f64;
                (settled - w_end) / (held - after)
            } else if held != 0.0 {
                // The input never changes: a step applied at t = 0 to the jig at rest (the
                // models start from rest), so the level held moved the tip from w(0).
                (settled - w[0]) / held
            } else {
                0.0
            };
            (
                if last_change > 0 && w.len() - last_change > 16 {
                    last_change
                } else {
                    hold_start
                },
                gain,
            )
        }
        None => (0, 0.0),
    };
    let seg = &w[seg_start..];
    let fd = fft_peak_hz(seg, dt).ok_or_else(|| {
        SimError::InvalidArgument(format!("'{}' is too short to see an oscillation", exp.name))
    })?;
    let zeta = log_decrement(seg).unwrap_or(0.01).clamp(1e-4, 0.9);
    let tail = &seg[seg.len() * 4 / 5..];
    let offset = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
    Ok(InitialEstimate {
        natural_freq_hz: fd / (1.0 - zeta * zeta).sqrt(),
        damping_ratio: zeta,
        dc_gain_m_per_unit: gain,
        w0_m: seg[0] - offset,
        offset_m: offset,
    })
}

#[cfg(test)]
mod tests {
    use crate::identify::data::{Experiment, InputKind};
    use crate::identify::fit::{fit_experiment, FitOptions, Method};
    use crate::identify::models::ModelKind;

    /// A logger that starts recording as the current is switched on and never switches it
    /// off: the record holds one level throughout (the step is at t = 0, the tip at rest).
    fn step_held_throughout() -> Experiment {
        let (fn_hz, zeta, dc_m_per_a, level_a) = (2.08f64, 0.0187f64, 18.5e-3, 0.2);
        let wn = std::f64::consts::TAU * fn_hz;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let t_s: Vec<f64> = (0..4001).map(|k| k as f64 * 0.01).collect();
        let x_m = t_s
            .iter()
            .map(|&t| {
                dc_m_per_a
                    * level_a
                    * (1.0
                        - (-zeta * wn * t).exp()
                            * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin()))
            })
            .collect();
        Experiment {
            name: "held".into(),
            input_x: Some((InputKind::CurrentA, vec![level_a; t_s.len()])),
            t_s,
            x_m: Some(x_m),
            y_m: None,
            input_y: None,
        }
    }

    #[test]
    fn a_step_held_for_the_whole_record_is_identified() {
        let e = step_held_throughout();
        let est = super::estimate(&e, true, true).unwrap();
        assert!((est.dc_gain_m_per_unit - 18.5e-3).abs() < 1e-3, "{est:?}");
        for method in [Method::LevenbergMarquardt, Method::NelderMead] {
            let opts = FitOptions {
                method,
                ..FitOptions::default()
            };
            let r = fit_experiment(&e, ModelKind::SecondOrder, &opts).unwrap();
            assert!(r.fit_percent > 99.0, "{method:?}: fit {} %", r.fit_percent);
            let f = r.natural_freq_hz.unwrap();
            assert!((f - 2.08).abs() < 1e-3, "{method:?}: fₙ {f}");
        }
    }
}
