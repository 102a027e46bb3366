//! The analysis of one axis of the two-axis loop, as data for a display that draws it:
//!
//! - [`LoopAnalysis`]: the loop gain L(s) of one axis broken at its controller's output with
//!   the other axis's loop closed ([`ThesisLoop::axis_loop_gain`]), its closed loop
//!   T = L/(1 + L), both on a frequency grid, L's exact margins, its Nyquist points and zeros;
//! - [`ResponseAnalysis`]: from the loop's disturbance response ([`Trajectory`]), the tip's
//!   phase portrait (x, ẋ), the control forces k_F·i_c and their peak;
//! - [`ResponseSpectra`]: the amplitude spectra of the two deflections and the frequency of
//!   the X deflection's strongest peak.
//!
//! Units are the loop's (SI) except where a signal is passed in: the spectra are in the unit of
//! the samples given. The caller chooses the display units (mm, dB) and draws.

use crate::analysis::loop_shape::{gang_from_loop, GangOfFour, LoopShape};
use crate::analysis::margins::{margins, Margins};
use crate::control::closed_loop::ThesisLoop;
use crate::control::tune::Trajectory;
use crate::error::{Result, SimError};
use crate::lti::freq::{Bode, FreqResponse};
use crate::lti::Lti;
use crate::numerics::spectrum::{SpectrumPlan, Window};
use num_complex::Complex64;

/// One axis's loop in the frequency domain.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopAnalysis {
    /// The loop gain L(jω) = C(jω)·P_eff(jω) on the grid, with
    /// P_eff = P_ii − P_ij·C·P_ji/(1 + C·P_jj) (the other axis's loop closed).
    pub open: Bode,
    /// The axis's closed loop T(jω) = L/(1 + L) (negative unity feedback) on the grid.
    pub closed: Bode,
    /// L's gain, phase and delay margins and the Nyquist count Z − P
    /// ([`crate::analysis::margins`] conventions).
    pub margins: Margins,
    /// L(jω) on the grid as (Re, Im) = |L|·(cos ∠L, sin ∠L), for a Nyquist plot.
    pub nyquist: (Vec<f64>, Vec<f64>),
    /// Zeros of L: the roots of its transfer function's numerator (empty when it has none or
    /// they cannot be found).
    pub zeros: Vec<Complex64>,
}

impl LoopAnalysis {
    /// The analysis of axis `axis` (0: X, 1: Y) of `lp` (its controllers set) on the
    /// frequencies `omega_rad_s`.
    ///
    /// L is the state-space loop gain of [`ThesisLoop::axis_loop_gain`], evaluated as
    /// C(jωI − A)⁻¹B + D on one Hessenberg reduction (O(n²) a point, any loop); T = L/(1 + L),
    /// its negative-feedback closure through a unit gain, from those values. The margins are found
    /// exactly at the crossings of L's transfer function: the gain crossover ω_gc where
    /// |L(jω_gc)| = 1 gives the phase margin 180° + ∠L(jω_gc), the phase crossover ω_pc where
    /// ∠L(jω_pc) = −180° gives the gain margin 1/|L(jω_pc)|.
    pub fn of_axis(lp: &ThesisLoop, axis: usize, omega_rad_s: &[f64]) -> Result<Self> {
        let l = lp.axis_loop_gain(axis)?;
        let fr = l.freq_response(omega_rad_s)?;
        let open = fr.bode(0, 0)?;
        // T = L/(1 + L) from L's values (one evaluation of the loop, not two).
        let t: Vec<Complex64> = fr
            .channel(0, 0)?
            .into_iter()
            .map(|v| v / (1.0 + v))
            .collect();
        let closed = FreqResponse::siso(omega_rad_s.to_vec(), t)?.bode(0, 0)?;
        // One transfer function for the margins and the zeros.
        let tf = l.to_tf(0, 0)?;
        let margins = margins(&tf)?;
        let zeros = tf.zeros().unwrap_or_default();
        let nyquist = open
            .mag
            .iter()
            .zip(&open.phase_deg)
            .map(|(m, p)| {
                let (mag, ph) = (*m, p.to_radians());
                (mag * ph.cos(), mag * ph.sin())
            })
            .unzip();
        Ok(Self {
            open,
            closed,
            margins,
            nyquist,
            zeros,
        })
    }

