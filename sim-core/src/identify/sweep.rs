//! Identification from a sine sweep, in the frequency domain: the empirical transfer-function
//! estimate (ETFE) of one channel with its coherence, and a fit of the second-order channel
//! G(s) = k/(s² + c s + ωₙ²) (the form of eqs 5.5–5.8) to it.
//!
//! **The estimate.** The record is cut into `segments` pieces of L samples overlapping by
//! half (Welch's method); each piece has its mean removed, a periodic Hann window
//! w[n] = ½ − ½ cos(2πn/L) applied and is zero-padded to a power of two for the FFT (rustfft).
//! Summed over the pieces, S_uu = Σ|U|², S_yy = Σ|Y|², S_uy = Σ Ū·Y give
//!
//! - Ĝ(jω) = S_uy/S_uu (the H₁ estimate: unbiased by noise on the output, which is where the
//!   sensor puts it; the commanded current is known exactly);
//! - the coherence γ² = |S_uy|²/(S_uu·S_yy), 1 when y is u through a linear system and less
//!   where noise, leakage or nonlinearity enter. With one piece γ² ≡ 1, so at least two are
//!   required.
//!
//! A bin is used when the input has power there (S_uu at least `min_input_power_ratio` of
//! its largest value), its coherence is at least `min_coherence`, and it is neither the DC
//! bin, the first bin (the Hann window's main lobe spreads the removed mean over it) nor the
//! Nyquist bin.
//!
//! **The fit.** A window cuts the response's memory at the pieces' edges: near a sharp
//! resonance (decay time τ = 1/(ζωₙ) = 2/c, 4.1 s for eq 5.5, against 20 s pieces) Ĝ is off
//! the true response by tens of per cent (leakage, measured in the tests). So the model is
//! not compared with G(jω) but passed through the same estimator: its output ŷ, simulated
//! over the record from rest with the input held over each sample (a DAC, or the jig's
//! zero-order hold, exactly as the step fits simulate), gives Ĝ_model = S_uŷ/S_uu, and the
//! leakage is the same on both sides. Levenberg–Marquardt (`identify::solve`) minimises the
//! weighted sum of squares of the complex error (real and imaginary parts as two residuals,
//! the frequency-domain form of eq 4.3)
//!
//! Σᵢ wᵢ |Ĝᵢ − Ĝ_model,ᵢ(k, c, ωₙ²)|²,  wᵢ = γᵢ²/((1 − γᵢ²)|Ĝᵢ|²),
//!
//! over the used bins: the inverse of the H₁ estimate's variance, Var Ĝ ≈
//! |G|²(1 − γ²)/(2 n_d γ²) for n_d averages (Bendat & Piersol); γ² is capped at 1 − 10⁻⁶ so a
//! noise-free record keeps finite weights. This first stage starts from the peak of |Ĝ|
//! ([`initial_from_etfe`]). The pieces' length is a power of two, so no zero padding
//! correlates neighbouring bins.
//!
//! **The second stage** refines it on the whole record's DFT, Y(f_k) against the DFT of the
//! model's output simulated over the record from rest, at every bin of the band the input
//! excites (`RecordFit`): no window, no averaging, so no information is spent on the pieces'
//! edges, and by Parseval it is the time-domain output error with the noise outside the
//! sweep's band left out. On a 60 s record the Welch stage alone gave c and ωₙ² intervals
//! 30–70× a step fit's (and estimates off by up to 20 %); the second stage gives intervals
//! 0.2–0.5× a step fit's for c and ωₙ² (measured in the tests). The parameters and their 95 %
//! intervals are the second stage's: the Jacobian ones of the step fits (`solve::confidence`,
//! s²(JᵀJ)⁻¹ with s² = SSR/(N − p)).
//!
//! **Which sweep.** A plain sweep's current is limited by the resonance's amplification
//! (27× for eq 5.5), so the low frequencies that fix the static gain k/ωₙ² get little
//! signal and k comes out less certain than from a step. A sweep shaped from a first
//! estimate of fₙ and ζ (`Excitation::ShapedChirp`) moves the tip about as far at every
//! frequency; its k, c and ωₙ² land inside a step fit's 95 % intervals with narrower
//! intervals of their own (tested over 20 noise seeds).
//!
//! The result is a [`FitReport`] of the `second-order` model, usable as a plant like any
//! step fit (`fit::second_order_tf`); its time-domain fields (Ŵ, residuals, error, fit %,
//! AIC) are the fitted model simulated over the record from rest, so they compare with a
//! step fit's. The frequency-domain fit measure is in [`SweepFit::freq_fit_percent`].

use super::data::Experiment;
use super::fit::{FitReport, Method};
use super::initial::InitialEstimate;
use super::models::{ExperimentFit, ModelKind};
use crate::error::{ensure_finite, Result, SimError};
use crate::numerics::optimise::{
    confidence, covariance, jacobian, LevenbergMarquardt, Observer, Residuals, Silent,
};
use crate::physics::beam::BeamProperties;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Largest coherence used in the weights: γ² = 1 (a noise-free record) would weigh a bin
/// infinitely.
const MAX_WEIGHT_COHERENCE: f64 = 1.0 - 1e-6;

/// How to estimate the frequency response and which bins to fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SweepOptions {
    /// Fit the X displacement (else Y).
    pub output_x: bool,
    /// Driven by the X input (else Y).
    pub input_x: bool,
    /// Welch averages asked for (2 to 64): the pieces are the longest power-of-two length
    /// that gives at least this many overlapping by half; then as many as cover the record
    /// (`Etfe::segments` says how many).
    pub segments: usize,
    /// Bins with a lower coherence γ² are not fitted.
    pub min_coherence: f64,
    /// The fitted band runs from the first to the last bin where the input's power S_uu is at
    /// least this fraction of its largest; bins outside it are not fitted.
    pub min_input_power_ratio: f64,
}

impl Default for SweepOptions {
    /// X to X, at least 4 pieces (a 60 s record at 100 Hz gives five of 2048 samples, 20.5 s:
    /// 0.049 Hz bins, finer than the printed plant's half-power bandwidth 2ζfₙ = 0.078 Hz),
    /// γ² ≥ 0.8, S_uu within 30 dB of its peak.
    fn default() -> Self {
        Self {
            output_x: true,
            input_x: true,
            segments: 4,
            min_coherence: 0.8,
            min_input_power_ratio: 1e-3,
        }
    }
}

/// One frequency of the estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EtfePoint {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Re Ĝ, m per input unit.
    pub re: f64,
    /// Im Ĝ, m per input unit.
    pub im: f64,
    /// |Ĝ|, m per input unit.
    pub magnitude: f64,
    /// arg Ĝ, degrees: unwrapped along the used bins from the principal value at the first;
    /// the principal value (−180°, 180°] at the others.
    pub phase_deg: f64,
    /// γ² in 0…1.
    pub coherence: f64,
    /// S_uu here over its largest value.
    pub input_power_ratio: f64,
    /// True when the bin passes the options' tests and is fitted.
    pub used: bool,
}

