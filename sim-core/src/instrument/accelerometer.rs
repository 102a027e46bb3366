//! The instrument itself: the frame accelerates, the loop holds the tip, and the control
//! current reads the acceleration (eqs 1.1–1.2 in their linear form).
//!
//! In the frame's coordinates the tip mass M feels the inertial force F = −M·a (eq 1.1,
//! [`frame_acceleration_force_n`]); the loop's actuator force k_F·i_c balances it once the tip
//! is held, so the estimate is â = k_F·i_c/M ([`acceleration_from_control_current_m_s2`],
//! the linear counterpart of eq 1.2). The instrument's transfer function is therefore
//! H(s) = â/a = −k_F·T(s), with T the loop's response from the X disturbance force (N) to
//! the X control current (A). Its DC value is the scale factor (1 for a loop that holds the
//! tip exactly at DC, e.g. with integral action), its −3 dB frequency the bandwidth.

use crate::control::closed_loop::{
    acceleration_from_control_current_m_s2, frame_acceleration_force_n, ThesisLoop,
};
use crate::error::{ensure_finite, Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::Lti;
use serde::{Deserialize, Serialize};

/// A frame acceleration along X.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FrameMotion {
    /// a(t) = A for t ≥ 0.
    Step {
        /// Amplitude, m/s².
        amplitude_m_s2: f64,
    },
    /// a(t) = A·sin(2πft).
    Sine {
        /// Amplitude, m/s².
        amplitude_m_s2: f64,
        /// Frequency, Hz.
        freq_hz: f64,
    },
    /// A linear chirp from f₀ to f₁ over the run: a(t) = A·sin(2π(f₀t + (f₁ − f₀)t²/(2T))).
    Sweep {
        /// Amplitude, m/s².
        amplitude_m_s2: f64,
        /// Start frequency, Hz.
        f0_hz: f64,
        /// End frequency, Hz.
        f1_hz: f64,
    },
    /// A recorded or designed acceleration, interpolated linearly between its samples and
    /// held at its end values outside them.
    Profile(Profile),
}

/// Most samples a loaded acceleration profile may have.
pub const MAX_PROFILE_SAMPLES: usize = 200_000;

/// An acceleration profile a(t): samples at strictly increasing times from t ≥ 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    t_s: Vec<f64>,
    a_m_s2: Vec<f64>,
}

impl Profile {
    /// A profile from its samples: at least two, at most [`MAX_PROFILE_SAMPLES`], finite,
    /// times strictly increasing from t ≥ 0.
    pub fn new(t_s: Vec<f64>, a_m_s2: Vec<f64>) -> Result<Self> {
        if t_s.len() != a_m_s2.len() {
            return Err(SimError::Dimension(format!(
                "{} times but {} accelerations",
                t_s.len(),
                a_m_s2.len()
            )));
        }
        if t_s.len() < 2 || t_s.len() > MAX_PROFILE_SAMPLES {
            return Err(SimError::InvalidArgument(format!(
                "a profile needs 2 to {MAX_PROFILE_SAMPLES} samples, got {}",
                t_s.len()
            )));
        }
        ensure_finite("profile times", t_s.iter())?;
        ensure_finite("profile accelerations", a_m_s2.iter())?;
        if t_s[0] < 0.0 {
            return Err(SimError::InvalidArgument(
                "profile times must start at t ≥ 0".into(),
            ));
        }
        if let Some(k) = t_s.windows(2).position(|w| w[1] <= w[0]) {
            return Err(SimError::InvalidArgument(format!(
                "profile times must increase: sample {} (t = {}) is not after t = {}",
                k + 2,
                t_s[k + 1],
                t_s[k]
            )));
        }
        Ok(Self { t_s, a_m_s2 })
    }

