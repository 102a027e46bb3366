//! Estimators in argmin's shape — a problem trait, a solver with settings, an observer that
//! sees every iteration and may stop it — for least squares (eq 4.3).
//!
//! Written here rather than taken from crates: argmin's vector backend pulls `getrandom`,
//! which does not build for wasm32-unknown-unknown without a JavaScript backend (a web crate,
//! which sim-core must not depend on), and the `levenberg-marquardt` crate is built on another
//! nalgebra version than this workspace's.

use crate::error::{Result, SimError};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// A least-squares problem: residuals r(θ) (data − model), whose sum of squares is eq 4.3.
pub trait Residuals {
    /// Number of residuals.
    fn len(&self) -> usize;
    /// True when there are none.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Writes r(θ) into `out` (length `len()`); an error for a θ the model cannot use.
    fn residuals(&mut self, theta: &[f64], out: &mut [f64]) -> Result<()>;
}

/// What an observer tells the solver after an iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop now, keeping the best point so far.
    Stop,
}

/// Sees each iteration: its number, the best cost so far and the best point.
pub trait Observer {
    /// Called after every iteration.
    fn observe(&mut self, iteration: usize, cost: f64, theta: &[f64]) -> Flow;
}

/// An observer that does nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Observer for Silent {
    fn observe(&mut self, _: usize, _: f64, _: &[f64]) -> Flow {
        Flow::Continue
    }
}

/// How a solver ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Minimum {
    /// The best parameters.
    pub theta: Vec<f64>,
    /// Sum of squared residuals there (eq 4.3).
    pub ssr: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Residual evaluations.
    pub evaluations: usize,
    /// True when the tolerances were met (false: iteration limit or stopped by the observer).
    pub converged: bool,
}

fn ssr_of(problem: &mut impl Residuals, theta: &[f64], buf: &mut [f64]) -> f64 {
    match problem.residuals(theta, buf) {
        Ok(()) => {
            let s: f64 = buf.iter().map(|r| r * r).sum();
            if s.is_finite() {
                s
            } else {
                f64::INFINITY
            }
        }
        Err(_) => f64::INFINITY,
    }
}

/// Passes iterations on with the cost scaled back to the problem's units.
struct Rescale<'a, O: Observer> {
    inner: &'a mut O,
    norm: f64,
}

impl<O: Observer> Observer for Rescale<'_, O> {
    fn observe(&mut self, iteration: usize, cost: f64, theta: &[f64]) -> Flow {
        self.inner.observe(iteration, cost * self.norm, theta)
    }
}

/// Nelder–Mead with the thesis's coefficients (eq 2.7: reflection ρ = 1, expansion χ = 2,
/// contraction γ = ½, shrink σ = ½) and MATLAB fminsearch's initial simplex and tests: the
/// start point plus one vertex per parameter with that component 5% larger (0.00025 when it
/// is zero); stop when every vertex is within `tol_x` of the best and every cost within
/// `tol_f` of the best. Here the search runs on parameters scaled by the start point's
/// magnitudes and on the cost divided by the data's sum of squares, so both tolerances are
/// relative (fminsearch's are absolute, which ties them to the data's units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NelderMead {
    /// Reflection ρ.
    pub rho: f64,
    /// Expansion χ.
    pub chi: f64,
    /// Contraction γ.
    pub gamma: f64,
    /// Shrink σ.
    pub sigma: f64,
    /// Tolerance on the (scaled) parameters.
    pub tol_x: f64,
    /// Tolerance on the (normalised) cost.
    pub tol_f: f64,
    /// Iteration limit per parameter (fminsearch: 200).
    pub max_iter_per_param: usize,
}

impl Default for NelderMead {
    fn default() -> Self {
        Self {
            rho: 1.0,
            chi: 2.0,
            gamma: 0.5,
            sigma: 0.5,
            tol_x: 1e-4,
            tol_f: 1e-4,
            max_iter_per_param: 200,
        }
    }
}

impl NelderMead {
    /// Minimises the sum of squared residuals from `theta0`; `data_ss` (the data's sum of
    /// squares) normalises the cost.
    pub fn minimize(
        &self,
        problem: &mut impl Residuals,
        theta0: &[f64],
        data_ss: f64,
        observer: &mut impl Observer,
    ) -> Result<Minimum> {
        let norm = if data_ss > 0.0 && data_ss.is_finite() {
            data_ss
        } else {
            1.0
        };
        let mut buf = vec![0.0; problem.len()];
        let mut f = |theta: &[f64]| ssr_of(problem, theta, &mut buf) / norm;
        let mut scaled = Rescale {
            inner: observer,
            norm,
        };
        let mut m = self.minimize_cost(&mut f, theta0, &mut scaled)?;
        m.ssr *= norm;
        Ok(m)
    }

