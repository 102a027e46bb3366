//! One-sided amplitude spectra of sampled signals (rustfft), as `scipy.signal.periodogram`
//! with `scaling="spectrum"` gives them but in amplitude: the mean removed, a window applied,
//! zero-padded to a power of two, and scaled so that a sine of amplitude A centred on a bin
//! reads A.

use crate::error::{ensure_finite, Result, SimError};
use rustfft::num_complex::Complex;
use std::f64::consts::TAU;

/// The window applied before the transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// No window (w = 1).
    Rectangular,
    /// Hann, w[k] = ½ − ½ cos(2πk/(n − 1)).
    Hann,
}

impl Window {
    fn weight(self, k: usize, n: usize) -> f64 {
        match self {
            Window::Rectangular => 1.0,
            Window::Hann if n > 1 => 0.5 - 0.5 * (TAU * k as f64 / (n - 1) as f64).cos(),
            Window::Hann => 1.0,
        }
    }
}

/// A one-sided amplitude spectrum.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Bin frequencies 0, 1/(N·dt), …, up to the Nyquist frequency, Hz (N the padded length).
    pub freq_hz: Vec<f64>,
    /// Amplitude of each bin, in the signal's unit: 2|Y_k|/Σw (|Y_k|/Σw at DC and Nyquist).
    pub amplitude: Vec<f64>,
    /// Samples of the signal before padding.
    pub samples: usize,
}

/// Longest signal accepted, samples (a 10 s run at 1 kHz is 10⁴).
pub const MAX_SAMPLES: usize = 1 << 22;

/// The amplitude spectrum of `y` sampled every `dt_s`: mean removed, `window` applied,
/// zero-padded to the power of two at or above `pad_factor`·n.
pub fn amplitude_spectrum(
    y: &[f64],
    dt_s: f64,
    window: Window,
    pad_factor: usize,
) -> Result<Spectrum> {
    SpectrumPlan::new(y.len(), window, pad_factor)?.spectrum(y, dt_s)
}

/// What every spectrum of signals of one length shares: the window's weights w_k (a cosine
/// each for Hann), their sum Σw and the plan of the padded transform (a sine and a cosine per
/// twiddle factor). Made once, it gives each signal's [`amplitude_spectrum`] (the same
/// numbers) for the cost of the transform alone.
pub struct SpectrumPlan {
    weights: Vec<f64>,
    sum_w: f64,
    window: Window,
    pad_factor: usize,
    /// The padded length N.
    len: usize,
    fft: rustfft::algorithm::Radix4<f64>,
}

impl std::fmt::Debug for SpectrumPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpectrumPlan")
            .field("samples", &self.weights.len())
            .field("window", &self.window)
            .field("pad_factor", &self.pad_factor)
            .field("padded_len", &self.len)
            .finish_non_exhaustive()
    }
}

impl SpectrumPlan {
    /// The plan for signals of `samples` samples, `window` applied, zero-padded to the power
    /// of two at or above `pad_factor`·`samples`.
    pub fn new(samples: usize, window: Window, pad_factor: usize) -> Result<Self> {
        let n = samples;
        if !(4..=MAX_SAMPLES).contains(&n) {
            return Err(SimError::InvalidArgument(format!(
                "a spectrum needs 4 to {MAX_SAMPLES} samples (got {n})"
            )));
        }
        if !(1..=64).contains(&pad_factor) {
            return Err(SimError::InvalidArgument(
                "the sample interval must be positive and the padding factor 1…64".into(),
            ));
        }
        let weights: Vec<f64> = (0..n).map(|k| window.weight(k, n)).collect();
        let mut sum_w = 0.0;
        for w in &weights {
            sum_w += w;
        }
        // The padded length is a power of two, so Radix-4 alone does it: naming the algorithm
        // (rather than asking `FftPlanner`) keeps the planner's other algorithms out of the wasm.
        let len = (pad_factor * n).next_power_of_two();
        let fft = rustfft::algorithm::Radix4::new(len, rustfft::FftDirection::Forward);
        Ok(Self {
            weights,
            sum_w,
            window,
            pad_factor,
            len,
            fft,
        })
    }

