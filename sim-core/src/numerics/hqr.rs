//! Eigenvalues (only) of a real square matrix: Householder reduction to Hessenberg form, then
//! Francis double-shift QR steps restricted to the active window.
//!
//! Written here rather than taken from a crate: nalgebra's `Schur` always accumulates the
//! orthogonal factor and updates the whole matrix, which costs about three times the work when
//! only eigenvalues are wanted (pole checks, the H∞ Hamiltonian test, polynomial roots), and no
//! maintained pure-Rust crate offers an eigenvalues-only solver that builds for wasm32. The
//! algorithm is the textbook one (Golub & Van Loan, *Matrix Computations*, Algorithms 7.4.2 and
//! 7.5.1–7.5.2) with LAPACK-style exceptional shifts; callers fall back to nalgebra when it
//! does not converge.

use num_complex::Complex64;

/// Reduces the column-major `n×n` matrix `a` to upper Hessenberg form H = QᵀAQ by
/// Householder similarity transforms; returns the orthogonal Q (column-major).
pub fn hessenberg_with_q(a: &mut [f64], n: usize) -> Vec<f64> {
    let mut q = vec![0.0; n * n];
    for i in 0..n {
        q[i * n + i] = 1.0;
    }
    let mut v = vec![0.0; n];
    let mut w = vec![0.0; n];
    hessenberg(a, n, &mut v, &mut w, Some(&mut q));
    q
}

/// Reduces the column-major `n×n` matrix `a` to upper Hessenberg form by Householder
/// similarity transforms, accumulating the orthogonal factor into `q` when given.
fn hessenberg(a: &mut [f64], n: usize, v: &mut [f64], w: &mut [f64], mut q: Option<&mut [f64]>) {
    for k in 0..n.saturating_sub(2) {
        let len = n - k - 1;
        let col = &a[k * n + k + 1..k * n + n];
        // Already zero below the subdiagonal (a Hessenberg input): nothing to annihilate.
        if col[1..].iter().all(|x| *x == 0.0) {
            continue;
        }
        let alpha = col.iter().map(|x| x * x).sum::<f64>().sqrt();
        let x0 = col[0];
        let r = if x0 >= 0.0 { -alpha } else { alpha };
        v[..len].copy_from_slice(col);
        v[0] = x0 - r;
        let vv: f64 = v[..len].iter().map(|x| x * x).sum();
        if vv == 0.0 {
            continue;
        }
        let beta = 2.0 / vv;
        // Left: rows k+1.., columns k+1.. (column k becomes (r, 0, …, 0) below the diagonal).
        for j in k + 1..n {
            let cj = &mut a[j * n + k + 1..j * n + n];
            let s = beta * cj.iter().zip(&v[..len]).map(|(x, y)| x * y).sum::<f64>();
            for (x, y) in cj.iter_mut().zip(&v[..len]) {
                *x -= s * y;
            }
        }
        a[k * n + k + 1] = r;
        for x in &mut a[k * n + k + 2..k * n + n] {
            *x = 0.0;
        }
        // Right: all rows, columns k+1..: A ← A − β (A v) vᵀ.
        w[..n].fill(0.0);
        for (jj, vj) in v[..len].iter().enumerate() {
            let cj = &a[(k + 1 + jj) * n..(k + 2 + jj) * n];
            for (wi, x) in w[..n].iter_mut().zip(cj) {
                *wi += x * vj;
            }
        }
        for (jj, vj) in v[..len].iter().enumerate() {
            let s = beta * vj;
            let cj = &mut a[(k + 1 + jj) * n..(k + 2 + jj) * n];
            for (x, wi) in cj.iter_mut().zip(&w[..n]) {
                *x -= s * wi;
            }
        }
        if let Some(q) = q.as_deref_mut() {
            // Q ← Q (I − β v vᵀ) on columns k+1..
            w[..n].fill(0.0);
            for (jj, vj) in v[..len].iter().enumerate() {
                let cj = &q[(k + 1 + jj) * n..(k + 2 + jj) * n];
                for (wi, x) in w[..n].iter_mut().zip(cj) {
                    *wi += x * vj;
                }
            }
            for (jj, vj) in v[..len].iter().enumerate() {
                let s = beta * vj;
                let cj = &mut q[(k + 1 + jj) * n..(k + 2 + jj) * n];
                for (x, wi) in cj.iter_mut().zip(&w[..n]) {
                    *x -= s * wi;
                }
            }
        }
    }
}

/// Householder vector for `x`: returns β with (I − β v vᵀ) x = (r, 0, …, 0), `v` written over
/// `v[..x.len()]`; β = 0 when `x` is already of that form.
fn house(x: &[f64], v: &mut [f64]) -> f64 {
    let len = x.len();
    v[..len].copy_from_slice(x);
    if len < 2 || x[1..].iter().all(|t| *t == 0.0) {
        return 0.0;
    }
    let alpha = x.iter().map(|t| t * t).sum::<f64>().sqrt();
    let r = if x[0] >= 0.0 { -alpha } else { alpha };
    v[0] = x[0] - r;
    let vv: f64 = v[..len].iter().map(|t| t * t).sum();
    if vv == 0.0 {
        0.0
    } else {
        2.0 / vv
    }
}

