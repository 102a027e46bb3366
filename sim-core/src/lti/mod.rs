//! The trait shared by every linear time-invariant system type, and the time domains.

pub mod freq;
pub mod interconnect;
pub mod poly;
pub mod ss;
pub mod tf;
pub mod tfm;

use crate::error::{Result, SimError};
use crate::lti::freq::FreqResponse;
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// Continuous or discrete time, carried in the type of a state-space system so that the two
/// cannot be mixed by accident.
pub trait TimeDomain: Copy + Debug + PartialEq {
    /// The sample time in seconds, `None` for continuous time.
    fn sample_time_s(&self) -> Option<f64>;

    /// Checks that two systems can be interconnected.
    fn check_compatible(&self, other: &Self) -> Result<()> {
        match (self.sample_time_s(), other.sample_time_s()) {
            (Some(a), Some(b)) if (a - b).abs() > 1e-12 * a.abs().max(b.abs()) => Err(
                SimError::TimeDomainMismatch(format!("sample times {a} s and {b} s differ")),
            ),
            _ => Ok(()),
        }
    }

    /// The complex variable (s or z) at which a system is evaluated for angular frequency ω.
    fn point_at(&self, omega_rad_s: f64) -> Complex64 {
        match self.sample_time_s() {
            None => Complex64::new(0.0, omega_rad_s),
            Some(dt) => Complex64::from_polar(1.0, omega_rad_s * dt),
        }
    }

    /// True when a pole lies strictly inside the stability region.
    fn pole_is_stable(&self, p: Complex64) -> bool {
        match self.sample_time_s() {
            None => p.re < 0.0,
            Some(_) => p.norm() < 1.0,
        }
    }
}

/// Continuous time: systems in s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Continuous;

/// Discrete time with a fixed sample time: systems in z.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Discrete {
    /// Sample time, s.
    pub dt_s: f64,
}

impl TimeDomain for Continuous {
    fn sample_time_s(&self) -> Option<f64> {
        None
    }
}

impl TimeDomain for Discrete {
    fn sample_time_s(&self) -> Option<f64> {
        Some(self.dt_s)
    }
}

/// What every LTI system type (transfer function, state space, transfer matrix) offers.
pub trait Lti {
    /// Number of outputs p.
    fn outputs(&self) -> usize;
    /// Number of inputs m.
    fn inputs(&self) -> usize;
    /// Sample time in seconds; `None` for continuous time.
    fn sample_time_s(&self) -> Option<f64>;
    /// Poles, sorted by real then imaginary part.
    fn poles(&self) -> Result<Vec<Complex64>>;
    /// The p×m transfer matrix at a complex point (s for continuous, z for discrete).
    fn eval(&self, point: Complex64) -> Result<DMatrix<Complex64>>;
    /// Steady-state gain (G(0) or G(1)); entries are ±∞ where a pole sits at the origin (or 1).
    fn dc_gain(&self) -> Result<DMatrix<f64>>;

    /// Frequency response on a grid of angular frequencies (rad/s).
    fn freq_response(&self, omega_rad_s: &[f64]) -> Result<FreqResponse> {
        crate::error::ensure_finite("frequency grid", omega_rad_s.iter())?;
        let mats = omega_rad_s
            .iter()
            .map(|&w| {
                let point = match self.sample_time_s() {
                    None => Complex64::new(0.0, w),
                    Some(dt) => Complex64::from_polar(1.0, w * dt),
                };
                self.eval(point)
            })
            .collect::<Result<Vec<_>>>()?;
        FreqResponse::from_matrices(omega_rad_s.to_vec(), &mats)
    }

    /// True when every pole lies strictly inside the stability region.
    fn is_stable(&self) -> Result<bool> {
        let poles = self.poles()?;
        Ok(match self.sample_time_s() {
            None => poles.iter().all(|p| p.re < 0.0),
            Some(_) => poles.iter().all(|p| p.norm() < 1.0),
        })
    }
}