    /// Whether this is the plan for `samples` samples, `window` and `pad_factor`.
    pub fn fits(&self, samples: usize, window: Window, pad_factor: usize) -> bool {
        (self.weights.len(), self.window, self.pad_factor) == (samples, window, pad_factor)
    }

    /// The amplitude spectrum of `y` (of the plan's length) sampled every `dt_s`: mean removed,
    /// the window applied, zero-padded; bin k of the padded length N reads
    /// 2|Y_k|/Σw (|Y_k|/Σw at DC and at N/2).
    pub fn spectrum(&self, y: &[f64], dt_s: f64) -> Result<Spectrum> {
        let n = self.weights.len();
        if y.len() != n {
            return Err(SimError::Dimension(format!(
                "the spectrum's plan is for {n} samples (got {})",
                y.len()
            )));
        }
        ensure_finite("signal", y.iter())?;
        ensure_finite("sample interval", [dt_s].iter())?;
        if dt_s <= 0.0 {
            return Err(SimError::InvalidArgument(
                "the sample interval must be positive and the padding factor 1…64".into(),
            ));
        }
        let mean = y.iter().sum::<f64>() / n as f64;
        let len = self.len;
        let mut buf: Vec<Complex<f64>> = (0..len)
            .map(|k| {
                if k < n {
                    Complex::new((y[k] - mean) * self.weights[k], 0.0)
                } else {
                    Complex::new(0.0, 0.0)
                }
            })
            .collect();
        use rustfft::Fft;
        self.fft.process(&mut buf);
        let half = len / 2;
        let df = 1.0 / (len as f64 * dt_s);
        let amplitude = buf[..=half]
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let one_sided = if k == 0 || k == half { 1.0 } else { 2.0 };
                one_sided * c.norm() / self.sum_w
            })
            .collect();
        Ok(Spectrum {
            freq_hz: (0..=half).map(|k| k as f64 * df).collect(),
            amplitude,
            samples: n,
        })
    }
}

impl Spectrum {
    /// The frequency of the largest bin from bin `first_bin` on (bins below it skipped, e.g.
    /// those the mean removal and window leave near DC), refined by a parabola through the
    /// peak and its neighbours, Hz.
    pub fn peak_hz(&self, first_bin: usize) -> Option<f64> {
        let last = self.amplitude.len().checked_sub(1)?;
        let (k, _) = self
            .amplitude
            .iter()
            .enumerate()
            .take(last)
            .skip(first_bin.max(1))
            .max_by(|a, b| a.1.total_cmp(b.1))?;
        let (a, b, c) = (
            self.amplitude[k - 1],
            self.amplitude[k],
            self.amplitude[k + 1],
        );
        let denom = a - 2.0 * b + c;
        let shift = if denom.abs() > 0.0 {
            0.5 * (a - c) / denom
        } else {
            0.0
        };
        let df = self.freq_hz.get(1).copied()?;
        Some((k as f64 + shift.clamp(-0.5, 0.5)) * df)
    }