/// The empirical transfer-function estimate of one channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Etfe {
    /// Bins 1 … L/2 (DC left out).
    pub points: Vec<EtfePoint>,
    /// Pieces averaged.
    pub segments: usize,
    /// Samples per piece, L (a power of two, the FFT's length).
    pub segment_samples: usize,
    /// Samples from one piece's start to the next (at most L/2).
    pub hop_samples: usize,
    /// Sample interval, s.
    pub dt_s: f64,
    /// Bin spacing 1/(L·Δt), Hz.
    pub bin_hz: f64,
}

impl Etfe {
    /// The bins used by the fit.
    pub fn used(&self) -> impl Iterator<Item = &EtfePoint> {
        self.points.iter().filter(|p| p.used)
    }
}

fn channel(exp: &Experiment, output_x: bool, input_x: bool) -> Result<(&[f64], &[f64])> {
    exp.validate()?;
    let y = if output_x { &exp.x_m } else { &exp.y_m };
    let u = if input_x { &exp.input_x } else { &exp.input_y };
    match (y, u) {
        (Some(y), Some((_, u))) => Ok((u, y)),
        _ => Err(SimError::InvalidArgument(format!(
            "'{}' lacks the {} displacement or the {} input",
            exp.name,
            if output_x { "X" } else { "Y" },
            if input_x { "X" } else { "Y" }
        ))),
    }
}

/// The ETFE and coherence of one experiment's channel (see the module's documentation).
pub fn etfe(exp: &Experiment, opts: &SweepOptions) -> Result<Etfe> {
    let (u, y) = channel(exp, opts.output_x, opts.input_x)?;
    let dt = exp.uniform_dt_s().ok_or_else(|| {
        SimError::InvalidArgument(format!("'{}' is not uniformly sampled", exp.name))
    })?;
    etfe_of(u, y, dt, opts)
}

/// The second-order model of the channel `opts` names, simulated over `exp` from rest.
fn channel_sim<'a>(exp: &'a Experiment, opts: &SweepOptions) -> Result<ExperimentFit<'a>> {
    ExperimentFit::new(
        ModelKind::SecondOrder,
        BeamProperties::thesis_table_5_1(),
        exp,
        opts.output_x,
        opts.input_x,
    )
}

/// The band the input excites among bins `first..top`: from the first to the last bin whose
/// power is at least `ratio` of the largest (all the bins between, so a sweep whose current
/// is turned down at the resonance keeps the resonance). Empty when none is.
fn excited_band(power: &[f64], first: usize, top: usize, ratio: f64) -> std::ops::Range<usize> {
    let peak = power[1..].iter().copied().fold(0.0, f64::max);
    let on = |k: &usize| peak > 0.0 && power[*k] >= ratio * peak;
    match ((first..top).find(on), (first..top).rev().find(on)) {
        (Some(lo), Some(hi)) => lo..hi + 1,
        _ => 0..0,
    }
}

/// Welch's pieces of a record: L samples overlapping by at least half, mean removed,
/// periodic Hann window, transformed.
struct Welch {
    len: usize,
    hop: usize,
    segments: usize,
    window: Vec<f64>,
    fft: rustfft::algorithm::Radix4<f64>,
    buf: Vec<Complex64>,
}

impl Welch {
    /// Pieces of a power-of-two length L (so the FFT needs no zero padding, which would
    /// correlate neighbouring bins and narrow the intervals falsely): the longest L that
    /// gives at least `min_segments` pieces overlapping by half, then as many pieces as
    /// cover the record with an overlap of at least half, spread evenly from its first
    /// sample to its last.
    fn new(samples: usize, min_segments: usize) -> Result<Self> {
        if !(2..=64).contains(&min_segments) {
            return Err(SimError::InvalidArgument(format!(
                "the estimate averages 2 to 64 pieces (got {min_segments}): with one, the \
                 coherence is 1 whatever the data"
            )));
        }
        // (segments + 1)/2 piece lengths fill the record when pieces overlap by half.
        let longest = 2 * samples / (min_segments + 1);
        if longest < 16 {
            return Err(SimError::InvalidArgument(format!(
                "{samples} samples are too few for {min_segments} pieces of at least 16"
            )));
        }
        let len = 1usize << (usize::BITS - 1 - longest.leading_zeros());
        let segments = (samples - len).div_ceil(len / 2) + 1;
        let hop = (samples - len) / (segments - 1);
        Ok(Self {
            len,
            hop,
            segments,
            window: (0..len)
                .map(|k| 0.5 - 0.5 * (TAU * k as f64 / len as f64).cos())
                .collect(),
            // Power-of-two lengths: Radix-4 alone, as in `spectrum` (keeps the planner's
            // other algorithms out of the wasm).
            fft: rustfft::algorithm::Radix4::new(len, rustfft::FftDirection::Forward),
            buf: vec![Complex64::new(0.0, 0.0); len],
        })
    }

    /// Bins 0 … L/2 of piece `s` of `x`, passed to `each(bin, value)`.
    fn piece(&mut self, x: &[f64], s: usize, each: &mut dyn FnMut(usize, Complex64)) {
        use rustfft::Fft;
        let seg = &x[s * self.hop..s * self.hop + self.len];
        let mean = seg.iter().sum::<f64>() / self.len as f64;
        for ((b, v), w) in self.buf.iter_mut().zip(seg).zip(&self.window) {
            *b = Complex64::new((v - mean) * w, 0.0);
        }
        self.fft.process(&mut self.buf);
        for (k, v) in self.buf[..=self.len / 2].iter().enumerate() {
            each(k, *v);
        }
    }
}

fn check_record(u: &[f64], y_m: &[f64], dt_s: f64, opts: &SweepOptions) -> Result<()> {
    if y_m.len() != u.len() {
        return Err(SimError::Dimension(format!(
            "input has {} samples, output {}",
            u.len(),
            y_m.len()
        )));
    }
    ensure_finite("sweep record", u.iter().chain(y_m).chain([dt_s].iter()))?;
    ensure_finite(
        "sweep options",
        [opts.min_coherence, opts.min_input_power_ratio].iter(),
    )?;
    if dt_s <= 0.0 {
        return Err(SimError::InvalidArgument(
            "the sample interval must be positive".into(),
        ));
    }
    Ok(())
}

