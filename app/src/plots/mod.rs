//! Plot functions, generic over plotters' `DrawingBackend` so they run on a canvas in the
//! browser and on a recording backend in native tests. They draw data; they compute nothing
//! but axis ranges.
//!
//! This module holds what every chart shares (the error type, finite-point filtering and
//! thinning, padded axis ranges, the [`ChartMap`] of a drawn chart, the axis units and the
//! frequency and plane chart frames) and re-exports the plot functions, which live in one
//! submodule per chart family: `time` (step response, two series, phase portrait), `freq`
//! (Bode, coupling, the loop's Bode and Nyquist plots), `plane` (pole-zero map), `fit`
//! (measured against fitted, residuals) and `jig` (mode shape, the jig's top view).

use plotters::coord::Shift;
use plotters::prelude::*;

mod canvas;
mod fit;
mod freq;
mod jig;
mod plane;
#[cfg(test)]
mod test_support;
mod time;

pub use canvas::Canvas;
pub use fit::draw_fit;
pub use freq::{
    draw_bode, draw_coupling, draw_db_curves, draw_loop_bode, draw_nyquist, CouplingCurves,
    LoopMarks,
};
pub use jig::{draw_jig_top, draw_mode_shape, JigFrame};
pub use plane::{draw_nichols, draw_pole_zero, draw_root_locus};
pub use time::{
    draw_fan, draw_phase_portrait, draw_time_response, draw_tradeoff, draw_two_series, StepMarks,
};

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
#[cfg(test)]
fn thin(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    let n = points.len();
    thin_n(points.into_iter(), n, max)
}

/// The finite (x, y) pairs, thinned as [`thin`] does to at most about `max` points, in one pass
/// over the samples without collecting the pairs first: the buckets are counted in samples from
/// the first finite pair to the last, and a bucket keeps the lowest and highest of its finite
/// pairs (for finite data, exactly [`thin`]'s points).
fn line_points(x: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let finite = |i: usize| x[i].is_finite() && y[i].is_finite();
    let (Some(first), Some(last)) = ((0..n).find(|&i| finite(i)), (0..n).rfind(|&i| finite(i)))
    else {
        return Vec::new();
    };
    let span = last - first + 1;
    if span <= max || max < 4 {
        return (first..=last)
            .filter(|&i| finite(i))
            .map(|i| (x[i], y[i]))
            .collect();
    }
    let size = span.div_ceil(max / 2 - 1);
    let mut out = Vec::with_capacity(max);
    out.push((x[first], y[first]));
    let mut start = first + 1;
    while start < last {
        let end = (start + size).min(last);
        // The bucket's lowest and highest finite pairs (the first of equals).
        let (mut lo, mut hi) = (usize::MAX, usize::MAX);
        for i in start..end {
            if !finite(i) {
                continue;
            }
            if lo == usize::MAX || y[i] < y[lo] {
                lo = i;
            }
            if hi == usize::MAX || y[i] > y[hi] {
                hi = i;
            }
        }
        if lo != usize::MAX {
            let (a, b) = (lo.min(hi), lo.max(hi));
            out.push((x[a], y[a]));
            if b != a {
                out.push((x[b], y[b]));
            }
        }
        start = end;
    }
    out.push((x[last], y[last]));
    out
}

/// [`thin`] over `n` points from an iterator.
#[cfg(test)]
fn thin_n(mut points: impl Iterator<Item = (f64, f64)>, n: usize, max: usize) -> Vec<(f64, f64)> {
    if n <= max || max < 4 {
        return points.collect();
    }
    let buckets = max / 2 - 1;
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(max);
    out.extend(points.next());
    let mut middle = n - 2;
    while middle > 0 {
        let len = size.min(middle);
        middle -= len;
        // The bucket's lowest and highest points with their places in it (the first of equals).
        let Some(p0) = points.next() else { break };
        let (mut lo, mut hi) = ((0, p0), (0, p0));
        for (i, p) in (1..len).zip(points.by_ref()) {
            if p.1 < lo.1 .1 {
                lo = (i, p);
            }
            if p.1 > hi.1 .1 {
                hi = (i, p);
            }
        }
        let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
        out.push(a.1);
        if b.0 != a.0 {
            out.push(b.1);
        }
    }
    out.extend(points.next());
    out
}