    /// Reads a profile from CSV text: two columns, time (s) and acceleration (m/s²); an
    /// optional header line; lines starting with `#` are comments. Read as experiment files
    /// are ([`crate::csv_text`]): comma, semicolon or tab separators, decimal commas with
    /// semicolons or tabs, a UTF-8 byte-order mark, CRLF line ends. Errors name the line.
    pub fn parse_csv(text: &str) -> Result<Self> {
        use crate::csv_text::{parse_number, strip_bom, Item, Records};
        let data_error = |line: usize, column: Option<&str>, message: String| SimError::Data {
            line,
            column: column.map(str::to_string),
            message,
        };
        let (text, _) = strip_bom(text);
        let mut records = Records::new(text);
        let mut decimal_comma = false;
        let mut first = true;
        let (mut t, mut a) = (Vec::new(), Vec::new());
        while let Some(item) = records.next() {
            let line = match item {
                Ok(Item::Comment(_)) => continue,
                Ok(Item::Record(line)) => line,
                Err(e) => return Err(data_error(e.line, None, format!("not CSV: {}", e.message))),
            };
            let is_first = std::mem::replace(&mut first, false);
            let mut fields = records.fields();
            if fields.len() < 2 {
                return Err(data_error(
                    line,
                    None,
                    "expected two columns: time (s), acceleration (m/s²)".into(),
                ));
            }
            let (f0, f1) = (fields.next().unwrap_or(""), fields.next().unwrap_or(""));
            let comma = records
                .separator()
                .is_some_and(|s| s.allows_decimal_comma());
            let tk = parse_number(f0, comma, &mut decimal_comma);
            let ak = parse_number(f1, comma, &mut decimal_comma);
            match (tk, ak) {
                (Some(tk), Some(ak)) => {
                    if t.len() == MAX_PROFILE_SAMPLES {
                        return Err(data_error(
                            line,
                            None,
                            format!("more than {MAX_PROFILE_SAMPLES} samples"),
                        ));
                    }
                    t.push(tk);
                    a.push(ak);
                }
                // The first non-comment line may be a header.
                (None, None) if is_first => continue,
                (None, _) => {
                    return Err(data_error(
                        line,
                        Some("time_s"),
                        format!("“{f0}” is not a number"),
                    ))
                }
                (_, None) => {
                    return Err(data_error(
                        line,
                        Some("acceleration_m_s2"),
                        format!("“{f1}” is not a number"),
                    ))
                }
            }
        }
        Profile::new(t, a).map_err(|e| match e {
            SimError::Data { .. } => e,
            other => data_error(0, None, other.to_string()),
        })
    }

    /// Sample times, s.
    pub fn t_s(&self) -> &[f64] {
        &self.t_s
    }

    /// Accelerations, m/s².
    pub fn a_m_s2(&self) -> &[f64] {
        &self.a_m_s2
    }

    /// The last sample's time, s: the natural length of a run.
    pub fn end_s(&self) -> f64 {
        self.t_s[self.t_s.len() - 1]
    }

    /// a(t) by linear interpolation, held at the end values outside the samples.
    pub fn at(&self, t: f64) -> f64 {
        let n = self.t_s.len();
        let k = self.t_s.partition_point(|&x| x <= t);
        if k == 0 {
            return self.a_m_s2[0];
        }
        if k >= n {
            return self.a_m_s2[n - 1];
        }
        let (t0, t1) = (self.t_s[k - 1], self.t_s[k]);
        let (a0, a1) = (self.a_m_s2[k - 1], self.a_m_s2[k]);
        a0 + (a1 - a0) * (t - t0) / (t1 - t0)
    }
}

impl FrameMotion {
    /// a(t), m/s², for a run of length `duration_s`.
    pub fn at(&self, t_s: f64, duration_s: f64) -> f64 {
        use std::f64::consts::TAU;
        match *self {
            FrameMotion::Step { amplitude_m_s2 } => amplitude_m_s2,
            FrameMotion::Sine {
                amplitude_m_s2,
                freq_hz,
            } => amplitude_m_s2 * (TAU * freq_hz * t_s).sin(),
            FrameMotion::Sweep {
                amplitude_m_s2,
                f0_hz,
                f1_hz,
            } => {
                let k = (f1_hz - f0_hz) / duration_s.max(f64::MIN_POSITIVE);
                amplitude_m_s2 * (TAU * (f0_hz * t_s + 0.5 * k * t_s * t_s)).sin()
            }
            FrameMotion::Profile(ref p) => p.at(t_s),
        }
    }

    fn validate(&self) -> Result<()> {
        let v: Vec<f64> = match *self {
            FrameMotion::Step { amplitude_m_s2 } => vec![amplitude_m_s2],
            FrameMotion::Sine {
                amplitude_m_s2,
                freq_hz,
            } => vec![amplitude_m_s2, freq_hz],
            FrameMotion::Sweep {
                amplitude_m_s2,
                f0_hz,
                f1_hz,
            } => vec![amplitude_m_s2, f0_hz, f1_hz],
            // Validated when it was made.
            FrameMotion::Profile(_) => return Ok(()),
        };
        ensure_finite("frame motion", v.iter())?;
        if v[1..].iter().any(|f| *f < 0.0) {
            return Err(SimError::InvalidArgument(
                "frequencies must not be negative".into(),
            ));
        }
        Ok(())
    }
}