    /// The Gang of Four S, T, PS, CS on the analysis's grid, from L there and the axis's
    /// controller `c` (`analysis::loop_shape::gang_from_loop`).
    pub fn gang_of_four(&self, c: &crate::lti::tf::TransferFunction) -> Result<[Bode; 4]> {
        gang_of_four_on(&self.open.omega_rad_s, &self.nyquist, c)
    }
}

/// The Gang of Four on the grid `omega_rad_s` from L there as (Re, Im) (a
/// [`LoopAnalysis::nyquist`]) and the controller `c` (`analysis::loop_shape::gang_from_loop`).
pub fn gang_of_four_on(
    omega_rad_s: &[f64],
    l_re_im: &(Vec<f64>, Vec<f64>),
    c: &crate::lti::tf::TransferFunction,
) -> Result<[Bode; 4]> {
    let l: Vec<Complex64> = l_re_im
        .0
        .iter()
        .zip(&l_re_im.1)
        .map(|(re, im)| Complex64::new(*re, *im))
        .collect();
    let cv: Vec<Complex64> = omega_rad_s
        .iter()
        .map(|&wk| c.eval_at(Complex64::new(0.0, wk)))
        .collect();
    gang_from_loop(omega_rad_s, &l, &cv)
}

/// Ms, Mt and the disk margins of axis `axis` (0: X, 1: Y) of `lp` (its loop gain
/// [`ThesisLoop::axis_loop_gain`] alone: three H∞ norms, `analysis::loop_shape`).
pub fn axis_loop_shape(lp: &ThesisLoop, axis: usize) -> Result<LoopShape> {
    LoopShape::of_loop_gain(&lp.axis_loop_gain(axis)?)
}

/// One axis's loop-shaping view: the Gang of Four of its effective plant and controller on a
/// grid, and its peaks and disk margins (`analysis::loop_shape`).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisLoopShape {
    /// S, T, PS and CS on the grid, in that order. S and T are ratios; PS is in the plant's
    /// units (deflection per unit of controller output, m/A) and CS in its inverse (A/m).
    pub gang: [Bode; 4],
    /// Ms, Mt and the disk margins.
    pub shape: LoopShape,
}

impl AxisLoopShape {
    /// The loop-shaping view of axis `axis` (0: X, 1: Y) of `lp` on `omega_rad_s`.
    pub fn of_axis(lp: &ThesisLoop, axis: usize, omega_rad_s: &[f64]) -> Result<Self> {
        let p = lp.axis_plant(axis)?;
        let c = lp.controllers[axis].transfer_function()?.to_ss()?;
        let g = GangOfFour::new(&p, &c)?;
        Ok(Self {
            gang: g.bode(omega_rad_s)?,
            shape: LoopShape::of(&g)?,
        })
    }
}

/// What a disturbance response shows besides the deflections themselves.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ResponseAnalysis {
    /// The tip's X deflection x_k (m) and its velocity ẋ_k (m/s) by central differences,
    /// ẋ_k = (x_{k+1} − x_{k−1})/(2Δt), one-sided at the two ends: the phase portrait. Empty
    /// for a response of fewer than three samples.
    pub portrait: (Vec<f64>, Vec<f64>),
    /// The control forces F = k_F·i_c of the X and Y coil pairs, N (eqs 4.13, 5.12); empty
    /// when the response has no control currents.
    pub control_force_n: [Vec<f64>; 2],
    /// The largest control force |k_F|·max|i_c| over both pairs and the whole response, N
    /// (eq 1.2); `None` when the response has no control currents.
    pub peak_control_force_n: Option<f64>,
}

