//! The beam models that identification fits, each with a few physical parameters, and the
//! least-squares problem of eq 4.3 for one experiment.

use super::data::Experiment;
use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::tf::TransferFunction;
use crate::lti::Lti;
use crate::numerics::optimise::Residuals;
use crate::physics::asm::{AsmDamping, AssumedModes, ModeFamily};
use crate::physics::beam::BeamProperties;
use crate::physics::kelvin_voigt::KelvinVoigtBeam;
use crate::physics::nlink::NLinkPendulum;
use serde::{Deserialize, Serialize};

/// A model to fit. Written in files, links and messages as its label ("second-order",
/// "nlink-3", [`ModelKind::label`]), which [`ModelKind::parse`] reads back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// The free decay of one mode after release (eq 5.2, with the release velocity):
    /// W(t) = e^{−ζωₙt}(W₀ cos ω_d t + (V₀ + ζωₙW₀)/ω_d · sin ω_d t) + offset.
    /// Parameters W₀ (m), V₀ (m/s), ζ, fₙ (Hz), offset (m). Needs no input.
    FreeDecay,
    /// One mode driven by the input: G(s) = k/(s² + c s + ω²) (the single-link "two-link
    /// pendulum" the thesis chose, eq 3.13, as in eqs 5.5–5.8). Parameters k, c, ω².
    SecondOrder,
    /// The N-link pendulum (appendix B.2.2) of the Table 5.1 string: stiffness scale on the
    /// joint springs, joint damping B, input gain (tip force per input unit).
    NLink {
        /// Number of links.
        links: usize,
    },
    /// Assumed modes, polynomial basis: scale on EI, mass-proportional Rayleigh damping α₁,
    /// input gain.
    AsmPolynomial {
        /// Number of modes.
        modes: usize,
    },
    /// Assumed modes, cantilever eigenfunctions: as the polynomial model.
    AsmEigen {
        /// Number of modes.
        modes: usize,
    },
    /// The Kelvin–Voigt beam transfer function (eq 3.23) truncated to `terms` pole pairs
    /// (eq 3.24): scale on EI, damping coefficient C_d, input gain (tip torque per unit).
    KelvinVoigt {
        /// Pole pairs kept.
        terms: usize,
    },
}

impl Serialize for ModelKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&self.label())
    }
}

impl<'de> Deserialize<'de> for ModelKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        ModelKind::parse(&text).map_err(serde::de::Error::custom)
    }
}

impl std::fmt::Display for ModelKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.label())
    }
}

impl ModelKind {
    /// Parses `free-decay`, `second-order`, `nlink-N`, `asm-poly-N`, `asm-eigen-N`,
    /// `kelvin-voigt-N`.
    pub fn parse(text: &str) -> Result<Self> {
        let t = text.trim().to_ascii_lowercase();
        let count = |prefix: &str| -> Option<usize> {
            t.strip_prefix(prefix)
                .and_then(|n| n.parse::<usize>().ok())
                .filter(|n| (1..=12).contains(n))
        };
        match t.as_str() {
            "free-decay" => return Ok(ModelKind::FreeDecay),
            "second-order" => return Ok(ModelKind::SecondOrder),
            _ => {}
        }
        if let Some(n) = count("nlink-") {
            return Ok(ModelKind::NLink { links: n });
        }
        if let Some(n) = count("asm-poly-") {
            return Ok(ModelKind::AsmPolynomial { modes: n });
        }
        if let Some(n) = count("asm-eigen-") {
            return Ok(ModelKind::AsmEigen { modes: n });
        }
        if let Some(n) = count("kelvin-voigt-") {
            return Ok(ModelKind::KelvinVoigt { terms: n });
        }
        Err(SimError::InvalidArgument(format!(
            "unknown model '{text}' (free-decay, second-order, nlink-N, asm-poly-N, asm-eigen-N, \
             kelvin-voigt-N with N from 1 to 12)"
        )))
    }

    /// The name `parse` reads.
    pub fn label(&self) -> String {
        match self {
            ModelKind::FreeDecay => "free-decay".into(),
            ModelKind::SecondOrder => "second-order".into(),
            ModelKind::NLink { links } => format!("nlink-{links}"),
            ModelKind::AsmPolynomial { modes } => format!("asm-poly-{modes}"),
            ModelKind::AsmEigen { modes } => format!("asm-eigen-{modes}"),
            ModelKind::KelvinVoigt { terms } => format!("kelvin-voigt-{terms}"),
        }
    }