/// A run of the instrument.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AccelRun {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// The true frame acceleration, m/s².
    pub true_m_s2: Vec<f64>,
    /// The estimate k_F·i_c/M, m/s².
    pub estimate_m_s2: Vec<f64>,
    /// Tip deflection X, m.
    pub x_m: Vec<f64>,
    /// RMS of (estimate − true) over the run, m/s².
    pub rms_error_m_s2: f64,
    /// RMS of the true acceleration, m/s².
    pub rms_true_m_s2: f64,
}

/// The instrument's figures of merit with a given loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Instrument {
    /// H(0) = â/a at DC (1: a true reading).
    pub scale_factor: f64,
    /// Lowest frequency where |H(jω)| leaves the band |H(0)|·[1/√2, √2], Hz (`None` if it
    /// stays inside up to 1 kHz).
    pub bandwidth_hz: Option<f64>,
    /// Largest |H(jω)|/|H(0)| up to the bandwidth (a resonant instrument overshoots).
    pub peak_ratio: f64,
    /// Frequency up to which the reading itself is within ±3 dB of the true acceleration
    /// (|H(jω)| in [1/√2, √2], no calibration), Hz: 0 when the DC reading is already off by
    /// more, `None` when it stays inside up to 1 kHz. What the tuner's bandwidth cost
    /// maximises.
    #[serde(default)]
    pub true_band_hz: Option<f64>,
}

/// The instrument of `lp`'s X axis: H(s) from frame acceleration to the estimate.
pub fn instrument_response(lp: &ThesisLoop) -> Result<StateSpace> {
    instrument_of_linear(&lp.linear()?, lp.reading.force_per_control_current_n_per_a)
}

/// [`instrument_response`] from the loop's linear form `sys` ([`ThesisLoop::linear`]) and its
/// k_F, for a caller that has built it already.
pub fn instrument_of_linear(sys: &StateSpace, kf: f64) -> Result<StateSpace> {
    // â/a = (k_F/M)·T_{d→ic}·(−M) = −k_F·T: built from the loop's (d_x → i_cx) channel.
    let c = sys.c().rows(2, 1) * (-kf);
    let d = sys.d().view((2, 0), (1, 1)) * (-kf);
    StateSpace::new(
        sys.a().clone(),
        sys.b().columns(0, 1).into_owned(),
        c,
        d.into_owned(),
    )
}

/// Scale factor, bandwidth and peak of the instrument (the loop must be stable).
pub fn instrument(lp: &ThesisLoop) -> Result<Instrument> {
    instrument_figures(&instrument_response(lp)?)
}

/// [`instrument`]'s figures of the instrument `h` ([`instrument_response`]; it must be stable).
pub fn instrument_figures(h: &StateSpace) -> Result<Instrument> {
    if !h.is_stable()? {
        return Err(SimError::Unstable(
            "the loop is unstable: the instrument reads nothing".into(),
        ));
    }
    let (h0, relative) = relative_band(h)?;
    let peak = if h0 != 0.0 {
        (relative.peak_gain / h0.abs()).max(1.0)
    } else {
        1.0
    };
    let true_band_hz = crate::analysis::band::true_band_hz(h)?;
    Ok(Instrument {
        scale_factor: h0,
        bandwidth_hz: relative.edge_hz,
        peak_ratio: peak,
        true_band_hz,
    })
}

/// The calibrated instrument's band of a stable `h` (the caller has checked its poles): its
/// scale factor H(0) and where |H(jω)| first leaves [|H(0)|/√2, |H(0)|·√2], the
/// [`Instrument::bandwidth_hz`] of [`instrument_figures`] without the stability check and the
/// uncalibrated band (a Monte Carlo over a fit needs the bandwidth alone, 200 times).
pub fn relative_band(h: &StateSpace) -> Result<(f64, crate::analysis::band::BandEdge)> {
    let h0 = h.dc_gain()?[(0, 0)];
    let (lo, hi) = (h0.abs() / 2f64.sqrt(), h0.abs() * 2f64.sqrt());
    Ok((h0, crate::analysis::band::band_edge(h, lo, hi)?))
}

