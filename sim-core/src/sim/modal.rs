//! Real modal (block-diagonal) form of a diagonalisable continuous-time system: the fast path
//! for frequency responses, H∞ peak searches and long simulations, which identification and
//! tuning call thousands of times.
//!
//! With A = T M T⁻¹, M = diag(blocks), each block either a real eigenvalue λ or a 2×2 block
//! [[σ, ω], [−ω, σ]] for the pair σ ± jω (columns Re v, Im v of an eigenvector v of σ + jω):
//! - G(s) = D + Σ_real P_k/(s − λ_k) + Σ_pairs (a P_k + b Q_k), a = (s−σ)/Δ, b = ω/Δ,
//!   Δ = (s−σ)² + ω², with P_k = C_k B_k and Q_k = C_k J B_k, J = [[0, 1], [−1, 0]];
//! - the ZOH step of a 2×2 block is e^{σh}·rotation(ωh), so one sample costs O(n) for the
//!   states instead of O(n²).
//!
//! Eigenvectors come from inverse iteration on the computed eigenvalues (repeated eigenvalues
//! are orthogonalised within their cluster). Systems whose eigenvector basis is too
//! ill-conditioned (defective or nearly so) are refused, and callers fall back to the dense
//! path.
//!
//! Accuracy: the round-off of G(jω) is about `condition()`·ε times the system's gain scale
//! (the sum of the modal terms), not times |G(jω)|. Deep in a roll-off, where the terms cancel
//! to many decades below the peak, the relative error grows; Bode plots that go there should
//! use the transfer function or the dense state space.

use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::{Continuous, Discrete, Lti};
use nalgebra::{ComplexField, DMatrix};
use num_complex::Complex64;

/// Largest accepted condition number of the modal basis T.
pub const MAX_BASIS_CONDITION: f64 = 1e8;

/// One diagonal block of the modal form.
#[derive(Debug, Clone, PartialEq)]
enum Block {
    /// Real eigenvalue λ at state index `at`.
    Real { at: usize, lambda: f64 },
    /// Pair σ ± jω (ω > 0) at state indices `at`, `at + 1`.
    Pair { at: usize, sigma: f64, omega: f64 },
}

/// A diagonalisable system in real modal coordinates.
#[derive(Debug, Clone)]
pub struct ModalForm {
    blocks: Vec<Block>,
    /// Modal input matrix T⁻¹B (n×m).
    b: DMatrix<f64>,
    /// Modal output matrix CT (p×n).
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    /// Per block: P = C_k B_k (p×m) and, for pairs, Q = C_k J B_k.
    p: Vec<DMatrix<f64>>,
    q: Vec<DMatrix<f64>>,
    condition: f64,
    poles: Vec<Complex64>,
}

/// The block-diagonal modal matrix M of a list of blocks.
fn block_matrix(blocks: &[Block], n: usize) -> DMatrix<f64> {
    let mut mm = DMatrix::<f64>::zeros(n, n);
    for blk in blocks {
        match *blk {
            Block::Real { at, lambda } => mm[(at, at)] = lambda,
            Block::Pair { at, sigma, omega } => {
                mm[(at, at)] = sigma;
                mm[(at, at + 1)] = omega;
                mm[(at + 1, at)] = -omega;
                mm[(at + 1, at + 1)] = sigma;
            }
        }
    }
    mm
}

