//! Plot functions, generic over plotters' `DrawingBackend` so they run on a canvas in the
//! browser and on a recording backend in native tests. They draw data; they compute nothing
//! but axis ranges.

use plotters::coord::Shift;
use plotters::prelude::*;
use sim_core::Bode;

/// A plotting failure, as text for the UI.
pub type PlotError = String;

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    e.to_string()
}

/// Finite (x, y) pairs only: a NaN or infinity never reaches a plot.
fn finite_points(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect()
}

/// At most about `max` points by min–max decimation: the samples are split into `max / 2`
/// consecutive buckets and each keeps its lowest and highest point (in their order), plus the
/// first and last sample. A canvas a few hundred pixels wide shows no more, the envelope of an
/// oscillation survives (every-k-th sampling would alias it), and a 10 000-point line would
/// cost a frame.
fn thin(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max || max < 4 {
        return points;
    }
    let buckets = max / 2 - 1;
    let size = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(max);
    out.push(points[0]);
    for chunk in points[1..points.len() - 1].chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out.push(points[points.len() - 1]);
    out
}

/// Light grid lines between two labelled ones (plotters draws up to ten, each a canvas stroke:
/// on a page of ten plots they cost more than the data).
const LIGHT_LINES: usize = 4;

/// Most points a line plot draws.
const MAX_LINE_POINTS: usize = 1200;

/// A padded range covering the values; a degenerate range is widened so the axis is valid.
fn padded_range(values: impl Iterator<Item = f64>, pad_frac: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-300 {
        let w = lo.abs().max(1.0) * 0.1;
        return (lo - w, hi + w);
    }
    (lo - pad_frac * span, hi + pad_frac * span)
}

/// Where a chart's plotting area lies on its canvas and what its axes span: enough to turn a
/// pointer position into data values (the pointer read-out). Plain data, so it is tested
/// natively against the same drawing code the browser runs.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChartMap {
    /// Canvas pixel columns of the x range's start and end.
    pub px: (f64, f64),
    /// Canvas pixel rows of the y range's start and end.
    pub py: (f64, f64),
    /// The x range (start, end), in the axis's unit.
    pub x: (f64, f64),
    /// The y range (start, end).
    pub y: (f64, f64),
    /// Whether the x axis is logarithmic.
    pub x_log: bool,
    /// The axes' descriptions, e.g. "time (s)".
    pub desc: (String, String),
}

/// The charts of one drawing (two for a Bode plot), as the pointer read-out needs them.
pub type Charts = Vec<ChartMap>;

impl ChartMap {
    /// The data point under canvas pixel (`px`, `py`), or `None` outside the plotting area.
    pub fn data_at(&self, px: f64, py: f64) -> Option<(f64, f64)> {
        let tx = (px - self.px.0) / (self.px.1 - self.px.0);
        let ty = (py - self.py.0) / (self.py.1 - self.py.0);
        if !(0.0..=1.0).contains(&tx) || !(0.0..=1.0).contains(&ty) {
            return None;
        }
        let x = if self.x_log {
            (self.x.0.ln() + tx * (self.x.1.ln() - self.x.0.ln())).exp()
        } else {
            self.x.0 + tx * (self.x.1 - self.x.0)
        };
        let y = self.y.0 + ty * (self.y.1 - self.y.0);
        (x.is_finite() && y.is_finite()).then_some((x, y))
    }
}

/// The [`ChartMap`] of a drawn chart: its ranges' ends mapped to canvas pixels by plotters.
fn chart_map<DB: DrawingBackend, X, Y>(
    chart: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_log: bool,
    (x_desc, y_desc): (&str, &str),
) -> ChartMap
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let a = chart.backend_coord(&(xr.start, yr.start));
    let b = chart.backend_coord(&(xr.end, yr.end));
    ChartMap {
        px: (f64::from(a.0), f64::from(b.0)),
        py: (f64::from(a.1), f64::from(b.1)),
        x: (xr.start, xr.end),
        y: (yr.start, yr.end),
        x_log,
        desc: (x_desc.to_string(), y_desc.to_string()),
    }
}

/// Marks drawn on the time-response plot.
#[derive(Debug, Clone, Default)]
pub struct StepMarks {
    /// Final value; a dashed line and the ±band are drawn around it.
    pub y_final: Option<f64>,
    /// Half-width of the settling band (same unit as y).
    pub band: Option<f64>,
    /// Settling time, s: a vertical line.
    pub settling_time_s: Option<f64>,
}

/// Draws a time response `y(t)` with its settling band and settling time.
pub fn draw_time_response<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t_s: &[f64],
    y: &[f64],
    y_desc: &str,
    marks: &StepMarks,
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let pts = thin(finite_points(t_s, y), MAX_LINE_POINTS);
    let (t0, t1) = padded_range(pts.iter().map(|p| p.0), 0.0);
    let extra = marks.y_final.into_iter();
    let (y0, y1) = padded_range(pts.iter().map(|p| p.1).chain(extra), 0.05);
    let mut chart = ChartBuilder::on(root)
        .margin(12)
        .caption("Step response", ("sans-serif", 16))
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_desc)
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(LIGHT_LINES)
        .draw()
        .map_err(err)?;
    if let (Some(yf), Some(band)) = (marks.y_final, marks.band) {
        for level in [yf - band, yf + band] {
            chart
                .draw_series(LineSeries::new(
                    [(t0, level), (t1, level)],
                    RGBColor(150, 150, 150).stroke_width(1),
                ))
                .map_err(err)?;
        }
    }
    chart
        .draw_series(LineSeries::new(pts, BLUE.stroke_width(2)))
        .map_err(err)?
        .label("y(t)");
    if let Some(ts) = marks.settling_time_s.filter(|v| v.is_finite()) {
        chart
            .draw_series(LineSeries::new(
                [(ts, y0), (ts, y1)],
                RGBColor(200, 60, 60).stroke_width(1),
            ))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(vec![chart_map(&chart, false, ("time (s)", y_desc))])
}

