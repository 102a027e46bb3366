//! SISO continuous-time transfer functions N(s)/D(s).

use crate::error::{Result, SimError};
use crate::lti::poly::Polynomial;
use crate::lti::Lti;
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// A SISO continuous-time transfer function `G(s) = N(s) / D(s)`.
///
/// The denominator is stored monic (leading coefficient 1). Improper functions can be
/// represented (so they can be reported), but conversion to state space and simulation reject
/// them with [`SimError::Improper`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TfParts")]
pub struct TransferFunction {
    num: Polynomial,
    den: Polynomial,
}

/// The serialised form of a transfer function, validated on the way in.
#[derive(Deserialize)]
struct TfParts {
    num: Polynomial,
    den: Polynomial,
}

impl TryFrom<TfParts> for TransferFunction {
    type Error = SimError;
    fn try_from(p: TfParts) -> Result<Self> {
        Self::new(p.num, p.den)
    }
}

/// The largest gain of a SISO system over frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PeakGain {
    /// max over ω ≥ 0 of |G(jω)| (absolute ratio).
    pub gain: f64,
    /// The angular frequency where it occurs (0 for a peak at DC, ∞ for one at high frequency).
    pub omega_rad_s: f64,
}

impl TransferFunction {
    /// Builds `N/D` from two polynomials.
    pub fn new(num: Polynomial, den: Polynomial) -> Result<Self> {
        if den.is_zero() {
            return Err(SimError::ZeroDenominator);
        }
        let lead = den.leading();
        Ok(Self {
            num: num.scale(1.0 / lead),
            den: den.scale(1.0 / lead),
        })
    }

    /// Builds a transfer function from descending coefficient lists, as `tf(num, den)` in
    /// MATLAB or python-control.
    pub fn from_coeffs(num_descending: &[f64], den_descending: &[f64]) -> Result<Self> {
        Self::new(
            Polynomial::from_descending(num_descending)?,
            Polynomial::from_descending(den_descending)?,
        )
    }

    /// The second-order system `k / (s² + c s + w2)`: the form of the thesis's identified
    /// plants, eqs 5.5–5.8 (`c` plays the role of damping per unit mass, `w2` of ωn²).
    pub fn second_order(k: f64, c: f64, w2: f64) -> Result<Self> {
        Self::from_coeffs(&[k], &[1.0, c, w2])
    }

    /// Numerator polynomial.
    pub fn num(&self) -> &Polynomial {
        &self.num
    }

    /// Monic denominator polynomial.
    pub fn den(&self) -> &Polynomial {
        &self.den
    }

    /// True when deg N ≤ deg D.
    pub fn is_proper(&self) -> bool {
        self.num.is_zero() || self.num.degree() <= self.den.degree()
    }

    /// Returns [`SimError::Improper`] unless proper.
    pub fn ensure_proper(&self) -> Result<()> {
        if self.is_proper() {
            Ok(())
        } else {
            Err(SimError::Improper {
                num: self.num.degree(),
                den: self.den.degree(),
            })
        }
    }

    /// G at a complex point.
    pub fn eval_at(&self, s: Complex64) -> Complex64 {
        self.num.eval_complex(s) / self.den.eval_complex(s)
    }

    /// Zeros (roots of N). The zero function has none.
    pub fn zeros(&self) -> Result<Vec<Complex64>> {
        if self.num.is_zero() {
            return Ok(Vec::new());
        }
        self.num.roots()
    }

    /// `other · self`: the output of `self` drives `other`.
    pub fn series(&self, other: &Self) -> Result<Self> {
        Self::new(self.num.mul(&other.num), self.den.mul(&other.den))
    }

    /// `self + other`.
    pub fn parallel(&self, other: &Self) -> Result<Self> {
        Self::new(
            self.num.mul(&other.den).add(&other.num.mul(&self.den)),
            self.den.mul(&other.den),
        )
    }

    /// Closed loop of `self` in the forward path with `other` in the feedback path:
    /// `G / (1 − sign·G·H)`; `sign = -1.0` is negative feedback.
    pub fn feedback(&self, other: &Self, sign: f64) -> Result<Self> {
        let num = self.num.mul(&other.den);
        let den = self
            .den
            .mul(&other.den)
            .sub(&self.num.mul(&other.num).scale(sign));
        Self::new(num, den)
    }

    /// |N(jω)|² as a polynomial in ω (real, even).
    fn mag2_poly(p: &Polynomial) -> Polynomial {
        let (re, im) = jw_parts(p);
        re.mul(&re).add(&im.mul(&im))
    }

