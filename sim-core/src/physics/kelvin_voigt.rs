//! The Kelvin–Voigt damped Euler–Bernoulli beam as an irrational transfer function (section 3.2):
//! EI w'''' + C_d I ẇ'''' + ρA ẅ = 0 (eq 3.17), clamped at x = 0, a torque τ at the free end.
//!
//! With β⁴ = −ρA s²/(EI + s C_d I) (eq 3.21) the transfer function is (eq 3.23)
//! G(s) = sinh βL sin βL / (β²[EI + s C_d I][cosh βL cos βL + 1]),
//! a function of β⁴ alone (so of s, whichever fourth root is taken). Its poles solve
//! 1 + cosh βL cos βL = 0, i.e. βₖL = λₖ, giving ρA s² + C_d I βₖ⁴ s + EI βₖ⁴ = 0 (eq 3.22),
//! and it is expanded in partial fractions Σ Resₖ/(s − sₖ) (eq 3.24).

use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::physics::beam::{cantilever_roots, BeamProperties};
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// The Kelvin–Voigt beam of `props` (tip mass not included, as in eq 3.23) with damping
/// coefficient C_d (Pa·s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KelvinVoigtBeam {
    /// Beam properties (the tip mass and inertia are not used by eq 3.23).
    pub props: BeamProperties,
    /// Kelvin–Voigt damping coefficient C_d, Pa·s.
    pub damping_pa_s: f64,
}

/// One pole pair of the expansion with its residues.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KvMode {
    /// Root λₖ = βₖL.
    pub lambda: f64,
    /// The two poles sₖ, s₋ₖ (eq 3.22).
    pub poles: [Complex64; 2],
    /// Their residues.
    pub residues: [Complex64; 2],
}

