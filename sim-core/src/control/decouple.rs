//! Decoupling of the 2×2 plant (thesis section 2.3.2): the simple decoupler of eq 2.10 and
//! its two variants, the ideal (inverse-based) decoupler of eq 2.11, the relative gain array,
//! and the coupling left in G·D at DC and over frequency.
//!
//! G = [[G_XX, G_XY], [G_YX, G_YY]] (rows outputs, columns inputs) and the decoupler sits
//! before the plant (figure 2.3): the controllers' outputs v give the plant inputs u = D·v.

use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::Lti;
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// A static decoupler's form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StaticForm {
    /// Eq 2.10: [[1, −G_XY/G_XX], [−G_YX/G_YY, 1]] at s = 0.
    Simple,
    /// The first variant after eq 2.10: [[1, 1], [−G_YX/G_YY, −G_XX/G_XY]].
    VariantA,
    /// The second variant: [[−G_YY/G_YX, −G_XY/G_XX], [1, 1]].
    VariantB,
    /// Eq 2.11 at s = 0, D = G(0)⁻¹·diag(G_XX(0), G_YY(0)) (the ideal decoupler's DC value).
    Inverse,
}

impl StaticForm {
    /// All forms.
    pub const ALL: [StaticForm; 4] = [
        StaticForm::Simple,
        StaticForm::VariantA,
        StaticForm::VariantB,
        StaticForm::Inverse,
    ];

    /// A short name.
    pub fn label(self) -> &'static str {
        match self {
            StaticForm::Simple => "simple (eq 2.10)",
            StaticForm::VariantA => "variant A",
            StaticForm::VariantB => "variant B",
            StaticForm::Inverse => "inverse-based (eq 2.11 at DC)",
        }
    }
}

fn check_2x2(g: &StateSpace) -> Result<()> {
    if g.outputs() != 2 || g.inputs() != 2 {
        return Err(SimError::Dimension(format!(
            "decoupling needs a 2×2 plant, got {}×{}",
            g.outputs(),
            g.inputs()
        )));
    }
    Ok(())
}

/// The static decoupler of `form` from the plant's DC gains.
pub fn static_decoupler(form: StaticForm, g: &StateSpace) -> Result<[[f64; 2]; 2]> {
    check_2x2(g)?;
    let g0 = g.dc_gain()?;
    let (xx, xy, yx, yy) = (g0[(0, 0)], g0[(0, 1)], g0[(1, 0)], g0[(1, 1)]);
    let div = |a: f64, b: f64, what: &str| -> Result<f64> {
        let v = a / b;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(SimError::Numerical(format!(
                "{what}(0) = 0: this decoupler form is not defined for the plant"
            )))
        }
    };
    Ok(match form {
        StaticForm::Simple => [[1.0, -div(xy, xx, "G_XX")?], [-div(yx, yy, "G_YY")?, 1.0]],
        StaticForm::VariantA => [[1.0, 1.0], [-div(yx, yy, "G_YY")?, -div(xx, xy, "G_XY")?]],
        StaticForm::VariantB => [[-div(yy, yx, "G_YX")?, -div(xy, xx, "G_XX")?], [1.0, 1.0]],
        StaticForm::Inverse => {
            let det = xx * yy - xy * yx;
            if det == 0.0 || !det.is_finite() {
                return Err(SimError::Numerical(
                    "G(0) is singular: no inverse-based decoupler".into(),
                ));
            }
            [
                [yy * xx / det, -xy * yy / det],
                [-yx * xx / det, xx * yy / det],
            ]
        }
    })
}

/// The ideal decoupler of eq 2.11 at a point s: D(s) = G(s)⁻¹·diag(G_XX(s), G_YY(s)), so that
/// G·D = diag(G_XX, G_YY). (As a transfer matrix it is improper in general, which is why the
/// thesis uses a static one.)
pub fn ideal_decoupler_at(g: &StateSpace, s: Complex64) -> Result<DMatrix<Complex64>> {
    check_2x2(g)?;
    let gs = g.eval(s)?;
    let inv = gs.clone().try_inverse().ok_or_else(|| {
        SimError::Numerical("G(s) is singular there (a transmission zero)".into())
    })?;
    Ok(inv * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![gs[(0, 0)], gs[(1, 1)]])))
}

/// The relative gain array Λ = G(0) ∘ (G(0)⁻¹)ᵀ (Bristol): λ₁₁ near 1 means pairing X with X
/// is sound; its rows and columns sum to 1.
pub fn relative_gain_array(g: &StateSpace) -> Result<DMatrix<f64>> {
    let g0 = g.dc_gain()?;
    if !g0.is_square() {
        return Err(SimError::Dimension("the RGA needs a square plant".into()));
    }
    let inv = g0
        .clone()
        .try_inverse()
        .ok_or_else(|| SimError::Numerical("G(0) is singular: no RGA".into()))?;
    Ok(g0.component_mul(&inv.transpose()))
}

