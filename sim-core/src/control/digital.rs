//! Controllers for the bench: a continuous controller (eq 4.4 or a PID) discretised at a
//! chosen rate, as the difference equation a digital board runs, in floating point and in
//! Q15 fixed point.
//!
//! The thesis ran its controller on a dSPACE board at the position sensor's 100 Hz (appendix
//! A.5). Two discretisations are offered:
//! - **Tustin** (bilinear), s = K·(z − 1)/(z + 1) with K = 2/T, or, pre-warped at f_p,
//!   K = ω_p / tan(ω_p T/2) (ω_p = 2π f_p) so that C(z) equals C(s) exactly at f_p;
//! - **ZOH** (zero-order hold), the exact step-invariant equivalent
//!   (`StateSpace::c2d_zoh`), the one [`crate::control::closed_loop::ThesisLoop::run`] used before the
//!   method could be chosen.
//!
//! Both give C(z) = (b₀ + b₁z⁻¹ + … + bₙz⁻ⁿ)/(1 + a₁z⁻¹ + … + aₙz⁻ⁿ), run here in transposed
//! direct form II (one state per order, no allocation per sample).
//!
//! The fixed-point realisation ([`Q15Controller`]) scales the error by a full-scale input
//! (m ↦ 1.0) and the current demand by a full-scale output (A ↦ 1.0), both Q15 words (`i16`),
//! stores every coefficient as a 16-bit (classic Q15) or 32-bit word with a common
//! power-of-two scaling 2^F (F chosen as large as fits the largest coefficient), and runs
//! direct form I (past inputs and outputs kept as `i16`, so the output's rounding and
//! saturation is the only quantisation point) with the products summed in a 64-bit
//! accumulator. [`Q15Report`] says what the quantisation costs: with poles close to z = 1 (a
//! slow controller pole at a fast rate) 16-bit coefficients move the DC gain by several per
//! cent, which is why 32-bit coefficients are offered.
//!
//! Hand-written: the polynomial substitution of Tustin's rule is a few lines over the
//! coefficient lists; no maintained Rust crate offers controller discretisation with
//! pre-warping or a fixed-point realisation of it.

use crate::error::{ensure_finite, Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::tf::TransferFunction;
use crate::lti::{Discrete, Lti};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How a continuous controller is turned into a difference equation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub enum Discretisation {
    /// Tustin's bilinear rule, pre-warped at `prewarp_hz` when given (0 < f_p < f_s/2).
    Tustin {
        /// The frequency, Hz, at which C(z) matches C(s) exactly; `None`: K = 2/T.
        prewarp_hz: Option<f64>,
    },
    /// Zero-order hold: exact for inputs held constant between samples.
    #[default]
    Zoh,
}

impl Discretisation {
    /// A short description ("Tustin, pre-warped at 10 Hz", "ZOH").
    pub fn label(&self) -> String {
        match self {
            Discretisation::Tustin { prewarp_hz: None } => "Tustin".into(),
            Discretisation::Tustin {
                prewarp_hz: Some(f),
            } => format!("Tustin, pre-warped at {f} Hz"),
            Discretisation::Zoh => "ZOH".into(),
        }
    }

    /// The bilinear rule's constant K in s = K(z − 1)/(z + 1), 1/s; `None` for ZOH.
    pub fn tustin_constant_per_s(&self, dt_s: f64) -> Result<Option<f64>> {
        check_dt(dt_s)?;
        match *self {
            Discretisation::Zoh => Ok(None),
            Discretisation::Tustin { prewarp_hz: None } => Ok(Some(2.0 / dt_s)),
            Discretisation::Tustin {
                prewarp_hz: Some(f),
            } => {
                let nyquist_hz = 0.5 / dt_s;
                if !(f.is_finite() && f > 0.0 && f < nyquist_hz) {
                    return Err(SimError::InvalidArgument(format!(
                        "the pre-warping frequency must lie in (0, {nyquist_hz} Hz) (below the \
                         Nyquist frequency), got {f} Hz"
                    )));
                }
                let w = 2.0 * PI * f;
                Ok(Some(w / (0.5 * w * dt_s).tan()))
            }
        }
    }
}

fn check_dt(dt_s: f64) -> Result<()> {
    if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= 1e3) {
        return Err(SimError::InvalidArgument(format!(
            "the sample time must be positive and finite, got {dt_s} s"
        )));
    }
    Ok(())
}