impl KelvinVoigtBeam {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        self.props.validate()?;
        if !(self.damping_pa_s.is_finite() && self.damping_pa_s >= 0.0) {
            return Err(SimError::InvalidArgument(
                "Kelvin–Voigt damping must be ≥ 0".into(),
            ));
        }
        Ok(())
    }

    fn ei(&self) -> f64 {
        self.props.bending_stiffness_n_m2()
    }

    fn cdi(&self) -> f64 {
        self.damping_pa_s * self.props.second_moment_m4()
    }

    /// β⁴(s) = −ρA s²/(EI + s C_d I).
    fn beta4(&self, s: Complex64) -> Complex64 {
        -self.props.mass_per_length_kg_m() * s * s / (self.ei() + s * self.cdi())
    }

    /// G(s) of eq 3.23, evaluated without overflow: with x = βL on the principal branch
    /// (Re x ≥ 0), sinh x sin x/(cosh x cos x + 1) = tanh x sin x/(cos x + sech x).
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let b4 = self.beta4(s);
        let l = self.props.length_m;
        if b4.norm() == 0.0 {
            // s → 0: G → L²/(2EI) (a static tip torque bends the tip by τL²/(2EI)).
            return Complex64::new(l * l / (2.0 * self.ei()), 0.0);
        }
        let beta = b4.powf(0.25);
        let x = beta * l;
        let ratio = x.tanh() * x.sin() / (x.cos() + 1.0 / x.cosh());
        ratio / (beta * beta * (self.ei() + s * self.cdi()))
    }

    /// The first `count` pole pairs with residues (eq 3.22; residues by the derivative of the
    /// denominator, as L'Hôpital's rule gives).
    pub fn modes(&self, count: usize) -> Result<Vec<KvMode>> {
        self.validate()?;
        let (rho_a, ei, cdi, l) = (
            self.props.mass_per_length_kg_m(),
            self.ei(),
            self.cdi(),
            self.props.length_m,
        );
        cantilever_roots(count)?
            .into_iter()
            .map(|lambda| {
                let b4 = (lambda / l).powi(4);
                // ρA s² + C_d I β⁴ s + EI β⁴ = 0.
                let (a, b, c) = (rho_a, cdi * b4, ei * b4);
                let disc = Complex64::new(b * b - 4.0 * a * c, 0.0).sqrt();
                let poles = [(-b + disc) / (2.0 * a), (-b - disc) / (2.0 * a)];
                let residues = [
                    self.residue(poles[0], lambda),
                    self.residue(poles[1], lambda),
                ];
                Ok(KvMode {
                    lambda,
                    poles,
                    residues,
                })
            })
            .collect()
    }

    /// Res at a simple pole sₖ where βₖL = λₖ: N(sₖ)/D'(sₖ), D = β²(EI + sC_dI)(cosh βL cos βL + 1).
    fn residue(&self, sk: Complex64, lambda: f64) -> Complex64 {
        let l = self.props.length_m;
        let beta = Complex64::new(lambda / l, 0.0);
        let x = beta * l;
        let num = x.sinh() * x.sin();
        let (ei, cdi, rho_a) = (self.ei(), self.cdi(), self.props.mass_per_length_kg_m());
        let e = ei + sk * cdi;
        // dβ⁴/ds = −ρA[2s(EI + sC_dI) − s²C_dI]/(EI + sC_dI)², dβ/ds = (dβ⁴/ds)/(4β³).
        let db4 = -rho_a * (2.0 * sk * e - sk * sk * cdi) / (e * e);
        let dbeta = db4 / (4.0 * beta * beta * beta);
        // Only the bracket vanishes at the pole: D' = β²·e·d/ds[cosh βL cos βL].
        let dbracket = l * (x.sinh() * x.cos() - x.cosh() * x.sin()) * dbeta;
        num / (beta * beta * e * dbracket)
    }

    /// The truncated expansion of eq 3.24 with `count` pole pairs as a state-space model
    /// (real 2×2 blocks per pair), input tip torque (N·m), output tip displacement (m).
    pub fn truncated_ss(&self, count: usize) -> Result<StateSpace> {
        let modes = self.modes(count)?;
        let n = 2 * modes.len();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        for (k, m) in modes.iter().enumerate() {
            // r₁/(s − p₁) + r₂/(s − p₂) = (α s + β)/(s² − (p₁+p₂)s + p₁p₂), realised in
            // controller form; α = r₁ + r₂, β = −(r₁p₂ + r₂p₁) (real for conjugate or real pairs).
            let [p1, p2] = m.poles;
            let [r1, r2] = m.residues;
            let (sum, prod) = ((p1 + p2).re, (p1 * p2).re);
            let alpha = (r1 + r2).re;
            let beta = (-(r1 * p2 + r2 * p1)).re;
            let i = 2 * k;
            a[(i, i)] = sum;
            a[(i, i + 1)] = -prod;
            a[(i + 1, i)] = 1.0;
            b[(i, 0)] = 1.0;
            c[(0, i)] = alpha;
            c[(0, i + 1)] = beta;
        }
        StateSpace::new(a, b, c, DMatrix::zeros(1, 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::Lti;

    fn beam() -> KelvinVoigtBeam {
        KelvinVoigtBeam {
            props: BeamProperties::thesis_table_5_1(),
            damping_pa_s: 2e6,
        }
    }

    #[test]
    fn static_gain_is_the_tip_torque_compliance() {
        let kv = beam();
        let g0 = kv.eval(Complex64::new(1e-9, 0.0));
        let want = kv.props.length_m.powi(2) / (2.0 * kv.props.bending_stiffness_n_m2());
        assert!((g0.re - want).abs() < 1e-6 * want, "{g0} vs {want}");
    }

    #[test]
    fn poles_are_where_the_function_blows_up() {
        let kv = beam();
        for m in kv.modes(3).unwrap() {
            for p in m.poles {
                let near = kv.eval(p + Complex64::new(1e-6 * p.norm(), 0.0)).norm();
                let far = kv.eval(p + Complex64::new(0.0, 0.05 * p.norm())).norm();
                assert!(near > 100.0 * far, "pole {p}: {near} vs {far}");
                assert!(p.re < 0.0);
            }
        }
    }

    #[test]
    fn residues_match_the_limit() {
        let kv = beam();
        let m = kv.modes(2).unwrap()[1];
        for (p, r) in m.poles.iter().zip(m.residues) {
            let h = Complex64::new(0.0, 1e-7 * p.norm());
            let lim = kv.eval(p + h) * h;
            assert!((lim - r).norm() < 1e-4 * r.norm(), "{lim} vs {r}");
        }
    }

    #[test]
    fn truncation_converges_to_the_irrational_function() {
        let kv = beam();
        let mut last = f64::INFINITY;
        for w in [3.0, 50.0, 400.0] {
            let s = Complex64::new(0.0, w);
            let exact = kv.eval(s);
            last = f64::INFINITY;
            for n in [1, 2, 4, 8, 16, 32] {
                let g = kv.truncated_ss(n).unwrap().eval(s).unwrap()[(0, 0)];
                let err = (g - exact).norm() / exact.norm();
                assert!(err <= last * 1.0001, "ω={w} N={n}: {err} after {last}");
                last = err;
            }
            assert!(last < 2e-3, "ω={w}: 32 pairs still {last} off");
        }
        assert!(last.is_finite());
    }
}
