//! Step-response data: the documented CSV format, the raw position-sensor format, and a
//! parser that names the line and column of every problem and never panics.
//!
//! # Format
//! ```text
//! # FOA Lab experiment (lines starting with # are comments)
//! # name: X step 0.2 A
//! time_s,x_mm,y_mm,i_x_a,i_y_a
//! 0.00,0.000,0.000,0.2,0
//! 0.01,0.012,0.001,0.2,0
//! ```
//! - One header row, then one row per sample; blank lines and `#` comment lines (before the
//!   header or anywhere after it) are skipped.
//! - Fields are separated by commas, semicolons or tabs, detected from the header line
//!   (a semicolon wins over a tab, a tab over a comma). With semicolons or tabs numbers may
//!   use a decimal comma (`0,01;1,5`). Fields may be quoted (`"time_s"`).
//! - A UTF-8 byte-order mark at the start and CRLF line ends are accepted.
//! - `time_s` (or `t_s`): time in seconds, strictly increasing.
//! - `x_<unit>` and `y_<unit>`: tip displacement with `<unit>` one of `m`, `mm`, `cm`. A bare
//!   `x`/`y` takes the unit chosen on import ([`ImportOptions::length_unit`]). At least one
//!   axis is required.
//! - Optional inputs per axis: `i_x_a`/`i_y_a` (control current, A) or `u_x`/`u_y` (the step
//!   input, dimensionless).
//! - Raw sensor files (appendix A.5) have `raw_x`/`raw_y` in 0…1 with 0.5 at the centre; the
//!   thesis converts them by "multiplying by two gives centimetres", i.e. 2 cm per unit about
//!   the centre ([`ImportOptions::raw_m_per_unit`], 0.02 by default). That conflicts with the
//!   40 mm aperture, which a 0…1 range would span at 4 cm per unit; set the option to match
//!   your sensor.
//! - A `# name:` comment names the experiment. Files larger than [`MAX_FILE_BYTES`] (32 MiB)
//!   are refused.
//!
//! # What the parser changes, and reports
//! Identification needs uniform samples from t = 0; [`parse_experiment_report`] makes them so
//! and says how in an [`ImportReport`] (its [`ImportReport::notes`] are sentences for people):
//! - Absolute time stamps (t₀ ≠ 0) are shifted to start at 0.
//! - Timestamps that jitter, every one within [`JITTER_TOLERANCE`] (5 %) of dt of the
//!   least-squares line a + k·dt through them, are moved onto the grid t_k = k·dt; the values
//!   are unchanged.
//! - More irregular times (missing samples, gaps) are resampled onto the grid of the median
//!   interval: a grid point with a sample within 5 % of dt takes it, otherwise displacements
//!   are interpolated linearly and inputs hold the level of the sample before (a driver holds
//!   its current). A file whose grid would be more than half interpolated is refused.
//! - Records longer than [`MAX_FIT_SAMPLES`] are decimated by an integer factor (every
//!   factor-th sample kept; see there why).
//!
//! Files already uniform from t = 0 are returned exactly as written.

pub use crate::csv_text::Separator;
use crate::csv_text::{
    fmt_count, fmt_seconds, fmt_sig, has_crlf, parse_number, strip_bom, Item, Records,
};
use crate::error::{Result, SimError};
use serde::{Deserialize, Serialize};

/// Largest file accepted, bytes (32 MiB: a "10 MB" logger file and room to spare).
pub const MAX_FILE_BYTES: usize = 32 * 1024 * 1024;

/// Most samples an imported experiment keeps; longer records are decimated to it.
///
/// Decimation keeps every `factor`-th sample rather than averaging blocks. For step responses
/// picking is the right choice: the input's step edge stays sharp and at its measured time,
/// input levels stay exact (the initial estimate and the force law look for the last change of
/// the input and for the samples at the held level), and no averaging delay or smoothing of the
/// first overshoot biases fₙ or ζ. Block averaging would act as an anti-alias filter, but the
/// modes identified here are a few hertz, far below the Nyquist frequency of 20,000 samples
/// over any record of a few minutes, and white sensor noise aliases to white noise of the same
/// variance: the samples dropped only cost statistical efficiency, which 20,000 samples spare.
pub const MAX_FIT_SAMPLES: usize = 20_000;

/// Timestamps within this fraction of dt of a uniform grid are accepted as on the grid.
pub const JITTER_TOLERANCE: f64 = 0.05;

/// A unit of length in a header.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LengthUnit {
    /// Metres.
    M,
    /// Millimetres.
    Mm,
    /// Centimetres.
    Cm,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Mm => 1e-3,
            LengthUnit::Cm => 1e-2,
        }
    }

    fn parse(s: &str) -> Option<Self> {
        match s {
            "m" => Some(LengthUnit::M),
            "mm" => Some(LengthUnit::Mm),
            "cm" => Some(LengthUnit::Cm),
            _ => None,
        }
    }
}

/// Choices made on import.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImportOptions {
    /// Unit of bare `x`/`y` columns (no unit in the header).
    pub length_unit: Option<LengthUnit>,
    /// Metres per unit of a raw 0…1 sensor value about the centre 0.5.
    pub raw_m_per_unit: f64,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            length_unit: None,
            raw_m_per_unit: 0.02,
        }
    }
}

/// What drove an axis during an experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum InputKind {
    /// Control current, A.
    CurrentA,
    /// A dimensionless step input.
    Step,
}

/// One experiment: sampled tip displacement (m) and, optionally, the input on each axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Experiment {
    /// The experiment's name (from `# name:` or given on import).
    pub name: String,
    /// Sample times, s, strictly increasing.
    pub t_s: Vec<f64>,
    /// X displacement, m (`None` if the file has no X column).
    pub x_m: Option<Vec<f64>>,
    /// Y displacement, m.
    pub y_m: Option<Vec<f64>>,
    /// X input and its kind.
    pub input_x: Option<(InputKind, Vec<f64>)>,
    /// Y input and its kind.
    pub input_y: Option<(InputKind, Vec<f64>)>,
}