    /// Minimises a scalar cost f(θ) (∞ marks a point the problem cannot use) from `theta0`.
    /// The returned `ssr` field holds the cost.
    pub fn minimize_cost(
        &self,
        f: &mut impl FnMut(&[f64]) -> f64,
        theta0: &[f64],
        observer: &mut impl Observer,
    ) -> Result<Minimum> {
        let mut run = NelderMeadRun::new(*self, theta0, f)?;
        while run.state() == RunState::Running {
            run.iterate(f);
            if observer.observe(run.iterations(), run.best_cost(), &run.best()) == Flow::Stop {
                break;
            }
        }
        run.minimum()
    }
}

/// Where a resumable run stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RunState {
    /// More iterations are possible.
    Running,
    /// The tolerances are met.
    Converged,
    /// The iteration or evaluation limit is reached.
    Exhausted,
}

/// A Nelder–Mead search that advances one iteration at a time, so a caller (a browser tab)
/// can interleave it with other work and cancel it between iterations.
#[derive(Debug, Clone)]
pub struct NelderMeadRun {
    nm: NelderMead,
    scale: Vec<f64>,
    simplex: Vec<(Vec<f64>, f64)>,
    iterations: usize,
    evaluations: usize,
    state: RunState,
}

impl NelderMeadRun {
    /// Builds fminsearch's initial simplex around `theta0` (n + 1 evaluations of `f`).
    pub fn new(nm: NelderMead, theta0: &[f64], f: &mut impl FnMut(&[f64]) -> f64) -> Result<Self> {
        let n = theta0.len();
        if n == 0 || theta0.iter().any(|v| !v.is_finite()) {
            return Err(SimError::InvalidArgument(
                "Nelder–Mead needs a finite start point".into(),
            ));
        }
        let scale: Vec<f64> = theta0
            .iter()
            .map(|v| if *v != 0.0 { v.abs() } else { 1.0 })
            .collect();
        let mut run = Self {
            nm,
            scale,
            simplex: Vec::with_capacity(n + 1),
            iterations: 0,
            evaluations: 0,
            state: RunState::Running,
        };
        let z0: Vec<f64> = theta0.iter().zip(&run.scale).map(|(v, s)| v / s).collect();
        let f0 = run.cost(f, &z0);
        run.simplex.push((z0.clone(), f0));
        for i in 0..n {
            let mut v = z0.clone();
            v[i] = if v[i] != 0.0 { 1.05 * v[i] } else { 0.00025 };
            let fv = run.cost(f, &v);
            run.simplex.push((v, fv));
        }
        run.simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        run.check();
        Ok(run)
    }

    fn cost(&mut self, f: &mut impl FnMut(&[f64]) -> f64, z: &[f64]) -> f64 {
        self.evaluations += 1;
        let theta: Vec<f64> = z.iter().zip(&self.scale).map(|(a, s)| a * s).collect();
        let v = f(&theta);
        if v.is_nan() {
            f64::INFINITY
        } else {
            v
        }
    }

    fn check(&mut self) {
        let n = self.scale.len();
        let limit = self.nm.max_iter_per_param * n;
        let best_f = self.simplex[0].1;
        let spread_f = self
            .simplex
            .iter()
            .map(|v| (v.1 - best_f).abs())
            .fold(0.0, f64::max);
        let spread_x = self
            .simplex
            .iter()
            .flat_map(|v| {
                v.0.iter()
                    .zip(&self.simplex[0].0)
                    .map(|(a, b)| (a - b).abs())
            })
            .fold(0.0, f64::max);
        self.state = if best_f.is_finite() && spread_f <= self.nm.tol_f && spread_x <= self.nm.tol_x
        {
            RunState::Converged
        } else if self.iterations >= limit || self.evaluations >= limit {
            RunState::Exhausted
        } else {
            RunState::Running
        };
    }