/// out = X·Y for column-major X (r×k) and Y (k×c), in axpy form (contiguous inner loops),
/// skipping the zero entries of Y (half of a Hessenberg matrix).
fn matmul(x: &[f64], y: &[f64], (r, k, c): (usize, usize, usize), out: &mut [f64]) {
    out[..r * c].fill(0.0);
    for j in 0..c {
        let oj = &mut out[j * r..(j + 1) * r];
        for l in 0..k {
            let ylj = y[l + j * k];
            if ylj != 0.0 {
                for (o, xv) in oj.iter_mut().zip(&x[l * r..(l + 1) * r]) {
                    *o += xv * ylj;
                }
            }
        }
    }
}

/// A Householder reflector P = I − β v vᵀ acting on indices `k..k + v.len()` of an n×n
/// column-major block.
struct Reflector<'a> {
    n: usize,
    k: usize,
    v: &'a [f64],
    beta: f64,
}

impl Reflector<'_> {
    /// x ← P·x on the columns `cols`.
    fn left(&self, x: &mut [f64], cols: std::ops::Range<usize>) {
        let (n, k) = (self.n, self.k);
        for c in cols {
            let seg = &mut x[c * n + k..c * n + k + self.v.len()];
            let s = self.beta * seg.iter().zip(self.v).map(|(a, b)| a * b).sum::<f64>();
            for (a, b) in seg.iter_mut().zip(self.v) {
                *a -= s * b;
            }
        }
    }

    /// x ← x·P on the rows `rows`; `t` is scratch of n.
    fn right(&self, x: &mut [f64], rows: std::ops::Range<usize>, t: &mut [f64]) {
        let (n, k) = (self.n, self.k);
        let t = &mut t[rows.clone()];
        t.fill(0.0);
        for (jj, vj) in self.v.iter().enumerate() {
            let col = &x[(k + jj) * n + rows.start..(k + jj) * n + rows.end];
            for (ti, a) in t.iter_mut().zip(col) {
                *ti += a * vj;
            }
        }
        for (jj, vj) in self.v.iter().enumerate() {
            let s = self.beta * vj;
            let col = &mut x[(k + jj) * n + rows.start..(k + jj) * n + rows.end];
            for (a, ti) in col.iter_mut().zip(t.iter()) {
                *a -= s * ti;
            }
        }
    }
}

/// A skew-Hamiltonian W = [[W₁₁, W₁₂], [W₂₁, W₁₁ᵀ]] (W₁₂, W₂₁ skew-symmetric) kept as its three
/// n×n column-major blocks: W₂₂ = W₁₁ᵀ is never stored, and every orthogonal symplectic
/// similarity of the PVL reduction keeps that form, so its updates of W₂₂ are skipped.
struct SkewHamiltonian {
    n: usize,
    w11: Vec<f64>,
    w12: Vec<f64>,
    w21: Vec<f64>,
}

impl SkewHamiltonian {
    /// The Frobenius norm of the whole W.
    fn norm(&self) -> f64 {
        let sq = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
        (2.0 * sq(&self.w11) + sq(&self.w12) + sq(&self.w21)).sqrt()
    }

    /// The similarity diag(P, P) at step j (P acting on k = j + 1..n): P·Wᵢⱼ·P for each block,
    /// on the entries that still matter (as the dense reduction: columns < j of the left half
    /// are already zero in the rows touched, and rows < k of W₂₁ never feed back).
    fn pair_reflector(&mut self, k: usize, v: &[f64], beta: f64, t: &mut [f64]) {
        let (n, j) = (self.n, k - 1);
        let p = Reflector { n, k, v, beta };
        p.left(&mut self.w11, j..n);
        p.left(&mut self.w21, j..n);
        p.left(&mut self.w12, k..n);
        p.right(&mut self.w11, 0..n, t);
        p.right(&mut self.w12, 0..n, t);
        p.right(&mut self.w21, k..n, t);
    }