impl Experiment {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Checks what the parser guarantees, for experiments built in code: at least two samples,
    /// strictly increasing finite times, and every column as long as the time column and
    /// finite.
    pub fn validate(&self) -> Result<()> {
        let n = self.t_s.len();
        if n < 2 {
            return Err(data_err(
                0,
                None,
                format!("'{}' has fewer than two samples", self.name),
            ));
        }
        if !self.t_s.windows(2).all(|w| w[1] > w[0]) || !self.t_s.iter().all(|t| t.is_finite()) {
            return Err(data_err(
                0,
                Some("time_s"),
                "times must be finite and strictly increasing",
            ));
        }
        let cols = [
            ("x", self.x_m.as_deref()),
            ("y", self.y_m.as_deref()),
            ("input x", self.input_x.as_ref().map(|i| i.1.as_slice())),
            ("input y", self.input_y.as_ref().map(|i| i.1.as_slice())),
        ];
        for (name, col) in cols {
            if let Some(c) = col {
                if c.len() != n || !c.iter().all(|v| v.is_finite()) {
                    return Err(data_err(
                        0,
                        Some(name),
                        format!("{} values, not {n} finite ones", c.len()),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The sample interval, s, when the sampling is uniform to 1e-6 (relative), else `None`.
    pub fn uniform_dt_s(&self) -> Option<f64> {
        if self.t_s.len() < 2 {
            return None;
        }
        let dt = (self.t_s[self.t_s.len() - 1] - self.t_s[0]) / (self.t_s.len() - 1) as f64;
        let uniform = self
            .t_s
            .windows(2)
            .all(|w| ((w[1] - w[0]) - dt).abs() <= 1e-6 * dt);
        uniform.then_some(dt)
    }

    /// The uniform grid of the samples, when [`Experiment::uniform_dt_s`] finds one.
    pub fn grid(&self) -> Option<SampleGrid> {
        let dt_s = self.uniform_dt_s()?;
        Some(SampleGrid {
            dt_s,
            samples: self.len(),
            duration_s: self.t_s[self.len() - 1] - self.t_s[0],
        })
    }

    /// Every `factor`-th sample, from the first (see [`MAX_FIT_SAMPLES`] for why samples are
    /// picked, not averaged). A factor of 0 or 1 returns a copy.
    pub fn decimated(&self, factor: usize) -> Experiment {
        let f = factor.max(1);
        let pick = |v: &[f64]| v.iter().step_by(f).copied().collect::<Vec<f64>>();
        Experiment {
            name: self.name.clone(),
            t_s: pick(&self.t_s),
            x_m: self.x_m.as_deref().map(pick),
            y_m: self.y_m.as_deref().map(pick),
            input_x: self.input_x.as_ref().map(|(k, v)| (*k, pick(v))),
            input_y: self.input_y.as_ref().map(|(k, v)| (*k, pick(v))),
        }
    }

    /// Writes the experiment in the documented CSV format (displacements in mm).
    pub fn to_csv(&self) -> String {
        let mut out = format!(
            "# FOA Lab experiment\n# name: {}\n",
            self.name.replace('\n', " ")
        );
        let mut header = vec!["time_s".to_string()];
        if self.x_m.is_some() {
            header.push("x_mm".into());
        }
        if self.y_m.is_some() {
            header.push("y_mm".into());
        }
        for (axis, inp) in [("x", &self.input_x), ("y", &self.input_y)] {
            if let Some((kind, _)) = inp {
                header.push(match kind {
                    InputKind::CurrentA => format!("i_{axis}_a"),
                    InputKind::Step => format!("u_{axis}"),
                });
            }
        }
        out.push_str(&header.join(","));
        out.push('\n');
        // Fixed decimals, trailing zeros trimmed: times to 1 ns, displacements to 1 nm,
        // inputs to 1e-9 (far below the sensor's 39 µm step).
        let fixed = |v: f64, decimals: usize| -> String {
            let s = format!("{v:.decimals$}");
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                s
            };
            if s == "-0" {
                "0".into()
            } else {
                s
            }
        };
        for k in 0..self.t_s.len() {
            let mut row = vec![fixed(self.t_s[k], 9)];
            for v in [&self.x_m, &self.y_m].into_iter().flatten() {
                row.push(fixed(v[k] * 1e3, 6));
            }
            for (_, v) in [&self.input_x, &self.input_y].into_iter().flatten() {
                row.push(fixed(v[k], 9));
            }
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }
}

fn data_err(line: usize, column: Option<&str>, message: impl Into<String>) -> SimError {
    SimError::Data {
        line,
        column: column.map(str::to_string),
        message: message.into(),
    }
}

/// The role of one column.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Time,
    Position { x: bool, scale_m: f64 },
    Raw { x: bool },
    Input { x: bool, kind: InputKind },
}

fn role_of(name: &str, opts: &ImportOptions, line: usize) -> Result<Role> {
    let lower = name.trim().to_ascii_lowercase();
    match lower.as_str() {
        "time_s" | "t_s" => return Ok(Role::Time),
        "time" | "t" => {
            return Err(data_err(
                line,
                Some(name),
                "the time column must say its unit: time_s",
            ))
        }
        "raw_x" => return Ok(Role::Raw { x: true }),
        "raw_y" => return Ok(Role::Raw { x: false }),
        "i_x_a" => {
            return Ok(Role::Input {
                x: true,
                kind: InputKind::CurrentA,
            })
        }
        "i_y_a" => {
            return Ok(Role::Input {
                x: false,
                kind: InputKind::CurrentA,
            })
        }
        "u_x" => {
            return Ok(Role::Input {
                x: true,
                kind: InputKind::Step,
            })
        }
        "u_y" => {
            return Ok(Role::Input {
                x: false,
                kind: InputKind::Step,
            })
        }
        "x" | "y" => {
            let unit = opts.length_unit.ok_or_else(|| {
                data_err(
                    line,
                    Some(name),
                    "no unit in the header (write x_mm, x_cm or x_m) and none chosen on import",
                )
            })?;
            return Ok(Role::Position {
                x: lower == "x",
                scale_m: unit.metres(),
            });
        }
        _ => {}
    }
    if let Some((axis, unit)) = lower.split_once('_') {
        if axis == "x" || axis == "y" {
            return match LengthUnit::parse(unit) {
                Some(u) => Ok(Role::Position {
                    x: axis == "x",
                    scale_m: u.metres(),
                }),
                None => Err(data_err(
                    line,
                    Some(name),
                    format!("unknown length unit '{unit}' (use m, mm or cm)"),
                )),
            };
        }
    }
    Err(data_err(
        line,
        Some(name),
        "unknown column (expected time_s, x_<unit>, y_<unit>, raw_x, raw_y, i_x_a, i_y_a, u_x or u_y)",
    ))
}

/// Parses one experiment file. `default_name` names it when the file has no `# name:` line.
///
/// The same as [`parse_experiment_report`] without the report of what was read and changed.
pub fn parse_experiment(
    text: &str,
    default_name: &str,
    opts: &ImportOptions,
) -> Result<Experiment> {
    parse_experiment_report(text, default_name, opts).map(|p| p.experiment)
}

/// An experiment as read from a file, with the report of what was read and changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParsedExperiment {
    /// The experiment, uniformly sampled from t = 0 and at most [`MAX_FIT_SAMPLES`] long.
    pub experiment: Experiment,
    /// How the file was read, and what was changed to make it so.
    pub report: ImportReport,
}

/// A uniform sample grid t_k = k·dt, k = 0 … samples − 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampleGrid {
    /// The sample interval, s.
    pub dt_s: f64,
    /// Number of samples.
    pub samples: usize,
    /// Last time minus first time, s.
    pub duration_s: f64,
}

/// Timestamps accepted as uniform although they jitter: each was moved onto the grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JitterStats {
    /// The grid's interval: the slope of the least-squares line through the timestamps, s.
    pub dt_s: f64,
    /// Largest distance of a timestamp from that line, s.
    pub max_deviation_s: f64,
    /// RMS distance of the timestamps from that line, s.
    pub rms_deviation_s: f64,
}

/// Samples moved onto a uniform grid because the timestamps were too irregular to be jitter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Resampling {
    /// The grid's interval: the median interval of the file, s.
    pub dt_s: f64,
    /// Intervals longer than 1.5·dt (missing samples).
    pub gaps: usize,
    /// The longest interval, s.
    pub largest_gap_s: f64,
    /// The shortest interval, s.
    pub smallest_interval_s: f64,
    /// Samples in the file.
    pub samples_read: usize,
    /// Samples on the grid.
    pub samples: usize,
    /// Grid samples with no file sample within [`JITTER_TOLERANCE`]·dt: displacements
    /// interpolated linearly between their neighbours, inputs held from the sample before.
    pub interpolated: usize,
    /// Largest difference between an interpolated displacement and the nearest measured one,
    /// m: how much the resampling changed the data.
    pub largest_change_m: f64,
}

/// Every `factor`-th sample kept to bring a long record to at most [`MAX_FIT_SAMPLES`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Decimation {
    /// Keep one sample in `factor`.
    pub factor: usize,
    /// Samples before.
    pub samples_before: usize,
    /// Samples after.
    pub samples: usize,
}

