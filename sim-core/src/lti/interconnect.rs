//! Block diagrams by name: add blocks whose inputs and outputs are named signals, sums and
//! gains, external inputs, and chosen outputs; `build` returns one state-space system.
//!
//! A block input is driven by the signal of the same name: an external input or some block's
//! output. Summing junctions are static blocks (`sum`). This is how the closed loop of thesis
//! figure 5.7 (controllers → decoupler → electromagnets → plant, disturbances at the plant
//! input, sensor in the feedback path) is assembled without writing matrices by hand.
//!
//! Algebra: with all blocks stacked block-diagonally (A, B, C, D), block inputs u = K y + E w
//! (y block outputs, w external inputs) and outputs z = S_y y + S_w w:
//! y = (I − D K)⁻¹ (C x + D E w), ẋ = A x + B K y + B E w.

use crate::error::{Result, SimError};
use crate::lti::ss::{block_diag, StateSpace};
use crate::lti::{Lti, TimeDomain};
use nalgebra::DMatrix;
use std::collections::HashMap;

#[derive(Debug, Clone)]
struct Block<T: TimeDomain> {
    name: String,
    sys: StateSpace<T>,
    inputs: Vec<String>,
    outputs: Vec<String>,
}

/// A block diagram under construction.
#[derive(Debug, Clone)]
pub struct Interconnect<T: TimeDomain> {
    domain: T,
    blocks: Vec<Block<T>>,
    external_inputs: Vec<String>,
}

fn check_name(n: &str) -> Result<()> {
    if n.trim().is_empty() {
        return Err(SimError::InvalidArgument(
            "signal and block names must not be empty".into(),
        ));
    }
    Ok(())
}

impl<T: TimeDomain> Interconnect<T> {
    /// An empty diagram in the given time domain.
    pub fn new(domain: T) -> Self {
        Self {
            domain,
            blocks: Vec::new(),
            external_inputs: Vec::new(),
        }
    }

    /// Adds a block; `inputs[i]` names the signal driving its input i, `outputs[j]` names the
    /// signal its output j produces.
    pub fn block(
        &mut self,
        name: &str,
        sys: StateSpace<T>,
        inputs: &[&str],
        outputs: &[&str],
    ) -> Result<&mut Self> {
        check_name(name)?;
        self.domain.check_compatible(&sys.domain())?;
        if inputs.len() != sys.inputs() || outputs.len() != sys.outputs() {
            return Err(SimError::Dimension(format!(
                "block {name}: {} input and {} output names for a {}x{} system",
                inputs.len(),
                outputs.len(),
                sys.outputs(),
                sys.inputs()
            )));
        }
        if self.blocks.iter().any(|b| b.name == name) {
            return Err(SimError::InvalidArgument(format!(
                "two blocks named {name}"
            )));
        }
        for o in outputs {
            check_name(o)?;
            if self.produces(o) {
                return Err(SimError::InvalidArgument(format!(
                    "signal {o} is produced twice (block {name})"
                )));
            }
        }
        for i in inputs {
            check_name(i)?;
        }
        self.blocks.push(Block {
            name: name.to_string(),
            sys,
            inputs: inputs.iter().map(|s| s.to_string()).collect(),
            outputs: outputs.iter().map(|s| s.to_string()).collect(),
        });
        Ok(self)
    }

    /// Adds a summing junction `out = Σ kᵢ·signalᵢ` (e.g. `e = r − y` is
    /// `sum("e", &[("r", 1.0), ("y", -1.0)])`).
    pub fn sum(&mut self, out: &str, terms: &[(&str, f64)]) -> Result<&mut Self> {
        let d = DMatrix::from_fn(1, terms.len(), |_, j| terms[j].1);
        let names: Vec<&str> = terms.iter().map(|t| t.0).collect();
        let sys = StateSpace::gain(d, self.domain)?;
        self.block(&format!("sum:{out}"), sys, &names, &[out])
    }

    /// Adds a static gain matrix block.
    pub fn gain(
        &mut self,
        name: &str,
        k: DMatrix<f64>,
        inputs: &[&str],
        outputs: &[&str],
    ) -> Result<&mut Self> {
        let sys = StateSpace::gain(k, self.domain)?;
        self.block(name, sys, inputs, outputs)
    }

    /// Declares an external input signal.
    pub fn input(&mut self, name: &str) -> Result<&mut Self> {
        check_name(name)?;
        if self.produces(name) {
            return Err(SimError::InvalidArgument(format!(
                "signal {name} is produced twice"
            )));
        }
        self.external_inputs.push(name.to_string());
        Ok(self)
    }

    fn produces(&self, signal: &str) -> bool {
        self.external_inputs.iter().any(|s| s == signal)
            || self
                .blocks
                .iter()
                .any(|b| b.outputs.iter().any(|o| o == signal))
    }