/// Most points a line on a canvas `width_px` wide draws: two per pixel column of the widest
/// plotting area it can have (the canvas less its margins and y labels), which keeps the
/// lowest and highest sample of every column, and never more than [`MAX_LINE_POINTS`].
fn line_budget(width_px: u32) -> usize {
    (2 * width_px.saturating_sub(2 * 12 + 64) as usize).clamp(64, MAX_LINE_POINTS)
}

/// Light grid lines between two labelled ones (plotters draws up to ten, each a canvas stroke:
/// on a page of ten plots they cost more than the data).
const LIGHT_LINES: usize = 4;

/// Most points a line plot draws.
const MAX_LINE_POINTS: usize = 1200;

/// A legend line: the label and the colour and width of its sample line.
type LegendEntry<'a> = (&'a str, RGBColor, u32);

/// Draws a legend where it covers the fewest of the chart's `data` points (the middle right,
/// else a corner), as plotters' series labels look (a translucent white box with a black
/// border, a 16-pixel sample line and the label in 12-pixel sans-serif per entry), with the
/// labels measured by the backend. The points go to pixels through the chart's `map`, so this
/// is one function whatever the axes.
fn draw_legend<DB: DrawingBackend, CT: plotters::coord::CoordTranslate>(
    chart: &ChartContext<'_, DB, CT>,
    entries: &[LegendEntry<'_>],
    map: &ChartMap,
    data: &[&[(f64, f64)]],
) -> Result<(), PlotError> {
    legend_on(
        &chart.plotting_area().strip_coord_spec(),
        entries,
        &map.pixels(data),
    )
}

/// Where a `w`×`h` legend goes in an `aw`×`ah` plotting area: of the middle right and the four
/// corners (5 px in), the first that covers the fewest of `pixels`.
fn legend_spot(aw: i32, ah: i32, (w, h): (i32, i32), pixels: &[(i32, i32)]) -> (i32, i32) {
    let (right, left) = (aw - w - 5, 5);
    let (middle, top, bottom) = ((ah - h) / 2, 5, ah - h - 5);
    let spots = [
        (right, middle),
        (right, top),
        (left, top),
        (right, bottom),
        (left, bottom),
    ];
    let covered = |&(x0, y0): &(i32, i32)| {
        pixels
            .iter()
            .filter(|&&(x, y)| x >= x0 && x <= x0 + w && y >= y0 && y <= y0 + h)
            .count()
    };
    spots
        .iter()
        .copied()
        .min_by_key(covered)
        .unwrap_or((right, middle))
}

/// [`draw_legend`] on the plotting area in pixels (one copy per backend, whatever the axes).
fn legend_on<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry<'_>],
    pixels: &[(i32, i32)],
) -> Result<(), PlotError> {
    const MARGIN: i32 = 10;
    const SAMPLE_AREA: i32 = 30;
    const LINE_HEIGHT: f64 = 1.25;
    let style: TextStyle = ("sans-serif", 12).into_font().into();
    let mut lines = Vec::with_capacity(entries.len());
    let (mut w, mut h) = (0, 0);
    for (k, (label, _, _)) in entries.iter().enumerate() {
        let (dx, dy) = area.estimate_text_size(label, &style).map_err(err)?;
        let y = (k as f64 * 12.0 * LINE_HEIGHT).round() as i32;
        (w, h) = (w.max(dx as i32), h.max(y + dy as i32));
        lines.push((y, dy as i32));
    }
    let (w, h) = (w + SAMPLE_AREA + 2 * MARGIN, h + 2 * MARGIN);
    let (aw, ah) = area.dim_in_pixel();
    let (x0, y0) = legend_spot(aw as i32, ah as i32, (w, h), pixels);
    let corners = [(x0, y0), (x0 + w, y0 + h)];
    area.draw(&Rectangle::new(corners, WHITE.mix(0.8).filled()))
        .map_err(err)?;
    area.draw(&Rectangle::new(corners, BLACK)).map_err(err)?;
    for ((label, colour, width), (y, dy)) in entries.iter().zip(lines) {
        let top = y0 + MARGIN + y;
        area.draw_text(label, &style, (x0 + MARGIN + SAMPLE_AREA, top))
            .map_err(err)?;
        let mid = top + dy / 2;
        area.draw(&PathElement::new(
            vec![(x0 + MARGIN, mid), (x0 + MARGIN + 16, mid)],
            colour.stroke_width(*width),
        ))
        .map_err(err)?;
    }
    Ok(())
}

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
    /// The data points' pixels relative to the plotting area's top left (points off a log
    /// axis left out).
    fn pixels(&self, data: &[&[(f64, f64)]]) -> Vec<(i32, i32)> {
        let (left, top) = (self.px.0.min(self.px.1), self.py.0.min(self.py.1));
        let frac = |v: f64, (a, b): (f64, f64), log: bool| match log {
            true => (v.ln() - a.ln()) / (b.ln() - a.ln()),
            false => (v - a) / (b - a),
        };
        data.iter()
            .flat_map(|d| d.iter())
            .map(|&(x, y)| {
                let col = self.px.0 + frac(x, self.x, self.x_log) * (self.px.1 - self.px.0);
                let row = self.py.0 + frac(y, self.y, false) * (self.py.1 - self.py.0);
                (col - left, row - top)
            })
            .filter(|(c, r)| c.is_finite() && r.is_finite())
            .map(|(c, r)| (c.round() as i32, r.round() as i32))
            .collect()
    }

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
/// frame of the pole-zero map, the Nyquist plot, the phase portrait and the plots over time
/// (without a caption when `caption` is empty); with its [`ChartMap`].
fn plane_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    (x_desc, y_desc): (&str, &str),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<(PlaneChart<'a, DB>, ChartMap), PlotError> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(64);
    if !caption.is_empty() {
        builder.caption(caption, ("sans-serif", 15));
    }
    let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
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

#[cfg(test)]
mod tests {
    use super::test_support::recorder;
    use super::*;

    /// The legend moves off the data: middle right when that is free, else the freest corner;
    /// data reach pixels through the chart's map.
    #[test]
    fn the_legend_goes_where_the_data_is_not() {
        let (aw, ah, size) = (400, 300, (120, 40));
        assert_eq!(legend_spot(aw, ah, size, &[]), (275, 130));
        // A curve through the middle right: the top right is free.
        let through: Vec<(i32, i32)> = (0..400).map(|x| (x, 150)).collect();
        assert_eq!(legend_spot(aw, ah, size, &through), (275, 5));
        // Data everywhere on the right half and along the top: the bottom left.
        let mut busy: Vec<(i32, i32)> = (200..400)
            .flat_map(|x| (0..300).step_by(10).map(move |y| (x, y)))
            .collect();
        busy.extend((0..200).map(|x| (x, 20)));
        assert_eq!(legend_spot(aw, ah, size, &busy), (5, 255));
        let m = ChartMap {
            px: (100.0, 500.0),
            py: (300.0, 20.0),
            x: (0.0, 10.0),
            y: (0.0, 1.0),
            x_log: false,
            desc: (String::new(), String::new()),
        };
        assert_eq!(
            m.pixels(&[&[(0.0, 0.0), (10.0, 1.0)], &[(5.0, 0.5)]]),
            [(0, 280), (400, 0), (200, 140)]
        );
    }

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
        // Filtering and thinning in one pass gives the same points as one after the other on
        // finite data; with gaps, no non-finite pair and the first and last finite ones kept.
        let (mut x, mut y): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
        for max in [5, 100, 864, 1200, 20_000] {
            assert_eq!(line_points(&x, &y, max), thin(pts.clone(), max), "{max}");
        }
        (x[0], y[4000], y[9999]) = (f64::NAN, f64::INFINITY, f64::NAN);
        let out = line_points(&x, &y, 864);
        assert!(out.len() <= 864 && out.iter().all(|p| p.0.is_finite() && p.1.is_finite()));
        assert_eq!((out[0], out[out.len() - 1]), (pts[1], pts[9998]));
        assert!(line_points(&[f64::NAN], &[1.0], 10).is_empty());
        assert_eq!(line_budget(520), 864);
        assert_eq!(line_budget(2000), MAX_LINE_POINTS);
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
}