    /// Parameter names with units (per input unit: A for a current, 1 for a step input).
    pub fn param_names(&self) -> Vec<&'static str> {
        match self {
            ModelKind::FreeDecay => vec![
                "w0_m",
                "v0_m_s",
                "damping_ratio",
                "natural_freq_hz",
                "offset_m",
            ],
            ModelKind::SecondOrder => vec![
                "gain_m_s2_per_unit",
                "damping_coeff_per_s",
                "omega_sq_rad2_s2",
            ],
            ModelKind::NLink { .. } => {
                vec![
                    "stiffness_scale",
                    "joint_damping_n_m_s_rad",
                    "gain_n_per_unit",
                ]
            }
            ModelKind::AsmPolynomial { .. } | ModelKind::AsmEigen { .. } => {
                vec!["stiffness_scale", "rayleigh_mass_per_s", "gain_n_per_unit"]
            }
            ModelKind::KelvinVoigt { .. } => {
                vec!["stiffness_scale", "kelvin_voigt_pa_s", "gain_n_m_per_unit"]
            }
        }
    }

    /// What a person reads for a parameter of [`ModelKind::param_names`]: its meaning,
    /// symbol and unit (e.g. "gain k (m·s⁻²·A⁻¹)"); the name itself for one it does not know.
    /// "per unit" is per ampere for a current input, per step unit otherwise.
    pub fn param_label(name: &str) -> &str {
        match name {
            "w0_m" => "initial deflection w₀ (m)",
            "v0_m_s" => "initial velocity v₀ (m/s)",
            "damping_ratio" => "damping ratio ζ",
            "natural_freq_hz" => "natural frequency fₙ (Hz)",
            "offset_m" => "offset (m)",
            "gain_m_s2_per_unit" => "gain k (m·s⁻² per unit)",
            "damping_coeff_per_s" => "damping c (s⁻¹)",
            "omega_sq_rad2_s2" => "stiffness ωn² (s⁻²)",
            "stiffness_scale" => "stiffness scale (× Table 5.1's E)",
            "joint_damping_n_m_s_rad" => "joint damping (N·m·s/rad)",
            "gain_n_per_unit" => "force per unit (N)",
            "rayleigh_mass_per_s" => "Rayleigh mass damping (s⁻¹)",
            "kelvin_voigt_pa_s" => "Kelvin–Voigt damping (Pa·s)",
            "gain_n_m_per_unit" => "moment per unit (N·m)",
            other => other,
        }
    }

    /// True for models driven by the experiment's input.
    pub fn needs_input(&self) -> bool {
        !matches!(self, ModelKind::FreeDecay)
    }

    fn scaled(props: &BeamProperties, scale: f64) -> Result<BeamProperties> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(SimError::InvalidArgument(
                "stiffness scale must be positive".into(),
            ));
        }
        let mut p = *props;
        p.youngs_modulus_pa *= scale;
        Ok(p)
    }

    /// The model's system from input to tip displacement (m) for parameters θ.
    pub fn system(&self, theta: &[f64], props: &BeamProperties) -> Result<StateSpace> {
        if theta.iter().any(|v| !v.is_finite()) {
            return Err(SimError::NonFinite("model parameters".into()));
        }
        if theta.len() != self.param_names().len() {
            return Err(SimError::Dimension(format!(
                "{} takes {} parameters, got {}",
                self.label(),
                self.param_names().len(),
                theta.len()
            )));
        }
        let gain_ss = |sys: StateSpace, input: usize, gain: f64| -> Result<StateSpace> {
            let b = sys.b().columns(input, 1) * gain;
            let d = sys.d().columns(input, 1) * gain;
            StateSpace::new(sys.a().clone(), b, sys.c().clone(), d)
        };
        match *self {
            ModelKind::FreeDecay => Err(SimError::InvalidArgument(
                "the free-decay model has no input".into(),
            )),
            ModelKind::SecondOrder => {
                if theta[1] < 0.0 || theta[2] <= 0.0 {
                    return Err(SimError::InvalidArgument(
                        "damping and stiffness must be positive".into(),
                    ));
                }
                TransferFunction::second_order(theta[0], theta[1], theta[2])?.to_ss()
            }
            ModelKind::NLink { links } => {
                if theta[1] < 0.0 {
                    return Err(SimError::InvalidArgument("damping must be ≥ 0".into()));
                }
                let p = NLinkPendulum::from_beam(
                    &Self::scaled(props, theta[0])?,
                    links,
                    theta[1],
                    9.81,
                )?;
                gain_ss(p.linear_ss()?, 0, theta[2])
            }
            ModelKind::AsmPolynomial { modes } | ModelKind::AsmEigen { modes } => {
                if theta[1] < 0.0 {
                    return Err(SimError::InvalidArgument("damping must be ≥ 0".into()));
                }
                let family = if matches!(self, ModelKind::AsmPolynomial { .. }) {
                    ModeFamily::Polynomial
                } else {
                    ModeFamily::Eigenfunction
                };
                let m = AssumedModes {
                    props: Self::scaled(props, theta[0])?,
                    family,
                    modes,
                    damping: AsmDamping::Rayleigh {
                        alpha_mass_per_s: theta[1],
                        alpha_stiffness_s: 0.0,
                    },
                    gravity_m_s2: 9.81,
                };
                gain_ss(m.linear_ss()?, 0, theta[2])
            }
            ModelKind::KelvinVoigt { terms } => {
                if theta[1] < 0.0 {
                    return Err(SimError::InvalidArgument("damping must be ≥ 0".into()));
                }
                let kv = KelvinVoigtBeam {
                    props: Self::scaled(props, theta[0])?,
                    damping_pa_s: theta[1],
                };
                gain_ss(kv.truncated_ss(terms)?, 0, theta[2])
            }
        }
    }

    /// (natural frequency Hz, damping ratio) of the slowest oscillatory mode for θ.
    pub fn mode_summary(&self, theta: &[f64], props: &BeamProperties) -> Option<(f64, f64)> {
        if let ModelKind::FreeDecay = self {
            return Some((theta[3], theta[2]));
        }
        let poles = self.system(theta, props).ok()?.poles().ok()?;
        poles
            .iter()
            .filter(|p| p.im > 0.0)
            .min_by(|a, b| a.norm().total_cmp(&b.norm()))
            .map(|p| (p.norm() / std::f64::consts::TAU, -p.re / p.norm()))
    }

    /// A start point from the initial estimate (mode frequency, damping ratio, DC gain).
    pub fn start(
        &self,
        est: &super::initial::InitialEstimate,
        props: &BeamProperties,
    ) -> Result<Vec<f64>> {
        let wn = std::f64::consts::TAU * est.natural_freq_hz;
        match *self {
            ModelKind::FreeDecay => Ok(vec![
                est.w0_m,
                0.0,
                est.damping_ratio,
                est.natural_freq_hz,
                est.offset_m,
            ]),
            ModelKind::SecondOrder => Ok(vec![
                est.dc_gain_m_per_unit * wn * wn,
                2.0 * est.damping_ratio * wn,
                wn * wn,
            ]),
            _ => {
                // Scale the stiffness so the model's first mode sits at the estimate, then
                // damping and gain to match ζ and the DC gain.
                let unit = [1.0, 0.0, 1.0];
                let (f1, _) = self.mode_summary(&unit, props).ok_or_else(|| {
                    SimError::Numerical("the model has no oscillatory mode".into())
                })?;
                let scale = (est.natural_freq_hz / f1).powi(2);
                let damping = match *self {
                    ModelKind::NLink { .. } => {
                        // ζ grows in proportion to B at light damping: scale from a probe.
                        let probe = 1e-5;
                        let (_, z) = self
                            .mode_summary(&[scale, probe, 1.0], props)
                            .ok_or_else(|| SimError::Numerical("no mode".into()))?;
                        if z > 0.0 {
                            probe * est.damping_ratio / z
                        } else {
                            probe
                        }
                    }
                    ModelKind::KelvinVoigt { .. } => {
                        let probe = 1e3;
                        let (_, z) = self
                            .mode_summary(&[scale, probe, 1.0], props)
                            .ok_or_else(|| SimError::Numerical("no mode".into()))?;
                        if z > 0.0 {
                            probe * est.damping_ratio / z
                        } else {
                            probe
                        }
                    }
                    _ => 2.0 * est.damping_ratio * wn,
                };
                let g0 = self.system(&[scale, damping, 1.0], props)?.dc_gain()?[(0, 0)];
                if !(g0.is_finite() && g0 != 0.0) {
                    return Err(SimError::Numerical("the model has no static gain".into()));
                }
                Ok(vec![scale, damping, est.dc_gain_m_per_unit / g0])
            }
        }
    }
}

