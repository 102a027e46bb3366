//! State-space systems `x' = Ax + Bu, y = Cx + Du` in continuous or discrete time.

use crate::error::{ensure_finite, Result, SimError};
use crate::lti::poly::Polynomial;
use crate::lti::tf::TransferFunction;
use crate::lti::{Continuous, Discrete, Lti, TimeDomain};
use crate::numerics::linalg;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// A state-space system; the time domain is part of the type (`StateSpace<Continuous>` or
/// `StateSpace<Discrete>`), so mixing them is a compile error.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace<T: TimeDomain = Continuous> {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    domain: T,
}

fn check_shapes(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
) -> Result<()> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(SimError::Dimension(format!(
            "A is {}x{}, not square",
            n,
            a.ncols()
        )));
    }
    let (m, p) = (d.ncols(), d.nrows());
    if b.shape() != (n, m) {
        return Err(SimError::Dimension(format!(
            "B is {}x{}, expected {n}x{m}",
            b.nrows(),
            b.ncols()
        )));
    }
    if c.shape() != (p, n) {
        return Err(SimError::Dimension(format!(
            "C is {}x{}, expected {p}x{n}",
            c.nrows(),
            c.ncols()
        )));
    }
    for (name, m) in [("A", a), ("B", b), ("C", c), ("D", d)] {
        ensure_finite(name, m.iter())?;
    }
    Ok(())
}

impl StateSpace<Continuous> {
    /// A continuous-time system from its four matrices (D fixes the input and output counts).
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> Result<Self> {
        Self::with_domain(a, b, c, d, Continuous)
    }

