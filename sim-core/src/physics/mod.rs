//! The jig's physics, from first principles (thesis chapter 3 and appendices B and C).

pub mod asm;
pub mod beam;
pub mod electromagnet;
pub mod kelvin_voigt;
pub mod nlink;
pub mod sensor;

use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::Lti;
use nalgebra::{DMatrix, DVector};

/// The state space of a linear mechanical model M q̈ + B q̇ + K q = Σⱼ bⱼ uⱼ, y = cᵀq
/// (eqs 3.2–3.4, B.111–B.112): x = [q, q̇], A = [[0, I], [−M⁻¹K, −M⁻¹B]], B = [0; M⁻¹[b…]],
/// C = [cᵀ 0], D = 0.
pub fn mechanical_ss(
    m: &DMatrix<f64>,
    damping: &DMatrix<f64>,
    k: &DMatrix<f64>,
    inputs: &[DVector<f64>],
    output: &DVector<f64>,
) -> Result<StateSpace> {
    let n = m.nrows();
    let m_inv = m
        .clone()
        .try_inverse()
        .ok_or_else(|| SimError::Numerical("singular mass matrix".into()))?;
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n))
        .copy_from(&DMatrix::identity(n, n));
    a.view_mut((n, 0), (n, n)).copy_from(&(-(&m_inv * k)));
    a.view_mut((n, n), (n, n)).copy_from(&(-(&m_inv * damping)));
    let mut b = DMatrix::zeros(2 * n, inputs.len());
    for (j, bj) in inputs.iter().enumerate() {
        b.view_mut((n, j), (n, 1)).copy_from(&(&m_inv * bj));
    }
    let mut c = DMatrix::zeros(1, 2 * n);
    c.view_mut((0, 0), (1, n)).copy_from(&output.transpose());
    StateSpace::new(a, b, c, DMatrix::zeros(1, inputs.len()))
}

/// The lowest natural frequency of a linear model, |p|min/2π over its poles, Hz.
pub fn first_frequency_hz(sys: &StateSpace) -> Result<f64> {
    Ok(sys
        .poles()?
        .iter()
        .map(|z| z.norm())
        .fold(f64::INFINITY, f64::min)
        / std::f64::consts::TAU)
}
