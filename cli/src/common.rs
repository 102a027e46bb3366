//! What the commands share: the output macros, the failure type and its exit status, file
//! reading (size cap, UTF-8 check, the experiment parser with its notes), the JSON form of a
//! fitted parameter, and the loop set-up used by `tune`, `simulate` and `export`.

use crate::args::{DecouplerArg, PlantArgs, StructureArg};
use serde::Serialize;
use sim_core::identify::data::{
    parse_experiment_report, Experiment, ImportOptions, ImportReport, MAX_FILE_BYTES,
};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Writes a line to standard output; a closed pipe ends the command quietly.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($arg)*).map_err($crate::common::stdout_failure)?
    }};
}
pub(crate) use outln;

/// Writes to standard output without a line end.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout(), $($arg)*).map_err($crate::common::stdout_failure)?
    }};
}
pub(crate) use out;

/// Writes a line to standard error, ignoring a closed stream.
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
pub(crate) use errln;

/// Why a command failed, and so its exit status.
#[derive(Debug)]
pub(crate) enum Failure {
    /// Bad arguments: status 2.
    Usage(String),
    /// A file whose content cannot be used: status 3.
    Data(String),
    /// A file that cannot be opened, read or written: status 4.
    Io(String),
    /// Standard output closed by its reader: a quiet status 0.
    ClosedPipe,
}

impl Failure {
    pub(crate) fn status(&self) -> u8 {
        match self {
            Failure::ClosedPipe => 0,
            Failure::Usage(_) => 2,
            Failure::Data(_) => 3,
            Failure::Io(_) => 4,
        }
    }
}

impl From<String> for Failure {
    fn from(message: String) -> Self {
        Failure::Usage(message)
    }
}

impl From<&str> for Failure {
    fn from(message: &str) -> Self {
        Failure::Usage(message.to_string())
    }
}

pub(crate) fn stdout_failure(e: std::io::Error) -> Failure {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Failure::ClosedPipe
    } else {
        Failure::Io(format!("standard output: {e}"))
    }
}

pub(crate) fn io_failure(path: &Path, e: std::io::Error) -> Failure {
    Failure::Io(format!("{}: {e}", path.display()))
}

pub(crate) type CliResult<T> = Result<T, Failure>;

/// Prints `doc` as pretty JSON on standard output (every command's `--json`).
pub(crate) fn print_json(doc: &impl Serialize) -> CliResult<()> {
    outln!(
        "{}",
        serde_json::to_string_pretty(doc).map_err(|e| e.to_string())?
    );
    Ok(())
}

/// The text of a file, read (not judged by its metadata, so a FIFO or /dev/zero is capped
/// too) up to [`MAX_FILE_BYTES`] and checked to be UTF-8.
pub(crate) fn read_text(path: &Path) -> CliResult<String> {
    let file = std::fs::File::open(path).map_err(|e| io_failure(path, e))?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io_failure(path, e))?;
    if bytes.len() > MAX_FILE_BYTES {
        return Err(Failure::Data(format!(
            "{}: larger than {} MiB; refused",
            path.display(),
            MAX_FILE_BYTES / (1024 * 1024)
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let line = bytes[..offset].iter().filter(|b| **b == b'\n').count() + 1;
        let hint = if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
            " (it looks like UTF-16)"
        } else {
            ""
        };
        Failure::Data(format!(
            "{}: not UTF-8 text{hint}: byte 0x{:02X} at byte offset {offset} (line {line}); \
             save the file as UTF-8",
            path.display(),
            bytes.get(offset).copied().unwrap_or(0)
        ))
    })
}

/// One file read: the experiment and the parser's report.
pub(crate) struct Imported {
    pub(crate) path: PathBuf,
    pub(crate) experiment: Experiment,
    pub(crate) report: ImportReport,
}

fn read_experiment(path: &Path, opts: &ImportOptions) -> CliResult<Imported> {
    let text = read_text(path)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let parsed = parse_experiment_report(&text, &name, opts)
        .map_err(|e| Failure::Data(format!("{}: {e}", path.display())))?;
    Ok(Imported {
        path: path.to_path_buf(),
        experiment: parsed.experiment,
        report: parsed.report,
    })
}

/// Reads the files, printing the import notes to standard error unless `quiet` (when the
/// caller puts them in its JSON).
pub(crate) fn read_experiments(
    files: &[PathBuf],
    opts: &ImportOptions,
    quiet: bool,
) -> CliResult<Vec<Imported>> {
    let imported = files
        .iter()
        .map(|f| read_experiment(f, opts))
        .collect::<CliResult<Vec<_>>>()?;
    if !quiet {
        for imp in &imported {
            for note in imp.report.notes() {
                errln!("{}: {note}", imp.path.display());
            }
        }
    }
    Ok(imported)
}

#[derive(Serialize)]
pub(crate) struct ParamJson<'a> {
    name: &'a str,
    /// What a person reads (meaning, symbol, unit).
    label: &'a str,
    value: f64,
    std_err: Option<f64>,
    ci95_low: Option<f64>,
    ci95_high: Option<f64>,
}

impl<'a> From<&'a sim_core::numerics::optimise::ParamEstimate> for ParamJson<'a> {
    fn from(p: &'a sim_core::numerics::optimise::ParamEstimate) -> Self {
        ParamJson {
            name: &p.name,
            label: sim_core::identify::models::ModelKind::param_label(&p.name),
            value: p.value,
            std_err: p.std_err,
            ci95_low: p.ci95.map(|c| c.0),
            ci95_high: p.ci95.map(|c| c.1),
        }
    }
}