    /// Exact zero-order-hold discretisation with sample time `dt_s`:
    /// `[[Ad, Bd], [0, I]] = exp([[A, B], [0, 0]]·dt)`.
    pub fn c2d_zoh(&self, dt_s: f64) -> Result<StateSpace<Discrete>> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(SimError::InvalidArgument(format!(
                "sample time must be positive, got {dt_s}"
            )));
        }
        let (n, m) = (self.nstates(), self.inputs());
        let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&self.a * dt_s));
        aug.view_mut((0, n), (n, m)).copy_from(&(&self.b * dt_s));
        let e = linalg::expm(&aug)?;
        StateSpace::with_domain(
            e.view((0, 0), (n, n)).into_owned(),
            e.view((0, n), (n, m)).into_owned(),
            self.c.clone(),
            self.d.clone(),
            Discrete { dt_s },
        )
    }

    /// The SISO transfer function of channel (output, input): the denominator is
    /// det(sI − A) from the eigenvalues, the numerator N(s) = G(s)·det(sI − A) is interpolated
    /// (see [`numerator_by_interpolation`]).
    pub fn to_tf(&self, output: usize, input: usize) -> Result<TransferFunction> {
        if output >= self.outputs() || input >= self.inputs() {
            return Err(SimError::Dimension(format!(
                "channel ({output},{input}) of a {}x{} system",
                self.outputs(),
                self.inputs()
            )));
        }
        let n = self.nstates();
        let d = self.d[(output, input)];
        if n == 0 {
            return TransferFunction::new(Polynomial::new(vec![d])?, Polynomial::new(vec![1.0])?);
        }
        let lambdas = linalg::eigenvalues(&self.a)?;
        let char_a = Polynomial::from_roots(&lambdas, 1.0)?;
        let b = self.b.column(input).map(|v| Complex64::new(v, 0.0));
        let b = DMatrix::from_column_slice(n, 1, b.as_slice());
        let c = self.c.row(output).into_owned();
        let num = numerator_by_interpolation(&lambdas, n, |s| {
            let x = linalg::solve_complex(self.shifted(s), &b)?;
            let mut g = Complex64::new(d, 0.0);
            let mut size = d.abs();
            for (ci, xi) in c.iter().zip(x.iter()) {
                g += *ci * *xi;
                size += ci.abs() * xi.norm();
            }
            Ok((g, size))
        })?;
        TransferFunction::new(num, char_a)
    }

    /// sI − A as a complex matrix.
    fn shifted(&self, s: Complex64) -> DMatrix<Complex64> {
        let n = self.nstates();
        DMatrix::from_fn(n, n, |i, j| {
            let diag = if i == j { s } else { Complex64::new(0.0, 0.0) };
            diag - self.a[(i, j)]
        })
    }

    /// Zeros of channel (output, input): the roots of the numerator of its transfer function.
    pub fn channel_zeros(
        &self,
        output: usize,
        input: usize,
    ) -> Result<Vec<num_complex::Complex64>> {
        self.to_tf(output, input)?.zeros()
    }

    /// Transmission zeros of a MIMO system: the s where G(s) loses rank below its normal rank
    /// r = min(p, m) (MATLAB's `tzero` for minimal systems). The system is first made minimal;
    /// then for each r×r minor M_k(s) of G the polynomial det M_k(s)·det(sI − A) is
    /// interpolated, and the zeros are the roots of the first that every other minor's
    /// polynomial shares. For a square system that is det G(s)·det(sI − A), whose roots are the
    /// zeros of the Smith–McMillan form (a pole and a zero at the same point in different
    /// directions cancel there and are not reported). Written here because no Rust crate has a
    /// QZ-based `tzero`.
    pub fn transmission_zeros(&self) -> Result<Vec<Complex64>> {
        let sys = self.minimal_realization(1e-9)?;
        let (p, m, n) = (sys.outputs(), sys.inputs(), sys.nstates());
        let r = p.min(m);
        if r == 0 {
            return Ok(Vec::new());
        }
        let lambdas = if n == 0 {
            Vec::new()
        } else {
            linalg::eigenvalues(&sys.a)?
        };
        let combos = |k: usize, total: usize| -> Vec<Vec<usize>> {
            let mut out = Vec::new();
            let mut idx: Vec<usize> = (0..k).collect();
            loop {
                out.push(idx.clone());
                let mut i = k;
                while i > 0 && idx[i - 1] == total - k + i - 1 {
                    i -= 1;
                }
                if i == 0 || out.len() >= 64 {
                    return out;
                }
                idx[i - 1] += 1;
                for j in i..k {
                    idx[j] = idx[j - 1] + 1;
                }
            }
        };
        let rows = combos(r, p);
        let cols = combos(r, m);
        let bc = sys.b.map(|v| Complex64::new(v, 0.0));
        let cc = sys.c.map(|v| Complex64::new(v, 0.0));
        let dc = sys.d.map(|v| Complex64::new(v, 0.0));
        let g_at = |s: Complex64| -> Result<(DMatrix<Complex64>, DMatrix<f64>)> {
            if n == 0 {
                return Ok((dc.clone(), sys.d.map(f64::abs)));
            }
            let x = linalg::solve_complex(sys.shifted(s), &bc)?;
            let g = &cc * &x + &dc;
            let size = sys.c.map(f64::abs) * x.map(|z| z.norm()) + sys.d.map(f64::abs);
            Ok((g, size))
        };
        let mut polys = Vec::new();
        for ri in &rows {
            for ci in &cols {
                let poly = numerator_by_interpolation(&lambdas, n.max(1), |s| {
                    let (g, size) = g_at(s)?;
                    let minor = DMatrix::from_fn(r, r, |i, j| g[(ri[i], ci[j])]);
                    // Hadamard's bound on the minor's size, for the round-off floor.
                    let bound: f64 = (0..r)
                        .map(|i| {
                            (0..r)
                                .map(|j| size[(ri[i], ci[j])].powi(2))
                                .sum::<f64>()
                                .sqrt()
                        })
                        .product();
                    Ok((minor.determinant(), bound))
                })?;
                if !poly.is_zero() {
                    polys.push(poly);
                }
            }
        }
        let Some((first, others)) = polys.split_first() else {
            return Err(SimError::InvalidArgument(
                "the transfer matrix has lower normal rank than min(p, m): every point is a zero"
                    .into(),
            ));
        };
        let mut zeros = if first.degree() == 0 {
            Vec::new()
        } else {
            first.roots()?
        };
        // Keep the roots every other minor shares (relative to that minor's size there).
        zeros.retain(|z| {
            others.iter().all(|q| {
                let scale: f64 = q
                    .coeffs()
                    .iter()
                    .enumerate()
                    .map(|(k, c)| c.abs() * z.norm().powi(k as i32))
                    .sum();
                q.eval_complex(*z).norm() <= 1e-6 * scale.max(f64::MIN_POSITIVE)
            })
        });
        linalg::sort_complex(&mut zeros);
        Ok(zeros)
    }
}

