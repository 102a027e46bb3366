//! `foa tune`: the controller of the two-axis loop tuned for one cost, or for all five beside
//! the printed Table 5.6 (`--compare`).

use crate::args::{CostArg, DecouplerArg, PlantArgs, StructureArg};
use crate::common::{
    errln, four_numbers, loop_setup, outln, print_evaluation, structure_of, CliResult, Failure,
};

#[allow(clippy::too_many_arguments)]
pub(crate) fn run(
    cost: CostArg,
    structure: StructureArg,
    start: &str,
    restarts: usize,
    seed: u64,
    horizon_s: f64,
    disturbance: (f64, f64),
    penalties: (f64, f64),
    decoupler: Option<DecouplerArg>,
    plant: &PlantArgs,
    compare: bool,
    tradeoff: Option<&str>,
    robust_draws: Option<(usize, f64)>,
    max_iterations: usize,
    progress: bool,
    json: bool,
) -> CliResult<()> {
    use sim_core::control::CostKind;
    let theta0 = four_numbers(start)?;
    let (lp, model) = loop_setup(plant, decoupler)?;
    let spec = sim_core::control::tune::TuneSpec {
        bias_a: model.bias_current_a,
        max_current_a: model.driver_max_current_a,
        band_limit_hz: model.sensor.sample_rate_hz / 10.0,
        cost: match cost {
            CostArg::Ise => CostKind::Ise,
            CostArg::Iae => CostKind::Iae,
            CostArg::Itse => CostKind::Itse,
            CostArg::Itae => CostKind::Itae,
            CostArg::Hinf => CostKind::Hinf,
            CostArg::Bandwidth => CostKind::Bandwidth,
        },
        structure: structure_of(structure),
        horizon_s,
        disturbance_n: disturbance,
        current_penalty: penalties.0,
        aperture_penalty: penalties.1,
        max_iterations,
        ..sim_core::control::tune::TuneSpec::default()
    };
    if let Some((draws, quantile)) = robust_draws {
        let (jig, choice) = crate::common::model_and_decoupler(plant, decoupler)?;
        let opts = sim_core::control::robust::RobustTuneOptions {
            draws,
            seed,
            quantile,
        };
        return run_robust(&jig, choice, spec, &opts, &theta0, progress, json);
    }
    if let Some(limits) = tradeoff {
        return run_tradeoff(&lp, spec, &theta0, limits, progress, json);
    }
    if compare {
        let rows =
            sim_core::control::tune::table_5_6(&lp, &theta0, spec).map_err(|e| e.to_string())?;
        if json {
            outln!(
                "{}",
                serde_json::to_string_pretty(&rows).map_err(|e| e.to_string())?
            );
            return Ok(());
        }
        outln!(
            "{:<6} {:>44} {:>12} {:>12} | {:>44} {:>12} {:>12}",
            "cost",
            "printed α₁…α₄",
            "cost",
            "t_s (s)",
            "tuned here",
            "cost",
            "t_s (s)"
        );
        for r in &rows {
            let fmt = |e: &sim_core::control::tune::Evaluation| {
                (
                    e.theta
                        .iter()
                        .map(|v| format!("{v:.3}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    if e.stable {
                        format!("{:.4e}", e.cost)
                    } else {
                        "unstable".into()
                    },
                    e.settling_time_s
                        .map(|t| format!("{t:.3}"))
                        .unwrap_or("—".into()),
                )
            };
            let (p, q) = (fmt(&r.printed), fmt(&r.tuned));
            outln!(
                "{:<6} {:>44} {:>12} {:>12} | {:>44} {:>12} {:>12}   (printed t_s {:.4})",
                format!("{:?}", r.cost),
                p.0,
                p.1,
                p.2,
                q.0,
                q.1,
                q.2,
                r.printed_settling_time_s
            );
        }
        return Ok(());
    }
    let mut tuner = sim_core::control::tune::Tuner::new(lp, spec).map_err(|e| e.to_string())?;
    let t0 = std::time::Instant::now();
    let result = tuner
        .tune(&theta0, restarts, seed, |p| {
            if progress {
                errln!(
                    "start {} iteration {:>4}: best cost {:.6e}",
                    p.start,
                    p.iteration,
                    p.best_cost
                );
            }
            sim_core::numerics::optimise::Flow::Continue
        })
        .map_err(|e| e.to_string())?;
    let elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    if json {
        let doc = serde_json::json!({
            "cost_kind": format!("{:?}", spec.cost).to_lowercase(),
            "elapsed_ms": elapsed_ms,
            "evaluations": result.evaluations,
            "iterations": result.iterations,
            "best": result.best,
        });
        crate::common::print_json(&doc)?;
        return Ok(());
    }
    outln!(
        "{:?} tuned in {:.0} ms ({} evaluations, {} iterations):",
        spec.cost,
        elapsed_ms,
        result.evaluations,
        result.iterations
    );
    print_evaluation(&result.best, spec.structure.names())?;
    Ok(())
}

/// `--tradeoff`: the widest band under each current limit.
fn run_tradeoff(
    lp: &sim_core::control::closed_loop::ThesisLoop,
    spec: sim_core::control::tune::TuneSpec,
    theta0: &[f64],
    limits: &str,
    progress: bool,
    json: bool,
) -> CliResult<()> {
    let limits_a = limits
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| Failure::Usage(format!("'{p}' is not a positive current in A")))
        })
        .collect::<CliResult<Vec<f64>>>()?;
    let t0 = std::time::Instant::now();
    let points =
        sim_core::control::tune::bandwidth_tradeoff(lp, spec, theta0, &limits_a, |k, p| {
            if progress {
                errln!(
                    "limit {} iteration {:>4}: best cost {:.6e}",
                    k,
                    p.iteration,
                    p.best_cost
                );
            }
            sim_core::numerics::optimise::Flow::Continue
        })
        .map_err(|e| e.to_string())?;
    let elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    if json {
        let doc = serde_json::json!({
            "cost_kind": "bandwidth",
            "elapsed_ms": elapsed_ms,
            "points": points,
        });
        crate::common::print_json(&doc)?;
        return Ok(());
    }
    outln!(
        "The instrument's trade-off ({} limits in {:.0} ms): the band over which the X reading \
         stays within ±3 dB, tuned under each drivers' current limit",
        points.len(),
        elapsed_ms
    );
    outln!(
        "{:>10} {:>12} {:>14} {:>16}   controller",
        "limit (A)",
        "band (Hz)",
        "peak coil (A)",
        "peak tip (mm)"
    );
    for p in &points {
        outln!(
            "{:>10.3} {:>12} {:>14.4} {:>16.3}   {}",
            p.max_current_a,
            p.band_hz
                .map(|b| format!("{b:.4}"))
                .unwrap_or_else(|| "infeasible".into()),
            p.best.peak_current_a,
            p.best.peak_deflection_m * 1e3,
            p.best
                .theta
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(",")
        );
    }
    Ok(())
}

