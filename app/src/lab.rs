//! What the panels and the worker share, with no DOM: the control loop's set-up (start point,
//! cost, tuner, the Table 5.6 comparison) and identification (models offered, fit options,
//! fits with progress, the model comparison). Panels draw and hold UI state; the worker runs
//! these; neither imports the other.

use sim_core::control::tune::{TuneSpec, Tuner};
use sim_core::control::CostKind;
use sim_core::identify::data::Experiment;
use sim_core::identify::fit::{
    fit_models_reporting, fit_observed, Comparison, FitOptions, FitReport, Method,
};
use sim_core::identify::models::ModelKind;
use sim_core::identify::sweep::EtfePoint;
use sim_core::jig::{DecouplerChoice, JigModel};
use sim_core::numerics::optimise::{Observer, Silent};
use std::f64::consts::TAU;

/// The benign, stabilising lead-lag the panel starts from.
pub const START: [f64; 4] = [20.0, 100.0, 40.0, 400.0];

/// The panel's tuner for a cost and decoupler (10 s horizon, 1 ms step, 0.03 N on X).
pub fn tuner(
    model: &JigModel,
    cost: CostKind,
    decoupler: DecouplerChoice,
) -> Result<Tuner, String> {
    Tuner::new(
        model.loop_template(decoupler).map_err(|e| e.to_string())?,
        TuneSpec {
            cost,
            bias_a: model.bias_current_a,
            max_current_a: model.driver_max_current_a,
            band_limit_hz: model.sensor.sample_rate_hz / 10.0,
            ..TuneSpec::default()
        },
    )
    .map_err(|e| e.to_string())
}

/// The five-cost comparison (Table 5.6) for a decoupler and start point.
pub fn compare(
    model: &JigModel,
    decoupler: DecouplerChoice,
    theta: &[f64; 4],
) -> Result<Vec<sim_core::control::tune::ComparisonRow>, String> {
    let tuner = tuner(model, CostKind::Iae, decoupler)?;
    sim_core::control::tune::table_5_6(&tuner.template, theta, tuner.spec)
        .map_err(|e| e.to_string())
}

/// Monte Carlo over the model's fit uncertainty with the lead-lag `coeffs` on both axes
/// (`sim_core::control::robust`, its default 200 draws, seed 1).
pub fn robustness(
    model: &JigModel,
    decoupler: DecouplerChoice,
    coeffs: &[f64; 4],
) -> Result<sim_core::control::robust::RobustReport, String> {
    let whole = robust_run(
        model,
        decoupler,
        coeffs,
        sim_core::control::robust::Part::WHOLE,
    )?
    .finish()
    .map_err(|e| e.to_string())?;
    sim_core::control::robust::RobustReport::from_parts(&ROBUST_OPTIONS, &[whole])
        .map_err(|e| e.to_string())
}

/// The Monte Carlo's options: sim-core's default (200 draws, seed 1).
pub const ROBUST_OPTIONS: sim_core::control::robust::RobustOptions =
    sim_core::control::robust::RobustOptions {
        draws: 200,
        seed: 1,
        horizon_s: 10.0,
        samples: 201,
        disturbance_n: 0.03,
    };

/// Workers the analysis panel deals the draws to (one a core of a two-core machine).
pub const ROBUST_WORKERS: usize = 2;

/// One share of [`robustness`]'s draws, ready for its two stages.
pub fn robust_run(
    model: &JigModel,
    decoupler: DecouplerChoice,
    coeffs: &[f64; 4],
    part: sim_core::control::robust::Part,
) -> Result<sim_core::control::robust::RobustRun, String> {
    let [a1, a2, a3, a4] = *coeffs;
    sim_core::control::robust::RobustRun::new(
        model,
        decoupler,
        sim_core::control::LeadLag { a1, a2, a3, a4 },
        &ROBUST_OPTIONS,
        part,
    )
    .map_err(|e| e.to_string())
}

