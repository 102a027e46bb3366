//! The Assumed Modes Model (appendix B.3): w(x, t) = Σ φᵢ(x) qᵢ(t) (eq B.80) with admissible
//! functions of a clamped-free beam, by Lagrange's equations (eq B.81):
//! - mass M = ρA∫φφᵀdx + m_t φ(L)φᵀ(L) (eq B.113), plus J_t φ'(L)φ'ᵀ(L) for a tip inertia;
//! - stiffness K = ∫EI φ''φ''ᵀdx (eq B.87), plus, for the hanging string, the geometric
//!   stiffness of gravity ∫T(x)φ'φ'ᵀdx with tension T(x) = g(ρA(L − x) + m_t);
//! - damping viscous B = d∫φφᵀdx (eq B.110) or Rayleigh B = α₁M + α₂K (eq B.107);
//! - generalised forces Qᵢ = φᵢ(L)F for a tip force and −a(ρA∫φᵢ + m_tφᵢ(L)) for a frame
//!   acceleration (eq B.89).
//!
//! Modes: polynomials (x/L)^k, k = 2…n+1 (eq B.102, from k = 2 so they are admissible),
//! orthonormalised by Gram–Schmidt on [0, L]; or the bare cantilever's eigenfunctions
//! (eqs B.105–B.106).

use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::physics::beam::{cantilever_modes, simpson, BeamProperties, CantileverMode};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Which admissible functions to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ModeFamily {
    /// Orthonormalised polynomials (eq B.102).
    Polynomial,
    /// Eigenfunctions of the bare cantilever (eqs B.105–B.106).
    Eigenfunction,
}

/// Damping model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum AsmDamping {
    /// Viscous damping per unit length d, N·s/m² (eq B.110).
    Viscous {
        /// d.
        per_length_n_s_m2: f64,
    },
    /// Rayleigh damping B = α₁M + α₂K (eq B.107).
    Rayleigh {
        /// α₁, 1/s.
        alpha_mass_per_s: f64,
        /// α₂, s.
        alpha_stiffness_s: f64,
    },
}

/// An assumed-modes model of the string.
#[derive(Debug, Clone, PartialEq)]
pub struct AssumedModes {
    /// Beam properties (with its tip body).
    pub props: BeamProperties,
    /// Mode family.
    pub family: ModeFamily,
    /// Number of modes.
    pub modes: usize,
    /// Damping.
    pub damping: AsmDamping,
    /// Gravity, m/s² (0 ignores the hanging string's tension).
    pub gravity_m_s2: f64,
}

impl AsmDamping {
    /// The damping matrix for mass M, stiffness K and Gram matrix G = ∫φᵢφⱼ dx:
    /// d·G (eq B.110) or α₁M + α₂K (eq B.107).
    pub fn matrix(&self, m: &DMatrix<f64>, k: &DMatrix<f64>, gram: &DMatrix<f64>) -> DMatrix<f64> {
        match *self {
            AsmDamping::Viscous { per_length_n_s_m2 } => gram * per_length_n_s_m2,
            AsmDamping::Rayleigh {
                alpha_mass_per_s,
                alpha_stiffness_s,
            } => m * alpha_mass_per_s + k * alpha_stiffness_s,
        }
    }
}

/// The assumed-modes matrices before damping: M (eq B.113), the elastic stiffness (∝ EI,
/// eq B.87) and the geometric stiffness of the hanging string, the Gram matrix, and the
/// input and output vectors.
#[derive(Debug, Clone, PartialEq)]
pub struct AsmParts {
    /// Mass matrix M.
    pub mass: DMatrix<f64>,
    /// Elastic stiffness (proportional to EI).
    pub elastic_stiffness: DMatrix<f64>,
    /// Geometric stiffness from gravity.
    pub geometric_stiffness: DMatrix<f64>,
    /// Gram matrix ∫φᵢφⱼ dx.
    pub gram: DMatrix<f64>,
    /// Generalised force of a unit tip force.
    pub q_force: DVector<f64>,
    /// Generalised force of a unit frame acceleration.
    pub q_accel: DVector<f64>,
    /// Tip displacement per generalised coordinate.
    pub c_tip: DVector<f64>,
}