    /// Builds the system from the external inputs (in declaration order) to `outputs`.
    pub fn build(&self, outputs: &[&str]) -> Result<StateSpace<T>> {
        // Index the signals.
        let mut y_index: HashMap<&str, usize> = HashMap::new();
        let mut ny = 0;
        for b in &self.blocks {
            for o in &b.outputs {
                y_index.insert(o.as_str(), ny);
                ny += 1;
            }
        }
        let w_index: HashMap<&str, usize> = self
            .external_inputs
            .iter()
            .enumerate()
            .map(|(i, s)| (s.as_str(), i))
            .collect();
        let nw = self.external_inputs.len();
        let nu: usize = self.blocks.iter().map(|b| b.inputs.len()).sum();
        let nx: usize = self.blocks.iter().map(|b| b.sys.nstates()).sum();

        let mut a = DMatrix::zeros(0, 0);
        let mut bm = DMatrix::zeros(0, 0);
        let mut c = DMatrix::zeros(0, 0);
        let mut d = DMatrix::zeros(0, 0);
        for blk in &self.blocks {
            a = block_diag(&a, blk.sys.a());
            bm = block_diag(&bm, blk.sys.b());
            c = block_diag(&c, blk.sys.c());
            d = block_diag(&d, blk.sys.d());
        }
        let mut k = DMatrix::<f64>::zeros(nu, ny);
        let mut e = DMatrix::<f64>::zeros(nu, nw);
        let mut row = 0;
        for blk in &self.blocks {
            for sig in &blk.inputs {
                if let Some(&j) = y_index.get(sig.as_str()) {
                    k[(row, j)] = 1.0;
                } else if let Some(&i) = w_index.get(sig.as_str()) {
                    e[(row, i)] = 1.0;
                } else {
                    return Err(SimError::InvalidArgument(format!(
                        "block {} reads signal {sig}, which nothing produces",
                        blk.name
                    )));
                }
                row += 1;
            }
        }
        let nz = outputs.len();
        let mut sy = DMatrix::<f64>::zeros(nz, ny);
        let mut sw = DMatrix::<f64>::zeros(nz, nw);
        for (r, o) in outputs.iter().enumerate() {
            if let Some(&j) = y_index.get(o) {
                sy[(r, j)] = 1.0;
            } else if let Some(&i) = w_index.get(o) {
                sw[(r, i)] = 1.0;
            } else {
                return Err(SimError::InvalidArgument(format!("no signal named {o}")));
            }
        }
        let m = DMatrix::<f64>::identity(ny, ny) - &d * &k;
        let m_inv = m.try_inverse().ok_or_else(|| {
            SimError::Numerical("the diagram has an algebraic loop with no solution".into())
        })?;
        // y = Y_x x + Y_w w
        let y_x = &m_inv * &c;
        let y_w = &m_inv * &d * &e;
        let a_cl = &a + &bm * &k * &y_x;
        let b_cl = &bm * &k * &y_w + &bm * &e;
        let c_cl = &sy * &y_x;
        let d_cl = &sy * &y_w + &sw;
        debug_assert_eq!(a_cl.nrows(), nx);
        StateSpace::with_domain(a_cl, b_cl, c_cl, d_cl, self.domain)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::tf::TransferFunction;
    use crate::lti::Continuous;
    use num_complex::Complex64;

    #[test]
    fn unity_feedback_matches_feedback() {
        let g = TransferFunction::second_order(3197.0, 0.4902, 171.2).unwrap();
        let c = TransferFunction::from_coeffs(&[0.01, 0.1], &[1.0, 20.0]).unwrap();
        let mut ic = Interconnect::new(Continuous);
        ic.input("r").unwrap();
        ic.sum("e", &[("r", 1.0), ("y", -1.0)]).unwrap();
        ic.block("C", c.to_ss().unwrap(), &["e"], &["u"]).unwrap();
        ic.block("G", g.to_ss().unwrap(), &["u"], &["y"]).unwrap();
        let t = ic.build(&["y"]).unwrap();
        let reference = c.series(&g).unwrap();
        let one = TransferFunction::from_coeffs(&[1.0], &[1.0]).unwrap();
        let reference = reference.feedback(&one, -1.0).unwrap();
        for w in [0.0, 1.0, 13.0, 200.0] {
            let s = Complex64::new(0.0, w);
            let a = t.eval(s).unwrap()[(0, 0)];
            let b = reference.eval_at(s);
            assert!(
                (a - b).norm() < 1e-9 * b.norm().max(1e-9),
                "{w}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn unknown_signal_is_an_error() {
        let mut ic = Interconnect::new(Continuous);
        ic.gain("K", DMatrix::from_element(1, 1, 2.0), &["nowhere"], &["y"])
            .unwrap();
        assert!(ic.build(&["y"]).is_err());
        assert!(ic
            .gain("K", DMatrix::from_element(1, 1, 2.0), &["a"], &["z"])
            .is_err());
    }

    #[test]
    fn algebraic_loop_without_solution_is_an_error() {
        let mut ic = Interconnect::new(Continuous);
        ic.input("r").unwrap();
        ic.sum("e", &[("r", 1.0), ("y", 1.0)]).unwrap();
        ic.gain("K", DMatrix::from_element(1, 1, 1.0), &["e"], &["y"])
            .unwrap();
        assert!(matches!(ic.build(&["y"]), Err(SimError::Numerical(_))));
    }
}
