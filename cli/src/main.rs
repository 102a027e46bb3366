//! `foa`: FOA Lab on the command line, over the same sim-core API as the browser app.
//! `foa export` takes the loop's controller to the bench (C, Rust, python-control).
//!
//! Every failure is a message on standard error and an exit status, never a panic:
//! - 0: success, also when standard output is closed early (`foa … | head`);
//! - 2: usage: an unknown option or a bad argument value (clap's status for its own errors);
//! - 3: data: a file that cannot be used (not UTF-8, over 32 MiB, a CSV problem named by
//!   line and column, or data a fit cannot use);
//! - 4: I/O: a file that cannot be opened, read or written.
//!
//! Files are read through the same parser as the browser's (BOM, separators, decimal commas,
//! jitter, gaps, decimation); its notes on what it read and changed go to standard error, or
//! into the `--json` output.

use clap::{Parser, Subcommand, ValueEnum};
use serde::Serialize;
use sim_core::control::decouple::{
    relative_gain_array, residual_coupling, static_decoupler, StaticForm,
};
use sim_core::csv_text::fmt_sig;
use sim_core::identify::data::{
    parse_experiment_report, Experiment, ImportOptions, ImportReport, LengthUnit, SampleGrid,
    MAX_FILE_BYTES,
};
use sim_core::identify::fit::{fit_models, identify_cross_coupling, FitOptions, Method};
use sim_core::identify::models::ModelKind;
use sim_core::jig::virtual_jig::{Excitation, Jig};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Writes a line to standard output; a closed pipe ends the command quietly.
macro_rules! outln {
    ($($arg:tt)*) => {
        writeln!(std::io::stdout(), $($arg)*).map_err(stdout_failure)?
    };
}

/// Writes to standard output without a line end.
macro_rules! out {
    ($($arg:tt)*) => {
        write!(std::io::stdout(), $($arg)*).map_err(stdout_failure)?
    };
}