/// Iterations of a live re-tune (a warm start from the last optimum needs few).
pub const RETUNE_ITERATIONS: usize = 60;

/// A live re-tune: the search of [`tuner`] from `theta` (the last optimum) for at most
/// [`RETUNE_ITERATIONS`] iterations, for a plant that has just changed a little.
pub fn retune(
    model: &JigModel,
    cost: CostKind,
    decoupler: DecouplerChoice,
    theta: &[f64; 4],
) -> Result<Vec<f64>, String> {
    tuner(model, cost, decoupler)?
        .retune(theta, RETUNE_ITERATIONS)
        .map_err(|e| e.to_string())
}

/// A robust tuning ([`sim_core::control::robust::robust_tune`], its default 40 draws and 90th
/// percentile) of `cost` from `theta`, as the control panel's "robust" search asks for.
pub fn robust_tune(
    model: &JigModel,
    cost: CostKind,
    decoupler: DecouplerChoice,
    theta: &[f64; 4],
    observer: &mut impl Observer,
) -> Result<sim_core::control::robust::RobustTuneResult, String> {
    let spec = tuner(model, cost, decoupler)?.spec;
    sim_core::control::robust::robust_tune(
        model,
        decoupler,
        spec,
        &sim_core::control::robust::RobustTuneOptions::default(),
        theta,
        observer,
    )
    .map_err(|e| e.to_string())
}

/// Points of the instrument's trade-off sweep.
pub const TRADEOFF_POINTS: usize = 5;

/// The current limits of the trade-off sweep, A: evenly from a quarter of the way between
/// the bias and the drivers' limit up to the limit.
pub fn tradeoff_limits(model: &JigModel) -> Vec<f64> {
    let (bias, max) = (model.bias_current_a, model.driver_max_current_a);
    (0..TRADEOFF_POINTS)
        .map(|k| {
            let f = 0.25 + 0.75 * k as f64 / (TRADEOFF_POINTS - 1) as f64;
            bias + f * (max - bias)
        })
        .collect()
}

/// The instrument's trade-off (bandwidth against the coil current limit) for a decoupler
/// and start point; `progress` sees each iteration and may stop the sweep.
pub fn tradeoff(
    model: &JigModel,
    decoupler: DecouplerChoice,
    theta: &[f64; 4],
    progress: impl FnMut(
        usize,
        &sim_core::control::tune::Progress,
    ) -> sim_core::numerics::optimise::Flow,
) -> Result<Vec<sim_core::control::tune::TradeoffPoint>, String> {
    let tuner = tuner(model, CostKind::Bandwidth, decoupler)?;
    sim_core::control::tune::bandwidth_tradeoff(
        &tuner.template,
        tuner.spec,
        theta,
        &tradeoff_limits(model),
        progress,
    )
    .map_err(|e| e.to_string())
}

/// Models offered, with the picker's labels.
pub const MODELS: [(ModelKind, &str); 6] = [
    (
        ModelKind::SecondOrder,
        "second order, k/(s² + cs + ω²) (eq 5.5 form)",
    ),
    (ModelKind::NLink { links: 2 }, "N-link pendulum, 2 links"),
    (
        ModelKind::AsmPolynomial { modes: 2 },
        "assumed modes, 2 polynomial modes",
    ),
    (
        ModelKind::AsmEigen { modes: 2 },
        "assumed modes, 2 eigenfunctions",
    ),
    (
        ModelKind::KelvinVoigt { terms: 2 },
        "Kelvin–Voigt beam, 2 terms",
    ),
    (ModelKind::FreeDecay, "free decay (eq 5.2; no input needed)"),
];

/// How the panel fits: a step estimator of eq 4.3, or the frequency-domain fit of a sine
/// sweep (the ETFE with coherence, then the second-order channel fitted to it,
/// `identify::sweep`). Written as its id (`lm`, `nm`, `sweep`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FitMethod {
    /// Levenberg–Marquardt on the step response.
    Lm,
    /// Nelder–Mead on the step response (the thesis's choice).
    Nm,
    /// The frequency-domain fit of a sweep experiment.
    Sweep,
}