pub(crate) fn four_numbers(text: &str) -> CliResult<Vec<f64>> {
    let v: Vec<f64> = text
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| Failure::Usage(format!("'{p}' is not a number")))
        })
        .collect::<CliResult<_>>()?;
    if v.len() != 4 || v.iter().any(|x| !x.is_finite()) {
        return Err(Failure::Usage(format!(
            "expected four finite comma-separated numbers, got '{text}'"
        )));
    }
    Ok(v)
}

/// The jig of a command: the model file's (with the decoupler it names, if any), or the
/// preset's.
pub(crate) fn jig_model(
    plant: &PlantArgs,
) -> CliResult<(
    sim_core::jig::JigModel,
    Option<sim_core::jig::DecouplerChoice>,
)> {
    match &plant.model {
        Some(path) => {
            let text = read_text(path)?;
            let f = sim_core::jig::ModelFile::from_json(&text)
                .map_err(|e| Failure::Data(format!("{}: {e}", path.display())))?;
            Ok((f.model, f.decoupler))
        }
        None => {
            let (m, _) = sim_core::jig::JigModel::preset(plant.preset.id());
            Ok((m, None))
        }
    }
}

/// The loop template of a command (Table 5.6's first controller on both axes): the jig of
/// `plant` with the decoupler asked for, else the model file's, else eq 5.13 as printed. A
/// physical string has uncoupled axes: no decoupler.
pub(crate) fn template(
    plant: &PlantArgs,
    decoupler: Option<DecouplerArg>,
) -> CliResult<sim_core::control::closed_loop::ThesisLoop> {
    Ok(loop_setup(plant, decoupler)?.0)
}

/// [`template`] with the jig's model it came from (its bias current, driver limit and
/// sensor set the operating point of a search or a run, as in the page).
/// The jig model of `plant` and the decoupler a command uses on it: none for a physical
/// plant, else the flag's, else the model file's, else eq 5.13 as printed.
pub(crate) fn model_and_decoupler(
    plant: &PlantArgs,
    decoupler: Option<DecouplerArg>,
) -> CliResult<(sim_core::jig::JigModel, sim_core::jig::DecouplerChoice)> {
    use sim_core::jig::{DecouplerChoice, PlantKind};
    let (jig, from_file) = jig_model(plant)?;
    let choice = match (jig.plant, decoupler) {
        (PlantKind::Physical, _) => DecouplerChoice::None,
        (_, Some(DecouplerArg::Printed)) => DecouplerChoice::Printed,
        (_, Some(DecouplerArg::Simple)) => DecouplerChoice::Simple,
        (_, Some(DecouplerArg::None)) => DecouplerChoice::None,
        (_, None) => from_file.unwrap_or(DecouplerChoice::Printed),
    };
    Ok((jig, choice))
}

pub(crate) fn loop_setup(
    plant: &PlantArgs,
    decoupler: Option<DecouplerArg>,
) -> CliResult<(
    sim_core::control::closed_loop::ThesisLoop,
    sim_core::jig::JigModel,
)> {
    let (jig, choice) = model_and_decoupler(plant, decoupler)?;
    let c = sim_core::control::thesis_table_5_6()[0].controller;
    let lp = jig.thesis_loop(choice, c).map_err(|e| match &plant.model {
        Some(path) => Failure::Data(format!("{}: {e}", path.display())),
        None => Failure::Data(e.to_string()),
    })?;
    Ok((lp, jig))
}

pub(crate) fn structure_of(s: StructureArg) -> sim_core::control::tune::Structure {
    match s {
        StructureArg::LeadLag => sim_core::control::tune::Structure::LeadLag,
        StructureArg::Pid => sim_core::control::tune::Structure::Pid,
    }
}

pub(crate) fn print_evaluation(
    ev: &sim_core::control::tune::Evaluation,
    names: [&str; 4],
) -> CliResult<()> {
    for (n, v) in names.iter().zip(&ev.theta) {
        outln!("  {n:<14} {v:>14.6}");
    }
    outln!("  stable         {}", ev.stable);
    if !ev.stable {
        let worst = ev.poles.iter().map(|p| p.re).fold(f64::MIN, f64::max);
        outln!("  (a closed-loop pole at Re s = {worst:+.4} /s)");
        return Ok(());
    }
    outln!("  cost           {:.6e}", ev.cost);
    match ev.instrument_band_hz {
        Some(b) if b > 0.0 => outln!("  instrument     reads within ±3 dB up to {b:.4} Hz"),
        Some(_) => outln!("  instrument     reads more than 3 dB off at DC"),
        None => {}
    }
    outln!(
        "  settling (2%)  {}",
        ev.settling_time_s
            .map(|t| format!("{t:.4} s"))
            .unwrap_or("not within the horizon".into())
    );
    outln!(
        "  overshoot      {}",
        ev.overshoot_pct
            .map(|o| format!("{o:.1} %"))
            .unwrap_or("—".into())
    );
    outln!(
        "  peak deflection {:.3} mm{}",
        ev.peak_deflection_m * 1e3,
        if ev.leaves_aperture {
            " (leaves the aperture)"
        } else {
            ""
        }
    );
    outln!("  steady state   {:.4} mm", ev.steady_state_error_m * 1e3);
    outln!(
        "  peak current   {:.4} A, peak coil voltage {:.3} V",
        ev.peak_current_a,
        ev.peak_voltage_v
    );
    outln!(
        "  implied accel  {:.4} m/s² (eq 1.2)",
        ev.implied_accel_m_s2
    );
    Ok(())
}
