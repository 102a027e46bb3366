//! Real polynomials in one variable.

use crate::error::{ensure_finite, Result, SimError};
use crate::numerics::linalg;
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// A real polynomial `c[0] + c[1] x + ... + c[n] x^n`, stored with ascending powers.
///
/// Trailing (highest-power) exact zeros are trimmed, so [`Polynomial::degree`] is the true
/// degree. The zero polynomial has no coefficients.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<f64>", into = "Vec<f64>")]
pub struct Polynomial {
    coeffs: Vec<f64>,
}

/// Deserialised coefficients are checked like any other input (finite, trimmed).
impl TryFrom<Vec<f64>> for Polynomial {
    type Error = SimError;
    fn try_from(ascending: Vec<f64>) -> Result<Self> {
        Self::new(ascending)
    }
}

impl From<Polynomial> for Vec<f64> {
    fn from(p: Polynomial) -> Self {
        p.coeffs
    }
}

impl Polynomial {
    /// Builds a polynomial from ascending coefficients (`c[0]` is the constant term).
    pub fn new(ascending: Vec<f64>) -> Result<Self> {
        ensure_finite("polynomial coefficients", ascending.iter())?;
        Ok(Self::from_finite(ascending))
    }

    /// Builds a polynomial from descending coefficients, the order MATLAB and python-control use
    /// (`[1.0, 0.49, 171.2]` is `s² + 0.49 s + 171.2`).
    pub fn from_descending(descending: &[f64]) -> Result<Self> {
        Self::new(descending.iter().rev().copied().collect())
    }

    fn from_finite(mut coeffs: Vec<f64>) -> Self {
        while coeffs.last() == Some(&0.0) {
            coeffs.pop();
        }
        Self { coeffs }
    }

    /// The constant polynomial `c`.
    pub fn constant(c: f64) -> Result<Self> {
        Self::new(vec![c])
    }

    /// The polynomial with the given roots and leading coefficient `gain`. Complex roots must come
    /// in conjugate pairs for the result to be real; imaginary residue is discarded.
    pub fn from_roots(roots: &[Complex64], gain: f64) -> Result<Self> {
        let mut c = vec![Complex64::new(gain, 0.0)];
        for r in roots {
            let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
            for (k, ck) in c.iter().enumerate() {
                next[k + 1] += ck;
                next[k] -= ck * r;
            }
            c = next;
        }
        Self::new(c.into_iter().map(|z| z.re).collect())
    }

    /// Ascending coefficients.
    pub fn coeffs(&self) -> &[f64] {
        &self.coeffs
    }

    /// Descending coefficients (MATLAB order).
    pub fn to_descending(&self) -> Vec<f64> {
        self.coeffs.iter().rev().copied().collect()
    }