/// Coupling left by a decoupler at one frequency: |(GD)_XY|/|(GD)_XX| (the Y command's effect
/// on X relative to X's own) and |(GD)_YX|/|(GD)_YY|.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ResidualCoupling {
    /// Frequency, rad/s.
    pub omega_rad_s: f64,
    /// |(GD)₁₂| / |(GD)₁₁|.
    pub into_x: f64,
    /// |(GD)₂₁| / |(GD)₂₂|.
    pub into_y: f64,
}

/// The residual coupling of G·D on a frequency grid (ω = 0 gives the DC value).
pub fn residual_coupling(
    g: &StateSpace,
    d: &[[f64; 2]; 2],
    omega_rad_s: &[f64],
) -> Result<Vec<ResidualCoupling>> {
    check_2x2(g)?;
    crate::error::ensure_finite("decoupler", d.iter().flatten())?;
    let dm = DMatrix::from_fn(2, 2, |i, j| Complex64::new(d[i][j], 0.0));
    omega_rad_s
        .iter()
        .map(|&w| {
            let gd = g.eval(Complex64::new(0.0, w))? * &dm;
            let ratio = |a: Complex64, b: Complex64| {
                if b.norm() > 0.0 {
                    a.norm() / b.norm()
                } else {
                    f64::INFINITY
                }
            };
            Ok(ResidualCoupling {
                omega_rad_s: w,
                into_x: ratio(gd[(0, 1)], gd[(0, 0)]),
                into_y: ratio(gd[(1, 0)], gd[(1, 1)]),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant() -> StateSpace {
        crate::jig::JigModel::thesis()
            .thesis_loop(
                crate::jig::DecouplerChoice::Printed,
                crate::control::thesis_table_5_6()[0].controller,
            )
            .unwrap()
            .plant_ss()
            .unwrap()
    }

    #[test]
    fn every_static_form_decouples_at_dc() {
        let g = plant();
        for form in StaticForm::ALL {
            let d = static_decoupler(form, &g).unwrap();
            let r = residual_coupling(&g, &d, &[0.0]).unwrap()[0];
            assert!(r.into_x < 1e-12 && r.into_y < 1e-12, "{form:?}: {r:?}");
        }
        // The simple form from the printed plants: D₁₂ = −G_XY(0)/G_XX(0) = −171.2/236.8.
        let d = static_decoupler(StaticForm::Simple, &g).unwrap();
        assert!((d[0][1] + 171.2 / 236.8).abs() < 1e-12);
        assert!(
            (d[1][0] + 1.0).abs() < 1e-12,
            "G_YX and G_YY are printed identical"
        );
    }

    #[test]
    fn the_ideal_decoupler_diagonalises_at_every_frequency() {
        let g = plant();
        for w in [0.0, 3.0, 13.0, 50.0] {
            let s = Complex64::new(0.0, w);
            let gd = g.eval(s).unwrap() * ideal_decoupler_at(&g, s).unwrap();
            let gs = g.eval(s).unwrap();
            assert!(gd[(0, 1)].norm() < 1e-9 * gs[(0, 0)].norm(), "ω = {w}");
            assert!((gd[(0, 0)] - gs[(0, 0)]).norm() < 1e-9 * gs[(0, 0)].norm());
        }
    }

    #[test]
    fn rga_rows_sum_to_one_and_printed_decoupler_leaves_coupling() {
        let g = plant();
        let l = relative_gain_array(&g).unwrap();
        for i in 0..2 {
            assert!((l.row(i).sum() - 1.0).abs() < 1e-12);
            assert!((l.column(i).sum() - 1.0).abs() < 1e-12);
        }
        // The printed eq 5.13 (−0.7002, −1.005) is not the simple decoupler of the printed
        // plants: it leaves a few per cent of coupling at DC.
        let r = residual_coupling(&g, &crate::jig::presets::PRINTED_DECOUPLER, &[0.0]).unwrap()[0];
        assert!(r.into_x > 0.005 && r.into_x < 0.2, "{r:?}");
        assert!(static_decoupler(StaticForm::Simple, &plant().without_channel()).is_err());
    }

    trait Sub {
        fn without_channel(&self) -> StateSpace;
    }
    impl Sub for StateSpace {
        fn without_channel(&self) -> StateSpace {
            // A 2×1 plant: not decouplable.
            StateSpace::new(
                self.a().clone(),
                self.b().columns(0, 1).into_owned(),
                self.c().clone(),
                self.d().columns(0, 1).into_owned(),
            )
            .unwrap()
        }
    }
}