impl FitMethod {
    /// Every method, in the picker's order.
    pub const ALL: [FitMethod; 3] = [FitMethod::Lm, FitMethod::Nm, FitMethod::Sweep];

    /// The id (the picker's option value and the serde name).
    pub fn id(self) -> &'static str {
        match self {
            FitMethod::Lm => "lm",
            FitMethod::Nm => "nm",
            FitMethod::Sweep => "sweep",
        }
    }

    /// The picker's label.
    pub fn label(self) -> &'static str {
        match self {
            FitMethod::Lm => "Levenberg–Marquardt",
            FitMethod::Nm => "Nelder–Mead (thesis)",
            FitMethod::Sweep => "frequency domain (a sine sweep; second order)",
        }
    }

    /// The method of an id.
    pub fn parse(id: &str) -> Option<FitMethod> {
        FitMethod::ALL.into_iter().find(|m| m.id() == id)
    }

    /// The time-domain optimiser (the sweep fit chooses its axes as LM does).
    pub fn step_method(self) -> Method {
        match self {
            FitMethod::Nm => Method::NelderMead,
            FitMethod::Lm | FitMethod::Sweep => Method::LevenbergMarquardt,
        }
    }

    /// What the model's provenance records.
    pub fn estimator(self) -> sim_core::jig::model::Estimator {
        match self {
            FitMethod::Sweep => sim_core::jig::model::Estimator::FrequencyDomain,
            FitMethod::Lm | FitMethod::Nm => sim_core::jig::model::Estimator::StepLeastSquares,
        }
    }
}

/// One fit of `model` by `method` to the experiment's input/output pair (the panel's and the
/// worker's entry point).
pub fn fit(exp: &Experiment, model: ModelKind, method: FitMethod) -> Result<FitReport, String> {
    fit_watched(exp, model, method, &mut Silent)
}

/// As [`fit`], with an observer that sees every iteration (the worker's live progress).
pub fn fit_watched(
    exp: &Experiment,
    model: ModelKind,
    method: FitMethod,
    observer: &mut impl Observer,
) -> Result<FitReport, String> {
    if method == FitMethod::Sweep {
        if model != ModelKind::SecondOrder {
            return Err(
                "the frequency-domain fit is of the second-order channel: pick that model".into(),
            );
        }
        return fit_sweep_watched(exp, observer).map(|(r, _)| r);
    }
    fit_kind_watched(exp, model, method, observer)
}

/// What the frequency-domain fit saw: the ETFE's bins, band and coherence.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepSummary {
    /// Bins of the ETFE the fit used (input power and coherence high enough).
    pub bins_used: usize,
    /// Bins in all.
    pub bins: usize,
    /// Lowest and highest frequency used, Hz.
    pub band_hz: (f64, f64),
    /// Mean coherence γ² over the bins used.
    pub mean_coherence: f64,
    /// Segments averaged (Hann window, 50 % overlap).
    pub segments: usize,
    /// Bin spacing, Hz.
    pub bin_hz: f64,
    /// Frequency-domain fit, %: 100·(1 − ‖Ĝ − Ĝ_model‖_w / ‖Ĝ‖_w).
    pub freq_fit_percent: f64,
    /// Bins of the whole record's DFT the second stage fitted (the parameters are its).
    pub record_bins_used: usize,
    /// The estimate at the bins used: (ω rad/s, |Ĝ| dB re 1 m per input unit, arg Ĝ deg),
    /// the phase unwrapped to start on the fitted model's branch.
    pub etfe: Vec<(f64, f64, f64)>,
    /// The fitted model (its sampled-data response G_d) at every bin of the estimate.
    pub fitted: sim_core::Bode,
}