/// What [`parse_experiment_report`] read and what it changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImportReport {
    /// The field separator, detected from the header line.
    pub separator: Separator,
    /// True when numbers were written with a decimal comma.
    pub decimal_comma: bool,
    /// True when the file began with a UTF-8 byte-order mark (skipped).
    pub bom: bool,
    /// True when lines end in CRLF.
    pub crlf: bool,
    /// Data rows read.
    pub rows: usize,
    /// Added to every time so that the record starts at 0 (−t₀), s; 0 when it did.
    pub time_shift_s: f64,
    /// Set when jittering timestamps were accepted as uniform and moved onto the grid.
    pub jitter: Option<JitterStats>,
    /// Set when the record was resampled onto a uniform grid.
    pub resampling: Option<Resampling>,
    /// Set when the record was decimated.
    pub decimation: Option<Decimation>,
    /// The grid of the experiment as returned.
    pub grid: SampleGrid,
}

impl ImportReport {
    /// What was read and changed, one sentence each (nothing for a plain comma-separated file
    /// sampled uniformly from t = 0).
    pub fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        let sep = match self.separator {
            Separator::Comma => None,
            Separator::Semicolon => Some("Semicolon-separated"),
            Separator::Tab => Some("Tab-separated"),
        };
        match (sep, self.decimal_comma) {
            (Some(s), true) => notes.push(format!("{s} with decimal commas.")),
            (Some(s), false) => notes.push(format!("{s}.")),
            (None, true) => notes.push("Decimal commas.".into()),
            (None, false) => {}
        }
        if self.bom {
            notes.push("A UTF-8 byte-order mark at the start was skipped.".into());
        }
        if self.time_shift_s != 0.0 {
            notes.push(format!(
                "Times shifted by {} s to start at 0.",
                fmt_sig(self.time_shift_s, 15)
            ));
        }
        if let Some(j) = &self.jitter {
            notes.push(format!(
                "Timestamps jitter by up to {} % of dt ({}); accepted as uniform {}.",
                fmt_sig(100.0 * j.max_deviation_s / j.dt_s, 2),
                fmt_seconds(j.max_deviation_s, 2),
                fmt_seconds(j.dt_s, 6)
            ));
        }
        if let Some(r) = &self.resampling {
            let irregular = if r.gaps > 0 {
                format!(
                    "{} gap{} up to {}",
                    fmt_count(r.gaps),
                    if r.gaps == 1 { "" } else { "s" },
                    fmt_seconds(r.largest_gap_s, 3)
                )
            } else {
                format!(
                    "intervals from {} to {}",
                    fmt_seconds(r.smallest_interval_s, 3),
                    fmt_seconds(r.largest_gap_s, 3)
                )
            };
            notes.push(format!(
                "Resampled onto a uniform {} grid (displacements linear, inputs held): {irregular}; \
                 {} of {} samples interpolated, largest change {} mm.",
                fmt_seconds(r.dt_s, 6),
                fmt_count(r.interpolated),
                fmt_count(r.samples),
                fmt_sig(r.largest_change_m * 1e3, 2)
            ));
        }
        if let Some(d) = &self.decimation {
            notes.push(format!(
                "Decimated by {} to {} samples.",
                fmt_count(d.factor),
                fmt_count(d.samples)
            ));
        }
        notes
    }
}

