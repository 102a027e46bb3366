//! Gain, phase and delay margins of a SISO loop under negative unity feedback, with every
//! crossing found exactly (polynomial roots, then refined on the loop itself), and a closed-loop
//! stability verdict from the Nyquist count that is right for open-loop-unstable loops.
//!
//! Conventions follow MATLAB's `allmargin` / `margin`:
//! - gain crossings are ω > 0 with |L(jω)| = 1; phase crossings are ω ≥ 0 with L(jω) real and
//!   negative (ω = 0 counts when L(0) < 0);
//! - gain margin at a phase crossing is 1/|L(jω)|; the reported one is the closest to 0 dB;
//! - phase margin at a gain crossing is 180° + ∠L(jω) with ∠ taken in (−360°, 0°]; the
//!   reported one is the smallest in magnitude;
//! - delay margin at a gain crossing is the phase margin (in rad, taken in [0, 2π)) over ω.
//!
//! Written here rather than taken from a crate: no Rust crate computes exact margins.

use crate::analysis::bracketed_root;
use crate::error::{Result, SimError};
use crate::lti::poly::Polynomial;
use crate::lti::tf::{
    even_in_w2, jw_parts, odd_over_w_in_w2, positive_roots_in_w2, TransferFunction,
};
use crate::lti::Lti;
use crate::numerics::linalg;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One gain crossing (|L| = 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GainCrossing {
    /// Crossing frequency, rad/s.
    pub omega_rad_s: f64,
    /// Phase margin there, degrees, in (−180, 180].
    pub phase_margin_deg: f64,
    /// Delay margin there, s (time delay that would bring the phase to −180°).
    pub delay_margin_s: f64,
}

/// One phase crossing (L real and negative).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhaseCrossing {
    /// Crossing frequency, rad/s (0 when L(0) < 0).
    pub omega_rad_s: f64,
    /// Gain margin there, 1/|L| (absolute ratio).
    pub gain_margin: f64,
}

/// All margins of a loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Margins {
    /// Every gain crossing, by frequency.
    pub gain_crossings: Vec<GainCrossing>,
    /// Every phase crossing, by frequency.
    pub phase_crossings: Vec<PhaseCrossing>,
    /// False when L(jω) is real at every frequency, so no gain margin is defined.
    pub gain_margin_defined: bool,
    /// Reported gain margin (closest to 0 dB), ∞ with no phase crossing.
    pub gain_margin: f64,
    /// Its frequency, rad/s.
    pub gain_margin_omega_rad_s: Option<f64>,
    /// Reported phase margin (smallest magnitude), degrees; ∞ with no gain crossing.
    pub phase_margin_deg: f64,
    /// Its frequency (the gain-crossover frequency), rad/s.
    pub phase_margin_omega_rad_s: Option<f64>,
    /// Smallest delay margin, s; ∞ with no gain crossing.
    pub delay_margin_s: f64,
    /// Open-loop poles in the closed right half-plane count P (strictly right of the axis).
    pub open_loop_rhp_poles: usize,
    /// Closed-loop poles strictly in the right half-plane, Z.
    pub closed_loop_rhp_poles: usize,
    /// Closed-loop poles on the imaginary axis (marginal).
    pub closed_loop_axis_poles: usize,
    /// Clockwise encirclements of −1 by the Nyquist plot, N = Z − P (`None` when a closed-loop
    /// pole sits on the axis and the count is not defined).
    pub nyquist_cw_encirclements: Option<i64>,
    /// Closed-loop stability under negative unity feedback.
    pub closed_loop_stable: bool,
}

/// Refines a root of `f` near `w0` by looking for a sign change in a small bracket.
fn refine(f: impl Fn(f64) -> f64, w0: f64) -> f64 {
    for rel in [1e-9, 1e-7, 1e-5] {
        let (a, b) = (w0 * (1.0 - rel), w0 * (1.0 + rel));
        let (fa, fb) = (f(a), f(b));
        if fa.is_finite() && fb.is_finite() && fa.signum() != fb.signum() {
            return bracketed_root(|w| Ok(f(w)), a, b, fa, fb).unwrap_or(w0);
        }
    }
    w0
}

fn count_axis(poles: &[Complex64]) -> (usize, usize) {
    let mut rhp = 0;
    let mut axis = 0;
    for p in poles {
        let tol = 1e-10 * p.norm().max(1.0);
        if p.re > tol {
            rhp += 1;
        } else if p.re.abs() <= tol {
            axis += 1;
        }
    }
    (rhp, axis)
}