/// Inverse iteration for an eigenvector of the upper Hessenberg H (column-major n×n, from
/// H = QᵀAQ) near `shift`: each shifted solve is an O(n²) Hessenberg LU, so finding all n
/// eigenvectors costs O(n³) once instead of an O(n³) factorisation per eigenvalue. Vectors of
/// the same cluster (repeated eigenvalues) are orthogonalised against each other; the result
/// is in H's coordinates (Q maps it back; it is orthogonal, so inner products agree). Generic
/// over the scalar: real eigenvalues iterate in real arithmetic (a quarter of the complex
/// work), complex ones in complex arithmetic.
fn inverse_iteration<T>(
    h: &[f64],
    n: usize,
    shift: T,
    cluster: &[Vec<T>],
    seed: usize,
    make: fn(f64, f64) -> T,
) -> Result<Vec<T>>
where
    T: ComplexField<RealField = f64> + Copy,
{
    let h_norm = h.iter().map(|x| x.abs()).fold(0.0f64, f64::max).max(1e-300);
    let re = |x: f64| T::from_real(x);
    // M = H − shift·I, upper Hessenberg; LU with partial pivoting between adjacent rows.
    let mut m: Vec<T> = h.iter().map(|&x| re(x)).collect();
    for i in 0..n {
        m[i * n + i] -= shift;
    }
    let mut swap = vec![false; n];
    let mut mult = vec![re(0.0); n];
    let tiny = f64::EPSILON * h_norm;
    for k in 0..n.saturating_sub(1) {
        if m[k * n + k + 1].modulus_squared() > m[k * n + k].modulus_squared() {
            swap[k] = true;
            for j in k..n {
                m.swap(j * n + k, j * n + k + 1);
            }
        }
        if m[k * n + k].modulus_squared() == 0.0 {
            m[k * n + k] = re(tiny);
        }
        let l = m[k * n + k + 1] / m[k * n + k];
        mult[k] = l;
        m[k * n + k + 1] = re(0.0);
        for j in k + 1..n {
            let u = m[j * n + k];
            m[j * n + k + 1] -= l * u;
        }
    }
    if n > 0 && m[(n - 1) * n + n - 1].modulus_squared() == 0.0 {
        m[(n - 1) * n + n - 1] = re(tiny);
    }
    let solve = |v: &mut [T]| {
        for k in 0..n.saturating_sub(1) {
            if swap[k] {
                v.swap(k, k + 1);
            }
            let t = v[k];
            v[k + 1] -= mult[k] * t;
        }
        for k in (0..n).rev() {
            let mut acc = v[k];
            for j in k + 1..n {
                acc -= m[j * n + k] * v[j];
            }
            v[k] = acc / m[k * n + k];
        }
    };
    // A fixed, generic start vector (complex for complex arithmetic: `make(re, im)`).
    let mut v: Vec<T> = (0..n)
        .map(|i| {
            let x = ((i + 1) * (seed + 3)) as f64;
            make((x * 0.618_034).sin() + 1.1, (x * 0.414_214).cos())
        })
        .collect();
    let orthogonalise = |v: &mut [T]| {
        for u in cluster {
            let r = u
                .iter()
                .zip(v.iter())
                .fold(re(0.0), |acc, (a, b)| acc + a.conjugate() * *b);
            for (x, y) in v.iter_mut().zip(u) {
                *x -= *y * r;
            }
        }
    };
    for _ in 0..3 {
        orthogonalise(&mut v);
        solve(&mut v);
        orthogonalise(&mut v);
        let nv = v.iter().map(|z| z.modulus_squared()).sum::<f64>().sqrt();
        if !(nv.is_finite() && nv > 0.0) {
            return Err(SimError::Numerical("inverse iteration failed".into()));
        }
        for z in v.iter_mut() {
            *z *= re(1.0 / nv);
        }
    }
    Ok(v)
}

