//! Sine sweeps: `foa generate --kind sweep` and `foa identify --frequency-domain`.

use super::{
    io_failure, read_experiments, stdout_failure, Axis, CliResult, Failure, ParamJson, Unit,
};
use clap::Args;
use serde::Serialize;
use sim_core::identify::data::{Experiment, ImportOptions, LengthUnit, SampleGrid};
use sim_core::identify::sweep::{fit_sweep, SweepFit, SweepOptions};
use sim_core::jig::virtual_jig::{Excitation, Jig};
use std::io::Write;
use std::path::PathBuf;

/// The sweep's band (`generate --kind sweep`).
#[derive(Args, Clone, Copy)]
pub(crate) struct SweepArgs {
    /// A sweep's start frequency, Hz.
    #[arg(long, default_value_t = 0.2)]
    f0_hz: f64,
    /// A sweep's end frequency, Hz (below the sensor's 50 Hz Nyquist frequency).
    #[arg(long, default_value_t = 10.0)]
    f1_hz: f64,
}

/// Identification in the frequency domain (`identify --frequency-domain`).
#[derive(Args, Clone, Copy)]
pub(crate) struct FrequencyArgs {
    /// Fit the second-order model to the frequency response estimated from the record
    /// (Welch ETFE with a Hann window, and coherence): for sweeps.
    #[arg(long)]
    pub(crate) frequency_domain: bool,
    /// With --frequency-domain --json: every ETFE point (frequency, magnitude, phase,
    /// coherence, used; the fitted model there, and the fitted model through the same
    /// estimator, which is what the fit compared with the point).
    #[arg(long, requires = "frequency_domain")]
    etfe_points: bool,
    /// With --frequency-domain: Welch averages asked for (2 to 64).
    #[arg(long, default_value_t = 4, requires = "frequency_domain")]
    segments: usize,
    /// With --frequency-domain: bins of lower coherence γ² (0…1) are not fitted.
    #[arg(long, default_value_t = 0.8, requires = "frequency_domain")]
    min_coherence: f64,
}

/// A logarithmic sweep on one coil pair, `hold_s` long (the record less 10 s of ring-down
/// by default).
pub(crate) fn generate(
    jig: &Jig,
    axis_x: bool,
    level_a: f64,
    hold_s: Option<f64>,
    band: SweepArgs,
    duration_s: f64,
) -> CliResult<Experiment> {
    let length_s = hold_s.unwrap_or(if duration_s > 20.0 {
        duration_s - 10.0
    } else {
        duration_s
    });
    let tag = if axis_x { "X" } else { "Y" };
    jig.run(
        &format!(
            "{tag} sweep {level_a} A {} to {} Hz",
            band.f0_hz, band.f1_hz
        ),
        axis_x,
        Excitation::Chirp {
            level_a,
            f0_hz: band.f0_hz,
            f1_hz: band.f1_hz,
            duration_s: length_s,
        },
        duration_s,
    )
    .map_err(|e| Failure::Usage(e.to_string()))
}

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
    model: &'a str,
    experiment: &'a str,
    method: &'static str,
    domain: &'static str,
    natural_freq_hz: Option<f64>,
    damping_ratio: Option<f64>,
    eigenvalue: Option<(f64, f64)>,
    parameters: Vec<ParamJson<'a>>,
    freq_fit_percent: f64,
    bins_used: usize,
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
pub(crate) fn identify(
    files: &[PathBuf],
    model: &str,
    method: &str,
    (output, input): (Axis, Axis),
    unit: Option<Unit>,
    raw_m_per_unit: f64,
    residuals_csv: Option<PathBuf>,
    args: &FrequencyArgs,
    json: bool,
) -> CliResult<()> {
    if files.is_empty() {
        return Err("give at least one CSV file (see foa identify --help)".into());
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
        outln!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    outln!("model second-order, fitted in the frequency domain");
    for f in &fits {
        let r = &f.report;
        outln!(
            "  {}: fₙ = {} Hz, ζ = {}, frequency-domain fit {:.2}% over {} bins \
             ({} pieces of {} samples, {:.4} Hz bins), time-domain fit {:.2}%{}",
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
            r.fit_percent,
            if r.converged { "" } else { " (not converged)" }
        );
        for p in &r.params {
            let ci = p
                .ci95
                .map(|(a, b)| format!("[{a:.6e}, {b:.6e}]"))
                .unwrap_or("—".into());
            outln!("    {:<28} {:>14.6e}  95% CI {ci}", p.name, p.value);
        }
    }
    Ok(())
}