/// `--robust-draws`: the cost's quantile over draws of the model's fit, minimised.
fn run_robust(
    jig: &sim_core::jig::JigModel,
    choice: sim_core::jig::DecouplerChoice,
    spec: sim_core::control::tune::TuneSpec,
    opts: &sim_core::control::robust::RobustTuneOptions,
    theta0: &[f64],
    progress: bool,
    json: bool,
) -> CliResult<()> {
    struct Progress(bool);
    impl sim_core::numerics::optimise::Observer for Progress {
        fn observe(
            &mut self,
            iteration: usize,
            cost: f64,
            _: &[f64],
        ) -> sim_core::numerics::optimise::Flow {
            if self.0 {
                errln!("iteration {iteration:>4}: best quantile cost {cost:.6e} (normalised)");
            }
            sim_core::numerics::optimise::Flow::Continue
        }
    }
    let t0 = std::time::Instant::now();
    let r = sim_core::control::robust::robust_tune(
        jig,
        choice,
        spec,
        opts,
        theta0,
        &mut Progress(progress),
    )
    .map_err(|e| Failure::Data(e.to_string()))?;
    let elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    if json {
        let doc = serde_json::json!({
            "cost_kind": spec.cost.id(),
            "quantile": opts.quantile,
            "draws": opts.draws,
            "seed": opts.seed,
            "elapsed_ms": elapsed_ms,
            "result": r,
        });
        crate::common::print_json(&doc)?;
        return Ok(());
    }
    outln!(
        "{} tuned for its {:.0}th percentile over {} draws of the fit in {:.0} ms: {:.6e} (from {:.6e}), stable in {:.1} % of the draws; on the nominal model:",
        spec.cost.label(),
        100.0 * opts.quantile,
        r.draws_used,
        elapsed_ms,
        r.quantile_cost,
        r.start_quantile_cost,
        100.0 * r.p_stable
    );
    print_evaluation(&r.nominal, spec.structure.names())?;
    Ok(())
}