    /// The symplectic Givens rotation M = [[C, S], [−S, C]] in the plane (r, n + r)
    /// (C = I but c at r, S = s at r only), as W ← M·W·Mᵀ: rows r and n + r, then columns r and
    /// n + r, reading W₂₂ = W₁₁ᵀ as it was before the rotation where it is needed. `t` is
    /// scratch of n.
    fn givens(&mut self, j: usize, c: f64, s: f64, t: &mut [f64]) {
        let n = self.n;
        let r = j + 1;
        let at = |i: usize, jj: usize| i + jj * n;
        // W₂₂[r, r..] = W₁₁[r.., r] and W₂₂[r.., r] = W₁₁[r, r..], before the rotation.
        let w22_row: Vec<f64> = (r..n).map(|i| self.w11[at(i, r)]).collect();
        let w22_col: Vec<f64> = (r..n).map(|i| self.w11[at(r, i)]).collect();
        // Rows: [W₁₁ W₁₂] row r with [W₂₁ W₂₂] row r, over the live columns (j.. of the left
        // half, r.. of the right half).
        for col in j..n {
            let (p, q) = (self.w11[at(r, col)], self.w21[at(r, col)]);
            self.w11[at(r, col)] = c * p + s * q;
            self.w21[at(r, col)] = -s * p + c * q;
        }
        // W₂₂[r, r..] after the row rotation, kept for the column step (its [r, r] entry).
        let t = &mut t[..n - r];
        for (k, col) in (r..n).enumerate() {
            let (p, q) = (self.w12[at(r, col)], w22_row[k]);
            self.w12[at(r, col)] = c * p + s * q;
            t[k] = -s * p + c * q;
        }
        // Columns: [W₁₁; W₂₁] column r with [W₁₂; W₂₂] column r, over the live rows (all of the
        // top half, r.. of the bottom half).
        for row in 0..n {
            let (p, q) = (self.w11[at(row, r)], self.w12[at(row, r)]);
            self.w11[at(row, r)] = c * p + s * q;
            self.w12[at(row, r)] = -s * p + c * q;
        }
        for (k, row) in (r..n).enumerate() {
            let q = if k == 0 { t[0] } else { w22_col[k] };
            let p = self.w21[at(row, r)];
            self.w21[at(row, r)] = c * p + s * q;
        }
        self.w21[at(r, j)] = 0.0;
    }

    /// The PVL reduction (Benner & Kressner): orthogonal symplectic similarities that make
    /// W₂₁ zero and W₁₁ upper Hessenberg; then the eigenvalues of W₁₁, with ‖W‖_F.
    fn eigenvalues(mut self) -> Option<(Vec<Complex64>, f64)> {
        let n = self.n;
        let w_norm = self.norm();
        if !w_norm.is_finite() {
            return None;
        }
        let at = |i: usize, jj: usize| i + jj * n;
        let mut v = vec![0.0; n];
        let mut t = vec![0.0; n];
        let mut x = vec![0.0; n];
        for j in 0..n.saturating_sub(1) {
            let (k, len) = (j + 1, n - j - 1);
            // 1. Reflector on W₂₁'s column j below its diagonal.
            x[..len].copy_from_slice(&self.w21[at(k, j)..at(k, j) + len]);
            let beta = house(&x[..len], &mut v);
            if beta != 0.0 {
                self.pair_reflector(k, &v[..len], beta, &mut t);
                for i in k + 1..n {
                    self.w21[at(i, j)] = 0.0;
                }
            }
            // 2. Symplectic Givens rotation in the plane (k, n + k) zeroing W₂₁[k, j].
            let (a, b) = (self.w11[at(k, j)], self.w21[at(k, j)]);
            if b != 0.0 {
                let r = a.hypot(b);
                self.givens(j, a / r, b / r, &mut t);
            }
            // 3. Reflector on W₁₁'s column j below its subdiagonal: Hessenberg there.
            x[..len].copy_from_slice(&self.w11[at(k, j)..at(k, j) + len]);
            let beta = house(&x[..len], &mut v);
            if beta != 0.0 {
                self.pair_reflector(k, &v[..len], beta, &mut t);
                for i in k + 1..n {
                    self.w11[at(i, j)] = 0.0;
                }
            }
        }
        let mut work = self.w11.clone();
        eigenvalues_hqr(&mut work, n)
            .or_else(|| eigenvalues_hqr_normwise(&mut self.w11, n))
            .map(|mu| (mu, w_norm))
    }
}