    /// One iteration (reflect, expand, contract or shrink); nothing once the run has ended.
    pub fn iterate(&mut self, f: &mut impl FnMut(&[f64]) -> f64) -> RunState {
        if self.state != RunState::Running {
            return self.state;
        }
        let n = self.scale.len();
        let nm = self.nm;
        self.iterations += 1;
        let point = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
            // a + t (b − a)
            a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect()
        };
        let centroid: Vec<f64> = (0..n)
            .map(|j| self.simplex[..n].iter().map(|v| v.0[j]).sum::<f64>() / n as f64)
            .collect();
        let worst = self.simplex[n].0.clone();
        // x_r = x̄ + ρ(x̄ − x_w)
        let xr = point(&centroid, &worst, -nm.rho);
        let fr = self.cost(f, &xr);
        if fr < self.simplex[0].1 {
            let xe = point(&centroid, &worst, -nm.rho * nm.chi);
            let fe = self.cost(f, &xe);
            self.simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < self.simplex[n - 1].1 {
            self.simplex[n] = (xr, fr);
        } else {
            let xc = if fr < self.simplex[n].1 {
                point(&centroid, &worst, -nm.gamma * nm.rho)
            } else {
                point(&centroid, &worst, nm.gamma)
            };
            let fc = self.cost(f, &xc);
            if fc < self.simplex[n].1.min(fr) {
                self.simplex[n] = (xc, fc);
            } else {
                let best = self.simplex[0].0.clone();
                for k in 1..=n {
                    let v = point(&best, &self.simplex[k].0, nm.sigma);
                    let fv = self.cost(f, &v);
                    self.simplex[k] = (v, fv);
                }
            }
        }
        self.simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        self.check();
        self.state
    }

    /// Where the run stands.
    pub fn state(&self) -> RunState {
        self.state
    }

    /// Iterations so far.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Cost evaluations so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The best cost so far.
    pub fn best_cost(&self) -> f64 {
        self.simplex[0].1
    }

    /// The best point so far.
    pub fn best(&self) -> Vec<f64> {
        self.simplex[0]
            .0
            .iter()
            .zip(&self.scale)
            .map(|(a, s)| a * s)
            .collect()
    }

    /// The simplex's vertices (parameters, cost), best first.
    pub fn simplex(&self) -> Vec<(Vec<f64>, f64)> {
        self.simplex
            .iter()
            .map(|(z, c)| (z.iter().zip(&self.scale).map(|(a, s)| a * s).collect(), *c))
            .collect()
    }

    /// The result so far; an error if no vertex has a finite cost.
    pub fn minimum(&self) -> Result<Minimum> {
        let ssr = self.best_cost();
        if !ssr.is_finite() {
            return Err(SimError::Numerical(
                "Nelder–Mead found no parameters the model can simulate".into(),
            ));
        }
        Ok(Minimum {
            theta: self.best(),
            ssr,
            iterations: self.iterations,
            evaluations: self.evaluations,
            converged: self.state == RunState::Converged,
        })
    }
}

/// Levenberg–Marquardt with Marquardt's diagonal scaling: (JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀr, λ
/// divided by 3 after a step that lowers the sum of squares and multiplied by 4 after one
/// that does not; the Jacobian by forward differences. Stops when a step changes the sum of
/// squares by less than `tol_f` relatively, or the parameters by less than `tol_x`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LevenbergMarquardt {
    /// Relative tolerance on the sum of squares.
    pub tol_f: f64,
    /// Relative tolerance on the parameters.
    pub tol_x: f64,
    /// Iteration limit.
    pub max_iter: usize,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        Self {
            tol_f: 1e-12,
            tol_x: 1e-10,
            max_iter: 200,
        }
    }
}

/// The result of a Levenberg–Marquardt fit: the minimum and the Jacobian there.
#[derive(Debug, Clone, PartialEq)]
pub struct LmFit {
    /// The minimum.
    pub minimum: Minimum,
    /// ∂r/∂θ at the minimum (residuals × parameters).
    pub jacobian: DMatrix<f64>,
}

/// Forward-difference Jacobian of the residuals at θ (with r(θ) given).
pub fn jacobian(
    problem: &mut impl Residuals,
    theta: &[f64],
    r0: &[f64],
    evaluations: &mut usize,
) -> Result<DMatrix<f64>> {
    let (m, n) = (problem.len(), theta.len());
    let mut jac = DMatrix::zeros(m, n);
    let mut tp = theta.to_vec();
    let mut r = vec![0.0; m];
    for j in 0..n {
        let h = f64::EPSILON.sqrt() * theta[j].abs().max(1e-8);
        tp[j] = theta[j] + h;
        let h = tp[j] - theta[j];
        problem.residuals(&tp, &mut r)?;
        *evaluations += 1;
        for i in 0..m {
            jac[(i, j)] = (r[i] - r0[i]) / h;
        }
        tp[j] = theta[j];
    }
    Ok(jac)
}