/// The columns of a file being read.
struct Table {
    roles: Vec<Role>,
    names: Vec<String>,
    cols: Vec<Vec<f64>>,
    /// The 1-based line of each row.
    lines: Vec<usize>,
    time: usize,
}

fn header_roles<'f>(
    fields: impl Iterator<Item = &'f str>,
    opts: &ImportOptions,
    line: usize,
) -> Result<Table> {
    let names: Vec<String> = fields.map(str::to_string).collect();
    let mut rs = Vec::with_capacity(names.len());
    for n in &names {
        let r = role_of(n, opts, line)?;
        if rs.contains(&r) {
            return Err(data_err(line, Some(n), "this column appears twice"));
        }
        rs.push(r);
    }
    let Some(time) = rs.iter().position(|r| *r == Role::Time) else {
        return Err(data_err(line, None, "missing column time_s"));
    };
    let has_pos = rs
        .iter()
        .any(|r| matches!(r, Role::Position { .. } | Role::Raw { .. }));
    if !has_pos {
        return Err(data_err(
            line,
            None,
            "missing a displacement column (x_mm, y_mm, raw_x, ...)",
        ));
    }
    for axis in [true, false] {
        let count = rs
            .iter()
            .filter(|r| match r {
                Role::Position { x, .. } | Role::Raw { x } => *x == axis,
                _ => false,
            })
            .count();
        let inputs = rs
            .iter()
            .filter(|r| matches!(r, Role::Input { x, .. } if *x == axis))
            .count();
        if count > 1 || inputs > 1 {
            return Err(data_err(
                line,
                None,
                format!(
                    "more than one {} column for the {} axis",
                    if count > 1 { "displacement" } else { "input" },
                    if axis { "X" } else { "Y" }
                ),
            ));
        }
    }
    Ok(Table {
        cols: vec![Vec::new(); rs.len()],
        roles: rs,
        names,
        lines: Vec::new(),
        time,
    })
}

/// Parses one experiment file and reports what was read and changed (see the module docs):
/// the separator and decimal comma, a byte-order mark, times shifted to start at 0, jitter
/// accepted as uniform, gaps resampled, and long records decimated to [`MAX_FIT_SAMPLES`].
/// The experiment returned always satisfies [`Experiment::uniform_dt_s`].
pub fn parse_experiment_report(
    text: &str,
    default_name: &str,
    opts: &ImportOptions,
) -> Result<ParsedExperiment> {
    if text.len() > MAX_FILE_BYTES {
        return Err(data_err(
            0,
            None,
            format!(
                "the file is {:.1} MB; files over {} MiB ({:.1} MB) are refused",
                text.len() as f64 / 1e6,
                MAX_FILE_BYTES / (1024 * 1024),
                MAX_FILE_BYTES as f64 / 1e6
            ),
        ));
    }
    if !(opts.raw_m_per_unit.is_finite() && opts.raw_m_per_unit > 0.0) {
        return Err(SimError::InvalidArgument(
            "the raw sensor scale must be positive".into(),
        ));
    }
    let (text, bom) = strip_bom(text);
    let mut name = default_name.to_string();
    let mut table: Option<Table> = None;
    let mut separator = Separator::Comma;
    let mut decimal_comma = false;
    let mut records = Records::new(text);
    while let Some(item) = records.next() {
        let line = match item {
            Ok(Item::Comment(comment)) => {
                if let Some(n) = comment.trim().strip_prefix("name:") {
                    name = n.trim().to_string();
                }
                continue;
            }
            Ok(Item::Record(line)) => line,
            Err(e) => {
                let what = if table.is_some() { "row" } else { "header" };
                return Err(data_err(
                    e.line,
                    None,
                    format!("unreadable {what}: {}", e.message),
                ));
            }
        };
        let Some(tab) = table.as_mut() else {
            separator = records.separator().unwrap_or(Separator::Comma);
            table = Some(header_roles(records.fields(), opts, line)?);
            continue;
        };
        let fields = records.fields();
        if fields.len() != tab.roles.len() {
            return Err(data_err(
                line,
                None,
                format!(
                    "{} fields where the header has {} (ragged row)",
                    fields.len(),
                    tab.roles.len()
                ),
            ));
        }
        for (k, field) in fields.enumerate() {
            let Some(v) = parse_number(field, separator.allows_decimal_comma(), &mut decimal_comma)
            else {
                let hint = if field.contains(',') && !separator.allows_decimal_comma() {
                    " (a decimal comma needs ';' or tab as the separator)"
                } else {
                    ""
                };
                return Err(data_err(
                    line,
                    Some(&tab.names[k]),
                    format!("'{field}' is not a number{hint}"),
                ));
            };
            if !v.is_finite() {
                return Err(data_err(
                    line,
                    Some(&tab.names[k]),
                    format!("'{field}' is not a finite number"),
                ));
            }
            match tab.roles[k] {
                Role::Time => {
                    if let Some(&prev) = tab.cols[k].last() {
                        if v == prev {
                            return Err(data_err(
                                line,
                                Some(&tab.names[k]),
                                format!("duplicate time {v} s"),
                            ));
                        }
                        if v < prev {
                            return Err(data_err(
                                line,
                                Some(&tab.names[k]),
                                format!("time goes backwards ({v} s after {prev} s)"),
                            ));
                        }
                    }
                }
                Role::Raw { .. } if !(0.0..=1.0).contains(&v) => {
                    return Err(data_err(
                        line,
                        Some(&tab.names[k]),
                        format!("raw sensor value {v} outside 0…1"),
                    ));
                }
                _ => {}
            }
            tab.cols[k].push(v);
        }
        tab.lines.push(line);
    }
    let Some(mut tab) = table else {
        return Err(data_err(0, None, "no header row (the file is empty)"));
    };
    let rows = tab.lines.len();
    if rows < 2 {
        return Err(data_err(0, None, "fewer than two samples"));
    }
    // Scale the displacements to metres.
    for (r, col) in tab.roles.iter().zip(tab.cols.iter_mut()) {
        match *r {
            Role::Position { scale_m, .. } => col.iter_mut().for_each(|v| *v *= scale_m),
            Role::Raw { .. } => col
                .iter_mut()
                .for_each(|v| *v = (*v - 0.5) * opts.raw_m_per_unit),
            _ => {}
        }
    }
    // Start at t = 0.
    let t0 = tab.cols[tab.time][0];
    let time_shift_s = if t0 != 0.0 { -t0 } else { 0.0 };
    if t0 != 0.0 {
        tab.cols[tab.time].iter_mut().for_each(|t| *t -= t0);
    }
    let (jitter, resampling) = make_uniform(&mut tab)?;
    let mut exp = Experiment {
        name,
        t_s: Vec::new(),
        x_m: None,
        y_m: None,
        input_x: None,
        input_y: None,
    };
    for (r, col) in tab.roles.into_iter().zip(tab.cols) {
        match r {
            Role::Time => exp.t_s = col,
            Role::Position { x, .. } | Role::Raw { x } => {
                if x {
                    exp.x_m = Some(col);
                } else {
                    exp.y_m = Some(col);
                }
            }
            Role::Input { x, kind } => {
                if x {
                    exp.input_x = Some((kind, col));
                } else {
                    exp.input_y = Some((kind, col));
                }
            }
        }
    }
    let decimation = (exp.len() > MAX_FIT_SAMPLES).then(|| {
        let factor = exp.len().div_ceil(MAX_FIT_SAMPLES);
        let before = exp.len();
        exp = exp.decimated(factor);
        Decimation {
            factor,
            samples_before: before,
            samples: exp.len(),
        }
    });
    if exp.uniform_dt_s().is_none() {
        // Times uniform to 1e-6 of dt may lose that by decimation's longer interval: put them
        // on the grid they are on to within that.
        let n = exp.len();
        let dt = (exp.t_s[n - 1] - exp.t_s[0]) / (n - 1) as f64;
        for (k, t) in exp.t_s.iter_mut().enumerate() {
            *t = k as f64 * dt;
        }
    }
    let grid = exp.grid().ok_or_else(|| {
        // Not reached: the times were made uniform above.
        data_err(0, Some("time_s"), "the times could not be made uniform")
    })?;
    Ok(ParsedExperiment {
        experiment: exp,
        report: ImportReport {
            separator,
            decimal_comma,
            bom,
            crlf: has_crlf(text),
            rows,
            time_shift_s,
            jitter,
            resampling,
            decimation,
            grid,
        },
    })
}