/// Writes a line to standard error, ignoring a closed stream.
macro_rules! errln {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

mod sweep;

const CSV_FORMAT: &str = "\
DATA FORMAT (CSV)
  # FOA Lab experiment            lines starting with # are comments
  # name: X step 0.2 A            names the experiment
  time_s,x_mm,y_mm,i_x_a,i_y_a    one header row
  0.00,0.000,0.000,0.2,0          one row per sample; blank and # lines skipped
  - time_s (or t_s): seconds, strictly increasing (made uniform from 0 as below)
  - x_<unit>, y_<unit>: tip displacement, unit m, mm or cm; bare x/y need --unit
  - i_x_a, i_y_a: control current per axis, A; or u_x, u_y: a dimensionless step input
  - raw_x, raw_y: raw sensor values in 0…1, 0.5 at the centre (appendix A.5), scaled by
    --raw-m-per-unit (0.02: the thesis's 'multiply by two for centimetres')
  Separators: comma, semicolon or tab (from the header line); with semicolon or tab numbers
  may have decimal commas (0,01;1,5). A UTF-8 byte-order mark, CRLF line ends and quoted
  fields are accepted.
  The parser makes the record fit for identification and says so (on standard error, or in
  \"imports\"/\"import_notes\" with --json):
  - absolute times (t0 ≠ 0) are shifted to start at 0;
  - timestamps within 5 % of dt of a uniform grid (jitter) are moved onto it;
  - more irregular times (gaps) are resampled onto the median interval's grid
    (displacements linear, inputs held); a record more than half invented is refused;
  - records over 20,000 samples are decimated (every n-th sample kept).
  Files over 32 MiB are refused; every problem is reported with its line and column.

EXIT STATUS
  0  success (also when standard output is closed early, as by | head)
  2  usage: an unknown option or a bad argument value
  3  data: a file that cannot be used (not UTF-8, over 32 MiB, a CSV problem, or data a
     fit cannot use)
  4  I/O: a file that cannot be opened, read or written";

#[derive(Parser)]
#[command(name = "foa", version, about = "FOA Lab: virtual-jig experiments, identification and decoupling", after_help = CSV_FORMAT)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Axis {
    X,
    Y,
}

#[derive(Clone, Copy, ValueEnum)]
enum Kind {
    /// A current held, then released (section 5.1.1).
    Step,
    /// A short pulse as an impulse.
    Pulse,
    /// Nine step levels (section 5.1.6), one file each.
    Levels,
    /// A logarithmic sine sweep from --f0-hz to --f1-hz (for `identify --frequency-domain`).
    Sweep,
}

#[derive(Clone, Copy, ValueEnum)]
enum PresetArg {
    /// Eqs 5.5–5.8 under the documented loop reading.
    ThesisAsPrinted,
    /// The Table 5.1 string as a 3-link pendulum with its tip mass, k_F from eq 5.12.
    FirstPrinciples,
}

#[derive(Clone, Copy, ValueEnum)]
enum Unit {
    M,
    Mm,
    Cm,
}

#[derive(Clone, Copy, ValueEnum)]
enum CostArg {
    Ise,
    Iae,
    Itse,
    Itae,
    Hinf,
}

#[derive(Clone, Copy, ValueEnum)]
enum StructureArg {
    /// Eq 4.4: (s² + a1 s + a2)/(s² + a3 s + a4).
    LeadLag,
    /// kp + ki/s + kd s/(tf s + 1).
    Pid,
}

#[derive(Clone, Copy, ValueEnum)]
enum DecouplerArg {
    /// Eq 5.13 as printed.
    Printed,
    /// Eq 2.10 recomputed from the plant.
    Simple,
    /// No decoupler.
    None,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    /// Bilinear (Tustin), pre-warped with --prewarp-hz.
    Tustin,
    /// Zero-order hold.
    Zoh,
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    /// A C header and source (FILE.h beside FILE.c).
    C,
    /// A Rust snippet.
    Rust,
    /// A python-control script printing the same margins and settling times.
    Python,
}

#[derive(Clone, Copy, ValueEnum)]
enum FixedArg {
    /// Floating point only.
    None,
    /// Add the Q15 realisation (C only).
    Q15,
}

#[derive(Subcommand)]
enum Command {
    /// Generate synthetic experiments from a plant model through the position sensor
    /// (100 Hz, 10 bits, 40 mm aperture, noise).
    Generate {
        #[arg(long, value_enum, default_value = "thesis-as-printed")]
        preset: PresetArg,
        #[arg(long, value_enum, default_value = "step")]
        kind: Kind,
        /// The coil pair driven.
        #[arg(long, value_enum, default_value = "x")]
        axis: Axis,
        /// Current, A (for levels: the largest of the nine; a sweep's amplitude). Default 0.2 A,
        /// 0.05 A for a sweep (the printed plant's resonance amplifies 27×).
        #[arg(long)]
        level_a: Option<f64>,
        /// Hold time of a step, s (pulse width for a pulse: 0.1 s by default; a sweep's length:
        /// the record less 10 s of ring-down by default).
        #[arg(long)]
        hold_s: Option<f64>,
        #[command(flatten)]
        sweep: sweep::SweepArgs,
        /// Record length, s.
        #[arg(long, default_value_t = 60.0)]
        duration_s: f64,
        /// Sensor noise, mm (standard deviation).
        #[arg(long, default_value_t = 0.05)]
        noise_mm: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output file (a directory for levels); standard output if omitted.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Fit a model to experiments (CSV files; see DATA FORMAT below).
    #[command(after_help = CSV_FORMAT)]
    Identify {
        files: Vec<PathBuf>,
        /// free-decay, second-order, nlink-N, asm-poly-N, asm-eigen-N, kelvin-voigt-N, or all.
        #[arg(long, default_value = "second-order")]
        model: String,
        /// lm (Levenberg–Marquardt) or nm (Nelder–Mead with the thesis's coefficients).
        #[arg(long, default_value = "lm")]
        method: String,
        /// Displacement axis fitted.
        #[arg(long, value_enum, default_value = "x")]
        output: Axis,
        /// Input axis driving it.
        #[arg(long, value_enum, default_value = "x")]
        input: Axis,
        /// Unit of bare x/y columns.
        #[arg(long, value_enum)]
        unit: Option<Unit>,
        /// Metres per raw sensor unit.
        #[arg(long, default_value_t = 0.02)]
        raw_m_per_unit: f64,
        /// Write time, measured, fitted and residual per sample of every fit to this CSV.
        #[arg(long)]
        residuals_csv: Option<PathBuf>,
        #[command(flatten)]
        frequency: sweep::FrequencyArgs,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// The force-versus-current law from the static deflections of step experiments (eq 3.31
    /// with the string's stiffness 3EI/L³), judged by the normalised error of eq 5.11.
    ForceLaw {
        files: Vec<PathBuf>,
        #[arg(long, value_enum, default_value = "x")]
        axis: Axis,
        #[arg(long)]
        json: bool,
    },
    /// Tune the controller (the same on both axes) of the two-axis loop of figure 5.7 for the
    /// printed preset under the documented loop reading (ARCHITECTURE.md).
    Tune {
        #[arg(long, value_enum, default_value = "iae")]
        cost: CostArg,
        #[arg(long, value_enum, default_value = "lead-lag")]
        structure: StructureArg,
        /// Start point, four comma-separated numbers (a stabilising controller).
        #[arg(long, default_value = "20,100,40,400", allow_hyphen_values = true)]
        start: String,
        /// Random restarts besides the start point.
        #[arg(long, default_value_t = 0)]
        restarts: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Horizon of the cost integrals, s.
        #[arg(long, default_value_t = 10.0)]
        horizon_s: f64,
        /// Step disturbance on X, N.
        #[arg(long, default_value_t = 0.03)]
        disturbance_x_n: f64,
        /// Step disturbance on Y, N.
        #[arg(long, default_value_t = 0.0)]
        disturbance_y_n: f64,
        /// Weight of the penalty on a coil current over 1 A.
        #[arg(long, default_value_t = 0.0)]
        current_penalty: f64,
        /// Weight of the penalty on the tip leaving the aperture.
        #[arg(long, default_value_t = 0.0)]
        aperture_penalty: f64,
        #[arg(long, value_enum, default_value = "printed")]
        decoupler: DecouplerArg,
        #[arg(long, value_enum, default_value = "thesis-as-printed")]
        preset: PresetArg,
        /// Tune for all five costs and set each beside the printed Table 5.6 controller.
        #[arg(long)]
        compare: bool,
        /// Nelder–Mead iteration limit per start.
        #[arg(long, default_value_t = 800)]
        max_iterations: usize,
        /// Print each iteration's best cost to standard error.
        #[arg(long)]
        progress: bool,
        #[arg(long)]
        json: bool,
    },
    /// Simulate the loop with one controller: linear metrics and the sampled-data run with
    /// saturation, quantisation and aperture loss.
    Simulate {
        /// Four comma-separated numbers (negative ones allowed: --controller -534,952,16,5).
        #[arg(long, allow_hyphen_values = true)]
        controller: String,
        #[arg(long, value_enum, default_value = "lead-lag")]
        structure: StructureArg,
        #[arg(long, default_value_t = 10.0)]
        duration_s: f64,
        #[arg(long, default_value_t = 0.03)]
        disturbance_x_n: f64,
        #[arg(long, default_value_t = 0.0)]
        disturbance_y_n: f64,
        #[arg(long, value_enum, default_value = "printed")]
        decoupler: DecouplerArg,
        #[arg(long, value_enum, default_value = "thesis-as-printed")]
        preset: PresetArg,
        #[arg(long)]
        json: bool,
    },
    /// Discretise the loop's controller at a sample rate, re-evaluate the loop in
    /// sampled-data form beside the continuous one (margins, settling time, warnings when the
    /// rate is too slow), and export it as C, Rust or a python-control script.
    Export {
        /// Four comma-separated numbers (negative ones allowed: --controller -534,952,16,5).
        #[arg(long, allow_hyphen_values = true)]
        controller: String,
        #[arg(long, value_enum, default_value = "lead-lag")]
        structure: StructureArg,
        /// A model file (a sim-core preset JSON); overrides --preset. With it, --decoupler
        /// printed means the model's own decoupler.
        #[arg(long)]
        model: Option<PathBuf>,
        #[arg(long, value_enum, default_value = "thesis-as-printed")]
        preset: PresetArg,
        #[arg(long, value_enum, default_value = "printed")]
        decoupler: DecouplerArg,
        /// Controller sample rate, Hz (the thesis: the sensor's 100 Hz).
        #[arg(long, default_value_t = 100.0)]
        rate_hz: f64,
        #[arg(long, value_enum, default_value = "tustin")]
        method: MethodArg,
        /// Pre-warping frequency for Tustin, Hz (below half the rate).
        #[arg(long)]
        prewarp_hz: Option<f64>,
        #[arg(long, value_enum, default_value = "c")]
        format: FormatArg,
        #[arg(long, value_enum, default_value = "q15")]
        fixed_point: FixedArg,
        /// Bits of each Q15 coefficient word: 16 (classic) or 32.
        #[arg(long, default_value_t = 32)]
        coefficient_bits: u32,
        /// Error that maps to Q15 full scale, m (the aperture's radius).
        #[arg(long, default_value_t = 0.02)]
        input_full_scale_m: f64,
        /// Current demand at Q15 full scale, A (the driver's limit).
        #[arg(long, default_value_t = 1.0)]
        output_full_scale_a: f64,
        /// Prefix of the generated symbols.
        #[arg(long, default_value = "foa_ctrl")]
        prefix: String,
        /// Horizon of the settling-time simulation, s.
        #[arg(long, default_value_t = 60.0)]
        horizon_s: f64,
        /// Output file (for C: FILE.c and FILE.h).
        #[arg(long)]
        out: PathBuf,
        /// Print the evaluation as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Decouplers (eq 2.10, its variants, eq 2.11), the RGA and the coupling they leave, for
    /// the printed plant or for one identified from an X-step and a Y-step experiment.
    Decouple {
        #[arg(long, requires = "y_step")]
        x_step: Option<PathBuf>,
        #[arg(long, requires = "x_step")]
        y_step: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
}

/// Why a command failed, and so its exit status.
#[derive(Debug)]
enum Failure {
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
    fn status(&self) -> u8 {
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

fn stdout_failure(e: std::io::Error) -> Failure {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Failure::ClosedPipe
    } else {
        Failure::Io(format!("standard output: {e}"))
    }
}

fn io_failure(path: &Path, e: std::io::Error) -> Failure {
    Failure::Io(format!("{}: {e}", path.display()))
}

type CliResult<T> = Result<T, Failure>;

/// The text of a file, read (not judged by its metadata, so a FIFO or /dev/zero is capped
/// too) up to [`MAX_FILE_BYTES`] and checked to be UTF-8.
fn read_text(path: &Path) -> CliResult<String> {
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
struct Imported {
    path: PathBuf,
    experiment: Experiment,
    report: ImportReport,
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
fn read_experiments(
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

#[allow(clippy::too_many_arguments)]
fn generate(
    preset: PresetArg,
    kind: Kind,
    axis: Axis,
    level_a: Option<f64>,
    hold_s: Option<f64>,
    sweep: sweep::SweepArgs,
    duration_s: f64,
    noise_mm: f64,
    seed: u64,
    out: Option<PathBuf>,
) -> CliResult<()> {
    if !(noise_mm.is_finite() && noise_mm >= 0.0) {
        return Err("--noise-mm must be ≥ 0".into());
    }
    let jig = match preset {
        PresetArg::ThesisAsPrinted => {
            Jig::from_model(&sim_core::jig::JigModel::thesis(), noise_mm * 1e-3, seed)
        }
        PresetArg::FirstPrinciples => Jig::from_model(
            &sim_core::jig::JigModel::first_principles(),
            noise_mm * 1e-3,
            seed,
        ),
    }
    .map_err(|e| e.to_string())?;
    let x = matches!(axis, Axis::X);
    let tag = if x { "X" } else { "Y" };
    let level_a = level_a.unwrap_or(if let Kind::Sweep = kind { 0.05 } else { 0.2 });
    let exps = match kind {
        Kind::Sweep => vec![sweep::generate(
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

#[derive(Serialize)]
struct IdentifyJson<'a> {
    model: &'a str,
    experiment: &'a str,
    method: &'a str,
    natural_freq_hz: Option<f64>,
    damping_ratio: Option<f64>,
    eigenvalue: Option<(f64, f64)>,
    error_norm_m: f64,
    fit_percent: f64,
    residual_rms_m: f64,
    residual_max_m: f64,
    converged: bool,
    parameters: Vec<ParamJson<'a>>,
    grid: SampleGrid,
    import_notes: Vec<String>,
}

#[derive(Serialize)]
struct ParamJson<'a> {
    name: &'a str,
    value: f64,
    std_err: Option<f64>,
    ci95_low: Option<f64>,
    ci95_high: Option<f64>,
}

impl<'a> From<&'a sim_core::numerics::optimise::ParamEstimate> for ParamJson<'a> {
    fn from(p: &'a sim_core::numerics::optimise::ParamEstimate) -> Self {
        ParamJson {
            name: &p.name,
            value: p.value,
            std_err: p.std_err,
            ci95_low: p.ci95.map(|c| c.0),
            ci95_high: p.ci95.map(|c| c.1),
        }
    }
}

fn all_models() -> Vec<ModelKind> {
    vec![
        ModelKind::SecondOrder,
        ModelKind::NLink { links: 2 },
        ModelKind::AsmPolynomial { modes: 2 },
        ModelKind::AsmEigen { modes: 2 },
        ModelKind::KelvinVoigt { terms: 2 },
    ]
}

#[allow(clippy::too_many_arguments)]
fn identify(
    files: &[PathBuf],
    model: &str,
    method: &str,
    output: Axis,
    input: Axis,
    unit: Option<Unit>,
    raw_m_per_unit: f64,
    residuals_csv: Option<PathBuf>,
    json: bool,
) -> CliResult<()> {
    if files.is_empty() {
        return Err("give at least one CSV file (see foa identify --help)".into());
    }
    let opts = ImportOptions {
        length_unit: unit.map(|u| match u {
            Unit::M => LengthUnit::M,
            Unit::Mm => LengthUnit::Mm,
            Unit::Cm => LengthUnit::Cm,
        }),
        raw_m_per_unit,
    };
    // The arguments first (usage errors), then the files (data and I/O errors).
    let models = if model == "all" {
        all_models()
    } else {
        vec![ModelKind::parse(model).map_err(|e| e.to_string())?]
    };
    let method = Method::parse(method).map_err(|e| e.to_string())?;
    let imported = read_experiments(files, &opts, json)?;
    let exps: Vec<Experiment> = imported.iter().map(|i| i.experiment.clone()).collect();
    let fit_opts = FitOptions {
        method,
        output_x: matches!(output, Axis::X),
        input_x: matches!(input, Axis::X),
        ..FitOptions::default()
    };
    let cmp = fit_models(&exps, &models, &fit_opts).map_err(|e| Failure::Data(e.to_string()))?;
    if let Some(path) = &residuals_csv {
        let mut out = String::from("model,experiment,time_s,measured_m,fitted_m,residual_m\n");
        for row in &cmp.rows {
            for (f, e) in row.fits.iter().zip(&exps) {
                for (k, (fit, res)) in f.fitted.iter().zip(&f.residuals).enumerate() {
                    out.push_str(&format!(
                        "{},{},{},{},{},{}\n",
                        f.model,
                        f.experiment.replace(',', " "),
                        e.t_s[k],
                        fit + res,
                        fit,
                        res
                    ));
                }
            }
        }
        std::fs::write(path, out).map_err(|e| io_failure(path, e))?;
    }
    if json {
        let method_name = match method {
            Method::NelderMead => "nelder-mead",
            Method::LevenbergMarquardt => "levenberg-marquardt",
        };
        let fits: Vec<IdentifyJson> = cmp
            .rows
            .iter()
            .flat_map(|r| r.fits.iter().zip(&imported))
            .map(|(f, imp)| IdentifyJson {
                model: &f.model,
                experiment: &f.experiment,
                method: method_name,
                natural_freq_hz: f.natural_freq_hz,
                damping_ratio: f.damping_ratio,
                eigenvalue: f.eigenvalue,
                error_norm_m: f.error_norm_m,
                fit_percent: f.fit_percent,
                residual_rms_m: f.error_norm_m / (f.residuals.len().max(1) as f64).sqrt(),
                residual_max_m: f.residuals.iter().fold(0.0f64, |a, r| a.max(r.abs())),
                converged: f.converged,
                parameters: f.params.iter().map(ParamJson::from).collect(),
                grid: f.grid,
                import_notes: imp.report.notes(),
            })
            .collect();
        let imports: Vec<serde_json::Value> = imported
            .iter()
            .map(|i| {
                serde_json::json!({
                    "file": i.path.display().to_string(),
                    "experiment": i.experiment.name,
                    "notes": i.report.notes(),
                    "report": i.report,
                })
            })
            .collect();
        let doc = serde_json::json!({
            "imports": imports,
            "fits": fits,
            "summary": cmp.rows.iter().map(|r| serde_json::json!({
                "model": r.model,
                "parameters": r.names.iter().zip(r.mean.iter().zip(&r.std)).map(|(n, (m, s))| serde_json::json!({"name": n, "mean": m, "std": s})).collect::<Vec<_>>(),
                "natural_freq_hz": r.natural_freq_hz.map(|v| v.0),
                "damping_ratio": r.damping_ratio.map(|v| v.0),
                "mean_error_m": r.mean_error_m,
                "mean_fit_percent": r.mean_fit_percent,
                "aic": r.aic,
            })).collect::<Vec<_>>(),
            "recommended": cmp.recommended,
            "reason": cmp.reason,
        });
        outln!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    for row in &cmp.rows {
        outln!("model {}", row.model);
        for f in &row.fits {
            outln!(
                "  {}: fₙ = {} Hz, ζ = {}, e = {:.4e} m, rms residual {:.3e} m, fit {:.2}%{}",
                f.experiment,
                f.natural_freq_hz
                    .map(|v| format!("{v:.5}"))
                    .unwrap_or("—".into()),
                f.damping_ratio
                    .map(|v| format!("{v:.5}"))
                    .unwrap_or("—".into()),
                f.error_norm_m,
                f.error_norm_m / (f.residuals.len().max(1) as f64).sqrt(),
                f.fit_percent,
                if f.converged { "" } else { " (not converged)" }
            );
            outln!(
                "    grid: {} samples every {} s over {} s",
                f.grid.samples,
                fmt_sig(f.grid.dt_s, 6),
                fmt_sig(f.grid.duration_s, 6)
            );
            if let Some((re, im)) = f.eigenvalue {
                outln!("    eigenvalue λ = {re:.5} ± {im:.5}j /s");
            }
            for p in &f.params {
                let ci = p
                    .ci95
                    .map(|(a, b)| format!("[{a:.6e}, {b:.6e}]"))
                    .unwrap_or("—".into());
                outln!("    {:<28} {:>14.6e}  95% CI {ci}", p.name, p.value);
            }
        }
        if row.fits.len() > 1 {
            outln!("  mean ± σ over {} experiments:", row.fits.len());
            for (n, (m, s)) in row.names.iter().zip(row.mean.iter().zip(&row.std)) {
                outln!("    {n:<28} {m:>14.6e} ± {s:.3e}");
            }
        }
    }
    outln!("recommended: {} ({})", cmp.recommended, cmp.reason);
    Ok(())
}

fn decouple(x_step: Option<PathBuf>, y_step: Option<PathBuf>, json: bool) -> CliResult<()> {
    let (g, source) = match (x_step, y_step) {
        (Some(xp), Some(yp)) => {
            let opts = ImportOptions::default();
            let imported = read_experiments(&[xp, yp], &opts, false)?;
            let (ex, ey) = (&imported[0].experiment, &imported[1].experiment);
            let fits = identify_cross_coupling(ex, ey, Method::LevenbergMarquardt)
                .map_err(|e| Failure::Data(e.to_string()))?;
            let tfs: Vec<_> = fits
                .iter()
                .map(sim_core::identify::fit::second_order_tf)
                .collect::<Result<_, _>>()
                .map_err(|e| Failure::Data(e.to_string()))?;
            let mut ic = sim_core::Interconnect::new(sim_core::Continuous);
            let mut build = || -> Result<sim_core::StateSpace, sim_core::SimError> {
                ic.input("u_x")?.input("u_y")?;
                ic.block("Gxx", tfs[0].to_ss()?, &["u_x"], &["a"])?;
                ic.block("Gxy", tfs[1].to_ss()?, &["u_y"], &["b"])?;
                ic.block("Gyx", tfs[2].to_ss()?, &["u_x"], &["c"])?;
                ic.block("Gyy", tfs[3].to_ss()?, &["u_y"], &["d"])?;
                ic.sum("x", &[("a", 1.0), ("b", 1.0)])?;
                ic.sum("y", &[("c", 1.0), ("d", 1.0)])?;
                ic.build(&["x", "y"])
            };
            (
                build().map_err(|e| e.to_string())?,
                "identified from the two experiments",
            )
        }
        _ => {
            let lp = sim_core::jig::JigModel::thesis()
                .thesis_loop(
                    sim_core::jig::DecouplerChoice::Printed,
                    sim_core::control::thesis_table_5_6()[0].controller,
                )
                .map_err(|e| e.to_string())?;
            (
                lp.plant_ss().map_err(|e| e.to_string())?,
                "printed (eqs 5.5–5.8)",
            )
        }
    };
    let rga = relative_gain_array(&g).map_err(|e| e.to_string())?;
    let grid = sim_core::lti::freq::logspace(-1.0, 2.0, 300);
    let mut forms = Vec::new();
    for form in StaticForm::ALL {
        match static_decoupler(form, &g) {
            Ok(d) => {
                let dc = residual_coupling(&g, &d, &[0.0]).map_err(|e| e.to_string())?[0];
                let worst = residual_coupling(&g, &d, &grid)
                    .map_err(|e| e.to_string())?
                    .into_iter()
                    .fold((0.0f64, 0.0f64), |acc, r| {
                        (acc.0.max(r.into_x), acc.1.max(r.into_y))
                    });
                forms.push((
                    form.label(),
                    Some(d),
                    dc.into_x,
                    dc.into_y,
                    worst.0,
                    worst.1,
                    None,
                ));
            }
            Err(e) => forms.push((
                form.label(),
                None,
                f64::NAN,
                f64::NAN,
                f64::NAN,
                f64::NAN,
                Some(e.to_string()),
            )),
        }
    }
    let printed = sim_core::jig::presets::PRINTED_DECOUPLER;
    let pdc = residual_coupling(&g, &printed, &[0.0]).map_err(|e| e.to_string())?[0];
    if json {
        let doc = serde_json::json!({
            "plant": source,
            "rga": [[rga[(0, 0)], rga[(0, 1)]], [rga[(1, 0)], rga[(1, 1)]]],
            "decouplers": forms.iter().map(|f| serde_json::json!({
                "form": f.0, "d": f.1, "dc_coupling_into_x": f.2.is_finite().then_some(f.2),
                "dc_coupling_into_y": f.3.is_finite().then_some(f.3),
                "worst_coupling_into_x_0_1_to_100_rad_s": f.4.is_finite().then_some(f.4),
                "worst_coupling_into_y_0_1_to_100_rad_s": f.5.is_finite().then_some(f.5),
                "error": f.6,
            })).collect::<Vec<_>>(),
            "printed_eq_5_13": {"d": printed, "dc_coupling_into_x": pdc.into_x, "dc_coupling_into_y": pdc.into_y},
        });
        outln!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    outln!("plant: {source}");
    outln!(
        "RGA at DC: [[{:.4}, {:.4}], [{:.4}, {:.4}]]",
        rga[(0, 0)],
        rga[(0, 1)],
        rga[(1, 0)],
        rga[(1, 1)]
    );
    for f in &forms {
        match (&f.1, &f.6) {
            (Some(d), _) => outln!(
                "{:<32} D = [[{:.4}, {:.4}], [{:.4}, {:.4}]]  coupling at DC {:.1e}/{:.1e}, worst over 0.1–100 rad/s {:.3}/{:.3}",
                f.0, d[0][0], d[0][1], d[1][0], d[1][1], f.2, f.3, f.4, f.5
            ),
            (None, Some(e)) => outln!("{:<32} not defined: {e}", f.0),
            _ => {}
        }
    }
    outln!(
        "printed eq 5.13: D = [[1, {}], [{}, 1]], coupling at DC {:.3}/{:.3}",
        printed[0][1],
        printed[1][0],
        pdc.into_x,
        pdc.into_y
    );
    Ok(())
}

fn force_law(files: &[PathBuf], axis: Axis, json: bool) -> CliResult<()> {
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

fn four_numbers(text: &str) -> CliResult<Vec<f64>> {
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

fn template(
    preset: PresetArg,
    decoupler: DecouplerArg,
) -> CliResult<sim_core::control::closed_loop::ThesisLoop> {
    let c = sim_core::control::thesis_table_5_6()[0].controller;
    if let PresetArg::FirstPrinciples = preset {
        // Its axes are uncoupled: no decoupler to choose.
        return Ok(sim_core::jig::JigModel::first_principles()
            .thesis_loop(sim_core::jig::DecouplerChoice::None, c)
            .map_err(|e| e.to_string())?);
    }
    let mut lp = sim_core::jig::JigModel::thesis()
        .thesis_loop(sim_core::jig::DecouplerChoice::Printed, c)
        .map_err(|e| e.to_string())?;
    match decoupler {
        DecouplerArg::Printed => {}
        DecouplerArg::None => lp.decoupler = [[1.0, 0.0], [0.0, 1.0]],
        DecouplerArg::Simple => {
            let g = lp.plant_ss().map_err(|e| e.to_string())?;
            lp.decoupler = static_decoupler(StaticForm::Simple, &g).map_err(|e| e.to_string())?;
        }
    }
    Ok(lp)
}

fn structure_of(s: StructureArg) -> sim_core::control::tune::Structure {
    match s {
        StructureArg::LeadLag => sim_core::control::tune::Structure::LeadLag,
        StructureArg::Pid => sim_core::control::tune::Structure::Pid,
    }
}

fn print_evaluation(ev: &sim_core::control::tune::Evaluation, names: [&str; 4]) -> CliResult<()> {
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

#[allow(clippy::too_many_arguments)]
fn tune(
    cost: CostArg,
    structure: StructureArg,
    start: &str,
    restarts: usize,
    seed: u64,
    horizon_s: f64,
    disturbance: (f64, f64),
    penalties: (f64, f64),
    decoupler: DecouplerArg,
    preset: PresetArg,
    compare: bool,
    max_iterations: usize,
    progress: bool,
    json: bool,
) -> CliResult<()> {
    use sim_core::control::CostKind;
    let theta0 = four_numbers(start)?;
    let spec = sim_core::control::tune::TuneSpec {
        cost: match cost {
            CostArg::Ise => CostKind::Ise,
            CostArg::Iae => CostKind::Iae,
            CostArg::Itse => CostKind::Itse,
            CostArg::Itae => CostKind::Itae,
            CostArg::Hinf => CostKind::Hinf,
        },
        structure: structure_of(structure),
        horizon_s,
        disturbance_n: disturbance,
        current_penalty: penalties.0,
        aperture_penalty: penalties.1,
        max_iterations,
        ..sim_core::control::tune::TuneSpec::default()
    };
    let lp = template(preset, decoupler)?;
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
        outln!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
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

fn simulate(
    controller: &str,
    structure: StructureArg,
    duration_s: f64,
    disturbance: (f64, f64),
    decoupler: DecouplerArg,
    preset: PresetArg,
    json: bool,
) -> CliResult<()> {
    let theta = four_numbers(controller)?;
    let structure = structure_of(structure);
    let lp = template(preset, decoupler)?;
    let spec = sim_core::control::tune::TuneSpec {
        structure,
        horizon_s: duration_s,
        disturbance_n: disturbance,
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
        outln!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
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
fn export(
    controller: &str,
    structure: StructureArg,
    model: Option<PathBuf>,
    preset: PresetArg,
    decoupler: DecouplerArg,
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
    let mut lp = match &model {
        Some(path) => {
            let text = read_text(path)?;
            let f = sim_core::jig::ModelFile::from_json(&text)
                .map_err(|e| Failure::Data(format!("{}: {e}", path.display())))?;
            f.model
                .thesis_loop(sim_core::jig::DecouplerChoice::Printed, c)
                .map_err(|e| Failure::Data(format!("{}: {e}", path.display())))?
        }
        None => template(preset, decoupler)?,
    };
    lp.controllers = [c, c];
    if model.is_some() {
        match decoupler {
            DecouplerArg::Printed => {}
            DecouplerArg::None => lp.decoupler = [[1.0, 0.0], [0.0, 1.0]],
            DecouplerArg::Simple => {
                let g = lp.plant_ss().map_err(|e| e.to_string())?;
                lp.decoupler =
                    static_decoupler(StaticForm::Simple, &g).map_err(|e| e.to_string())?;
            }
        }
    }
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
        outln!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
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

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version (status 0) or a usage error (2); a closed pipe is no matter.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let result = match cli.command {
        Command::Generate {
            preset,
            kind,
            axis,
            level_a,
            hold_s,
            sweep,
            duration_s,
            noise_mm,
            seed,
            out,
        } => generate(
            preset, kind, axis, level_a, hold_s, sweep, duration_s, noise_mm, seed, out,
        ),
        Command::Identify {
            files,
            model,
            method,
            output,
            input,
            unit,
            raw_m_per_unit,
            residuals_csv,
            frequency,
            json,
        } if frequency.frequency_domain => sweep::identify(
            &files,
            &model,
            &method,
            (output, input),
            unit,
            raw_m_per_unit,
            residuals_csv,
            &frequency,
            json,
        ),
        Command::Identify {
            files,
            model,
            method,
            output,
            input,
            unit,
            raw_m_per_unit,
            residuals_csv,
            json,
            ..
        } => identify(
            &files,
            &model,
            &method,
            output,
            input,
            unit,
            raw_m_per_unit,
            residuals_csv,
            json,
        ),
        Command::ForceLaw { files, axis, json } => force_law(&files, axis, json),
        Command::Export {
            controller,
            structure,
            model,
            preset,
            decoupler,
            rate_hz,
            method,
            prewarp_hz,
            format,
            fixed_point,
            coefficient_bits,
            input_full_scale_m,
            output_full_scale_a,
            prefix,
            horizon_s,
            out,
            json,
        } => export(
            &controller,
            structure,
            model,
            preset,
            decoupler,
            rate_hz,
            method,
            prewarp_hz,
            format,
            fixed_point,
            coefficient_bits,
            (input_full_scale_m, output_full_scale_a),
            &prefix,
            horizon_s,
            &out,
            json,
        ),
        Command::Decouple {
            x_step,
            y_step,
            json,
        } => decouple(x_step, y_step, json),
        Command::Tune {
            cost,
            structure,
            start,
            restarts,
            seed,
            horizon_s,
            disturbance_x_n,
            disturbance_y_n,
            current_penalty,
            aperture_penalty,
            decoupler,
            preset,
            compare,
            max_iterations,
            progress,
            json,
        } => tune(
            cost,
            structure,
            &start,
            restarts,
            seed,
            horizon_s,
            (disturbance_x_n, disturbance_y_n),
            (current_penalty, aperture_penalty),
            decoupler,
            preset,
            compare,
            max_iterations,
            progress,
            json,
        ),
        Command::Simulate {
            controller,
            structure,
            duration_s,
            disturbance_x_n,
            disturbance_y_n,
            decoupler,
            preset,
            json,
        } => simulate(
            &controller,
            structure,
            duration_s,
            (disturbance_x_n, disturbance_y_n),
            decoupler,
            preset,
            json,
        ),
    };
    let result = result.and_then(|()| std::io::stdout().flush().map_err(stdout_failure));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            match &f {
                Failure::Usage(m) | Failure::Data(m) | Failure::Io(m) => errln!("error: {m}"),
                Failure::ClosedPipe => {}
            }
            ExitCode::from(f.status())
        }
    }
}