/// The least-squares problem of eq 4.3 for one experiment: residuals W − Ŵ of one output
/// axis, driven by one input axis (or free decay).
#[derive(Debug, Clone)]
pub struct ExperimentFit<'a> {
    /// The model.
    pub model: ModelKind,
    /// The string's properties (physical models).
    pub props: BeamProperties,
    /// Sample times, s (uniform).
    pub t_s: &'a [f64],
    /// Measured displacement, m.
    pub w_m: &'a [f64],
    /// The input (empty for free decay).
    pub u: &'a [f64],
    dt_s: f64,
    x: Vec<f64>,
    xn: Vec<f64>,
    /// Assumed-modes matrices built once: a fit only scales them.
    asm: Option<crate::physics::asm::AsmParts>,
}

impl<'a> ExperimentFit<'a> {
    /// Sets up the problem; `output_x`/`input_x` choose the axes.
    pub fn new(
        model: ModelKind,
        props: BeamProperties,
        exp: &'a Experiment,
        output_x: bool,
        input_x: bool,
    ) -> Result<Self> {
        exp.validate()?;
        let w = if output_x {
            exp.x_m.as_deref()
        } else {
            exp.y_m.as_deref()
        }
        .ok_or_else(|| {
            SimError::InvalidArgument(format!(
                "experiment '{}' has no {} displacement",
                exp.name,
                if output_x { "X" } else { "Y" }
            ))
        })?;
        let u: &[f64] = if model.needs_input() {
            let inp = if input_x { &exp.input_x } else { &exp.input_y };
            &inp.as_ref()
                .ok_or_else(|| {
                    SimError::InvalidArgument(format!(
                        "experiment '{}' has no {} input; model {} needs one (free-decay does not)",
                        exp.name,
                        if input_x { "X" } else { "Y" },
                        model.label()
                    ))
                })?
                .1
        } else {
            &[]
        };
        let dt = exp.uniform_dt_s().ok_or_else(|| {
            SimError::InvalidArgument(format!(
                "experiment '{}' is not uniformly sampled; resample it first",
                exp.name
            ))
        })?;
        let asm = match model {
            ModelKind::AsmPolynomial { modes } | ModelKind::AsmEigen { modes } => Some(
                AssumedModes {
                    props,
                    family: if matches!(model, ModelKind::AsmPolynomial { .. }) {
                        ModeFamily::Polynomial
                    } else {
                        ModeFamily::Eigenfunction
                    },
                    modes,
                    damping: AsmDamping::Rayleigh {
                        alpha_mass_per_s: 0.0,
                        alpha_stiffness_s: 0.0,
                    },
                    gravity_m_s2: 9.81,
                }
                .parts()?,
            ),
            _ => None,
        };
        Ok(Self {
            model,
            props,
            t_s: &exp.t_s,
            w_m: w,
            u,
            dt_s: dt,
            x: Vec::new(),
            xn: Vec::new(),
            asm,
        })
    }