/// Margins of the loop `l` closed with negative unity feedback.
pub fn margins(l: &TransferFunction) -> Result<Margins> {
    l.ensure_proper()?;
    let (n, d) = (l.num(), l.den());
    if n.is_zero() {
        return Err(SimError::InvalidArgument("the loop gain is zero".into()));
    }
    let (nr, ni) = jw_parts(n);
    let (dr, di) = jw_parts(d);
    let eval = |w: f64| l.eval_at(Complex64::new(0.0, w));

    // Gain crossings: |N|² − |D|² = 0.
    let g = nr
        .mul(&nr)
        .add(&ni.mul(&ni))
        .sub(&dr.mul(&dr).add(&di.mul(&di)));
    let mut gain_crossings = Vec::new();
    if !g.is_zero() {
        for w in positive_roots_in_w2(&even_in_w2(&g))? {
            let w = refine(|x| eval(x).norm().ln(), w);
            let phase = eval(w).arg(); // (−π, π]
            let mut ang = phase;
            if ang > 0.0 {
                ang -= 2.0 * PI;
            }
            let pm_rad = PI + ang;
            let pm_deg = pm_rad.to_degrees();
            let dm = pm_rad.rem_euclid(2.0 * PI) / w;
            gain_crossings.push(GainCrossing {
                omega_rad_s: w,
                phase_margin_deg: pm_deg,
                delay_margin_s: dm,
            });
        }
    }

    // Phase crossings: Im(N conj D) = Ni·Dr − Nr·Di = 0 with Re L < 0.
    let h = ni.mul(&dr).sub(&nr.mul(&di));
    let gain_margin_defined = !h.is_zero();
    let mut phase_crossings = Vec::new();
    if gain_margin_defined {
        let l0 = eval(0.0);
        if l0.re.is_finite() && l0.re < 0.0 {
            phase_crossings.push(PhaseCrossing {
                omega_rad_s: 0.0,
                gain_margin: 1.0 / l0.norm(),
            });
        }
        {
            // h is odd in ω: h = ω·h₂(ω²).
            for w in positive_roots_in_w2(&odd_over_w_in_w2(&h))? {
                let w = refine(
                    |x| {
                        let z = eval(x);
                        z.im / z.norm()
                    },
                    w,
                );
                let z = eval(w);
                if z.re < 0.0 && z.re.is_finite() {
                    phase_crossings.push(PhaseCrossing {
                        omega_rad_s: w,
                        gain_margin: 1.0 / z.norm(),
                    });
                }
            }
        }
    }

    let best_gm = phase_crossings.iter().min_by(|a, b| {
        a.gain_margin
            .ln()
            .abs()
            .total_cmp(&b.gain_margin.ln().abs())
    });
    let best_pm = gain_crossings.iter().min_by(|a, b| {
        a.phase_margin_deg
            .abs()
            .total_cmp(&b.phase_margin_deg.abs())
    });

    // Nyquist count from the open- and closed-loop poles (exact, no contour sampling).
    let ol = d.roots()?;
    let cl_poly: Polynomial = d.add(n);
    let cl = if cl_poly.degree() == 0 {
        Vec::new()
    } else {
        cl_poly.roots()?
    };
    let (p_rhp, _) = count_axis(&ol);
    let (z_rhp, z_axis) = count_axis(&cl);
    if cl_poly.degree() < d.degree() {
        // 1 + L loses degree: a closed-loop pole at infinity (improper closed loop).
        // The closed loop L/(1 + L) = N/(D + N) then has a numerator of higher degree.
        return Err(SimError::Improper {
            num: n.degree(),
            den: cl_poly.degree(),
        });
    }
    Ok(Margins {
        gain_margin: best_gm.map(|p| p.gain_margin).unwrap_or(f64::INFINITY),
        gain_margin_omega_rad_s: best_gm.map(|p| p.omega_rad_s),
        phase_margin_deg: best_pm.map(|g| g.phase_margin_deg).unwrap_or(f64::INFINITY),
        phase_margin_omega_rad_s: best_pm.map(|g| g.omega_rad_s),
        delay_margin_s: gain_crossings
            .iter()
            .map(|g| g.delay_margin_s)
            .fold(f64::INFINITY, f64::min),
        gain_crossings,
        phase_crossings,
        gain_margin_defined,
        open_loop_rhp_poles: p_rhp,
        closed_loop_rhp_poles: z_rhp,
        closed_loop_axis_poles: z_axis,
        nyquist_cw_encirclements: (z_axis == 0).then_some(z_rhp as i64 - p_rhp as i64),
        closed_loop_stable: z_rhp == 0 && z_axis == 0,
    })
}

/// Margins of a SISO state-space loop (converted exactly through its characteristic
/// polynomials).
pub fn margins_ss(l: &crate::lti::ss::StateSpace) -> Result<Margins> {
    if l.inputs() != 1 || l.outputs() != 1 {
        return Err(SimError::Dimension("margins need a SISO loop".into()));
    }
    margins(&l.to_tf(0, 0)?)
}

/// Closed-loop poles of `l` under negative unity feedback.
pub fn closed_loop_poles(l: &TransferFunction) -> Result<Vec<Complex64>> {
    let mut p = l.den().add(l.num()).roots()?;
    linalg::sort_complex(&mut p);
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn third_order_gain_margin() {
        // 10/((s+1)(s+2)(s+3)): phase crossing at √11, GM = 6.
        let l = TransferFunction::new(
            Polynomial::constant(10.0).unwrap(),
            Polynomial::from_descending(&[1.0, 6.0, 11.0, 6.0]).unwrap(),
        )
        .unwrap();
        let m = margins(&l).unwrap();
        assert!((m.gain_margin - 6.0).abs() < 1e-12);
        assert!((m.gain_margin_omega_rad_s.unwrap() - 11f64.sqrt()).abs() < 1e-12);
        assert!(m.closed_loop_stable);
    }

    #[test]
    fn improper_closed_loop_is_a_typed_error() {
        // L = −(s + 1)/(s + 2): 1 + L = 1/(s + 2), the closed loop −(s + 1) is improper.
        let l = TransferFunction::from_coeffs(&[-1.0, -1.0], &[1.0, 2.0]).unwrap();
        assert!(matches!(
            margins(&l),
            Err(SimError::Improper { num: 1, den: 0 })
        ));
    }

    #[test]
    fn open_loop_unstable_but_closed_loop_stable() {
        let l = TransferFunction::from_coeffs(&[10.0, 20.0], &[1.0, 4.0, -5.0]).unwrap();
        let m = margins(&l).unwrap();
        assert_eq!(m.open_loop_rhp_poles, 1);
        assert_eq!(m.nyquist_cw_encirclements, Some(-1));
        assert!(m.closed_loop_stable);
    }
}
