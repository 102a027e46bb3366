//! `foa robust`: Monte Carlo over an identified model's fit uncertainty for one controller.

use crate::args::{DecouplerArg, PlantArgs, StructureArg};
use crate::common::{four_numbers, model_and_decoupler, outln, structure_of, CliResult, Failure};
use sim_core::control::robust::{robust, RobustOptions, Spread};

pub(crate) fn run(
    controller: &str,
    structure: StructureArg,
    decoupler: Option<DecouplerArg>,
    plant: &PlantArgs,
    (draws, seed): (usize, u64),
    json: bool,
) -> CliResult<()> {
    let theta = four_numbers(controller)?;
    let structure = structure_of(structure);
    let (model, choice) = model_and_decoupler(plant, decoupler)?;
    let c = structure.controller(&theta).map_err(|e| e.to_string())?;
    let opts = RobustOptions {
        draws,
        seed,
        ..RobustOptions::default()
    };
    let r = robust(&model, choice, c, &opts).map_err(|e| Failure::Data(e.to_string()))?;
    if json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    let names: Vec<&str> = r.channels.iter().map(|c| c.name()).collect();
    outln!(
        "{} draws of {} from the fit's covariance (seed {seed}): stable in {} (P(stable) = {:.3}), {} not a string",
        r.draws,
        names.join(", "),
        r.stable_draws,
        r.p_stable,
        r.non_physical_draws
    );
    let row = |name: &str, s: &Option<Spread>, unit: &str, worst_is: &str| match s {
        Some(s) => format!(
            "  {name}: worst {}{unit}, {worst_is} {}{unit}, median {}{unit}",
            fmt(s.worst),
            fmt(s.p05),
            fmt(s.median)
        ),
        None => format!("  {name}: no stable draw"),
    };
    outln!("X loop over the stable draws:");
    outln!(
        "{}",
        row("gain margin", &r.gain_margin_db, " dB", "5th percentile")
    );
    outln!(
        "{}",
        row("phase margin", &r.phase_margin_deg, "°", "5th percentile")
    );
    outln!(
        "{}",
        row(
            "balanced disk margin α",
            &r.disk_alpha,
            "",
            "5th percentile"
        )
    );
    outln!("{}", row("Ms = ‖S‖∞", &r.ms, "", "95th percentile"));
    if let (Some(k), Some(t_end)) = (
        r.fan
            .median
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map(|(k, _)| k),
        r.fan.x.last(),
    ) {
        outln!(
            "X deflection after the disturbance (0…{t_end} s): largest median {} mm at {} s, 5–95 % band there {}…{} mm",
            fmt(r.fan.median[k] * 1e3),
            fmt(r.fan.x[k]),
            fmt(r.fan.p05[k] * 1e3),
            fmt(r.fan.p95[k] * 1e3)
        );
    }
    if let Some(b) = r.bandwidth_hz {
        outln!(
            "accelerometer bandwidth: worst {} Hz, 5th percentile {} Hz, median {} Hz",
            fmt(b.worst),
            fmt(b.p05),
            fmt(b.median)
        );
    }
    Ok(())
}

fn fmt(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "∞".into()
    }
}