/// A sample rate in Hz as a sample time in s, checked (0.001 Hz to 1 MHz).
pub fn sample_time_s(rate_hz: f64) -> Result<f64> {
    if !(rate_hz.is_finite() && (1e-3..=1e6).contains(&rate_hz)) {
        return Err(SimError::InvalidArgument(format!(
            "the sample rate must lie in 0.001 Hz … 1 MHz, got {rate_hz} Hz"
        )));
    }
    Ok(1.0 / rate_hz)
}

/// A discrete controller as its difference equation
/// u[k] = Σᵢ bᵢ e[k − i] − Σᵢ₌₁ aᵢ u[k − i], normalised so a₀ = 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscreteController {
    /// Numerator b₀…bₙ (coefficients of z⁰, z⁻¹, …, z⁻ⁿ).
    pub b: Vec<f64>,
    /// Denominator a₀ = 1, a₁…aₙ.
    pub a: Vec<f64>,
    /// Sample time, s.
    pub dt_s: f64,
    /// How it was obtained.
    pub method: Discretisation,
}

/// The memory of a [`DiscreteController`] (transposed direct form II), allocated once.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerState {
    z: Vec<f64>,
}

impl ControllerState {
    /// Back to rest (all past inputs and outputs zero).
    pub fn reset(&mut self) {
        self.z.iter_mut().for_each(|v| *v = 0.0);
    }
}

/// Convolution of two coefficient lists (polynomial product, any consistent order).
fn convolve(p: &[f64], q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; p.len() + q.len() - 1];
    for (i, a) in p.iter().enumerate() {
        for (j, b) in q.iter().enumerate() {
            out[i + j] += a * b;
        }
    }
    out
}

/// Descending coefficients padded on the left with zeros to `len`.
fn padded(descending: &[f64], len: usize) -> Vec<f64> {
    let mut v = vec![0.0; len.saturating_sub(descending.len())];
    v.extend_from_slice(descending);
    v
}

impl DiscreteController {
    /// Discretises the continuous controller `c` (proper) with sample time `dt_s`.
    ///
    /// Tustin: with N(s) = Σ nᵢ sⁱ and D(s) = Σ dᵢ sⁱ of degree n, C(z) has the numerator
    /// Σ nᵢ Kⁱ (z − 1)ⁱ (z + 1)ⁿ⁻ⁱ and the denominator built the same way from D. ZOH: the
    /// controller-canonical realisation of `c` discretised exactly, then its transfer
    /// function in z.
    pub fn new(c: &TransferFunction, dt_s: f64, method: Discretisation) -> Result<Self> {
        check_dt(dt_s)?;
        c.ensure_proper()?;
        let n = c.den().degree();
        let num = padded(&c.num().to_descending(), n + 1);
        let den = c.den().to_descending();
        let (b, a) = match method.tustin_constant_per_s(dt_s)? {
            Some(k) => {
                // Coefficient of sⁱ sits at index n − i of the descending lists.
                let map = |coeffs: &[f64]| {
                    let mut out = vec![0.0; n + 1];
                    for i in 0..=n {
                        let mut term = vec![coeffs[n - i] * k.powi(i as i32)];
                        for _ in 0..i {
                            term = convolve(&term, &[1.0, -1.0]);
                        }
                        for _ in i..n {
                            term = convolve(&term, &[1.0, 1.0]);
                        }
                        for (o, t) in out.iter_mut().zip(&term) {
                            *o += t;
                        }
                    }
                    out
                };
                (map(&num), map(&den))
            }
            None => {
                let d = c.to_ss()?.c2d_zoh(dt_s)?;
                if n == 0 {
                    (vec![d.d()[(0, 0)]], vec![1.0])
                } else {
                    // The same matrices read in z: the realiser's polynomials are C(z)'s.
                    let as_s = StateSpace::new(
                        d.a().clone(),
                        d.b().clone(),
                        d.c().clone(),
                        d.d().clone(),
                    )?;
                    let tf = as_s.to_tf(0, 0)?;
                    (
                        padded(&tf.num().to_descending(), n + 1),
                        padded(&tf.den().to_descending(), n + 1),
                    )
                }
            }
        };
        let a0 = a[0];
        if a0 == 0.0 || !a0.is_finite() {
            return Err(SimError::Numerical(
                "the discretised controller has a pole at z = ∞ (a continuous pole at s = K)"
                    .into(),
            ));
        }
        let b: Vec<f64> = b.iter().map(|v| v / a0).collect();
        let a: Vec<f64> = a.iter().map(|v| v / a0).collect();
        ensure_finite("discretised controller", b.iter().chain(&a))?;
        Ok(Self { b, a, dt_s, method })
    }

