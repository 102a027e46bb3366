//! Fitting models to experiments and reporting what the thesis reports (Tables 5.2–5.4):
//! per-experiment parameters, their mean and standard deviation, the error e = ‖W − Ŵ‖₂
//! (eq 5.4), and more: fit % (NRMSE), residuals, 95% intervals, and a recommended model.

use super::data::{Experiment, SampleGrid};
use super::initial::{estimate, InitialEstimate};
use super::models::{ExperimentFit, ModelKind};
use crate::error::{Result, SimError};
use crate::lti::tf::TransferFunction;
use crate::numerics::optimise::{
    confidence, covariance, jacobian, LevenbergMarquardt, NelderMead, Observer, ParamEstimate,
    Residuals, Silent,
};
use crate::physics::beam::BeamProperties;
use serde::{Deserialize, Serialize};

/// The estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Nelder–Mead with the thesis's coefficients (eq 2.7).
    NelderMead,
    /// Levenberg–Marquardt.
    LevenbergMarquardt,
}

impl Method {
    /// Parses `nm`/`nelder-mead` or `lm`/`levenberg-marquardt`.
    pub fn parse(text: &str) -> Result<Self> {
        match text.trim().to_ascii_lowercase().as_str() {
            "nm" | "nelder-mead" => Ok(Method::NelderMead),
            "lm" | "levenberg-marquardt" => Ok(Method::LevenbergMarquardt),
            other => Err(SimError::InvalidArgument(format!(
                "unknown method '{other}' (nm or lm)"
            ))),
        }
    }
}

/// What to fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitOptions {
    /// The estimator.
    pub method: Method,
    /// Fit the X displacement (else Y).
    pub output_x: bool,
    /// Driven by the X input (else Y).
    pub input_x: bool,
    /// The string (physical models).
    pub props: BeamProperties,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            method: Method::LevenbergMarquardt,
            output_x: true,
            input_x: true,
            props: BeamProperties::thesis_table_5_1(),
        }
    }
}

/// One model fitted to one experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// The model (written as its label).
    pub model: ModelKind,
    /// The experiment's name.
    pub experiment: String,
    /// The estimator used.
    pub method: Method,
    /// Parameters with standard errors and 95% intervals.
    pub params: Vec<ParamEstimate>,
    /// Natural frequency of the slowest mode, Hz.
    pub natural_freq_hz: Option<f64>,
    /// Its damping ratio.
    pub damping_ratio: Option<f64>,
    /// Its eigenvalue −ζωₙ + jωₙ√(1 − ζ²) (as Tables 5.2–5.4 list), 1/s.
    pub eigenvalue: Option<(f64, f64)>,
    /// e = ‖W − Ŵ‖₂ (eq 5.4), m.
    pub error_norm_m: f64,
    /// Fit % = 100·(1 − ‖W − Ŵ‖/‖W − mean W‖) (NRMSE, as MATLAB's `compare`).
    pub fit_percent: f64,
    /// Akaike's criterion N·ln(SSR/N) + 2p, for comparing models on the same data.
    pub aic: f64,
    /// W − Ŵ per sample, m.
    pub residuals: Vec<f64>,
    /// Ŵ per sample, m.
    pub fitted: Vec<f64>,
    /// The initial estimate it started from.
    pub initial: InitialEstimate,
    /// Iterations of the estimator.
    pub iterations: usize,
    /// Model evaluations.
    pub evaluations: usize,
    /// True when the estimator met its tolerances.
    pub converged: bool,
    /// The sample grid the fit used (the experiment's).
    pub grid: SampleGrid,
    /// The parameters' covariance s²(JᵀJ)⁻¹, row-major in the order and units of `params`
    /// (`None` where the Jacobian is singular; absent in reports written before it).
    #[serde(default)]
    pub covariance: Option<Vec<f64>>,
}

impl FitReport {
    /// The value of the parameter called `name`.
    pub fn param(&self, name: &str) -> Option<f64> {
        self.params.iter().find(|p| p.name == name).map(|p| p.value)
    }
}

/// Fits `model` to one experiment.
pub fn fit_experiment(exp: &Experiment, model: ModelKind, opts: &FitOptions) -> Result<FitReport> {
    fit_observed(exp, model, opts, &mut Silent)
}

