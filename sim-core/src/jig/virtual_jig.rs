//! A virtual jig: experiments generated the way the thesis ran them (section 5.1.1: a step
//! current held 30 s, then released; a 0.1 s pulse as an impulse; nine step levels per
//! electromagnet, section 5.1.6), from a plant model, recorded through the position sensor
//! (sampling, 10-bit quantisation, noise), and a logarithmic sine sweep for identification in
//! the frequency domain (`identify::sweep`). Every file it writes is labelled synthetic.

use crate::error::{Result, SimError};
use crate::identify::data::{Experiment, InputKind};
use crate::jig::model::{DecouplerChoice, JigModel, PlantKind};
use crate::lti::ss::StateSpace;
use crate::lti::tf::TransferFunction;
use crate::lti::Continuous;
use crate::physics::electromagnet::Coil;
use crate::physics::sensor::{NoiseSource, PositionSensor};
use crate::sim::SimWorkspace;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The shape of the commanded current.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Excitation {
    /// `level_a` held for `hold_s`, then released to zero.
    Step {
        /// Current, A.
        level_a: f64,
        /// Hold time, s (30 s in section 5.1.1).
        hold_s: f64,
    },
    /// `level_a` for `width_s` (0.1 s in the thesis), then zero.
    Pulse {
        /// Current, A.
        level_a: f64,
        /// Width, s.
        width_s: f64,
    },
    /// A logarithmic (exponential) sine sweep of amplitude `level_a` from `f0_hz` to `f1_hz`
    /// over `duration_s`, then zero: i(t) = level·sin φ(t) with the instantaneous frequency
    /// f(t) = f₀(f₁/f₀)^{t/T}, so φ(t) = 2π f₀ T (exp(t ln(f₁/f₀)/T) − 1)/ln(f₁/f₀). A log
    /// sweep spends the same time in every octave, so the low frequencies that fix the
    /// static gain are excited as long as the decade around the resonance. `f0_hz == f1_hz`
    /// is a sine held for `duration_s`.
    Chirp {
        /// Amplitude, A.
        level_a: f64,
        /// Start frequency, Hz.
        f0_hz: f64,
        /// End frequency, Hz (below the sensor's Nyquist frequency).
        f1_hz: f64,
        /// Length of the sweep, s (the record may go on: the tip then rings down).
        duration_s: f64,
    },
    /// The log sweep of [`Excitation::Chirp`] with its amplitude shaped for an even output:
    /// A(f) = min(max_a, level_a·|D(f)|/(2ζ)), where D(f) = 1 − r² + j2ζr, r = f/fᵣ, is
    /// the denominator of a second-order channel (eqs 5.5–5.8) with the expected resonance
    /// fᵣ and damping ratio ζ (from a step fit, say). At the resonance the current is
    /// `level_a`; away from it the current grows as the channel's gain falls, up to `max_a`,
    /// so the tip moves about as far at every frequency. A plain sweep's current is limited
    /// everywhere by the resonance's amplification (27× for eq 5.5), which leaves the low
    /// frequencies, where the static gain k/ωₙ² is fixed, with a small signal.
    ShapedChirp {
        /// Current at the resonance, A.
        level_a: f64,
        /// Largest current, A (at most the driver's 1 A).
        max_a: f64,
        /// Start frequency, Hz.
        f0_hz: f64,
        /// End frequency, Hz.
        f1_hz: f64,
        /// Length of the sweep, s.
        duration_s: f64,
        /// Expected resonance fᵣ, Hz.
        resonance_hz: f64,
        /// Expected damping ratio ζ.
        damping_ratio: f64,
    },
}

impl Excitation {
    /// The step of section 5.1.1: 0.2 A held 30 s (records of 60 s then hold as long at rest).
    pub const THESIS_STEP: Excitation = Excitation::Step {
        level_a: 0.2,
        hold_s: 30.0,
    };

    /// The commanded current at `t_s`, A.
    pub fn current_a(&self, t_s: f64) -> f64 {
        match *self {
            Excitation::Step { level_a, hold_s } => {
                if t_s < hold_s - 1e-9 {
                    level_a
                } else {
                    0.0
                }
            }
            Excitation::Pulse { level_a, width_s } => {
                if t_s < width_s - 1e-9 {
                    level_a
                } else {
                    0.0
                }
            }
            Excitation::Chirp {
                level_a,
                f0_hz,
                f1_hz,
                duration_s,
            } => {
                if !(0.0..duration_s - 1e-9).contains(&t_s) {
                    return 0.0;
                }
                let rate = (f1_hz / f0_hz).ln() / duration_s;
                // φ(t) = 2π f₀ (e^{rate·t} − 1)/rate, written with exp_m1 so that rate → 0
                // (a held sine) loses no digits.
                let phase = if rate.abs() < 1e-12 {
                    TAU * f0_hz * t_s
                } else {
                    TAU * f0_hz * (rate * t_s).exp_m1() / rate
                };
                level_a * phase.sin()
            }
            Excitation::ShapedChirp {
                level_a,
                max_a,
                f0_hz,
                f1_hz,
                duration_s,
                resonance_hz,
                damping_ratio,
            } => {
                let plain = Excitation::Chirp {
                    level_a: 1.0,
                    f0_hz,
                    f1_hz,
                    duration_s,
                }
                .current_a(t_s);
                if plain == 0.0 {
                    return 0.0;
                }
                let rate = (f1_hz / f0_hz).ln() / duration_s;
                let r = f0_hz * (rate * t_s).exp() / resonance_hz;
                let d = ((1.0 - r * r).powi(2) + (2.0 * damping_ratio * r).powi(2)).sqrt();
                (level_a * d / (2.0 * damping_ratio)).min(max_a) * plain
            }
        }
    }