impl ResponseAnalysis {
    /// The analysis of the response `tr` sampled every `tr.t_s[1] − tr.t_s[0]`, with the
    /// force per unit control current `k_f_n_per_a` (k_F, N/A).
    pub fn of(tr: &Trajectory, k_f_n_per_a: f64) -> Self {
        let (ts, x) = (&tr.t_s, &tr.x_m);
        let portrait = if ts.len() > 2 {
            let dt = ts[1] - ts[0];
            let v: Vec<f64> = (0..x.len())
                .map(|k| {
                    let (a, b) = (k.saturating_sub(1), (k + 1).min(x.len() - 1));
                    (x[b] - x[a]) / ((b - a) as f64 * dt)
                })
                .collect();
            (x.clone(), v)
        } else {
            Default::default()
        };
        let (ix, iy) = &tr.control_current_a;
        let (control_force_n, peak_control_force_n) = if ix.len() == ts.len() {
            let force = |i: &[f64]| i.iter().map(|i| k_f_n_per_a * i).collect();
            let peak = ix.iter().chain(iy).fold(0.0f64, |a, v| a.max(v.abs())) * k_f_n_per_a.abs();
            ([force(ix), force(iy)], Some(peak))
        } else {
            Default::default()
        };
        Self {
            portrait,
            control_force_n,
            peak_control_force_n,
        }
    }
}

/// The amplitude spectra of a response's X and Y deflections.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ResponseSpectra {
    /// Bin frequencies from 0 up to the highest asked for, Hz.
    pub freq_hz: Vec<f64>,
    /// Amplitudes of X at those bins, in the unit of the samples given.
    pub x: Vec<f64>,
    /// Amplitudes of Y at those bins.
    pub y: Vec<f64>,
    /// Frequency of X's largest bin over the whole spectrum (to the Nyquist frequency), refined
    /// by a parabola through it and its neighbours, Hz; the bins below 4·(N/2)/n (N the padded
    /// length, n the samples) are skipped: they hold what the mean removal and the window
    /// leave of a settled offset.
    pub x_peak_hz: Option<f64>,
}

impl ResponseSpectra {
    /// The one-sided amplitude spectra (mean removed, Hann window, zero-padded to a power of
    /// two; see [`crate::numerics::spectrum::amplitude_spectrum`]) of `x` and `y`, sampled every `dt_s`, kept up to
    /// `max_hz`. Refused for fewer than 9 samples or signals of different lengths.
    pub fn of(x: &[f64], y: &[f64], dt_s: f64, max_hz: f64) -> Result<Self> {
        Self::with_plan(&Self::plan(x.len())?, x, y, dt_s, max_hz)
    }

    /// The plan of the spectra of `samples`-long responses (window weights and transform),
    /// to keep for [`ResponseSpectra::with_plan`] while the length stays.
    pub fn plan(samples: usize) -> Result<SpectrumPlan> {
        if samples <= 8 {
            return Err(too_short(samples, samples));
        }
        SpectrumPlan::new(samples, Window::Hann, 1)
    }

    /// Whether `plan` is the plan of `samples`-long responses.
    pub fn plan_fits(plan: &SpectrumPlan, samples: usize) -> bool {
        plan.fits(samples, Window::Hann, 1)
    }

    /// [`ResponseSpectra::of`] with the plan of [`ResponseSpectra::plan`] made already (the
    /// same numbers).
    pub fn with_plan(
        plan: &SpectrumPlan,
        x: &[f64],
        y: &[f64],
        dt_s: f64,
        max_hz: f64,
    ) -> Result<Self> {
        if x.len() <= 8 || x.len() != y.len() || !Self::plan_fits(plan, x.len()) {
            return Err(too_short(x.len(), y.len()));
        }
        let sx = plan.spectrum(x, dt_s)?;
        let sy = plan.spectrum(y, dt_s)?;
        let (f, ax) = sx.up_to(max_hz);
        let (_, ay) = sy.up_to(max_hz);
        let first = (4 * (sx.freq_hz.len() - 1) / x.len()).max(1);
        Ok(Self {
            freq_hz: f.to_vec(),
            x: ax.to_vec(),
            y: ay.to_vec(),
            x_peak_hz: sx.peak_hz(first),
        })
    }
}

