//! H∞ norm of a stable continuous-time system by the Bruinsma–Steinbuch iteration
//! (Systems & Control Letters 14, 1990): γ is a singular value of G(jω) exactly when the
//! Hamiltonian H(γ) has an eigenvalue jω, so each iteration finds every frequency where
//! σ_max(G(jω)) = γ, evaluates σ_max between them, and raises γ until H(γ) has no imaginary
//! eigenvalue. Convergence is quadratic.
//!
//! A stable system always gets a value: H(γ)'s eigenvalues come from the square-reduced
//! method, else the full 2n×2n QR, else nalgebra's Schur form (each eigenvalue solver also
//! retries with a norm-wise deflation test); if none converges, or the iteration stalls, a
//! dense σ_max(jω) scan refined by Brent's method around every local maximum gives the value,
//! certified by the Hamiltonian test when that can be computed.
//!
//! Written here rather than taken from a crate: no maintained Rust crate provides it.

use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::{Continuous, Lti};
use crate::numerics::hess::HessForm;
use crate::numerics::linalg;
use crate::sim::modal::ModalForm;
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// The H∞ norm and where it is reached.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HinfNorm {
    /// sup over ω of σ_max(G(jω)); ∞ for a system that is not stable.
    pub norm: f64,
    /// Frequency of the peak, rad/s (0 at DC, ∞ when the sup is approached as ω → ∞;
    /// `None` for an unstable system).
    pub peak_omega_rad_s: Option<f64>,
}

/// Largest singular value of G(jω).
pub fn sigma_max(sys: &StateSpace<Continuous>, omega_rad_s: f64) -> Result<f64> {
    let g = sys.eval(Complex64::new(0.0, omega_rad_s))?;
    Ok(max_sv(&g))
}

fn max_sv(g: &DMatrix<Complex64>) -> f64 {
    crate::sim::modal::max_singular_value(g)
}

/// σ_max(G(jω)) through the modal form when the caller has one (O(n) per frequency), else
/// through the Hessenberg form (O(n²)).
struct Sigma<'a> {
    d: &'a DMatrix<f64>,
    modal: Option<&'a ModalForm>,
    hess: Option<HessForm>,
    scratch: DMatrix<Complex64>,
}

impl Sigma<'_> {
    fn at(&mut self, w: f64) -> f64 {
        if !w.is_finite() {
            return max_sv(&self.d.map(|v| Complex64::new(v, 0.0)));
        }
        if let Some(m) = self.modal {
            return m.sigma_max(w, &mut self.scratch);
        }
        if let Some(h) = self.hess.as_mut() {
            // A singular pivot (ω exactly at a pole) cannot happen for a stable system.
            h.eval_into(Complex64::new(0.0, w), &mut self.scratch);
            for (g, d) in self.scratch.iter_mut().zip(self.d.iter()) {
                g.re += d;
            }
        }
        max_sv(&self.scratch)
    }
}

/// Brent's relative tolerance on u = ln ω: a peak of quality factor Q found to δu leaves γ low by
/// about (Qδu)², well inside the 2·rel_tol margin of the certificate for Q up to ~10⁴; sharper
/// peaks fail the certificate and are polished again inside the crossings it reports.
const BRENT_TOL: f64 = 1e-8;