/// The numerator N(s) = f(s)·det(sI − A) of degree ≤ `degree`, for f given by `sample`
/// (value and an estimate of its magnitude before cancellation), found by interpolation rather
/// than as a difference of characteristic polynomials (MATLAB's ss2tf): that difference cancels
/// to the round-off of the polynomials and loses a small numerator entirely (a gain of 1e-3 on
/// poles whose product is 1e8 came back 1e-4 off). N is sampled at degree + 1 points on a circle
/// of the poles' own (geometric-mean) radius, where f comes from a linear solve accurate to
/// |f|, and its coefficients follow by a DFT (the degree is small, so the direct O(n²)
/// transform is used).
fn numerator_by_interpolation(
    lambdas: &[Complex64],
    degree: usize,
    mut sample: impl FnMut(Complex64) -> Result<(Complex64, f64)>,
) -> Result<Polynomial> {
    let radius = {
        // Poles at the origin (found as round-off) do not set the scale.
        let biggest = lambdas.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let logs: Vec<f64> = lambdas
            .iter()
            .map(|z| z.norm())
            .filter(|r| *r > 1e-6 * biggest && r.is_finite())
            .map(f64::ln)
            .collect();
        if logs.is_empty() {
            1.0
        } else {
            (logs.iter().sum::<f64>() / logs.len() as f64).exp()
        }
    };
    let npts = degree + 1;
    let mut samples = Vec::with_capacity(npts);
    let mut floor: f64;
    let mut attempt = 0;
    let rho = loop {
        // An irrational offset keeps the circle's points off real and conjugate poles; a point
        // that still lands on a pole moves the circle.
        let rho = radius * (1.0 + 0.37 * attempt as f64);
        samples.clear();
        floor = 0.0;
        let mut ok = true;
        for k in 0..npts {
            let theta = 0.271_828 + std::f64::consts::TAU * k as f64 / npts as f64;
            let s = Complex64::from_polar(rho, theta);
            let (f, size) = match sample(s) {
                Ok(v) => v,
                Err(_) => {
                    ok = false;
                    break;
                }
            };
            let det: Complex64 = lambdas.iter().map(|l| s - l).product();
            let v = f * det;
            if !v.re.is_finite() || !v.im.is_finite() {
                ok = false;
                break;
            }
            floor = floor.max(64.0 * f64::EPSILON * npts as f64 * size * det.norm());
            samples.push((theta, v));
        }
        if ok {
            break rho;
        }
        attempt += 1;
        if attempt > 4 {
            return Err(SimError::Numerical(
                "no interpolation circle clear of the poles".into(),
            ));
        }
    };
    let coeffs: Vec<Complex64> = (0..npts)
        .map(|j| {
            samples
                .iter()
                .map(|(theta, v)| v * Complex64::from_polar(1.0, -(j as f64) * theta))
                .sum::<Complex64>()
                / npts as f64
        })
        .collect();
    // A coefficient whose term on the circle is within the sampling round-off is zero; so is
    // one negligible against the largest term (repeated poles are only found to about √ε and
    // leave such traces).
    let terms: Vec<f64> = coeffs.iter().map(|z| z.norm()).collect();
    let biggest = terms.iter().copied().fold(0.0, f64::max);
    let cleaned: Vec<f64> = coeffs
        .iter()
        .zip(&terms)
        .enumerate()
        .map(|(j, (z, t))| {
            if *t <= floor || *t <= 1e-11 * biggest {
                0.0
            } else {
                z.re / rho.powi(j as i32)
            }
        })
        .collect();
    Polynomial::new(cleaned)
}

impl StateSpace<Discrete> {
    /// A discrete-time system with sample time `dt_s`.
    pub fn new_discrete(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        dt_s: f64,
    ) -> Result<Self> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(SimError::InvalidArgument(format!(
                "sample time must be positive, got {dt_s}"
            )));
        }
        Self::with_domain(a, b, c, d, Discrete { dt_s })
    }

    /// Sample time, s.
    pub fn dt_s(&self) -> f64 {
        self.domain.dt_s
    }
}

impl<T: TimeDomain> StateSpace<T> {
    /// A system from its matrices in the given time domain.
    pub fn with_domain(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        domain: T,
    ) -> Result<Self> {
        check_shapes(&a, &b, &c, &d)?;
        Ok(Self { a, b, c, d, domain })
    }