/// Draws the bent string of one mode: the string hangs from the clamp at the top (position
/// along it in mm, downwards), deflection to the side (normalised to the largest), the rest
/// line dashed, the tip mass as a dot when there is one.
pub fn draw_mode_shape<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    xi: &[f64],
    phi: &[f64],
    length_m: f64,
    caption: &str,
    tip_mass: bool,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let length_mm = if length_m.is_finite() && length_m > 0.0 {
        length_m * 1e3
    } else {
        1.0
    };
    // Position along the string, clamp at 0, drawn downwards (the y axis runs from the tip
    // at the bottom to the clamp at the top).
    let along: Vec<f64> = xi.iter().map(|x| x * length_mm).collect();
    let pts = finite_points(phi, &along);
    let mut chart = ChartBuilder::on(root)
        .margin(12)
        .caption(caption, ("sans-serif", 16))
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(-1.25f64..1.25f64, (length_mm * 1.06)..(-0.04 * length_mm))
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("deflection (normalised)")
        .y_desc("position along the string (mm)")
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(LIGHT_LINES)
        .draw()
        .map_err(err)?;
    chart
        .draw_series(DashedLineSeries::new(
            [(0.0, 0.0), (0.0, length_mm)],
            6,
            4,
            RGBColor(150, 150, 150).stroke_width(1),
        ))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(-1.2, -0.04 * length_mm), (1.2, 0.0)],
            RGBColor(120, 120, 120).filled(),
        )))
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(pts.iter().copied(), BLUE.stroke_width(3)))
        .map_err(err)?;
    if let (true, Some(&tip)) = (tip_mass, pts.last()) {
        chart
            .draw_series(std::iter::once(Circle::new(
                tip,
                7,
                RGBColor(200, 60, 60).filled(),
            )))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Draws measured against fitted displacement over time in the upper two thirds and the
/// residuals below, in the length unit `unit`.
pub fn draw_fit<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t_s: &[f64],
    measured_m: &[f64],
    fitted_m: &[f64],
    caption: &str,
    unit: LengthUnit,
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let desc = (
        format!("tip displacement ({})", unit.symbol()),
        format!("residual ({})", unit.symbol()),
    );
    let mm = |v: &[f64]| v.iter().map(|x| x * unit.per_m()).collect::<Vec<f64>>();
    let (meas, fit) = (mm(measured_m), mm(fitted_m));
    let res: Vec<f64> = meas.iter().zip(&fit).map(|(a, b)| a - b).collect();
    let pm = thin(finite_points(t_s, &meas), MAX_LINE_POINTS);
    let pf = thin(finite_points(t_s, &fit), MAX_LINE_POINTS);
    let pr = thin(finite_points(t_s, &res), MAX_LINE_POINTS);
    let (t0, t1) = padded_range(pm.iter().map(|p| p.0), 0.0);
    let (y0, y1) = padded_range(pm.iter().chain(&pf).map(|p| p.1), 0.05);
    let (r0, r1) = padded_range(pr.iter().map(|p| p.1), 0.1);
    let (top, bottom) = root.split_vertically((root.dim_in_pixel().1 as f64 * 0.66) as u32);
    let mut chart = ChartBuilder::on(&top)
        .margin(12)
        .caption(caption, ("sans-serif", 16))
        .x_label_area_size(24)
        .y_label_area_size(64)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .y_desc(&desc.0)
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(LIGHT_LINES)
        .draw()
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(pm, RGBColor(150, 150, 150).stroke_width(1)))
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(pf, BLUE.stroke_width(2)))
        .map_err(err)?;
    let mut rc = ChartBuilder::on(&bottom)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(t0..t1, r0..r1)
        .map_err(err)?;
    rc.configure_mesh()
        .x_desc("time (s)")
        .y_desc(&desc.1)
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(LIGHT_LINES)
        .draw()
        .map_err(err)?;
    rc.draw_series(LineSeries::new(pr, RGBColor(200, 60, 60).stroke_width(1)))
        .map_err(err)?;
    let maps = vec![
        chart_map(&chart, false, ("time (s)", &desc.0)),
        chart_map(&rc, false, ("time (s)", &desc.1)),
    ];
    root.present().map_err(err)?;
    Ok(maps)
}

/// Length unit of the deflection plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthUnit {
    /// Millimetres.
    Mm,
    /// Metres.
    M,
}

impl LengthUnit {
    /// Units per metre.
    pub fn per_m(self) -> f64 {
        match self {
            LengthUnit::Mm => 1e3,
            LengthUnit::M => 1.0,
        }
    }

    /// Its symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            LengthUnit::Mm => "mm",
            LengthUnit::M => "m",
        }
    }
}

/// Frequency axis unit of a Bode plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FreqUnit {
    /// Hertz.
    Hz,
    /// Radians per second.
    RadPerS,
}

impl FreqUnit {
    fn convert(self, omega_rad_s: f64) -> f64 {
        match self {
            FreqUnit::Hz => omega_rad_s / (2.0 * std::f64::consts::PI),
            FreqUnit::RadPerS => omega_rad_s,
        }
    }

    /// A frequency given in Hz, in this unit.
    pub fn from_hz(self, f_hz: f64) -> f64 {
        self.convert(f_hz * 2.0 * std::f64::consts::PI)
    }

