//! `foa identify --frequency-domain`: the second-order fit of each record's channel from
//! its frequency response (Welch ETFE and coherence), for sine sweeps (`foa generate --kind
//! sweep`).

use crate::args::{Axis, FrequencyArgs, Unit};
use crate::common::{io_failure, outln, read_experiments, CliResult, Failure, ParamJson};
use serde::Serialize;
use sim_core::identify::data::{ImportOptions, LengthUnit, SampleGrid};
use sim_core::identify::sweep::{fit_sweep, SweepFit, SweepOptions};
use std::path::PathBuf;

#[derive(Serialize)]
struct EtfeJson {
    freq_hz: f64,
    magnitude: f64,
    phase_deg: f64,
    coherence: f64,
    used: bool,
    fitted_magnitude: f64,
    fitted_phase_deg: f64,
    fitted_etfe_magnitude: f64,
    fitted_etfe_phase_deg: f64,
}

#[derive(Serialize)]
struct SweepJson<'a> {
    model: &'a sim_core::identify::models::ModelKind,
    experiment: &'a str,
    method: &'static str,
    domain: &'static str,
    natural_freq_hz: Option<f64>,
    damping_ratio: Option<f64>,
    eigenvalue: Option<(f64, f64)>,
    parameters: Vec<ParamJson<'a>>,
    freq_fit_percent: f64,
    bins_used: usize,
    record_bins_used: usize,
    segments: usize,
    segment_samples: usize,
    bin_hz: f64,
    time_domain_fit_percent: f64,
    time_domain_error_norm_m: f64,
    converged: bool,
    iterations: usize,
    grid: SampleGrid,
    import_notes: Vec<String>,
    etfe: Option<Vec<EtfeJson>>,
}

fn to_json<'a>(f: &'a SweepFit, notes: Vec<String>, points: bool) -> SweepJson<'a> {
    let r = &f.report;
    SweepJson {
        model: &r.model,
        experiment: &r.experiment,
        method: "levenberg-marquardt",
        domain: "frequency",
        natural_freq_hz: r.natural_freq_hz,
        damping_ratio: r.damping_ratio,
        eigenvalue: r.eigenvalue,
        parameters: r.params.iter().map(ParamJson::from).collect(),
        freq_fit_percent: f.freq_fit_percent,
        bins_used: f.bins_used,
        record_bins_used: f.record_bins_used,
        segments: f.etfe.segments,
        segment_samples: f.etfe.segment_samples,
        bin_hz: f.etfe.bin_hz,
        time_domain_fit_percent: r.fit_percent,
        time_domain_error_norm_m: r.error_norm_m,
        converged: r.converged,
        iterations: r.iterations,
        grid: r.grid,
        import_notes: notes,
        etfe: points.then(|| {
            f.etfe
                .points
                .iter()
                .zip(f.fitted_magnitude.iter().zip(&f.fitted_phase_deg))
                .zip(f.fitted_etfe_magnitude.iter().zip(&f.fitted_etfe_phase_deg))
                .map(|((p, (m, ph)), (em, eph))| EtfeJson {
                    freq_hz: p.freq_hz,
                    magnitude: p.magnitude,
                    phase_deg: p.phase_deg,
                    coherence: p.coherence,
                    used: p.used,
                    fitted_magnitude: *m,
                    fitted_phase_deg: *ph,
                    fitted_etfe_magnitude: *em,
                    fitted_etfe_phase_deg: *eph,
                })
                .collect()
        }),
    }
}

