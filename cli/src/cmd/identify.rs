//! `foa identify`: fits of one model (or all, with the AIC recommendation) to experiments in
//! the time domain. With `--frequency-domain` the command runs `sweep` instead.

use crate::args::{Axis, PlantFit, Unit};
use crate::common::{io_failure, outln, read_experiments, CliResult, Failure, ParamJson};
use serde::Serialize;
use sim_core::csv_text::fmt_sig;
use sim_core::identify::data::{Experiment, ImportOptions, LengthUnit, SampleGrid};
use sim_core::identify::fit::{fit_models, FitOptions, Method};
use sim_core::identify::models::ModelKind;
use std::path::PathBuf;

#[derive(Serialize)]
struct IdentifyJson<'a> {
    model: &'a sim_core::identify::models::ModelKind,
    experiment: &'a str,
    method: &'a str,
    natural_freq_hz: Option<f64>,
    damping_ratio: Option<f64>,
    eigenvalue: Option<(f64, f64)>,
    error_norm_m: f64,
    fit_percent: f64,
    residual_rms_m: f64,
    residual_max_m: f64,
    converged: bool,
    parameters: Vec<ParamJson<'a>>,
    grid: SampleGrid,
    import_notes: Vec<String>,
}

fn all_models() -> Vec<ModelKind> {
    vec![
        ModelKind::SecondOrder,
        ModelKind::NLink { links: 2 },
        ModelKind::AsmPolynomial { modes: 2 },
        ModelKind::AsmEigen { modes: 2 },
        ModelKind::KelvinVoigt { terms: 2 },
    ]
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn run(
    files: &[PathBuf],
    model: &str,
    method: &str,
    output: Axis,
    input: Axis,
    unit: Option<Unit>,
    raw_m_per_unit: f64,
    residuals_csv: Option<PathBuf>,
    model_out: Option<(PathBuf, PlantFit)>,
    json: bool,
) -> CliResult<()> {
    if files.is_empty() {
        return Err("give at least one CSV file (see foa identify --help)".into());
    }
    let opts = ImportOptions {
        length_unit: unit.map(|u| match u {
            Unit::M => LengthUnit::M,
            Unit::Mm => LengthUnit::Mm,
            Unit::Cm => LengthUnit::Cm,
        }),
        raw_m_per_unit,
    };
    // The arguments first (usage errors), then the files (data and I/O errors).
    let models = if model == "all" {
        all_models()
    } else {
        vec![ModelKind::parse(model).map_err(|e| e.to_string())?]
    };
    let method = Method::parse(method).map_err(|e| e.to_string())?;
    if let Some((_, plant)) = &model_out {
        if models != [ModelKind::SecondOrder] {
            return Err("--out writes second-order channels: use --model second-order".into());
        }
        if (*plant == PlantFit::TwoByTwo) != (files.len() == 2) {
            return Err(
                "--plant 2x2 takes two files (the X step, then the Y step); the others one".into(),
            );
        }
    }
    let imported = read_experiments(files, &opts, json)?;
    let exps: Vec<Experiment> = imported.iter().map(|i| i.experiment.clone()).collect();
    let fit_opts = FitOptions {
        method,
        output_x: matches!(output, Axis::X),
        input_x: matches!(input, Axis::X),
        ..FitOptions::default()
    };
    if let Some((path, PlantFit::TwoByTwo)) = &model_out {
        // Each file is fitted on both outputs against its own input (section 4.2).
        return write_model(
            &exps,
            &[],
            method,
            fit_opts,
            PlantFit::TwoByTwo,
            path,
            json,
            sim_core::jig::model::Estimator::StepLeastSquares,
        );
    }
    let cmp = fit_models(&exps, &models, &fit_opts).map_err(|e| Failure::Data(e.to_string()))?;
    if let Some((path, plant)) = &model_out {
        write_model(
            &exps,
            &cmp.rows[0].fits,
            method,
            fit_opts,
            *plant,
            path,
            false,
            sim_core::jig::model::Estimator::StepLeastSquares,
        )?;
    }
    if let Some(path) = &residuals_csv {
        let mut out = String::from("model,experiment,time_s,measured_m,fitted_m,residual_m\n");
        for row in &cmp.rows {
            for (f, e) in row.fits.iter().zip(&exps) {
                for (k, (fit, res)) in f.fitted.iter().zip(&f.residuals).enumerate() {
                    out.push_str(&format!(
                        "{},{},{},{},{},{}\n",
                        f.model,
                        f.experiment.replace(',', " "),
                        e.t_s[k],
                        fit + res,
                        fit,
                        res
                    ));
                }
            }
        }
        std::fs::write(path, out).map_err(|e| io_failure(path, e))?;
    }
    if json {
        let method_name = match method {
            Method::NelderMead => "nelder-mead",
            Method::LevenbergMarquardt => "levenberg-marquardt",
        };
        let fits: Vec<IdentifyJson> = cmp
            .rows
            .iter()
            .flat_map(|r| r.fits.iter().zip(&imported))
            .map(|(f, imp)| IdentifyJson {
                model: &f.model,
                experiment: &f.experiment,
                method: method_name,
                natural_freq_hz: f.natural_freq_hz,
                damping_ratio: f.damping_ratio,
                eigenvalue: f.eigenvalue,
                error_norm_m: f.error_norm_m,
                fit_percent: f.fit_percent,
                residual_rms_m: f.error_norm_m / (f.residuals.len().max(1) as f64).sqrt(),
                residual_max_m: f.residuals.iter().fold(0.0f64, |a, r| a.max(r.abs())),
                converged: f.converged,
                parameters: f.params.iter().map(ParamJson::from).collect(),
                grid: f.grid,
                import_notes: imp.report.notes(),
            })
            .collect();
        let imports: Vec<serde_json::Value> = imported
            .iter()
            .map(|i| {
                serde_json::json!({
                    "file": i.path.display().to_string(),
                    "experiment": i.experiment.name,
                    "notes": i.report.notes(),
                    "report": i.report,
                })
            })
            .collect();
        let doc = serde_json::json!({
            "imports": imports,
            "fits": fits,
            "summary": cmp.rows.iter().map(|r| serde_json::json!({
                "model": r.model,
                "parameters": r.names.iter().zip(r.mean.iter().zip(&r.std)).map(|(n, (m, s))| serde_json::json!({"name": n, "mean": m, "std": s})).collect::<Vec<_>>(),
                "natural_freq_hz": r.natural_freq_hz.map(|v| v.0),
                "damping_ratio": r.damping_ratio.map(|v| v.0),
                "mean_error_m": r.mean_error_m,
                "mean_fit_percent": r.mean_fit_percent,
                "aic": r.aic,
            })).collect::<Vec<_>>(),
            "recommended": cmp.recommended,
            "reason": cmp.reason,
        });
        crate::common::print_json(&doc)?;
        return Ok(());
    }
    for row in &cmp.rows {
        outln!("model {}", row.model);
        for f in &row.fits {
            outln!(
                "  {}: fₙ = {} Hz, ζ = {}, e = {:.4e} m, rms residual {:.3e} m, fit {:.2}%{}",
                f.experiment,
                f.natural_freq_hz
                    .map(|v| format!("{v:.5}"))
                    .unwrap_or("—".into()),
                f.damping_ratio
                    .map(|v| format!("{v:.5}"))
                    .unwrap_or("—".into()),
                f.error_norm_m,
                f.error_norm_m / (f.residuals.len().max(1) as f64).sqrt(),
                f.fit_percent,
                if f.converged { "" } else { " (not converged)" }
            );
            outln!(
                "    grid: {} samples every {} s over {} s",
                f.grid.samples,
                fmt_sig(f.grid.dt_s, 6),
                fmt_sig(f.grid.duration_s, 6)
            );
            if let Some((re, im)) = f.eigenvalue {
                outln!("    eigenvalue λ = {re:.5} ± {im:.5}j /s");
            }
            for p in &f.params {
                let ci = p
                    .ci95
                    .map(|(a, b)| format!("[{a:.6e}, {b:.6e}]"))
                    .unwrap_or("—".into());
                outln!(
                    "    {:<34} {:>14.6e}  95% CI {ci}",
                    sim_core::identify::models::ModelKind::param_label(&p.name),
                    p.value
                );
            }
        }
        if row.fits.len() > 1 {
            outln!("  mean ± σ over {} experiments:", row.fits.len());
            for (n, (m, s)) in row.names.iter().zip(row.mean.iter().zip(&row.std)) {
                outln!("    {n:<28} {m:>14.6e} ± {s:.3e}");
            }
        }
    }
    outln!("recommended: {} ({})", cmp.recommended, cmp.reason);
    Ok(())
}

/// The thesis's model with the identified channels put in (provenance: these experiments),
/// the eq 2.10 decoupler from them, written as a model file; one line on standard error.
#[allow(clippy::too_many_arguments)]
pub(crate) fn write_model(
    exps: &[Experiment],
    fits: &[sim_core::identify::fit::FitReport],
    method: Method,
    fit_opts: FitOptions,
    plant: PlantFit,
    path: &std::path::Path,
    print_fits: bool,
    step: sim_core::jig::model::Estimator,
) -> CliResult<()> {
    use sim_core::identify::data::InputKind;
    use sim_core::identify::fit::CROSS_CHANNELS;
    use sim_core::jig::model::ChannelId;
    let input_kind = |e: &Experiment, x: bool| {
        let input = if x { &e.input_x } else { &e.input_y };
        input.as_ref().map_or(InputKind::Step, |(k, _)| *k)
    };
    let data = |e: sim_core::SimError| Failure::Data(e.to_string());
    let base = sim_core::jig::JigModel::thesis();
    let model = match plant {
        PlantFit::Channel | PlantFit::Both => {
            let (e, f) = (&exps[0], &fits[0]);
            let kind = input_kind(e, fit_opts.input_x);
            let channels = if plant == PlantFit::Both {
                vec![ChannelId::Gxx, ChannelId::Gyy]
            } else {
                vec![ChannelId::of(fit_opts.input_x, fit_opts.output_x)]
            };
            base.with_fitted_channels(f, kind, step, &channels)
                .map_err(data)?
        }
        PlantFit::TwoByTwo => {
            // Section 4.2: (G_XX, G_XY, G_YX, G_YY) from the X and the Y experiment.
            let fits4 =
                sim_core::identify::fit::identify_cross_coupling(&exps[0], &exps[1], method)
                    .map_err(data)?;
            if print_fits {
                let rows: Vec<_> = CROSS_CHANNELS
                    .iter()
                    .zip(&fits4)
                    .map(|((name, ..), f)| {
                        serde_json::json!({
                            "channel": name,
                            "experiment": f.experiment,
                            "fit_percent": f.fit_percent,
                            "natural_freq_hz": f.natural_freq_hz,
                            "damping_ratio": f.damping_ratio,
                            "parameters": f.params.iter().map(ParamJson::from).collect::<Vec<_>>(),
                        })
                    })
                    .collect();
                outln!(
                    "{}",
                    serde_json::to_string_pretty(&serde_json::json!({ "channels": rows }))
                        .map_err(|e| e.to_string())?
                );
            } else {
                for ((name, ..), f) in CROSS_CHANNELS.iter().zip(&fits4) {
                    outln!(
                        "{name}: {} — fit {:.2} %, fₙ {} Hz, ζ {}",
                        f.experiment,
                        f.fit_percent,
                        f.natural_freq_hz.map_or("—".into(), |v| fmt_sig(v, 5)),
                        f.damping_ratio.map_or("—".into(), |v| fmt_sig(v, 4))
                    );
                }
            }
            let inputs = (input_kind(&exps[0], true), input_kind(&exps[1], false));
            base.with_cross_fit(&fits4, inputs, step).map_err(data)?
        }
    };
    let describe = model.provenance.describe();
    let file = sim_core::jig::ModelFile {
        decoupler: Some(sim_core::jig::DecouplerChoice::Simple),
        ..sim_core::jig::ModelFile::new(model)
    };
    let text = file.to_json().map_err(|e| e.to_string())?;
    std::fs::write(path, text + "\n").map_err(|e| io_failure(path, e))?;
    crate::common::errln!("model written to {}: {describe}", path.display());
    Ok(())
}