    /// The order n (number of past samples remembered).
    pub fn order(&self) -> usize {
        self.a.len().saturating_sub(1)
    }

    /// A state at rest for this controller.
    pub fn state(&self) -> ControllerState {
        ControllerState {
            z: vec![0.0; self.order()],
        }
    }

    /// One sample: the output u[k] for the input e[k], updating `state` (transposed direct
    /// form II: u = b₀e + z₀, zᵢ = bᵢ₊₁e − aᵢ₊₁u + zᵢ₊₁). No allocation.
    pub fn step(&self, state: &mut ControllerState, e: f64) -> f64 {
        let n = self.order().min(state.z.len());
        let u = self.b[0] * e + state.z.first().copied().unwrap_or(0.0);
        for i in 0..n {
            let next = if i + 1 < n { state.z[i + 1] } else { 0.0 };
            state.z[i] = self.b[i + 1] * e - self.a[i + 1] * u + next;
        }
        u
    }

    /// Filters `input` from rest into `output` (the shorter length is used).
    pub fn filter(&self, input: &[f64], output: &mut [f64]) {
        let mut st = self.state();
        for (o, e) in output.iter_mut().zip(input) {
            *o = self.step(&mut st, *e);
        }
    }

    /// The response to a step of `amplitude` over `samples` samples, from rest.
    pub fn step_response(&self, amplitude: f64, samples: usize) -> Vec<f64> {
        let mut st = self.state();
        (0..samples)
            .map(|_| self.step(&mut st, amplitude))
            .collect()
    }

    /// C(z) as a transfer function in z (descending powers).
    pub fn transfer_function_z(&self) -> Result<TransferFunction> {
        TransferFunction::from_coeffs(&self.b, &self.a)
    }

    /// A discrete state-space realisation (controller-canonical in z).
    pub fn to_ss(&self) -> Result<StateSpace<Discrete>> {
        let c = self.transfer_function_z()?.to_ss()?;
        StateSpace::new_discrete(
            c.a().clone(),
            c.b().clone(),
            c.c().clone(),
            c.d().clone(),
            self.dt_s,
        )
    }

    /// C(1): the gain to a constant input, or ∞ with a pole at z = 1 (integral action).
    pub fn dc_gain(&self) -> f64 {
        let den: f64 = self.a.iter().sum();
        let num: f64 = self.b.iter().sum();
        if den == 0.0 {
            f64::INFINITY
        } else {
            num / den
        }
    }

    /// Samples for a step response to settle: until the slowest pole's mode has decayed to
    /// 10⁻⁶ (ln 10⁻⁶ / ln |z|max), within 100 … 10⁶; 10⁶ with a pole on the unit circle.
    pub fn settling_samples(&self) -> Result<usize> {
        let poles = self.transfer_function_z()?.poles()?;
        let r = poles.iter().map(|p| p.norm()).fold(0.0f64, f64::max);
        let n = if r >= 1.0 {
            1e6
        } else if r == 0.0 {
            100.0
        } else {
            (1e-6f64.ln() / r.ln()).ceil().clamp(100.0, 1e6)
        };
        Ok(n as usize)
    }
}

/// The largest value of a Q15 word, 1 − 2⁻¹⁵.
const Q15_MAX: i64 = i16::MAX as i64;
/// The smallest, −1.
const Q15_MIN: i64 = i16::MIN as i64;
/// 2¹⁵: one in Q15.
const Q15_ONE: f64 = 32768.0;

/// The word that holds each fixed-point coefficient.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum CoefficientWord {
    /// `int16_t`: classic Q15 arithmetic (16 × 16-bit products).
    I16,
    /// `int32_t` (16 × 32-bit products): the DC gain survives poles near z = 1.
    #[default]
    I32,
}