/// As [`fit_experiment`], with an observer that sees every iteration (and may stop it).
pub fn fit_observed(
    exp: &Experiment,
    model: ModelKind,
    opts: &FitOptions,
    observer: &mut impl Observer,
) -> Result<FitReport> {
    let initial = estimate(exp, opts.output_x, opts.input_x)?;
    let grid = exp.grid().ok_or_else(|| {
        SimError::InvalidArgument(format!("'{}' is not uniformly sampled", exp.name))
    })?;
    let mut problem = ExperimentFit::new(model, opts.props, exp, opts.output_x, opts.input_x)?;
    let theta0 = model.start(&initial, &opts.props)?;
    let data_ss: f64 = problem.w_m.iter().map(|w| w * w).sum();
    let (theta, ssr, iterations, mut evaluations, converged) = match opts.method {
        Method::NelderMead => {
            let m = NelderMead::default().minimize(&mut problem, &theta0, data_ss, observer)?;
            (m.theta, m.ssr, m.iterations, m.evaluations, m.converged)
        }
        Method::LevenbergMarquardt => {
            let f = LevenbergMarquardt::default().fit(&mut problem, &theta0, observer)?;
            let m = f.minimum;
            (m.theta, m.ssr, m.iterations, m.evaluations, m.converged)
        }
    };
    let n = problem.len();
    let mut residuals = vec![0.0; n];
    problem.residuals(&theta, &mut residuals)?;
    let jac = jacobian(&mut problem, &theta, &residuals, &mut evaluations)?;
    let names = model.param_names();
    let params = confidence(&names, &theta, &jac, ssr);
    let covariance = covariance(&jac, ssr);
    let fitted: Vec<f64> = problem
        .w_m
        .iter()
        .zip(&residuals)
        .map(|(w, r)| w - r)
        .collect();
    let mean = problem.w_m.iter().sum::<f64>() / n as f64;
    let spread = problem
        .w_m
        .iter()
        .map(|w| (w - mean).powi(2))
        .sum::<f64>()
        .sqrt();
    let err = ssr.sqrt();
    let summary = model.mode_summary(&theta, &opts.props);
    Ok(FitReport {
        model,
        experiment: exp.name.clone(),
        method: opts.method,
        params,
        natural_freq_hz: summary.map(|s| s.0),
        damping_ratio: summary.map(|s| s.1),
        eigenvalue: summary.map(|(f, z)| {
            let wn = std::f64::consts::TAU * f;
            (-z * wn, wn * (1.0 - z * z).max(0.0).sqrt())
        }),
        error_norm_m: err,
        fit_percent: if spread > 0.0 {
            100.0 * (1.0 - err / spread)
        } else {
            0.0
        },
        aic: n as f64 * (ssr.max(f64::MIN_POSITIVE) / n as f64).ln() + 2.0 * theta.len() as f64,
        residuals,
        fitted,
        initial,
        iterations,
        evaluations,
        converged,
        grid,
        covariance,
    })
}

/// Mean and sample standard deviation.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// One model across several experiments (a row of Tables 5.2–5.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSummary {
    /// The model (written as its label).
    pub model: ModelKind,
    /// Parameter names.
    pub names: Vec<String>,
    /// Mean of each parameter over the experiments.
    pub mean: Vec<f64>,
    /// Its standard deviation σ.
    pub std: Vec<f64>,
    /// Mean natural frequency, Hz, and its σ.
    pub natural_freq_hz: Option<(f64, f64)>,
    /// Mean damping ratio and its σ.
    pub damping_ratio: Option<(f64, f64)>,
    /// Mean e (eq 5.4), m.
    pub mean_error_m: f64,
    /// Mean fit %.
    pub mean_fit_percent: f64,
    /// Total AIC over the experiments.
    pub aic: f64,
    /// The per-experiment fits.
    pub fits: Vec<FitReport>,
}

/// The comparison of models on the same experiments, with a recommendation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// One row per model.
    pub rows: Vec<ModelSummary>,
    /// The recommended model (written as its label).
    pub recommended: ModelKind,
    /// Why.
    pub reason: String,
}

