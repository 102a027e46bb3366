//! Controller structures: the lead-lag of eq 4.4 and the coefficients printed in Table 5.6;
//! [`digital`]: the same controllers discretised for a digital board; [`export`]: as C, Rust
//! and python-control source; [`loop_analysis`]: one axis's loop gain, closed loop, margins,
//! Nyquist points and zeros, and what its disturbance response shows (phase portrait, control
//! forces, spectra).

pub mod closed_loop;
pub mod decouple;
pub mod digital;
pub mod export;
pub mod loop_analysis;
pub mod robust;
pub mod tune;

use crate::error::{ensure_finite, Result, SimError};
use crate::lti::tf::TransferFunction;
use serde::{Deserialize, Serialize};

/// The lead-lag controller C(s) = (s² + α₁s + α₂)/(s² + α₃s + α₄) (eq 4.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LeadLag {
    /// α₁.
    pub a1: f64,
    /// α₂.
    pub a2: f64,
    /// α₃.
    pub a3: f64,
    /// α₄.
    pub a4: f64,
}

impl LeadLag {
    /// The transfer function of eq 4.4.
    pub fn transfer_function(&self) -> Result<TransferFunction> {
        ensure_finite(
            "lead-lag coefficients",
            [self.a1, self.a2, self.a3, self.a4].iter(),
        )?;
        TransferFunction::from_coeffs(&[1.0, self.a1, self.a2], &[1.0, self.a3, self.a4])
    }
}

/// A PID with a filtered derivative, the familiar baseline:
/// C(s) = k_p + k_i/s + k_d·s/(τ_f s + 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pid {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain, per s.
    pub ki: f64,
    /// Derivative gain, s.
    pub kd: f64,
    /// Derivative filter time constant τ_f, s (> 0).
    pub filter_s: f64,
}

impl Pid {
    /// C(s) = [(k_p τ + k_d)s² + (k_p + k_i τ)s + k_i] / (τ s² + s).
    pub fn transfer_function(&self) -> Result<TransferFunction> {
        ensure_finite(
            "PID gains",
            [self.kp, self.ki, self.kd, self.filter_s].iter(),
        )?;
        if self.filter_s <= 0.0 {
            return Err(crate::error::SimError::InvalidArgument(
                "the derivative filter time constant must be positive".into(),
            ));
        }
        let t = self.filter_s;
        TransferFunction::from_coeffs(
            &[self.kp * t + self.kd, self.kp + self.ki * t, self.ki],
            &[t, 1.0, 0.0],
        )
    }
}

/// A cost function of section 4.3, or the instrument's bandwidth (not in the thesis).
///
/// Written in lower case ("iae", the spelling of share links and the CLI); the capitalised
/// names earlier files used are read too.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CostKind {
    /// Integral of squared error (eq 4.9).
    #[serde(alias = "Ise")]
    Ise,
    /// Integral of absolute error (eq 4.10).
    #[serde(alias = "Iae")]
    Iae,
    /// Integral of time-weighted squared error (eq 4.11).
    #[serde(alias = "Itse")]
    Itse,
    /// Integral of time-weighted absolute error (eq 4.12).
    #[serde(alias = "Itae")]
    Itae,
    /// H∞ norm of the closed loop from disturbance to error (eq 4.8).
    #[serde(alias = "Hinf")]
    Hinf,
    /// The accelerometer's bandwidth, maximised: the frequency up to which the reading â/a
    /// of the X axis stays within ±3 dB of the true acceleration, subject to the drivers'
    /// current limit and the aperture under the step disturbance (see
    /// [`crate::analysis::band::true_band_hz`]). Not a thesis cost: the thesis tunes the
    /// loop, this tunes the instrument the loop makes (eqs 1.1–1.2).
    Bandwidth,
}

impl CostKind {
    /// The five costs of section 4.3, in its order (Table 5.6 has a row for each).
    pub const ALL: [CostKind; 5] = [
        CostKind::Ise,
        CostKind::Iae,
        CostKind::Itse,
        CostKind::Itae,
        CostKind::Hinf,
    ];

    /// Every cost a tuner can minimise: section 4.3's and the instrument's bandwidth.
    pub const CHOICES: [CostKind; 6] = [
        CostKind::Ise,
        CostKind::Iae,
        CostKind::Itse,
        CostKind::Itae,
        CostKind::Hinf,
        CostKind::Bandwidth,
    ];

    /// The id links, files and the command line use ("iae").
    pub fn id(self) -> &'static str {
        match self {
            CostKind::Ise => "ise",
            CostKind::Iae => "iae",
            CostKind::Itse => "itse",
            CostKind::Itae => "itae",
            CostKind::Hinf => "hinf",
            CostKind::Bandwidth => "bandwidth",
        }
    }

    /// The name shown ("IAE", "H∞").
    pub fn label(self) -> &'static str {
        match self {
            CostKind::Ise => "ISE",
            CostKind::Iae => "IAE",
            CostKind::Itse => "ITSE",
            CostKind::Itae => "ITAE",
            CostKind::Hinf => "H∞",
            CostKind::Bandwidth => "Bandwidth",
        }
    }

    /// The cost of `id` ([`CostKind::id`]), with a message naming the known ones otherwise.
    pub fn parse(id: &str) -> Result<Self> {
        Self::CHOICES
            .into_iter()
            .find(|c| c.id() == id.trim())
            .ok_or_else(|| {
                SimError::InvalidArgument(format!(
                    "unknown cost “{}” (ise, iae, itse, itae, hinf, bandwidth)",
                    id.trim()
                ))
            })
    }
}

/// One row of Table 5.6: the cost, the printed coefficients and the printed settling time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PrintedController {
    /// The cost it was tuned for.
    pub cost: CostKind,
    /// The coefficients α₁…α₄.
    pub controller: LeadLag,
    /// The printed settling time t_s, s.
    pub settling_time_s: f64,
}

/// Table 5.6 as printed (the table's "IATE" row is the ITAE controller).
pub fn thesis_table_5_6() -> [PrintedController; 5] {
    let row = |cost, a1, a2, a3, a4, ts| PrintedController {
        cost,
        controller: LeadLag { a1, a2, a3, a4 },
        settling_time_s: ts,
    };
    [
        row(CostKind::Ise, -145.0307, 1333.8766, 6.7962, 7.6070, 3.9235),
        row(CostKind::Iae, -534.0980, 952.1692, 16.1885, 5.2866, 1.9604),
        row(CostKind::Itse, -171.5447, 1099.6842, 9.3915, 5.9650, 4.0124),
        row(CostKind::Itae, -235.0936, 620.5162, 17.9969, 3.4022, 3.5826),
        row(CostKind::Hinf, -179.7883, -1389.2, 5.6299, 0.5125, 3.9235),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::Lti;

    #[test]
    fn printed_controllers_are_stable_but_non_minimum_phase() {
        for row in thesis_table_5_6() {
            let c = row.controller.transfer_function().unwrap();
            assert!(c.is_stable().unwrap(), "{:?}", row.cost);
            // α₁ < 0: a right-half-plane zero in every printed controller.
            assert!(
                c.zeros().unwrap().iter().any(|z| z.re > 0.0),
                "{:?}",
                row.cost
            );
        }
    }
}