fn too_short(x: usize, y: usize) -> SimError {
    SimError::InvalidArgument(format!(
        "spectra need two signals of one length (their plan's), more than 8 samples (got {x} and {y})"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::tune::{TuneSpec, Tuner};
    use crate::control::LeadLag;
    use crate::jig::{DecouplerChoice, JigModel};
    use crate::lti::freq::logspace;

    const START: LeadLag = LeadLag {
        a1: 20.0,
        a2: 100.0,
        a3: 40.0,
        a4: 400.0,
    };

    fn thesis_loop(decoupler: DecouplerChoice) -> ThesisLoop {
        JigModel::thesis().thesis_loop(decoupler, START).unwrap()
    }

    fn l_at(lp: &ThesisLoop, w: f64) -> Complex64 {
        lp.axis_loop_gain(0)
            .unwrap()
            .eval(Complex64::new(0.0, w))
            .unwrap()[(0, 0)]
    }

    #[test]
    fn an_axis_gang_of_four_is_that_of_its_loop_gain() {
        // P_eff·C is the loop gain the analysis uses: S = 1/(1 + L) and T = L/(1 + L) on
        // the grid, and the exact peaks are at least the grid's.
        for decoupler in DecouplerChoice::ALL {
            let lp = thesis_loop(decoupler);
            let omega = logspace(-1.0, 3.0, 300);
            let shape = AxisLoopShape::of_axis(&lp, 0, &omega).unwrap();
            let (mut s_peak, mut t_peak) = (0.0f64, 0.0f64);
            for (k, &w) in omega.iter().enumerate() {
                let l = l_at(&lp, w);
                let (s, t) = ((1.0 + l).inv(), l / (1.0 + l));
                assert!((shape.gang[0].mag[k] - s.norm()).abs() < 1e-9 * s.norm().max(1.0));
                assert!((shape.gang[1].mag[k] - t.norm()).abs() < 1e-9 * t.norm().max(1.0));
                s_peak = s_peak.max(s.norm());
                t_peak = t_peak.max(t.norm());
            }
            let stable = lp.linear().unwrap().is_stable().unwrap();
            if stable {
                assert!(
                    shape.shape.ms.norm >= s_peak * (1.0 - 1e-9),
                    "{decoupler:?}"
                );
                assert!(
                    shape.shape.mt.norm >= t_peak * (1.0 - 1e-9),
                    "{decoupler:?}"
                );
                assert!(
                    shape.shape.ms.norm < 1.5 * s_peak,
                    "{decoupler:?}: a finer grid"
                );
                // The S-based disk is 1/Ms.
                assert!((shape.shape.disk[2].alpha - 1.0 / shape.shape.ms.norm).abs() < 1e-12);
            } else {
                assert!(shape.shape.ms.norm.is_infinite());
                assert_eq!(shape.shape.balanced().alpha, 0.0);
            }
        }
        assert!(AxisLoopShape::of_axis(&thesis_loop(DecouplerChoice::None), 2, &[1.0]).is_err());
        // The analysis's own Gang of Four (from L on its grid and C) and shape agree with the
        // systems built from P_eff and C.
        let lp = thesis_loop(DecouplerChoice::Printed);
        let omega = logspace(-1.0, 3.0, 200);
        let a = LoopAnalysis::of_axis(&lp, 0, &omega).unwrap();
        let shape = AxisLoopShape::of_axis(&lp, 0, &omega).unwrap();
        let c = lp.controllers[0].transfer_function().unwrap();
        let gang = a.gang_of_four(&c).unwrap();
        for (g, h) in gang.iter().zip(&shape.gang) {
            for (x, y) in g.mag.iter().zip(&h.mag) {
                assert!((x - y).abs() <= 1e-7 * y.abs().max(1e-9), "{x} vs {y}");
            }
        }
        let from_l = axis_loop_shape(&lp, 0).unwrap();
        assert!((from_l.ms.norm - shape.shape.ms.norm).abs() < 1e-8 * shape.shape.ms.norm);
        assert!((from_l.mt.norm - shape.shape.mt.norm).abs() < 1e-8 * shape.shape.mt.norm);
        for (x, y) in from_l.disk.iter().zip(&shape.shape.disk) {
            assert!(
                (x.alpha - y.alpha).abs() < 1e-8 * y.alpha.max(1.0),
                "{x:?} {y:?}"
            );
        }
    }

    #[test]
    fn the_curves_are_the_loop_gain_and_its_closed_loop_evaluated_directly() {
        let lp = thesis_loop(DecouplerChoice::Printed);
        let omega = logspace(-1.0, 3.0, 400);
        let a = LoopAnalysis::of_axis(&lp, 0, &omega).unwrap();
        assert_eq!(a.open.omega_rad_s, omega);
        assert_eq!((a.nyquist.0.len(), a.closed.mag.len()), (400, 400));
        for k in [0, 57, 123, 250, 399] {
            let w = omega[k];
            let l = l_at(&lp, w);
            let got = Complex64::new(a.nyquist.0[k], a.nyquist.1[k]);
            assert!((got - l).norm() <= 1e-9 * l.norm(), "ω = {w}: {got} vs {l}");
            assert!((a.open.mag[k] - l.norm()).abs() <= 1e-9 * l.norm());
            let t = l / (1.0 + l);
            assert!(
                (a.closed.mag[k] - t.norm()).abs() <= 1e-8 * t.norm(),
                "ω = {w}: |T| {} vs {}",
                a.closed.mag[k],
                t.norm()
            );
        }
    }

    #[test]
    fn the_margins_are_read_where_the_loop_gain_crosses() {
        let controllers = [
            START,
            LeadLag {
                a1: 45.0,
                a2: 30.0,
                a3: 16.0,
                a4: 50.0,
            },
            LeadLag {
                a1: 60.0,
                a2: 900.0,
                a3: 20.0,
                a4: 5.0,
            },
        ];
        let (mut gain_crossings, mut phase_crossings) = (0, 0);
        for decoupler in [DecouplerChoice::Printed, DecouplerChoice::None] {
            for c in controllers {
                let lp = JigModel::thesis().thesis_loop(decoupler, c).unwrap();
                let a = LoopAnalysis::of_axis(&lp, 0, &[1.0, 10.0]).unwrap();
                let m = &a.margins;
                // Every gain crossover: |L(jω_gc)| = 1, the phase margin 180° + ∠L there.
                for g in &m.gain_crossings {
                    let l = l_at(&lp, g.omega_rad_s);
                    assert!((l.norm() - 1.0).abs() < 1e-9, "|L(jω_gc)| = {}", l.norm());
                    let pm = (l.arg().to_degrees() + 360.0).rem_euclid(360.0) - 180.0;
                    assert!((pm - g.phase_margin_deg).abs() < 1e-6, "{pm} vs {g:?}");
                    gain_crossings += 1;
                }
                // Every phase crossover: L(jω_pc) is real and negative, and scaled by the gain
                // margin it reaches −1: 1 + GM·L(jω_pc) = 0.
                for p in &m.phase_crossings {
                    let l = l_at(&lp, p.omega_rad_s);
                    assert!(l.re < 0.0 && l.im.abs() < 1e-9 * l.norm(), "L(jω_pc) = {l}");
                    let miss = (1.0 + p.gain_margin * l).norm();
                    assert!(miss < 1e-9, "|1 + GM·L(jω_pc)| = {miss}");
                    phase_crossings += 1;
                }
                // The reported margins are among them, and the Nyquist verdict is the whole
                // loop's poles' verdict.
                if let Some(w) = m.phase_margin_omega_rad_s {
                    assert!(m.gain_crossings.iter().any(|g| g.omega_rad_s == w));
                }
                if let Some(w) = m.gain_margin_omega_rad_s {
                    assert!(m.phase_crossings.iter().any(|p| p.omega_rad_s == w));
                }
                let poles = lp.linear().unwrap().poles().unwrap();
                let stable = poles.iter().all(|p| p.re < 0.0);
                assert_eq!(stable, m.closed_loop_rhp_poles == 0, "{decoupler:?} {c:?}");
            }
        }
        assert!(gain_crossings >= 6 && phase_crossings >= 6);
    }

    #[test]
    fn the_zeros_are_where_the_loop_gain_vanishes() {
        let lp = thesis_loop(DecouplerChoice::Printed);
        let a = LoopAnalysis::of_axis(&lp, 0, &[1.0]).unwrap();
        assert!(!a.zeros.is_empty());
        let tf = lp.axis_loop_gain(0).unwrap().to_tf(0, 0).unwrap();
        let num = tf.num();
        assert_eq!(a.zeros.len(), num.degree());
        for z in &a.zeros {
            // |N(z)| against the size of its terms, Σ|c_i|·|z|^i.
            let terms: f64 = num
                .coeffs()
                .iter()
                .enumerate()
                .map(|(i, c)| c.abs() * z.norm().powi(i as i32))
                .sum();
            let n = num.eval_complex(*z).norm();
            assert!(n <= 1e-9 * terms, "N({z}) = {n} (terms {terms})");
        }
    }

    #[test]
    fn the_response_gives_the_portrait_and_the_forces() {
        let lp = thesis_loop(DecouplerChoice::Printed);
        let tuner = Tuner::new(lp.clone(), TuneSpec::default()).unwrap();
        let theta = [START.a1, START.a2, START.a3, START.a4];
        let (ev, tr) = tuner.evaluate_with_trajectory(&theta).unwrap();
        let tr = tr.expect("a stable loop");
        let kf = lp.reading.force_per_control_current_n_per_a;
        let r = ResponseAnalysis::of(&tr, kf);
        let (x, v) = &r.portrait;
        assert_eq!(x, &tr.x_m);
        let dt = tr.t_s[1] - tr.t_s[0];
        assert_eq!(v[0], (tr.x_m[1] - tr.x_m[0]) / dt);
        let k = 500;
        assert!((v[k] - (tr.x_m[k + 1] - tr.x_m[k - 1]) / (2.0 * dt)).abs() <= 1e-12 * v[k].abs());
        // The peak force is k_F times the evaluation's peak control current.
        let want = (ev.peak_current_a - tuner.spec.bias_a) * kf.abs();
        let got = r.peak_control_force_n.unwrap();
        assert!((got - want).abs() <= 1e-9 * want, "{got} vs {want}");
        assert_eq!(r.control_force_n[1][k], kf * tr.control_current_a.1[k]);
        // A response without currents has no forces.
        let bare = Trajectory {
            control_current_a: (Vec::new(), Vec::new()),
            ..tr
        };
        let r = ResponseAnalysis::of(&bare, kf);
        assert!(r.peak_control_force_n.is_none() && r.control_force_n[0].is_empty());
        assert!(!r.portrait.0.is_empty());
    }

    #[test]
    fn the_spectra_find_the_tone_and_stop_at_the_highest_frequency() {
        let (n, dt) = (10_001, 1e-3);
        let tone = |f: f64, a: f64| -> Vec<f64> {
            (0..n)
                .map(|k| 3.0 + a * (std::f64::consts::TAU * f * k as f64 * dt).sin())
                .collect()
        };
        let s = ResponseSpectra::of(&tone(13.2, 2.0), &tone(80.0, 1.0), dt, 50.0).unwrap();
        assert!(s.freq_hz.last().is_some_and(|&f| f <= 50.0));
        assert_eq!((s.x.len(), s.y.len()), (s.freq_hz.len(), s.freq_hz.len()));
        let peak = s.x_peak_hz.unwrap();
        assert!((peak - 13.2).abs() < 0.02, "{peak}");
        // Y's tone lies above the bins kept.
        assert!(
            s.y.iter().all(|a| *a < 0.05),
            "{:?}",
            s.y.iter().fold(0.0f64, |m, a| m.max(*a))
        );
        // A kept plan gives the same numbers.
        let plan = ResponseSpectra::plan(n).unwrap();
        let again = ResponseSpectra::with_plan(&plan, &tone(13.2, 2.0), &tone(80.0, 1.0), dt, 50.0);
        assert_eq!(again.unwrap(), s);
        assert!(ResponseSpectra::with_plan(&plan, &[1.0; 20], &[1.0; 20], dt, 50.0).is_err());
        assert!(ResponseSpectra::of(&[1.0; 8], &[1.0; 8], dt, 50.0).is_err());
        assert!(ResponseSpectra::of(&[1.0; 20], &[1.0; 19], dt, 50.0).is_err());
    }
}