/// The ETFE of output `y_m` over input `u` sampled every `dt_s` (the axes in `opts` unused).
pub fn etfe_of(u: &[f64], y_m: &[f64], dt_s: f64, opts: &SweepOptions) -> Result<Etfe> {
    check_record(u, y_m, dt_s, opts)?;
    let mut welch = Welch::new(u.len(), opts.segments)?;
    let half = welch.len / 2;
    let mut suu = vec![0.0; half + 1];
    let mut syy = vec![0.0; half + 1];
    let mut suy = vec![Complex64::new(0.0, 0.0); half + 1];
    let mut uk = vec![Complex64::new(0.0, 0.0); half + 1];
    for s in 0..welch.segments {
        welch.piece(u, s, &mut |k, v| {
            suu[k] += v.norm_sqr();
            uk[k] = v;
        });
        welch.piece(y_m, s, &mut |k, v| {
            syy[k] += v.norm_sqr();
            suy[k] += uk[k].conj() * v;
        });
    }
    let suu_max = suu[1..].iter().copied().fold(0.0, f64::max);
    if suu_max <= 0.0 {
        return Err(SimError::InvalidArgument(
            "the input does not change: a sweep needs a varying input".into(),
        ));
    }
    let bin_hz = 1.0 / (welch.len as f64 * dt_s);
    let band = excited_band(&suu, 2, half, opts.min_input_power_ratio);
    let mut points: Vec<EtfePoint> = (1..=half)
        .map(|k| {
            let g = if suu[k] > 0.0 {
                suy[k] / suu[k]
            } else {
                Complex64::new(0.0, 0.0)
            };
            let denom = suu[k] * syy[k];
            let coherence = if denom > 0.0 {
                (suy[k].norm_sqr() / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let ratio = suu[k] / suu_max;
            EtfePoint {
                freq_hz: k as f64 * bin_hz,
                re: g.re,
                im: g.im,
                magnitude: g.norm(),
                phase_deg: g.arg().to_degrees(),
                coherence,
                input_power_ratio: ratio,
                used: band.contains(&k) && g.norm() > 0.0 && coherence >= opts.min_coherence,
            }
        })
        .collect();
    // Unwrap along the used bins.
    let mut last: Option<f64> = None;
    for p in points.iter_mut().filter(|p| p.used) {
        if let Some(prev) = last {
            p.phase_deg -= 360.0 * ((p.phase_deg - prev) / 360.0).round();
        }
        last = Some(p.phase_deg);
    }
    Ok(Etfe {
        points,
        segments: welch.segments,
        segment_samples: welch.len,
        hop_samples: welch.hop,
        dt_s,
        bin_hz,
    })
}

/// The response that sampled data of G(s) = k/(s² + c s + ωₙ²) (θ = [k, c, ωₙ²]) obey when
/// the input is held over each sample of `dt_s`: the ZOH equivalent G_d(z) at
/// z = e^{j2πfΔt} for each of `freq_hz`, G_d(z) = C adj(zI − A_d) B_d / det(zI − A_d) + D
/// with A_d, B_d from the exact discretisation `StateSpace::c2d_zoh` (written out for two
/// states, adj(zI − A) = [[z − a₂₂, a₁₂], [a₂₁, z − a₁₁]]). It lags G(jω) by about half a
/// sample (3.6° at 2 Hz and 100 Hz).
pub fn second_order_zoh_response(
    theta: &[f64],
    dt_s: f64,
    freq_hz: &[f64],
) -> Result<Vec<Complex64>> {
    ensure_finite("frequencies", freq_hz.iter())?;
    let sys = ModelKind::SecondOrder.system(theta, &BeamProperties::thesis_table_5_1())?;
    let d = sys.c2d_zoh(dt_s)?;
    if d.nstates() != 2 {
        return Err(SimError::Numerical(
            "the second-order model did not give two states".into(),
        ));
    }
    let (a, b, c, dd) = (d.a(), d.b(), d.c(), d.d()[(0, 0)]);
    // C adj(zI − A) B = z·(C B) + C [[−a₂₂, a₁₂], [a₂₁, −a₁₁]] B.
    let cb = c[(0, 0)] * b[(0, 0)] + c[(0, 1)] * b[(1, 0)];
    let m0 = -a[(1, 1)] * b[(0, 0)] + a[(0, 1)] * b[(1, 0)];
    let m1 = a[(1, 0)] * b[(0, 0)] - a[(0, 0)] * b[(1, 0)];
    let c0 = c[(0, 0)] * m0 + c[(0, 1)] * m1;
    let tr = a[(0, 0)] + a[(1, 1)];
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    let out: Vec<Complex64> = freq_hz
        .iter()
        .map(|f| {
            let z = Complex64::from_polar(1.0, TAU * f * dt_s);
            (cb * z + c0) / (z * z - tr * z + det) + dd
        })
        .collect();
    if out.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())) {
        return Err(SimError::Numerical(
            "the model's response is not finite".into(),
        ));
    }
    Ok(out)
}

/// The weighted complex error Ĝ − Ĝ_model of the used bins as residuals (real and
/// imaginary parts), Ĝ_model being the model's simulated output through the same estimator.
struct FreqFit<'a> {
    /// The used bins' indices.
    bins: Vec<usize>,
    /// Ĝ at the used bins.
    g: Vec<Complex64>,
    /// √wᵢ.
    sqrt_w: Vec<f64>,
    /// conj U of each piece at the used bins (piece-major), over S_uu.
    u_conj: Vec<Complex64>,
    welch: Welch,
    sim: ExperimentFit<'a>,
    y_hat: Vec<f64>,
    spectrum: Vec<Complex64>,
    model: Vec<Complex64>,
}

impl<'a> FreqFit<'a> {
    fn new(exp: &'a Experiment, etfe: &Etfe, opts: &SweepOptions) -> Result<Self> {
        let (u, _) = channel(exp, opts.output_x, opts.input_x)?;
        let bins: Vec<usize> = etfe
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.used)
            .map(|(i, _)| i + 1)
            .collect();
        let mut welch = Welch::new(u.len(), opts.segments)?;
        let half = welch.len / 2;
        let mut suu = vec![0.0; half + 1];
        let mut pieces = vec![Complex64::new(0.0, 0.0); welch.segments * (half + 1)];
        for s in 0..welch.segments {
            welch.piece(u, s, &mut |k, v| {
                suu[k] += v.norm_sqr();
                pieces[s * (half + 1) + k] = v;
            });
        }
        let mut u_conj = Vec::with_capacity(welch.segments * bins.len());
        for s in 0..welch.segments {
            for &k in &bins {
                u_conj.push(pieces[s * (half + 1) + k].conj() / suu[k]);
            }
        }
        let used: Vec<&EtfePoint> = etfe.used().collect();
        let sim = channel_sim(exp, opts)?;
        Ok(Self {
            g: used.iter().map(|p| Complex64::new(p.re, p.im)).collect(),
            sqrt_w: used
                .iter()
                .map(|p| {
                    let c = p.coherence.min(MAX_WEIGHT_COHERENCE);
                    (c / (1.0 - c)).sqrt() / p.magnitude
                })
                .collect(),
            model: vec![Complex64::new(0.0, 0.0); bins.len()],
            spectrum: vec![Complex64::new(0.0, 0.0); half + 1],
            y_hat: vec![0.0; u.len()],
            bins,
            u_conj,
            welch,
            sim,
        })
    }
}

impl Residuals for FreqFit<'_> {
    fn len(&self) -> usize {
        2 * self.g.len()
    }

    fn residuals(&mut self, theta: &[f64], out: &mut [f64]) -> Result<()> {
        self.sim.simulate(theta, &mut self.y_hat)?;
        self.model
            .iter_mut()
            .for_each(|m| *m = Complex64::new(0.0, 0.0));
        let nb = self.bins.len();
        for s in 0..self.welch.segments {
            let spectrum = &mut self.spectrum;
            self.welch
                .piece(&self.y_hat, s, &mut |k, v| spectrum[k] = v);
            for (i, &k) in self.bins.iter().enumerate() {
                self.model[i] += self.u_conj[s * nb + i] * self.spectrum[k];
            }
        }
        for (i, ((g, m), sw)) in self.g.iter().zip(&self.model).zip(&self.sqrt_w).enumerate() {
            let e = (g - m) * *sw;
            out[2 * i] = e.re;
            out[2 * i + 1] = e.im;
        }
        Ok(())
    }
}