impl CoefficientWord {
    /// Bits of the word.
    pub fn bits(&self) -> u32 {
        match self {
            CoefficientWord::I16 => 16,
            CoefficientWord::I32 => 32,
        }
    }

    /// The largest value the word holds.
    pub fn max(&self) -> i64 {
        match self {
            CoefficientWord::I16 => i16::MAX as i64,
            CoefficientWord::I32 => i32::MAX as i64,
        }
    }

    /// The C type of the word.
    pub fn c_type(&self) -> &'static str {
        match self {
            CoefficientWord::I16 => "int16_t",
            CoefficientWord::I32 => "int32_t",
        }
    }
}

/// A Q15 fixed-point realisation of a [`DiscreteController`] (direct form I).
///
/// Signals: e_q = round(e / e_fs · 2¹⁵) and u = u_q / 2¹⁵ · u_fs, both saturated to
/// [−1, 1 − 2⁻¹⁵]. Coefficients: the normalised difference equation
/// u/u_fs = Σ bᵢ (e_fs/u_fs) e/e_fs − Σ aᵢ u/u_fs, each stored as round(c · 2^F) in the
/// chosen [`CoefficientWord`].
/// A sample: acc = Σ b_qᵢ e_q[k−i] − Σ a_qᵢ u_q[k−i] (i64), u_q = sat((acc + 2^(F−1)) >> F).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Q15Controller {
    /// Quantised numerator b_q₀…b_qₙ (within the coefficient word's range).
    pub b_q: Vec<i32>,
    /// Quantised denominator a_q₀…a_qₙ (a_q₀ = 2^F, not used in the sum).
    pub a_q: Vec<i32>,
    /// The word each coefficient is stored in.
    pub word: CoefficientWord,
    /// Fractional bits F of the coefficients (value = q / 2^F).
    pub frac_bits: u32,
    /// The error that maps to full scale (1.0), m.
    pub input_full_scale_m: f64,
    /// The current demand at full scale (1.0), A.
    pub output_full_scale_a: f64,
    /// The normalised coefficients before quantisation: b·e_fs/u_fs.
    pub b_scaled: Vec<f64>,
    /// The denominator before quantisation (a₀ = 1).
    pub a_scaled: Vec<f64>,
}

/// The memory of a [`Q15Controller`]: past inputs and outputs in Q15.
#[derive(Debug, Clone, PartialEq)]
pub struct Q15State {
    x: Vec<i16>,
    y: Vec<i16>,
}

/// What quantising to Q15 costs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Q15Report {
    /// The coefficient word.
    pub word: CoefficientWord,
    /// Fractional bits of the coefficients.
    pub frac_bits: u32,
    /// Worst |c_q/2^F − c| over the normalised coefficients (at most 2^−(F+1)).
    pub worst_coefficient_error: f64,
    /// C(1) of the floating-point controller, A/m.
    pub dc_gain_float_a_per_m: f64,
    /// C(1) of the quantised coefficients, A/m.
    pub dc_gain_fixed_a_per_m: f64,
    /// Whether every pole of the quantised denominator is inside the unit circle.
    pub quantised_poles_stable: bool,
    /// The step used: amplitude, m (within half of full scale and keeping the floating-point
    /// output inside 90% of full scale).
    pub step_amplitude_m: f64,
    /// Samples of the step compared.
    pub samples: usize,
    /// Max |u_Q15 − u_float| over the step, A.
    pub max_step_error_a: f64,
    /// The same relative to the floating-point output's peak.
    pub max_step_error_relative: f64,
    /// Samples at which the Q15 output saturated.
    pub saturated_samples: usize,
}

/// Rounds to nearest and saturates to an `i16`.
fn sat_i16(v: f64) -> i16 {
    v.round().clamp(Q15_MIN as f64, Q15_MAX as f64) as i16
}

/// Rounds to nearest and saturates to a coefficient word.
fn sat_word(v: f64, word: CoefficientWord) -> i32 {
    v.round()
        .clamp(-(word.max() as f64) - 1.0, word.max() as f64) as i32
}