/// Maximises σ_max(G(e^u j)) over u = ln ω in [lo, hi], starting from `u0`, by Brent's
/// method (golden section with parabolic steps; Brent, *Algorithms for Minimization without
/// Derivatives*, 1973, ch. 5), to |Δu| ≈ `rel_u`·(1 + |u|); `known` is σ at `u0` when the
/// caller has it. Returns (σ, ω).
///
/// Written here rather than with argmin's `BrentOpt`: this runs a dozen times inside every
/// H∞ evaluation of the tuner, where the executor's per-call setup would cost more than the
/// search.
fn brent_max(
    sigma: &mut Sigma,
    (lo, hi, u0): (f64, f64, f64),
    rel_u: f64,
    max_iter: usize,
    known: Option<f64>,
) -> (f64, f64) {
    const CGOLD: f64 = 0.381_966_011_250_105;
    let mut f = |u: f64| -sigma.at(u.exp());
    let (mut a, mut b) = (lo.min(hi), lo.max(hi));
    let mut x = u0.clamp(a, b);
    let (mut w, mut v) = (x, x);
    let mut fx = match known {
        Some(s) if x == u0 => -s,
        _ => f(x),
    };
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..max_iter {
        let xm = 0.5 * (a + b);
        let tol1 = rel_u * (1.0 + x.abs());
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let e_old = e;
            if p.abs() < (0.5 * q * e_old).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (-fx, x.exp())
}

/// H∞ norm with relative tolerance `rel_tol` (1e-8 is a good default).
pub fn hinf_norm(sys: &StateSpace<Continuous>, rel_tol: f64) -> Result<HinfNorm> {
    hinf_norm_with(sys, None, rel_tol)
}

/// [`hinf_norm`] for a caller that already holds the modal form of `sys` (with the same
/// A, B, C, D), e.g. a tuner that decomposed the loop for its pole check.
pub fn hinf_norm_modal(
    sys: &StateSpace<Continuous>,
    modal: &ModalForm,
    rel_tol: f64,
) -> Result<HinfNorm> {
    hinf_norm_with(sys, Some(modal), rel_tol)
}

/// The Hamiltonian H(γ) of (A, B, C, D), column-major 2n×2n (Bruinsma & Steinbuch eq. 3):
/// with R = DᵀD − γ²I and S = DDᵀ − γ²I,
/// H = [[A − BR⁻¹DᵀC, −γBR⁻¹Bᵀ], [γCᵀS⁻¹C, −Aᵀ + CᵀDR⁻¹Bᵀ]].
#[allow(clippy::too_many_arguments)]
fn hamiltonian(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    d: &DMatrix<f64>,
    (n, m, p): (usize, usize, usize),
    gamma: f64,
    out: &mut [f64],
) -> Result<()> {
    let nn = 2 * n;
    if d.iter().all(|v| *v == 0.0) {
        // D = 0 (strictly proper, the usual case): H = [[A, BBᵀ/γ], [−CᵀC/γ, −Aᵀ]], written
        // straight from the factors without temporaries.
        for j in 0..n {
            for i in 0..n {
                out[i + j * nn] = a[i + j * n];
                out[n + i + (n + j) * nn] = -a[j + i * n];
                let bb: f64 = (0..m).map(|k| b[i + k * n] * b[j + k * n]).sum();
                out[i + (n + j) * nn] = bb / gamma;
                let cc: f64 = (0..p).map(|r| c[r + i * p] * c[r + j * p]).sum();
                out[n + i + j * nn] = -cc / gamma;
            }
        }
        return Ok(());
    }
    let r = d.transpose() * d - DMatrix::<f64>::identity(m, m) * (gamma * gamma);
    let s = d * d.transpose() - DMatrix::<f64>::identity(p, p) * (gamma * gamma);
    let r_inv = r
        .try_inverse()
        .ok_or_else(|| SimError::Numerical("H∞: singular R".into()))?;
    let s_inv = s
        .try_inverse()
        .ok_or_else(|| SimError::Numerical("H∞: singular S".into()))?;
    let bm = DMatrix::from_column_slice(n, m, b);
    let cm = DMatrix::from_column_slice(p, n, c);
    // Low-rank pieces: BR⁻¹Bᵀ (n×n from n×m), CᵀS⁻¹C, and the D-coupling terms.
    let g = &bm * &r_inv * bm.transpose() * (-gamma);
    let k = cm.transpose() * &s_inv * &cm * gamma;
    for j in 0..n {
        for i in 0..n {
            out[i + j * nn] = a[i + j * n];
            out[n + i + (n + j) * nn] = -a[j + i * n];
            out[i + (n + j) * nn] = g[(i, j)];
            out[n + i + j * nn] = k[(i, j)];
        }
    }
    let f = &bm * &r_inv * d.transpose() * &cm;
    for j in 0..n {
        for i in 0..n {
            out[i + j * nn] -= f[(i, j)];
            out[n + i + (n + j) * nn] += f[(j, i)];
        }
    }
    Ok(())
}

/// Frequencies ω > 0 with jω (numerically) an eigenvalue of the Hamiltonian `h`, sorted: from
/// `squares`, the eigenvalues of H² by the square-reduced method (with ‖H²‖), or by the full
/// 2n×2n QR of `h` when there are none (the method did not converge, or H is ill-conditioned:
/// γ close to σ(D) makes R = DᵀD − γ²I nearly singular, and squaring H would merge close
/// imaginary pairs into a complex quadruple).
///
/// The test is loose on purpose: a false candidate only costs one evaluation of σ, a missed
/// one would stop the iteration early. So μ = λ² counts as real negative when
/// |Im μ| ≤ 2·10⁻⁶|μ| (|Re λ| ≤ 10⁻⁶|λ|) or when |Im μ| is within the method's error,
/// a thousand times ε‖H²‖.
fn imaginary_eigen_frequencies(
    squares: Option<(Vec<Complex64>, f64)>,
    h: &[f64],
    n: usize,
) -> Result<Vec<f64>> {
    let nn = 2 * n;
    let mut omegas: Vec<f64> = match squares {
        Some((mu, w_norm)) => {
            let err = 1e3 * f64::EPSILON * w_norm;
            mu.iter()
                .filter(|z| z.re < 0.0 && z.im.abs() <= (2e-6 * z.norm()).max(err))
                .map(|z| (-z.re).sqrt())
                .collect()
        }
        None => {
            let scale = h.iter().fold(0.0f64, |acc, v| acc.max(v.abs())).max(1e-300);
            let ev = linalg::eigenvalues(&DMatrix::from_column_slice(nn, nn, h))?;
            ev.iter()
                .filter(|z| z.im > 0.0 && z.re.abs() <= (1e-6 * z.norm()).max(1e-9 * scale))
                .map(|z| z.im)
                .collect()
        }
    };
    omegas.sort_by(f64::total_cmp);
    omegas.dedup_by(|x, y| (*x - *y).abs() <= 1e-12 * y.abs());
    Ok(omegas)
}

fn hinf_norm_with(
    sys: &StateSpace<Continuous>,
    modal: Option<&ModalForm>,
    rel_tol: f64,
) -> Result<HinfNorm> {
    if !(rel_tol.is_finite() && rel_tol > 0.0) {
        return Err(SimError::InvalidArgument(
            "tolerance must be positive".into(),
        ));
    }
    let (n, m, p) = (sys.nstates(), sys.inputs(), sys.outputs());
    let d = sys.d();
    let sd = max_sv(&d.map(|v| Complex64::new(v, 0.0)));
    if n == 0 {
        return Ok(HinfNorm {
            norm: sd,
            peak_omega_rad_s: Some(0.0),
        });
    }
    // Realisation for the Hamiltonian: the caller's (A, B, C) with a modal form, else the
    // balanced Hessenberg one that also evaluates σ.
    let hess = if modal.is_none() {
        Some(HessForm::new(sys.a(), sys.b(), sys.c()))
    } else {
        None
    };
    // σ through a modal form is accurate to about condition·ε of the modes' own gains, and a
    // mode's gain 1/(jω − λ) near a pole close to the axis carries the pole's own error,
    // ε·condition·|λ|max, relative to |Re λ|, uncompensated: when that bound passes 10⁻⁹, σ
    // comes from the (backward-stable) Hessenberg form instead, the poles still from the
    // modal form.
    let sigma_hess = modal.and_then(|mf| {
        let fastest = mf.poles().iter().map(|z| z.norm()).fold(0.0, f64::max);
        let closest = mf
            .poles()
            .iter()
            .map(|z| z.re.abs())
            .fold(f64::INFINITY, f64::min);
        let err = f64::EPSILON * mf.condition() * fastest / closest;
        (err.is_nan() || err > 1e-9).then(|| HessForm::new(sys.a(), sys.b(), sys.c()))
    });
    let poles = match (modal, &hess) {
        (Some(mf), _) => mf.poles().to_vec(),
        (None, Some(hf)) => {
            let mut work = hf.h().to_vec();
            match crate::numerics::hqr::eigenvalues_hqr(&mut work, n) {
                Some(ev) if ev.iter().all(|z| z.re.is_finite() && z.im.is_finite()) => ev,
                _ => sys.poles()?,
            }
        }
        (None, None) => sys.poles()?,
    };
    if poles.iter().any(|p| p.re >= 0.0) {
        return Ok(HinfNorm {
            norm: f64::INFINITY,
            peak_omega_rad_s: None,
        });
    }
    let (ham_a, ham_b, ham_c): (Vec<f64>, Vec<f64>, Vec<f64>) = match &hess {
        Some(hf) => (hf.h().to_vec(), hf.b().to_vec(), hf.c().to_vec()),
        None => (
            sys.a().as_slice().to_vec(),
            sys.b().as_slice().to_vec(),
            sys.c().as_slice().to_vec(),
        ),
    };
    let mut sigma = match sigma_hess {
        Some(hf) => Sigma {
            d,
            modal: None,
            hess: Some(hf),
            scratch: DMatrix::zeros(p, m),
        },
        None => Sigma {
            d,
            modal,
            hess,
            scratch: DMatrix::zeros(p, m),
        },
    };
    // Initial lower bound: DC, infinity and every resonance (Im λ of each pole pair), then a
    // Brent polish around the best of them. The Hamiltonian test below certifies (or
    // improves) it; with a good start it certifies at the first try.
    let mut best = (sigma.at(0.0), 0.0);
    if sd > best.0 {
        best = (sd, f64::INFINITY);
    }
    // A resonance at Im λ peaks within a few damping ratios ζ = |Re λ|/|λ| of it (in ln ω).
    let mut half_width = 0.05;
    let mut seeds: Vec<f64> = Vec::with_capacity(poles.len());
    for z in poles.iter().filter(|z| z.im > 0.0) {
        // The two axes' modes can share a frequency: one evaluation serves both.
        if seeds.iter().any(|w| (w - z.im).abs() <= 1e-9 * z.im) {
            continue;
        }
        seeds.push(z.im);
        let s = sigma.at(z.im);
        if s > best.0 {
            best = (s, z.im);
            half_width = (4.0 * z.re.abs() / z.norm()).clamp(1e-4, 0.05);
        }
    }
    if best.1.is_finite() && best.1 > 0.0 {
        let u = best.1.ln();
        // The peak of a mode with damping ζ (half_width ≈ 4ζ) found to δu leaves σ low by
        // about (δu/2ζ)²: Brent's tolerance 10⁻⁵·half_width (δu ≤ 8·10⁻⁵ζ) keeps that below
        // 2·10⁻⁹, inside the certificate's 2·rel_tol margin, without polishing further.
        let rel_u = (1e-5 * half_width / (1.0 + u.abs())).max(BRENT_TOL);
        let (s, w) = brent_max(
            &mut sigma,
            (u - half_width, u + half_width, u),
            rel_u,
            60,
            Some(best.0),
        );
        if s > best.0 {
            best = (s, w);
        }
    }
    if best.0 <= sd * (1.0 + 1e-3) && sd > 0.0 {
        // The feed-through dominates every candidate. σ may still rise just above σ(D) at a
        // finite frequency (a high-pass channel), and H(γ) for γ ≈ σ(D) is nearly singular
        // (R = DᵀD − γ²I), too ill-conditioned to reveal that crossing. So scan σ from well
        // below the slowest pole to well above the fastest (8 points a decade) and polish the
        // best point; the certificate below then runs at a γ clear of σ(D).
        let mags = poles.iter().map(|z| z.norm()).filter(|w| *w > 0.0);
        let lo = mags.clone().fold(f64::INFINITY, f64::min).min(1.0) / 10.0;
        let hi = mags.fold(0.0f64, f64::max).max(1.0) * 1e3;
        let step = 10f64.ln() / 8.0;
        let count = ((hi / lo).ln() / step).ceil() as usize;
        let scan: Vec<(f64, f64)> = (0..=count)
            .map(|i| {
                let w = lo * (step * i as f64).exp();
                (sigma.at(w), w)
            })
            .collect();
        // Polish every local maximum of the scan, not only the highest point: σ can approach
        // σ(D) from above at high frequency while a slightly higher bump sits lower down.
        let mut peaks: Vec<usize> = (0..scan.len())
            .filter(|&k| {
                (k == 0 || scan[k].0 >= scan[k - 1].0)
                    && (k + 1 == scan.len() || scan[k].0 >= scan[k + 1].0)
            })
            .collect();
        peaks.sort_by(|&x, &y| scan[y].0.total_cmp(&scan[x].0));
        peaks.truncate(6);
        for k in peaks {
            let u = scan[k].1.ln();
            let (s, w) = brent_max(
                &mut sigma,
                (u - step, u + step, u),
                BRENT_TOL,
                60,
                Some(scan[k].0),
            );
            if s > best.0 {
                best = (s, w);
            }
        }
    }
    if !best.0.is_finite() {
        return Err(SimError::Numerical("H∞: gain is not finite".into()));
    }
    if best.0 == 0.0 {
        return Ok(HinfNorm {
            norm: 0.0,
            peak_omega_rad_s: Some(0.0),
        });
    }
    let mut ham = Hamiltonian {
        a: ham_a,
        b: ham_b,
        c: ham_c,
        d,
        dims: (n, m, p),
        sd,
        strictly_proper: d.iter().all(|v| *v == 0.0),
        h: vec![0.0; 4 * n * n],
    };
    for _ in 0..60 {
        let gamma = (1.0 + 2.0 * rel_tol) * best.0;
        let Ok(omegas) = ham.crossings(gamma) else {
            // Neither the square-reduced method, nor the full QR of H, nor nalgebra's Schur
            // form could find H(γ)'s eigenvalues: bracket the peak on σ itself.
            return Ok(scan_fallback(&mut sigma, &poles, best, rel_tol, &mut |g| {
                ham.crossings(g)
            }));
        };
        if omegas.is_empty() {
            return Ok(HinfNorm {
                norm: best.0,
                peak_omega_rad_s: Some(best.1),
            });
        }
        let before = best.0;
        best = raise_between_crossings(&mut sigma, &omegas, best);
        if best.0 <= before * (1.0 + rel_tol) {
            return Ok(HinfNorm {
                norm: best.0,
                peak_omega_rad_s: Some(best.1),
            });
        }
    }
    // Still rising after 60 rounds (quadratic convergence makes that a numerical stall):
    // the same last resort.
    Ok(scan_fallback(&mut sigma, &poles, best, rel_tol, &mut |g| {
        ham.crossings(g)
    }))
}

/// The data of H(γ) for every γ of one norm computation, and H's scratch.
struct Hamiltonian<'a> {
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: &'a DMatrix<f64>,
    dims: (usize, usize, usize),
    sd: f64,
    strictly_proper: bool,
    h: Vec<f64>,
}

