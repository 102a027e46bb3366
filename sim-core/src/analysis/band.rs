//! Where a SISO frequency response first leaves a band of gains: the accelerometer's
//! bandwidth (its reading within ±3 dB) and the tuner's instrument cost are both this search.
//!
//! Written here rather than taken from a crate: it is a root search on |H(jω)| along a log
//! grid, refined by the Illinois method, over the modal form (O(n) a frequency) when its basis
//! is well conditioned and the Hessenberg form (O(n²)) otherwise.

use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::Lti;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Highest frequency the band search looks at, Hz.
pub const BAND_SEARCH_MAX_HZ: f64 = 1000.0;

/// Points of the log grid from 10⁻³ rad/s to [`BAND_SEARCH_MAX_HZ`].
const GRID_POINTS: usize = 300;

/// Where |H(jω)| first leaves a band, and its largest value before.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BandEdge {
    /// Lowest frequency where |H(jω)| leaves [lo, hi], Hz (`None`: inside up to
    /// [`BAND_SEARCH_MAX_HZ`]); a gain outside the band from the start gives ≈ 10⁻⁴ Hz.
    pub edge_hz: Option<f64>,
    /// Largest |H(jω)| on the grid below the edge (0 when the first point is outside).
    pub peak_gain: f64,
}

/// The first exit of |H(jω)| from `[lo, hi]` for the SISO system `h` (stable, so its gain
/// is finite on the axis): a 300-point log grid from 10⁻³ rad/s to 1 kHz, the crossing
/// refined to the double's resolution (Illinois; bisection below the grid's first point).
pub fn band_edge(h: &StateSpace, lo: f64, hi: f64) -> Result<BandEdge> {
    if h.inputs() != 1 || h.outputs() != 1 {
        return Err(SimError::Dimension(format!(
            "a band edge needs a SISO system, got {}×{}",
            h.outputs(),
            h.inputs()
        )));
    }
    if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
        return Err(SimError::InvalidArgument(format!(
            "a band needs 0 ≤ lo ≤ hi, got [{lo}, {hi}]"
        )));
    }
    let d = h.d()[(0, 0)];
    let mut gain = Evaluator::of(h, d);
    let omega =
        crate::lti::freq::logspace(-3.0, (2.0 * PI * BAND_SEARCH_MAX_HZ).log10(), GRID_POINTS);
    let mut peak = 0.0f64;
    let mut prev = 0.0;
    let mut prev_gain = 0.0;
    for &w in &omega {
        let g = gain.at(w)?;
        if !(lo..=hi).contains(&g) {
            // Refine the crossing between the last grid point inside and this one.
            let target = if g < lo { lo } else { hi };
            let edge = if prev > 0.0 {
                illinois(&mut gain, (prev, prev_gain), (w, g), target)?
            } else {
                // Outside from the first point: the edge is below the grid.
                let (mut a, mut b) = (prev, w);
                for _ in 0..60 {
                    let mid = 0.5 * (a + b);
                    let gm = gain.at(mid)?;
                    if (gm - target).signum() == (g - target).signum() {
                        b = mid;
                    } else {
                        a = mid;
                    }
                }
                0.5 * (a + b)
            };
            return Ok(BandEdge {
                edge_hz: Some(edge / (2.0 * PI)),
                peak_gain: peak,
            });
        }
        prev_gain = g;
        peak = peak.max(g);
        prev = w;
    }
    Ok(BandEdge {
        edge_hz: None,
        peak_gain: peak,
    })
}

/// |H(jω)| of a SISO system: through its modal form when that is well conditioned (a band
/// edge is within ±3 dB of the DC gain, where the modal sum does not cancel), else its
/// Hessenberg form.
enum Evaluator {
    Modal(
        Box<crate::sim::modal::ModalForm>,
        nalgebra::DMatrix<Complex64>,
    ),
    Hess(
        Box<crate::numerics::hess::HessForm>,
        nalgebra::DMatrix<Complex64>,
        f64,
    ),
}

/// Largest modal-basis condition number the band search evaluates through.
const MODAL_CONDITION: f64 = 1e6;

impl Evaluator {
    fn of(h: &StateSpace, d: f64) -> Self {
        let scratch = nalgebra::DMatrix::zeros(1, 1);
        match crate::sim::modal::ModalForm::new(h) {
            Ok(m) if m.condition() <= MODAL_CONDITION => Evaluator::Modal(Box::new(m), scratch),
            _ => Evaluator::Hess(
                Box::new(crate::numerics::hess::HessForm::new(h.a(), h.b(), h.c())),
                scratch,
                d,
            ),
        }
    }

