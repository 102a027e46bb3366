//! The command line as clap sees it: the `Cli` and its `Command`s, the value enums of their
//! options, the flattened sweep option groups, and the data-format and exit-status text shown
//! after the help.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

pub(crate) const CSV_FORMAT: &str = "\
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
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Axis {
    X,
    Y,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Kind {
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
pub(crate) enum PresetArg {
    /// Eqs 5.5–5.8 under the documented loop reading.
    #[value(alias = "thesis")]
    ThesisAsPrinted,
    /// The printed plant with its cross channels removed.
    Uncoupled,
    /// The Table 5.1 string as a 3-link pendulum with its tip mass, k_F from eq 5.12.
    FirstPrinciples,
}

impl PresetArg {
    /// sim-core's preset.
    pub(crate) fn id(self) -> sim_core::jig::PresetId {
        match self {
            PresetArg::ThesisAsPrinted => sim_core::jig::PresetId::Thesis,
            PresetArg::Uncoupled => sim_core::jig::PresetId::Uncoupled,
            PresetArg::FirstPrinciples => sim_core::jig::PresetId::FirstPrinciples,
        }
    }
}

/// Where a command's plant comes from: a preset, or a model file.
#[derive(Args, Clone)]
pub(crate) struct PlantArgs {
    #[arg(long, value_enum, default_value = "thesis-as-printed")]
    pub(crate) preset: PresetArg,
    /// A model file (docs/model-file.md: written by `foa model`, by the model panel's
    /// export); overrides --preset. Its decoupler is used unless --decoupler names one.
    #[arg(long)]
    pub(crate) model: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum PlantFit {
    /// The channel the experiment's input and output axes identify.
    Channel,
    /// G_XX and G_YY alike, from one experiment.
    Both,
    /// G_XX and G_YX from the X-step file, G_XY and G_YY from the Y-step file.
    #[value(name = "2x2")]
    TwoByTwo,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Unit {
    M,
    Mm,
    Cm,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum CostArg {
    Ise,
    Iae,
    Itse,
    Itae,
    Hinf,
    /// The accelerometer's ±3 dB band, maximised under the current limit and the aperture.
    Bandwidth,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum StructureArg {
    /// Eq 4.4: (s² + a1 s + a2)/(s² + a3 s + a4).
    LeadLag,
    /// kp + ki/s + kd s/(tf s + 1).
    Pid,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum DecouplerArg {
    /// Eq 5.13 as printed.
    Printed,
    /// Eq 2.10 recomputed from the plant.
    Simple,
    /// No decoupler.
    None,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum MethodArg {
    /// Bilinear (Tustin), pre-warped with --prewarp-hz.
    Tustin,
    /// Zero-order hold.
    Zoh,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum FormatArg {
    /// A C header and source (FILE.h beside FILE.c).
    C,
    /// A Rust snippet.
    Rust,
    /// A python-control script printing the same margins and settling times.
    Python,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum FixedArg {
    /// Floating point only.
    None,
    /// Add the Q15 realisation (C only).
    Q15,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Generate synthetic experiments from a plant model through the position sensor
    /// (100 Hz, 10 bits, 40 mm aperture, noise).
    Generate {
        #[command(flatten)]
        plant: PlantArgs,
        #[arg(long, value_enum, default_value = "step")]
        kind: Kind,
        /// The coil pair driven.
        #[arg(long, value_enum, default_value = "x")]
        axis: Axis,
        /// Current, A (for levels: the largest of the nine; a sweep's amplitude). Default 0.2 A,
        /// 0.05 A for a sweep (the printed plant's resonance amplifies 27×), 0.01 A at the
        /// resonance for a shaped sweep.
        #[arg(long)]
        level_a: Option<f64>,
        /// Hold time of a step, s (pulse width for a pulse: 0.1 s by default; a sweep's length:
        /// the record less 10 s of ring-down by default).
        #[arg(long)]
        hold_s: Option<f64>,
        #[command(flatten)]
        sweep: SweepArgs,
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
        /// Write the identified plant as a model file (docs/model-file.md; second-order fits):
        /// the thesis's model with the identified channels put in, and the eq 2.10 decoupler.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Which channels --out identifies: the one the first file's input and --output axis
        /// drive, both direct channels (G_XX and G_YY) from it, or all four from an X-step and
        /// a Y-step file (section 4.2).
        #[arg(long, value_enum, default_value = "channel", requires = "out")]
        plant: PlantFit,
        #[command(flatten)]
        frequency: FrequencyArgs,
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
        /// The decoupler (default: the model file's, else eq 5.13 as printed).
        #[arg(long, value_enum)]
        decoupler: Option<DecouplerArg>,
        #[command(flatten)]
        plant: PlantArgs,
        /// Tune for all five costs and set each beside the printed Table 5.6 controller.
        #[arg(long)]
        compare: bool,
        /// The instrument's trade-off: tune the bandwidth under each of these drivers' current
        /// limits (A, comma-separated, e.g. 0.4,0.6,0.8,1): the band each allows.
        #[arg(long, conflicts_with = "compare")]
        tradeoff: Option<String>,
        /// Tune for the model's fit uncertainty: minimise the cost's --quantile over this many
        /// draws of its identified channels (a model file from `foa identify --out`).
        #[arg(long, conflicts_with_all = ["compare", "tradeoff"])]
        robust_draws: Option<usize>,
        /// The quantile of the draws' costs a robust tuning minimises.
        #[arg(long, default_value_t = 0.9, requires = "robust_draws")]
        quantile: f64,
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
        /// The decoupler (default: the model file's, else eq 5.13 as printed).
        #[arg(long, value_enum)]
        decoupler: Option<DecouplerArg>,
        #[command(flatten)]
        plant: PlantArgs,
        #[arg(long)]
        json: bool,
    },
    /// Uncertainty from the model's own fit: Monte Carlo over the identified channels'
    /// parameter covariance with the controller and the nominal model's decoupler held fixed:
    /// P(stable), the X loop's margins (worst, 5th percentile, median) and the band of the X
    /// deflection after a step disturbance. Needs an identified model (--model).
    Robust {
        /// Four comma-separated numbers (negative ones allowed: --controller -534,952,16,5).
        #[arg(long, allow_hyphen_values = true)]
        controller: String,
        #[arg(long, value_enum, default_value = "lead-lag")]
        structure: StructureArg,
        /// The decoupler (default: the model file's, else eq 5.13 as printed).
        #[arg(long, value_enum)]
        decoupler: Option<DecouplerArg>,
        #[command(flatten)]
        plant: PlantArgs,
        /// Number of draws.
        #[arg(long, default_value_t = 200)]
        draws: usize,
        /// Seed of the draws.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        json: bool,
    },
    /// The loop's margins for one controller, each axis broken at its controller with the
    /// other axis closed: classic gain, phase and delay margins, disk margins (skew −1, 0,
    /// 1: python-control's `disk_margins` conventions), and the peaks Ms = ‖S‖∞ and
    /// Mt = ‖T‖∞ of its Gang of Four.
    Margins {
        /// Four comma-separated numbers (negative ones allowed: --controller -534,952,16,5).
        #[arg(long, allow_hyphen_values = true)]
        controller: String,
        #[arg(long, value_enum, default_value = "lead-lag")]
        structure: StructureArg,
        /// The decoupler (default: the model file's, else eq 5.13 as printed).
        #[arg(long, value_enum)]
        decoupler: Option<DecouplerArg>,
        #[command(flatten)]
        plant: PlantArgs,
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
        #[command(flatten)]
        plant: PlantArgs,
        /// The decoupler (default: the model file's, else eq 5.13 as printed).
        #[arg(long, value_enum)]
        decoupler: Option<DecouplerArg>,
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
    /// Write a preset as a model file (docs/model-file.md), the format `--model` reads and the
    /// model panel loads.
    Model {
        #[arg(long, value_enum, default_value = "thesis-as-printed")]
        preset: PresetArg,
        /// Output file; standard output if omitted.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Decouplers (eq 2.10, its variants, eq 2.11), the RGA and the coupling they leave, for
    /// the printed plant or for one identified from an X-step and a Y-step experiment.
    Decouple {
        #[arg(long, requires = "y_step")]
        x_step: Option<PathBuf>,
        #[arg(long, requires = "x_step")]
        y_step: Option<PathBuf>,
        /// A model file (docs/model-file.md) whose plant to decouple, instead of the printed one.
        #[arg(long, conflicts_with = "x_step")]
        model: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
}

/// The sweep's band (`generate --kind sweep`).
#[derive(Args, Clone, Copy)]
pub(crate) struct SweepArgs {
    /// A sweep's start frequency, Hz.
    #[arg(long, default_value_t = 0.2)]
    pub(crate) f0_hz: f64,
    /// A sweep's end frequency, Hz (below the sensor's 50 Hz Nyquist frequency).
    #[arg(long, default_value_t = 10.0)]
    pub(crate) f1_hz: f64,
    /// Shape the sweep's current for an even output: the expected resonance, Hz (with
    /// --damping-ratio; from a step fit, say). --level-a is then the current at the
    /// resonance (default 0.01 A), growing away from it as the channel's gain falls.
    #[arg(long, requires = "damping_ratio")]
    pub(crate) resonance_hz: Option<f64>,
    /// The expected damping ratio ζ of a shaped sweep.
    #[arg(long, requires = "resonance_hz")]
    pub(crate) damping_ratio: Option<f64>,
    /// A shaped sweep's largest current, A (at most the driver's 1 A).
    #[arg(long, default_value_t = 1.0, requires = "resonance_hz")]
    pub(crate) max_a: f64,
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
    pub(crate) etfe_points: bool,
    /// With --frequency-domain: Welch averages asked for (2 to 64).
    #[arg(long, default_value_t = 4, requires = "frequency_domain")]
    pub(crate) segments: usize,
    /// With --frequency-domain: bins of lower coherence γ² (0…1) are not fitted.
    #[arg(long, default_value_t = 0.8, requires = "frequency_domain")]
    pub(crate) min_coherence: f64,
}