/// The frequency-domain fit of the channel a sweep experiment drives (its axes as
/// [`options`] chooses them), with what its ETFE looked like.
pub fn fit_sweep_watched(
    exp: &Experiment,
    observer: &mut impl Observer,
) -> Result<(FitReport, SweepSummary), String> {
    let o = options(exp, FitMethod::Sweep);
    let f = sim_core::identify::sweep::fit_sweep_observed(
        exp,
        &sim_core::identify::sweep::SweepOptions {
            output_x: o.output_x,
            input_x: o.input_x,
            ..Default::default()
        },
        observer,
    )
    .map_err(|e| e.to_string())?;
    let used: Vec<_> = f.etfe.used().collect();
    let summary = SweepSummary {
        bins_used: used.len(),
        bins: f.etfe.points.len(),
        band_hz: (
            used.iter().map(|p| p.freq_hz).fold(f64::INFINITY, f64::min),
            used.iter()
                .map(|p| p.freq_hz)
                .fold(f64::NEG_INFINITY, f64::max),
        ),
        mean_coherence: used.iter().map(|p| p.coherence).sum::<f64>() / used.len().max(1) as f64,
        segments: f.etfe.segments,
        bin_hz: f.etfe.bin_hz,
        freq_fit_percent: f.freq_fit_percent,
        record_bins_used: f.record_bins_used,
        etfe: {
            // The estimate's phase on the model's branch at the first bin used.
            let used: Vec<(&EtfePoint, f64)> = f
                .etfe
                .points
                .iter()
                .zip(f.fitted_phase_deg.iter().copied())
                .filter(|(p, _)| p.used)
                .collect();
            let shift = used
                .first()
                .map_or(0.0, |(p, m)| 360.0 * ((p.phase_deg - m) / 360.0).round());
            used.iter()
                .map(|(p, _)| {
                    (
                        TAU * p.freq_hz,
                        20.0 * p.magnitude.log10(),
                        p.phase_deg - shift,
                    )
                })
                .collect()
        },
        fitted: sim_core::Bode {
            omega_rad_s: f.etfe.points.iter().map(|p| TAU * p.freq_hz).collect(),
            mag: f.fitted_magnitude.clone(),
            mag_db: f
                .fitted_magnitude
                .iter()
                .map(|m| 20.0 * m.log10())
                .collect(),
            phase_deg: f.fitted_phase_deg.clone(),
        },
    };
    Ok((f.report, summary))
}

/// As [`fit_watched`], for a step estimator.
pub fn fit_kind_watched(
    exp: &Experiment,
    model: ModelKind,
    method: FitMethod,
    observer: &mut impl Observer,
) -> Result<FitReport, String> {
    fit_observed(exp, model, &options(exp, method), observer).map_err(|e| e.to_string())
}

/// The 2×2 plant of section 4.2 fitted to an X-step and a Y-step experiment (G_XX, G_XY,
/// G_YX, G_YY), with `done(k, fit)` after each of the four fits. The frequency-domain
/// estimator is for one sweep, so it is refused here.
pub fn fit_cross(
    x_step: &Experiment,
    y_step: &Experiment,
    model: ModelKind,
    method: FitMethod,
    done: &mut dyn FnMut(usize, &FitReport),
) -> Result<[FitReport; 4], String> {
    if method == FitMethod::Sweep {
        return Err(
            "the 2×2 fit is of two step experiments: pick Levenberg–Marquardt or Nelder–Mead"
                .into(),
        );
    }
    sim_core::identify::fit::identify_cross_coupling_observed(
        x_step,
        y_step,
        model,
        method.step_method(),
        done,
    )
    .map_err(|e| e.to_string())
}

/// An experiment file as read: the data and what the reader noticed or changed.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoadedFile {
    /// The experiment.
    pub experiment: Experiment,
    /// Sentences about what was read and changed (separator, time shift, resampling, …).
    pub notes: Vec<String>,
}