    /// The model's response Ŵ for θ into `out`.
    pub fn simulate(&mut self, theta: &[f64], out: &mut [f64]) -> Result<()> {
        if theta.len() != self.model.param_names().len() || out.len() != self.w_m.len() {
            return Err(SimError::Dimension(format!(
                "{} takes {} parameters and {} outputs",
                self.model.label(),
                self.model.param_names().len(),
                self.w_m.len()
            )));
        }
        if let ModelKind::FreeDecay = self.model {
            let (w0, v0, z, fnat, off) = (theta[0], theta[1], theta[2], theta[3], theta[4]);
            if !(0.0..1.0).contains(&z) || fnat <= 0.0 {
                return Err(SimError::InvalidArgument("0 ≤ ζ < 1 and fₙ > 0".into()));
            }
            let wn = std::f64::consts::TAU * fnat;
            let wd = wn * (1.0 - z * z).sqrt();
            let b = (v0 + z * wn * w0) / wd;
            // Uniform samples: the decay and the rotation advance by fixed factors per step,
            // re-anchored on the exact values every 64 samples so round-off cannot build up.
            let (step_e, (step_s, step_c)) =
                ((-z * wn * self.dt_s).exp(), (wd * self.dt_s).sin_cos());
            let (mut e, mut s, mut c) = (1.0f64, 0.0f64, 1.0f64);
            let t0 = self.t_s[0];
            for (k, (o, t)) in out.iter_mut().zip(self.t_s).enumerate() {
                if k % 64 == 0 {
                    let tt = t - t0;
                    e = (-z * wn * tt).exp();
                    (s, c) = (wd * tt).sin_cos();
                }
                *o = e * (w0 * c + b * s) + off;
                e *= step_e;
                (s, c) = (s * step_c + c * step_s, c * step_c - s * step_s);
            }
            return Ok(());
        }
        let sys = match &self.asm {
            Some(p) => {
                if !(theta[0].is_finite() && theta[0] > 0.0 && theta[1] >= 0.0) {
                    return Err(SimError::InvalidArgument(
                        "stiffness scale must be positive and damping ≥ 0".into(),
                    ));
                }
                let k = &p.elastic_stiffness * theta[0] + &p.geometric_stiffness;
                let damping = &p.mass * theta[1];
                crate::physics::mechanical_ss(
                    &p.mass,
                    &damping,
                    &k,
                    &[&p.q_force * theta[2]],
                    &p.c_tip,
                )?
            }
            None => self.model.system(theta, &self.props)?,
        };
        let d = sys.c2d_zoh(self.dt_s)?;
        let n = d.nstates();
        let (a, b, c, dd) = (d.a(), d.b(), d.c(), d.d()[(0, 0)]);
        self.x.clear();
        self.x.resize(n, 0.0);
        self.xn.clear();
        self.xn.resize(n, 0.0);
        // Column-major flat views for the tight loop (n is small).
        let (a, b, c) = (a.as_slice(), b.as_slice(), c.as_slice());
        for (o, &u) in out.iter_mut().zip(self.u) {
            let y = dd * u + c.iter().zip(&self.x).map(|(c, x)| c * x).sum::<f64>();
            *o = y;
            for i in 0..n {
                let mut acc = b[i] * u;
                for j in 0..n {
                    acc += a[j * n + i] * self.x[j];
                }
                self.xn[i] = acc;
            }
            std::mem::swap(&mut self.x, &mut self.xn);
        }
        if out.iter().any(|v| !v.is_finite()) {
            return Err(SimError::Numerical(
                "the model's response overflowed".into(),
            ));
        }
        Ok(())
    }
}

impl Residuals for ExperimentFit<'_> {
    fn len(&self) -> usize {
        self.w_m.len()
    }
    fn residuals(&mut self, theta: &[f64], out: &mut [f64]) -> Result<()> {
        self.simulate(theta, out)?;
        for (o, w) in out.iter_mut().zip(self.w_m) {
            *o = w - *o;
        }
        Ok(())
    }
}

#[cfg(test)]
mod label_tests {
    use super::ModelKind;

    #[test]
    fn every_parameter_has_a_label_with_its_unit_or_symbol() {
        for m in [
            ModelKind::FreeDecay,
            ModelKind::SecondOrder,
            ModelKind::NLink { links: 3 },
            ModelKind::AsmPolynomial { modes: 2 },
            ModelKind::AsmEigen { modes: 2 },
            ModelKind::KelvinVoigt { terms: 2 },
        ] {
            for n in m.param_names() {
                let l = ModelKind::param_label(n);
                assert_ne!(l, n, "{m:?}: {n} has no label");
                assert!(l.contains('(') || l.contains('ζ'), "{l}");
            }
        }
        assert_eq!(ModelKind::param_label("unknown_x"), "unknown_x");
    }
}