impl ModalForm {
    /// The modal form of `sys`, or an error if it is not (well) diagonalisable.
    pub fn new(sys: &StateSpace<Continuous>) -> Result<Self> {
        let n = sys.nstates();
        let (p, m) = (sys.outputs(), sys.inputs());
        // Balance (B = D⁻¹AD, so an eigenvector of A is D times one of B), then reduce to
        // Hessenberg form H = QᵀBQ once for the eigenvalues and all the inverse iterations.
        crate::error::ensure_finite("A", sys.a().iter())?;
        let mut balanced = sys.a().clone();
        let dscale = crate::numerics::linalg::balance_safe(&mut balanced);
        let mut hess = balanced.as_slice().to_vec();
        let qh = crate::numerics::hqr::hessenberg_with_q(&mut hess, n);
        let eig = match crate::numerics::hqr::eigenvalues_hqr(&mut hess.clone(), n) {
            Some(mut ev) if ev.iter().all(|z| z.re.is_finite() && z.im.is_finite()) => {
                crate::numerics::linalg::sort_complex(&mut ev);
                ev
            }
            _ => sys.poles()?,
        };
        let mut t = DMatrix::<f64>::zeros(n, n);
        let mut blocks = Vec::new();
        let mut col = 0;
        // Eigenvalues with Im > 0 represent their pairs; Im < 0 ones are skipped.
        let mut clusters: Vec<(Complex64, Vec<Vec<Complex64>>)> = Vec::new();
        for (k, &lam) in eig.iter().enumerate() {
            let tol = 1e-12 * lam.norm().max(1.0);
            let lam = if lam.im.abs() <= tol {
                Complex64::new(lam.re, 0.0)
            } else {
                lam
            };
            if lam.im < 0.0 {
                continue;
            }
            let ci = clusters
                .iter()
                .position(|(c, _)| (c - lam).norm() <= 1e-8 * lam.norm().max(1.0));
            let ci = match ci {
                Some(i) => i,
                None => {
                    clusters.push((lam, Vec::new()));
                    clusters.len() - 1
                }
            };
            let scale = lam.norm().max(1.0);
            let vh: Vec<Complex64> = if lam.im == 0.0 {
                let cluster: Vec<Vec<f64>> = clusters[ci]
                    .1
                    .iter()
                    .map(|v| v.iter().map(|z| z.re).collect())
                    .collect();
                let shift = lam.re + 1e-10 * scale;
                inverse_iteration(&hess, n, shift, &cluster, k, |a, _| a)?
                    .into_iter()
                    .map(|x| Complex64::new(x, 0.0))
                    .collect()
            } else {
                let shift = lam + Complex64::new(1e-10 * scale, 0.7e-10 * scale);
                inverse_iteration(&hess, n, shift, &clusters[ci].1, k, Complex64::new)?
            };
            // Back to the original coordinates: v = D·Q·v_h, normalised.
            let mut v = vec![Complex64::new(0.0, 0.0); n];
            for (j, &x) in vh.iter().enumerate() {
                for (vi, qij) in v.iter_mut().zip(&qh[j * n..(j + 1) * n]) {
                    *vi += x * qij;
                }
            }
            for (vi, di) in v.iter_mut().zip(dscale.iter()) {
                *vi *= *di;
            }
            let nv = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            for vi in v.iter_mut() {
                *vi /= nv;
            }
            clusters[ci].1.push(vh);
            if lam.im == 0.0 {
                // Rotate to a real vector: divide by the phase of the largest entry.
                let big = v
                    .iter()
                    .copied()
                    .max_by(|a, b| a.norm().total_cmp(&b.norm()))
                    .unwrap_or(Complex64::new(1.0, 0.0));
                let ph = big / big.norm();
                if col >= n {
                    return Err(SimError::Numerical(
                        "modal form: too many eigenvectors".into(),
                    ));
                }
                for i in 0..n {
                    t[(i, col)] = (v[i] / ph).re;
                }
                blocks.push(Block::Real {
                    at: col,
                    lambda: lam.re,
                });
                col += 1;
            } else {
                if col + 1 >= n {
                    return Err(SimError::Numerical(
                        "modal form: eigenvalues do not pair".into(),
                    ));
                }
                for i in 0..n {
                    t[(i, col)] = v[i].re;
                    t[(i, col + 1)] = v[i].im;
                }
                blocks.push(Block::Pair {
                    at: col,
                    sigma: lam.re,
                    omega: lam.im,
                });
                col += 2;
            }
        }
        if col != n {
            return Err(SimError::Numerical(
                "modal form: eigenvalues do not pair".into(),
            ));
        }
        // Each column must really be (part of) an eigenvector: ‖AT − TM‖ small. Orthogonalised
        // vectors of a defective cluster fail here.
        let mm = block_matrix(&blocks, n);
        let resid = (sys.a() * &t - &t * &mm).norm();
        let a_norm = sys.a().norm().max(mm.norm()).max(1e-300);
        if resid.is_nan() || resid > 1e-8 * a_norm * t.norm() {
            return Err(SimError::Numerical(format!(
                "not diagonalisable: eigenvector residual {resid:.1e}"
            )));
        }
        let t_inv = t
            .clone()
            .try_inverse()
            .ok_or_else(|| SimError::Numerical("modal basis is singular".into()))?;
        let norm1 = |m: &DMatrix<f64>| {
            (0..m.ncols())
                .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let condition = if n == 0 {
            1.0
        } else {
            norm1(&t) * norm1(&t_inv)
        };
        if !(condition.is_finite() && condition <= MAX_BASIS_CONDITION) {
            return Err(SimError::Numerical(format!(
                "modal basis too ill-conditioned ({condition:.1e}): not safely diagonalisable"
            )));
        }
        let b = &t_inv * sys.b();
        let c = sys.c() * &t;
        let mut pm = Vec::with_capacity(blocks.len());
        let mut qm = Vec::with_capacity(blocks.len());
        for blk in &blocks {
            match *blk {
                Block::Real { at, .. } => {
                    pm.push(c.column(at) * b.row(at));
                    qm.push(DMatrix::zeros(p, m));
                }
                Block::Pair { at, .. } => {
                    let c1 = c.column(at);
                    let c2 = c.column(at + 1);
                    let b1 = b.row(at);
                    let b2 = b.row(at + 1);
                    pm.push(c1 * b1 + c2 * b2);
                    // C J B with J = [[0, 1], [-1, 0]]: c1·b2 − c2·b1.
                    qm.push(c1 * b2 - c2 * b1);
                }
            }
        }
        Ok(Self {
            blocks,
            b,
            c,
            d: sys.d().clone(),
            p: pm,
            q: qm,
            condition,
            poles: eig,
        })
    }

    /// The eigenvalues of A (the poles), sorted.
    pub fn poles(&self) -> &[Complex64] {
        &self.poles
    }

    /// 1-norm condition number of the modal basis (accuracy of this path is about this times ε).
    pub fn condition(&self) -> f64 {
        self.condition
    }

    /// G(s), accumulated into `out` (p×m), without allocation.
    pub fn eval_into(&self, s: Complex64, out: &mut DMatrix<Complex64>) {
        for (o, d) in out.iter_mut().zip(self.d.iter()) {
            *o = Complex64::new(*d, 0.0);
        }
        for (k, blk) in self.blocks.iter().enumerate() {
            match *blk {
                Block::Real { lambda, .. } => {
                    let a = 1.0 / (s - lambda);
                    for (o, pv) in out.iter_mut().zip(self.p[k].iter()) {
                        *o += a * *pv;
                    }
                }
                Block::Pair { sigma, omega, .. } => {
                    let z = s - sigma;
                    let inv = 1.0 / (z * z + omega * omega);
                    let a = z * inv;
                    let b = omega * inv;
                    for ((o, pv), qv) in out.iter_mut().zip(self.p[k].iter()).zip(self.q[k].iter())
                    {
                        *o += a * *pv + b * *qv;
                    }
                }
            }
        }
    }

    /// Frequency response on a grid (rad/s).
    pub fn freq_response(&self, omega_rad_s: &[f64]) -> Result<crate::lti::freq::FreqResponse> {
        crate::error::ensure_finite("frequency grid", omega_rad_s.iter())?;
        let (p, m) = self.d.shape();
        let mut g = DMatrix::zeros(p, m);
        let mut mats = Vec::with_capacity(omega_rad_s.len());
        for &w in omega_rad_s {
            self.eval_into(Complex64::new(0.0, w), &mut g);
            mats.push(g.clone());
        }
        crate::lti::freq::FreqResponse::from_matrices(omega_rad_s.to_vec(), &mats)
    }

    /// Largest singular value of G(jω).
    pub fn sigma_max(&self, omega_rad_s: f64, scratch: &mut DMatrix<Complex64>) -> f64 {
        self.eval_into(Complex64::new(0.0, omega_rad_s), scratch);
        max_singular_value(scratch)
    }

    /// The modal system as a state-space model (block-diagonal A).
    pub fn to_ss(&self) -> Result<StateSpace<Continuous>> {
        let a = block_matrix(&self.blocks, self.b.nrows());
        StateSpace::new(a, self.b.clone(), self.c.clone(), self.d.clone())
    }

    /// Exact ZOH discretisation as a block-diagonal stepper.
    pub fn discretise(&self, dt_s: f64) -> Result<ModalSim> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(SimError::InvalidArgument(format!("sample time {dt_s}")));
        }
        let n = self.b.nrows();
        let m = self.b.ncols();
        let p = self.d.nrows();
        // Stepper order: all pairs first (interleaved), then the real modes.
        let mut order = Vec::with_capacity(n);
        let mut pair_e = Vec::new();
        let mut real_e = Vec::new();
        let mut pair_lh = Vec::new();
        let mut real_lh = Vec::new();
        let mut q_rows: Vec<Vec<f64>> = Vec::with_capacity(n);
        for blk in &self.blocks {
            if let Block::Pair { at, sigma, omega } = *blk {
                // In the basis (Re v, Im v) the block acts as multiplication by σ − jω on the
                // complex coordinate x₁ + j x₂.
                let lam = Complex64::new(sigma, -omega);
                let e = (lam * dt_s).exp();
                let g = if (lam * dt_s).norm() < 1e-8 {
                    Complex64::new(dt_s, 0.0)
                } else {
                    (e - 1.0) / lam
                };
                pair_e.push((e.re, e.im));
                pair_lh.push(lam * dt_s);
                let mut r1 = vec![0.0; m];
                let mut r2 = vec![0.0; m];
                for j in 0..m {
                    let z = g * Complex64::new(self.b[(at, j)], self.b[(at + 1, j)]);
                    r1[j] = z.re;
                    r2[j] = z.im;
                }
                order.push(at);
                order.push(at + 1);
                q_rows.push(r1);
                q_rows.push(r2);
            }
        }
        for blk in &self.blocks {
            if let Block::Real { at, lambda } = *blk {
                let e = (lambda * dt_s).exp();
                // ∫₀ʰ e^{λτ} dτ, with the λ → 0 limit.
                let g = if (lambda * dt_s).abs() < 1e-8 {
                    dt_s * (1.0 + 0.5 * lambda * dt_s)
                } else {
                    (e - 1.0) / lambda
                };
                real_e.push(e);
                real_lh.push(lambda * dt_s);
                order.push(at);
                q_rows.push((0..m).map(|j| g * self.b[(at, j)]).collect());
            }
        }
        let mut bd = vec![0.0; n * m];
        for (i, row) in q_rows.iter().enumerate() {
            for j in 0..m {
                bd[j * n + i] = row[j];
            }
        }
        let mut c_col = vec![0.0; p * n];
        for (k, &src) in order.iter().enumerate() {
            for i in 0..p {
                c_col[k * p + i] = self.c[(i, src)];
            }
        }
        let d: Vec<f64> = (0..p * m).map(|idx| self.d[(idx / m, idx % m)]).collect();
        let npairs = pair_e.len();
        let pair_re2 = pair_e.iter().flat_map(|e| [e.0, e.0]).collect();
        let pair_im2 = pair_e.iter().flat_map(|e| [-e.1, e.1]).collect();
        let mut c_lanes = Vec::with_capacity(p * n);
        for k in 0..npairs {
            for i in 0..p {
                c_lanes.push(c_col[(2 * k) * p + i]);
                c_lanes.push(c_col[(2 * k + 1) * p + i]);
            }
        }
        for k in 2 * npairs..n {
            for i in 0..p {
                c_lanes.push(c_col[k * p + i]);
            }
        }
        let has_d = d.iter().any(|&v| v != 0.0);
        Ok(ModalSim {
            pair_e,
            real_e,
            bd,
            pair_re2,
            pair_im2,
            c_lanes,
            c_col,
            d,
            has_d,
            x: vec![0.0; n],
            q: vec![0.0; n],
            y: vec![0.0; p],
            last_u: vec![f64::NAN; m],
            dt_s,
            pair_lh,
            real_lh,
        })
    }
}