/// The eigenvalues of H², for a real Hamiltonian matrix H (`2n×2n`, column-major): the n
/// values μᵢ = λᵢ² where the eigenvalues of H are ±λᵢ. Van Loan's square-reduced method (Van
/// Loan, *Linear Algebra Appl.* 61, 1984; Benner & Kressner's PVL form): W = H² is
/// skew-Hamiltonian, an orthogonal symplectic similarity (paired Householder reflectors and
/// symplectic Givens rotations) brings it to [[W₁₁, W₁₂], [0, W₁₁ᵀ]] with W₁₁ upper Hessenberg,
/// and the eigenvalues of W are those of the n×n W₁₁, each twice. That is about a third of
/// the work of the 2n×2n QR iteration, at the price of accuracy ε‖H‖²/|λ| instead of ε‖H‖ for
/// small |λ| — callers that need to trust small eigenvalues check `|μ|` against ε‖H‖².
///
/// Returns the μᵢ with the Frobenius norm of H², the scale of their absolute error.
///
/// Written here: no Rust crate offers a structure-preserving Hamiltonian eigensolver. `None`
/// when the QR iteration does not converge.
pub fn hamiltonian_squared_eigenvalues(h: &[f64], n: usize) -> Option<(Vec<Complex64>, f64)> {
    let nn = 2 * n;
    debug_assert_eq!(h.len(), nn * nn);
    if n == 0 {
        return Some((Vec::new(), 0.0));
    }
    // W = H² from the blocks of H = [[A, G], [K, −Aᵀ]] (G, K symmetric):
    // W₁₁ = A² + GK, W₁₂ = AG − (AG)ᵀ, W₂₁ = KA − (KA)ᵀ, W₂₂ = W₁₁ᵀ — four n×n products
    // instead of one 2n×2n one.
    let blk = |r0: usize, c0: usize| -> Vec<f64> {
        let mut out = vec![0.0; n * n];
        for j in 0..n {
            out[j * n..(j + 1) * n].copy_from_slice(&h[r0 + (c0 + j) * nn..r0 + (c0 + j) * nn + n]);
        }
        out
    };
    let (a, g, k) = (blk(0, 0), blk(0, n), blk(n, 0));
    // C = X·Y for column-major n×n (axpy form, contiguous inner loops).
    let mul = |x: &[f64], y: &[f64], out: &mut [f64]| matmul(x, y, (n, n, n), out);
    let mut p1 = vec![0.0; n * n];
    let mut p2 = vec![0.0; n * n];
    let mut w11 = vec![0.0; n * n];
    mul(&a, &a, &mut p1);
    mul(&g, &k, &mut p2);
    for (w, (x, y)) in w11.iter_mut().zip(p1.iter().zip(&p2)) {
        *w = x + y;
    }
    let (mut w12, mut w21) = (vec![0.0; n * n], vec![0.0; n * n]);
    mul(&a, &g, &mut p1);
    mul(&k, &a, &mut p2);
    for j in 0..n {
        for i in 0..n {
            w12[i + j * n] = p1[i + j * n] - p1[j + i * n];
            w21[i + j * n] = p2[i + j * n] - p2[j + i * n];
        }
    }
    SkewHamiltonian { n, w11, w12, w21 }.eigenvalues()
}

/// As [`hamiltonian_squared_eigenvalues`] for the Hamiltonian of a strictly proper system,
/// H = [[A, BBᵀ/γ], [−CᵀC/γ, −Aᵀ]] (`a` n×n, `b` n×m, `c` p×n, column-major), with W = H²
/// formed from the low-rank factors: W₁₁ = A² − B(CB)ᵀC/γ², W₁₂ = (AB)Bᵀ/γ − its transpose,
/// W₂₁ = −Cᵀ(CA)/γ − its transpose. With m, p ≪ n that is n³ (A², fewer for a Hessenberg A)
/// plus O(n²(m + p)) instead of four n×n products.
pub fn hamiltonian_squared_eigenvalues_low_rank(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    (n, m, p): (usize, usize, usize),
    gamma: f64,
) -> Option<(Vec<Complex64>, f64)> {
    debug_assert!(a.len() == n * n && b.len() == n * m && c.len() == p * n);
    if n == 0 {
        return Some((Vec::new(), 0.0));
    }
    let mut w11 = vec![0.0; n * n];
    let (mut w12, mut w21) = (vec![0.0; n * n], vec![0.0; n * n]);
    // A² (the zeros of a Hessenberg A skipped), AB (n×m) and CA (p×n).
    matmul(a, a, (n, n, n), &mut w11);
    let (mut ab, mut ca) = (vec![0.0; n * m], vec![0.0; p * n]);
    matmul(a, b, (n, n, m), &mut ab);
    matmul(c, a, (p, n, n), &mut ca);
    let g2 = 1.0 / (gamma * gamma);
    // M = (CB)ᵀ (m×p), N = M·C (m×n); W₁₁ −= B·N/γ².
    let mut nm = vec![0.0; m * n];
    for r in 0..p {
        for k in 0..m {
            let cb: f64 = (0..n).map(|i| c[r + i * p] * b[i + k * n]).sum();
            for j in 0..n {
                nm[k + j * m] += cb * c[r + j * p];
            }
        }
    }
    for j in 0..n {
        for i in 0..n {
            let mut bn = 0.0;
            let mut agij = 0.0;
            let mut agji = 0.0;
            for k in 0..m {
                bn += b[i + k * n] * nm[k + j * m];
                agij += ab[i + k * n] * b[j + k * n];
                agji += ab[j + k * n] * b[i + k * n];
            }
            let mut kaij = 0.0;
            let mut kaji = 0.0;
            for r in 0..p {
                kaij += c[r + i * p] * ca[r + j * p];
                kaji += c[r + j * p] * ca[r + i * p];
            }
            w11[i + j * n] -= bn * g2;
            w12[i + j * n] = (agij - agji) / gamma;
            w21[i + j * n] = -(kaij - kaji) / gamma;
        }
    }
    SkewHamiltonian { n, w11, w12, w21 }.eigenvalues()
}