impl Q15Controller {
    /// Quantises `c` for an error full scale `input_full_scale_m` (m) and a current full
    /// scale `output_full_scale_a` (A), coefficients in `word`. F is the largest in 0…30 with
    /// every scaled coefficient inside the word's range; an error when even F = 0 does not fit.
    pub fn new(
        c: &DiscreteController,
        input_full_scale_m: f64,
        output_full_scale_a: f64,
        word: CoefficientWord,
    ) -> Result<Self> {
        ensure_finite(
            "fixed-point full scales",
            [input_full_scale_m, output_full_scale_a].iter(),
        )?;
        if input_full_scale_m <= 0.0 || output_full_scale_a <= 0.0 {
            return Err(SimError::InvalidArgument(
                "the fixed-point full scales must be positive".into(),
            ));
        }
        let k = input_full_scale_m / output_full_scale_a;
        let b_scaled: Vec<f64> = c.b.iter().map(|v| v * k).collect();
        let a_scaled = c.a.clone();
        ensure_finite("scaled coefficients", b_scaled.iter())?;
        let biggest = b_scaled
            .iter()
            .chain(&a_scaled)
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let frac_bits = (0..=30u32)
            .rev()
            .find(|&f| (biggest * 2f64.powi(f as i32)).round() <= word.max() as f64)
            .ok_or_else(|| {
                SimError::InvalidArgument(format!(
                    "a coefficient of {biggest:.3e} does not fit an {} at these full scales; \
                     raise the output full scale or lower the input full scale",
                    word.c_type()
                ))
            })?;
        let scale = 2f64.powi(frac_bits as i32);
        Ok(Self {
            b_q: b_scaled.iter().map(|v| sat_word(v * scale, word)).collect(),
            a_q: a_scaled.iter().map(|v| sat_word(v * scale, word)).collect(),
            word,
            frac_bits,
            input_full_scale_m,
            output_full_scale_a,
            b_scaled,
            a_scaled,
        })
    }

    /// A state at rest.
    pub fn state(&self) -> Q15State {
        Q15State {
            x: vec![0; self.b_q.len()],
            y: vec![0; self.a_q.len().saturating_sub(1)],
        }
    }

    /// The error in m as a Q15 word (rounded, saturated).
    pub fn quantise_input(&self, e_m: f64) -> i16 {
        sat_i16(e_m / self.input_full_scale_m * Q15_ONE)
    }

    /// A Q15 output word as a current demand, A.
    pub fn output_a(&self, u_q: i16) -> f64 {
        u_q as f64 / Q15_ONE * self.output_full_scale_a
    }

    /// One sample in integer arithmetic (bit-for-bit what the exported C does).
    pub fn step(&self, state: &mut Q15State, e_q: i16) -> i16 {
        if let Some(last) = state.x.len().checked_sub(1) {
            state.x.copy_within(0..last, 1);
            state.x[0] = e_q;
        }
        let mut acc: i64 = 0;
        for (b, x) in self.b_q.iter().zip(&state.x) {
            acc += *b as i64 * *x as i64;
        }
        for (a, y) in self.a_q.iter().skip(1).zip(&state.y) {
            acc -= *a as i64 * *y as i64;
        }
        let rounded = if self.frac_bits == 0 {
            acc
        } else {
            (acc + (1i64 << (self.frac_bits - 1))) >> self.frac_bits
        };
        let u = rounded.clamp(Q15_MIN, Q15_MAX) as i16;
        if let Some(last) = state.y.len().checked_sub(1) {
            state.y.copy_within(0..last, 1);
            state.y[0] = u;
        }
        u
    }

    /// The quantised coefficients as values (q / 2^F), numerator and denominator.
    pub fn quantised_coefficients(&self) -> (Vec<f64>, Vec<f64>) {
        let s = 2f64.powi(-(self.frac_bits as i32));
        (
            self.b_q.iter().map(|&q| q as f64 * s).collect(),
            self.a_q.iter().map(|&q| q as f64 * s).collect(),
        )
    }

