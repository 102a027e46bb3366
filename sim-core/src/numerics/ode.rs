//! Integration of nonlinear ODEs ẋ = f(t, x) for the physical models, behind one small trait:
//! a fixed-step classical Runge–Kutta (RK4) and the adaptive Dormand–Prince 5(4) pair with
//! FSAL and standard step-size control (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4–5).
//!
//! Written here rather than taken from `ode_solvers`: that crate is built on another nalgebra
//! (0.34, two copies in the wasm) and collects every step into vectors, while identification and
//! tuning need allocation-free stepping in a reusable workspace that can stop on an event.

use crate::error::{Result, SimError};

/// A system of first-order ODEs.
pub trait OdeSystem {
    /// Number of states.
    fn dim(&self) -> usize;
    /// Writes ẋ = f(t, x) into `dxdt`.
    fn rhs(&mut self, t_s: f64, x: &[f64], dxdt: &mut [f64]);
}

/// What an integration did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OdeStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps (adaptive methods only).
    pub rejected: usize,
    /// Evaluations of f.
    pub evaluations: usize,
}

/// An integrator that advances a state in place from `t0` to `t1`, calling `observe(t, x)` at
/// every multiple of `dt_out_s` from `t0` (inclusive) to `t1` (inclusive) when given one.
pub trait Integrator {
    /// Integrates; returns counts or an error (non-finite state, step size underflow, ...).
    fn integrate<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t0_s: f64,
        x: &mut [f64],
        t1_s: f64,
        dt_out_s: Option<f64>,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<OdeStats>;
}

fn check_span(t0: f64, t1: f64, dt_out: Option<f64>) -> Result<()> {
    if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
        return Err(SimError::InvalidArgument(format!(
            "integration span [{t0}, {t1}]"
        )));
    }
    if let Some(h) = dt_out {
        if !(h.is_finite() && h > 0.0) {
            return Err(SimError::InvalidArgument(format!("output interval {h}")));
        }
    }
    Ok(())
}

/// Output times t0 + k·h up to t1 (with a little slack for round-off at the end).
fn output_count(t0: f64, t1: f64, h: f64) -> usize {
    ((t1 - t0) / h * (1.0 + 1e-12)).floor() as usize + 1
}

/// Classical fourth-order Runge–Kutta with a fixed step (the last step is shortened to land on
/// each output time).
#[derive(Debug, Clone)]
pub struct Rk4 {
    /// Step size, s.
    pub step_s: f64,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
}

impl Rk4 {
    /// A workspace for systems of `dim` states.
    pub fn new(step_s: f64, dim: usize) -> Result<Self> {
        if !(step_s.is_finite() && step_s > 0.0) {
            return Err(SimError::InvalidArgument(format!("RK4 step {step_s}")));
        }
        Ok(Self {
            step_s,
            k: [
                vec![0.0; dim],
                vec![0.0; dim],
                vec![0.0; dim],
                vec![0.0; dim],
            ],
            tmp: vec![0.0; dim],
        })
    }