/// σ_max of a small complex matrix (closed form for 1×1, 2×2; SVD otherwise).
pub fn max_singular_value(g: &DMatrix<Complex64>) -> f64 {
    match g.shape() {
        (1, 1) => g[(0, 0)].norm(),
        (2, 2) => {
            // Eigenvalues of GᴴG: trace and determinant.
            let fro2: f64 = g.iter().map(|z| z.norm_sqr()).sum();
            let det = (g[(0, 0)] * g[(1, 1)] - g[(0, 1)] * g[(1, 0)]).norm_sqr();
            let disc = (0.25 * fro2 * fro2 - det).max(0.0).sqrt();
            (0.5 * fro2 + disc).sqrt()
        }
        _ => g.singular_values().iter().copied().fold(0.0, f64::max),
    }
}

/// An allocation-free stepper of the ZOH-discretised modal form. Pair states are stored
/// interleaved and real states after them, with row-major output rows, so each sample is a few
/// branch-free loops. Inputs that repeat from one sample to the next (steps, held disturbances)
/// reuse the last B·u.
#[derive(Debug, Clone)]
pub struct ModalSim {
    /// Per pair: e^{λh} as (re, im).
    pair_e: Vec<(f64, f64)>,
    /// Per pair, lane-wise: [re, re].
    pair_re2: Vec<f64>,
    /// Per pair, lane-wise: [−im, im].
    pair_im2: Vec<f64>,
    /// Output matrix for the fused step: per pair, per output, the lanes [c₁, c₂]; then per
    /// real mode, per output, c.
    c_lanes: Vec<f64>,
    /// Per real mode: e^{λh}.
    real_e: Vec<f64>,
    /// Discrete input matrix in the stepper's state order, column-major n×m.
    bd: Vec<f64>,
    /// Output matrix in the stepper's state order, one column of p entries per state.
    c_col: Vec<f64>,
    /// Feed-through, row-major p×m.
    d: Vec<f64>,
    /// False when D = 0 (strictly proper), so the feed-through is skipped.
    has_d: bool,
    x: Vec<f64>,
    q: Vec<f64>,
    y: Vec<f64>,
    last_u: Vec<f64>,
    dt_s: f64,
    /// Per pair: λh for the complex coordinate (σh, −ωh); per real mode: λh.
    pair_lh: Vec<Complex64>,
    real_lh: Vec<f64>,
}