/// A basis function on ξ = x/L ∈ [0, 1]: value, slope and curvature in ξ.
#[derive(Debug, Clone)]
enum Basis {
    /// Σ cₖ ξᵏ.
    Poly(Vec<f64>),
    /// Cantilever eigenfunction.
    Eigen(CantileverMode),
}

impl Basis {
    fn eval(&self, xi: f64) -> (f64, f64, f64) {
        match self {
            Basis::Poly(c) => {
                let (mut v, mut d1, mut d2) = (0.0, 0.0, 0.0);
                for (k, &ck) in c.iter().enumerate() {
                    let kf = k as f64;
                    v += ck * xi.powi(k as i32);
                    if k >= 1 {
                        d1 += ck * kf * xi.powi(k as i32 - 1);
                    }
                    if k >= 2 {
                        d2 += ck * kf * (kf - 1.0) * xi.powi(k as i32 - 2);
                    }
                }
                (v, d1, d2)
            }
            Basis::Eigen(m) => (m.shape(xi), m.slope(xi), m.curvature(xi)),
        }
    }
}

/// ∫₀¹ of the product of two polynomials given by coefficients.
fn poly_inner(a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            s += x * y / (i + j + 1) as f64;
        }
    }
    s
}

/// Panels of the quadrature over the beam.
const PANELS: usize = 4000;

impl AssumedModes {
    fn basis(&self) -> Result<Vec<Basis>> {
        if self.modes == 0 || self.modes > 40 {
            return Err(SimError::InvalidArgument(format!(
                "modes must be 1..=40, got {}",
                self.modes
            )));
        }
        match self.family {
            ModeFamily::Polynomial => {
                if self.modes > 10 {
                    return Err(SimError::InvalidArgument(
                        "polynomial modes are ill-conditioned beyond 10; use eigenfunctions".into(),
                    ));
                }
                // Modified Gram–Schmidt of ξ², ξ³, … in ∫₀¹ (orthonormal on ξ; B.100 on x up to √L).
                let mut out: Vec<Vec<f64>> = Vec::new();
                for k in 2..self.modes + 2 {
                    let mut v = vec![0.0; self.modes + 2];
                    v[k] = 1.0;
                    for u in &out {
                        let r = poly_inner(u, &v);
                        for (vi, ui) in v.iter_mut().zip(u) {
                            *vi -= r * ui;
                        }
                    }
                    let n = poly_inner(&v, &v).sqrt();
                    out.push(v.into_iter().map(|c| c / n).collect());
                }
                Ok(out.into_iter().map(Basis::Poly).collect())
            }
            ModeFamily::Eigenfunction => {
                let mut bare = self.props;
                bare.tip_mass_kg = 0.0;
                bare.tip_inertia_kg_m2 = 0.0;
                Ok(cantilever_modes(&bare, self.modes)?
                    .into_iter()
                    .map(Basis::Eigen)
                    .collect())
            }
        }
    }

