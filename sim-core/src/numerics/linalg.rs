//! Small dense linear-algebra helpers on top of nalgebra that are safe on user data.
//!
//! nalgebra's `complex_eigenvalues` iterates without bound and `exp` unwraps an LU solve; both
//! are wrapped here so that non-finite or pathological input becomes a [`SimError`] instead of a
//! hang or a panic.

use crate::error::{ensure_finite, Result, SimError};
use nalgebra::linalg::balancing::balance_parlett_reinsch;
use nalgebra::{DMatrix, Schur};
use num_complex::Complex64;

/// Eigenvalues of a real square matrix, balanced first (Parlett–Reinsch), sorted by real part
/// then imaginary part.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>> {
    if !a.is_square() {
        return Err(SimError::Dimension(format!(
            "eigenvalues need a square matrix, got {}x{}",
            a.nrows(),
            a.ncols()
        )));
    }
    ensure_finite("matrix", a.iter())?;
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    if n == 1 {
        return Ok(vec![Complex64::new(a[(0, 0)], 0.0)]);
    }
    // Scale by a power of two so the largest entry is near 1 (exact, eigenvalues scale with
    // it): balancing squares entries and would overflow, and loop forever, on huge ones.
    let big = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if big == 0.0 {
        return Ok(vec![Complex64::new(0.0, 0.0); n]);
    }
    let k = big.log2().round().clamp(-1000.0, 1000.0) as i32;
    let (down, up) = (2f64.powi(-k), 2f64.powi(k));
    let mut m = a * down;
    balance_safe(&mut m);
    // Eigenvalues-only Francis QR first (about a third of the work of a full Schur form); the
    // Schur path below is the fallback when it does not converge.
    let mut work = m.as_slice().to_vec();
    if let Some(mut ev) = crate::numerics::hqr::eigenvalues_hqr(&mut work, n) {
        for z in ev.iter_mut() {
            *z *= up;
        }
        sort_complex(&mut ev);
        return Ok(ev);
    }
    // A multiple eigenvalue with several eigenvectors (a repeated pole of a similarity
    // transform, as python-control's `rss` makes) can stall the neighbour-wise deflation test
    // of both solvers: the same iteration with a norm-wise test as well converges there.
    // Balanced first, then as given (scaled only): balancing changes the rounding of the
    // Hessenberg reduction, so the two are different attempts.
    for attempt in [m.as_slice().to_vec(), (a * down).as_slice().to_vec()] {
        let mut work = attempt;
        if let Some(mut ev) = crate::numerics::hqr::eigenvalues_hqr_normwise(&mut work, n) {
            for z in ev.iter_mut() {
                *z *= up;
            }
            sort_complex(&mut ev);
            return Ok(ev);
        }
    }
    let schur = match Schur::try_new(m.clone(), f64::EPSILON, 1000 * n) {
        Some(s) => s,
        None => {
            // Francis steps can stall on matrices with exactly symmetric spectra (±λ); an
            // orthogonal similarity by a fixed Householder reflector breaks the structure
            // without changing the eigenvalues.
            let v = nalgebra::DVector::from_fn(n, |i, _| {
                1.0 + 0.618_033_988_75 * (i as f64 * 1.7).sin()
            });
            let h = DMatrix::<f64>::identity(n, n) - (&v * v.transpose()) * (2.0 / v.dot(&v));
            Schur::try_new(&h * m * &h, f64::EPSILON, 1000 * n).ok_or_else(|| {
                SimError::Numerical("eigenvalue iteration did not converge".into())
            })?
        }
    };
    let mut ev: Vec<Complex64> = schur.complex_eigenvalues().iter().copied().collect();
    for z in ev.iter_mut() {
        *z *= up;
    }
    if ev.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
        return Err(SimError::Numerical("eigenvalues are not finite".into()));
    }
    sort_complex(&mut ev);
    Ok(ev)
}

/// Parlett–Reinsch balancing (a diagonal similarity D⁻¹AD by powers of two), skipped when the
/// entries are so large that their squares would overflow (nalgebra's loop does not terminate
/// on infinities). Returns the diagonal of D (all ones when skipped).
pub fn balance_safe(m: &mut DMatrix<f64>) -> nalgebra::DVector<f64> {
    let big = m.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
    if !(big.is_finite() && big < 1e100 && m.is_square()) {
        return nalgebra::DVector::from_element(m.nrows(), 1.0);
    }
    balance_parlett_reinsch(m)
}

/// Sorts complex numbers by real part, then imaginary part (total order on finite values).
pub fn sort_complex(v: &mut [Complex64]) {
    v.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
}

/// Matrix exponential e^M by scaling and squaring with Padé approximants (Higham 2005, as in
/// nalgebra), with the input checked for finiteness so the internal LU solve cannot fail.
pub fn expm(m: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    if !m.is_square() {
        return Err(SimError::Dimension("expm needs a square matrix".into()));
    }
    ensure_finite("matrix", m.iter())?;
    if m.nrows() == 0 {
        return Ok(m.clone());
    }
    // Scaling and squaring copes with large norms (it squares log2(norm) times), but nalgebra
    // estimates ‖M⁸‖ on the way, which overflows (and then never stops squaring) beyond about
    // 1e38. Time scales that far apart are refused with a clear error.
    let norm1 = (0..m.ncols())
        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if norm1 > 1e30 {
        return Err(SimError::Numerical(format!(
            "matrix exponential of a matrix with 1-norm {norm1:.3e}"
        )));
    }
    let e = m.exp();
    ensure_finite("matrix exponential", e.iter())
        .map_err(|_| SimError::Numerical("matrix exponential overflowed".into()))?;
    Ok(e)
}

/// Solves the complex linear system `M x = b` for each column of `b` by LU with partial pivoting.
pub fn solve_complex(m: DMatrix<Complex64>, b: &DMatrix<Complex64>) -> Result<DMatrix<Complex64>> {
    m.lu()
        .solve(b)
        .ok_or_else(|| SimError::Numerical("singular matrix in complex solve".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_rotation_generator() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0]);
        let ev = eigenvalues(&a).unwrap();
        assert!((ev[0] - Complex64::new(0.0, -2.0)).norm() < 1e-14);
        assert!((ev[1] - Complex64::new(0.0, 2.0)).norm() < 1e-14);
    }

    #[test]
    fn eigenvalues_reject_nan_instead_of_hanging() {
        let a = DMatrix::from_row_slice(2, 2, &[f64::NAN, 1.0, 0.0, 1.0]);
        assert!(matches!(eigenvalues(&a), Err(SimError::NonFinite(_))));
    }

    #[test]
    fn expm_of_diagonal() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -2.0]);
        let e = expm(&a).unwrap();
        assert!((e[(0, 0)] - 1f64.exp()).abs() < 1e-14);
        assert!((e[(1, 1)] - (-2f64).exp()).abs() < 1e-15);
        assert!(expm(&DMatrix::from_element(2, 2, 1e200)).is_err());
        assert!(expm(&DMatrix::from_element(2, 2, 1e35)).is_err());
        assert!(expm(&DMatrix::from_element(2, 2, 1e3)).is_err());
        let stiff = DMatrix::from_row_slice(2, 2, &[-1e6, 0.0, 0.0, -1.0]);
        assert!(expm(&stiff).is_ok());
    }
}
