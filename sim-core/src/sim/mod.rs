//! Time-domain simulation: exact ZOH stepping with an allocation-free workspace.

pub mod modal;
pub mod step_sums;

use crate::error::{Result, SimError};
use crate::lti::freq::linspace;
use crate::lti::ss::StateSpace;
use crate::lti::{Continuous, Discrete, Lti};
use crate::numerics::linalg;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Sampled outputs of a simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimResult {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// `y[i][k]`: output i at time `t_s[k]`.
    pub y: Vec<Vec<f64>>,
}

impl SimResult {
    /// The samples of output `i`.
    pub fn output(&self, i: usize) -> Result<&[f64]> {
        self.y
            .get(i)
            .map(Vec::as_slice)
            .ok_or_else(|| SimError::Dimension(format!("no output {i}")))
    }
}

/// Pre-allocated state and scratch vectors for stepping a discrete system; `step` does no
/// allocation, so identification and tuning loops can call it millions of times.
#[derive(Debug, Clone)]
pub struct SimWorkspace {
    x: DVector<f64>,
    x_next: DVector<f64>,
    u: DVector<f64>,
    y: DVector<f64>,
}

impl SimWorkspace {
    /// A workspace sized for `sys`, state at zero.
    pub fn new(sys: &StateSpace<Discrete>) -> Self {
        Self {
            x: DVector::zeros(sys.nstates()),
            x_next: DVector::zeros(sys.nstates()),
            u: DVector::zeros(sys.inputs()),
            y: DVector::zeros(sys.outputs()),
        }
    }

    /// Sets the state to zero.
    pub fn reset(&mut self) {
        self.x.fill(0.0);
    }

    /// Sets the state.
    pub fn set_state(&mut self, x0: &[f64]) -> Result<()> {
        if x0.len() != self.x.len() {
            return Err(SimError::Dimension(format!(
                "initial state has {} entries, system has {} states",
                x0.len(),
                self.x.len()
            )));
        }
        self.x.copy_from_slice(x0);
        Ok(())
    }

    /// Current state.
    pub fn state(&self) -> &[f64] {
        self.x.as_slice()
    }

    /// The outputs `y = C x + D u` at the current state, without stepping.
    pub fn output(&mut self, sys: &StateSpace<Discrete>, u: &[f64]) -> &[f64] {
        debug_assert_eq!(u.len(), self.u.len());
        self.u.copy_from_slice(u);
        self.y.gemv(1.0, sys.c(), &self.x, 0.0);
        self.y.gemv(1.0, sys.d(), &self.u, 1.0);
        self.y.as_slice()
    }

    /// One sample: `y = C x + D u`, then `x ← A x + B u`. Returns the outputs of this sample.
    /// `u` must have one entry per input (checked in debug builds only: this is the hot path).
    pub fn step(&mut self, sys: &StateSpace<Discrete>, u: &[f64]) -> &[f64] {
        debug_assert_eq!(u.len(), self.u.len());
        self.u.copy_from_slice(u);
        self.y.gemv(1.0, sys.c(), &self.x, 0.0);
        self.y.gemv(1.0, sys.d(), &self.u, 1.0);
        self.x_next.gemv(1.0, sys.a(), &self.x, 0.0);
        self.x_next.gemv(1.0, sys.b(), &self.u, 1.0);
        std::mem::swap(&mut self.x, &mut self.x_next);
        self.y.as_slice()
    }
}

fn check_grid(
    sys: &StateSpace<Continuous>,
    input: usize,
    t_final_s: f64,
    samples: usize,
) -> Result<()> {
    if input >= sys.inputs() {
        return Err(SimError::Dimension(format!("no input {input}")));
    }
    if !(t_final_s.is_finite() && t_final_s > 0.0) {
        return Err(SimError::InvalidArgument(format!(
            "horizon must be positive and finite, got {t_final_s}"
        )));
    }
    if samples < 2 {
        return Err(SimError::InvalidArgument(
            "at least 2 samples are needed".into(),
        ));
    }
    Ok(())
}

/// Response to a unit step on input `input` from rest, on `samples` evenly spaced times over
/// `[0, t_final_s]`. Exact at the sample times (zero-order hold of a constant input).
pub fn step_response(
    sys: &StateSpace<Continuous>,
    input: usize,
    t_final_s: f64,
    samples: usize,
) -> Result<SimResult> {
    check_grid(sys, input, t_final_s, samples)?;
    let mut u = vec![0.0; sys.inputs()];
    u[input] = 1.0;
    let t = linspace(0.0, t_final_s, samples);
    let u_all = vec![u; samples];
    lsim(sys, &t, &u_all, None)
}

/// Response to an arbitrary input held constant between samples (zero-order hold), on an
/// evenly spaced time grid `t_s`; `u[k]` is the input vector at `t_s[k]`. `x0` defaults to rest.
pub fn lsim(
    sys: &StateSpace<Continuous>,
    t_s: &[f64],
    u: &[Vec<f64>],
    x0: Option<&[f64]>,
) -> Result<SimResult> {
    if t_s.len() < 2 {
        return Err(SimError::InvalidArgument(
            "at least 2 samples are needed".into(),
        ));
    }
    if u.len() != t_s.len() {
        return Err(SimError::Dimension(format!(
            "{} input samples for {} times",
            u.len(),
            t_s.len()
        )));
    }
    crate::error::ensure_finite("time grid", t_s.iter())?;
    let dt = t_s[1] - t_s[0];
    if dt.is_nan() || dt <= 0.0 {
        return Err(SimError::InvalidArgument("time must increase".into()));
    }
    for w in t_s.windows(2) {
        if ((w[1] - w[0]) - dt).abs() > 1e-9 * dt.max(w[1].abs()) {
            return Err(SimError::InvalidArgument(
                "lsim needs an evenly spaced time grid".into(),
            ));
        }
    }
    let d = sys.c2d_zoh(dt)?;
    let mut ws = SimWorkspace::new(&d);
    if let Some(x0) = x0 {
        ws.set_state(x0)?;
    }
    let mut y = vec![Vec::with_capacity(t_s.len()); sys.outputs()];
    for uk in u {
        if uk.len() != sys.inputs() {
            return Err(SimError::Dimension(format!(
                "input sample has {} entries, system has {} inputs",
                uk.len(),
                sys.inputs()
            )));
        }
        crate::error::ensure_finite("input signal", uk.iter())?;
        let yk = ws.step(&d, uk);
        for (i, v) in yk.iter().enumerate() {
            y[i].push(*v);
        }
    }
    Ok(SimResult {
        t_s: t_s.to_vec(),
        y,
    })
}