    /// Checks the numbers against the driver (|i| ≤ 1 A) and the sample interval `dt_s`.
    fn validate(&self, dt_s: f64) -> Result<()> {
        let (level, until) = match *self {
            Excitation::Step { level_a, hold_s } => (level_a, hold_s),
            Excitation::Pulse { level_a, width_s } => (level_a, width_s),
            Excitation::Chirp {
                level_a,
                f0_hz,
                f1_hz,
                duration_s,
            } => {
                crate::error::ensure_finite("sweep", [f0_hz, f1_hz].iter())?;
                let nyquist_hz = 0.5 / dt_s;
                if !(f0_hz > 0.0 && f0_hz <= f1_hz && f1_hz < nyquist_hz) {
                    return Err(SimError::InvalidArgument(format!(
                        "a sweep needs 0 < f0 ≤ f1 < {nyquist_hz} Hz (the sensor's Nyquist \
                         frequency); got {f0_hz} Hz to {f1_hz} Hz"
                    )));
                }
                (level_a, duration_s)
            }
            Excitation::ShapedChirp {
                level_a,
                max_a,
                f0_hz,
                f1_hz,
                duration_s,
                resonance_hz,
                damping_ratio,
            } => {
                Excitation::Chirp {
                    level_a,
                    f0_hz,
                    f1_hz,
                    duration_s,
                }
                .validate(dt_s)?;
                crate::error::ensure_finite(
                    "shaped sweep",
                    [max_a, resonance_hz, damping_ratio].iter(),
                )?;
                if !(resonance_hz > 0.0 && damping_ratio > 0.0 && level_a > 0.0 && max_a >= level_a)
                {
                    return Err(SimError::InvalidArgument(format!(
                        "a shaped sweep needs a positive resonance ({resonance_hz} Hz), damping \
                         ratio ({damping_ratio}) and current at the resonance ({level_a} A), \
                         and a largest current ({max_a} A) no smaller"
                    )));
                }
                (max_a, duration_s)
            }
        };
        crate::error::ensure_finite("excitation", [level, until].iter())?;
        if until <= 0.0 || level.abs() > 1.0 {
            return Err(SimError::InvalidArgument(
                "the excitation needs a positive length and at most 1 A (the driver's limit)"
                    .into(),
            ));
        }
        Ok(())
    }
}

/// The jig's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Jig {
    /// The plant, 2×2 from control currents (A) to tip displacement (m), continuous.
    pub plant: StateSpace<Continuous>,
    /// Whether the coils' RL lag shapes the delivered current.
    pub coil_lag: bool,
    /// The coils +X, −X, +Y, −Y whose lag that is (Table 3.1).
    pub coils: [Coil; 4],
    /// The sensor (its sample rate is the record's).
    pub sensor: PositionSensor,
    /// Seed of the sensor noise.
    pub seed: u64,
}

impl Jig {
    /// The virtual jig of `model`: its plant in metres (the printed or identified channels
    /// under the documented loop reading, mm per A, scaled to m; or the physical string,
    /// [`crate::jig::plant::pendulum_plant`]), its coils' RL lag (Table 3.1 unless edited) and
    /// its sensor with a noise of `noise_std_m`.
    pub fn from_model(model: &JigModel, noise_std_m: f64, seed: u64) -> Result<Self> {
        model.validate()?;
        let plant = match model.plant {
            PlantKind::Printed => {
                let lp = model.loop_template(DecouplerChoice::None)?;
                let g = lp.plant_ss()?;
                let k = model.plant_output_per_m();
                StateSpace::new(g.a().clone(), g.b().clone(), g.c() / k, g.d() / k)?
            }
            PlantKind::Physical => crate::jig::plant::pendulum_plant(
                &model.beam,
                model.damping_ratio,
                model.force_per_control_current_n_per_a,
            )?,
        };
        Ok(Self {
            plant,
            coil_lag: true,
            coils: model.coils,
            sensor: PositionSensor {
                noise_std_m,
                ..model.sensor
            },
            seed,
        })
    }