/// Eigenvalues of a real 2×2 block [[a, b], [c, d]].
fn eig2(a: f64, b: f64, c: f64, d: f64) -> (Complex64, Complex64) {
    let p = 0.5 * (a - d);
    let disc = p * p + b * c;
    let mean = 0.5 * (a + d);
    if disc >= 0.0 {
        let s = disc.sqrt();
        // The root of larger magnitude from the sum, the other from the determinant, so
        // neither suffers cancellation.
        let big = if mean >= 0.0 { mean + s } else { mean - s };
        let det = a * d - b * c;
        let small = if big != 0.0 { det / big } else { mean - s };
        (Complex64::new(big, 0.0), Complex64::new(small, 0.0))
    } else {
        let s = (-disc).sqrt();
        (Complex64::new(mean, s), Complex64::new(mean, -s))
    }
}

/// 3-element Householder reflector of (x, y, z): returns (v, β) with (I − βvvᵀ)(x, y, z)ᵀ
/// along e₁, or β = 0 when the vector is zero.
#[inline]
fn house3(x: f64, y: f64, z: f64) -> ([f64; 3], f64) {
    let alpha = (x * x + y * y + z * z).sqrt();
    if alpha == 0.0 {
        return ([0.0; 3], 0.0);
    }
    let v0 = if x >= 0.0 { x + alpha } else { x - alpha };
    let v = [v0, y, z];
    let vv = v0 * v0 + y * y + z * z;
    (v, 2.0 / vv)
}

/// Eigenvalues of the column-major `n×n` matrix `a` (destroyed), or `None` when the QR
/// iteration does not converge within `30·n` steps per eigenvalue or meets non-finite values.
pub fn eigenvalues_hqr(a: &mut [f64], n: usize) -> Option<Vec<Complex64>> {
    francis(a, n, false)
}

/// [`eigenvalues_hqr`] with a norm-wise deflation test as well: a subdiagonal entry is also
/// set to zero when it is below n·ε·max|hᵢⱼ| (a backward error of the same size as the whole
/// iteration's), not only below ε times its two diagonal neighbours. The neighbour test alone
/// can wait forever on a multiple eigenvalue with several eigenvectors (a triple real pole of
/// a random similarity, as python-control's `rss` makes): exact arithmetic would give a zero
/// subdiagonal there, rounding leaves one of size ε‖A‖ that is large against the diagonal,
/// and the shifts — equal to the multiple eigenvalue — no longer shrink it. The fallback of
/// callers when the plain iteration does not converge.
pub fn eigenvalues_hqr_normwise(a: &mut [f64], n: usize) -> Option<Vec<Complex64>> {
    francis(a, n, true)
}