/// `identify --frequency-domain`: the second-order fit of each file's channel from its
/// frequency response.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run(
    files: &[PathBuf],
    model: &str,
    method: &str,
    (output, input): (Axis, Axis),
    unit: Option<Unit>,
    raw_m_per_unit: f64,
    residuals_csv: Option<PathBuf>,
    args: &FrequencyArgs,
    model_out: Option<(PathBuf, crate::args::PlantFit)>,
    json: bool,
) -> CliResult<()> {
    if files.is_empty() {
        return Err("give at least one CSV file (see foa identify --help)".into());
    }
    if let Some((_, plant)) = &model_out {
        if *plant == crate::args::PlantFit::TwoByTwo || files.len() != 1 {
            return Err(
                "--out with --frequency-domain writes the channel of one sweep file (--plant channel or both); a 2×2 plant is fitted from two step files".into(),
            );
        }
    }
    if model.trim() != "second-order" {
        return Err(format!(
            "--frequency-domain fits the second-order model only (got --model {model})"
        )
        .into());
    }
    if !matches!(method.trim(), "lm" | "levenberg-marquardt") {
        return Err(format!(
            "--frequency-domain fits by Levenberg–Marquardt only (got --method {method})"
        )
        .into());
    }
    if !(2..=64).contains(&args.segments) {
        return Err("--segments must be from 2 to 64".into());
    }
    if !(0.0..=1.0).contains(&args.min_coherence) {
        return Err("--min-coherence must lie in 0…1".into());
    }
    let opts = SweepOptions {
        output_x: matches!(output, Axis::X),
        input_x: matches!(input, Axis::X),
        segments: args.segments,
        min_coherence: args.min_coherence,
        ..SweepOptions::default()
    };
    let import = ImportOptions {
        length_unit: unit.map(|u| match u {
            Unit::M => LengthUnit::M,
            Unit::Mm => LengthUnit::Mm,
            Unit::Cm => LengthUnit::Cm,
        }),
        raw_m_per_unit,
    };
    let imported = read_experiments(files, &import, json)?;
    let fits: Vec<SweepFit> = imported
        .iter()
        .map(|i| {
            fit_sweep(&i.experiment, &opts)
                .map_err(|e| Failure::Data(format!("{}: {e}", i.path.display())))
        })
        .collect::<CliResult<_>>()?;
    if let Some((path, plant)) = &model_out {
        let exps: Vec<_> = imported.iter().map(|i| i.experiment.clone()).collect();
        let reports: Vec<_> = fits.iter().map(|f| f.report.clone()).collect();
        crate::cmd::identify::write_model(
            &exps,
            &reports,
            sim_core::identify::fit::Method::LevenbergMarquardt,
            sim_core::identify::fit::FitOptions {
                output_x: opts.output_x,
                input_x: opts.input_x,
                ..Default::default()
            },
            *plant,
            path,
            false,
            sim_core::jig::model::Estimator::FrequencyDomain,
        )?;
    }
    if let Some(path) = &residuals_csv {
        let mut out = String::from("model,experiment,time_s,measured_m,fitted_m,residual_m\n");
        for (f, i) in fits.iter().zip(&imported) {
            let r = &f.report;
            for (k, (fit, res)) in r.fitted.iter().zip(&r.residuals).enumerate() {
                out.push_str(&format!(
                    "{},{},{},{},{},{}\n",
                    r.model,
                    r.experiment.replace(',', " "),
                    i.experiment.t_s[k],
                    fit + res,
                    fit,
                    res
                ));
            }
        }
        std::fs::write(path, out).map_err(|e| io_failure(path, e))?;
    }
    if json {
        let doc = serde_json::json!({
            "imports": imported.iter().map(|i| serde_json::json!({
                "file": i.path.display().to_string(),
                "experiment": i.experiment.name,
                "notes": i.report.notes(),
                "report": i.report,
            })).collect::<Vec<_>>(),
            "fits": fits
                .iter()
                .zip(&imported)
                .map(|(f, i)| to_json(f, i.report.notes(), args.etfe_points))
                .collect::<Vec<_>>(),
        });
        crate::common::print_json(&doc)?;
        return Ok(());
    }
    outln!("model second-order, fitted in the frequency domain");
    for f in &fits {
        let r = &f.report;
        outln!(
            "  {}: fₙ = {} Hz, ζ = {}, frequency-domain fit {:.2}% over {} bins \
             ({} pieces of {} samples, {:.4} Hz bins), refined on {} bins of the record's \
             DFT, time-domain fit {:.2}%{}",
            r.experiment,
            r.natural_freq_hz
                .map(|v| format!("{v:.5}"))
                .unwrap_or("—".into()),
            r.damping_ratio
                .map(|v| format!("{v:.5}"))
                .unwrap_or("—".into()),
            f.freq_fit_percent,
            f.bins_used,
            f.etfe.segments,
            f.etfe.segment_samples,
            f.etfe.bin_hz,
            f.record_bins_used,
            r.fit_percent,
            if r.converged { "" } else { " (not converged)" }
        );
        for p in &r.params {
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
    Ok(())
}