/// The second stage: the complex error Y − Ŷ of the whole record's DFT at the bins where the
/// input has power, Ŷ being the DFT of the model's output simulated over the record from
/// rest. No window and no averaging: the record and the simulation are transformed alike, so
/// nothing leaks that is not in both, and by Parseval the sum of squares over all bins would
/// be the time-domain output error; over the excited band alone it leaves out the sensor
/// noise above and below the sweep (white noise spreads evenly over 0 … 50 Hz, a 0.2–10 Hz
/// sweep's band holds a fifth of it). The bins of an N-point DFT of white noise are
/// uncorrelated with equal variance, so equal weights are the maximum-likelihood ones and
/// the Jacobian intervals hold.
struct RecordFit<'a> {
    /// The used bins' indices in the N-point DFT.
    bins: Vec<usize>,
    /// Y at the used bins, over √N.
    y: Vec<Complex64>,
    fft: std::sync::Arc<dyn rustfft::Fft<f64>>,
    buf: Vec<Complex64>,
    scratch: Vec<Complex64>,
    sim: ExperimentFit<'a>,
    y_hat: Vec<f64>,
}

impl<'a> RecordFit<'a> {
    fn new(exp: &'a Experiment, opts: &SweepOptions) -> Result<Self> {
        let (u, y) = channel(exp, opts.output_x, opts.input_x)?;
        let n = u.len();
        // The record's own length, so no padding correlates the bins: Bluestein's algorithm
        // over a power-of-two Radix-4 transform of at least 2N − 1 points (any N; the
        // planner's other algorithms would add 70 KB gzipped to the worker's wasm).
        let inner = (2 * n - 1).next_power_of_two();
        let fft: std::sync::Arc<dyn rustfft::Fft<f64>> =
            std::sync::Arc::new(rustfft::algorithm::BluesteinsAlgorithm::new(
                n,
                std::sync::Arc::new(rustfft::algorithm::Radix4::new(
                    inner,
                    rustfft::FftDirection::Forward,
                )),
            ));
        let mut scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        let scale = 1.0 / (n as f64).sqrt();
        let transform = |x: &[f64], scratch: &mut [Complex64]| {
            let mut b: Vec<Complex64> = x.iter().map(|v| Complex64::new(*v * scale, 0.0)).collect();
            fft.process_with_scratch(&mut b, scratch);
            b
        };
        let uk = transform(u, &mut scratch);
        let yk = transform(y, &mut scratch);
        // Among bins 1 … ⌈N/2⌉ − 1: neither DC (an offset of the record lands there alone)
        // nor Nyquist.
        let top = n.div_ceil(2);
        let power: Vec<f64> = uk[..top].iter().map(|v| v.norm_sqr()).collect();
        let bins: Vec<usize> = excited_band(&power, 1, top, opts.min_input_power_ratio).collect();
        if bins.len() < 4 {
            return Err(SimError::InvalidArgument(format!(
                "'{}' excites {} frequencies of the record: too few to fit three parameters",
                exp.name,
                bins.len()
            )));
        }
        let sim = channel_sim(exp, opts)?;
        Ok(Self {
            y: bins.iter().map(|&k| yk[k]).collect(),
            bins,
            buf: vec![Complex64::new(0.0, 0.0); n],
            scratch,
            fft,
            sim,
            y_hat: vec![0.0; n],
        })
    }
}

impl Residuals for RecordFit<'_> {
    fn len(&self) -> usize {
        2 * self.bins.len()
    }

    fn residuals(&mut self, theta: &[f64], out: &mut [f64]) -> Result<()> {
        self.sim.simulate(theta, &mut self.y_hat)?;
        let scale = 1.0 / (self.y_hat.len() as f64).sqrt();
        for (b, v) in self.buf.iter_mut().zip(&self.y_hat) {
            *b = Complex64::new(v * scale, 0.0);
        }
        self.fft
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        for (i, (&k, y)) in self.bins.iter().zip(&self.y).enumerate() {
            let e = y - self.buf[k];
            out[2 * i] = e.re;
            out[2 * i + 1] = e.im;
        }
        Ok(())
    }
}

/// What the estimate says before the fit: fₙ at the peak of |Ĝ| over the used bins (refined
/// by a parabola through the peak and its neighbours), ζ from the half-power bandwidth
/// ζ ≈ (f₊ − f₋)/(2fₙ) (or from the peak over the low-frequency level, |G(jωₙ)|/|G(0)| =
/// 1/(2ζ), when the band edges are not among the used bins), the static gain from the lowest
/// used bin, |Ĝ(f)|·|1 − (f/fₙ)²|. The free-decay fields are 0.
pub fn initial_from_etfe(etfe: &Etfe) -> Result<InitialEstimate> {
    let used: Vec<&EtfePoint> = etfe.used().collect();
    if used.len() < 4 {
        return Err(SimError::InvalidArgument(format!(
            "only {} bins have input power and coherence enough to fit; sweep over the \
             resonance, with more current or less noise",
            used.len()
        )));
    }
    let (p, peak) = used
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.magnitude.total_cmp(&b.1.magnitude))
        .map(|(i, pt)| (i, *pt))
        .ok_or_else(|| SimError::Numerical("no peak".into()))?;
    let mut f_peak = peak.freq_hz;
    if p > 0 && p + 1 < used.len() {
        let (l, r) = (used[p - 1], used[p + 1]);
        let adjacent = (r.freq_hz - l.freq_hz - 2.0 * etfe.bin_hz).abs() < 0.5 * etfe.bin_hz;
        let (a, b, c) = (l.magnitude.ln(), peak.magnitude.ln(), r.magnitude.ln());
        let den = a - 2.0 * b + c;
        if adjacent && den < 0.0 {
            f_peak += 0.5 * (a - c) / den * etfe.bin_hz;
        }
    }
    let half_power = peak.magnitude / std::f64::consts::SQRT_2;
    // The first crossing of the half-power level on each side, interpolated linearly.
    let crossing = |range: &mut dyn Iterator<Item = usize>| -> Option<f64> {
        let mut prev = peak;
        for i in range {
            let q = used[i];
            if (q.freq_hz - prev.freq_hz).abs() > 1.5 * etfe.bin_hz {
                return None;
            }
            if q.magnitude < half_power {
                let t = (prev.magnitude - half_power) / (prev.magnitude - q.magnitude);
                return Some(prev.freq_hz + t * (q.freq_hz - prev.freq_hz));
            }
            prev = q;
        }
        None
    };
    let lo = crossing(&mut (0..p).rev());
    let hi = crossing(&mut (p + 1..used.len()));
    let low = used[0];
    let r2 = (low.freq_hz / f_peak).powi(2);
    let dc = low.magnitude * (1.0 - r2).abs();
    let zeta = match (lo, hi) {
        (Some(lo), Some(hi)) if hi > lo => (hi - lo) / (2.0 * f_peak),
        _ if r2 < 0.25 => dc / (2.0 * peak.magnitude),
        _ => 0.05,
    }
    .clamp(1e-4, 0.9);
    // For light damping the peak of |G| sits at ωₙ√(1 − 2ζ²).
    let fn_hz = f_peak / (1.0 - 2.0 * zeta * zeta).max(0.1).sqrt();
    // The sign of the static gain: the phase at the lowest bins is near 0° for a positive
    // gain, near ±180° for a negative one.
    let sign = if low.re < 0.0 { -1.0 } else { 1.0 };
    Ok(InitialEstimate {
        natural_freq_hz: fn_hz,
        damping_ratio: zeta,
        dc_gain_m_per_unit: sign * dc,
        w0_m: 0.0,
        offset_m: 0.0,
    })
}