    /// The model's matrices before damping is chosen, with the stiffness split into its
    /// elastic part (∝ EI, eq B.87) and the hanging string's geometric part (gravity), so a
    /// fit that scales EI rebuilds nothing.
    pub fn parts(&self) -> Result<AsmParts> {
        self.props.validate()?;
        if !self.gravity_m_s2.is_finite() {
            return Err(SimError::InvalidArgument("gravity must be finite".into()));
        }
        let basis = self.basis()?;
        let n = basis.len();
        let p = &self.props;
        let l = p.length_m;
        let (rho_a, ei, mt, jt) = (
            p.mass_per_length_kg_m(),
            p.bending_stiffness_n_m2(),
            p.tip_mass_kg,
            p.tip_inertia_kg_m2,
        );
        let mut m = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        let mut kgeo = DMatrix::zeros(n, n);
        let mut gram = DMatrix::zeros(n, n);
        let tip: Vec<(f64, f64, f64)> = basis.iter().map(|b| b.eval(1.0)).collect();
        for i in 0..n {
            for j in i..n {
                let (bi, bj) = (&basis[i], &basis[j]);
                let g = simpson(|x| bi.eval(x).0 * bj.eval(x).0, PANELS) * l;
                let kk = simpson(|x| bi.eval(x).2 * bj.eval(x).2, PANELS) * ei / l.powi(3);
                let geo = if self.gravity_m_s2 != 0.0 {
                    simpson(
                        |x| {
                            self.gravity_m_s2
                                * (rho_a * l * (1.0 - x) + mt)
                                * bi.eval(x).1
                                * bj.eval(x).1
                        },
                        PANELS,
                    ) / l
                } else {
                    0.0
                };
                let mm = rho_a * g + mt * tip[i].0 * tip[j].0 + jt * tip[i].1 * tip[j].1 / (l * l);
                for (a, b) in [(i, j), (j, i)] {
                    m[(a, b)] = mm;
                    k[(a, b)] = kk;
                    kgeo[(a, b)] = geo;
                    gram[(a, b)] = g;
                }
            }
        }
        let q_force = DVector::from_fn(n, |i, _| tip[i].0);
        let q_accel = DVector::from_fn(n, |i, _| {
            let bi = &basis[i];
            -(rho_a * simpson(|x| bi.eval(x).0, PANELS) * l + mt * tip[i].0)
        });
        let c_tip = q_force.clone();
        Ok(AsmParts {
            mass: m,
            elastic_stiffness: k,
            geometric_stiffness: kgeo,
            gram,
            q_force,
            q_accel,
            c_tip,
        })
    }

    /// (M, B, K, q_force, q_accel, c_tip) of M q̈ + B q̇ + K q = q_force F + q_accel a,
    /// y = c_tip q.
    #[allow(clippy::type_complexity)]
    pub fn matrices(
        &self,
    ) -> Result<(
        DMatrix<f64>,
        DMatrix<f64>,
        DMatrix<f64>,
        DVector<f64>,
        DVector<f64>,
        DVector<f64>,
    )> {
        let p = self.parts()?;
        let k = &p.elastic_stiffness + &p.geometric_stiffness;
        let damping = self.damping.matrix(&p.mass, &k, &p.gram);
        Ok((p.mass, damping, k, p.q_force, p.q_accel, p.c_tip))
    }

    /// Generalised forces of a torque τ at the tip: the virtual work τ·δw′(L) gives
    /// Qᵢ = φᵢ′(L) = φᵢ′(ξ = 1)/L per unit torque.
    pub fn tip_torque_input(&self) -> Result<DVector<f64>> {
        let basis = self.basis()?;
        let l = self.props.length_m;
        Ok(DVector::from_fn(basis.len(), |i, _| {
            basis[i].eval(1.0).1 / l
        }))
    }

    /// State space x = [q, q̇], inputs (tip force N, frame acceleration m/s², tip torque
    /// N·m), output tip displacement m (eq B.112).
    pub fn linear_ss(&self) -> Result<StateSpace> {
        let (m, d, k, qf, qa, c_tip) = self.matrices()?;
        let qt = self.tip_torque_input()?;
        super::mechanical_ss(&m, &d, &k, &[qf, qa, qt], &c_tip)
    }