    /// The axis description, e.g. "frequency (Hz)".
    pub fn label(self) -> &'static str {
        match self {
            FreqUnit::Hz => "frequency (Hz)",
            FreqUnit::RadPerS => "frequency (rad/s)",
        }
    }
}

/// A chart with frequency on a logarithmic x axis, in the style of every plot here.
type FreqChart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, plotters::coord::types::RangedCoordf64>>;

/// Builds a [`FreqChart`] on `area` and draws its mesh: an optional caption (text, size), the x
/// description only on the lowest chart of a figure, the y description always.
fn freq_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: Option<(&str, u32)>,
    x_desc: Option<&str>,
    y_desc: &str,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<FreqChart<'a, DB>, PlotError> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .x_label_area_size(if x_desc.is_some() { 36 } else { 24 })
        .y_label_area_size(64);
    if let Some((text, size)) = caption {
        builder.caption(text, ("sans-serif", size));
    }
    let mut chart = builder
        .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_desc)
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(LIGHT_LINES);
    if let Some(x) = x_desc {
        mesh.x_desc(x);
    }
    mesh.draw().map_err(err)?;
    Ok(chart)
}

/// A chart with linear x and y axes.
type PlaneChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A linear x–y chart with a caption, both axes described and light grid lines: the common
/// frame of the pole-zero map, the Nyquist plot and the phase portrait; with its [`ChartMap`].
fn plane_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    (x_desc, y_desc): (&str, &str),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<(PlaneChart<'a, DB>, ChartMap), PlotError> {
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(caption, ("sans-serif", 15))
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(LIGHT_LINES)
        .draw()
        .map_err(err)?;
    let map = chart_map(&chart, false, (x_desc, y_desc));
    Ok((chart, map))
}

/// Draws a Bode plot: magnitude (dB) in the upper half, unwrapped phase (deg) in the lower,
/// on a logarithmic frequency axis, with an optional marker at `peak_omega_rad_s`.
pub fn draw_bode<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    bode: &Bode,
    unit: FreqUnit,
    peak_omega_rad_s: Option<f64>,
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let f: Vec<f64> = bode.omega_rad_s.iter().map(|&w| unit.convert(w)).collect();
    let mag = finite_points(&f, &bode.mag_db);
    let phase = finite_points(&f, &bode.phase_deg);
    let mag: Vec<_> = mag.into_iter().filter(|p| p.0 > 0.0).collect();
    let phase: Vec<_> = phase.into_iter().filter(|p| p.0 > 0.0).collect();
    let (flo, fhi) = {
        let lo = mag.first().map(|p| p.0).unwrap_or(0.1);
        let hi = mag.last().map(|p| p.0).unwrap_or(10.0);
        if hi > lo {
            (lo, hi)
        } else {
            (lo * 0.5, lo * 2.0)
        }
    };
    let (upper, lower) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let (m0, m1) = padded_range(mag.iter().map(|p| p.1), 0.05);
    let mut top = freq_chart(
        &upper,
        Some(("Bode diagram", 16)),
        None,
        "magnitude (dB)",
        (flo, fhi),
        (m0, m1),
    )?;
    top.draw_series(LineSeries::new(mag.clone(), BLUE.stroke_width(2)))
        .map_err(err)?;
    if let Some(w) = peak_omega_rad_s.filter(|w| w.is_finite() && *w > 0.0) {
        let fp = unit.convert(w);
        if let Some(&(_, db)) = mag
            .iter()
            .min_by(|a, b| (a.0 - fp).abs().total_cmp(&(b.0 - fp).abs()))
        {
            top.draw_series(std::iter::once(Circle::new((fp, db), 4, RED.filled())))
                .map_err(err)?;
        }
    }
    let (p0, p1) = padded_range(phase.iter().map(|p| p.1), 0.05);
    let mut bottom = freq_chart(
        &lower,
        None,
        Some(unit.label()),
        "phase (deg)",
        (flo, fhi),
        (p0, p1),
    )?;
    bottom
        .draw_series(LineSeries::new(phase, RGBColor(0, 128, 0).stroke_width(2)))
        .map_err(err)?;
    let maps = vec![
        chart_map(&top, true, (unit.label(), "magnitude (dB)")),
        chart_map(&bottom, true, (unit.label(), "phase (deg)")),
    ];
    root.present().map_err(err)?;
    Ok(maps)
}

/// Coupling ratios against frequency, before and after a decoupler.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CouplingCurves {
    /// Frequencies, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// |G_XY|/|G_XX| without the decoupler.
    pub before_x: Vec<f64>,
    /// |G_YX|/|G_YY| without the decoupler.
    pub before_y: Vec<f64>,
    /// |(GD)_XY|/|(GD)_XX| with it.
    pub after_x: Vec<f64>,
    /// |(GD)_YX|/|(GD)_YY| with it.
    pub after_y: Vec<f64>,
}