impl Hamiltonian<'_> {
    /// The frequencies ω > 0 where σ_max(G(jω)) = γ: H(γ)'s imaginary eigenvalues, by the
    /// square-reduced method when it applies and converges, else by the full 2n×2n QR (then
    /// nalgebra's Schur form); an error when none of them converges.
    fn crossings(&mut self, gamma: f64) -> Result<Vec<f64>> {
        let (n, m, p) = self.dims;
        // D = 0 (the usual case): H² straight from the low-rank factors; H itself is built
        // only if the full QR has to step in.
        let squares = if self.strictly_proper {
            crate::numerics::hqr::hamiltonian_squared_eigenvalues_low_rank(
                &self.a,
                &self.b,
                &self.c,
                (n, m, p),
                gamma,
            )
        } else {
            hamiltonian(
                &self.a,
                &self.b,
                &self.c,
                self.d,
                (n, m, p),
                gamma,
                &mut self.h,
            )?;
            let well_conditioned = gamma > self.sd * (1.0 + 1e-3);
            if well_conditioned {
                crate::numerics::hqr::hamiltonian_squared_eigenvalues(&self.h, n)
            } else {
                None
            }
        };
        // The squared spectrum is accurate to ε‖H²‖ absolutely, so an eigenvalue λ of H with
        // |λ|² within 10⁸·ε‖H²‖ (a crossing far below the system's fastest dynamics, e.g. the
        // peak of poles near the origin) is not resolved by it: its sign, and whether it is
        // real at all, are noise. The full QR of H resolves |λ| to ε‖H‖.
        let squares = squares.filter(|(mu, w_norm)| {
            let floor = 1e8 * f64::EPSILON * w_norm;
            mu.iter().all(|z| z.norm() > floor)
        });
        if squares.is_none() && self.strictly_proper {
            hamiltonian(
                &self.a,
                &self.b,
                &self.c,
                self.d,
                (n, m, p),
                gamma,
                &mut self.h,
            )?;
        }
        imaginary_eigen_frequencies(squares, &self.h, n)
    }
}

