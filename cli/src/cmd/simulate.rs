//! `foa simulate`: one controller in the loop, its linear metrics and the sampled-data run
//! (saturation, quantisation, aperture loss).

use crate::args::{DecouplerArg, PlantArgs, StructureArg};
use crate::common::{four_numbers, loop_setup, outln, print_evaluation, structure_of, CliResult};

pub(crate) fn run(
    controller: &str,
    structure: StructureArg,
    duration_s: f64,
    disturbance: (f64, f64),
    decoupler: Option<DecouplerArg>,
    plant: &PlantArgs,
    json: bool,
) -> CliResult<()> {
    let theta = four_numbers(controller)?;
    let structure = structure_of(structure);
    let (lp, model) = loop_setup(plant, decoupler)?;
    let spec = sim_core::control::tune::TuneSpec {
        structure,
        horizon_s: duration_s,
        disturbance_n: disturbance,
        bias_a: model.bias_current_a,
        max_current_a: model.driver_max_current_a,
        ..sim_core::control::tune::TuneSpec::default()
    };
    let tuner = sim_core::control::tune::Tuner::new(lp.clone(), spec).map_err(|e| e.to_string())?;
    let ev = tuner.evaluate(&theta).map_err(|e| e.to_string())?;
    let mut nl = lp;
    let c = structure.controller(&theta).map_err(|e| e.to_string())?;
    nl.controllers = [c, c];
    let run = nl
        .run(&sim_core::control::closed_loop::RunOptions {
            duration_s,
            disturbance_n: disturbance,
            bias_a: model.bias_current_a,
            driver: sim_core::physics::electromagnet::Driver {
                max_current_a: model.driver_max_current_a,
                ..Default::default()
            },
            sensor: model.sensor,
            ..sim_core::control::closed_loop::RunOptions::default()
        })
        .map_err(|e| e.to_string())?;
    let peak = run
        .x_m
        .iter()
        .chain(&run.y_m)
        .fold(0.0f64, |a, v| a.max(v.abs()));
    if json {
        let doc = serde_json::json!({
            "linear": ev,
            "sampled": {
                "samples": run.samples,
                "saturated_samples": run.saturated_samples,
                "lost_samples": run.lost_samples,
                "first_lost_s": run.first_lost_s,
                "peak_deflection_m": peak,
                "final_x_m": run.x_m.last(),
                "final_y_m": run.y_m.last(),
            }
        });
        crate::common::print_json(&doc)?;
        return Ok(());
    }
    outln!("linear loop:");
    print_evaluation(&ev, structure.names())?;
    outln!(
        "sampled-data run ({} samples at 100 Hz, drivers clip at ±1 A):",
        run.samples
    );
    outln!(
        "  saturated samples {}, LED lost {}{}",
        run.saturated_samples,
        run.lost_samples,
        run.first_lost_s
            .map(|t| format!(" (first at {t:.2} s)"))
            .unwrap_or_default()
    );
    outln!("  peak deflection {:.3} mm", peak * 1e3);
    Ok(())
}