/// A second-order fit in the frequency domain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepFit {
    /// The fit as a `second-order` [`FitReport`]: parameters k, c, ωₙ² with 95 % intervals
    /// from the frequency-domain fit, fₙ and ζ; Ŵ, residuals, e, fit % and AIC from the
    /// fitted model simulated over the record (the time domain, as a step fit reports them).
    pub report: FitReport,
    /// The estimate it was fitted to.
    pub etfe: Etfe,
    /// Bins of the estimate fitted in the first stage.
    pub bins_used: usize,
    /// Bins of the whole record's DFT fitted in the second stage (the parameters and their
    /// intervals come from it).
    #[serde(default)]
    pub record_bins_used: usize,
    /// Fit in the frequency domain, 100·(1 − ‖Ĝ − G_d‖_w/‖Ĝ‖_w) over the used bins with the
    /// fit's weights: 100 when the model passes through every used point.
    pub freq_fit_percent: f64,
    /// |G_d| of the fitted model (the plant it gives) at every point of `etfe`, m per
    /// input unit.
    pub fitted_magnitude: Vec<f64>,
    /// arg G_d of the fitted model at every point of `etfe`, degrees, unwrapped along the
    /// points from the principal value at the first.
    pub fitted_phase_deg: Vec<f64>,
    /// The fitted model's simulated output through the same estimator, S_uŷ/S_uu, at every
    /// point of `etfe`: what the fit compared with each point, so what the points scatter
    /// about (near a sharp resonance it differs from `fitted_magnitude` by the window's
    /// leakage), m per input unit.
    pub fitted_etfe_magnitude: Vec<f64>,
    /// Its phase, degrees, unwrapped as `fitted_phase_deg`.
    pub fitted_etfe_phase_deg: Vec<f64>,
}

/// Unwraps degrees along a sequence, from the principal value at the first.
fn unwrap_deg(phase: &mut [f64]) {
    for k in 1..phase.len() {
        let prev = phase[k - 1];
        phase[k] -= 360.0 * ((phase[k] - prev) / 360.0).round();
    }
}

/// Fits G(s) = k/(s² + c s + ωₙ²) to a sweep experiment in the frequency domain (see the
/// module's documentation).
pub fn fit_sweep(exp: &Experiment, opts: &SweepOptions) -> Result<SweepFit> {
    fit_sweep_observed(exp, opts, &mut Silent)
}