/// Draws coupling ratios in dB on a logarithmic frequency axis; zero ratios (perfect
/// decoupling) are clipped to the bottom of the axis rather than dropped.
pub fn draw_coupling<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &CouplingCurves,
    unit: FreqUnit,
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let f: Vec<f64> = c.omega_rad_s.iter().map(|&w| unit.convert(w)).collect();
    let db = |v: &[f64]| -> Vec<f64> { v.iter().map(|r| 20.0 * r.max(1e-12).log10()).collect() };
    let series = [
        (
            db(&c.before_x),
            RGBColor(170, 170, 170),
            "into X, no decoupler",
        ),
        (
            db(&c.before_y),
            RGBColor(210, 210, 210),
            "into Y, no decoupler",
        ),
        (db(&c.after_x), RGBColor(0, 90, 200), "into X, decoupled"),
        (db(&c.after_y), RGBColor(200, 80, 0), "into Y, decoupled"),
    ];
    let pts: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|(y, _, _)| {
            finite_points(&f, y)
                .into_iter()
                .filter(|p| p.0 > 0.0)
                .collect()
        })
        .collect();
    let (flo, fhi) = match (pts[0].first(), pts[0].last()) {
        (Some(a), Some(b)) if b.0 > a.0 => (a.0, b.0),
        _ => (0.01, 100.0),
    };
    let (y0, y1) = padded_range(pts.iter().flatten().map(|p| p.1.max(-200.0)), 0.05);
    let mut chart = freq_chart(
        root,
        Some(("Coupling left", 16)),
        Some(unit.label()),
        "coupling ratio (dB)",
        (flo, fhi),
        (y0.max(-200.0), y1),
    )?;
    for (p, (_, colour, name)) in pts.into_iter().zip(series.iter()) {
        let colour = *colour;
        chart
            .draw_series(LineSeries::new(
                p.into_iter().map(|(x, y)| (x, y.max(-200.0))),
                colour.stroke_width(2),
            ))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    let map = chart_map(&chart, true, (unit.label(), "coupling ratio (dB)"));
    root.present().map_err(err)?;
    Ok(vec![map])
}

/// Frequencies marked on a loop's Bode plot.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LoopMarks {
    /// Gain crossover (|L| = 1, where the phase margin is read), rad/s.
    pub gain_crossover_rad_s: Option<f64>,
    /// Phase crossover (∠L = −180°, where the gain margin is read), rad/s.
    pub phase_crossover_rad_s: Option<f64>,
}

/// Bode plot of a loop gain L (blue) and its closed loop (orange), with the 0 dB and −180°
/// lines and the crossover frequencies marked.
pub fn draw_loop_bode<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    open: &Bode,
    closed: &Bode,
    unit: FreqUnit,
    marks: &LoopMarks,
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let conv = |b: &Bode| -> Vec<f64> { b.omega_rad_s.iter().map(|&w| unit.convert(w)).collect() };
    let (fo, fc) = (conv(open), conv(closed));
    let keep =
        |v: Vec<(f64, f64)>| -> Vec<(f64, f64)> { v.into_iter().filter(|p| p.0 > 0.0).collect() };
    let (mo, mc) = (
        keep(finite_points(&fo, &open.mag_db)),
        keep(finite_points(&fc, &closed.mag_db)),
    );
    let (po, pc) = (
        keep(finite_points(&fo, &open.phase_deg)),
        keep(finite_points(&fc, &closed.phase_deg)),
    );
    let (flo, fhi) = match (mo.first(), mo.last()) {
        (Some(a), Some(b)) if b.0 > a.0 => (a.0, b.0),
        _ => (0.01, 100.0),
    };
    let (upper, lower) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let (m0, m1) = padded_range(mo.iter().chain(&mc).map(|p| p.1).chain([0.0]), 0.05);
    let orange = RGBColor(220, 110, 0);
    let grey = RGBColor(120, 120, 120);
    let mut top = freq_chart(
        &upper,
        Some(("Loop gain L (blue) and closed loop (orange)", 15)),
        None,
        "magnitude (dB)",
        (flo, fhi),
        (m0, m1),
    )?;
    top.draw_series(LineSeries::new(
        [(flo, 0.0), (fhi, 0.0)],
        grey.stroke_width(1),
    ))
    .map_err(err)?;
    top.draw_series(LineSeries::new(mo, BLUE.stroke_width(2)))
        .map_err(err)?;
    top.draw_series(LineSeries::new(mc, orange.stroke_width(2)))
        .map_err(err)?;
    let (p0, p1) = padded_range(po.iter().chain(&pc).map(|p| p.1).chain([-180.0]), 0.05);
    let mut bottom = freq_chart(
        &lower,
        None,
        Some(unit.label()),
        "phase (deg)",
        (flo, fhi),
        (p0, p1),
    )?;
    bottom
        .draw_series(LineSeries::new(
            [(flo, -180.0), (fhi, -180.0)],
            grey.stroke_width(1),
        ))
        .map_err(err)?;
    bottom
        .draw_series(LineSeries::new(po, BLUE.stroke_width(2)))
        .map_err(err)?;
    bottom
        .draw_series(LineSeries::new(pc, orange.stroke_width(2)))
        .map_err(err)?;
    for (w, colour) in [
        (marks.gain_crossover_rad_s, RGBColor(0, 140, 0)),
        (marks.phase_crossover_rad_s, RED),
    ] {
        let Some(f) = w.map(|w| unit.convert(w)).filter(|f| *f > flo && *f < fhi) else {
            continue;
        };
        top.draw_series(LineSeries::new([(f, m0), (f, m1)], colour.stroke_width(1)))
            .map_err(err)?;
        bottom
            .draw_series(LineSeries::new([(f, p0), (f, p1)], colour.stroke_width(1)))
            .map_err(err)?;
    }
    let maps = vec![
        chart_map(&top, true, (unit.label(), "magnitude (dB)")),
        chart_map(&bottom, true, (unit.label(), "phase (deg)")),
    ];
    root.present().map_err(err)?;
    Ok(maps)
}