/// Reads an experiment file, with its import notes (the worker's entry point).
pub fn load_file(text: &str, name: &str) -> Result<LoadedFile, String> {
    let parsed = sim_core::identify::data::parse_experiment_report(
        text,
        name,
        &sim_core::identify::data::ImportOptions::default(),
    )
    .map_err(|e| format!("{name}: {e}"))?;
    Ok(LoadedFile {
        notes: parsed.report.notes(),
        experiment: parsed.experiment,
    })
}

/// The models a comparison fits: every input-driven one of [`MODELS`].
pub fn comparison_models() -> Vec<ModelKind> {
    MODELS
        .iter()
        .map(|(m, _)| *m)
        .filter(|m| *m != ModelKind::FreeDecay)
        .collect()
}

/// A fit's progress as the panel shows it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitProgress {
    /// Iterations so far.
    pub iteration: usize,
    /// Sum of squared residuals at the best point so far, m².
    pub ssr_m2: f64,
    /// The best point so far (the model's parameters, in the order of its names).
    pub theta: Vec<f64>,
}

/// The progress line of a finished fit (its last iteration, cost and parameters).
pub fn final_progress(r: &FitReport) -> FitProgress {
    FitProgress {
        iteration: r.iterations,
        ssr_m2: r.error_norm_m * r.error_norm_m,
        theta: r.params.iter().map(|p| p.value).collect(),
    }
}

/// A comparison's progress: fits done of all, and the last one's model and fit.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CompareProgress {
    /// Fits done.
    pub done: usize,
    /// Fits in all.
    pub total: usize,
    /// The model just fitted.
    pub model: ModelKind,
    /// Its fit, %.
    pub fit_percent: f64,
}

/// The fit options for an experiment: the axis with an input drives the axis with data.
pub fn options(exp: &Experiment, method: FitMethod) -> FitOptions {
    let input_x = exp.input_x.is_some() || exp.input_y.is_none();
    let output_x = if input_x {
        exp.x_m.is_some()
    } else {
        exp.y_m.is_none()
    };
    FitOptions {
        method: method.step_method(),
        output_x,
        input_x,
        ..FitOptions::default()
    }
}

/// Every input-driven model fitted to the experiment and ranked by AIC (the panel's model
/// comparison; the worker's entry point).
pub fn compare_models(exp: &Experiment, method: FitMethod) -> Result<Comparison, String> {
    compare_models_reporting(exp, method, &mut |_| {})
}

/// As [`compare_models`], calling `done` after every fit.
pub fn compare_models_reporting(
    exp: &Experiment,
    method: FitMethod,
    done: &mut dyn FnMut(CompareProgress),
) -> Result<Comparison, String> {
    let models = comparison_models();
    fit_models_reporting(
        std::slice::from_ref(exp),
        &models,
        &options(exp, method),
        &mut |k, n, r| {
            done(CompareProgress {
                done: k,
                total: n,
                model: r.model,
                fit_percent: r.fit_percent,
            })
        },
    )
    .map_err(|e| e.to_string())
}

/// How the bench step discretises the controller, as the page offers it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum BenchMethod {
    /// Tustin (bilinear).
    Tustin,
    /// Tustin pre-warped at a frequency, Hz.
    TustinPrewarp(f64),
    /// Zero-order hold.
    Zoh,
}

impl BenchMethod {
    /// sim-core's discretisation.
    pub fn discretisation(self) -> sim_core::control::digital::Discretisation {
        use sim_core::control::digital::Discretisation;
        match self {
            BenchMethod::Tustin => Discretisation::Tustin { prewarp_hz: None },
            BenchMethod::TustinPrewarp(f) => Discretisation::Tustin {
                prewarp_hz: Some(f),
            },
            BenchMethod::Zoh => Discretisation::Zoh,
        }
    }
}

/// A file the bench step offers: (file name, MIME type, text).
pub type BenchFile = (String, String, String);

