//! Frequency-response data: complex responses on a grid, Bode magnitude and unwrapped phase,
//! singular values. Data only; drawing is the app's business.

use crate::error::{Result, SimError};
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The frequency response of a p×m system on a grid of angular frequencies.
#[derive(Debug, Clone, PartialEq)]
pub struct FreqResponse {
    /// Angular frequencies of the grid, rad/s.
    pub omega_rad_s: Vec<f64>,
    outputs: usize,
    inputs: usize,
    /// Row-major p×m blocks, one per frequency.
    data: Vec<Complex64>,
}

/// Bode data of one input-output channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bode {
    /// Angular frequencies, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// Magnitude |G(jω)| (absolute ratio).
    pub mag: Vec<f64>,
    /// Magnitude 20·log10|G(jω)|, dB.
    pub mag_db: Vec<f64>,
    /// Phase, degrees, unwrapped along the grid starting from the principal value (-180°, 180°].
    pub phase_deg: Vec<f64>,
}

impl Bode {
    /// Frequencies in Hz.
    pub fn freq_hz(&self) -> Vec<f64> {
        self.omega_rad_s.iter().map(|w| w / (2.0 * PI)).collect()
    }
}

impl FreqResponse {
    /// Builds a response from per-frequency p×m matrices.
    pub fn from_matrices(omega_rad_s: Vec<f64>, mats: &[DMatrix<Complex64>]) -> Result<Self> {
        if omega_rad_s.len() != mats.len() {
            return Err(SimError::Dimension(
                "one matrix per frequency is required".into(),
            ));
        }
        let (p, m) = mats.first().map(|x| x.shape()).unwrap_or((1, 1));
        let mut data = Vec::with_capacity(p * m * mats.len());
        for x in mats {
            if x.shape() != (p, m) {
                return Err(SimError::Dimension("matrices of different shapes".into()));
            }
            for i in 0..p {
                for j in 0..m {
                    data.push(x[(i, j)]);
                }
            }
        }
        Ok(Self {
            omega_rad_s,
            outputs: p,
            inputs: m,
            data,
        })
    }

    /// A response from its row-major p×m blocks, one per frequency, as the fields hold them.
    pub(crate) fn from_blocks(
        omega_rad_s: Vec<f64>,
        (outputs, inputs): (usize, usize),
        data: Vec<Complex64>,
    ) -> Self {
        debug_assert_eq!(data.len(), outputs * inputs * omega_rad_s.len());
        Self {
            omega_rad_s,
            outputs,
            inputs,
            data,
        }
    }

    /// Builds a SISO response from values on the grid.
    pub fn siso(omega_rad_s: Vec<f64>, values: Vec<Complex64>) -> Result<Self> {
        if omega_rad_s.len() != values.len() {
            return Err(SimError::Dimension(
                "one value per frequency is required".into(),
            ));
        }
        Ok(Self {
            omega_rad_s,
            outputs: 1,
            inputs: 1,
            data: values,
        })
    }

    /// Number of outputs p.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Number of inputs m.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.omega_rad_s.len()
    }

    /// True when the grid is empty.
    pub fn is_empty(&self) -> bool {
        self.omega_rad_s.is_empty()
    }

    /// G_ij(jω_k).
    pub fn at(&self, k: usize, output: usize, input: usize) -> Complex64 {
        self.data[k * self.outputs * self.inputs + output * self.inputs + input]
    }

    /// The complex response of one channel over the grid.
    pub fn channel(&self, output: usize, input: usize) -> Result<Vec<Complex64>> {
        if output >= self.outputs || input >= self.inputs {
            return Err(SimError::Dimension(format!(
                "channel ({output},{input}) of a {}x{} response",
                self.outputs, self.inputs
            )));
        }
        Ok((0..self.len()).map(|k| self.at(k, output, input)).collect())
    }

    /// Bode data of one channel, phase unwrapped.
    pub fn bode(&self, output: usize, input: usize) -> Result<Bode> {
        let values = self.channel(output, input)?;
        let mag: Vec<f64> = values.iter().map(|z| z.norm()).collect();
        let mag_db = mag.iter().map(|m| 20.0 * m.log10()).collect();
        let mut phase: Vec<f64> = values.iter().map(|z| z.arg()).collect();
        unwrap_phase_rad(&mut phase);
        Ok(Bode {
            omega_rad_s: self.omega_rad_s.clone(),
            mag,
            mag_db,
            phase_deg: phase.into_iter().map(f64::to_degrees).collect(),
        })
    }

    /// Singular values at each frequency, largest first (σ₁(jω_k) = `sv[k][0]`).
    pub fn singular_values(&self) -> Vec<Vec<f64>> {
        (0..self.len())
            .map(|k| {
                let m = DMatrix::from_fn(self.outputs, self.inputs, |i, j| self.at(k, i, j));
                let mut sv: Vec<f64> = m.singular_values().iter().copied().collect();
                sv.sort_by(|a, b| b.total_cmp(a));
                sv
            })
            .collect()
    }
}

/// Removes 2π jumps from a phase sequence in radians (like numpy.unwrap): each step is brought
/// into (-π, π]. The first value is kept as given.
pub fn unwrap_phase_rad(phase: &mut [f64]) {
    let mut offset = 0.0;
    for k in 1..phase.len() {
        let raw_prev = phase[k - 1] - offset;
        let raw = phase[k];
        let mut d = raw - raw_prev;
        d -= 2.0 * PI * ((d + PI) / (2.0 * PI)).floor();
        if d == -PI {
            d = PI;
        }
        let unwrapped = phase[k - 1] + d;
        offset = unwrapped - raw;
        phase[k] = unwrapped;
    }
}

/// `n` points logarithmically spaced from 10^lo_exp10 to 10^hi_exp10 inclusive.
pub fn logspace(lo_exp10: f64, hi_exp10: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![10f64.powf(lo_exp10)],
        _ => (0..n)
            .map(|k| 10f64.powf(lo_exp10 + (hi_exp10 - lo_exp10) * k as f64 / (n - 1) as f64))
            .collect(),
    }
}

/// `n` points evenly spaced from `a` to `b` inclusive.
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![a],
        _ => (0..n)
            .map(|k| a + (b - a) * k as f64 / (n - 1) as f64)
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwrap_removes_jumps() {
        let mut p = vec![3.0, -3.0, 3.1, -3.1];
        unwrap_phase_rad(&mut p);
        assert!((p[1] - (-3.0 + 2.0 * PI)).abs() < 1e-12);
        assert!((p[2] - 3.1).abs() < 1e-12);
        assert!((p[3] - (-3.1 + 2.0 * PI)).abs() < 1e-12);
    }

    #[test]
    fn logspace_ends() {
        let w = logspace(-1.0, 2.0, 4);
        assert_eq!(w.len(), 4);
        assert!((w[0] - 0.1).abs() < 1e-15 && (w[3] - 100.0).abs() < 1e-12);
    }
}