/// Pole-zero map: poles as crosses, zeros as circles, the imaginary axis drawn. The view is
/// set by the slowest few decades so that fast coil poles do not squash the ones that matter:
/// points outside are clipped (their count is in the caption).
pub fn draw_pole_zero<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    poles: &[sim_core::Complex64],
    zeros: &[sim_core::Complex64],
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let finite = |v: &[sim_core::Complex64]| -> Vec<(f64, f64)> {
        v.iter()
            .filter(|z| z.re.is_finite() && z.im.is_finite())
            .map(|z| (z.re, z.im))
            .collect()
    };
    let (p, z) = (finite(poles), finite(zeros));
    // A window holding every point within 100× the median magnitude.
    let mut mags: Vec<f64> = p.iter().chain(&z).map(|q| q.0.hypot(q.1)).collect();
    mags.sort_by(f64::total_cmp);
    let median = mags.get(mags.len() / 2).copied().unwrap_or(1.0).max(1e-6);
    let inside = |q: &&(f64, f64)| q.0.hypot(q.1) <= 100.0 * median;
    let shown: Vec<(f64, f64)> = p.iter().chain(&z).filter(inside).copied().collect();
    let hidden = p.len() + z.len() - shown.len();
    let (x0, x1) = padded_range(shown.iter().map(|q| q.0).chain([0.0]), 0.1);
    let (y0, y1) = padded_range(shown.iter().map(|q| q.1).chain([0.0]), 0.1);
    let caption = if hidden > 0 {
        format!("Poles × and zeros ○ ({hidden} far off, not shown)")
    } else {
        "Poles × and zeros ○".to_string()
    };
    let (mut chart, map) = plane_chart(
        root,
        &caption,
        ("Re s (1/s)", "Im s (rad/s)"),
        (x0, x1),
        (y0, y1),
    )?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, y0), (0.0, y1)],
            RGBColor(120, 120, 120).stroke_width(1),
        ))
        .map_err(err)?;
    let p_in: Vec<(f64, f64)> = p.iter().filter(inside).copied().collect();
    let z_in: Vec<(f64, f64)> = z.iter().filter(inside).copied().collect();
    chart
        .draw_series(
            p_in.into_iter()
                .map(|q| Cross::new(q, 5, RED.stroke_width(2))),
        )
        .map_err(err)?;
    chart
        .draw_series(
            z_in.into_iter()
                .map(|q| Circle::new(q, 5, BLUE.stroke_width(2))),
        )
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(vec![map])
}

/// Nyquist plot of a loop gain L(jω): the ω > 0 branch (blue), its mirror for ω < 0 (light
/// blue) and the critical point −1 (red ×). The window holds −1 and the curve out to |L| = 10;
/// farther parts (a loop with integrators) run off the plot, which says so.
pub fn draw_nyquist<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    re: &[f64],
    im: &[f64],
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let pts = thin(finite_points(re, im), MAX_LINE_POINTS);
    const REACH: f64 = 10.0;
    let near: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|p| p.0.hypot(p.1) <= REACH)
        .collect();
    let clipped = near.len() < pts.len();
    let xs = near.iter().map(|p| p.0).chain([-1.0, 0.0]);
    let (x0, x1) = padded_range(xs, 0.1);
    let ys = near.iter().flat_map(|p| [p.1, -p.1]).chain([0.0]);
    let (y0, y1) = padded_range(ys, 0.1);
    let caption = if clipped {
        "Nyquist: L(jω), −1 marked (|L| > 10 off the plot)"
    } else {
        "Nyquist: L(jω), −1 marked"
    };
    let (mut chart, map) = plane_chart(root, caption, ("Re L", "Im L"), (x0, x1), (y0, y1))?;
    let inside = |p: &(f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
    let mirror: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, -p.1)).filter(inside).collect();
    chart
        .draw_series(LineSeries::new(
            mirror,
            RGBColor(150, 180, 230).stroke_width(1),
        ))
        .map_err(err)?;
    let upper: Vec<(f64, f64)> = pts.iter().copied().filter(inside).collect();
    chart
        .draw_series(LineSeries::new(upper, BLUE.stroke_width(2)))
        .map_err(err)?;
    chart
        .draw_series([Cross::new((-1.0, 0.0), 6, RED.stroke_width(2))])
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(vec![map])
}

/// Phase portrait: x against ẋ in the length unit `unit` (e.g. "mm"), with the start and the
/// end marked.
pub fn draw_phase_portrait<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    x: &[f64],
    v: &[f64],
    unit: &str,
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let desc = (format!("x ({unit})"), format!("dx/dt ({unit}/s)"));
    let pts = thin(finite_points(x, v), MAX_LINE_POINTS);
    let (x0, x1) = padded_range(pts.iter().map(|p| p.0), 0.05);
    let (y0, y1) = padded_range(pts.iter().map(|p| p.1), 0.05);
    let (mut chart, map) = plane_chart(
        root,
        "Phase portrait of the tip (X)",
        (&desc.0, &desc.1),
        (x0, x1),
        (y0, y1),
    )?;
    if let (Some(&a), Some(&b)) = (pts.first(), pts.last()) {
        chart
            .draw_series(LineSeries::new(pts, RGBColor(90, 0, 160).stroke_width(1)))
            .map_err(err)?;
        chart
            .draw_series([
                Circle::new(a, 4, GREEN.filled()),
                Circle::new(b, 4, RED.filled()),
            ])
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(vec![map])
}