    fn at(&mut self, w: f64) -> Result<f64> {
        let s = Complex64::new(0.0, w);
        let g = match self {
            Evaluator::Modal(m, out) => {
                m.eval_into(s, out);
                out[(0, 0)].norm()
            }
            Evaluator::Hess(form, out, d) => {
                if !form.eval_into(s, out) {
                    return Err(SimError::Numerical(
                        "the system has a pole on the axis".into(),
                    ));
                }
                (out[(0, 0)] + *d).norm()
            }
        };
        if g.is_finite() {
            Ok(g)
        } else {
            Err(SimError::Numerical(format!(
                "the system's gain at {w} rad/s is not finite"
            )))
        }
    }
}

/// Where |H| crosses `target` between `inside` (ω, |H|) and `outside` (0 < ω₁ < ω₂), by the
/// Illinois variant of regula falsi in ln ω (a bracket that always holds the crossing and
/// converges superlinearly; about ten evaluations instead of bisection's sixty).
fn illinois(
    gain: &mut Evaluator,
    inside: (f64, f64),
    outside: (f64, f64),
    target: f64,
) -> Result<f64> {
    let (mut a, mut fa) = (inside.0.ln(), inside.1 - target);
    let (mut b, mut fb) = (outside.0.ln(), outside.1 - target);
    let mut side = 0i8;
    for _ in 0..100 {
        if (b - a).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0) {
            break;
        }
        let mut x = (a * fb - b * fa) / (fb - fa);
        if !(x > a.min(b) && x < a.max(b)) {
            x = 0.5 * (a + b);
        }
        let fx = gain.at(x.exp())? - target;
        if fx == 0.0 {
            return Ok(x.exp());
        }
        if (fx > 0.0) == (fb > 0.0) {
            (b, fb) = (x, fx);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            (a, fa) = (x, fx);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
    }
    Ok((0.5 * (a + b)).exp())
}

/// The band of an uncalibrated accelerometer reading â/a = H(jω) (eq 1.2 over eq 1.1): the
/// frequency up to which |H| stays in [1/√2, √2], ±3 dB of the true acceleration; `Some(0)`
/// when |H(0)| is already outside, `None` when it stays inside up to 1 kHz.
pub fn true_band_hz(h: &StateSpace) -> Result<Option<f64>> {
    let h0 = h.dc_gain()?[(0, 0)];
    let (lo, hi) = (0.5f64.sqrt(), 2f64.sqrt());
    if !(lo..=hi).contains(&h0.abs()) {
        return Ok(Some(0.0));
    }
    Ok(band_edge(h, lo, hi)?.edge_hz)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::tf::TransferFunction;

    #[test]
    fn a_first_order_lag_leaves_its_3_db_band_at_its_corner() {
        // 1/(s/ω₀ + 1): |H| = 1/√2 at ω₀ exactly.
        let w0 = 2.0 * PI * 7.0;
        let h = TransferFunction::from_coeffs(&[1.0], &[1.0 / w0, 1.0])
            .unwrap()
            .to_ss()
            .unwrap();
        let e = band_edge(&h, 0.5f64.sqrt(), 2f64.sqrt()).unwrap();
        let f = e.edge_hz.unwrap();
        assert!((f - 7.0).abs() < 1e-9, "{f}");
        assert!((e.peak_gain - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_resonance_leaves_through_the_top_and_a_wide_band_never_leaves() {
        // ωn²/(s² + 2ζωn s + ωn²) with ζ = 0.1 peaks at 1/(2ζ√(1−ζ²)) ≈ 5.03 > √2.
        let wn = 2.0 * PI * 3.0;
        let h = TransferFunction::from_coeffs(&[wn * wn], &[1.0, 0.2 * wn, wn * wn])
            .unwrap()
            .to_ss()
            .unwrap();
        let e = band_edge(&h, 0.5f64.sqrt(), 2f64.sqrt()).unwrap();
        let f = e.edge_hz.unwrap();
        // |H(jω)|² = 2 where (1 − r²)² + (2ζr)² = 1/2, r = ω/ωn.
        let r2 = {
            let (a, b, c): (f64, f64, f64) = (1.0, -2.0 + 4.0 * 0.01, 0.5);
            (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
        };
        assert!((f - 3.0 * r2.sqrt()).abs() < 1e-9, "{f}");
        assert!(e.peak_gain <= 2f64.sqrt() + 1e-12);
        let wide = band_edge(&h, 0.0, 10.0).unwrap();
        assert_eq!(wide.edge_hz, None);
        assert!(wide.peak_gain > 5.0);
    }

    #[test]
    fn a_gain_outside_the_band_from_the_start_leaves_at_once() {
        let h = TransferFunction::from_coeffs(&[0.01], &[1.0, 1.0])
            .unwrap()
            .to_ss()
            .unwrap();
        let e = band_edge(&h, 0.5f64.sqrt(), 2f64.sqrt()).unwrap();
        assert!(e.edge_hz.unwrap() < 2e-4, "{:?}", e.edge_hz);
        assert_eq!(e.peak_gain, 0.0);
        assert!(band_edge(&h, 2.0, 1.0).is_err());
    }
}
