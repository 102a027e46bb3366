//! `foa generate`: synthetic experiments from a plant model through the position sensor
//! (steps, pulses, nine levels, logarithmic sine sweeps).

use crate::args::{Axis, Kind, PlantArgs, SweepArgs};
use crate::common::{io_failure, out, CliResult, Failure};
use sim_core::identify::data::Experiment;
use sim_core::jig::virtual_jig::{Excitation, Jig};
use std::path::PathBuf;

#[allow(clippy::too_many_arguments)]
pub(crate) fn run(
    plant: &PlantArgs,
    kind: Kind,
    axis: Axis,
    level_a: Option<f64>,
    hold_s: Option<f64>,
    sweep: SweepArgs,
    duration_s: f64,
    noise_mm: f64,
    seed: u64,
    out: Option<PathBuf>,
) -> CliResult<()> {
    if !(noise_mm.is_finite() && noise_mm >= 0.0) {
        return Err("--noise-mm must be ≥ 0".into());
    }
    let (model, _) = crate::common::jig_model(plant)?;
    let jig = Jig::from_model(&model, noise_mm * 1e-3, seed).map_err(|e| e.to_string())?;
    let x = matches!(axis, Axis::X);
    let tag = if x { "X" } else { "Y" };
    let level_a = level_a.unwrap_or(match kind {
        Kind::Sweep if sweep.resonance_hz.is_some() => 0.01,
        Kind::Sweep => 0.05,
        _ => 0.2,
    });
    let exps = match kind {
        Kind::Sweep => vec![sweep_experiment(
            &jig, x, level_a, hold_s, sweep, duration_s,
        )?],
        Kind::Step => vec![jig
            .run(
                &format!("{tag} step {level_a} A"),
                x,
                Excitation::Step {
                    level_a,
                    hold_s: hold_s.unwrap_or(30.0),
                },
                duration_s,
            )
            .map_err(|e| e.to_string())?],
        Kind::Pulse => vec![jig
            .run(
                &format!("{tag} pulse {level_a} A"),
                x,
                Excitation::Pulse {
                    level_a,
                    width_s: hold_s.unwrap_or(0.1),
                },
                duration_s,
            )
            .map_err(|e| e.to_string())?],
        Kind::Levels => jig
            .levels(x, level_a, hold_s.unwrap_or(20.0), duration_s)
            .map_err(|e| e.to_string())?,
    };
    match (out, exps.len()) {
        (None, 1) => out!("{}", exps[0].to_csv()),
        (None, _) => return Err("levels write nine files: give --out DIR".into()),
        (Some(path), 1) => {
            std::fs::write(&path, exps[0].to_csv()).map_err(|e| io_failure(&path, e))?
        }
        (Some(dir), _) => {
            std::fs::create_dir_all(&dir).map_err(|e| io_failure(&dir, e))?;
            for (k, e) in exps.iter().enumerate() {
                let p = dir.join(format!("{}-level-{}.csv", tag.to_lowercase(), k + 1));
                std::fs::write(&p, e.to_csv()).map_err(|e| io_failure(&p, e))?;
            }
        }
    }
    Ok(())
}

/// A logarithmic sweep on one coil pair, `hold_s` long (the record less 10 s of ring-down
/// by default).
fn sweep_experiment(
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
            "{tag} {}sweep {level_a} A {} to {} Hz",
            if band.resonance_hz.is_some() {
                "shaped "
            } else {
                ""
            },
            band.f0_hz,
            band.f1_hz
        ),
        axis_x,
        match (band.resonance_hz, band.damping_ratio) {
            (Some(resonance_hz), Some(damping_ratio)) => Excitation::ShapedChirp {
                level_a,
                max_a: band.max_a,
                f0_hz: band.f0_hz,
                f1_hz: band.f1_hz,
                duration_s: length_s,
                resonance_hz,
                damping_ratio,
            },
            _ => Excitation::Chirp {
                level_a,
                f0_hz: band.f0_hz,
                f1_hz: band.f1_hz,
                duration_s: length_s,
            },
        },
        duration_s,
    )
    .map_err(|e| Failure::Usage(e.to_string()))
}