/// Fits each model to each experiment and summarises.
pub fn fit_models(
    exps: &[Experiment],
    models: &[ModelKind],
    opts: &FitOptions,
) -> Result<Comparison> {
    fit_models_reporting(exps, models, opts, &mut |_, _, _| {})
}

/// As [`fit_models`], calling `done(fits_done, fits_total, &report)` after every fit (the
/// comparison's progress).
pub fn fit_models_reporting(
    exps: &[Experiment],
    models: &[ModelKind],
    opts: &FitOptions,
    done: &mut dyn FnMut(usize, usize, &FitReport),
) -> Result<Comparison> {
    let total = exps.len() * models.len();
    let mut count = 0;
    if exps.is_empty() || models.is_empty() {
        return Err(SimError::InvalidArgument(
            "give at least one experiment and one model".into(),
        ));
    }
    let mut rows = Vec::new();
    for &model in models {
        let fits: Vec<FitReport> = exps
            .iter()
            .map(|e| {
                let r = fit_experiment(e, model, opts)?;
                count += 1;
                done(count, total, &r);
                Ok(r)
            })
            .collect::<Result<_>>()?;
        rows.push(model_summary(model, fits));
    }
    rank(rows)
}

/// One model's row of a comparison: its fits to every experiment, the mean and spread of
/// each parameter, fₙ, ζ, the error and fit, and the total AIC.
pub fn model_summary(model: ModelKind, fits: Vec<FitReport>) -> ModelSummary {
    let names = model.param_names();
    let (mean, std): (Vec<f64>, Vec<f64>) = (0..names.len())
        .map(|k| {
            mean_std(
                &fits
                    .iter()
                    .filter_map(|f| f.params.get(k).map(|p| p.value))
                    .collect::<Vec<_>>(),
            )
        })
        .unzip();
    let opt_stats = |get: &dyn Fn(&FitReport) -> Option<f64>| {
        let v: Option<Vec<f64>> = fits.iter().map(get).collect();
        v.map(|v| mean_std(&v))
    };
    ModelSummary {
        model,
        names: names.iter().map(|s| s.to_string()).collect(),
        mean,
        std,
        natural_freq_hz: opt_stats(&|f| f.natural_freq_hz),
        damping_ratio: opt_stats(&|f| f.damping_ratio),
        mean_error_m: mean_std(&fits.iter().map(|f| f.error_norm_m).collect::<Vec<_>>()).0,
        mean_fit_percent: mean_std(&fits.iter().map(|f| f.fit_percent).collect::<Vec<_>>()).0,
        aic: fits.iter().map(|f| f.aic).sum(),
        fits,
    }
}

/// Ranks model rows by total AIC and recommends the lowest, saying why.
pub fn rank(rows: Vec<ModelSummary>) -> Result<Comparison> {
    let best = rows
        .iter()
        .min_by(|a, b| a.aic.total_cmp(&b.aic))
        .ok_or_else(|| SimError::Numerical("no model fitted".into()))?;
    let reason = if rows.len() == 1 {
        "the only model fitted".to_string()
    } else {
        let runner = rows
            .iter()
            .filter(|r| r.model != best.model)
            .min_by(|a, b| a.aic.total_cmp(&b.aic));
        match runner {
            Some(r) => format!(
                "lowest total AIC ({:.1} against {:.1} for {}): mean e = {:.3e} m and fit {:.2}% \
                 with {} parameters; AIC charges each extra parameter, so a model that fits no \
                 better with more parameters is not preferred",
                best.aic,
                r.aic,
                r.model,
                best.mean_error_m,
                best.mean_fit_percent,
                best.names.len()
            ),
            None => "lowest total AIC".to_string(),
        }
    };
    Ok(Comparison {
        recommended: best.model,
        reason,
        rows,
    })
}

/// The four cross-coupling transfer functions (section 4.2) from an X-step and a Y-step
/// experiment, each a second-order fit: (G_XX, G_XY, G_YX, G_YY), G_XY from input Y to
/// output X (the convention of eq 2.10).
pub fn identify_cross_coupling(
    x_step: &Experiment,
    y_step: &Experiment,
    method: Method,
) -> Result<[FitReport; 4]> {
    identify_cross_coupling_observed(
        x_step,
        y_step,
        ModelKind::SecondOrder,
        method,
        &mut |_, _| {},
    )
}