impl ModalSim {
    /// Sample time, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The step response from rest under the constant input `u`, as geometric sequences
    /// (see [`crate::sim::step_sums`]); `None` when a mode is not strictly stable (|e^{λh}| ≥ 1).
    pub fn step_series(&self, u: &[f64]) -> Option<crate::sim::step_sums::StepSeries> {
        let n = self.x.len();
        let m = self.last_u.len();
        let p = self.y.len();
        if u.len() != m {
            return None;
        }
        let mut q = vec![0.0; n];
        for (j, &uj) in u.iter().enumerate() {
            for (qi, bij) in q.iter_mut().zip(&self.bd[j * n..(j + 1) * n]) {
                *qi += bij * uj;
            }
        }
        let np = self.pair_e.len();
        let nm = np + self.real_e.len();
        let mut exponents = Vec::with_capacity(nm);
        let mut final_value = vec![0.0; p];
        for (i, fv) in final_value.iter_mut().enumerate() {
            *fv = (0..m).map(|j| self.d[i * m + j] * u[j]).sum();
        }
        let mut coefficients = vec![Complex64::new(0.0, 0.0); p * nm];
        for (k, &a) in self.pair_lh.iter().enumerate() {
            if a.re >= 0.0 {
                return None;
            }
            // w ← μw + q in the complex coordinate w = x₁ + jx₂: w∞ = q/(1 − μ).
            let winf = Complex64::new(q[2 * k], q[2 * k + 1]) / -crate::sim::step_sums::expm1_c(a);
            exponents.push(a);
            for i in 0..p {
                let gamma =
                    Complex64::new(self.c_col[2 * k * p + i], -self.c_col[(2 * k + 1) * p + i]);
                let v = gamma * winf;
                final_value[i] += v.re;
                coefficients[i * nm + k] = -v;
            }
        }
        for (r, &a) in self.real_lh.iter().enumerate() {
            if a >= 0.0 {
                return None;
            }
            let s = 2 * np + r;
            let xinf = q[s] / -a.exp_m1();
            exponents.push(Complex64::new(a, 0.0));
            for i in 0..p {
                let v = self.c_col[s * p + i] * xinf;
                final_value[i] += v;
                coefficients[i * nm + np + r] = Complex64::new(-v, 0.0);
            }
        }
        Some(crate::sim::step_sums::StepSeries {
            exponents,
            final_value,
            coefficients,
        })
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.last_u.fill(f64::NAN);
    }