/// Two signals against one x (time, or frequency for a spectrum) on one axis, e.g. a true and
/// an estimated value, with a legend; `desc` describes the x and y axes.
pub fn draw_two_series<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    x: &[f64],
    a: &[f64],
    b: &[f64],
    (x_desc, y_desc): (&str, &str),
    labels: (&str, &str),
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let (pa, pb) = (
        thin(finite_points(x, a), MAX_LINE_POINTS),
        thin(finite_points(x, b), MAX_LINE_POINTS),
    );
    let (t0, t1) = padded_range(pa.iter().chain(&pb).map(|p| p.0), 0.0);
    let (y0, y1) = padded_range(pa.iter().chain(&pb).map(|p| p.1), 0.05);
    let mut chart = ChartBuilder::on(root)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(LIGHT_LINES)
        .draw()
        .map_err(err)?;
    let grey = RGBColor(140, 140, 140);
    chart
        .draw_series(LineSeries::new(pa, grey.stroke_width(2)))
        .map_err(err)?
        .label(labels.0)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], grey.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(pb, BLUE.stroke_width(1)))
        .map_err(err)?
        .label(labels.1)
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLUE.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    let map = chart_map(&chart, false, (x_desc, y_desc));
    root.present().map_err(err)?;
    Ok(vec![map])
}

/// One frame of the jig's top view.
#[derive(Debug, Clone, PartialEq)]
pub struct JigFrame {
    /// Time, s.
    pub t_s: f64,
    /// Tip position, mm.
    pub x_mm: f64,
    /// Tip position, mm.
    pub y_mm: f64,
    /// Coil currents X+, X−, Y+, Y−, A.
    pub coil_a: [f64; 4],
    /// Recent tip positions, mm.
    pub trail_mm: Vec<(f64, f64)>,
}