    /// A single-axis jig whose X axis is `g` (A → m) and whose Y axis is uncoupled.
    pub fn siso(g: &TransferFunction, sensor: PositionSensor, seed: u64) -> Result<Self> {
        Self::siso_ss(&g.to_ss()?, sensor, seed)
    }

    /// As [`Jig::siso`] for a SISO state-space model (input 0 → output 0).
    pub fn siso_ss(s: &StateSpace<Continuous>, sensor: PositionSensor, seed: u64) -> Result<Self> {
        let n = s.nstates();
        let mut a = nalgebra::DMatrix::zeros(n, n);
        a.copy_from(s.a());
        let mut b = nalgebra::DMatrix::zeros(n, 2);
        b.column_mut(0).copy_from(&s.b().column(0));
        let mut c = nalgebra::DMatrix::zeros(2, n);
        c.row_mut(0).copy_from(&s.c().row(0));
        let mut d = nalgebra::DMatrix::zeros(2, 2);
        d[(0, 0)] = s.d()[(0, 0)];
        Ok(Self {
            plant: StateSpace::new(a, b, c, d)?,
            coil_lag: false,
            coils: Coil::thesis_table_3_1(),
            sensor,
            seed,
        })
    }

    /// One experiment of `duration_s` with the excitation on the X (`axis_x`) or Y coil pair.
    pub fn run(
        &self,
        name: &str,
        axis_x: bool,
        excitation: Excitation,
        duration_s: f64,
    ) -> Result<Experiment> {
        self.sensor.validate()?;
        let dt = self.sensor.dt_s();
        if !(duration_s.is_finite() && duration_s > 2.0 * dt && duration_s / dt <= 1e7) {
            return Err(SimError::InvalidArgument(
                "the duration must cover at least two samples and at most 10⁷".into(),
            ));
        }
        excitation.validate(dt)?;
        // The coil lag, exactly discretised with the plant: plant input = lagged current.
        let sys = if self.coil_lag {
            let coil = self.coils[if axis_x { 0 } else { 2 }];
            let lag = TransferFunction::from_coeffs(
                &[coil.resistance_ohm],
                &[coil.inductance_h, coil.resistance_ohm],
            )?
            .to_ss()?;
            let mut ic = crate::lti::interconnect::Interconnect::new(Continuous);
            ic.input("dx")?.input("dy")?;
            ic.block("Lx", lag.clone(), &["dx"], &["ix"])?;
            ic.block("Ly", lag, &["dy"], &["iy"])?;
            ic.block("G", self.plant.clone(), &["ix", "iy"], &["x", "y"])?;
            ic.build(&["x", "y"])?
        } else {
            self.plant.clone()
        };
        let d = sys.c2d_zoh(dt)?;
        let mut ws = SimWorkspace::new(&d);
        let mut noise = NoiseSource::new(self.seed);
        let steps = (duration_s / dt).round() as usize + 1;
        let mut exp = Experiment {
            name: format!("{name} (synthetic)"),
            t_s: Vec::with_capacity(steps),
            x_m: Some(Vec::with_capacity(steps)),
            y_m: Some(Vec::with_capacity(steps)),
            input_x: None,
            input_y: None,
        };
        let mut input = Vec::with_capacity(steps);
        for k in 0..steps {
            let t = k as f64 * dt;
            let i = excitation.current_a(t);
            let u = if axis_x { [i, 0.0] } else { [0.0, i] };
            let y = ws.step(&d, &u);
            let r = self.sensor.read((y[0], y[1]), (0.0, 0.0), &mut noise);
            let (Some(mx), Some(my)) = (r.x_m, r.y_m) else {
                return Err(SimError::InvalidArgument(format!(
                    "the tip left the sensor's aperture at t = {t:.2} s; use a smaller current"
                )));
            };
            exp.t_s.push(t);
            if let Some(v) = exp.x_m.as_mut() {
                v.push(mx);
            }
            if let Some(v) = exp.y_m.as_mut() {
                v.push(my);
            }
            input.push(i);
        }
        if axis_x {
            exp.input_x = Some((InputKind::CurrentA, input));
        } else {
            exp.input_y = Some((InputKind::CurrentA, input));
        }
        Ok(exp)
    }

    /// Section 5.1.6's nine step levels on one coil pair: 0.1 A to 0.9 A (or `max_a`/9
    /// steps), each held `hold_s` and released, `duration_s` long.
    pub fn levels(
        &self,
        axis_x: bool,
        max_a: f64,
        hold_s: f64,
        duration_s: f64,
    ) -> Result<Vec<Experiment>> {
        (1..=9)
            .map(|k| {
                let level = max_a * k as f64 / 9.0;
                let mut jig = self.clone();
                jig.seed = self.seed.wrapping_add(k);
                jig.run(
                    &format!("{} step {:.3} A", if axis_x { "X" } else { "Y" }, level),
                    axis_x,
                    Excitation::Step {
                        level_a: level,
                        hold_s,
                    },
                    duration_s,
                )
            })
            .collect()
    }
}