    /// Undamped natural frequencies, Hz, ascending (eigenvalues of M⁻¹K).
    pub fn natural_freqs_hz(&self) -> Result<Vec<f64>> {
        let (m, _, k, _, _, _) = self.matrices()?;
        let m_inv = m
            .try_inverse()
            .ok_or_else(|| SimError::Numerical("singular ASM mass matrix".into()))?;
        let mut f: Vec<f64> = crate::numerics::linalg::eigenvalues(&(m_inv * k))?
            .iter()
            .map(|z| z.re.max(0.0).sqrt() / std::f64::consts::TAU)
            .collect();
        f.sort_by(f64::total_cmp);
        Ok(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(family: ModeFamily, modes: usize, tip: bool) -> AssumedModes {
        let mut props = BeamProperties::thesis_table_5_1();
        if !tip {
            props.tip_mass_kg = 0.0;
        }
        AssumedModes {
            props,
            family,
            modes,
            damping: AsmDamping::Rayleigh {
                alpha_mass_per_s: 0.0,
                alpha_stiffness_s: 0.0,
            },
            gravity_m_s2: 0.0,
        }
    }

    #[test]
    fn eigenfunction_modes_reproduce_euler_bernoulli() {
        let m = model(ModeFamily::Eigenfunction, 5, false);
        let f = m.natural_freqs_hz().unwrap();
        let exact: Vec<f64> = cantilever_modes(&m.props, 5)
            .unwrap()
            .iter()
            .map(|x| x.freq_hz)
            .collect();
        for (a, b) in f.iter().zip(&exact) {
            assert!(((a - b) / b).abs() <= 1e-6, "{a} vs {b}");
        }
    }

    #[test]
    fn tip_mass_frequency_converges_with_modes() {
        let exact = cantilever_modes(&BeamProperties::thesis_table_5_1(), 1).unwrap()[0].freq_hz;
        for family in [ModeFamily::Eigenfunction, ModeFamily::Polynomial] {
            let mut last = f64::INFINITY;
            for n in [1, 2, 4, 6] {
                let f = model(family, n, true).natural_freqs_hz().unwrap()[0];
                let err = (f - exact) / exact;
                // Rayleigh–Ritz bounds from above.
                assert!(
                    err >= -1e-9,
                    "{family:?} N={n}: below the exact value ({err})"
                );
                assert!(err <= last + 1e-12, "{family:?} N={n}: {err} after {last}");
                last = err;
            }
            assert!(last < 1e-4, "{family:?}: still {last}");
        }
    }

    #[test]
    fn static_tip_compliance_of_the_polynomial_model() {
        // ξ² and ξ³ span the exact static deflection under a tip force, so two polynomial modes
        // give 1/k = L³/(3EI) exactly (eq 3.31).
        let m = model(ModeFamily::Polynomial, 2, false);
        let (_, _, k, qf, _, c) = m.matrices().unwrap();
        let q = k.lu().solve(&qf).unwrap();
        let tip = c.dot(&q);
        let want = 1.0 / m.props.static_tip_stiffness_n_m();
        assert!((tip - want).abs() < 1e-9 * want, "{tip} vs {want}");
    }

    #[test]
    fn tip_torque_bends_the_cantilever_as_beam_theory_says() {
        // A tip moment M gives w(L) = ML²/(2EI) (ξ² is the exact static shape), and by
        // Maxwell's reciprocity a tip force F turns the tip by FL²/(2EI).
        let m = model(ModeFamily::Polynomial, 2, false);
        let (_, _, k, qf, _, c) = m.matrices().unwrap();
        let qt = m.tip_torque_input().unwrap();
        let ei = m.props.bending_stiffness_n_m2();
        let l = m.props.length_m;
        let want = l * l / (2.0 * ei);
        let w = c.dot(&k.clone().lu().solve(&qt).unwrap());
        assert!((w - want).abs() < 1e-9 * want, "{w} vs {want}");
        let slope = qt.dot(&k.lu().solve(&qf).unwrap());
        assert!((slope - want).abs() < 1e-9 * want, "{slope} vs {want}");
        let ss = m.linear_ss().unwrap();
        assert_eq!(crate::lti::Lti::inputs(&ss), 3);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mut m = model(ModeFamily::Polynomial, 0, true);
        assert!(m.linear_ss().is_err());
        m.modes = 20;
        assert!(m.linear_ss().is_err());
    }
}