    /// Runs the Q15 controller and the floating-point one on the same step and reports the
    /// quantisation's cost. `samples`: `None` for [`DiscreteController::settling_samples`].
    pub fn report(&self, float: &DiscreteController, samples: Option<usize>) -> Result<Q15Report> {
        let samples = match samples {
            Some(n) if (1..=10_000_000).contains(&n) => n,
            Some(n) => {
                return Err(SimError::InvalidArgument(format!(
                    "1 to 10⁷ samples, got {n}"
                )))
            }
            None => float.settling_samples()?,
        };
        let unit = float.step_response(1.0, samples);
        let peak_per_m = unit.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut amplitude = 0.5 * self.input_full_scale_m;
        if peak_per_m * amplitude > 0.9 * self.output_full_scale_a {
            amplitude = 0.9 * self.output_full_scale_a / peak_per_m;
        }
        let (errors, saturated) = self.step_errors(float, amplitude, samples);
        let max_err = errors.iter().fold(0.0f64, |m, v| m.max(*v));
        let (bq, aq) = self.quantised_coefficients();
        let worst = bq
            .iter()
            .zip(&self.b_scaled)
            .chain(aq.iter().zip(&self.a_scaled))
            .map(|(q, c)| (q - c).abs())
            .fold(0.0f64, f64::max);
        let k = self.output_full_scale_a / self.input_full_scale_m;
        let dc_fixed = {
            let (n, d): (f64, f64) = (bq.iter().sum(), aq.iter().sum());
            if d == 0.0 {
                f64::INFINITY
            } else {
                n / d * k
            }
        };
        let stable = TransferFunction::from_coeffs(&bq, &aq)?
            .poles()?
            .iter()
            .all(|p| p.norm() < 1.0);
        let peak_out = peak_per_m * amplitude;
        Ok(Q15Report {
            word: self.word,
            frac_bits: self.frac_bits,
            worst_coefficient_error: worst,
            dc_gain_float_a_per_m: float.dc_gain(),
            dc_gain_fixed_a_per_m: dc_fixed,
            quantised_poles_stable: stable,
            step_amplitude_m: amplitude,
            samples,
            max_step_error_a: max_err,
            max_step_error_relative: if peak_out > 0.0 {
                max_err / peak_out
            } else {
                0.0
            },
            saturated_samples: saturated,
        })
    }