    /// A static gain (no states).
    pub fn gain(d: DMatrix<f64>, domain: T) -> Result<Self> {
        let (p, m) = d.shape();
        Self::with_domain(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, m),
            DMatrix::zeros(p, 0),
            d,
            domain,
        )
    }

    /// State matrix A.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// Input matrix B.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// Output matrix C.
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    /// Feed-through matrix D.
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }
    /// The time domain value.
    pub fn domain(&self) -> T {
        self.domain
    }
    /// Number of states n.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }

    /// `other ∘ self`: the outputs of `self` drive the inputs of `other`.
    pub fn series(&self, other: &Self) -> Result<Self> {
        self.domain.check_compatible(&other.domain)?;
        if self.outputs() != other.inputs() {
            return Err(SimError::Dimension(format!(
                "series: {} outputs feed {} inputs",
                self.outputs(),
                other.inputs()
            )));
        }
        let (n1, n2) = (self.nstates(), other.nstates());
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&other.b * &self.c));
        a.view_mut((n1, n1), (n2, n2)).copy_from(&other.a);
        let mut b = DMatrix::zeros(n1 + n2, self.inputs());
        b.view_mut((0, 0), (n1, self.inputs())).copy_from(&self.b);
        b.view_mut((n1, 0), (n2, self.inputs()))
            .copy_from(&(&other.b * &self.d));
        let mut c = DMatrix::zeros(other.outputs(), n1 + n2);
        c.view_mut((0, 0), (other.outputs(), n1))
            .copy_from(&(&other.d * &self.c));
        c.view_mut((0, n1), (other.outputs(), n2))
            .copy_from(&other.c);
        let d = &other.d * &self.d;
        Self::with_domain(a, b, c, d, self.domain)
    }

    /// `self + other`, same inputs, outputs summed.
    pub fn parallel(&self, other: &Self) -> Result<Self> {
        self.domain.check_compatible(&other.domain)?;
        if self.d.shape() != other.d.shape() {
            return Err(SimError::Dimension("parallel: shapes differ".into()));
        }
        let (n1, n2) = (self.nstates(), other.nstates());
        let a = block_diag(&self.a, &other.a);
        let mut b = DMatrix::zeros(n1 + n2, self.inputs());
        b.view_mut((0, 0), (n1, self.inputs())).copy_from(&self.b);
        b.view_mut((n1, 0), (n2, self.inputs())).copy_from(&other.b);
        let mut c = DMatrix::zeros(self.outputs(), n1 + n2);
        c.view_mut((0, 0), (self.outputs(), n1)).copy_from(&self.c);
        c.view_mut((0, n1), (self.outputs(), n2))
            .copy_from(&other.c);
        Self::with_domain(a, b, c, &self.d + &other.d, self.domain)
    }

    /// Closed loop with `self` forward and `other` in the feedback path,
    /// `u = r + sign·H y`; `sign = -1.0` is negative feedback. Fails if `I − sign·D₂D₁` is
    /// singular (an algebraic loop with no solution).
    pub fn feedback(&self, other: &Self, sign: f64) -> Result<Self> {
        self.domain.check_compatible(&other.domain)?;
        if self.outputs() != other.inputs() || other.outputs() != self.inputs() {
            return Err(SimError::Dimension(
                "feedback: loop shapes do not close".into(),
            ));
        }
        let (n1, n2) = (self.nstates(), other.nstates());
        let (m, p) = (self.inputs(), self.outputs());
        let (a1, b1, c1, d1) = (&self.a, &self.b, &self.c, &self.d);
        let (a2, b2, c2, d2) = (&other.a, &other.b, &other.c, &other.d);
        // u = r + s(C2 x2 + D2 y), y = C1 x1 + D1 u  =>  (I - s D2 D1) u = r + s C2 x2 + s D2 C1 x1
        let e = DMatrix::<f64>::identity(m, m) - d2 * d1 * sign;
        let e_inv = e
            .try_inverse()
            .ok_or_else(|| SimError::Numerical("feedback: algebraic loop is singular".into()))?;
        // u = E⁻¹ r + E⁻¹ s D2 C1 x1 + E⁻¹ s C2 x2
        let ux1 = &e_inv * d2 * c1 * sign;
        let ux2 = &e_inv * c2 * sign;
        let ur = e_inv.clone();
        // y = C1 x1 + D1 u
        let yx1 = c1 + d1 * &ux1;
        let yx2 = d1 * &ux2;
        let yr = d1 * &ur;
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&(a1 + b1 * &ux1));
        a.view_mut((0, n1), (n1, n2)).copy_from(&(b1 * &ux2));
        a.view_mut((n1, 0), (n2, n1)).copy_from(&(b2 * &yx1));
        a.view_mut((n1, n1), (n2, n2)).copy_from(&(a2 + b2 * &yx2));
        let mut b = DMatrix::zeros(n1 + n2, m);
        b.view_mut((0, 0), (n1, m)).copy_from(&(b1 * &ur));
        b.view_mut((n1, 0), (n2, m)).copy_from(&(b2 * &yr));
        let mut c = DMatrix::zeros(p, n1 + n2);
        c.view_mut((0, 0), (p, n1)).copy_from(&yx1);
        c.view_mut((0, n1), (p, n2)).copy_from(&yx2);
        Self::with_domain(a, b, c, yr, self.domain)
    }

    /// Orthonormal basis (columns) of the controllable subspace of (A, B), built by block
    /// Krylov steps with SVD-based orthogonalisation (numerically safe, unlike forming
    /// [B AB …] and taking its rank). Directions below `tol·max(‖A‖, ‖B‖)` are dropped.
    fn controllable_basis(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> DMatrix<f64> {
        let n = a.nrows();
        let b_scale = b.abs().max().max(1e-300);
        let mut basis: Vec<nalgebra::DVector<f64>> = Vec::new();
        // Start vectors: the columns of B, each kept if not negligible against the largest.
        let mut candidates: Vec<(nalgebra::DVector<f64>, f64)> = (0..b.ncols())
            .map(|j| (b.column(j).into_owned(), b_scale))
            .collect();
        while !candidates.is_empty() && basis.len() < n {
            let mut fresh: Vec<nalgebra::DVector<f64>> = Vec::new();
            for (mut v, reference) in candidates {
                let before = v.norm().max(reference * 1e-300);
                // Two passes of Gram–Schmidt against the basis so far.
                for _ in 0..2 {
                    for q in basis.iter().chain(fresh.iter()) {
                        let r = q.dot(&v);
                        v.axpy(-r, q, 1.0);
                    }
                }
                let nv = v.norm();
                if nv > tol * before && nv > 1e-300 && basis.len() + fresh.len() < n {
                    fresh.push(v / nv);
                }
            }
            candidates = fresh
                .iter()
                .map(|q| {
                    let v = a * q;
                    let nv = v.norm();
                    (v, nv)
                })
                .collect();
            basis.extend(fresh);
        }
        if basis.is_empty() {
            DMatrix::zeros(n, 0)
        } else {
            DMatrix::from_columns(&basis)
        }
    }

    /// A minimal realisation: the uncontrollable, then the unobservable part removed by
    /// orthogonal projection (relative tolerance `tol`, 1e-10 is typical). Same transfer
    /// matrix, fewest states.
    pub fn minimal_realization(&self, tol: f64) -> Result<Self> {
        if self.nstates() == 0 {
            return Ok(self.clone());
        }
        // Balance first (a diagonal similarity: same transfer matrix, better-scaled Krylov
        // vectors), then project onto the controllable and observable subspaces.
        let mut ab = self.a.clone();
        let dscale = linalg::balance_safe(&mut ab);
        let mut bb = self.b.clone();
        let mut cb = self.c.clone();
        for i in 0..self.nstates() {
            bb.row_mut(i).unscale_mut(dscale[i]);
            cb.column_mut(i).scale_mut(dscale[i]);
        }
        let v = Self::controllable_basis(&ab, &bb, tol);
        let (a1, b1, c1) = (v.transpose() * &ab * &v, v.transpose() * &bb, &cb * &v);
        let w = Self::controllable_basis(&a1.transpose(), &c1.transpose(), tol);
        let a2 = w.transpose() * &a1 * &w;
        let b2 = w.transpose() * &b1;
        let c2 = &c1 * &w;
        Self::with_domain(a2, b2, c2, self.d.clone(), self.domain)
    }

    /// Controllability matrix `[B AB … Aⁿ⁻¹B]` (eq 3.5).
    pub fn controllability_matrix(&self) -> DMatrix<f64> {
        let (n, m) = (self.nstates(), self.inputs());
        let mut out = DMatrix::zeros(n, n * m);
        let mut blk = self.b.clone();
        for k in 0..n {
            out.view_mut((0, k * m), (n, m)).copy_from(&blk);
            blk = &self.a * blk;
        }
        out
    }

    /// Observability matrix `[C; CA; …; CAⁿ⁻¹]` (eq 3.6).
    pub fn observability_matrix(&self) -> DMatrix<f64> {
        let (n, p) = (self.nstates(), self.outputs());
        let mut out = DMatrix::zeros(n * p, n);
        let mut blk = self.c.clone();
        for k in 0..n {
            out.view_mut((k * p, 0), (p, n)).copy_from(&blk);
            blk *= &self.a;
        }
        out
    }

    /// Numerical rank of a matrix by SVD with MATLAB's default tolerance
    /// `max(size)·eps·σ_max`.
    pub fn rank(m: &DMatrix<f64>) -> usize {
        if m.is_empty() {
            return 0;
        }
        let sv = m.clone().singular_values();
        let smax = sv.iter().fold(0.0f64, |a, &b| a.max(b));
        let tol = m.nrows().max(m.ncols()) as f64 * f64::EPSILON * smax;
        sv.iter().filter(|&&s| s > tol).count()
    }

    /// True when the controllability matrix has full rank n.
    pub fn is_controllable(&self) -> bool {
        Self::rank(&self.controllability_matrix()) == self.nstates()
    }

    /// True when the observability matrix has full rank n.
    pub fn is_observable(&self) -> bool {
        Self::rank(&self.observability_matrix()) == self.nstates()
    }
}