/// True when the times are uniform to the tolerance of [`Experiment::uniform_dt_s`].
fn is_uniform(t: &[f64]) -> bool {
    let n = t.len();
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    t.windows(2)
        .all(|w| ((w[1] - w[0]) - dt).abs() <= 1e-6 * dt)
}

/// Makes the time column (starting at 0) uniform: untouched when it is; snapped onto the grid
/// t_k = k·dt, dt the least-squares interval, when every timestamp is within
/// [`JITTER_TOLERANCE`]·dt of the best line a + k·dt; else resampled onto the grid of the
/// median interval.
fn make_uniform(tab: &mut Table) -> Result<(Option<JitterStats>, Option<Resampling>)> {
    let t = &tab.cols[tab.time];
    let n = t.len();
    if is_uniform(t) {
        return Ok((None, None));
    }
    // The grid a + k·dt that fits the timestamps best (least squares): the jitter is what is
    // left, free of the chance jitter of the first and last samples.
    let k_mean = (n - 1) as f64 / 2.0;
    let t_mean = t.iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx) = (0.0f64, 0.0f64);
    for (k, &tk) in t.iter().enumerate() {
        let dk = k as f64 - k_mean;
        sxy += dk * (tk - t_mean);
        sxx += dk * dk;
    }
    let dt = sxy / sxx;
    let a = t_mean - dt * k_mean;
    let (mut max_dev, mut sum_sq) = (0.0f64, 0.0f64);
    for (k, &tk) in t.iter().enumerate() {
        let d = (tk - a - k as f64 * dt).abs();
        max_dev = max_dev.max(d);
        sum_sq += d * d;
    }
    if max_dev <= JITTER_TOLERANCE * dt {
        let stats = JitterStats {
            dt_s: dt,
            max_deviation_s: max_dev,
            rms_deviation_s: (sum_sq / n as f64).sqrt(),
        };
        let col = &mut tab.cols[tab.time];
        for (k, tk) in col.iter_mut().enumerate() {
            *tk = k as f64 * dt;
        }
        return Ok((Some(stats), None));
    }
    resample(tab).map(|r| (None, Some(r)))
}