    /// Largest gain over ω ≥ 0, found exactly: the stationary points of |N(jω)|²/|D(jω)|² are
    /// the positive real roots of `P'Q − PQ'` (P = |N|², Q = |D|²), compared with ω = 0 and
    /// ω → ∞. Infinite (at the pole's frequency) when a pole lies on the imaginary axis.
    pub fn peak_gain(&self) -> Result<PeakGain> {
        self.ensure_proper()?;
        let p = Self::mag2_poly(&self.num);
        let q = Self::mag2_poly(&self.den);
        // Imaginary-axis poles: infinite peak.
        for pole in self.den.roots()? {
            if pole.re.abs() <= 1e-12 * pole.norm().max(1.0) && pole.im >= 0.0 {
                return Ok(PeakGain {
                    gain: f64::INFINITY,
                    omega_rad_s: pole.im.abs(),
                });
            }
        }
        let gain_at = |w: f64| (p.eval(w) / q.eval(w)).max(0.0).sqrt();
        let mut best = PeakGain {
            gain: gain_at(0.0),
            omega_rad_s: 0.0,
        };
        if self.num.degree() == self.den.degree() && !self.num.is_zero() {
            let g_inf = (self.num.leading() / self.den.leading()).abs();
            if g_inf > best.gain {
                best = PeakGain {
                    gain: g_inf,
                    omega_rad_s: f64::INFINITY,
                };
            }
        }
        // P and Q are even in ω; in x = ω² the stationary points are roots of P'Q − PQ'.
        let (px, qx) = (even_in_w2(&p), even_in_w2(&q));
        let r = px.derivative().mul(&qx).sub(&px.mul(&qx.derivative()));
        for w in positive_roots_in_w2(&r)? {
            let g = gain_at(w);
            if g > best.gain {
                best = PeakGain {
                    gain: g,
                    omega_rad_s: w,
                };
            }
        }
        Ok(best)
    }
}

/// Real and imaginary parts of p(jω) as real polynomials in ω.
pub(crate) fn jw_parts(p: &Polynomial) -> (Polynomial, Polynomial) {
    let c = p.coeffs();
    let mut re = vec![0.0; c.len()];
    let mut im = vec![0.0; c.len()];
    for (k, &ck) in c.iter().enumerate() {
        // j^k cycles 1, j, -1, -j.
        match k % 4 {
            0 => re[k] = ck,
            1 => im[k] = ck,
            2 => re[k] = -ck,
            _ => im[k] = -ck,
        }
    }
    (
        Polynomial::new(re).unwrap_or_else(|_| p.scale(0.0)),
        Polynomial::new(im).unwrap_or_else(|_| p.scale(0.0)),
    )
}

/// The even part of `p` as a polynomial in x = ω²: Σ p₂ₖ xᵏ.
pub(crate) fn even_in_w2(p: &Polynomial) -> Polynomial {
    let c: Vec<f64> = p.coeffs().iter().step_by(2).copied().collect();
    Polynomial::new(c).unwrap_or_else(|_| p.scale(0.0))
}

/// The odd part of `p` divided by ω, as a polynomial in x = ω²: Σ p₂ₖ₊₁ xᵏ.
pub(crate) fn odd_over_w_in_w2(p: &Polynomial) -> Polynomial {
    let c: Vec<f64> = p.coeffs().iter().skip(1).step_by(2).copied().collect();
    Polynomial::new(c).unwrap_or_else(|_| p.scale(0.0))
}

/// Positive real roots ω of an even polynomial in ω given as a polynomial `q` in x = ω².
/// Working in x halves the degree and avoids the ±ω symmetry that stalls QR iterations.
pub(crate) fn positive_roots_in_w2(q: &Polynomial) -> Result<Vec<f64>> {
    if q.is_zero() || q.degree() == 0 {
        return Ok(Vec::new());
    }
    Ok(positive_real_roots(q)?.into_iter().map(f64::sqrt).collect())
}

/// Positive real roots of a real polynomial, each polished by Newton's method in real
/// arithmetic; roots whose imaginary part is not negligible are discarded.
pub(crate) fn positive_real_roots(p: &Polynomial) -> Result<Vec<f64>> {
    let dp = p.derivative();
    let mut out = Vec::new();
    for z in p.roots()? {
        if z.re <= 0.0 || z.im.abs() > 1e-6 * z.re.abs().max(1e-12) {
            continue;
        }
        let mut w = z.re;
        for _ in 0..8 {
            let d = dp.eval(w);
            if d == 0.0 {
                break;
            }
            let step = p.eval(w) / d;
            if !step.is_finite() {
                break;
            }
            let cand = w - step;
            if cand > 0.0 && p.eval(cand).abs() <= p.eval(w).abs() {
                w = cand;
            } else {
                break;
            }
        }
        out.push(w);
    }
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    Ok(out)
}

