//! `foa force-law`: the force-versus-current law from the static deflections of step
//! experiments (eq 3.31), judged by eq 5.11.

use crate::args::Axis;
use crate::common::{outln, read_experiments, CliResult, Failure};
use sim_core::identify::data::{Experiment, ImportOptions};
use std::path::PathBuf;

pub(crate) fn run(files: &[PathBuf], axis: Axis, json: bool) -> CliResult<()> {
    let opts = ImportOptions::default();
    let exps: Vec<Experiment> = read_experiments(files, &opts, false)?
        .into_iter()
        .map(|i| i.experiment)
        .collect();
    let props = sim_core::physics::beam::BeamProperties::thesis_table_5_1();
    let law = sim_core::identify::fit::fit_force_law(&exps, matches!(axis, Axis::X), &props)
        .map_err(|e| Failure::Data(e.to_string()))?;
    if json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&law).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    outln!("current (A)   force (N)");
    for (i, f) in law.current_a.iter().zip(&law.force_n) {
        outln!("{i:>10.4}   {f:>10.6}");
    }
    outln!(
        "F = {:.6} N/A · i + {:.6} N, normalised error (eq 5.11) {:.4}",
        law.slope_n_per_a,
        law.offset_n,
        law.normalised_error
    );
    Ok(())
}