impl LevenbergMarquardt {
    /// Minimises the sum of squared residuals from `theta0`.
    pub fn fit(
        &self,
        problem: &mut impl Residuals,
        theta0: &[f64],
        observer: &mut impl Observer,
    ) -> Result<LmFit> {
        let n = theta0.len();
        let m = problem.len();
        if n == 0 || m < n || theta0.iter().any(|v| !v.is_finite()) {
            return Err(SimError::InvalidArgument(format!(
                "a fit of {n} parameters needs a finite start and at least {n} residuals (got {m})"
            )));
        }
        let mut theta = theta0.to_vec();
        let mut r = vec![0.0; m];
        let mut evals = 1;
        problem.residuals(&theta, &mut r)?;
        let mut ssr: f64 = r.iter().map(|v| v * v).sum();
        if !ssr.is_finite() {
            return Err(SimError::Numerical(
                "the model cannot simulate the start point".into(),
            ));
        }
        let mut lambda = 1e-3;
        let mut trial = vec![0.0; m];
        let mut iterations = 0;
        let mut converged = false;
        let mut jac = jacobian(problem, &theta, &r, &mut evals)?;
        while iterations < self.max_iter {
            iterations += 1;
            let jtj = jac.transpose() * &jac;
            let jtr = jac.transpose() * DVector::from_column_slice(&r);
            if jtr.amax() == 0.0 {
                converged = true;
                break;
            }
            let mut accepted = false;
            for _ in 0..30 {
                let mut a = jtj.clone();
                for k in 0..n {
                    a[(k, k)] += lambda * jtj[(k, k)].max(1e-300);
                }
                let Some(chol) = a.cholesky() else {
                    lambda *= 4.0;
                    continue;
                };
                let delta = chol.solve(&(-&jtr));
                let cand: Vec<f64> = theta.iter().zip(delta.iter()).map(|(t, d)| t + d).collect();
                let cand_ssr = ssr_of(problem, &cand, &mut trial);
                evals += 1;
                if cand_ssr < ssr {
                    let rel_f = (ssr - cand_ssr) / ssr.max(f64::MIN_POSITIVE);
                    let rel_x = delta
                        .iter()
                        .zip(&theta)
                        .map(|(d, t)| d.abs() / t.abs().max(1e-12))
                        .fold(0.0, f64::max);
                    theta = cand;
                    ssr = cand_ssr;
                    std::mem::swap(&mut r, &mut trial);
                    lambda = (lambda / 3.0).max(1e-12);
                    accepted = true;
                    if rel_f <= self.tol_f || rel_x <= self.tol_x {
                        converged = true;
                    }
                    break;
                }
                lambda *= 4.0;
                if lambda > 1e16 {
                    break;
                }
            }
            if !accepted {
                // No step lowers the sum of squares: a (local) minimum to working precision.
                converged = true;
            }
            if observer.observe(iterations, ssr, &theta) == Flow::Stop {
                break;
            }
            if converged {
                break;
            }
            jac = jacobian(problem, &theta, &r, &mut evals)?;
        }
        let jac = jacobian(problem, &theta, &r, &mut evals)?;
        Ok(LmFit {
            minimum: Minimum {
                theta,
                ssr,
                iterations,
                evaluations: evals,
                converged,
            },
            jacobian: jac,
        })
    }
}

/// One estimated parameter with its standard error and 95% confidence interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamEstimate {
    /// Name (with its unit).
    pub name: String,
    /// The estimate.
    pub value: f64,
    /// Standard error from the Jacobian, `None` when the problem is singular there.
    pub std_err: Option<f64>,
    /// 95% confidence interval (Student's t with N − p degrees of freedom).
    pub ci95: Option<(f64, f64)>,
}