    /// True for the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.coeffs.is_empty()
    }

    /// Degree; the zero polynomial has degree 0 here (check [`Polynomial::is_zero`]).
    pub fn degree(&self) -> usize {
        self.coeffs.len().saturating_sub(1)
    }

    /// Coefficient of the highest power (0 for the zero polynomial).
    pub fn leading(&self) -> f64 {
        self.coeffs.last().copied().unwrap_or(0.0)
    }

    /// Value at a real point (Horner).
    pub fn eval(&self, x: f64) -> f64 {
        self.coeffs.iter().rev().fold(0.0, |acc, &c| acc * x + c)
    }

    /// Value at a complex point (Horner).
    pub fn eval_complex(&self, z: Complex64) -> Complex64 {
        self.coeffs
            .iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * z + c)
    }

    /// First derivative.
    pub fn derivative(&self) -> Self {
        Self::from_finite(
            self.coeffs
                .iter()
                .enumerate()
                .skip(1)
                .map(|(k, &c)| k as f64 * c)
                .collect(),
        )
    }

    /// Product of two polynomials.
    pub fn mul(&self, other: &Self) -> Self {
        if self.is_zero() || other.is_zero() {
            return Self { coeffs: Vec::new() };
        }
        let mut c = vec![0.0; self.coeffs.len() + other.coeffs.len() - 1];
        for (i, a) in self.coeffs.iter().enumerate() {
            for (j, b) in other.coeffs.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Self::from_finite(c)
    }

    /// Sum of two polynomials.
    pub fn add(&self, other: &Self) -> Self {
        let n = self.coeffs.len().max(other.coeffs.len());
        let c = (0..n)
            .map(|k| self.coeffs.get(k).unwrap_or(&0.0) + other.coeffs.get(k).unwrap_or(&0.0))
            .collect();
        Self::from_finite(c)
    }

    /// Difference `self - other`.
    pub fn sub(&self, other: &Self) -> Self {
        self.add(&other.scale(-1.0))
    }

    /// Every coefficient times `k`.
    pub fn scale(&self, k: f64) -> Self {
        Self::from_finite(self.coeffs.iter().map(|c| c * k).collect())
    }

    /// Roots, as eigenvalues of the balanced companion matrix, each polished by Newton steps on
    /// the polynomial itself; sorted by real part then imaginary part.
    pub fn roots(&self) -> Result<Vec<Complex64>> {
        if self.is_zero() {
            return Err(SimError::InvalidArgument(
                "the zero polynomial has no finite set of roots".into(),
            ));
        }
        // Roots at zero: strip them exactly, companion matrices lose accuracy there.
        let zeros_at_origin = self.coeffs.iter().take_while(|&&c| c == 0.0).count();
        let reduced = &self.coeffs[zeros_at_origin..];
        let n = reduced.len() - 1;
        let mut roots = vec![Complex64::new(0.0, 0.0); zeros_at_origin];
        if n > 0 {
            let lead = reduced[n];
            let mut comp = DMatrix::<f64>::zeros(n, n);
            for j in 0..n {
                comp[(0, j)] = -reduced[n - 1 - j] / lead;
            }
            for i in 1..n {
                comp[(i, i - 1)] = 1.0;
            }
            let p = Self::from_finite(reduced.to_vec());
            let dp = p.derivative();
            for r in linalg::eigenvalues(&comp)? {
                roots.push(polish_root(&p, &dp, r));
            }
        }
        linalg::sort_complex(&mut roots);
        Ok(roots)
    }
}

/// A few Newton steps on `p`, kept only while they reduce |p|; keeps conjugate symmetry for
/// real roots by snapping tiny imaginary parts of real inputs.
fn polish_root(p: &Polynomial, dp: &Polynomial, mut z: Complex64) -> Complex64 {
    let mut best = p.eval_complex(z).norm();
    for _ in 0..4 {
        let d = dp.eval_complex(z);
        if d.norm() == 0.0 {
            break;
        }
        let cand = z - p.eval_complex(z) / d;
        let val = p.eval_complex(cand).norm();
        if val.is_finite() && val < best {
            z = cand;
            best = val;
        } else {
            break;
        }
    }
    if z.im.abs() <= 1e-14 * z.re.abs().max(1e-300) {
        z.im = 0.0;
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eval_and_degree() {
        let p = Polynomial::from_descending(&[1.0, 0.4902, 171.2]).unwrap();
        assert_eq!(p.degree(), 2);
        assert_eq!(p.eval(0.0), 171.2);
        assert!((p.eval(2.0) - (4.0 + 0.9804 + 171.2)).abs() < 1e-12);
        assert_eq!(Polynomial::new(vec![1.0, 0.0, 0.0]).unwrap().degree(), 0);
    }

    #[test]
    fn roots_of_quadratic() {
        let p = Polynomial::from_descending(&[1.0, 3.0, 2.0]).unwrap();
        let r = p.roots().unwrap();
        assert!((r[0].re + 2.0).abs() < 1e-14 && (r[1].re + 1.0).abs() < 1e-14);
    }

    #[test]
    fn roots_round_trip_through_from_roots() {
        let roots = [
            Complex64::new(-1.0, 2.0),
            Complex64::new(-1.0, -2.0),
            Complex64::new(-0.5, 0.0),
            Complex64::new(0.0, 0.0),
        ];
        let p = Polynomial::from_roots(&roots, 3.0).unwrap();
        let mut r = p.roots().unwrap();
        let mut expected = roots.to_vec();
        linalg::sort_complex(&mut expected);
        linalg::sort_complex(&mut r);
        for (a, b) in r.iter().zip(&expected) {
            assert!((a - b).norm() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn rejects_non_finite() {
        assert!(Polynomial::new(vec![1.0, f64::NAN]).is_err());
        assert!(Polynomial::new(vec![]).unwrap().roots().is_err());
    }
}
