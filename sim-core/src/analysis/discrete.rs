//! Discrete-time analysis — H∞ norm, margins, step metrics — by the bilinear (Cayley) map
//! z = (1 + w)/(1 − w). It sends the unit circle onto the imaginary axis, z = e^{jωT} ↔
//! w = jν with ν = tan(ωT/2), and the open unit disc onto the open left half-plane, so the
//! sup of σ_max over the unit circle, the crossings of |L| = 1 and of L < 0, and the closed
//! loop's stability are those of the continuous system G_w(w) = G_d((1 + w)/(1 − w)) at the
//! warped frequency. Nothing is sampled on a grid: the continuous routines are exact, and the
//! map is exact.
//!
//! Written here because no Rust crate offers discrete-time margins or H∞ norms.

use crate::analysis::hinf::{hinf_norm, HinfNorm};
use crate::analysis::margins::{margins, Margins, PhaseCrossing};
use crate::analysis::{step_info_sampled, StepInfo, StepInfoOptions};
use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::{Continuous, Discrete, Lti};
use crate::sim::SimWorkspace;
use nalgebra::DMatrix;
use num_complex::Complex64;
use std::f64::consts::PI;

/// The continuous system G_w(w) = G_d((1 + w)/(1 − w)):
/// A_w = P(A − I), B_w = √2·P·B, C_w = √2·C·P, D_w = D − C·P·B with P = (I + A)⁻¹.
/// A pole at z = −1 (on the unit circle, at the Nyquist frequency) has no image and is an
/// error.
pub fn cayley(sys: &StateSpace<Discrete>) -> Result<StateSpace<Continuous>> {
    let n = sys.nstates();
    let a = sys.a();
    let p = (DMatrix::identity(n, n) + a).try_inverse().ok_or_else(|| {
        SimError::Numerical("a pole at z = −1 (the Nyquist frequency): marginally stable".into())
    })?;
    let s2 = std::f64::consts::SQRT_2;
    let aw = &p * (a - DMatrix::identity(n, n));
    let bw = &p * sys.b() * s2;
    let cw = sys.c() * &p * s2;
    let dw = sys.d() - sys.c() * &p * sys.b();
    StateSpace::new(aw, bw, cw, dw)
}

/// Frequency ω (rad/s) on the unit circle of the warped frequency ν of the w-plane.
fn unwarp(nu: f64, dt_s: f64) -> f64 {
    if nu.is_infinite() {
        PI / dt_s
    } else {
        2.0 * nu.atan() / dt_s
    }
}

/// H∞ norm of a discrete-time system: sup over the unit circle of σ_max(G(e^{jωT})), with the
/// peak frequency in rad/s in [0, π/T]; ∞ when a pole lies on or outside the unit circle.
pub fn hinf_norm_discrete(sys: &StateSpace<Discrete>, rel_tol: f64) -> Result<HinfNorm> {
    let dt = sys.sample_time_s().unwrap_or(1.0);
    let w = match cayley(sys) {
        Ok(w) => w,
        Err(SimError::Numerical(_)) => {
            return Ok(HinfNorm {
                norm: f64::INFINITY,
                peak_omega_rad_s: None,
            })
        }
        Err(e) => return Err(e),
    };
    let h = hinf_norm(&w, rel_tol)?;
    Ok(HinfNorm {
        norm: h.norm,
        peak_omega_rad_s: h.peak_omega_rad_s.map(|nu| unwarp(nu, dt)),
    })
}