    /// |u_Q15 − u_float| per sample of a step of `amplitude_m`, and the saturated samples.
    fn step_errors(
        &self,
        float: &DiscreteController,
        amplitude_m: f64,
        samples: usize,
    ) -> (Vec<f64>, usize) {
        let mut fs = float.state();
        let mut qs = self.state();
        let e_q = self.quantise_input(amplitude_m);
        let mut saturated = 0;
        let errors = (0..samples)
            .map(|_| {
                let u = float.step(&mut fs, amplitude_m);
                let uq = self.step(&mut qs, e_q);
                if uq == i16::MAX || uq == i16::MIN {
                    saturated += 1;
                }
                (self.output_a(uq) - u).abs()
            })
            .collect();
        (errors, saturated)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{thesis_table_5_6, LeadLag, Pid};
    use num_complex::Complex64;

    fn iae() -> TransferFunction {
        thesis_table_5_6()[1]
            .controller
            .transfer_function()
            .unwrap()
    }

    fn eval_z(c: &DiscreteController, z: Complex64) -> Complex64 {
        let zi = 1.0 / z;
        let p = |v: &[f64]| {
            v.iter()
                .rev()
                .fold(Complex64::new(0.0, 0.0), |acc, c| acc * zi + c)
        };
        p(&c.b) / p(&c.a)
    }

    #[test]
    fn prewarped_tustin_matches_the_continuous_controller_at_its_frequency() {
        let c = iae();
        let dt = 0.01;
        for f in [0.5, 5.0, 30.0] {
            let d = DiscreteController::new(
                &c,
                dt,
                Discretisation::Tustin {
                    prewarp_hz: Some(f),
                },
            )
            .unwrap();
            let w = 2.0 * PI * f;
            let want = c.eval_at(Complex64::new(0.0, w));
            let got = eval_z(&d, Complex64::from_polar(1.0, w * dt));
            assert!(
                (got - want).norm() < 1e-10 * want.norm(),
                "{f}: {got} vs {want}"
            );
            assert_eq!(d.a[0], 1.0);
        }
        // Plain Tustin keeps the DC gain exactly.
        let d =
            DiscreteController::new(&c, dt, Discretisation::Tustin { prewarp_hz: None }).unwrap();
        let dc = c.eval_at(Complex64::new(0.0, 0.0)).re;
        assert!((d.dc_gain() - dc).abs() < 1e-9 * dc.abs());
        // At or beyond Nyquist: refused.
        for f in [50.0, 80.0, -1.0, f64::NAN] {
            assert!(DiscreteController::new(
                &c,
                dt,
                Discretisation::Tustin {
                    prewarp_hz: Some(f)
                }
            )
            .is_err());
        }
    }

    #[test]
    fn zoh_is_step_invariant() {
        // The ZOH equivalent's step response equals the continuous step response at the
        // sample instants.
        let c = iae();
        let dt = 0.01;
        let d = DiscreteController::new(&c, dt, Discretisation::Zoh).unwrap();
        let y = d.step_response(1.0, 300);
        let exact = crate::sim::ExactStep::new(&c.to_ss().unwrap(), 0, 0).unwrap();
        for (k, v) in y.iter().enumerate() {
            let want = exact.value(k as f64 * dt).unwrap();
            assert!(
                (v - want).abs() < 1e-9 * want.abs().max(1.0),
                "{k}: {v} vs {want}"
            );
        }
        // The state-space realisation in z steps the same.
        let ss = d.to_ss().unwrap();
        let mut ws = crate::sim::SimWorkspace::new(&ss);
        for v in &y {
            let got = ws.step(&ss, &[1.0])[0];
            assert!((got - v).abs() < 1e-9 * v.abs().max(1.0));
        }
    }

    #[test]
    fn pid_and_static_gains_discretise() {
        let pid = Pid {
            kp: 2.0,
            ki: 5.0,
            kd: 0.1,
            filter_s: 0.01,
        }
        .transfer_function()
        .unwrap();
        for m in [
            Discretisation::Zoh,
            Discretisation::Tustin { prewarp_hz: None },
        ] {
            let d = DiscreteController::new(&pid, 0.001, m).unwrap();
            assert_eq!(d.order(), 2);
            assert!(d.dc_gain().abs() > 1e9, "integral action: {}", d.dc_gain());
            assert!(d.settling_samples().unwrap() == 1_000_000);
        }
        let k = TransferFunction::from_coeffs(&[3.0], &[1.0]).unwrap();
        let d = DiscreteController::new(&k, 0.01, Discretisation::Zoh).unwrap();
        assert_eq!((d.b.clone(), d.a.clone()), (vec![3.0], vec![1.0]));
        assert_eq!(d.step_response(2.0, 3), vec![6.0; 3]);
        let improper = TransferFunction::from_coeffs(&[1.0, 0.0], &[1.0]).unwrap();
        assert!(DiscreteController::new(&improper, 0.01, Discretisation::Zoh).is_err());
        assert!(DiscreteController::new(&k, 0.0, Discretisation::Zoh).is_err());
    }

    #[test]
    fn q15_tracks_the_floating_point_controller() {
        let c = LeadLag {
            a1: 20.0,
            a2: 100.0,
            a3: 40.0,
            a4: 400.0,
        }
        .transfer_function()
        .unwrap();
        let d =
            DiscreteController::new(&c, 0.01, Discretisation::Tustin { prewarp_hz: None }).unwrap();
        let q = Q15Controller::new(&d, 0.02, 1.0, CoefficientWord::I16).unwrap();
        let (bq, aq) = q.quantised_coefficients();
        assert_eq!(aq[0], 1.0);
        for (x, y) in bq.iter().zip(&q.b_scaled).chain(aq.iter().zip(&q.a_scaled)) {
            assert!((x - y).abs() <= 0.5f64.powi(q.frac_bits as i32 + 1) + 1e-18);
        }
        let r = q.report(&d, None).unwrap();
        assert!(r.quantised_poles_stable);
        assert_eq!(r.saturated_samples, 0);
        assert!(r.worst_coefficient_error <= 0.5f64.powi(q.frac_bits as i32 + 1));
        eprintln!("{r:?}");
        let q32 = Q15Controller::new(&d, 0.02, 1.0, CoefficientWord::I32).unwrap();
        let r32 = q32.report(&d, None).unwrap();
        eprintln!("{r32:?}");
        assert!(r32.max_step_error_a < r.max_step_error_a);
        // Full scales that cannot hold the coefficients are refused.
        assert!(Q15Controller::new(&d, 1e6, 1e-6, CoefficientWord::I16).is_err());
        assert!(Q15Controller::new(&d, 0.0, 1.0, CoefficientWord::I32).is_err());
    }
}