fn francis(a: &mut [f64], n: usize, normwise: bool) -> Option<Vec<Complex64>> {
    debug_assert_eq!(a.len(), n * n);
    let mut out = Vec::with_capacity(n);
    if n == 0 {
        return Some(out);
    }
    let mut v = vec![0.0; n];
    let mut w = vec![0.0; n];
    hessenberg(a, n, &mut v, &mut w, None);
    let idx = |i: usize, j: usize| i + j * n;
    let norm = a.iter().map(|x| x.abs()).fold(0.0f64, f64::max);
    if !norm.is_finite() {
        return None;
    }
    if norm == 0.0 {
        return Some(vec![Complex64::new(0.0, 0.0); n]);
    }
    let eps = f64::EPSILON;
    // The norm-wise test's scale: n·max|hᵢⱼ|, the size of the Householder reduction's own
    // backward error.
    let norm_tol = n as f64 * norm;
    let mut hi = n - 1;
    let mut its = 0usize;
    let max_its = 30 * n.max(10);
    let mut total = 0usize;
    loop {
        // Find the start l of the unreduced block ending at hi.
        let mut l = hi;
        while l > 0 {
            let s = a[idx(l - 1, l - 1)].abs() + a[idx(l, l)].abs();
            let s = if s == 0.0 { norm } else { s };
            let sub = a[idx(l, l - 1)].abs();
            if sub <= eps * s || (normwise && sub <= eps * norm_tol) {
                a[idx(l, l - 1)] = 0.0;
                break;
            }
            l -= 1;
        }
        if l == hi {
            out.push(Complex64::new(a[idx(hi, hi)], 0.0));
            its = 0;
            if hi == 0 {
                break;
            }
            hi -= 1;
            continue;
        }
        if l + 1 == hi {
            let (e1, e2) = eig2(
                a[idx(hi - 1, hi - 1)],
                a[idx(hi - 1, hi)],
                a[idx(hi, hi - 1)],
                a[idx(hi, hi)],
            );
            out.push(e1);
            out.push(e2);
            its = 0;
            if hi < 2 {
                break;
            }
            hi -= 2;
            continue;
        }
        its += 1;
        total += 1;
        if its > max_its || total > max_its * n {
            return None;
        }
        // Shifts: the trailing 2×2's eigenvalues (sum s, product t), or an exceptional pair
        // every 10 iterations without deflation (breaks cycles such as exactly symmetric ±λ
        // spectra).
        let (s, t) = if its.is_multiple_of(10) {
            let e = a[idx(hi, hi - 1)].abs() + a[idx(hi - 1, hi - 2)].abs();
            let h11 = 0.75 * e + a[idx(hi, hi)];
            (2.0 * h11, h11 * h11 + 0.4375 * e * e)
        } else {
            let (p, q) = (a[idx(hi - 1, hi - 1)], a[idx(hi, hi)]);
            (p + q, p * q - a[idx(hi - 1, hi)] * a[idx(hi, hi - 1)])
        };
        // First column of (H − σ₁)(H − σ₂) = H² − sH + tI.
        let (h00, h10, h01, h11) = (
            a[idx(l, l)],
            a[idx(l + 1, l)],
            a[idx(l, l + 1)],
            a[idx(l + 1, l + 1)],
        );
        let mut x = h00 * h00 + h01 * h10 - s * h00 + t;
        let mut y = h10 * (h00 + h11 - s);
        let mut z = h10 * a[idx(l + 2, l + 1)];
        for k in l..hi - 1 {
            let (vh, beta) = house3(x, y, z);
            if beta != 0.0 {
                let r = if k > l { k - 1 } else { l };
                for j in r..=hi {
                    let c = &mut a[j * n + k..j * n + k + 3];
                    let d = beta * (vh[0] * c[0] + vh[1] * c[1] + vh[2] * c[2]);
                    c[0] -= d * vh[0];
                    c[1] -= d * vh[1];
                    c[2] -= d * vh[2];
                }
                if k > l {
                    a[idx(k + 1, k - 1)] = 0.0;
                    a[idx(k + 2, k - 1)] = 0.0;
                }
                let rr = (k + 3).min(hi);
                // Columns k, k+1, k+2 as three disjoint slices (rows l..=rr): no index
                // arithmetic or bounds checks in the loop.
                let (c0s, rest) = a[k * n..(k + 3) * n].split_at_mut(n);
                let (c1s, c2s) = rest.split_at_mut(n);
                let (bv0, bv1, bv2) = (beta * vh[0], beta * vh[1], beta * vh[2]);
                for ((x0, x1), x2) in c0s[l..=rr]
                    .iter_mut()
                    .zip(&mut c1s[l..=rr])
                    .zip(&mut c2s[l..=rr])
                {
                    let d = *x0 * vh[0] + *x1 * vh[1] + *x2 * vh[2];
                    *x0 -= d * bv0;
                    *x1 -= d * bv1;
                    *x2 -= d * bv2;
                }
            }
            x = a[idx(k + 1, k)];
            y = a[idx(k + 2, k)];
            if k + 3 <= hi {
                z = a[idx(k + 3, k)];
            }
        }
        // The last, 2-element reflector on rows/columns hi−1, hi.
        let alpha = (x * x + y * y).sqrt();
        if alpha != 0.0 {
            let v0 = if x >= 0.0 { x + alpha } else { x - alpha };
            let beta = 2.0 / (v0 * v0 + y * y);
            let k = hi - 1;
            for j in (k - 1)..=hi {
                let c = &mut a[j * n + k..j * n + k + 2];
                let d = beta * (v0 * c[0] + y * c[1]);
                c[0] -= d * v0;
                c[1] -= d * y;
            }
            a[idx(hi, hi - 2)] = 0.0;
            for i in l..=hi {
                let (c0, c1) = (a[idx(i, k)], a[idx(i, k + 1)]);
                let d = beta * (c0 * v0 + c1 * y);
                a[idx(i, k)] = c0 - d * v0;
                a[idx(i, k + 1)] = c1 - d * y;
            }
        }
        if !a[idx(hi, hi - 1)].is_finite() {
            return None;
        }
    }
    if out.len() != n || out.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return None;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn sorted(mut v: Vec<Complex64>) -> Vec<Complex64> {
        v.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
        v
    }

    fn reference(a: &DMatrix<f64>) -> Vec<Complex64> {
        let s = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 10_000).unwrap();
        sorted(s.complex_eigenvalues().iter().copied().collect())
    }

    fn ours(a: &DMatrix<f64>) -> Vec<Complex64> {
        let mut w = a.as_slice().to_vec();
        sorted(eigenvalues_hqr(&mut w, a.nrows()).expect("converges"))
    }

    /// Deterministic pseudo-random entries (no RNG dependency needed here).
    fn entry(seed: u64, i: usize, j: usize) -> f64 {
        let x = ((seed * 7919 + (i * 131 + j * 17) as u64) as f64 * 0.618_033_988_75).sin();
        (x * 43_758.545_3).fract() * 2.0
    }

    fn matched(got: &[Complex64], want: &[Complex64], tol: f64) {
        assert_eq!(got.len(), want.len());
        // Each reference eigenvalue has one of ours close by (order may differ in ties).
        let mut used = vec![false; got.len()];
        for w in want {
            let k = (0..got.len())
                .filter(|&k| !used[k])
                .min_by(|&a, &b| (got[a] - w).norm().total_cmp(&(got[b] - w).norm()))
                .unwrap();
            assert!(
                (got[k] - w).norm() <= tol * w.norm().max(1.0),
                "{} vs {w}",
                got[k]
            );
            used[k] = true;
        }
    }

    #[test]
    fn hessenberg_form_is_a_similarity() {
        let n = 9;
        let a = DMatrix::from_fn(n, n, |i, j| entry(11, i, j));
        let mut h = a.as_slice().to_vec();
        let q = hessenberg_with_q(&mut h, n);
        let (h, q) = (
            DMatrix::from_column_slice(n, n, &h),
            DMatrix::from_column_slice(n, n, &q),
        );
        assert!((q.transpose() * &q - DMatrix::identity(n, n)).norm() < 1e-13);
        assert!((&q * &h * q.transpose() - &a).norm() < 1e-12 * a.norm());
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(h[(i, j)], 0.0);
            }
        }
    }

    #[test]
    fn agrees_with_the_schur_form_on_random_matrices() {
        for n in [1, 2, 3, 4, 7, 16, 32] {
            for seed in 0..6u64 {
                let a = DMatrix::from_fn(n, n, |i, j| entry(seed, i, j));
                matched(&ours(&a), &reference(&a), 1e-9);
            }
        }
    }

    fn hamiltonian(seed: u64, n: usize, shift: f64) -> DMatrix<f64> {
        let a = DMatrix::from_fn(n, n, |i, j| {
            entry(seed, i, j) - if i == j { shift } else { 0.0 }
        });
        let g = DMatrix::from_fn(n, n, |i, j| entry(seed + 1, i.min(j), i.max(j)));
        let q = DMatrix::from_fn(n, n, |i, j| entry(seed + 2, i.min(j), i.max(j)));
        let mut h = DMatrix::zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(&a);
        h.view_mut((0, n), (n, n)).copy_from(&g);
        h.view_mut((n, 0), (n, n)).copy_from(&(-&q));
        h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
        h
    }

    #[test]
    fn square_reduced_method_gives_the_squared_spectrum() {
        for n in [1, 2, 3, 5, 8, 16] {
            for seed in 0..5u64 {
                let h = hamiltonian(seed * 10, n, 0.5 * seed as f64);
                let (mu, _) = hamiltonian_squared_eigenvalues(h.as_slice(), n).expect("converges");
                assert_eq!(mu.len(), n);
                // Each ±λ pair of the full spectrum appears once as λ².
                let full = reference(&h);
                let mut want: Vec<Complex64> = full
                    .iter()
                    .filter(|z| z.re > 0.0 || (z.re == 0.0 && z.im >= 0.0))
                    .map(|z| z * z)
                    .collect();
                if want.len() != n {
                    // Eigenvalues on the imaginary axis split unevenly by rounding: pair them
                    // up by sorting λ² instead.
                    let mut all: Vec<Complex64> = full.iter().map(|z| z * z).collect();
                    all = sorted(all);
                    want = all.iter().step_by(2).copied().collect();
                }
                let scale = h.norm() * h.norm();
                for w in &want {
                    let d = mu
                        .iter()
                        .map(|m| (m - w).norm())
                        .fold(f64::INFINITY, f64::min);
                    assert!(d <= 1e-10 * scale, "n={n} seed={seed}: {w} missing ({d:e})");
                }
            }
        }
    }

    #[test]
    fn the_low_rank_square_equals_the_square_of_h() {
        // W = H² formed from (A, B, C, γ) gives the spectrum of W formed from H itself, for
        // dense and Hessenberg A and several input/output counts.
        for (n, m, p) in [(1, 1, 1), (3, 1, 2), (6, 2, 2), (16, 2, 4)] {
            for seed in 0..4u64 {
                let mut a = DMatrix::from_fn(n, n, |i, j| entry(seed, i, j));
                if seed % 2 == 1 {
                    for j in 0..n {
                        for i in j + 2..n {
                            a[(i, j)] = 0.0;
                        }
                    }
                }
                let b = DMatrix::from_fn(n, m, |i, j| entry(seed + 7, i, j));
                let c = DMatrix::from_fn(p, n, |i, j| entry(seed + 9, i, j));
                let gamma = 0.7 + seed as f64;
                let mut h = DMatrix::zeros(2 * n, 2 * n);
                h.view_mut((0, 0), (n, n)).copy_from(&a);
                h.view_mut((0, n), (n, n))
                    .copy_from(&(&b * b.transpose() / gamma));
                h.view_mut((n, 0), (n, n))
                    .copy_from(&(-(c.transpose() * &c) / gamma));
                h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
                let (want, wn) = hamiltonian_squared_eigenvalues(h.as_slice(), n).unwrap();
                let (got, gn) = hamiltonian_squared_eigenvalues_low_rank(
                    a.as_slice(),
                    b.as_slice(),
                    c.as_slice(),
                    (n, m, p),
                    gamma,
                )
                .unwrap();
                assert!((gn - wn).abs() <= 1e-12 * wn, "n={n}: ‖W‖ {gn} vs {wn}");
                assert_eq!(got.len(), n);
                for w in &want {
                    let d = got
                        .iter()
                        .map(|g| (g - w).norm())
                        .fold(f64::INFINITY, f64::min);
                    assert!(d <= 1e-10 * wn, "n={n} seed={seed}: {w} missing ({d:e})");
                }
            }
        }
    }

    #[test]
    fn square_reduced_method_finds_imaginary_eigenvalues() {
        // H for G(s) = 1/(s² + 0.2s + 1) at γ = 2 (below the peak 5.02): H has eigenvalues on
        // the imaginary axis at the two frequencies where |G(jω)| = 2, i.e. μ real negative.
        let (a, b, c) = (
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -0.2]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        );
        let gamma = 2.0;
        let mut h = DMatrix::zeros(4, 4);
        h.view_mut((0, 0), (2, 2)).copy_from(&a);
        h.view_mut((0, 2), (2, 2))
            .copy_from(&(&b * b.transpose() / gamma));
        h.view_mut((2, 0), (2, 2))
            .copy_from(&(-(c.transpose() * &c) / gamma));
        h.view_mut((2, 2), (2, 2)).copy_from(&(-a.transpose()));
        let (mu, _) = hamiltonian_squared_eigenvalues(h.as_slice(), 2).unwrap();
        for m in &mu {
            assert!(m.re < 0.0 && m.im.abs() < 1e-12, "{m}");
            let w = (-m.re).sqrt();
            // |G(jω)| = γ there.
            let g = 1.0 / Complex64::new(1.0 - w * w, 0.2 * w).norm();
            assert!((g - gamma).abs() < 1e-10, "|G(j{w})| = {g}");
        }
    }

    #[test]
    fn hamiltonian_and_companion_and_special_matrices() {
        // A Hamiltonian matrix: spectrum symmetric about the imaginary axis (±λ).
        let n = 8;
        let a = DMatrix::from_fn(n, n, |i, j| entry(3, i, j) - if i == j { 2.0 } else { 0.0 });
        let g = DMatrix::from_fn(n, n, |i, j| entry(5, i.min(j), i.max(j)));
        let q = DMatrix::from_fn(n, n, |i, j| entry(9, i.min(j), i.max(j)));
        let mut h = DMatrix::zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(&a);
        h.view_mut((0, n), (n, n)).copy_from(&g);
        h.view_mut((n, 0), (n, n)).copy_from(&(-&q));
        h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
        let ev = ours(&h);
        for z in &ev {
            assert!(
                ev.iter().any(|w| (w + z).norm() < 1e-8 * z.norm().max(1.0)),
                "no −{z}"
            );
        }
        matched(&ev, &reference(&h), 1e-8);
        // A pure rotation generator (eigenvalues exactly ±2j), a nilpotent shift, the zero and
        // the identity matrix, a companion matrix of (s+1)(s+2)(s+3)(s+4).
        let rot = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0]);
        matched(
            &ours(&rot),
            &[Complex64::new(0.0, -2.0), Complex64::new(0.0, 2.0)],
            1e-14,
        );
        let shift = DMatrix::from_fn(5, 5, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
        assert!(ours(&shift).iter().all(|z| z.norm() < 1e-12));
        assert!(ours(&DMatrix::zeros(4, 4)).iter().all(|z| z.norm() == 0.0));
        assert!(ours(&DMatrix::identity(6, 6))
            .iter()
            .all(|z| (z - 1.0).norm() < 1e-15));
        let comp = DMatrix::from_row_slice(
            4,
            4,
            &[
                -10.0, -35.0, -50.0, -24.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
                0.0,
            ],
        );
        let want: Vec<Complex64> = [-4.0, -3.0, -2.0, -1.0]
            .iter()
            .map(|&r| Complex64::new(r, 0.0))
            .collect();
        matched(&ours(&comp), &want, 1e-10);
        // Non-finite input is refused, not looped on.
        let mut bad = vec![f64::NAN, 1.0, 0.0, 1.0];
        assert!(eigenvalues_hqr(&mut bad, 2).is_none());
    }
}