    /// One sample: returns y = C x + D u, then advances x.
    ///
    /// One pass over the modes computes both the outputs (from the old state) and the new
    /// state, with two interleaved accumulator sets so the additions do not form one long
    /// dependent chain.
    pub fn step(&mut self, u: &[f64]) -> &[f64] {
        let n = self.x.len();
        let m = self.last_u.len();
        let p = self.y.len();
        if u != self.last_u.as_slice() {
            self.last_u.copy_from_slice(u);
            self.q.fill(0.0);
            for (j, &uj) in u.iter().enumerate().take(m) {
                if uj != 0.0 {
                    for (qi, bij) in self.q.iter_mut().zip(&self.bd[j * n..(j + 1) * n]) {
                        *qi += bij * uj;
                    }
                }
            }
        }
        match p {
            1 => self.fused::<1>(u),
            2 => self.fused::<2>(u),
            3 => self.fused::<3>(u),
            4 => self.fused::<4>(u),
            _ => self.step_general(u),
        }
    }

    /// The single-pass step for exactly `P` outputs (compile-time, so the inner loops unroll).
    /// Each pair is handled as a 2-lane value `[x₁, x₂]`: the update is
    /// `x ← [re, re]∘x + [−im, im]∘swap(x) + q` and each output accumulates `c∘x` lane-wise,
    /// a shape the compiler turns into SIMD on any target with 2-lane f64 vectors.
    fn fused<const P: usize>(&mut self, u: &[f64]) -> &[f64] {
        let m = self.last_u.len();
        let mut acc = [[0.0f64; 2]; P];
        let np = self.pair_e.len();
        let (xp, xr) = self.x.split_at_mut(2 * np);
        let (qp, qr) = self.q.split_at(2 * np);
        let (cp, cr) = self.c_lanes.split_at(2 * np * P);
        for ((((xs, qs), er), ei), cc) in xp
            .chunks_exact_mut(2)
            .zip(qp.chunks_exact(2))
            .zip(self.pair_re2.chunks_exact(2))
            .zip(self.pair_im2.chunks_exact(2))
            .zip(cp.chunks_exact(2 * P))
        {
            let a = [xs[0], xs[1]];
            let sw = [xs[1], xs[0]];
            for i in 0..P {
                acc[i][0] += cc[2 * i] * a[0];
                acc[i][1] += cc[2 * i + 1] * a[1];
            }
            xs[0] = er[0] * a[0] + ei[0] * sw[0] + qs[0];
            xs[1] = er[1] * a[1] + ei[1] * sw[1] + qs[1];
        }
        for (((x, q), e), cc) in xr
            .iter_mut()
            .zip(qr)
            .zip(&self.real_e)
            .zip(cr.chunks_exact(P))
        {
            for i in 0..P {
                acc[i][0] += cc[i] * *x;
            }
            *x = e * *x + q;
        }
        for (i, yi) in self.y.iter_mut().enumerate() {
            let mut v = acc[i][0] + acc[i][1];
            if self.has_d {
                for (dij, uj) in self.d[i * m..(i + 1) * m].iter().zip(u) {
                    v += dij * uj;
                }
            }
            *yi = v;
        }
        &self.y
    }

