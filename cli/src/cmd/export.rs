//! `foa export`: the loop's controller discretised at a sample rate, the sampled-data loop
//! evaluated beside the continuous one, and the controller written as C (optionally Q15), Rust
//! or a python-control script.

use crate::args::{DecouplerArg, FixedArg, FormatArg, MethodArg, PlantArgs, StructureArg};
use crate::common::{errln, four_numbers, io_failure, outln, structure_of, template, CliResult};
use std::path::Path;

fn write_file(path: &Path, text: &str) -> CliResult<()> {
    std::fs::write(path, text).map_err(|e| io_failure(path, e))
}

fn fmt_margin(m: &sim_core::Margins) -> String {
    let gm = 20.0 * m.gain_margin.log10();
    format!(
        "GM {} dB, PM {} at {}",
        if gm.is_finite() {
            format!("{gm:.2}")
        } else {
            "∞".into()
        },
        if m.phase_margin_deg.is_finite() {
            format!("{:.2}°", m.phase_margin_deg)
        } else {
            "∞".into()
        },
        m.phase_margin_omega_rad_s
            .map(|w| format!("{:.3} Hz", w / (2.0 * std::f64::consts::PI)))
            .unwrap_or("—".into())
    )
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn run(
    controller: &str,
    structure: StructureArg,
    plant: &PlantArgs,
    decoupler: Option<DecouplerArg>,
    rate_hz: f64,
    method: MethodArg,
    prewarp_hz: Option<f64>,
    format: FormatArg,
    fixed: FixedArg,
    coefficient_bits: u32,
    full_scales: (f64, f64),
    prefix: &str,
    horizon_s: f64,
    out: &Path,
    json: bool,
) -> CliResult<()> {
    use sim_core::control::closed_loop::SampledDataOptions;
    use sim_core::control::digital::{CoefficientWord, Discretisation, Q15Controller};
    use sim_core::control::export::{c_files, python_script, rust_snippet, ExportInput};
    let theta = four_numbers(controller)?;
    let c = structure_of(structure)
        .controller(&theta)
        .map_err(|e| e.to_string())?;
    let method = match (method, prewarp_hz) {
        (MethodArg::Tustin, p) => Discretisation::Tustin { prewarp_hz: p },
        (MethodArg::Zoh, None) => Discretisation::Zoh,
        (MethodArg::Zoh, Some(_)) => return Err("--prewarp-hz goes with --method tustin".into()),
    };
    let word = match coefficient_bits {
        16 => CoefficientWord::I16,
        32 => CoefficientWord::I32,
        _ => return Err("--coefficient-bits must be 16 or 32".into()),
    };
    let mut lp = template(plant, decoupler)?;
    lp.controllers = [c, c];
    let report = lp
        .sampled_data(&SampledDataOptions {
            rate_hz,
            method,
            horizon_s,
        })
        .map_err(|e| e.to_string())?;
    let q15 = match (fixed, format) {
        (FixedArg::Q15, FormatArg::C) => {
            let [cx, cy] = &report.controllers;
            Some([
                Q15Controller::new(cx, full_scales.0, full_scales.1, word)
                    .map_err(|e| e.to_string())?,
                Q15Controller::new(cy, full_scales.0, full_scales.1, word)
                    .map_err(|e| e.to_string())?,
            ])
        }
        _ => None,
    };
    let q15_reports = match &q15 {
        Some([qx, qy]) => Some([
            qx.report(&report.controllers[0], None)
                .map_err(|e| e.to_string())?,
            qy.report(&report.controllers[1], None)
                .map_err(|e| e.to_string())?,
        ]),
        None => None,
    };
    let input = ExportInput {
        prefix,
        controllers: &report.controllers,
        q15: q15.as_ref(),
        decoupler: lp.decoupler,
    };
    let mut written = vec![out.to_path_buf()];
    match format {
        FormatArg::C => {
            let header_path = out.with_extension("h");
            if header_path == out {
                return Err(
                    "--out for C must not end in .h (the header is written beside it)".into(),
                );
            }
            let header_name = header_path
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default();
            let files = c_files(&input, &header_name).map_err(|e| e.to_string())?;
            write_file(out, &files.source)?;
            write_file(&header_path, &files.header)?;
            written.push(header_path);
        }
        FormatArg::Rust => write_file(out, &rust_snippet(&input).map_err(|e| e.to_string())?)?,
        FormatArg::Python => write_file(
            out,
            &python_script(&lp, rate_hz, method, horizon_s).map_err(|e| e.to_string())?,
        )?,
    }
    for w in &report.warnings {
        errln!("warning: {}", w.message());
    }
    if json {
        let doc = serde_json::json!({
            "written": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "report": report,
            "warnings": report.warnings.iter().map(|w| w.message()).collect::<Vec<_>>(),
            "q15": q15_reports,
        });
        crate::common::print_json(&doc)?;
        return Ok(());
    }
    outln!("{} at {} Hz:", method.label(), rate_hz);
    for (axis, d) in ["X", "Y"].iter().zip(&report.controllers) {
        outln!(
            "  {axis}: b = [{}], a = [{}]",
            d.b.iter()
                .map(|v| format!("{v:.10e}"))
                .collect::<Vec<_>>()
                .join(", "),
            d.a.iter()
                .map(|v| format!("{v:.10e}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    for (name, f) in [
        ("continuous", &report.continuous),
        ("sampled", &report.sampled),
    ] {
        outln!(
            "{name:<10} stable {:<5}  X: {}  Y: {}  settling (X, 2%) {}",
            f.stable,
            fmt_margin(&f.margins[0]),
            fmt_margin(&f.margins[1]),
            f.settling_time_s
                .map(|t| format!("{t:.3} s"))
                .unwrap_or("—".into())
        );
    }
    if let Some(rs) = &q15_reports {
        for (axis, r) in ["X", "Y"].iter().zip(rs) {
            outln!(
                "Q15 {axis} ({}-bit coefficients, 2^-{}): worst coefficient error {:.3e}, DC gain {:.6} vs {:.6} A/m, step of {:.4} mm: max error {:.3e} A ({:.2} % of its peak){}",
                r.word.bits(),
                r.frac_bits,
                r.worst_coefficient_error,
                r.dc_gain_fixed_a_per_m,
                r.dc_gain_float_a_per_m,
                r.step_amplitude_m * 1e3,
                r.max_step_error_a,
                r.max_step_error_relative * 100.0,
                if r.quantised_poles_stable { "" } else { ", QUANTISED POLES UNSTABLE" }
            );
        }
    }
    for w in &written {
        outln!("wrote {}", w.display());
    }
    Ok(())
}