impl Lti for TransferFunction {
    fn outputs(&self) -> usize {
        1
    }
    fn inputs(&self) -> usize {
        1
    }
    fn sample_time_s(&self) -> Option<f64> {
        None
    }
    fn poles(&self) -> Result<Vec<Complex64>> {
        self.den.roots()
    }
    fn eval(&self, point: Complex64) -> Result<DMatrix<Complex64>> {
        Ok(DMatrix::from_element(1, 1, self.eval_at(point)))
    }
    fn dc_gain(&self) -> Result<DMatrix<f64>> {
        let n0 = self.num.eval(0.0);
        let d0 = self.den.eval(0.0);
        let g = if d0 != 0.0 {
            n0 / d0
        } else if n0 == 0.0 {
            // Cancelling zero and pole at the origin: use the lowest non-zero terms.
            let lo_n = self.num.coeffs().iter().position(|&c| c != 0.0);
            let lo_d = self.den.coeffs().iter().position(|&c| c != 0.0);
            match (lo_n, lo_d) {
                (Some(a), Some(b)) if a == b => self.num.coeffs()[a] / self.den.coeffs()[b],
                (Some(a), Some(b)) if a > b => 0.0,
                _ => f64::INFINITY,
            }
        } else {
            f64::INFINITY * n0.signum()
        };
        Ok(DMatrix::from_element(1, 1, g))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gxx() -> TransferFunction {
        TransferFunction::second_order(3197.0, 0.4902, 171.2).unwrap()
    }

    #[test]
    fn dc_gain_and_poles() {
        let g = gxx();
        assert!((g.dc_gain().unwrap()[(0, 0)] - 3197.0 / 171.2).abs() < 1e-12);
        let p = g.poles().unwrap();
        assert!((p[0].re + 0.2451).abs() < 1e-12);
        assert!((p[0].im.abs() - (171.2f64 - 0.2451f64 * 0.2451).sqrt()).abs() < 1e-10);
    }

    #[test]
    fn peak_of_second_order_matches_formula() {
        let (k, c, w2) = (3197.0, 0.4902, 171.2);
        let g = TransferFunction::second_order(k, c, w2).unwrap();
        let pk = g.peak_gain().unwrap();
        let wr = (w2 - c * c / 2.0f64).sqrt();
        assert!((pk.omega_rad_s - wr).abs() < 1e-10 * wr, "{pk:?} vs {wr}");
        let expected = k / (c * (w2 - c * c / 4.0f64).sqrt());
        assert!((pk.gain - expected).abs() < 1e-9 * expected);
        // Overdamped: the peak is at DC.
        let od = TransferFunction::second_order(1.0, 30.0, 171.2).unwrap();
        assert_eq!(od.peak_gain().unwrap().omega_rad_s, 0.0);
    }

    #[test]
    fn improper_is_rejected_for_realisation() {
        let g = TransferFunction::from_coeffs(&[1.0, 0.0, 1.0], &[1.0, 1.0]).unwrap();
        assert!(matches!(
            g.to_ss(),
            Err(SimError::Improper { num: 2, den: 1 })
        ));
        assert!(TransferFunction::from_coeffs(&[1.0], &[0.0]).is_err());
    }

    #[test]
    fn deserialisation_validates() {
        let g = gxx();
        let json = serde_json::to_string(&g).unwrap();
        let back: TransferFunction = serde_json::from_str(&json).unwrap();
        assert_eq!(back, g);
        assert!(serde_json::from_str::<TransferFunction>(r#"{"num":[1.0],"den":[]}"#).is_err());
        assert!(
            serde_json::from_str::<TransferFunction>(r#"{"num":[1.0],"den":[0.0, 0.0]}"#).is_err()
        );
        let trimmed: Polynomial = serde_json::from_str("[1.0, 2.0, 0.0]").unwrap();
        assert_eq!(trimmed.degree(), 1);
    }

    #[test]
    fn feedback_of_integrator() {
        let g = TransferFunction::from_coeffs(&[1.0], &[1.0, 0.0]).unwrap();
        let one = TransferFunction::from_coeffs(&[1.0], &[1.0]).unwrap();
        let cl = g.feedback(&one, -1.0).unwrap();
        assert_eq!(cl.den().to_descending(), vec![1.0, 1.0]);
    }
}