    /// The same sample for systems with many outputs (row-wise dot products).
    fn step_general(&mut self, u: &[f64]) -> &[f64] {
        let n = self.x.len();
        let m = self.last_u.len();
        let p = self.y.len();
        for i in 0..p {
            let mut v = 0.0;
            for k in 0..n {
                v += self.c_col[k * p + i] * self.x[k];
            }
            for (dij, uj) in self.d[i * m..(i + 1) * m].iter().zip(u) {
                v += dij * uj;
            }
            self.y[i] = v;
        }
        let np = self.pair_e.len();
        let (xp, xr) = self.x.split_at_mut(2 * np);
        let (qp, qr) = self.q.split_at(2 * np);
        for ((xs, qs), &(re, im)) in xp
            .chunks_exact_mut(2)
            .zip(qp.chunks_exact(2))
            .zip(&self.pair_e)
        {
            let (x1, x2) = (xs[0], xs[1]);
            xs[0] = re * x1 - im * x2 + qs[0];
            xs[1] = im * x1 + re * x2 + qs[1];
        }
        for ((x, q), e) in xr.iter_mut().zip(qr).zip(&self.real_e) {
            *x = e * *x + q;
        }
        &self.y
    }
}

/// Discretises via the modal form when it is well conditioned, else densely; both step
/// through [`Stepper`].
pub enum Stepper {
    /// Block-diagonal fast path.
    Modal(ModalSim),
    /// Dense ZOH model with its workspace.
    Dense(StateSpace<Discrete>, crate::sim::SimWorkspace),
}