/// Top view: the 40 mm aperture, four electromagnets shaded by current (white 0 A, red 1 A),
/// the tip's recent path and the tip.
pub fn draw_jig_top<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &JigFrame,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(root)
        .margin(12)
        .caption(format!("top view, t = {:.2} s", f.t_s), ("sans-serif", 15))
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(-32f64..32f64, -32f64..32f64)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let ring: Vec<(f64, f64)> = (0..=120)
        .map(|k| {
            let a = k as f64 / 120.0 * std::f64::consts::TAU;
            (20.0 * a.cos(), 20.0 * a.sin())
        })
        .collect();
    chart
        .draw_series(LineSeries::new(ring, RGBColor(80, 80, 80).stroke_width(2)))
        .map_err(err)?;
    let shade = |i: f64| {
        let v = i.clamp(0.0, 1.0);
        RGBColor(255, (255.0 * (1.0 - v)) as u8, (255.0 * (1.0 - v)) as u8)
    };
    let magnets = [
        ((24.0, -5.0), (30.0, 5.0)),
        ((-30.0, -5.0), (-24.0, 5.0)),
        ((-5.0, 24.0), (5.0, 30.0)),
        ((-5.0, -30.0), (5.0, -24.0)),
    ];
    for (k, (a, b)) in magnets.iter().enumerate() {
        chart
            .draw_series([Rectangle::new([*a, *b], shade(f.coil_a[k]).filled())])
            .map_err(err)?;
        chart
            .draw_series([Rectangle::new([*a, *b], BLACK.stroke_width(1))])
            .map_err(err)?;
    }
    let clip = |p: (f64, f64)| (p.0.clamp(-31.0, 31.0), p.1.clamp(-31.0, 31.0));
    let trail: Vec<(f64, f64)> = f
        .trail_mm
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .map(|p| clip(*p))
        .collect();
    chart
        .draw_series(LineSeries::new(
            trail,
            RGBColor(120, 160, 220).stroke_width(1),
        ))
        .map_err(err)?;
    if f.x_mm.is_finite() && f.y_mm.is_finite() {
        chart
            .draw_series([Circle::new(clip((f.x_mm, f.y_mm)), 5, BLUE.filled())])
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {

    #[test]
    fn thinning_keeps_the_envelope_and_the_ends() {
        // 10 000 samples of a fast oscillation: every-k-th sampling would alias it; min–max
        // decimation keeps its peaks.
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|k| (k as f64, (k as f64 * 0.9).sin()))
            .collect();
        let out = thin(pts.clone(), 1200);
        assert!(out.len() <= 1200, "{}", out.len());
        assert_eq!(out.first(), pts.first());
        assert_eq!(out.last(), pts.last());
        let hi = out.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let lo = out.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert!(hi > 0.999 && lo < -0.999, "{lo}..{hi}");
        assert!(out.windows(2).all(|w| w[0].0 < w[1].0), "order kept");
        assert_eq!(thin(pts[..50].to_vec(), 1200).len(), 50);
    }

    use super::*;
    use plotters_backend::DrawingErrorKind;
    use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle};
    use std::cell::RefCell;
    use std::rc::Rc;

    /// What a recording backend saw.
    #[derive(Default)]
    struct Stats {
        lines: usize,
        circles: usize,
        texts: Vec<String>,
        out_of_bounds: usize,
    }

    /// A backend that records what is drawn instead of rasterising it.
    struct Recorder(Rc<RefCell<Stats>>);

    impl Recorder {
        fn check(&self, p: BackendCoord) {
            // Plotters clips to the area; far-off coordinates would mean a bad range.
            if p.0.abs() > 100_000 || p.1.abs() > 100_000 {
                self.0.borrow_mut().out_of_bounds += 1;
            }
        }
    }

    impl DrawingBackend for Recorder {
        type ErrorType = std::io::Error;
        fn get_size(&self) -> (u32, u32) {
            (800, 400)
        }
        fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            Ok(())
        }
        fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            Ok(())
        }
        fn draw_pixel(
            &mut self,
            p: BackendCoord,
            _c: BackendColor,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.check(p);
            Ok(())
        }
        fn draw_line<S: BackendStyle>(
            &mut self,
            a: BackendCoord,
            b: BackendCoord,
            _s: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.check(a);
            self.check(b);
            self.0.borrow_mut().lines += 1;
            Ok(())
        }
        fn draw_circle<S: BackendStyle>(
            &mut self,
            center: BackendCoord,
            _radius: u32,
            _s: &S,
            _fill: bool,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.check(center);
            self.0.borrow_mut().circles += 1;
            Ok(())
        }
        fn draw_text<T: BackendTextStyle>(
            &mut self,
            text: &str,
            _s: &T,
            p: BackendCoord,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.check(p);
            self.0.borrow_mut().texts.push(text.to_string());
            Ok(())
        }
    }

    fn recorder() -> (DrawingArea<Recorder, Shift>, Rc<RefCell<Stats>>) {
        let stats = Rc::new(RefCell::new(Stats::default()));
        (Recorder(stats.clone()).into_drawing_area(), stats)
    }

    fn overview() -> sim_core::SisoOverview {
        sim_core::siso_overview(&sim_core::thesis_gxx(0.4902).unwrap(), 1000, 300).unwrap()
    }

    #[test]
    fn the_pointer_reads_the_drawn_axes() {
        let (root, _) = recorder();
        let w = f64::from(root.dim_in_pixel().0);
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| (-t).exp()).collect();
        let maps = draw_time_response(&root, &t, &y, "y", &Default::default()).unwrap();
        assert_eq!(maps.len(), 1);
        let m = &maps[0];
        // The range's ends map to the plotting area's corners and back.
        let (x, y) = m.data_at(m.px.0, m.py.0).unwrap();
        assert!((x - m.x.0).abs() < 1e-12 && (y - m.y.0).abs() < 1e-12);
        let mid = m
            .data_at(0.5 * (m.px.0 + m.px.1), 0.5 * (m.py.0 + m.py.1))
            .unwrap();
        assert!((mid.0 - 0.5 * (m.x.0 + m.x.1)).abs() < 1e-9);
        assert!(m.data_at(1.0, 1.0).is_none(), "outside the plotting area");
        assert!(m.px.0 > 0.0 && m.px.1 < w && m.py.0 > m.py.1);
        let (k, _, _) = crate::pointer::locate(&maps, m.px.0 + 1.0, m.py.0 - 1.0).unwrap();
        assert_eq!(k, 0);
        assert!(crate::pointer::describe(m, 1.0, 0.5).starts_with("time (s) = 1"));
    }

    #[test]
    fn time_response_draws_curve_and_units() {
        let o = overview();
        let (root, stats) = recorder();
        let marks = StepMarks {
            y_final: Some(3197.0 / 171.2),
            band: Some(0.02 * 3197.0 / 171.2),
            settling_time_s: o.step_info.and_then(|i| i.settling_time_s),
        };
        draw_time_response(
            &root,
            &o.step.t_s,
            &o.step.y[0],
            "tip displacement (m)",
            &marks,
        )
        .unwrap();
        let s = stats.borrow();
        assert!(s.lines > 900, "curve has too few segments: {}", s.lines);
        assert!(s.texts.iter().any(|t| t == "time (s)"));
        assert!(s.texts.iter().any(|t| t.contains("(m)")));
        assert_eq!(s.out_of_bounds, 0);
    }

    #[test]
    fn bode_draws_both_halves_and_skips_non_finite() {
        let mut o = overview();
        o.bode.mag_db[3] = f64::NAN;
        o.bode.phase_deg[5] = f64::INFINITY;
        let (root, stats) = recorder();
        draw_bode(&root, &o.bode, FreqUnit::Hz, Some(o.peak.omega_rad_s)).unwrap();
        let s = stats.borrow();
        assert!(s.texts.iter().any(|t| t == "magnitude (dB)"));
        assert!(s.texts.iter().any(|t| t == "phase (deg)"));
        assert!(s.texts.iter().any(|t| t == "frequency (Hz)"));
        assert!(s.lines > 500, "{}", s.lines);
        assert_eq!(s.out_of_bounds, 0);
    }

    #[test]
    fn coupling_plot_draws_four_curves_with_zeros_and_nans() {
        let omega: Vec<f64> = (0..100)
            .map(|k| 10f64.powf(-1.0 + 0.04 * k as f64))
            .collect();
        let mut c = CouplingCurves {
            before_x: omega.iter().map(|w| 0.3 / (1.0 + w)).collect(),
            before_y: omega.iter().map(|w| 0.1 * w / (1.0 + w)).collect(),
            after_x: vec![0.0; 100],
            after_y: omega.iter().map(|w| 1e-3 * w).collect(),
            omega_rad_s: omega,
        };
        c.after_y[7] = f64::NAN;
        let (root, stats) = recorder();
        draw_coupling(&root, &c, FreqUnit::RadPerS).unwrap();
        let s = stats.borrow();
        assert!(s.texts.iter().any(|t| t == "coupling ratio (dB)"));
        assert!(s.texts.iter().any(|t| t == "frequency (rad/s)"));
        assert!(s.texts.iter().any(|t| t == "into Y, decoupled"));
        assert!(s.lines > 4 * 90, "{}", s.lines);
        assert_eq!(s.out_of_bounds, 0);
    }

    #[test]
    fn loop_plots_draw_marks_points_and_paths() {
        let v = crate::panels::analysis::analyse(&crate::LoopKey::thesis(
            sim_core::control::CostKind::Iae,
            sim_core::jig::DecouplerChoice::Printed,
            &crate::lab::START,
        ))
        .unwrap();
        let (root, stats) = recorder();
        let marks = LoopMarks {
            gain_crossover_rad_s: v.margins.phase_margin_omega_rad_s,
            phase_crossover_rad_s: v.margins.gain_margin_omega_rad_s,
        };
        draw_loop_bode(&root, &v.open, &v.closed, FreqUnit::Hz, &marks).unwrap();
        {
            let s = stats.borrow();
            assert!(s.lines > 4 * 300, "{}", s.lines);
            assert!(s.texts.iter().any(|t| t == "phase (deg)"));
            assert_eq!(s.out_of_bounds, 0);
        }
        let (root, stats) = recorder();
        let mut poles = v.poles.clone();
        poles.push(sim_core::Complex64::new(f64::NAN, 1.0));
        draw_pole_zero(&root, &poles, &v.zeros).unwrap();
        assert!(stats.borrow().texts.iter().any(|t| t == "Re s (1/s)"));
        assert_eq!(stats.borrow().out_of_bounds, 0);
        let (root, stats) = recorder();
        draw_phase_portrait(&root, &v.portrait.0, &v.portrait.1, "mm").unwrap();
        assert!(stats.borrow().circles >= 2);
        assert!(stats.borrow().lines > 1000);
        let (root, _) = recorder();
        draw_phase_portrait(&root, &[], &[], "mm").unwrap();
        let (root, stats) = recorder();
        draw_nyquist(&root, &v.nyquist.0, &v.nyquist.1).unwrap();
        {
            let s = stats.borrow();
            assert!(s.texts.iter().any(|t| t == "Re L"));
            assert!(s.texts.iter().any(|t| t == "Nyquist: L(jω), −1 marked"));
            assert!(s.lines > 300, "{}", s.lines);
            assert_eq!(s.out_of_bounds, 0);
        }
        // An integrator's curve runs off to infinity: clipped, said so, nothing out of bounds.
        let w: Vec<f64> = (1..400).map(|k| 0.01 * k as f64).collect();
        let (re, im): (Vec<f64>, Vec<f64>) = w
            .iter()
            .map(|w| {
                let l = sim_core::Complex64::new(1.0, 0.0)
                    / (sim_core::Complex64::new(0.0, *w) * sim_core::Complex64::new(1.0, *w));
                (l.re, l.im)
            })
            .chain([(f64::NAN, 0.0)])
            .unzip();
        let (root, stats) = recorder();
        draw_nyquist(&root, &re, &im).unwrap();
        assert!(stats
            .borrow()
            .texts
            .iter()
            .any(|t| t.contains("off the plot")));
        assert_eq!(stats.borrow().out_of_bounds, 0);
    }

    #[test]
    fn two_series_plot_draws_both_and_the_legend() {
        let t: Vec<f64> = (0..500).map(|k| k as f64 * 0.01).collect();
        let a: Vec<f64> = t.iter().map(|x| x.sin()).collect();
        let mut b: Vec<f64> = t.iter().map(|x| 0.9 * (x - 0.1).sin()).collect();
        b[10] = f64::NAN;
        let (root, stats) = recorder();
        draw_two_series(
            &root,
            &t,
            &a,
            &b,
            ("time (s)", "acceleration (m/s²)"),
            ("true a", "estimate"),
        )
        .unwrap();
        let s = stats.borrow();
        assert!(s.lines > 900, "{}", s.lines);
        assert!(s.texts.iter().any(|x| x == "estimate"));
        assert!(s.texts.iter().any(|x| x == "acceleration (m/s²)"));
        assert_eq!(s.out_of_bounds, 0);
    }

    #[test]
    fn jig_top_view_draws_ring_magnets_and_tip_even_far_off() {
        let f = JigFrame {
            t_s: 0.5,
            x_mm: 55.0,
            y_mm: f64::NAN,
            coil_a: [0.2, 0.9, 0.0, 1.0],
            trail_mm: vec![(0.0, 0.0), (3.0, 1.0), (f64::NAN, 2.0), (80.0, -90.0)],
        };
        let (root, stats) = recorder();
        draw_jig_top(&root, &f).unwrap();
        let s = stats.borrow();
        assert!(s.lines >= 120, "{}", s.lines);
        assert!(s.texts.iter().any(|t| t == "top view, t = 0.50 s"));
        assert_eq!(s.out_of_bounds, 0);
    }

    #[test]
    fn mode_shape_draws_the_string_and_the_tip_mass() {
        let props = sim_core::physics::beam::BeamProperties::thesis_table_5_1();
        let modes = sim_core::physics::beam::cantilever_modes(&props, 3).unwrap();
        let (xi, phi) = modes[2].normalised_shape(200);
        let (root, stats) = recorder();
        draw_mode_shape(&root, &xi, &phi, props.length_m, "mode 3", true).unwrap();
        let s = stats.borrow();
        assert!(s.lines >= 199, "{}", s.lines);
        assert!(s.circles >= 1, "the tip mass is drawn");
        assert!(s.texts.iter().any(|t| t == "mode 3"));
        assert_eq!(s.out_of_bounds, 0);
    }

    #[test]
    fn fit_plot_draws_data_model_and_residuals() {
        let t: Vec<f64> = (0..500).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| 1e-3 * (3.0 * t).sin()).collect();
        let mut f = y.clone();
        f[10] = f64::NAN;
        let (root, stats) = recorder();
        draw_fit(&root, &t, &y, &f, "fit", LengthUnit::Mm).unwrap();
        let s = stats.borrow();
        assert!(s.texts.iter().any(|t| t == "residual (mm)"));
        assert!(s.texts.iter().any(|t| t == "tip displacement (mm)"));
        assert!(s.lines > 1000, "{}", s.lines);
        assert_eq!(s.out_of_bounds, 0);
    }

    #[test]
    fn empty_data_does_not_fail() {
        let (root, _) = recorder();
        draw_time_response(&root, &[], &[], "y", &StepMarks::default()).unwrap();
    }
}