/// Response to a unit impulse on input `input` from rest, `y(t) = C e^{At} b` (the `D·δ(t)`
/// term is left out, as python-control and MATLAB do), exact at the sample times.
pub fn impulse_response(
    sys: &StateSpace<Continuous>,
    input: usize,
    t_final_s: f64,
    samples: usize,
) -> Result<SimResult> {
    check_grid(sys, input, t_final_s, samples)?;
    let t = linspace(0.0, t_final_s, samples);
    let ad = linalg::expm(&(sys.a() * (t[1] - t[0])))?;
    let mut x = sys.b().column(input).into_owned();
    let mut next = x.clone();
    let mut y = vec![Vec::with_capacity(samples); sys.outputs()];
    let mut yk = DVector::zeros(sys.outputs());
    for _ in 0..samples {
        yk.gemv(1.0, sys.c(), &x, 0.0);
        for (i, v) in yk.iter().enumerate() {
            y[i].push(*v);
        }
        next.gemv(1.0, &ad, &x, 0.0);
        std::mem::swap(&mut x, &mut next);
    }
    Ok(SimResult { t_s: t, y })
}

/// Evaluates the exact unit-step response of one channel at any time, by the matrix
/// exponential of the augmented matrix `[[A, b], [0, 0]]·t`. Used to refine step metrics
/// beyond the sample grid.
#[derive(Debug, Clone)]
pub struct ExactStep {
    aug: DMatrix<f64>,
    c: DMatrix<f64>,
    d: f64,
    a: DMatrix<f64>,
    b: DVector<f64>,
}

impl ExactStep {
    /// The channel (output, input) of `sys`.
    pub fn new(sys: &StateSpace<Continuous>, output: usize, input: usize) -> Result<Self> {
        if output >= sys.outputs() || input >= sys.inputs() {
            return Err(SimError::Dimension(format!(
                "no channel ({output},{input})"
            )));
        }
        let n = sys.nstates();
        let mut aug = DMatrix::zeros(n + 1, n + 1);
        aug.view_mut((0, 0), (n, n)).copy_from(sys.a());
        aug.view_mut((0, n), (n, 1))
            .copy_from(&sys.b().column(input));
        Ok(Self {
            aug,
            c: sys.c().rows(output, 1).into_owned(),
            d: sys.d()[(output, input)],
            a: sys.a().clone(),
            b: sys.b().column(input).into_owned(),
        })
    }

    /// y(t) for a unit step applied at t = 0 from rest.
    pub fn value(&self, t_s: f64) -> Result<f64> {
        let n = self.a.nrows();
        if n == 0 || t_s <= 0.0 {
            return Ok(if t_s < 0.0 { 0.0 } else { self.d });
        }
        let e = linalg::expm(&(&self.aug * t_s))?;
        let x = e.view((0, n), (n, 1));
        Ok((&self.c * x)[(0, 0)] + self.d)
    }

    /// dy/dt = c e^{At} b (the impulse response without the D·δ term).
    pub fn slope(&self, t_s: f64) -> Result<f64> {
        if self.a.nrows() == 0 {
            return Ok(0.0);
        }
        let e = linalg::expm(&(&self.a * t_s))?;
        Ok((&self.c * e * &self.b)[(0, 0)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::tf::TransferFunction;

    #[test]
    fn first_order_step_is_exact() {
        let g = TransferFunction::from_coeffs(&[1.0], &[1.0, 1.0]).unwrap();
        let r = step_response(&g.to_ss().unwrap(), 0, 5.0, 501).unwrap();
        for (t, y) in r.t_s.iter().zip(&r.y[0]) {
            assert!((y - (1.0 - (-t).exp())).abs() < 1e-13, "t={t}");
        }
    }

    #[test]
    fn exact_step_agrees_with_grid() {
        let g = TransferFunction::second_order(3197.0, 0.4902, 171.2).unwrap();
        let ss = g.to_ss().unwrap();
        let r = step_response(&ss, 0, 10.0, 1001).unwrap();
        let ex = ExactStep::new(&ss, 0, 0).unwrap();
        for k in [0, 1, 137, 500, 1000] {
            let v = ex.value(r.t_s[k]).unwrap();
            assert!(
                (v - r.y[0][k]).abs() < 1e-9 * 40.0,
                "k={k}: {v} vs {}",
                r.y[0][k]
            );
        }
    }

    #[test]
    fn bad_grids_are_errors() {
        let g = TransferFunction::from_coeffs(&[1.0], &[1.0, 1.0]).unwrap();
        let ss = g.to_ss().unwrap();
        assert!(step_response(&ss, 0, -1.0, 10).is_err());
        assert!(step_response(&ss, 0, f64::NAN, 10).is_err());
        assert!(step_response(&ss, 1, 1.0, 10).is_err());
        assert!(lsim(&ss, &[0.0, 1.0, 3.0], &vec![vec![1.0]; 3], None).is_err());
    }
}
