//! `foa model`: a preset written as a model file (docs/model-file.md), with the decoupler it
//! comes with: the format `--model` reads and the model panel loads and exports.

use crate::args::PresetArg;
use crate::common::{io_failure, outln, CliResult};
use std::path::PathBuf;

pub(crate) fn run(preset: PresetArg, out: Option<PathBuf>) -> CliResult<()> {
    let (model, decoupler) = sim_core::jig::JigModel::preset(preset.id());
    let file = sim_core::jig::ModelFile {
        decoupler: Some(decoupler),
        ..sim_core::jig::ModelFile::new(model)
    };
    let text = file.to_json().map_err(|e| e.to_string())?;
    match out {
        Some(path) => std::fs::write(&path, text + "\n").map_err(|e| io_failure(&path, e)),
        None => {
            outln!("{text}");
            Ok(())
        }
    }
}