/// One Bruinsma–Steinbuch step: σ exceeds γ between some consecutive crossings, so probe each
/// interval's midpoint, then polish the best interval by Brent. Returns the new best (σ, ω).
fn raise_between_crossings(sigma: &mut Sigma, omegas: &[f64], mut best: (f64, f64)) -> (f64, f64) {
    let mut best_interval = None;
    for pair in omegas.windows(2) {
        let mid = 0.5 * (pair[0] + pair[1]);
        let s = sigma.at(mid);
        if s > best.0 {
            best = (s, mid);
            best_interval = Some((pair[0], pair[1]));
        }
    }
    let intervals: Vec<(f64, f64)> = match best_interval {
        Some(iv) => vec![iv],
        // Crossings reported but no midpoint beats γ: the crossings of a sharp peak were
        // merged, or are spurious near-double eigenvalues at the peak. Polish every interval
        // (and a window around each lone crossing) before deciding.
        None => {
            let mut v: Vec<(f64, f64)> = omegas.windows(2).map(|w| (w[0], w[1])).collect();
            v.extend(omegas.iter().map(|&w| (w / 1.05, w * 1.05)));
            v
        }
    };
    for (lo, hi) in intervals {
        let mid = 0.5 * (lo + hi);
        let (s, w) = brent_max(sigma, (lo.ln(), hi.ln(), mid.ln()), BRENT_TOL, 80, None);
        if s > best.0 {
            best = (s, w);
        }
    }
    best
}