/// Block-diagonal matrix `diag(a, b)`.
pub fn block_diag(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(a.nrows() + b.nrows(), a.ncols() + b.ncols());
    out.view_mut((0, 0), a.shape()).copy_from(a);
    out.view_mut((a.nrows(), a.ncols()), b.shape()).copy_from(b);
    out
}

impl<T: TimeDomain> Lti for StateSpace<T> {
    fn outputs(&self) -> usize {
        self.d.nrows()
    }
    fn inputs(&self) -> usize {
        self.d.ncols()
    }
    fn sample_time_s(&self) -> Option<f64> {
        self.domain.sample_time_s()
    }
    fn poles(&self) -> Result<Vec<Complex64>> {
        linalg::eigenvalues(&self.a)
    }
    fn eval(&self, point: Complex64) -> Result<DMatrix<Complex64>> {
        let n = self.nstates();
        let d = self.d.map(|v| Complex64::new(v, 0.0));
        if n == 0 {
            return Ok(d);
        }
        let m = DMatrix::from_fn(n, n, |i, j| {
            let diag = if i == j {
                point
            } else {
                Complex64::new(0.0, 0.0)
            };
            diag - self.a[(i, j)]
        });
        let b = self.b.map(|v| Complex64::new(v, 0.0));
        let x = linalg::solve_complex(m, &b)?;
        Ok(self.c.map(|v| Complex64::new(v, 0.0)) * x + d)
    }
    /// Through a Hessenberg form of A ([`crate::numerics::hess`]): O(n²) a point after one O(n³)
    /// reduction, instead of a dense solve per point.
    fn freq_response(&self, omega_rad_s: &[f64]) -> Result<crate::lti::freq::FreqResponse> {
        ensure_finite("frequency grid", omega_rad_s.iter())?;
        let mut form = crate::numerics::hess::HessForm::new(&self.a, &self.b, &self.c);
        let (p, m) = (self.outputs(), self.inputs());
        let mut g = DMatrix::zeros(p, m);
        // Row-major G(jω) + D blocks, written in place (no matrix per frequency).
        let mut data = Vec::with_capacity(p * m * omega_rad_s.len());
        for &w in omega_rad_s {
            let point = match self.domain.sample_time_s() {
                None => Complex64::new(0.0, w),
                Some(dt) => Complex64::from_polar(1.0, w * dt),
            };
            if !form.eval_into(point, &mut g) {
                return Err(SimError::Numerical(format!(
                    "the frequency response is infinite at ω = {w} rad/s (a pole)"
                )));
            }
            for i in 0..p {
                for j in 0..m {
                    data.push(g[(i, j)] + Complex64::new(self.d[(i, j)], 0.0));
                }
            }
        }
        Ok(crate::lti::freq::FreqResponse::from_blocks(
            omega_rad_s.to_vec(),
            (p, m),
            data,
        ))
    }
    fn dc_gain(&self) -> Result<DMatrix<f64>> {
        let point = match self.domain.sample_time_s() {
            None => Complex64::new(0.0, 0.0),
            Some(_) => Complex64::new(1.0, 0.0),
        };
        match self.eval(point) {
            Ok(g) => Ok(g.map(|z| z.re)),
            Err(SimError::Numerical(_)) => {
                // A pole at the origin (or z = 1): infinite gain where the channel sees it.
                Ok(DMatrix::from_element(
                    self.outputs(),
                    self.inputs(),
                    f64::INFINITY,
                ))
            }
            Err(e) => Err(e),
        }
    }
}