/// The parameters' covariance s²(JᵀJ)⁻¹ (s² = SSR/(N − p)), row-major p×p; `None` when
/// JᵀJ is singular, there are no degrees of freedom left or a value is not finite.
pub fn covariance(jac: &DMatrix<f64>, ssr: f64) -> Option<Vec<f64>> {
    let (m, n) = jac.shape();
    let dof = m.checked_sub(n).filter(|d| *d > 0)?;
    let inv = (jac.transpose() * jac).try_inverse()?;
    let s2 = ssr / dof as f64;
    let out: Vec<f64> = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| s2 * inv[(i, j)])
        .collect();
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// Standard errors and 95% intervals from the Jacobian at the minimum:
/// cov = s²(JᵀJ)⁻¹ with s² = SSR/(N − p).
pub fn confidence(
    names: &[&str],
    theta: &[f64],
    jac: &DMatrix<f64>,
    ssr: f64,
) -> Vec<ParamEstimate> {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let (m, n) = jac.shape();
    let dof = m.saturating_sub(n);
    let inv = (jac.transpose() * jac).try_inverse();
    let t = (dof > 0)
        .then(|| StudentsT::new(0.0, 1.0, dof as f64).ok())
        .flatten()
        .map(|d| d.inverse_cdf(0.975));
    names
        .iter()
        .zip(theta)
        .enumerate()
        .map(|(k, (name, &value))| {
            let se = match (&inv, dof) {
                (Some(inv), d) if d > 0 => {
                    let v = ssr / d as f64 * inv[(k, k)];
                    (v.is_finite() && v >= 0.0).then(|| v.sqrt())
                }
                _ => None,
            };
            let ci95 = match (se, t) {
                (Some(se), Some(t)) => Some((value - t * se, value + t * se)),
                _ => None,
            };
            ParamEstimate {
                name: name.to_string(),
                value,
                std_err: se,
                ci95,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = a e^{−b t} + c on a grid.
    struct Exp {
        t: Vec<f64>,
        y: Vec<f64>,
    }

    impl Residuals for Exp {
        fn len(&self) -> usize {
            self.t.len()
        }
        fn residuals(&mut self, p: &[f64], out: &mut [f64]) -> Result<()> {
            for ((o, t), y) in out.iter_mut().zip(&self.t).zip(&self.y) {
                *o = y - (p[0] * (-p[1] * t).exp() + p[2]);
            }
            Ok(())
        }
    }

    fn problem() -> Exp {
        let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.05).collect();
        let y = t.iter().map(|t| 2.0 * (-0.7 * t).exp() + 0.3).collect();
        Exp { t, y }
    }

    #[test]
    fn both_solvers_recover_an_exponential() {
        let mut p = problem();
        let lm = LevenbergMarquardt::default()
            .fit(&mut p, &[1.0, 1.0, 0.0], &mut Silent)
            .unwrap();
        for (got, want) in lm.minimum.theta.iter().zip([2.0, 0.7, 0.3]) {
            assert!((got - want).abs() < 1e-8, "{:?}", lm.minimum);
        }
        let ss: f64 = p.y.iter().map(|v| v * v).sum();
        let nm = NelderMead {
            tol_x: 1e-10,
            tol_f: 1e-14,
            max_iter_per_param: 2000,
            ..NelderMead::default()
        }
        .minimize(&mut p, &[1.5, 1.0, 0.2], ss, &mut Silent)
        .unwrap();
        assert!(nm.converged);
        for (got, want) in nm.theta.iter().zip([2.0, 0.7, 0.3]) {
            assert!((got - want).abs() < 1e-5, "{nm:?}");
        }
    }

    #[test]
    fn observer_can_stop_and_bad_starts_are_errors() {
        struct StopAt(usize);
        impl Observer for StopAt {
            fn observe(&mut self, i: usize, _: f64, _: &[f64]) -> Flow {
                if i >= self.0 {
                    Flow::Stop
                } else {
                    Flow::Continue
                }
            }
        }
        let mut p = problem();
        let m = NelderMead::default()
            .minimize(&mut p, &[1.0, 1.0, 0.0], 1.0, &mut StopAt(3))
            .unwrap();
        assert_eq!(m.iterations, 3);
        assert!(!m.converged);
        assert!(LevenbergMarquardt::default()
            .fit(&mut p, &[f64::NAN, 1.0, 0.0], &mut Silent)
            .is_err());
    }

    #[test]
    fn intervals_shrink_with_noise_and_cover_the_truth() {
        let mut p = problem();
        let mut noise = crate::physics::sensor::NoiseSource::new(7);
        for y in &mut p.y {
            *y += 0.01 * noise.normal();
        }
        let fit = LevenbergMarquardt::default()
            .fit(&mut p, &[1.0, 1.0, 0.0], &mut Silent)
            .unwrap();
        let est = confidence(
            &["a", "b", "c"],
            &fit.minimum.theta,
            &fit.jacobian,
            fit.minimum.ssr,
        );
        for (e, want) in est.iter().zip([2.0, 0.7, 0.3]) {
            let (lo, hi) = e.ci95.unwrap();
            assert!(lo < want && want < hi, "{e:?}");
            assert!(e.std_err.unwrap() < 0.05, "{e:?}");
        }
    }
}