/// The channels of [`identify_cross_coupling`], in its order: (name, from the X experiment,
/// output on X).
pub const CROSS_CHANNELS: [(&str, bool, bool); 4] = [
    ("G_XX", true, true),
    ("G_XY", false, true),
    ("G_YX", true, false),
    ("G_YY", false, false),
];

/// Checks that two experiments can make the 2×2 plant of section 4.2: the first drives X
/// only, the second Y only, both record both axes, and both are sampled on one grid (the
/// four fits are then comparable; a Y experiment recorded at another rate is a different
/// experiment, not a channel of the same plant). The error names the experiment and why.
pub fn check_cross_pair(x_step: &Experiment, y_step: &Experiment) -> Result<()> {
    let bad = |m: String| Err(SimError::InvalidArgument(m));
    for (e, axis, other, this_input, other_input) in [
        (x_step, "X", "Y", &x_step.input_x, &x_step.input_y),
        (y_step, "Y", "X", &y_step.input_y, &y_step.input_x),
    ] {
        e.validate()?;
        if this_input.is_none() {
            return bad(if other_input.is_some() {
                format!(
                    "the {axis} experiment “{}” drives {other}, not {axis}: load it as the {other} experiment",
                    e.name
                )
            } else {
                format!(
                    "the {axis} experiment “{}” has no input column on {axis} (i_{}_a or u_{})",
                    e.name,
                    axis.to_ascii_lowercase(),
                    axis.to_ascii_lowercase()
                )
            });
        }
        if other_input
            .as_ref()
            .is_some_and(|(_, u)| u.iter().any(|v| *v != 0.0))
        {
            return bad(format!(
                "the {axis} experiment “{}” drives both axes; each experiment of a 2×2 fit drives one",
                e.name
            ));
        }
        if e.x_m.is_none() || e.y_m.is_none() {
            return bad(format!(
                "the {axis} experiment “{}” records only one axis; the cross channel G_{other}{axis} needs both x and y",
                e.name
            ));
        }
    }
    let dt = |e: &Experiment| {
        e.uniform_dt_s().ok_or_else(|| {
            SimError::InvalidArgument(format!("“{}” is not uniformly sampled", e.name))
        })
    };
    let (dx, dy) = (dt(x_step)?, dt(y_step)?);
    if (dx - dy).abs() > 1e-6 * dx.max(dy) {
        return bad(format!(
            "the X experiment “{}” is sampled every {dx} s and the Y experiment “{}” every {dy} s: record both at one rate",
            x_step.name, y_step.name
        ));
    }
    Ok(())
}

/// As [`identify_cross_coupling`], for any input-driven model, after [`check_cross_pair`],
/// calling `done(k, fit)` after the k-th of the four fits (progress for a page).
pub fn identify_cross_coupling_observed(
    x_step: &Experiment,
    y_step: &Experiment,
    model: ModelKind,
    method: Method,
    done: &mut dyn FnMut(usize, &FitReport),
) -> Result<[FitReport; 4]> {
    check_cross_pair(x_step, y_step)?;
    if model == ModelKind::FreeDecay {
        return Err(SimError::InvalidArgument(
            "a free decay has no input, so it cannot tell one channel from another: pick an input-driven model".into(),
        ));
    }
    let mut fits = Vec::with_capacity(4);
    for (k, (name, from_x, output_x)) in CROSS_CHANNELS.iter().enumerate() {
        let e = if *from_x { x_step } else { y_step };
        let opts = FitOptions {
            method,
            output_x: *output_x,
            input_x: *from_x,
            ..FitOptions::default()
        };
        let f = fit_experiment(e, model, &opts)
            .map_err(|err| SimError::InvalidArgument(format!("{name} from “{}”: {err}", e.name)))?;
        done(k + 1, &f);
        fits.push(f);
    }
    fits.try_into()
        .map_err(|_| SimError::InvalidArgument("four fits expected".into()))
}