    fn step<S: OdeSystem>(&mut self, sys: &mut S, t: f64, x: &mut [f64], h: f64) {
        let n = x.len();
        let [k1, k2, k3, k4] = &mut self.k;
        sys.rhs(t, x, k1);
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * k1[i];
        }
        sys.rhs(t + 0.5 * h, &self.tmp, k2);
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * k2[i];
        }
        sys.rhs(t + 0.5 * h, &self.tmp, k3);
        for i in 0..n {
            self.tmp[i] = x[i] + h * k3[i];
        }
        sys.rhs(t + h, &self.tmp, k4);
        for i in 0..n {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

impl Integrator for Rk4 {
    fn integrate<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t0: f64,
        x: &mut [f64],
        t1: f64,
        dt_out: Option<f64>,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<OdeStats> {
        check_span(t0, t1, dt_out)?;
        if x.len() != sys.dim() || self.tmp.len() != x.len() {
            return Err(SimError::Dimension(
                "state length does not match the system".into(),
            ));
        }
        let mut stats = OdeStats::default();
        let targets = dt_out.map(|h| (h, output_count(t0, t1, h)));
        let mut t = t0;
        if targets.is_some() {
            observe(t, x);
        }
        let mut k_out = 1;
        while t < t1 {
            let next_out = targets
                .filter(|(_, n)| k_out < *n)
                .map(|(h, _)| t0 + k_out as f64 * h);
            let stop = next_out.unwrap_or(t1).min(t1);
            let h = self.step_s.min(stop - t);
            self.step(sys, t, x, h);
            stats.accepted += 1;
            stats.evaluations += 4;
            t = if (stop - (t + h)).abs() <= 1e-12 * stop.abs().max(1.0) {
                stop
            } else {
                t + h
            };
            if !x.iter().all(|v| v.is_finite()) {
                return Err(SimError::Numerical(format!(
                    "state became non-finite at t = {t} s"
                )));
            }
            if Some(t) == next_out {
                observe(t, x);
                k_out += 1;
            }
            if stop == t1 && t >= t1 {
                break;
            }
        }
        Ok(stats)
    }
}

// Dormand–Prince 5(4) coefficients.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order weights minus 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Adaptive Dormand–Prince 5(4) with error control `|err_i| ≤ atol + rtol·|x_i|`.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step, s.
    pub max_step_s: f64,
    /// Step budget per call.
    pub max_steps: usize,
    k: [Vec<f64>; 7],
    y1: Vec<f64>,
    ys: Vec<f64>,
}

impl Dopri5 {
    /// A workspace for systems of `dim` states.
    pub fn new(rtol: f64, atol: f64, dim: usize) -> Result<Self> {
        if !(rtol > 0.0 && atol > 0.0 && rtol.is_finite() && atol.is_finite()) {
            return Err(SimError::InvalidArgument(
                "tolerances must be positive".into(),
            ));
        }
        let v = || vec![0.0; dim];
        Ok(Self {
            rtol,
            atol,
            max_step_s: f64::INFINITY,
            max_steps: 1_000_000,
            k: [v(), v(), v(), v(), v(), v(), v()],
            y1: v(),
            ys: v(),
        })
    }