/// The state-space realisation of a transfer function lives here, beside the type it returns,
/// so that `tf` does not import `ss` (one direction only: `ss` builds on `tf`).
impl TransferFunction {
    /// Controller-canonical state-space realisation (the one `scipy.signal.tf2ss` returns).
    ///
    /// For `D(s) = sⁿ + a₁sⁿ⁻¹ + … + aₙ` and `N(s) = b₀sⁿ + … + bₙ`: first row of A is
    /// `[-a₁ … -aₙ]` with ones on the sub-diagonal, `B = e₁`, `C_k = b_k − a_k b₀`, `D = b₀`.
    pub fn to_ss(&self) -> Result<StateSpace<Continuous>> {
        self.ensure_proper()?;
        let n = self.den().degree();
        let den = self.den().to_descending(); // [1, a1, ..., an]
        let mut num = vec![0.0; n + 1];
        let nd = self.num().to_descending();
        num[n + 1 - nd.len()..].copy_from_slice(&nd);
        let d0 = num[0];
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == 0 {
                -den[j + 1]
            } else if i == j + 1 {
                1.0
            } else {
                0.0
            }
        });
        let b = DMatrix::from_fn(n, 1, |i, _| if i == 0 { 1.0 } else { 0.0 });
        let c = DMatrix::from_fn(1, n, |_, j| num[j + 1] - den[j + 1] * d0);
        let d = DMatrix::from_element(1, 1, d0);
        StateSpace::new(a, b, c, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tfm(rows: &[&[(&[f64], &[f64])]]) -> StateSpace<Continuous> {
        let rows = rows
            .iter()
            .map(|r| {
                r.iter()
                    .map(|(n, d)| TransferFunction::from_coeffs(n, d).unwrap())
                    .collect()
            })
            .collect();
        crate::lti::tfm::TransferMatrix::new(rows)
            .unwrap()
            .to_ss()
            .unwrap()
    }

    /// Smallest singular value of the Rosenbrock matrix [[zI − A, −B], [C, D]] over its largest.
    fn rosenbrock_rank_drop(sys: &StateSpace<Continuous>, z: Complex64) -> f64 {
        let (n, m, p) = (sys.nstates(), sys.inputs(), sys.outputs());
        let r = DMatrix::from_fn(n + p, n + m, |i, j| match (i < n, j < n) {
            (true, true) => (if i == j { z } else { Complex64::new(0.0, 0.0) }) - sys.a()[(i, j)],
            (true, false) => Complex64::new(-sys.b()[(i, j - n)], 0.0),
            (false, true) => Complex64::new(sys.c()[(i - n, j)], 0.0),
            (false, false) => Complex64::new(sys.d()[(i - n, j - n)], 0.0),
        });
        let sv = r.svd(false, false).singular_values;
        sv.min() / sv.max()
    }

    #[test]
    fn transmission_zero_of_a_symmetric_2x2() {
        // det G = 1/(s+1)² − 1/(s+2)² = (2s + 3)/((s+1)²(s+2)²): one zero at −1.5, though no
        // entry of G has a finite zero.
        let g = tfm(&[
            &[(&[1.0], &[1.0, 1.0]), (&[1.0], &[1.0, 2.0])],
            &[(&[1.0], &[1.0, 2.0]), (&[1.0], &[1.0, 1.0])],
        ]);
        let z = g.transmission_zeros().unwrap();
        assert_eq!(z.len(), 1, "{z:?}");
        assert!((z[0] - Complex64::new(-1.5, 0.0)).norm() < 1e-9, "{z:?}");
        let minimal = g.minimal_realization(1e-9).unwrap();
        assert!(rosenbrock_rank_drop(&minimal, z[0]) < 1e-9);
    }

    #[test]
    fn transmission_zeros_with_invertible_d_are_eig_of_a_minus_b_dinv_c() {
        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -2.0, -1.0, 0.5, 0.0, 0.3, -4.0]);
        let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.5, 1.0, 0.0, 2.0]);
        let c = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 1.0, 0.0, 1.0, -1.0]);
        let d = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.0, 1.0]);
        let sys = StateSpace::new(a.clone(), b.clone(), c.clone(), d.clone()).unwrap();
        let want = linalg::eigenvalues(&(&a - &b * d.try_inverse().unwrap() * &c)).unwrap();
        let got = sys.transmission_zeros().unwrap();
        assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
        for w in &want {
            let best = got
                .iter()
                .map(|g| (g - w).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(best < 1e-8 * w.norm().max(1.0), "{w} not among {got:?}");
        }
    }

    #[test]
    fn transmission_zeros_of_non_square_and_siso_systems() {
        // A zero both channels share is a transmission zero; one only one has is not.
        let shared = tfm(&[&[(&[1.0, 3.0], &[1.0, 1.0])], &[(&[1.0, 3.0], &[1.0, 2.0])]]);
        let z = shared.transmission_zeros().unwrap();
        assert_eq!(z.len(), 1);
        assert!((z[0] + 3.0).norm() < 1e-9, "{z:?}");
        let apart = tfm(&[&[(&[1.0, 3.0], &[1.0, 1.0])], &[(&[1.0, 5.0], &[1.0, 2.0])]]);
        assert!(apart.transmission_zeros().unwrap().is_empty());
        // SISO: the channel's zeros.
        let g = TransferFunction::from_coeffs(&[1.0, -2.0, 5.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
        let ss = g.to_ss().unwrap();
        let mut tz = ss.transmission_zeros().unwrap();
        let mut cz = ss.channel_zeros(0, 0).unwrap();
        linalg::sort_complex(&mut tz);
        linalg::sort_complex(&mut cz);
        assert_eq!(tz.len(), 2);
        for (a, b) in tz.iter().zip(&cz) {
            assert!((a - b).norm() < 1e-9, "{tz:?} vs {cz:?}");
        }
    }

    #[test]
    fn the_thesis_plant_has_transmission_zeros_where_its_rank_drops() {
        let lp = crate::jig::JigModel::thesis()
            .thesis_loop(
                crate::jig::DecouplerChoice::Printed,
                crate::control::thesis_table_5_6()[1].controller,
            )
            .unwrap();
        let g = lp.plant_ss().unwrap();
        let minimal = g.minimal_realization(1e-9).unwrap();
        assert_eq!(minimal.nstates(), 6, "G_YX and G_YY share their poles");
        // G_YX = G_YY as printed, so det G ∝ (d_XY − d_XX)/(d_XX d_XY d_YY): one real zero
        // where s² + 0.4902 s + 171.2 = s² + 0.327 s + 236.8, in the right half-plane.
        let want = (236.8 - 171.2) / (0.4902 - 0.327);
        let z = g.transmission_zeros().unwrap();
        assert_eq!(z.len(), 1, "{z:?}");
        assert!(
            (z[0].re - want).abs() < 1e-7 * want && z[0].im == 0.0,
            "{z:?}"
        );
        assert!(rosenbrock_rank_drop(&minimal, z[0]) < 1e-8);
    }

    fn gxx() -> TransferFunction {
        TransferFunction::second_order(3197.0, 0.4902, 171.2).unwrap()
    }

    #[test]
    fn tf_ss_tf_round_trip() {
        let g = gxx();
        let back = g.to_ss().unwrap().to_tf(0, 0).unwrap();
        for (a, b) in back.den().coeffs().iter().zip(g.den().coeffs()) {
            assert!((a - b).abs() < 1e-10 * b.abs().max(1.0));
        }
        assert!((back.num().coeffs()[0] - 3197.0).abs() < 1e-8);
    }

    #[test]
    fn zoh_of_integrator_is_exact() {
        let s = StateSpace::new(
            DMatrix::from_element(1, 1, 0.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 0.0),
        )
        .unwrap();
        let d = s.c2d_zoh(0.1).unwrap();
        assert!((d.a()[(0, 0)] - 1.0).abs() < 1e-15);
        assert!((d.b()[(0, 0)] - 0.1).abs() < 1e-15);
    }

    #[test]
    fn controllable_and_observable() {
        let s = gxx().to_ss().unwrap();
        assert!(s.is_controllable() && s.is_observable());
    }

    #[test]
    fn shape_errors_are_typed() {
        let r = StateSpace::new(
            DMatrix::zeros(2, 2),
            DMatrix::zeros(3, 1),
            DMatrix::zeros(1, 2),
            DMatrix::zeros(1, 1),
        );
        assert!(matches!(r, Err(SimError::Dimension(_))));
    }

    #[test]
    fn feedback_matches_tf_algebra() {
        let g = gxx();
        let k = TransferFunction::from_coeffs(&[2.0, 1.0], &[1.0, 10.0]).unwrap();
        let cl_tf = g.feedback(&k, -1.0).unwrap();
        let cl_ss = g
            .to_ss()
            .unwrap()
            .feedback(&k.to_ss().unwrap(), -1.0)
            .unwrap();
        for w in [0.0, 0.3, 13.0, 100.0] {
            let s = Complex64::new(0.0, w);
            let a = cl_tf.eval_at(s);
            let b = cl_ss.eval(s).unwrap()[(0, 0)];
            assert!(
                (a - b).norm() < 1e-10 * a.norm().max(1e-12),
                "{w}: {a} vs {b}"
            );
        }
    }
}