/// The last resort of [`hinf_norm`], when the Hamiltonian's eigenvalues cannot be computed
/// (or the iteration stalls): σ_max(G(jω)) on a dense log grid (40 points a decade from a
/// hundredth of the slowest pole to a thousand times the fastest, plus a comb of points
/// within a few damping widths of every resonance, so no peak of a lightly damped mode falls
/// between grid points), every local maximum of the grid refined by Brent's method between
/// its neighbours, and the result certified where possible: when H(γ(1 + 2·rel_tol)) can be
/// computed and has no imaginary eigenvalue, the value is the norm to `rel_tol`; when it
/// reports crossings, σ is polished between them (Bruinsma–Steinbuch steps); when it cannot
/// be computed, the refined scan's maximum is returned — a lower bound attained at the
/// reported frequency, exact to the scan's resolution.
fn scan_fallback(
    sigma: &mut Sigma,
    poles: &[Complex64],
    mut best: (f64, f64),
    rel_tol: f64,
    crossings: &mut dyn FnMut(f64) -> Result<Vec<f64>>,
) -> HinfNorm {
    let mags: Vec<f64> = poles
        .iter()
        .map(|z| z.norm())
        .filter(|w| *w > 0.0)
        .collect();
    let lo = mags.iter().copied().fold(1.0, f64::min) / 100.0;
    let hi = mags.iter().copied().fold(1.0, f64::max) * 1e3;
    let per_decade = 40.0;
    let count = ((hi / lo).log10() * per_decade).ceil().max(1.0) as usize;
    let mut grid: Vec<f64> = (0..=count)
        .map(|i| lo * (hi / lo).powf(i as f64 / count as f64))
        .collect();
    for z in poles.iter().filter(|z| z.im > 0.0) {
        for t in [-4.0, -2.0, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0, 2.0, 4.0] {
            let w = z.im + t * z.re.abs();
            if w > 0.0 && w.is_finite() {
                grid.push(w);
            }
        }
        grid.push(z.norm());
    }
    grid.sort_by(f64::total_cmp);
    // Points a rounding apart (a comb point on a grid point) would leave a peak's bracket
    // empty.
    grid.dedup_by(|x, y| (*x - *y).abs() <= 1e-9 * y.abs());
    let vals: Vec<f64> = grid.iter().map(|&w| sigma.at(w)).collect();
    for (&w, &s) in grid.iter().zip(&vals) {
        if s > best.0 {
            best = (s, w);
        }
    }
    let mut peaks: Vec<usize> = (0..vals.len())
        .filter(|&k| {
            (k == 0 || vals[k] >= vals[k - 1]) && (k + 1 == vals.len() || vals[k] >= vals[k + 1])
        })
        .collect();
    peaks.sort_by(|&x, &y| vals[y].total_cmp(&vals[x]));
    peaks.truncate(12);
    for k in peaks {
        let a = grid[k.saturating_sub(1)];
        let b = grid.get(k + 1).copied().unwrap_or(grid[k] * 2.0);
        let (s, w) = brent_max(
            sigma,
            (a.ln(), b.ln(), grid[k].ln()),
            1e-12,
            200,
            Some(vals[k]),
        );
        if s > best.0 {
            best = (s, w);
        }
    }
    for _ in 0..8 {
        match crossings((1.0 + 2.0 * rel_tol) * best.0) {
            Ok(omegas) if !omegas.is_empty() => {
                let before = best.0;
                best = raise_between_crossings(sigma, &omegas, best);
                if best.0 <= before * (1.0 + rel_tol) {
                    break;
                }
            }
            // Certified (no crossing above the value), or not computable (the scan bound).
            _ => break,
        }
    }
    HinfNorm {
        norm: best.0,
        peak_omega_rad_s: Some(best.1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::tf::TransferFunction;

    #[test]
    fn second_order_peak() {
        let (k, c, w2) = (3197.0, 0.4902, 171.2);
        let g = TransferFunction::second_order(k, c, w2).unwrap();
        let h = hinf_norm(&g.to_ss().unwrap(), 1e-10).unwrap();
        let pk = g.peak_gain().unwrap();
        assert!((h.norm - pk.gain).abs() < 1e-9 * pk.gain, "{h:?} vs {pk:?}");
        assert!((h.peak_omega_rad_s.unwrap() - pk.omega_rad_s).abs() < 1e-4 * pk.omega_rad_s);
    }

    /// The last resort alone (as if no eigenvalue solver converged) on a lightly damped
    /// two-mode MIMO system: the bracketing scan finds the certified norm.
    #[test]
    fn scan_fallback_alone_finds_the_norm() {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                -1e-3, 3.0, 0.0, 0.0, -3.0, -1e-3, 0.0, 0.0, 0.0, 0.0, -0.2, 40.0, 0.0, 0.0, -40.0,
                -0.2,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 0.5, 1.0, 0.0, 2.0, 1.0, -1.0]);
        let c = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.3, 1.0, 0.0, 1.0, 2.0, 0.0]);
        let d = DMatrix::from_row_slice(2, 2, &[0.0, 0.1, 0.0, 0.0]);
        let sys = StateSpace::new(a, b, c, d).unwrap();
        let exact = hinf_norm(&sys, 1e-10).unwrap();
        let poles = sys.poles().unwrap();
        let mut sigma = Sigma {
            d: sys.d(),
            modal: None,
            hess: Some(HessForm::new(sys.a(), sys.b(), sys.c())),
            scratch: DMatrix::zeros(2, 2),
        };
        let start = (sigma.at(0.0), 0.0);
        let failing = &mut |_: f64| Err(SimError::Numerical("forced".into()));
        let got = scan_fallback(&mut sigma, &poles, start, 1e-10, failing);
        assert!(
            (got.norm - exact.norm).abs() <= 1e-9 * exact.norm,
            "{got:?} vs {exact:?}"
        );
    }

    #[test]
    fn unstable_is_infinite() {
        let g = TransferFunction::from_coeffs(&[1.0], &[1.0, -1.0]).unwrap();
        assert!(hinf_norm(&g.to_ss().unwrap(), 1e-8)
            .unwrap()
            .norm
            .is_infinite());
    }
}