impl Stepper {
    /// Chooses the fastest safe path for `sys` at sample time `dt_s`.
    pub fn new(sys: &StateSpace<Continuous>, dt_s: f64) -> Result<Self> {
        match ModalForm::new(sys).and_then(|m| m.discretise(dt_s)) {
            Ok(sim) => Ok(Stepper::Modal(sim)),
            Err(SimError::Numerical(_)) => {
                let d = sys.c2d_zoh(dt_s)?;
                let ws = crate::sim::SimWorkspace::new(&d);
                Ok(Stepper::Dense(d, ws))
            }
            Err(e) => Err(e),
        }
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        match self {
            Stepper::Modal(s) => s.reset(),
            Stepper::Dense(_, ws) => ws.reset(),
        }
    }

    /// One sample.
    pub fn step(&mut self, u: &[f64]) -> &[f64] {
        match self {
            Stepper::Modal(s) => s.step(u),
            Stepper::Dense(d, ws) => ws.step(d, u),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{thesis_plant_block_form, two_axis_benchmark_loop};
    use crate::lti::freq::logspace;

    #[test]
    fn modal_freq_response_matches_dense() {
        for sys in [
            two_axis_benchmark_loop().unwrap(),
            thesis_plant_block_form().unwrap(),
        ] {
            let mf = ModalForm::new(&sys).unwrap();
            let w = logspace(-2.0, 3.0, 200);
            let a = sys.freq_response(&w).unwrap();
            let b = mf.freq_response(&w).unwrap();
            for (k, wk) in w.iter().enumerate() {
                for i in 0..2 {
                    for j in 0..2 {
                        let (x, y) = (a.at(k, i, j), b.at(k, i, j));
                        assert!(
                            (x - y).norm() <= 1e-9 * x.norm().max(1e-12),
                            "ω={wk} ({i},{j}) {x} vs {y}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn modal_simulation_matches_dense() {
        let sys = two_axis_benchmark_loop().unwrap();
        let dt = 1e-3;
        let mut fast = ModalForm::new(&sys).unwrap().discretise(dt).unwrap();
        let d = sys.c2d_zoh(dt).unwrap();
        let mut ws = crate::sim::SimWorkspace::new(&d);
        let mut worst: f64 = 0.0;
        let mut scale: f64 = 0.0;
        for k in 0..5000 {
            let u = if k < 2500 { [0.03, 0.0] } else { [0.0, -0.01] };
            let a = ws.step(&d, &u).to_vec();
            let b = fast.step(&u);
            for i in 0..2 {
                worst = worst.max((a[i] - b[i]).abs());
                scale = scale.max(a[i].abs());
            }
        }
        assert!(worst <= 1e-9 * scale, "{worst:e} vs scale {scale:e}");
    }

    #[test]
    fn defective_matrix_is_refused() {
        // A Jordan block: not diagonalisable.
        let sys = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[-1.0, 1.0, 0.0, -1.0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        assert!(ModalForm::new(&sys).is_err());
        assert!(matches!(
            Stepper::new(&sys, 0.01).unwrap(),
            Stepper::Dense(..)
        ));
    }
}
