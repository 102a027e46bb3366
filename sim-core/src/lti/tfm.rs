//! p×m transfer matrices of continuous-time SISO transfer functions (the jig's 2×2 plant of
//! eqs 5.5–5.8 is one).

use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::tf::TransferFunction;
use crate::lti::{Continuous, Lti};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// A p×m matrix of transfer functions; entry (i, j) maps input j to output i.
#[derive(Debug, Clone, PartialEq)]
pub struct TransferMatrix {
    entries: Vec<Vec<TransferFunction>>,
}

impl TransferMatrix {
    /// From rows of entries; all rows must have the same length.
    pub fn new(rows: Vec<Vec<TransferFunction>>) -> Result<Self> {
        let m = rows.first().map(Vec::len).unwrap_or(0);
        if rows.is_empty() || m == 0 || rows.iter().any(|r| r.len() != m) {
            return Err(SimError::Dimension(
                "a transfer matrix needs equal, non-empty rows".into(),
            ));
        }
        Ok(Self { entries: rows })
    }

    /// Entry (output, input).
    pub fn entry(&self, output: usize, input: usize) -> Result<&TransferFunction> {
        self.entries
            .get(output)
            .and_then(|r| r.get(input))
            .ok_or_else(|| SimError::Dimension(format!("no entry ({output},{input})")))
    }

    /// A state-space realisation: each entry realised in controller form and stacked, then
    /// reduced to a minimal realisation (uncontrollable and unobservable modes removed).
    pub fn to_ss(&self) -> Result<StateSpace<Continuous>> {
        let (p, m) = (self.outputs(), self.inputs());
        let parts: Vec<(usize, usize, StateSpace)> = self
            .entries
            .iter()
            .enumerate()
            .flat_map(|(i, row)| row.iter().enumerate().map(move |(j, g)| (i, j, g)))
            .map(|(i, j, g)| g.to_ss().map(|s| (i, j, s)))
            .collect::<Result<_>>()?;
        let n: usize = parts.iter().map(|(_, _, s)| s.nstates()).sum();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, m);
        let mut c = DMatrix::zeros(p, n);
        let mut d = DMatrix::zeros(p, m);
        let mut off = 0;
        for (i, j, s) in &parts {
            let k = s.nstates();
            a.view_mut((off, off), (k, k)).copy_from(s.a());
            b.view_mut((off, *j), (k, 1)).copy_from(s.b());
            c.view_mut((*i, off), (1, k)).copy_from(s.c());
            d[(*i, *j)] = s.d()[(0, 0)];
            off += k;
        }
        StateSpace::new(a, b, c, d)?.minimal_realization(1e-10)
    }
}

impl Lti for TransferMatrix {
    fn outputs(&self) -> usize {
        self.entries.len()
    }
    fn inputs(&self) -> usize {
        self.entries[0].len()
    }
    fn sample_time_s(&self) -> Option<f64> {
        None
    }
    /// Poles of the minimal realisation.
    fn poles(&self) -> Result<Vec<Complex64>> {
        self.to_ss()?.poles()
    }
    fn eval(&self, point: Complex64) -> Result<DMatrix<Complex64>> {
        Ok(DMatrix::from_fn(self.outputs(), self.inputs(), |i, j| {
            self.entries[i][j].eval_at(point)
        }))
    }
    fn dc_gain(&self) -> Result<DMatrix<f64>> {
        let mut g = DMatrix::zeros(self.outputs(), self.inputs());
        for (i, row) in self.entries.iter().enumerate() {
            for (j, e) in row.iter().enumerate() {
                g[(i, j)] = e.dc_gain()?[(0, 0)];
            }
        }
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_plant_realisation_is_minimal() {
        let tf = |c: f64, w2: f64| TransferFunction::second_order(3197.0, c, w2).unwrap();
        // Gyx and Gyy share a denominator: one pole pair is not needed twice.
        let g = TransferMatrix::new(vec![
            vec![tf(0.4902, 171.2), tf(0.4552, 382.4)],
            vec![tf(0.327, 236.8), tf(0.4552, 382.4)],
        ])
        .unwrap();
        let ss = g.to_ss().unwrap();
        assert_eq!(ss.nstates(), 6);
        for w in [0.0, 5.0, 13.1, 19.5] {
            let s = Complex64::new(0.0, w);
            let a = ss.eval(s).unwrap();
            let b = g.eval(s).unwrap();
            assert!((a - &b).norm() < 1e-9 * b.norm(), "ω={w}");
        }
    }
}