/// As [`fit_sweep`], with an observer that sees every Levenberg–Marquardt iteration (its
/// cost is the weighted frequency-domain sum of squares) and may stop it.
pub fn fit_sweep_observed(
    exp: &Experiment,
    opts: &SweepOptions,
    observer: &mut impl Observer,
) -> Result<SweepFit> {
    let grid = exp.grid().ok_or_else(|| {
        SimError::InvalidArgument(format!("'{}' is not uniformly sampled", exp.name))
    })?;
    let est = etfe(exp, opts)?;
    let initial = initial_from_etfe(&est)?;
    let model = ModelKind::SecondOrder;
    let props = BeamProperties::thesis_table_5_1();
    let theta0 = model.start(&initial, &props)?;
    // Stage 1: the model through the Welch estimator, from the estimate's peak.
    let mut problem = FreqFit::new(exp, &est, opts)?;
    let lm1 = LevenbergMarquardt::default().fit(&mut problem, &theta0, observer)?;
    // Stage 2: the whole record's DFT, from stage 1 (see `RecordFit`).
    let mut record = RecordFit::new(exp, opts)?;
    let lm = LevenbergMarquardt::default().fit(&mut record, &lm1.minimum.theta, observer)?;
    let theta = lm.minimum.theta.clone();
    let mut r = vec![0.0; record.len()];
    record.residuals(&theta, &mut r)?;
    let mut evaluations = lm1.minimum.evaluations + lm.minimum.evaluations + 1;
    let jac = jacobian(&mut record, &theta, &r, &mut evaluations)?;
    let params = confidence(&model.param_names(), &theta, &jac, lm.minimum.ssr);
    // How well the final model passes through the estimate, with stage 1's weights.
    let mut r1 = vec![0.0; problem.len()];
    problem.residuals(&theta, &mut r1)?;
    evaluations += 1;
    let ssr: f64 = r1.iter().map(|v| v * v).sum();
    let norm_w: f64 = problem
        .g
        .iter()
        .zip(&problem.sqrt_w)
        .map(|(g, sw)| (g * *sw).norm_sqr())
        .sum::<f64>()
        .sqrt();
    let freq_fit_percent = if norm_w > 0.0 {
        100.0 * (1.0 - ssr.sqrt() / norm_w)
    } else {
        0.0
    };
    // The model over every point, for plots.
    let all_f: Vec<f64> = est.points.iter().map(|p| p.freq_hz).collect();
    let fitted_g = second_order_zoh_response(&theta, est.dt_s, &all_f)?;
    let fitted_magnitude = fitted_g.iter().map(|g| g.norm()).collect();
    let mut fitted_phase_deg: Vec<f64> = fitted_g.iter().map(|g| g.arg().to_degrees()).collect();
    unwrap_deg(&mut fitted_phase_deg);
    // The time domain: the fitted model driven by the record's input from rest.
    let mut td = channel_sim(exp, opts)?;
    let n = td.w_m.len();
    let mut fitted = vec![0.0; n];
    td.simulate(&theta, &mut fitted)?;
    let model_etfe = etfe_of(td.u, &fitted, est.dt_s, opts)?;
    let fitted_etfe_magnitude = model_etfe.points.iter().map(|p| p.magnitude).collect();
    let mut fitted_etfe_phase_deg: Vec<f64> = model_etfe
        .points
        .iter()
        .map(|p| p.im.atan2(p.re).to_degrees())
        .collect();
    unwrap_deg(&mut fitted_etfe_phase_deg);
    let residuals: Vec<f64> = td.w_m.iter().zip(&fitted).map(|(w, f)| w - f).collect();
    let td_ssr: f64 = residuals.iter().map(|r| r * r).sum();
    let mean = td.w_m.iter().sum::<f64>() / n as f64;
    let spread = td
        .w_m
        .iter()
        .map(|w| (w - mean).powi(2))
        .sum::<f64>()
        .sqrt();
    let err = td_ssr.sqrt();
    let summary = model.mode_summary(&theta, &props);
    let report = FitReport {
        model,
        experiment: exp.name.clone(),
        method: Method::LevenbergMarquardt,
        params,
        natural_freq_hz: summary.map(|s| s.0),
        damping_ratio: summary.map(|s| s.1),
        eigenvalue: summary.map(|(f, z)| {
            let wn = TAU * f;
            (-z * wn, wn * (1.0 - z * z).max(0.0).sqrt())
        }),
        error_norm_m: err,
        fit_percent: if spread > 0.0 {
            100.0 * (1.0 - err / spread)
        } else {
            0.0
        },
        aic: n as f64 * (td_ssr.max(f64::MIN_POSITIVE) / n as f64).ln() + 2.0 * theta.len() as f64,
        residuals,
        fitted,
        initial,
        iterations: lm1.minimum.iterations + lm.minimum.iterations,
        evaluations,
        converged: lm.minimum.converged,
        grid,
        covariance: covariance(&jac, lm.minimum.ssr),
    };
    Ok(SweepFit {
        report,
        bins_used: problem.g.len(),
        record_bins_used: record.bins.len(),
        etfe: est,
        freq_fit_percent,
        fitted_magnitude,
        fitted_phase_deg,
        fitted_etfe_magnitude,
        fitted_etfe_phase_deg,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::data::{parse_experiment, ImportOptions};
    use crate::identify::fit::{fit_experiment, second_order_tf, FitOptions};
    use crate::jig::virtual_jig::{Excitation, Jig};
    use crate::lti::tf::TransferFunction;
    use crate::physics::sensor::PositionSensor;

    fn ideal_sensor() -> PositionSensor {
        PositionSensor {
            bits: 24,
            aperture_diameter_m: 1.0,
            ..PositionSensor::default()
        }
    }

    /// G_XX of eq 5.5 in m per A: k, c, ωₙ².
    const TRUTH: [f64; 3] = [3.197, 0.4902, 171.2];

    /// 0.2 Hz to 10 Hz over the record less 10 s of ring-down.
    fn chirp(level_a: f64, record_s: f64) -> Excitation {
        Excitation::Chirp {
            level_a,
            f0_hz: 0.2,
            f1_hz: 10.0,
            duration_s: record_s - 10.0,
        }
    }

    /// The channel's exact samples (no sensor: no quantisation, no noise) under the sweep,
    /// the input held over each 10 ms sample as the jig holds it.
    fn noise_free_sweep(record_s: f64) -> Experiment {
        let g = TransferFunction::second_order(TRUTH[0], TRUTH[1], TRUTH[2]).unwrap();
        let d = g.to_ss().unwrap().c2d_zoh(0.01).unwrap();
        let mut ws = crate::sim::SimWorkspace::new(&d);
        let x = chirp(0.05, record_s);
        let t_s: Vec<f64> = (0..=(record_s * 100.0).round() as usize)
            .map(|k| k as f64 * 0.01)
            .collect();
        let u: Vec<f64> = t_s.iter().map(|&t| x.current_a(t)).collect();
        let y = u.iter().map(|&u| ws.step(&d, &[u])[0]).collect();
        Experiment {
            name: "noise-free sweep".into(),
            t_s,
            x_m: Some(y),
            y_m: None,
            input_x: Some((crate::identify::data::InputKind::CurrentA, u)),
            input_y: None,
        }
    }

    /// The worst relative error |Ĝ − G_d|/|G_d| over the used bins within 10 half-power
    /// bandwidths (c/2π Hz) of the resonance, and beyond.
    fn etfe_errors(e: &Experiment) -> (Etfe, f64, f64) {
        let est = etfe(e, &SweepOptions::default()).unwrap();
        let f: Vec<f64> = est.used().map(|p| p.freq_hz).collect();
        let exact = second_order_zoh_response(&TRUTH, est.dt_s, &f).unwrap();
        let (fn_hz, bw_hz) = (TRUTH[2].sqrt() / TAU, TRUTH[1] / TAU);
        let (mut near, mut far) = (0.0f64, 0.0f64);
        for (p, g) in est.used().zip(&exact) {
            let err = (Complex64::new(p.re, p.im) - g).norm() / g.norm();
            if (p.freq_hz - fn_hz).abs() < 10.0 * bw_hz {
                near = near.max(err);
            } else {
                far = far.max(err);
            }
        }
        (est, near, far)
    }

    #[test]
    fn the_etfe_of_a_noise_free_channel_matches_its_exact_response() {
        // Tolerances. Away from the resonance the response has little memory and the
        // estimate is within 2 %. Near it the Hann window cuts the mode's memory
        // τ = 2/c = 4.1 s at the pieces' edges (leakage): an error of first order in τ/T for
        // pieces of T seconds, allowed 2τ/T, and it must shrink as the pieces lengthen.
        let tau_s = 2.0 / TRUTH[1];
        let mut nears = Vec::new();
        for record_s in [60.0, 240.0] {
            let e = noise_free_sweep(record_s);
            let (est, near, far) = etfe_errors(&e);
            let piece_s = est.segment_samples as f64 * est.dt_s;
            assert!(est.used().count() > 100, "{} bins used", est.used().count());
            assert!(far <= 0.02, "{record_s} s: {far} away from the resonance");
            assert!(
                near <= 2.0 * tau_s / piece_s,
                "{record_s} s: {near} near the resonance (τ/T = {})",
                tau_s / piece_s
            );
            nears.push(near);
            // Coherence: 1 but for the leakage, which the window makes worst at the peak.
            assert!(est.used().all(|p| p.coherence > 0.8 && p.coherence <= 1.0));
        }
        assert!(nears[1] < nears[0] / 4.0, "{nears:?}");
        // The fit passes the model through the same estimator, so the leakage does not bias
        // it: the 60 s record gives the channel back to 10⁻³.
        let fit = fit_sweep(&noise_free_sweep(60.0), &SweepOptions::default()).unwrap();
        for (p, want) in fit.report.params.iter().zip(TRUTH) {
            assert!(
                (p.value - want).abs() <= 1e-3 * want,
                "{} = {}",
                p.name,
                p.value
            );
        }
        assert!(fit.report.converged);
        assert!(fit.freq_fit_percent > 99.9, "{}", fit.freq_fit_percent);
        assert!(fit.report.fit_percent > 99.5, "{}", fit.report.fit_percent);
        let f = fit.report.natural_freq_hz.unwrap();
        assert!((f - TRUTH[2].sqrt() / TAU).abs() < 1e-4, "{f}");
        // The plant it gives is the second-order channel, as a step fit's.
        let g = second_order_tf(&fit.report).unwrap();
        assert!((g.eval_at(Complex64::new(0.0, 0.0)).re - TRUTH[0] / TRUTH[2]).abs() < 1e-4);
        assert_eq!(fit.fitted_magnitude.len(), fit.etfe.points.len());
        // Seen through the estimator the fitted model lies on the points (noise-free); its
        // own response is off them near the resonance by the leakage.
        let on_points = fit
            .etfe
            .used()
            .zip(
                fit.etfe
                    .points
                    .iter()
                    .zip(&fit.fitted_etfe_magnitude)
                    .filter(|(p, _)| p.used),
            )
            .map(|(p, (_, m))| (p.magnitude - m).abs() / p.magnitude)
            .fold(0.0f64, f64::max);
        assert!(on_points < 1e-3, "{on_points}");
    }

    /// A step fit, then a sweep shaped from its fₙ and ζ (0.01 A at the resonance, up to
    /// `max_a` away from it, 0.2–10 Hz over 50 s of a 60 s record), on `jig`.
    fn step_then_shaped_sweep(jig: &Jig, max_a: f64) -> (FitReport, SweepFit) {
        let step = jig
            .run("X step", true, Excitation::THESIS_STEP, 60.0)
            .unwrap();
        let s = fit_experiment(&step, ModelKind::SecondOrder, &FitOptions::default()).unwrap();
        let shaped = Excitation::ShapedChirp {
            level_a: 0.01,
            max_a,
            f0_hz: 0.2,
            f1_hz: 10.0,
            duration_s: 50.0,
            resonance_hz: s.natural_freq_hz.unwrap(),
            damping_ratio: s.damping_ratio.unwrap(),
        };
        let sweep = jig.run("X shaped sweep", true, shaped, 60.0).unwrap();
        let w = fit_sweep(&sweep, &SweepOptions::default()).unwrap();
        (s, w)
    }

    #[test]
    fn a_shaped_sweep_lands_within_the_step_fits_intervals() {
        // Eq 5.5's channel exactly (so neither fit's model is wrong) through the thesis
        // sensor (10 bits over 40 mm, 50 µm noise), over 20 noise seeds: the shaped sweep's
        // k, c and ωₙ² lie inside the step fit's 95 % intervals about as often as 95 %
        // intervals should (19 of 20 each measured; 18 asserted), and its own intervals are
        // the narrower (the sweep dwells at the resonance that fixes c and ωₙ² with the tip
        // moving as far as at the static level that fixes k).
        let g = TransferFunction::second_order(TRUTH[0], TRUTH[1], TRUTH[2]).unwrap();
        let sensor = PositionSensor {
            noise_std_m: 5e-5,
            ..PositionSensor::default()
        };
        let (mut inside, mut narrower, mut truth_inside) = ([0; 3], [0; 3], [0; 3]);
        for seed in 1..=20 {
            let jig = Jig::siso(&g, sensor, seed).unwrap();
            let (s, w) = step_then_shaped_sweep(&jig, 1.0);
            assert!(
                w.report.converged && w.record_bins_used > 400,
                "{}",
                w.record_bins_used
            );
            for (i, (ps, pw)) in s.params.iter().zip(&w.report.params).enumerate() {
                let (slo, shi) = ps.ci95.unwrap();
                let (wlo, whi) = pw.ci95.unwrap();
                inside[i] += usize::from(slo <= pw.value && pw.value <= shi);
                narrower[i] += usize::from(whi - wlo < shi - slo);
                truth_inside[i] += usize::from(wlo <= TRUTH[i] && TRUTH[i] <= whi);
            }
        }
        println!("inside the step's intervals {inside:?}, narrower {narrower:?}, truth inside the sweep's {truth_inside:?} (of 20)");
        for i in 0..3 {
            assert!(inside[i] >= 18, "{inside:?}");
            assert!(truth_inside[i] >= 17, "{truth_inside:?}");
        }
        assert!(narrower[1] == 20 && narrower[2] == 20, "{narrower:?}");
        assert!(narrower[0] >= 14, "{narrower:?}");
    }

    #[test]
    fn on_the_printed_jig_a_plain_sweep_agrees_with_the_step_fit() {
        // The printed jig with its coils' RL lag (τ = L/R = 3.1 ms, Table 3.1), which the
        // second-order model lacks, and a plain 0.05 A sweep (a sweep shaped from G_XX alone
        // would drive the printed G_YX, as large as G_XX, hard at its 3.1 Hz resonance and
        // take the tip out of the aperture). The sweep's c and ωₙ² lie inside the step fit's
        // intervals; its k lies 0.15 % below the step's (measured), outside them: the plain
        // sweep gives the low frequencies that fix k a quarter of the step's current, and a
        // record that dwells at the resonance weighs the lag there more than one that rests
        // at its static level (with the lag switched off the gap is 0.07 %).
        let jig = Jig::from_model(&crate::jig::JigModel::thesis(), 5e-5, 11).unwrap();
        let step = jig
            .run("X step", true, Excitation::THESIS_STEP, 60.0)
            .unwrap();
        let s = fit_experiment(&step, ModelKind::SecondOrder, &FitOptions::default()).unwrap();
        let sweep = jig.run("X sweep", true, chirp(0.05, 60.0), 60.0).unwrap();
        let w = fit_sweep(&sweep, &SweepOptions::default()).unwrap();
        for (ps, pw) in s.params.iter().zip(&w.report.params).skip(1) {
            let (lo, hi) = ps.ci95.unwrap();
            assert!(
                lo <= pw.value && pw.value <= hi,
                "{}: sweep {} outside the step's [{lo}, {hi}]",
                pw.name,
                pw.value
            );
        }
        let dk = w.report.params[0].value / s.params[0].value - 1.0;
        assert!(dk.abs() < 3e-3, "k differs by {dk}");
        let (fs, fw) = (
            s.natural_freq_hz.unwrap(),
            w.report.natural_freq_hz.unwrap(),
        );
        assert!((fs - fw).abs() < 2e-4 * fs, "fₙ {fs} vs {fw}");
    }

    #[test]
    fn a_plain_sweep_fits_the_printed_jig_and_reads_back_from_its_csv() {
        // A 0.05 A sweep of constant amplitude (the resonance amplifies 27×, so no more):
        // the resonance's c and ωₙ² are as tight as a step's, k is not (the low frequencies
        // get a quarter of the step's current).
        let jig = Jig::from_model(&crate::jig::JigModel::thesis(), 5e-5, 11).unwrap();
        let sweep = jig.run("X sweep", true, chirp(0.05, 60.0), 60.0).unwrap();
        let w = fit_sweep(&sweep, &SweepOptions::default()).unwrap();
        for (p, want) in w.report.params.iter().zip(TRUTH) {
            assert!(
                (p.value - want).abs() < 0.05 * want,
                "{} = {}",
                p.name,
                p.value
            );
        }
        assert!(w.report.fit_percent > 90.0, "{}", w.report.fit_percent);
        assert!(w.freq_fit_percent > 90.0, "{}", w.freq_fit_percent);
        // The CSV written for it reads back to the same fit.
        let back = parse_experiment(&sweep.to_csv(), "sweep", &ImportOptions::default()).unwrap();
        let b = fit_sweep(&back, &SweepOptions::default()).unwrap();
        for (p, q) in b.report.params.iter().zip(&w.report.params) {
            assert!(
                (p.value - q.value).abs() < 1e-6 * q.value.abs(),
                "{p:?} vs {q:?}"
            );
        }
    }

    #[test]
    fn the_shaped_chirp_turns_its_current_down_at_the_resonance() {
        let (f0, f1, t, fr, zeta) = (0.2, 10.0, 50.0, 2.0, 0.02);
        let shaped = |max_a: f64| Excitation::ShapedChirp {
            level_a: 0.01,
            max_a,
            f0_hz: f0,
            f1_hz: f1,
            duration_s: t,
            resonance_hz: fr,
            damping_ratio: zeta,
        };
        let plain = |ts: f64| {
            Excitation::Chirp {
                level_a: 1.0,
                f0_hz: f0,
                f1_hz: f1,
                duration_s: t,
            }
            .current_a(ts)
        };
        // The envelope: i(t)/sin φ(t), at the resonance's time, at the start and at the end.
        let envelope = |x: &Excitation, ts: f64| x.current_a(ts) / plain(ts);
        let t_r = t * (fr / f0).ln() / (f1 / f0).ln();
        let at_resonance = envelope(&shaped(1.0), t_r + 1e-7);
        assert!((at_resonance - 0.01).abs() < 1e-6, "{at_resonance}");
        let r: f64 = f0 * (1e-3 * (f1 / f0).ln() / t).exp() / fr;
        let d = ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
        let start = envelope(&shaped(1.0), 1e-3);
        assert!((start - 0.01 * d / (2.0 * zeta)).abs() < 1e-9, "{start}");
        assert!((envelope(&shaped(0.1), 1e-3) - 0.1).abs() < 1e-12);
        assert!((envelope(&shaped(1.0), t - 0.3) - 1.0).abs() < 1e-12);
        assert_eq!(shaped(1.0).current_a(t + 1.0), 0.0);
        // Bad shapes are errors, before anything runs.
        let g = TransferFunction::second_order(TRUTH[0], TRUTH[1], TRUTH[2]).unwrap();
        let jig = Jig::siso(&g, ideal_sensor(), 1).unwrap();
        for bad in [
            shaped(0.005),
            shaped(1.5),
            Excitation::ShapedChirp {
                level_a: 0.01,
                max_a: 1.0,
                f0_hz: f0,
                f1_hz: f1,
                duration_s: t,
                resonance_hz: fr,
                damping_ratio: 0.0,
            },
        ] {
            assert!(jig.run("bad", true, bad, 60.0).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn the_chirp_sweeps_logarithmically_and_bad_sweeps_are_errors() {
        let x = Excitation::Chirp {
            level_a: 0.1,
            f0_hz: 0.5,
            f1_hz: 8.0,
            duration_s: 40.0,
        };
        // The instantaneous frequency from the phase's slope: f₀ at the start, f₀(f₁/f₀)^½
        // (2 Hz) half way, and zero current after the sweep.
        let freq_at = |t: f64| {
            let h = 1e-4;
            let p = |t: f64| (x.current_a(t) / 0.1).asin();
            (p(t + h) - p(t - h)) / (2.0 * h) / TAU
        };
        assert!((freq_at(1e-3 + 1e-4) - 0.5).abs() < 1e-3);
        assert!((x.current_a(20.0 - 0.0624) / 0.1).abs() < 1.0);
        let g = TransferFunction::second_order(TRUTH[0], TRUTH[1], TRUTH[2]).unwrap();
        let jig = Jig::siso(&g, ideal_sensor(), 1).unwrap();
        let e = jig.run("sweep", true, x, 50.0).unwrap();
        let (_, u) = e.input_x.as_ref().unwrap();
        assert!(u.iter().all(|v| v.abs() <= 0.1));
        assert!(u[4001..].iter().all(|v| *v == 0.0));
        // A 2 Hz sine held reads 2 Hz on the record's spectrum.
        let sine = Excitation::Chirp {
            level_a: 0.1,
            f0_hz: 2.0,
            f1_hz: 2.0,
            duration_s: 20.0,
        };
        let v: Vec<f64> = (0..2000).map(|k| sine.current_a(k as f64 * 0.01)).collect();
        let peak = crate::identify::initial::fft_peak_hz(&v, 0.01).unwrap();
        assert!((peak - 2.0).abs() < 1e-3, "{peak}");
        for bad in [
            (0.1, 0.0, 5.0, 10.0),
            (0.1, 5.0, 1.0, 10.0),
            (0.1, 1.0, 50.0, 10.0),
            (0.1, f64::NAN, 5.0, 10.0),
            (2.0, 1.0, 5.0, 10.0),
            (0.1, 1.0, 5.0, 0.0),
        ] {
            let x = Excitation::Chirp {
                level_a: bad.0,
                f0_hz: bad.1,
                f1_hz: bad.2,
                duration_s: bad.3,
            };
            assert!(jig.run("bad", true, x, 20.0).is_err(), "{bad:?}");
        }
        // Too much current at the resonance leaves the aperture: a message, not a record.
        let err = Jig::from_model(&crate::jig::JigModel::thesis(), 0.0, 1)
            .unwrap()
            .run("big", true, chirp(0.5, 60.0), 60.0)
            .unwrap_err();
        assert!(err.to_string().contains("aperture"), "{err}");
    }

    #[test]
    fn records_a_sweep_cannot_use_are_errors() {
        let e = noise_free_sweep(60.0);
        let opts = SweepOptions::default();
        for segments in [0, 1, 65] {
            assert!(etfe(&e, &SweepOptions { segments, ..opts }).is_err());
        }
        assert!(etfe(
            &e,
            &SweepOptions {
                input_x: false,
                ..opts
            }
        )
        .is_err());
        assert!(etfe(
            &e,
            &SweepOptions {
                min_coherence: f64::NAN,
                ..opts
            }
        )
        .is_err());
        // A step has no power above a few hertz and little coherence: it may fit, but a
        // held input cannot.
        let mut held = e.clone();
        if let Some((_, u)) = held.input_x.as_mut() {
            u.iter_mut().for_each(|v| *v = 0.1);
        }
        assert!(fit_sweep(&held, &opts).is_err());
        // Nothing coherent: the output is noise.
        let mut noise = crate::physics::sensor::NoiseSource::new(3);
        let mut junk = e.clone();
        if let Some(x) = junk.x_m.as_mut() {
            x.iter_mut().for_each(|v| *v = noise.normal());
        }
        assert!(fit_sweep(&junk, &opts).is_err());
        let short = Experiment {
            t_s: e.t_s[..20].to_vec(),
            x_m: e.x_m.as_ref().map(|x| x[..20].to_vec()),
            input_x: e.input_x.as_ref().map(|(k, u)| (*k, u[..20].to_vec())),
            ..e.clone()
        };
        assert!(fit_sweep(&short, &opts).is_err());
        assert!(etfe_of(&[0.0; 100], &[0.0; 99], 0.01, &opts).is_err());
        assert!(second_order_zoh_response(&[1.0, -1.0, 1.0], 0.01, &[1.0]).is_err());
    }

    #[test]
    fn a_sweep_fit_of_a_60_s_record_is_quick() {
        // Debug builds are many times slower than release (criterion's `identify` bench has
        // the release number): this only guards against a slow path creeping in.
        let jig = Jig::from_model(&crate::jig::JigModel::thesis(), 5e-5, 2).unwrap();
        let e = jig.run("sweep", true, chirp(0.05, 60.0), 60.0).unwrap();
        let t0 = std::time::Instant::now();
        let fit = fit_sweep(&e, &SweepOptions::default()).unwrap();
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        assert_eq!(fit.report.grid.samples, 6001);
        assert!(ms < 5000.0, "{ms} ms");
    }
}