    /// The bins up to `max_hz`, as (frequency Hz, amplitude) slices.
    pub fn up_to(&self, max_hz: f64) -> (&[f64], &[f64]) {
        let m = self.freq_hz.partition_point(|&f| f <= max_hz);
        (&self.freq_hz[..m], &self.amplitude[..m])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(n: usize, dt: f64, f: f64, a: f64, offset: f64) -> Vec<f64> {
        (0..n)
            .map(|k| offset + a * (TAU * f * k as f64 * dt).sin())
            .collect()
    }

    #[test]
    fn a_bin_centred_sine_reads_its_amplitude() {
        let (n, dt) = (1024, 1e-3);
        // Bin 50 of 1024 at 1 kHz: 48.828125 Hz.
        let f = 50.0 / (n as f64 * dt);
        let y = sine(n, dt, f, 2.5, 7.0);
        let s = amplitude_spectrum(&y, dt, Window::Rectangular, 1).unwrap();
        assert_eq!(s.freq_hz.len(), n / 2 + 1);
        assert!((s.amplitude[50] - 2.5).abs() < 1e-12, "{}", s.amplitude[50]);
        assert!(s.amplitude[0] < 1e-12, "the mean is removed");
        for (k, a) in s.amplitude.iter().enumerate() {
            if k != 50 {
                assert!(*a < 1e-11, "bin {k}: {a}");
            }
        }
        assert!((s.peak_hz(1).unwrap() - f).abs() < 1e-9);
        // Hann: the same peak amplitude (coherent gain corrected), leakage into the two
        // neighbours at half the amplitude.
        let h = amplitude_spectrum(&y, dt, Window::Hann, 1).unwrap();
        assert!(
            (h.amplitude[50] - 2.5).abs() < 5e-3 * 2.5,
            "{}",
            h.amplitude[50]
        );
        assert!((h.amplitude[49] - 1.25).abs() < 5e-3 * 2.5);
    }

    #[test]
    fn padding_refines_the_grid_and_the_peak_lies_between_bins() {
        let (n, dt, f) = (3000, 1e-3, 12.345);
        let y = sine(n, dt, f, 1.0, 0.0);
        let s = amplitude_spectrum(&y, dt, Window::Hann, 4).unwrap();
        assert_eq!(s.freq_hz.len(), 16384 / 2 + 1);
        assert!((s.freq_hz[1] - 1.0 / (16384.0 * dt)).abs() < 1e-15);
        let p = s.peak_hz(1).unwrap();
        assert!((p - f).abs() < 0.01, "{p}");
        let (fr, amp) = s.up_to(20.0);
        assert!(fr.last().is_some_and(|&x| x <= 20.0) && fr.len() == amp.len());
        assert!(amp.iter().copied().fold(0.0, f64::max) > 0.9);
    }

    #[test]
    fn parseval_holds_without_a_window() {
        // Σ(y − ȳ)² = (1/N) Σ|Y_k|² over the full (unpadded) transform; the one-sided
        // amplitudes give it back as n·(A₀² + Σ A_k²/2 + A_{N/2}²) for a real signal.
        let n = 256;
        let y: Vec<f64> = (0..n).map(|k| ((k * 37 % 101) as f64).sin()).collect();
        let mean = y.iter().sum::<f64>() / n as f64;
        let energy: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
        let s = amplitude_spectrum(&y, 1.0, Window::Rectangular, 1).unwrap();
        let last = s.amplitude.len() - 1;
        let from_bins: f64 = s
            .amplitude
            .iter()
            .enumerate()
            .map(|(k, a)| {
                if k == 0 || k == last {
                    a * a
                } else {
                    a * a / 2.0
                }
            })
            .sum::<f64>()
            * n as f64;
        assert!(
            (from_bins - energy).abs() < 1e-9 * energy,
            "{from_bins} vs {energy}"
        );
    }

    #[test]
    fn a_plan_gives_the_same_spectra_for_every_signal_of_its_length() {
        let (n, dt) = (1500, 1e-3);
        let plan = SpectrumPlan::new(n, Window::Hann, 2).unwrap();
        assert!(plan.fits(n, Window::Hann, 2) && !plan.fits(n, Window::Hann, 1));
        for f in [3.0, 17.5, 120.0] {
            let y = sine(n, dt, f, 1.5, 0.25);
            let once = amplitude_spectrum(&y, dt, Window::Hann, 2).unwrap();
            assert_eq!(plan.spectrum(&y, dt).unwrap(), once, "bit for bit");
        }
        assert!(plan.spectrum(&[0.0; 10], dt).is_err());
        assert!(plan.spectrum(&sine(n, dt, 1.0, 1.0, 0.0), 0.0).is_err());
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(amplitude_spectrum(&[1.0, 2.0], 1e-3, Window::Hann, 1).is_err());
        assert!(amplitude_spectrum(&[1.0, f64::NAN, 0.0, 1.0], 1e-3, Window::Hann, 1).is_err());
        assert!(amplitude_spectrum(&[0.0; 8], 0.0, Window::Hann, 1).is_err());
        assert!(amplitude_spectrum(&[0.0; 8], 1e-3, Window::Hann, 0).is_err());
        // A constant signal has an all-zero spectrum, not NaNs.
        let s = amplitude_spectrum(&[3.0; 16], 1e-3, Window::Hann, 1).unwrap();
        assert!(s.amplitude.iter().all(|a| *a == 0.0));
    }
}