fn resample(tab: &mut Table) -> Result<Resampling> {
    let t = &tab.cols[tab.time];
    let n = t.len();
    let mut intervals: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let (mut smallest, mut largest, mut largest_at) = (f64::INFINITY, 0.0f64, 0usize);
    for (k, &d) in intervals.iter().enumerate() {
        smallest = smallest.min(d);
        if d > largest {
            largest = d;
            largest_at = k + 1;
        }
    }
    let mid = intervals.len() / 2;
    let (_, &mut dt, _) = intervals.select_nth_unstable_by(mid, f64::total_cmp);
    let gaps = t.windows(2).filter(|w| w[1] - w[0] > 1.5 * dt).count();
    let span = t[n - 1] / dt + JITTER_TOLERANCE;
    // More than half the grid interpolated is no longer the file's data.
    if !(span.is_finite() && span < (2 * n) as f64) {
        return Err(data_err(
            tab.lines[largest_at],
            Some(&tab.names[tab.time]),
            format!(
                "the times are too irregular to resample: the median interval is {} but the \
                 record spans {} (a gap of {} ends here); more than half the samples would be \
                 invented",
                fmt_seconds(dt, 4),
                fmt_seconds(t[n - 1], 4),
                fmt_seconds(largest, 4)
            ),
        ));
    }
    let m = span.floor() as usize + 1;
    let tol = JITTER_TOLERANCE * dt;
    // For each grid point: the file sample it takes (snapped), or the pair it interpolates.
    enum Source {
        Sample(usize),
        Between(usize, f64),
    }
    let mut sources = Vec::with_capacity(m);
    let mut i = 0usize;
    for j in 0..m {
        let g = j as f64 * dt;
        while i + 1 < n && t[i + 1] <= g {
            i += 1;
        }
        if (g - t[i]).abs() <= tol {
            sources.push(Source::Sample(i));
        } else if i + 1 < n && (t[i + 1] - g).abs() <= tol {
            sources.push(Source::Sample(i + 1));
        } else if i + 1 < n {
            sources.push(Source::Between(i, (g - t[i]) / (t[i + 1] - t[i])));
        } else {
            // Past the last sample by less than the tolerance: hold it.
            sources.push(Source::Sample(n - 1));
        }
    }
    let interpolated = sources
        .iter()
        .filter(|s| matches!(s, Source::Between(..)))
        .count();
    let mut largest_change = 0.0f64;
    for (k, role) in tab.roles.iter().enumerate() {
        let col = &tab.cols[k];
        let new: Vec<f64> = match role {
            Role::Time => (0..m).map(|j| j as f64 * dt).collect(),
            Role::Position { .. } | Role::Raw { .. } => sources
                .iter()
                .map(|s| match *s {
                    Source::Sample(i) => col[i],
                    Source::Between(i, f) => {
                        let v = col[i] + f * (col[i + 1] - col[i]);
                        let nearest = if f < 0.5 { col[i] } else { col[i + 1] };
                        largest_change = largest_change.max((v - nearest).abs());
                        v
                    }
                })
                .collect(),
            // Inputs are piecewise constant (a driver holds each level): the level in force.
            Role::Input { .. } => sources
                .iter()
                .map(|s| match *s {
                    Source::Sample(i) | Source::Between(i, _) => col[i],
                })
                .collect(),
        };
        tab.cols[k] = new;
    }
    Ok(Resampling {
        dt_s: dt,
        gaps,
        largest_gap_s: largest,
        smallest_interval_s: smallest,
        samples_read: n,
        samples: m,
        interpolated,
        largest_change_m: largest_change,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Experiment> {
        parse_experiment(text, "test", &ImportOptions::default())
    }

    fn err_at(text: &str) -> (usize, Option<String>, String) {
        match parse(text) {
            Err(SimError::Data {
                line,
                column,
                message,
            }) => (line, column, message),
            other => panic!("expected a data error, got {other:?}"),
        }
    }

    #[test]
    fn reads_the_documented_format_and_round_trips() {
        let text = "# FOA Lab experiment\n# name: X step\ntime_s,x_mm,y_cm,i_x_a\n0,1.5,0.1,0.2\n0.01,2.5,0.2,0.2\n\n0.02,3.5,0.3,0\n";
        let e = parse(text).unwrap();
        assert_eq!(e.name, "X step");
        assert_eq!(e.t_s, vec![0.0, 0.01, 0.02]);
        let x = e.x_m.as_ref().unwrap();
        assert!((x[0] - 1.5e-3).abs() < 1e-15 && (x[2] - 3.5e-3).abs() < 1e-15);
        assert!((e.y_m.as_ref().unwrap()[1] - 2e-3).abs() < 1e-15);
        assert_eq!(e.input_x.as_ref().unwrap().0, InputKind::CurrentA);
        assert!(e.uniform_dt_s().is_some());
        let back = parse(&e.to_csv()).unwrap();
        assert_eq!(back.name, e.name);
        for (a, b) in back.x_m.unwrap().iter().zip(e.x_m.unwrap()) {
            assert!((a - b).abs() < 1e-15);
        }
    }

    #[test]
    fn names_the_line_and_column_of_each_problem() {
        let (l, c, m) = err_at("time_s,x_mm\n0,1\n0.01,abc\n");
        assert_eq!((l, c.as_deref()), (3, Some("x_mm")));
        assert!(m.contains("not a number"), "{m}");
        let (l, c, m) = err_at("time_s,x_mm\n0,1\n0,2\n");
        assert_eq!((l, c.as_deref()), (3, Some("time_s")));
        assert!(m.contains("duplicate"), "{m}");
        let (l, _, m) = err_at("time_s,x_mm\n0,1\n0.02,2\n0.01,2\n");
        assert_eq!(l, 4);
        assert!(m.contains("backwards"), "{m}");
        let (l, _, m) = err_at("time_s,x_mm\n0,1\n0.01,2,3\n");
        assert_eq!(l, 3);
        assert!(m.contains("ragged"), "{m}");
        let (l, c, _) = err_at("time_s,x_mm\n0,NaN\n");
        assert_eq!((l, c.as_deref()), (2, Some("x_mm")));
        let (l, _, m) = err_at("x_mm,y_mm\n1,2\n");
        assert_eq!(l, 1);
        assert!(m.contains("time_s"), "{m}");
        let (_, c, m) = err_at("time_s,x_furlong\n0,1\n");
        assert_eq!(c.as_deref(), Some("x_furlong"));
        assert!(m.contains("unit"), "{m}");
        let (_, c, m) = err_at("time_s,x\n0,1\n");
        assert_eq!(c.as_deref(), Some("x"));
        assert!(m.contains("no unit"), "{m}");
        let (l, _, _) = err_at("");
        assert_eq!(l, 0);
        let (_, _, m) = err_at("time_s,x_mm,x_cm\n0,1,2\n");
        assert!(m.contains("more than one"), "{m}");
        let big = "time_s,x_mm\n".to_string() + &"0,0\n".repeat(9_000_000);
        let (l, _, m) = err_at(&big);
        assert_eq!(l, 0);
        assert!(m.contains("32 MiB"), "{m}");
    }

    #[test]
    fn units_chosen_on_import_and_raw_sensor_files() {
        let opts = ImportOptions {
            length_unit: Some(LengthUnit::Cm),
            ..ImportOptions::default()
        };
        let e = parse_experiment("time_s,x\n0,1\n0.01,2\n", "a", &opts).unwrap();
        assert!((e.x_m.unwrap()[1] - 0.02).abs() < 1e-15);
        let e = parse("time_s,raw_x,raw_y\n0,0.5,0.75\n0.01,1,0\n").unwrap();
        let (x, y) = (e.x_m.unwrap(), e.y_m.unwrap());
        assert_eq!(x[0], 0.0);
        assert!((y[0] - 0.005).abs() < 1e-15, "0.25 units × 2 cm");
        assert!((x[1] - 0.01).abs() < 1e-15 && (y[1] + 0.01).abs() < 1e-15);
        let (_, c, m) = err_at("time_s,raw_x\n0,1.5\n");
        assert_eq!(c.as_deref(), Some("raw_x"));
        assert!(m.contains("0…1"), "{m}");
    }

    fn report(text: &str) -> ParsedExperiment {
        match parse_experiment_report(text, "test", &ImportOptions::default()) {
            Ok(p) => p,
            Err(e) => panic!("{e}"),
        }
    }

    /// A 100 Hz step response (mm) with an input, `n` rows, times from `times(k)`.
    fn logger_rows(n: usize, times: impl Fn(usize) -> String, sep: &str, comma: bool) -> String {
        let mut s = String::new();
        for k in 0..n {
            let t = k as f64 * 0.01;
            let x = 1.5 * (1.0 - (-t).exp() * (13.0 * t).cos());
            let mut row = format!(
                "{}{sep}{x:.4}{sep}{}",
                times(k),
                if t < 2.0 { 0.2 } else { 0.0 }
            );
            if comma {
                row = row.replace('.', ",");
            }
            s.push_str(&row);
            s.push('\n');
        }
        s
    }

    /// A deterministic jitter in ±1.
    fn wobble(k: usize) -> f64 {
        let h = (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
        2.0 * (h as f64 / (1u64 << 53) as f64) - 1.0
    }

    #[test]
    fn semicolons_and_tabs_with_decimal_commas() {
        let clean = "time_s,x_mm,i_x_a\n".to_string()
            + &logger_rows(300, |k| format!("{:.2}", k as f64 * 0.01), ",", false);
        let want = parse(&clean).unwrap();
        for (sep, note) in [(";", "Semicolon-separated"), ("\t", "Tab-separated")] {
            let text = format!("time_s{sep}x_mm{sep}i_x_a\n")
                + &logger_rows(300, |k| format!("{:.2}", k as f64 * 0.01), sep, true);
            assert!(text.contains("0,01"), "decimal commas in the file");
            let p = report(&text);
            assert_eq!(p.experiment, want);
            assert!(p.report.decimal_comma);
            assert_eq!(p.report.rows, 300);
            assert_eq!(
                p.report.notes(),
                [format!("{note} with decimal commas.")],
                "{sep:?}"
            );
        }
        // Points still work with semicolons; commas in a comma file are refused with a hint.
        let p = report("time_s;x_mm\n0;1.5\n0.01;2.5\n");
        assert_eq!(p.report.separator, Separator::Semicolon);
        assert!(!p.report.decimal_comma);
        assert_eq!(p.report.notes(), ["Semicolon-separated."]);
        let (l, c, m) = err_at("time_s;x_mm\n0;1,5\n0,01;2,5x\n");
        assert_eq!((l, c.as_deref()), (3, Some("x_mm")));
        assert!(m.contains("not a number"), "{m}");
        let (l, _, m) = err_at("time_s,x_mm\n0,1,5\n");
        assert_eq!(l, 2);
        assert!(m.contains("ragged"), "{m}");
        let (l, c, m) = err_at("time_s;x_mm\n0;1.234,5\n");
        assert_eq!((l, c.as_deref()), (2, Some("x_mm")));
        assert!(m.contains("not a number"), "{m}");
        let (l, _, m) = err_at("\"time_s,x_mm\n0,1\n");
        assert_eq!(l, 1);
        assert!(m.contains("quote"), "{m}");
    }

    #[test]
    fn byte_order_mark_crlf_and_comments_before_the_header() {
        let text = "\u{feff}# logger v2\r\n# name: bench run\r\n\r\n#\r\n\"time_s\",\"x_mm\"\r\n0,1\r\n0.01,2\r\n# a comment among the rows\r\n0.02,3\r\n";
        let p = report(text);
        assert_eq!(p.experiment.name, "bench run");
        assert_eq!(p.experiment.t_s, vec![0.0, 0.01, 0.02]);
        assert!(p.report.bom && p.report.crlf);
        assert_eq!(p.report.separator, Separator::Comma);
        assert_eq!(
            p.report.notes(),
            ["A UTF-8 byte-order mark at the start was skipped."]
        );
        // Errors count lines as an editor does, BOM and CRLF notwithstanding.
        let (l, c, _) = err_at("\u{feff}# c\r\ntime_s,x_mm\r\n0,1\r\n0.01,x\r\n");
        assert_eq!((l, c.as_deref()), (4, Some("x_mm")));
    }

    #[test]
    fn absolute_times_are_shifted_to_start_at_zero() {
        let text = "time_s,x_mm,i_x_a\n".to_string()
            + &logger_rows(
                500,
                |k| format!("{:.2}", 1000.0 + k as f64 * 0.01),
                ",",
                false,
            );
        let p = report(&text);
        assert_eq!(p.report.time_shift_s, -1000.0);
        assert_eq!(
            p.report.notes(),
            ["Times shifted by −1000 s to start at 0."]
        );
        let e = &p.experiment;
        assert_eq!(e.t_s[0], 0.0);
        assert!((e.t_s[499] - 4.99).abs() < 1e-9);
        let dt = e.uniform_dt_s().unwrap();
        assert!((dt - 0.01).abs() < 1e-9);
        assert_eq!(p.report.grid.samples, 500);
    }

    #[test]
    fn jitter_of_20_us_at_100_hz_is_accepted_as_uniform() {
        let text = "time_s,x_mm,i_x_a\n".to_string()
            + &logger_rows(
                3001,
                |k| format!("{:.4}", 45e-6 + k as f64 * 0.01 + 20e-6 * wobble(k)),
                ",",
                false,
            );
        // The clock is 45 µs off the printed grid, so the jitter shows in the 4th decimal:
        // intervals of 0.0099, 0.01 and 0.0101 s.
        assert!(text.contains("\n0.0199,") || text.contains("\n0.0201,"));
        let p = report(&text);
        let j = p.report.jitter.expect("jitter accepted");
        assert!(p.report.resampling.is_none());
        assert!((j.dt_s - 0.01).abs() < 1e-7, "{}", j.dt_s);
        assert!(
            j.max_deviation_s > 1e-5 && j.max_deviation_s < 1e-4,
            "{j:?}"
        );
        let e = &p.experiment;
        assert_eq!(e.len(), 3001);
        assert!(e.uniform_dt_s().is_some());
        for (k, t) in e.t_s.iter().enumerate() {
            assert!((t - k as f64 * j.dt_s).abs() < 1e-12);
        }
        let notes: Vec<String> = p
            .report
            .notes()
            .into_iter()
            .filter(|n| !n.starts_with("Times shifted"))
            .collect();
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(
            notes[0].starts_with("Timestamps jitter by up to ")
                && notes[0].contains("% of dt (")
                && notes[0].ends_with("µs); accepted as uniform 0.01 s."),
            "{notes:?}"
        );
        // The values are the file's.
        let clean = parse(
            &("time_s,x_mm,i_x_a\n".to_string()
                + &logger_rows(3001, |k| format!("{:.2}", k as f64 * 0.01), ",", false)),
        )
        .unwrap();
        assert_eq!(e.x_m, clean.x_m);
        assert_eq!(e.input_x, clean.input_x);
    }

    #[test]
    fn gaps_are_resampled_and_the_change_reported() {
        // 3001 samples at 100 Hz with 12 gaps of 1 to 4 missing samples.
        let dropped: Vec<usize> = (0..12)
            .flat_map(|g| {
                let start = 100 + 230 * g;
                (start..start + 1 + g % 4).collect::<Vec<_>>()
            })
            .collect();
        let full = logger_rows(3001, |k| format!("{:.2}", k as f64 * 0.01), ",", false);
        let kept: String = full
            .lines()
            .enumerate()
            .filter(|(k, _)| !dropped.contains(k))
            .map(|(_, l)| format!("{l}\n"))
            .collect();
        let p = report(&("time_s,x_mm,i_x_a\n".to_string() + &kept));
        let r = p.report.resampling.expect("resampled");
        assert_eq!(r.gaps, 12);
        assert!((r.largest_gap_s - 0.05).abs() < 1e-9, "{r:?}");
        assert_eq!(r.samples, 3001);
        assert_eq!(r.interpolated, dropped.len());
        assert_eq!(r.samples_read, 3001 - dropped.len());
        assert!(
            r.largest_change_m > 0.0 && r.largest_change_m < 1e-3,
            "{r:?}"
        );
        let e = &p.experiment;
        assert!(e.uniform_dt_s().is_some());
        assert_eq!(e.len(), 3001);
        // Interpolated values lie near the truth; inputs keep their two levels.
        let truth = parse(&("time_s,x_mm,i_x_a\n".to_string() + &full)).unwrap();
        let (x, xt) = (e.x_m.as_ref().unwrap(), truth.x_m.as_ref().unwrap());
        for k in 0..3001 {
            assert!((x[k] - xt[k]).abs() < 2e-4, "sample {k}");
        }
        assert!(e
            .input_x
            .as_ref()
            .unwrap()
            .1
            .iter()
            .all(|u| *u == 0.2 || *u == 0.0));
        let notes = p.report.notes();
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(
            notes[0].starts_with(
                "Resampled onto a uniform 0.01 s grid (displacements linear, inputs held): \
                 12 gaps up to 0.05 s; 30 of 3,001 samples interpolated, largest change "
            ),
            "{notes:?}"
        );
        // A record that would be mostly invented is refused at the gap.
        let (l, c, m) = err_at("time_s,x_mm\n0,0\n0.01,0\n0.02,0\n100,0\n");
        assert_eq!((l, c.as_deref()), (5, Some("time_s")));
        assert!(m.contains("too irregular"), "{m}");
    }

    #[test]
    fn long_records_are_decimated_by_picking() {
        let n = 300_001;
        let text = "time_s,x_mm,i_x_a\n".to_string()
            + &logger_rows(n, |k| format!("{:.3}", k as f64 * 0.001), ",", false);
        let p = report(&text);
        let d = p.report.decimation.expect("decimated");
        assert_eq!((d.factor, d.samples_before), (16, n));
        assert_eq!(d.samples, n.div_ceil(16));
        assert!(d.samples <= MAX_FIT_SAMPLES);
        let e = &p.experiment;
        assert_eq!(e.len(), d.samples);
        assert!((e.uniform_dt_s().unwrap() - 0.016).abs() < 1e-9);
        assert_eq!(p.report.grid.samples, e.len());
        assert_eq!(p.report.notes(), ["Decimated by 16 to 18,751 samples."]);
        // Picking keeps the input's levels exact and the release edge within one new sample.
        let u = &e.input_x.as_ref().unwrap().1;
        assert!(u.iter().all(|v| *v == 0.2 || *v == 0.0));
        let release = u.iter().position(|v| *v == 0.0).unwrap();
        // (The rows' values are those of a 100 Hz record: the release is at row 200, 0.2 s.)
        assert!((e.t_s[release] - 0.2).abs() <= 0.016, "{}", e.t_s[release]);
    }

    #[test]
    fn reports_round_trip_through_serde() {
        let p = report("time_s;x_mm\n5;1,5\n5,01;2,5\n5,03;2,5\n");
        let json = serde_json::to_string(&p).unwrap();
        let back: ParsedExperiment = serde_json::from_str(&json).unwrap();
        assert_eq!(back.report.notes(), p.report.notes());
        assert_eq!(back.experiment.len(), p.experiment.len());
        assert!(p.report.resampling.is_some());
        assert_eq!(p.report.notes().len(), 3, "{:?}", p.report.notes());
    }
}