/// Margins of a discrete-time SISO loop under negative unity feedback, with the conventions
/// of [`crate::analysis::margins`] (MATLAB's `allmargin`); frequencies in rad/s, delay margins in s
/// (divide by the sample time for samples). A phase crossing at the Nyquist frequency
/// (L(−1) < 0) is included.
pub fn margins_discrete(l: &StateSpace<Discrete>) -> Result<Margins> {
    if l.inputs() != 1 || l.outputs() != 1 {
        return Err(SimError::Dimension(format!(
            "margins need a SISO loop, got {}×{}",
            l.outputs(),
            l.inputs()
        )));
    }
    let dt = l.sample_time_s().unwrap_or(1.0);
    let lw = cayley(l)?.to_tf(0, 0)?;
    let mut m = margins(&lw)?;
    for g in &mut m.gain_crossings {
        let omega = unwarp(g.omega_rad_s, dt);
        let pm_rad = (g.delay_margin_s * g.omega_rad_s).max(0.0);
        g.delay_margin_s = if omega > 0.0 {
            pm_rad / omega
        } else {
            f64::INFINITY
        };
        g.omega_rad_s = omega;
    }
    for p in &mut m.phase_crossings {
        p.omega_rad_s = unwarp(p.omega_rad_s, dt);
    }
    // z = −1 is w = ∞, which the continuous search does not visit.
    let at_nyquist = l.eval(Complex64::new(-1.0, 0.0))?[(0, 0)].re;
    if at_nyquist < 0.0
        && !m
            .phase_crossings
            .iter()
            .any(|p| (p.omega_rad_s - PI / dt).abs() <= 1e-9 * PI / dt)
    {
        m.phase_crossings.push(PhaseCrossing {
            omega_rad_s: PI / dt,
            gain_margin: 1.0 / at_nyquist.abs(),
        });
    }
    let best_gm = m
        .phase_crossings
        .iter()
        .min_by(|a, b| {
            a.gain_margin
                .ln()
                .abs()
                .total_cmp(&b.gain_margin.ln().abs())
        })
        .copied();
    m.gain_margin = best_gm.map(|p| p.gain_margin).unwrap_or(f64::INFINITY);
    m.gain_margin_omega_rad_s = best_gm.map(|p| p.omega_rad_s);
    m.phase_margin_omega_rad_s = m
        .gain_crossings
        .iter()
        .min_by(|a, b| {
            a.phase_margin_deg
                .abs()
                .total_cmp(&b.phase_margin_deg.abs())
        })
        .map(|g| g.omega_rad_s);
    m.delay_margin_s = m
        .gain_crossings
        .iter()
        .map(|g| g.delay_margin_s)
        .fold(f64::INFINITY, f64::min);
    Ok(m)
}