/// Simulates the linear loop under the frame motion for `duration_s` at `dt_s`, the tip mass
/// `tip_mass_kg` feeling the inertial force −M·a (eq 1.1) and the estimate read back with the
/// same M (the estimate does not depend on M; the deflection does).
pub fn run(
    lp: &ThesisLoop,
    tip_mass_kg: f64,
    motion: FrameMotion,
    duration_s: f64,
    dt_s: f64,
) -> Result<AccelRun> {
    motion.validate()?;
    ensure_finite("run length", [duration_s, dt_s].iter())?;
    if !(dt_s > 0.0 && duration_s > dt_s && duration_s / dt_s <= 2e5) {
        return Err(SimError::InvalidArgument(
            "the run must be longer than its step and at most 200 000 steps".into(),
        ));
    }
    let sys = lp.linear()?;
    if !sys.is_stable()? {
        return Err(SimError::Unstable(
            "the loop is unstable: the instrument reads nothing".into(),
        ));
    }
    let m = tip_mass_kg;
    let n = (duration_s / dt_s).round() as usize + 1;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt_s).collect();
    let a: Vec<f64> = t.iter().map(|&tk| motion.at(tk, duration_s)).collect();
    // Zero-order-hold steps of the loop (modal where it is well conditioned): exact at the
    // samples for an input held over each step, as `lsim`.
    let mut stepper = crate::sim::modal::Stepper::new(&sys, dt_s)?;
    let (mut x, mut ic) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for &ak in &a {
        let y = stepper.step(&[frame_acceleration_force_n(m, ak)?, 0.0]);
        x.push(y[0]);
        ic.push(y[2]);
    }
    let est: Vec<f64> = ic
        .iter()
        .map(|&i| acceleration_from_control_current_m_s2(&lp.reading, m, i))
        .collect::<Result<_>>()?;
    let rms = |v: &mut dyn Iterator<Item = f64>| {
        let (s, k) = v.fold((0.0, 0usize), |(s, k), x| (s + x * x, k + 1));
        (s / k.max(1) as f64).sqrt()
    };
    let rms_error = rms(&mut est.iter().zip(&a).map(|(e, t)| e - t));
    let rms_true = rms(&mut a.iter().copied());
    Ok(AccelRun {
        x_m: x,
        t_s: t,
        true_m_s2: a,
        estimate_m_s2: est,
        rms_error_m_s2: rms_error,
        rms_true_m_s2: rms_true,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{LeadLag, Pid};

    /// The Table 5.1 tip mass, kg.
    const M: f64 = 0.004;

    fn pid_loop() -> ThesisLoop {
        // A first-principles axis with integral action holds the tip at DC: scale factor 1.
        crate::jig::JigModel::first_principles()
            .thesis_loop(
                crate::jig::DecouplerChoice::None,
                Pid {
                    kp: 40.0,
                    ki: 200.0,
                    kd: 2.0,
                    filter_s: 0.005,
                },
            )
            .unwrap()
    }

    #[test]
    fn integral_action_reads_the_acceleration_exactly_at_dc() {
        let lp = pid_loop();
        let ins = instrument(&lp).unwrap();
        assert!((ins.scale_factor - 1.0).abs() < 1e-9, "{ins:?}");
        let bw = ins.bandwidth_hz.expect("a finite bandwidth");
        assert!(bw > 0.01 && bw < 1000.0);
        // Reading the true value at DC, the uncalibrated band is the calibrated one.
        let tb = ins.true_band_hz.expect("a band");
        assert!((tb - bw).abs() <= 1e-6 * bw, "{tb} vs {bw}");
        // A slow sine well inside the bandwidth is read with a small error; a step settles.
        let r = run(
            &lp,
            M,
            FrameMotion::Step {
                amplitude_m_s2: 2.0,
            },
            60.0 / bw,
            1e-2,
        )
        .unwrap();
        let last = *r.estimate_m_s2.last().unwrap();
        assert!((last - 2.0).abs() < 1e-3 * 2.0, "{last}");
        // Twice the mass: twice the deflection, the same estimate (the linear map â/a = −k_F·T).
        let heavy = run(
            &lp,
            2.0 * M,
            FrameMotion::Step {
                amplitude_m_s2: 2.0,
            },
            60.0 / bw,
            1e-2,
        )
        .unwrap();
        for k in [10, r.x_m.len() / 2, r.x_m.len() - 1] {
            assert!((heavy.x_m[k] - 2.0 * r.x_m[k]).abs() <= 1e-12 * r.x_m[k].abs().max(1e-9));
            assert!((heavy.estimate_m_s2[k] - r.estimate_m_s2[k]).abs() <= 1e-9);
        }
        let f = bw / 10.0;
        let s = run(
            &lp,
            M,
            FrameMotion::Sine {
                amplitude_m_s2: 1.0,
                freq_hz: f,
            },
            3.0 / f,
            1e-2,
        )
        .unwrap();
        assert!(
            s.rms_error_m_s2 < 0.3 * s.rms_true_m_s2,
            "{} of {}",
            s.rms_error_m_s2,
            s.rms_true_m_s2
        );
    }

    #[test]
    fn a_loaded_profile_reads_like_the_motion_it_samples() {
        let text =
            "# a ramp to 2 m/s², then held\ntime_s, acceleration_m_s2\n0, 0\n0.5, 2\n\n30, 2\n";
        let p = Profile::parse_csv(text).unwrap();
        assert_eq!(p.t_s(), &[0.0, 0.5, 30.0]);
        assert_eq!(p.end_s(), 30.0);
        assert_eq!(p.at(0.25), 1.0);
        assert_eq!(p.at(-1.0), 0.0);
        assert_eq!(p.at(9.0), 2.0);
        // Held at 2 m/s² after 0.5 s: the run ends like a step of 2 m/s² does.
        let lp = pid_loop();
        let prof = run(&lp, M, FrameMotion::Profile(p), 30.0, 1e-3).unwrap();
        let step = run(
            &lp,
            M,
            FrameMotion::Step {
                amplitude_m_s2: 2.0,
            },
            30.0,
            1e-3,
        )
        .unwrap();
        let (a, b) = (
            prof.estimate_m_s2.last().unwrap(),
            step.estimate_m_s2.last().unwrap(),
        );
        assert!((a - b).abs() < 1e-3 * b.abs(), "{a} vs {b}");
        assert_eq!(prof.true_m_s2[250], 1.0);
    }

    #[test]
    fn bad_profiles_name_the_line() {
        let err = |t: &str| Profile::parse_csv(t).unwrap_err().to_string();
        assert!(
            err("t,a\n0,1\n0.1,x\n").contains("line 3"),
            "{}",
            err("t,a\n0,1\n0.1,x\n")
        );
        assert!(err("0,1\n0.1\n").contains("two columns"));
        assert!(err("0,1\n0,2\n").contains("increase"));
        assert!(err("0,1\n").contains("2 to"));
        assert!(err("").contains("2 to"));
        assert!(err("0,1\n1,NaN\n").contains("finite") || err("0,1\n1,NaN\n").contains("NaN"));
        assert!(err("-1,0\n1,0\n").contains("t ≥ 0"));
        assert!(Profile::new(vec![0.0, 1.0], vec![1.0]).is_err());
        assert!(err("t;a\n0;1\n0,1;x\n").contains("line 3"));
        assert!(err("0,1\n\"0.5,2\n").contains("quote"));
    }

    #[test]
    fn profiles_are_read_like_experiment_files() {
        let want = Profile::parse_csv("time_s,acceleration_m_s2\n0,0\n0.5,2\n30,2\n").unwrap();
        for text in [
            "\u{feff}# logger\r\ntime_s;acceleration_m_s2\r\n0;0\r\n0,5;2\r\n30;2\r\n",
            "time_s\tacceleration_m_s2\n0\t0\n0,5\t2,0\n30\t2\n",
            "# no header\n0;0\n0,5;2\n\n30;2\n",
            "\"t\",\"a\"\n0,0\n0.5,2\n30,2\n",
        ] {
            assert_eq!(Profile::parse_csv(text).unwrap(), want, "{text:?}");
        }
    }

    #[test]
    fn the_instrument_response_matches_the_simulated_steady_state() {
        let lp = crate::jig::JigModel::first_principles()
            .thesis_loop(
                crate::jig::DecouplerChoice::None,
                LeadLag {
                    a1: 20.0,
                    a2: 100.0,
                    a3: 40.0,
                    a4: 400.0,
                },
            )
            .unwrap();
        {
            let ins = instrument(&lp).unwrap();
            let r = run(
                &lp,
                M,
                FrameMotion::Step {
                    amplitude_m_s2: 1.0,
                },
                30.0,
                1e-3,
            )
            .unwrap();
            let last = *r.estimate_m_s2.last().unwrap();
            assert!(
                (last - ins.scale_factor).abs() < 1e-3 * ins.scale_factor.abs().max(1e-9),
                "{last} vs {ins:?}"
            );
        }
        assert!(run(
            &lp,
            M,
            FrameMotion::Sine {
                amplitude_m_s2: f64::NAN,
                freq_hz: 1.0
            },
            1.0,
            1e-3
        )
        .is_err());
        assert!(run(
            &lp,
            M,
            FrameMotion::Sweep {
                amplitude_m_s2: 1.0,
                f0_hz: -1.0,
                f1_hz: 2.0
            },
            1.0,
            1e-3
        )
        .is_err());
        assert!(run(
            &lp,
            M,
            FrameMotion::Step {
                amplitude_m_s2: 1.0
            },
            1.0,
            0.0
        )
        .is_err());
    }
}