    /// One trial step of size h from (t, x); leaves the 5th-order result in `y1` and returns
    /// the scaled error norm. `k[0]` must hold f(t, x).
    fn trial<S: OdeSystem>(&mut self, sys: &mut S, t: f64, x: &[f64], h: f64) -> f64 {
        let n = x.len();
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let ys = &mut self.ys;
        for i in 0..n {
            ys[i] = x[i] + h * A21 * k1[i];
        }
        sys.rhs(t + C2 * h, ys, k2);
        for i in 0..n {
            ys[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * h, ys, k3);
        for i in 0..n {
            ys[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * h, ys, k4);
        for i in 0..n {
            ys[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * h, ys, k5);
        for i in 0..n {
            ys[i] =
                x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t + h, ys, k6);
        for i in 0..n {
            self.y1[i] =
                x[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
        }
        sys.rhs(t + h, &self.y1, k7);
        let mut err2 = 0.0;
        for i in 0..n {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = self.atol + self.rtol * x[i].abs().max(self.y1[i].abs());
            err2 += (e / sc) * (e / sc);
        }
        (err2 / n.max(1) as f64).sqrt()
    }
}

impl Integrator for Dopri5 {
    fn integrate<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t0: f64,
        x: &mut [f64],
        t1: f64,
        dt_out: Option<f64>,
        observe: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<OdeStats> {
        check_span(t0, t1, dt_out)?;
        let n = x.len();
        if n != sys.dim() || self.y1.len() != n {
            return Err(SimError::Dimension(
                "state length does not match the system".into(),
            ));
        }
        let mut stats = OdeStats::default();
        let targets = dt_out.map(|h| (h, output_count(t0, t1, h)));
        let mut t = t0;
        if targets.is_some() {
            observe(t, x);
        }
        if t1 == t0 {
            return Ok(stats);
        }
        let mut k_out = 1;
        sys.rhs(t, x, &mut self.k[0]);
        stats.evaluations += 1;
        // Initial step from the scale of the derivative (HNW II.4, simplified).
        let d0 = x.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let d1 = self.k[0].iter().map(|v| v.abs()).fold(0.0, f64::max);
        let mut h = if d1 > 1e-12 {
            0.01 * (d0.max(1e-6) / d1)
        } else {
            1e-3
        };
        h = h.min(self.max_step_s).min(t1 - t0).max(1e-12 * (t1 - t0));
        let h_min = 1e-14 * t1.abs().max(1.0);
        while t < t1 {
            if stats.accepted + stats.rejected >= self.max_steps {
                return Err(SimError::Numerical(format!(
                    "step budget of {} exhausted at t = {t} s (stiff or unstable system?)",
                    self.max_steps
                )));
            }
            let next_out = targets
                .filter(|(_, m)| k_out < *m)
                .map(|(dh, _)| t0 + k_out as f64 * dh);
            let stop = next_out.unwrap_or(t1).min(t1);
            let hit = h >= stop - t;
            let h_try = if hit { stop - t } else { h };
            let err = self.trial(sys, t, x, h_try);
            stats.evaluations += 6;
            if !err.is_finite() {
                h = h_try * 0.1;
                stats.rejected += 1;
                if h < h_min {
                    return Err(SimError::Numerical(format!(
                        "state became non-finite near t = {t} s"
                    )));
                }
                continue;
            }
            let factor = (0.9 * err.powf(-0.2)).clamp(0.2, 10.0);
            if err <= 1.0 {
                t = if hit { stop } else { t + h_try };
                x.copy_from_slice(&self.y1);
                let (first, rest) = self.k.split_at_mut(1);
                first[0].copy_from_slice(&rest[5]); // FSAL: k7 becomes the next k1.
                stats.accepted += 1;
                if hit && Some(stop) == next_out {
                    observe(t, x);
                    k_out += 1;
                }
                h = (h_try * factor).min(self.max_step_s);
                if !hit {
                    h = h.max(h_try * 0.2);
                } else {
                    // Keep the step the controller wanted, not the shortened one.
                    h = h.max(h_try);
                }
            } else {
                stats.rejected += 1;
                h = h_try * factor.min(1.0);
                if h < h_min {
                    return Err(SimError::Numerical(format!(
                        "step size underflow at t = {t} s"
                    )));
                }
            }
        }
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Oscillator {
        w2: f64,
    }
    impl OdeSystem for Oscillator {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = x[1];
            dx[1] = -self.w2 * x[0];
        }
    }

    fn energy(x: &[f64], w2: f64) -> f64 {
        0.5 * x[1] * x[1] + 0.5 * w2 * x[0] * x[0]
    }

    #[test]
    fn dopri_conserves_oscillator_energy() {
        let w2 = 171.2;
        let mut sys = Oscillator { w2 };
        let mut x = [0.01, 0.0];
        let e0 = energy(&x, w2);
        let mut ode = Dopri5::new(1e-12, 1e-14, 2).unwrap();
        let mut samples = 0;
        ode.integrate(&mut sys, 0.0, &mut x, 10.0, Some(0.01), &mut |_, _| {
            samples += 1
        })
        .unwrap();
        assert_eq!(samples, 1001);
        let drift = (energy(&x, w2) - e0).abs() / e0;
        assert!(drift < 1e-6, "energy drift {drift:e}");
        let w = w2.sqrt();
        assert!((x[0] - 0.01 * (10.0 * w).cos()).abs() < 1e-9);
    }

    #[test]
    fn rk4_is_fourth_order() {
        let err = |h: f64| {
            let mut sys = Oscillator { w2: 1.0 };
            let mut x = [1.0, 0.0];
            Rk4::new(h, 2)
                .unwrap()
                .integrate(&mut sys, 0.0, &mut x, 1.0, None, &mut |_, _| {})
                .unwrap();
            (x[0] - 1f64.cos()).abs()
        };
        let ratio = err(0.02) / err(0.01);
        assert!((ratio - 16.0).abs() < 1.0, "order ratio {ratio}");
    }

    #[test]
    fn blow_up_is_an_error_not_a_hang() {
        struct Blow;
        impl OdeSystem for Blow {
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
                dx[0] = x[0] * x[0];
            }
        }
        let mut x = [1.0];
        let mut ode = Dopri5::new(1e-8, 1e-10, 1).unwrap();
        assert!(ode
            .integrate(&mut Blow, 0.0, &mut x, 2.0, None, &mut |_, _| {})
            .is_err());
    }
}