/// What the bench step shows: the controller at a sample rate, the sampled-data loop beside
/// the continuous one, the fixed-point realisation's error, and the files to take away
/// (computed in the worker: the exporters stay out of the page's wasm).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BenchView {
    /// The sampled-data report (difference equations, both loops' figures, warnings).
    pub report: sim_core::control::closed_loop::SampledDataReport,
    /// The Q15 realisation's error, X and Y.
    pub q15: [sim_core::control::digital::Q15Report; 2],
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// The C header and source (double precision and Q15), the Rust snippet, and the
    /// python-control script that rebuilds the loop and prints the same figures.
    pub files: Vec<BenchFile>,
}

/// Q15 full scales of the exported fixed-point controller: the error (m) that maps to ±1 and
/// the demand (A) that does (the drivers' ±1 A).
pub const Q15_FULL_SCALE: (f64, f64) = (0.02, 1.0);

/// The bench step for a model, decoupler and lead-lag at `rate_hz` (60 s settling horizon).
pub fn bench(
    model: &JigModel,
    decoupler: DecouplerChoice,
    coeffs: &[f64; 4],
    rate_hz: f64,
    method: BenchMethod,
    word: sim_core::control::digital::CoefficientWord,
) -> Result<BenchView, String> {
    use sim_core::control::digital::Q15Controller;
    use sim_core::control::export::{c_files, python_script, rust_snippet, ExportInput};
    let e = |e: sim_core::SimError| e.to_string();
    let mut lp = model.loop_template(decoupler).map_err(e)?;
    let c = sim_core::control::tune::Structure::LeadLag
        .controller(coeffs)
        .map_err(e)?;
    lp.controllers = [c, c];
    let horizon_s = 60.0;
    let report = lp
        .sampled_data(&sim_core::control::closed_loop::SampledDataOptions {
            rate_hz,
            method: method.discretisation(),
            horizon_s,
        })
        .map_err(e)?;
    let [cx, cy] = &report.controllers;
    let q15 = [
        Q15Controller::new(cx, Q15_FULL_SCALE.0, Q15_FULL_SCALE.1, word).map_err(e)?,
        Q15Controller::new(cy, Q15_FULL_SCALE.0, Q15_FULL_SCALE.1, word).map_err(e)?,
    ];
    let q15_reports = [
        q15[0].report(cx, None).map_err(e)?,
        q15[1].report(cy, None).map_err(e)?,
    ];
    let input = |q| ExportInput {
        prefix: "foa_ctrl",
        controllers: &report.controllers,
        q15: q,
        decoupler: lp.decoupler,
    };
    let c_text = c_files(&input(Some(&q15)), "foa_ctrl.h").map_err(e)?;
    let rust = rust_snippet(&input(None)).map_err(e)?;
    let python = python_script(&lp, rate_hz, method.discretisation(), horizon_s).map_err(e)?;
    let file = |n: &str, m: &str, t: String| (n.to_string(), m.to_string(), t);
    let files = vec![
        file("foa_ctrl.h", "text/x-c", c_text.header),
        file("foa_ctrl.c", "text/x-c", c_text.source),
        file("foa_ctrl.rs", "text/rust", rust),
        file("foa_loop.py", "text/x-python", python),
    ];
    Ok(BenchView {
        report,
        q15: q15_reports,
        rate_hz,
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::jig::model::{ChannelId, Estimator, Origin};

    #[test]
    fn the_pages_monte_carlo_is_sim_cores_default() {
        assert_eq!(
            ROBUST_OPTIONS,
            sim_core::control::robust::RobustOptions::default()
        );
    }

    #[test]
    fn a_second_order_fit_becomes_the_channel_it_identified() {
        // The virtual jig's X step from the printed plant: the fit returns G_XX.
        let jig =
            sim_core::jig::virtual_jig::Jig::from_model(&sim_core::jig::JigModel::thesis(), 0.0, 1)
                .unwrap();
        let exp = jig
            .run(
                "x",
                true,
                sim_core::jig::virtual_jig::Excitation::Step {
                    level_a: 0.2,
                    hold_s: 20.0,
                },
                40.0,
            )
            .unwrap();
        let r = fit(&exp, ModelKind::SecondOrder, FitMethod::Lm).unwrap();
        let o = options(&exp, FitMethod::Lm);
        let ch = ChannelId::of(o.input_x, o.output_x);
        assert_eq!(ch, ChannelId::Gxx);
        let m = JigModel::thesis();
        let step = Estimator::StepLeastSquares;
        let input = exp.input_x.as_ref().unwrap().0;
        let next = m.with_fitted_channels(&r, input, step, &[ch]).unwrap();
        // The printed G_XX is 3197/(s² + 0.4902 s + 171.2) in mm/A.
        let g = next.channels[0];
        assert!((g.gain - 3197.0).abs() / 3197.0 < 0.01, "{g:?}");
        assert!((g.stiffness_per_s2 - 171.2).abs() / 171.2 < 0.01, "{g:?}");
        assert_eq!(next.channels[1..], m.channels[1..]);
        // It says where it came from, with the fit's intervals.
        assert_eq!(
            next.provenance.describe(),
            format!(
                "Identified from x, second-order, fit G_XX {:.1} %",
                r.fit_percent
            )
        );
        let Origin::Identified(id) = &next.provenance.origin else {
            panic!("{:?}", next.provenance)
        };
        assert_eq!(id.channels[0].params, r.params);
        // A second fit for another channel joins the record; one for the same replaces it.
        let again = next
            .with_fitted_channels(&r, input, step, &[ChannelId::Gyy])
            .unwrap();
        let Origin::Identified(id) = &again.provenance.origin else {
            panic!()
        };
        assert_eq!(id.channels.len(), 2);
        let same = again
            .with_fitted_channels(&r, input, step, &[ChannelId::Gxx])
            .unwrap();
        assert_eq!(same.provenance, again.provenance);
        // Both axes at once.
        let both = m
            .with_fitted_channels(&r, input, step, &[ChannelId::Gxx, ChannelId::Gyy])
            .unwrap();
        assert_eq!(both.channels[0], both.channels[3]);
        // A free-decay fit is not a channel; a dimensionless input has no ampere.
        let mut fd = r.clone();
        fd.model = ModelKind::FreeDecay;
        assert!(m
            .with_fitted_channels(&fd, input, step, &[ChannelId::Gxx])
            .is_err());
        let dimensionless = sim_core::identify::data::InputKind::Step;
        assert!(m
            .with_fitted_channels(&r, dimensionless, step, &[ChannelId::Gxx])
            .is_err());
    }

    #[test]
    fn every_field_at_either_end_of_its_range_gives_numbers_or_messages() {
        // A user may push any number to its limit: the summary, the loop, its evaluation and
        // the instrument either work or say why, and nothing they return is NaN.
        for plant in [
            sim_core::jig::PlantKind::Printed,
            sim_core::jig::PlantKind::Physical,
        ] {
            for f in sim_core::jig::model::fields() {
                for end in [f.min_si(), f.max_si()] {
                    let mut m = JigModel::thesis();
                    m.plant = plant;
                    m.set(f.key, end);
                    if m.validate().is_err() {
                        continue; // e.g. a bias above the driver's limit: refused as typed
                    }
                    if let Ok(s) = m.summary() {
                        assert!(!s.implied_stiffness_n_per_m.is_nan(), "{}", f.label);
                    }
                    let key = crate::LoopKey {
                        model: m.clone(),
                        ..crate::LoopKey::thesis(
                            CostKind::Iae,
                            DecouplerChoice::None,
                            &crate::lab::START,
                        )
                    };
                    if let Ok(l) = crate::LoopEval::compute(&key) {
                        assert!(!l.evaluation.cost.is_nan(), "{} = {end}", f.label);
                    }
                }
            }
        }
    }
}
