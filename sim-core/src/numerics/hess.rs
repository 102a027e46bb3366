//! Transfer-matrix evaluation through a Hessenberg form: balance A, reduce it once to upper
//! Hessenberg H = QᵀAQ, and each point s then costs an O(n²) solve of (sI − H)X = QᵀB instead
//! of a dense O(n³) LU. Works for any A (no diagonalisability needed), which is what frequency
//! responses, σ_max scans and the H∞ iteration want.
//!
//! Written here: nalgebra has the Hessenberg reduction but no shifted Hessenberg solver.

use nalgebra::DMatrix;
use num_complex::Complex64;

/// A realisation (H, B̂, Ĉ) similar to (A, B, C) with H upper Hessenberg, and the scratch of
/// its solves.
#[derive(Debug, Clone)]
pub struct HessForm {
    n: usize,
    m: usize,
    p: usize,
    h: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    lu: Vec<Complex64>,
    x: Vec<Complex64>,
}

impl HessForm {
    /// Upper Hessenberg H = Qᵀ D⁻¹ A D Q (D the balancing scaling), column-major n×n.
    pub fn h(&self) -> &[f64] {
        &self.h
    }

    /// B̂ = β Qᵀ D⁻¹ B, column-major n×m.
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// Ĉ = β⁻¹ C D Q, column-major p×n (β splits the gain evenly between B̂ and Ĉ).
    pub fn c(&self) -> &[f64] {
        &self.c
    }

    /// The form of (A, B, C); A square n×n, B n×m, C p×n, all finite.
    pub fn new(a: &DMatrix<f64>, b_in: &DMatrix<f64>, c_in: &DMatrix<f64>) -> Self {
        let (n, m, p) = (a.nrows(), b_in.ncols(), c_in.nrows());
        let mut a = a.clone();
        let dscale = crate::numerics::linalg::balance_safe(&mut a);
        let mut h = a.as_slice().to_vec();
        let q = crate::numerics::hqr::hessenberg_with_q(&mut h, n);
        // B̂ = Qᵀ D⁻¹ B and Ĉ = C D Q.
        let mut b = vec![0.0; n * m];
        for k in 0..m {
            for j in 0..n {
                b[j + k * n] = (0..n)
                    .map(|i| q[i + j * n] * b_in[(i, k)] / dscale[i])
                    .sum();
            }
        }
        let mut c = vec![0.0; p * n];
        for j in 0..n {
            for r in 0..p {
                c[r + j * p] = (0..n)
                    .map(|i| c_in[(r, i)] * dscale[i] * q[i + j * n])
                    .sum();
            }
        }
        // Split the gain evenly between B̂ and Ĉ: G is unchanged, the Hamiltonian's two
        // off-diagonal blocks come out of the same size.
        let nb = b.iter().map(|v| v * v).sum::<f64>().sqrt();
        let nc = c.iter().map(|v| v * v).sum::<f64>().sqrt();
        if nb > 0.0 && nc > 0.0 && (nc / nb).is_finite() {
            let beta = (nc / nb).sqrt();
            b.iter_mut().for_each(|v| *v *= beta);
            c.iter_mut().for_each(|v| *v /= beta);
        }
        Self {
            n,
            m,
            p,
            h,
            b,
            c,
            lu: vec![Complex64::new(0.0, 0.0); n * n],
            x: vec![Complex64::new(0.0, 0.0); n * m],
        }
    }

    /// C(sI − A)⁻¹B (without D) into `out` (p×m): (sI − H) X = B̂ by Gaussian elimination
    /// with adjacent-row pivoting (H is Hessenberg: O(n²) work), then Ĉ X. Returns false when
    /// a pivot was exactly zero (s is an eigenvalue of A); `out` is then huge, not exact.
    pub fn eval_into(&mut self, s: Complex64, out: &mut DMatrix<Complex64>) -> bool {
        let (n, m, p) = (self.n, self.m, self.p);
        let (lu, x) = (&mut self.lu, &mut self.x);
        for (l, h) in lu.iter_mut().zip(&self.h) {
            *l = Complex64::new(-h, 0.0);
        }
        for i in 0..n {
            lu[i + i * n] += s;
        }
        for (xv, bv) in x.iter_mut().zip(&self.b) {
            *xv = Complex64::new(*bv, 0.0);
        }
        let tiny = f64::MIN_POSITIVE.sqrt();
        let mut regular = true;
        for k in 0..n.saturating_sub(1) {
            if lu[k + 1 + k * n].norm_sqr() > lu[k + k * n].norm_sqr() {
                for j in k..n {
                    lu.swap(k + j * n, k + 1 + j * n);
                }
                for r in 0..m {
                    x.swap(k + r * n, k + 1 + r * n);
                }
            }
            if lu[k + k * n].norm_sqr() == 0.0 {
                lu[k + k * n] = Complex64::new(tiny, 0.0);
                regular = false;
            }
            let l = lu[k + 1 + k * n] / lu[k + k * n];
            for j in k + 1..n {
                let u = lu[k + j * n];
                lu[k + 1 + j * n] -= l * u;
            }
            for r in 0..m {
                let u = x[k + r * n];
                x[k + 1 + r * n] -= l * u;
            }
        }
        if n > 0 && lu[n * n - 1].norm_sqr() == 0.0 {
            lu[n * n - 1] = Complex64::new(tiny, 0.0);
            regular = false;
        }
        for r in 0..m {
            let xr = &mut x[r * n..(r + 1) * n];
            for k in (0..n).rev() {
                let v = xr[k] / lu[k + k * n];
                xr[k] = v;
                let col = &lu[k * n..k * n + k];
                for (xi, li) in xr[..k].iter_mut().zip(col) {
                    *xi -= li * v;
                }
            }
        }
        for r in 0..m {
            for i in 0..p {
                let mut acc = Complex64::new(0.0, 0.0);
                for j in 0..n {
                    acc += self.c[i + j * p] * x[j + r * n];
                }
                out[(i, r)] = acc;
            }
        }
        regular
    }
}