/// A second-order fit as a transfer function (input units → m).
pub fn second_order_tf(report: &FitReport) -> Result<TransferFunction> {
    let p = |k: usize| report.params.get(k).map(|p| p.value);
    match (report.model, p(0), p(1), p(2)) {
        (ModelKind::SecondOrder, Some(k), Some(c), Some(w2)) => {
            TransferFunction::second_order(k, c, w2)
        }
        _ => Err(SimError::InvalidArgument("not a second-order fit".into())),
    }
}

/// The force-versus-current law from static equilibria (section 5.1.6): at each held current
/// the tip settles at w, where the string's spring carries the force, F = 3EI·w/L³ (eq 3.31);
/// F = slope·i + offset is fitted by least squares and judged by the normalised error of
/// eq 5.11, e = ‖F − F̂‖₂/‖F̂‖₂.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForceLawFit {
    /// Currents, A.
    pub current_a: Vec<f64>,
    /// Forces from the equilibria, N.
    pub force_n: Vec<f64>,
    /// Fitted slope, N/A.
    pub slope_n_per_a: f64,
    /// Fitted offset, N.
    pub offset_n: f64,
    /// Normalised error (eq 5.11).
    pub normalised_error: f64,
}

/// Fits the force law to the static deflections of step experiments (the mean over the last
/// fifth of each hold).
pub fn fit_force_law(
    exps: &[Experiment],
    axis_x: bool,
    props: &BeamProperties,
) -> Result<ForceLawFit> {
    props.validate()?;
    let k = props.static_tip_stiffness_n_m();
    let mut current = Vec::new();
    let mut force = Vec::new();
    for e in exps {
        e.validate()?;
        let (w, inp) = if axis_x {
            (&e.x_m, &e.input_x)
        } else {
            (&e.y_m, &e.input_y)
        };
        let (Some(w), Some((_, u))) = (w, inp) else {
            return Err(SimError::InvalidArgument(format!(
                "'{}' lacks the displacement or the input of that axis",
                e.name
            )));
        };
        let held = u
            .iter()
            .copied()
            .fold(0.0f64, |a, v| if v.abs() > a.abs() { v } else { a });
        let idx: Vec<usize> = (0..u.len()).filter(|&i| u[i] == held).collect();
        if idx.len() < 5 || held == 0.0 {
            return Err(SimError::InvalidArgument(format!(
                "'{}' holds no current",
                e.name
            )));
        }
        let tail = &idx[idx.len() * 4 / 5..];
        let w_ss = tail.iter().map(|&i| w[i]).sum::<f64>() / tail.len() as f64;
        current.push(held);
        force.push(k * w_ss);
    }
    if current.len() < 2 {
        return Err(SimError::InvalidArgument(
            "a force law needs at least two current levels".into(),
        ));
    }
    let n = current.len() as f64;
    let (mi, mf) = (
        current.iter().sum::<f64>() / n,
        force.iter().sum::<f64>() / n,
    );
    let sxx: f64 = current.iter().map(|i| (i - mi).powi(2)).sum();
    if sxx == 0.0 {
        return Err(SimError::InvalidArgument("all currents are equal".into()));
    }
    let sxy: f64 = current
        .iter()
        .zip(&force)
        .map(|(i, f)| (i - mi) * (f - mf))
        .sum();
    let slope = sxy / sxx;
    let offset = mf - slope * mi;
    let fhat: Vec<f64> = current.iter().map(|i| slope * i + offset).collect();
    let num = force
        .iter()
        .zip(&fhat)
        .map(|(f, h)| (f - h).powi(2))
        .sum::<f64>()
        .sqrt();
    let den = fhat.iter().map(|h| h * h).sum::<f64>().sqrt();
    Ok(ForceLawFit {
        current_a: current,
        force_n: force,
        slope_n_per_a: slope,
        offset_n: offset,
        normalised_error: if den > 0.0 { num / den } else { f64::INFINITY },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::data::InputKind;
    use crate::jig::virtual_jig::{Excitation, Jig};
    use crate::physics::sensor::PositionSensor;

    fn ideal_sensor() -> PositionSensor {
        PositionSensor {
            bits: 24,
            aperture_diameter_m: 1.0,
            ..PositionSensor::default()
        }
    }

    fn truth() -> TransferFunction {
        // G_XX of eq 5.5 in m per A.
        TransferFunction::second_order(3.197, 0.4902, 171.2).unwrap()
    }

    fn step(jig: &Jig) -> Experiment {
        jig.run(
            "X step",
            true,
            Excitation::Step {
                level_a: 0.2,
                hold_s: 30.0,
            },
            60.0,
        )
        .unwrap()
    }

    #[test]
    fn noise_free_fits_recover_the_parameters() {
        let jig = Jig::siso(&truth(), ideal_sensor(), 1).unwrap();
        let e = step(&jig);
        for method in [Method::LevenbergMarquardt, Method::NelderMead] {
            let r = fit_experiment(
                &e,
                ModelKind::SecondOrder,
                &FitOptions {
                    method,
                    ..FitOptions::default()
                },
            )
            .unwrap();
            for (got, want) in r.params.iter().zip([3.197, 0.4902, 171.2]) {
                assert!(
                    (got.value - want).abs() <= 1e-3 * want,
                    "{method:?}: {} = {} vs {want}",
                    got.name,
                    got.value
                );
            }
            assert!(r.fit_percent > 99.9, "{}", r.fit_percent);
        }
        // The free decay after the release alone.
        let start = e.t_s.iter().position(|t| *t >= 30.0).unwrap();
        let decay = Experiment {
            name: "decay".into(),
            t_s: e.t_s[start..].to_vec(),
            x_m: Some(e.x_m.as_ref().unwrap()[start..].to_vec()),
            y_m: None,
            input_x: None,
            input_y: None,
        };
        let r = fit_experiment(&decay, ModelKind::FreeDecay, &FitOptions::default()).unwrap();
        let wn = 171.2f64.sqrt();
        let (fnat, zeta) = (wn / std::f64::consts::TAU, 0.4902 / (2.0 * wn));
        assert!((r.natural_freq_hz.unwrap() - fnat).abs() <= 1e-3 * fnat);
        assert!((r.damping_ratio.unwrap() - zeta).abs() <= 1e-3 * zeta);
    }

    #[test]
    fn noise_free_fits_recover_every_physical_model() {
        // Truth from each model itself; the fit starts from the data's own estimate.
        let props = BeamProperties::thesis_table_5_1();
        let cases = [
            (ModelKind::NLink { links: 2 }, [0.1, 2e-5, 0.05]),
            (ModelKind::AsmPolynomial { modes: 2 }, [0.1, 0.6, 0.05]),
            (ModelKind::AsmEigen { modes: 2 }, [0.1, 0.6, 0.05]),
            (ModelKind::KelvinVoigt { terms: 2 }, [0.1, 2e8, 0.002]),
        ];
        for (model, truth) in cases {
            let sys = model.system(&truth, &props).unwrap();
            let jig = Jig::siso_ss(&sys, ideal_sensor(), 1).unwrap();
            let e = jig
                .run(
                    "step",
                    true,
                    Excitation::Step {
                        level_a: 0.2,
                        hold_s: 20.0,
                    },
                    40.0,
                )
                .unwrap();
            let r = fit_experiment(&e, model, &FitOptions::default()).unwrap();
            for (p, want) in r.params.iter().zip(truth) {
                assert!(
                    (p.value - want).abs() <= 1e-3 * want.abs(),
                    "{}: {} = {} vs {want}",
                    model.label(),
                    p.name,
                    p.value
                );
            }
        }
    }

    #[test]
    fn intervals_cover_the_truth_in_most_seeded_trials() {
        // Sensor-like noise (50 µm) and the real 10-bit quantisation over the 40 mm aperture.
        let mut covered = [0usize; 3];
        let trials = 100;
        for seed in 0..trials {
            let sensor = PositionSensor {
                noise_std_m: 5e-5,
                ..PositionSensor::default()
            };
            let jig = Jig::siso(&truth(), sensor, 1000 + seed).unwrap();
            let r = fit_experiment(&step(&jig), ModelKind::SecondOrder, &FitOptions::default())
                .unwrap();
            for (k, want) in [3.197, 0.4902, 171.2].into_iter().enumerate() {
                let (lo, hi) = r.params[k].ci95.unwrap();
                if lo <= want && want <= hi {
                    covered[k] += 1;
                }
            }
        }
        for (k, c) in covered.iter().enumerate() {
            assert!(
                *c >= 90,
                "parameter {k}: the interval covered the truth {c} of {trials} times"
            );
        }
    }

    #[test]
    fn every_beam_model_fits_the_printed_plant_and_a_model_is_recommended() {
        let jig = Jig::from_model(&crate::jig::JigModel::thesis(), 5e-5, 3).unwrap();
        let exps = vec![step(&jig)];
        let models = [
            ModelKind::SecondOrder,
            ModelKind::NLink { links: 2 },
            ModelKind::AsmPolynomial { modes: 2 },
            ModelKind::AsmEigen { modes: 2 },
            ModelKind::KelvinVoigt { terms: 2 },
        ];
        let mut seen = Vec::new();
        let cmp = fit_models_reporting(&exps, &models, &FitOptions::default(), &mut |k, n, r| {
            seen.push((k, n, r.model))
        })
        .unwrap();
        // One report per fit, in order, each naming its model.
        assert_eq!(seen.len(), models.len());
        for (i, (k, n, name)) in seen.iter().enumerate() {
            assert_eq!((*k, *n), (i + 1, models.len()));
            assert_eq!(name, &models[i]);
        }
        assert_eq!(
            cmp,
            fit_models(&exps, &models, &FitOptions::default()).unwrap()
        );
        for row in &cmp.rows {
            let f = row.natural_freq_hz.unwrap().0;
            assert!((f - 2.0825).abs() < 0.02, "{}: {f} Hz", row.model);
            assert!(
                row.mean_fit_percent > 95.0,
                "{}: {}%",
                row.model,
                row.mean_fit_percent
            );
        }
        assert!(models.contains(&cmp.recommended) && cmp.reason.contains("AIC"));
    }

    #[test]
    fn a_cross_pair_that_is_not_one_is_refused_with_its_reason() {
        let jig = Jig::from_model(&crate::jig::JigModel::thesis(), 2e-5, 5).unwrap();
        let ex = step(&jig);
        let ey = jig
            .run(
                "Y step",
                false,
                Excitation::Step {
                    level_a: 0.2,
                    hold_s: 3.0,
                },
                6.0,
            )
            .unwrap();
        check_cross_pair(&ex, &ey).unwrap();
        let msg = |r: Result<()>| r.unwrap_err().to_string();
        // Swapped: the X slot holds the Y experiment.
        let m = msg(check_cross_pair(&ey, &ex));
        assert!(m.contains("drives") && m.contains("Y step"), "{m}");
        // Another rate.
        let slow = ey.decimated(2);
        let m = msg(check_cross_pair(&ex, &slow));
        assert!(m.contains("sampled every") && m.contains("one rate"), "{m}");
        // One axis only.
        let mut one = ey.clone();
        one.x_m = None;
        let m = msg(check_cross_pair(&ex, &one));
        assert!(m.contains("only one axis") && m.contains("G_XY"), "{m}");
        // Both coils driven.
        let mut both = ex.clone();
        both.input_y = both.input_x.clone();
        let m = msg(check_cross_pair(&both, &ey));
        assert!(m.contains("both axes"), "{m}");
        // A free decay cannot tell channels apart; any driven model can.
        let m = identify_cross_coupling_observed(
            &ex,
            &ey,
            ModelKind::FreeDecay,
            Method::LevenbergMarquardt,
            &mut |_, _| {},
        )
        .unwrap_err()
        .to_string();
        assert!(m.contains("input-driven"), "{m}");
    }

    #[test]
    fn cross_coupling_and_force_law_from_the_virtual_jig() {
        let jig = Jig::from_model(&crate::jig::JigModel::thesis(), 2e-5, 5).unwrap();
        let ex = step(&jig);
        let ey = jig
            .run(
                "Y step",
                false,
                Excitation::Step {
                    level_a: 0.2,
                    hold_s: 30.0,
                },
                60.0,
            )
            .unwrap();
        let mut seen = Vec::new();
        let fits = identify_cross_coupling_observed(
            &ex,
            &ey,
            ModelKind::SecondOrder,
            Method::LevenbergMarquardt,
            &mut |k, f| seen.push((k, f.fit_percent)),
        )
        .unwrap();
        assert_eq!(seen.iter().map(|s| s.0).collect::<Vec<_>>(), [1, 2, 3, 4]);
        assert_eq!(
            fits,
            identify_cross_coupling(&ex, &ey, Method::LevenbergMarquardt).unwrap()
        );
        // As the plant: each fit is the channel it names, and the record lists all four.
        let model = crate::jig::JigModel::thesis()
            .with_cross_fit(
                &fits,
                (InputKind::CurrentA, InputKind::CurrentA),
                crate::jig::model::Estimator::StepLeastSquares,
            )
            .unwrap();
        use crate::jig::model::ChannelId;
        for (f, ch) in fits.iter().zip([
            ChannelId::Gxx,
            ChannelId::Gxy,
            ChannelId::Gyx,
            ChannelId::Gyy,
        ]) {
            assert_eq!(
                model.channels[ch.index()].stiffness_per_s2,
                f.params[2].value
            );
            assert_eq!(model.channels[ch.index()].gain, f.params[0].value * 1e3);
        }
        let crate::jig::model::Origin::Identified(id) = &model.provenance.origin else {
            panic!("{:?}", model.provenance)
        };
        assert_eq!(id.channels.len(), 4);
        assert_eq!(id.experiments.len(), 2);
        // ω² of eqs 5.5, 5.6, 5.7, 5.8 in the eq 2.10 convention.
        for (f, w2) in fits.iter().zip([171.2, 236.8, 382.4, 382.4]) {
            let got = f.params[2].value;
            assert!(
                (got - w2).abs() < 0.01 * w2,
                "{}: ω² {got} vs {w2}",
                f.experiment
            );
        }
        let levels = jig.levels(true, 0.4, 20.0, 25.0).unwrap();
        let law = fit_force_law(&levels, true, &BeamProperties::thesis_table_5_1()).unwrap();
        // Static equilibria of the printed G: w = G(0)·i, so F = k·G(0)·i, a line through 0.
        let k = BeamProperties::thesis_table_5_1().static_tip_stiffness_n_m();
        let want = k * 3.197 / 171.2;
        assert!((law.slope_n_per_a - want).abs() < 0.01 * want, "{law:?}");
        assert!(law.normalised_error < 0.01, "{law:?}");
    }

    #[test]
    fn the_first_principles_jig_is_identified_at_its_own_frequency() {
        // The 3-link string with its tip mass rings at about 6.5 Hz (not the measured 2.06 Hz:
        // see the reproduction report); identification must find what the data contain.
        let jig = Jig::from_model(&crate::jig::JigModel::first_principles(), 2e-5, 9).unwrap();
        let e = jig
            .run(
                "X step",
                true,
                Excitation::Step {
                    level_a: 0.5,
                    hold_s: 10.0,
                },
                20.0,
            )
            .unwrap();
        let r = fit_experiment(&e, ModelKind::NLink { links: 3 }, &FitOptions::default()).unwrap();
        let f = r.natural_freq_hz.unwrap();
        let truth = crate::physics::nlink::NLinkPendulum::from_beam(
            &BeamProperties::thesis_table_5_1(),
            3,
            1e-5,
            9.81,
        )
        .unwrap();
        let poles = crate::lti::Lti::poles(&truth.linear_ss().unwrap()).unwrap();
        let f_true = poles
            .iter()
            .filter(|p| p.im > 0.0)
            .map(|p| p.norm())
            .fold(f64::INFINITY, f64::min)
            / std::f64::consts::TAU;
        assert!((f - f_true).abs() < 0.01 * f_true, "{f} vs {f_true} Hz");
        assert!(
            (r.params[0].value - 1.0).abs() < 0.02,
            "stiffness scale {}",
            r.params[0].value
        );
    }

    #[test]
    fn bad_requests_are_errors() {
        let jig = Jig::siso(&truth(), ideal_sensor(), 1).unwrap();
        let e = step(&jig);
        let opts = FitOptions {
            input_x: false,
            ..FitOptions::default()
        };
        assert!(fit_experiment(&e, ModelKind::SecondOrder, &opts).is_err());
        assert!(ModelKind::parse("nlink-99").is_err());
        assert!(fit_models(&[], &[ModelKind::SecondOrder], &FitOptions::default()).is_err());
    }
}