/// Step metrics (MATLAB `stepinfo` definitions) of channel (output, input) of a stable
/// discrete-time system over `samples` samples, crossings interpolated between samples.
pub fn step_info_discrete(
    sys: &StateSpace<Discrete>,
    output: usize,
    input: usize,
    samples: usize,
    opts: StepInfoOptions,
) -> Result<StepInfo> {
    if output >= sys.outputs() || input >= sys.inputs() {
        return Err(SimError::Dimension(format!(
            "channel ({output},{input}) of a {}×{} system",
            sys.outputs(),
            sys.inputs()
        )));
    }
    if !(2..=10_000_000).contains(&samples) {
        return Err(SimError::InvalidArgument(
            "step metrics need 2 to 10⁷ samples".into(),
        ));
    }
    if !sys.is_stable()? {
        return Err(SimError::Unstable(
            "step metrics need a stable system (the response has no final value)".into(),
        ));
    }
    let dt = sys.sample_time_s().unwrap_or(1.0);
    let y_final = sys.dc_gain()?[(output, input)];
    let mut ws = SimWorkspace::new(sys);
    let mut u = vec![0.0; sys.inputs()];
    u[input] = 1.0;
    let t: Vec<f64> = (0..samples).map(|k| k as f64 * dt).collect();
    let y: Vec<f64> = (0..samples).map(|_| ws.step(sys, &u)[output]).collect();
    step_info_sampled(&t, &y, y_final, opts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::tf::TransferFunction;

    fn discrete(num: &[f64], den: &[f64], dt: f64) -> StateSpace<Discrete> {
        // Realise a z-domain transfer function through the s-domain realiser: the matrices
        // are the same, only the time domain differs.
        let c = TransferFunction::from_coeffs(num, den)
            .unwrap()
            .to_ss()
            .unwrap();
        StateSpace::new_discrete(
            c.a().clone(),
            c.b().clone(),
            c.c().clone(),
            c.d().clone(),
            dt,
        )
        .unwrap()
    }

    fn gz(num: &[f64], den: &[f64], z: Complex64) -> Complex64 {
        let p = |c: &[f64]| c.iter().fold(Complex64::new(0.0, 0.0), |a, &v| a * z + v);
        p(num) / p(den)
    }

    #[test]
    fn the_cayley_image_matches_on_the_circle() {
        let (num, den) = ([0.3, -0.1], [1.0, -1.2, 0.5]);
        let g = discrete(&num, &den, 0.01);
        let w = cayley(&g).unwrap();
        for nu in [0.0, 0.1, 1.0, 7.0] {
            let z = (Complex64::new(1.0, nu)) / Complex64::new(1.0, -nu);
            let want = gz(&num, &den, z);
            let got = w.eval(Complex64::new(0.0, nu)).unwrap()[(0, 0)];
            assert!(
                (got - want).norm() < 1e-12 * want.norm().max(1.0),
                "{got} vs {want}"
            );
        }
    }

    #[test]
    fn hinf_peak_agrees_with_a_dense_scan_of_the_circle() {
        // A lightly damped resonance at 0.6 rad/sample.
        let (r, th) = (0.97f64, 0.6f64);
        let den = [1.0, -2.0 * r * th.cos(), r * r];
        let num = [0.0, 0.05, 0.02];
        let dt = 0.01;
        let g = discrete(&num, &den, dt);
        let h = hinf_norm_discrete(&g, 1e-10).unwrap();
        let (mut best, mut at) = (0.0f64, 0.0);
        for k in 0..=200_000 {
            let theta = PI * k as f64 / 200_000.0;
            let v = gz(&num, &den, Complex64::from_polar(1.0, theta)).norm();
            if v > best {
                best = v;
                at = theta / dt;
            }
        }
        assert!(
            h.norm >= best * (1.0 - 1e-12),
            "{} below the scan's {best}",
            h.norm
        );
        assert!((h.norm - best).abs() <= 1e-6 * best, "{} vs {best}", h.norm);
        let peak = h.peak_omega_rad_s.unwrap();
        assert!((peak - at).abs() <= 1e-3 * at, "{peak} vs {at}");
        // Outside the unit circle: infinite.
        let unstable = discrete(&[1.0], &[1.0, -1.1], dt);
        assert!(hinf_norm_discrete(&unstable, 1e-8)
            .unwrap()
            .norm
            .is_infinite());
    }

    #[test]
    fn margins_of_a_sampled_integrator_loop_are_the_textbook_ones() {
        // L(z) = K T/(z − 1): the closed-loop pole is at z = 1 − K T, stable for 0 < KT < 2,
        // so the gain margin is 2/(KT), at the Nyquist frequency where L(−1) = −KT/2.
        let (k, dt) = (5.0, 0.1);
        let l = discrete(&[k * dt], &[1.0, -1.0], dt);
        let m = margins_discrete(&l).unwrap();
        assert!(
            (m.gain_margin - 2.0 / (k * dt)).abs() < 1e-9,
            "{}",
            m.gain_margin
        );
        assert!((m.gain_margin_omega_rad_s.unwrap() - PI / dt).abs() < 1e-9);
        assert!(m.closed_loop_stable);
        // |L(e^{jθ})| = KT/(2 sin(θ/2)) = 1 → θ = 2 asin(KT/2); phase = −90° − θ/2.
        let theta = 2.0 * (k * dt / 2.0f64).asin();
        let wc = theta / dt;
        let pm = 90.0 - theta.to_degrees() / 2.0;
        assert!((m.phase_margin_omega_rad_s.unwrap() - wc).abs() < 1e-9 * wc);
        assert!(
            (m.phase_margin_deg - pm).abs() < 1e-7,
            "{} vs {pm}",
            m.phase_margin_deg
        );
        assert!((m.delay_margin_s - pm.to_radians() / wc).abs() < 1e-9);
        // Past the gain margin the loop is unstable.
        let l = discrete(&[2.5], &[1.0, -1.0], dt);
        assert!(!margins_discrete(&l).unwrap().closed_loop_stable);
    }

    #[test]
    fn discrete_step_metrics_of_a_first_order_lag() {
        // y(k) = 1 − a^k for y(k+1) = a y(k) + (1 − a) u: no overshoot, the 2% band is
        // entered after ln(0.02)/ln(a) samples.
        let (a, dt) = (0.9f64, 0.05);
        let g = discrete(&[1.0 - a], &[1.0, -a], dt);
        let si = step_info_discrete(&g, 0, 0, 400, StepInfoOptions::default()).unwrap();
        assert!(si.overshoot_pct.abs() < 1e-12);
        let ts = si.settling_time_s.unwrap();
        let k = 0.02f64.ln() / a.ln();
        assert!(
            ts >= (k.floor() - 1.0) * dt && ts <= (k.ceil() + 1.0) * dt,
            "{ts}"
        );
        assert!(step_info_discrete(&g, 1, 0, 400, StepInfoOptions::default()).is_err());
    }
}
