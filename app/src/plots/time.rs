//! Plots over time (or another linear x): the step response with its settling marks, two
//! series against one x, and the phase portrait.

use super::{
    chart_map, draw_legend, err, line_budget, line_points, padded_range, plane_chart, Charts,
    PlotError, LIGHT_LINES, MAX_LINE_POINTS,
};
use plotters::coord::Shift;
use plotters::prelude::*;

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
    let pts = line_points(t_s, y, line_budget(root.dim_in_pixel().0));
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
    // A path in the plane, not a function of x: thinned no further than the common budget.
    let pts = line_points(x, v, MAX_LINE_POINTS);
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
    let budget = line_budget(root.dim_in_pixel().0);
    let (pa, pb) = (line_points(x, a, budget), line_points(x, b, budget));
    let (t0, t1) = padded_range(pa.iter().chain(&pb).map(|p| p.0), 0.0);
    let (y0, y1) = padded_range(pa.iter().chain(&pb).map(|p| p.1), 0.05);
    let (mut chart, map) = plane_chart(root, "", (x_desc, y_desc), (t0, t1), (y0, y1))?;
    let grey = RGBColor(140, 140, 140);
    chart
        .draw_series(LineSeries::new(pa.iter().copied(), grey.stroke_width(2)))
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(pb.iter().copied(), BLUE.stroke_width(1)))
        .map_err(err)?;
    draw_legend(
        &chart,
        &[(labels.0, grey, 2), (labels.1, BLUE, 2)],
        &map,
        &[&pa, &pb],
    )?;
    root.present().map_err(err)?;
    Ok(vec![map])
}

/// A fan: the band between `lo` and `hi` (e.g. the 5th and 95th percentiles of many runs)
/// shaded, and the `mid` curve (their median) drawn over it, against one linear x.
pub fn draw_fan<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    x: &[f64],
    (lo, mid, hi): (&[f64], &[f64], &[f64]),
    (x_desc, y_desc): (&str, &str),
    label: &str,
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let budget = line_budget(root.dim_in_pixel().0);
    let (pl, pm, ph) = (
        line_points(x, lo, budget),
        line_points(x, mid, budget),
        line_points(x, hi, budget),
    );
    let all = || pl.iter().chain(&pm).chain(&ph);
    let (x0, x1) = padded_range(all().map(|p| p.0), 0.0);
    let (y0, y1) = padded_range(all().map(|p| p.1), 0.05);
    let (mut chart, map) = plane_chart(root, "", (x_desc, y_desc), (x0, x1), (y0, y1))?;
    let shade = RGBColor(150, 180, 230);
    // The band as one polygon: the upper edge out, the lower edge back.
    let outline: Vec<(f64, f64)> = ph.iter().chain(pl.iter().rev()).copied().collect();
    if outline.len() >= 3 {
        chart
            .draw_series([Polygon::new(outline, shade.mix(0.5).filled())])
            .map_err(err)?;
    }
    chart
        .draw_series(LineSeries::new(pm.iter().copied(), BLUE.stroke_width(2)))
        .map_err(err)?;
    draw_legend(
        &chart,
        &[("5–95 % of the draws", shade, 6), (label, BLUE, 2)],
        &map,
        &[&pl, &pm, &ph],
    )?;
    root.present().map_err(err)?;
    Ok(vec![map])
}

/// The instrument's trade-off: the band found under each drivers' current limit (a line
/// through the limits) and the peak coil current each of those designs draws (dots at the
/// same band), the band as log₁₀ of Hz; a limit with no feasible design (`None`) is left out.
pub fn draw_tradeoff<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    limits_a: &[f64],
    band_hz: &[Option<f64>],
    peak_a: &[f64],
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let feasible: Vec<(f64, f64, f64)> = limits_a
        .iter()
        .zip(band_hz)
        .zip(peak_a)
        .filter_map(|((l, b), p)| {
            let b = (*b)?;
            (b > 0.0 && b.is_finite() && l.is_finite() && p.is_finite())
                .then(|| (*l, b.log10(), *p))
        })
        .collect();
    let (x0, x1) = padded_range(feasible.iter().flat_map(|f| [f.0, f.2]).chain([0.0]), 0.05);
    let (y0, y1) = padded_range(feasible.iter().map(|f| f.1), 0.1);
    let (mut chart, map) = plane_chart(
        root,
        "",
        ("coil current (A)", "log₁₀(band / 1 Hz)"),
        (x0, x1),
        (y0, y1),
    )?;
    let orange = RGBColor(200, 80, 0);
    chart
        .draw_series(LineSeries::new(
            feasible.iter().map(|f| (f.0, f.1)),
            BLUE.stroke_width(2),
        ))
        .map_err(err)?;
    chart
        .draw_series(
            feasible
                .iter()
                .map(|f| Circle::new((f.0, f.1), 4, BLUE.filled())),
        )
        .map_err(err)?;
    chart
        .draw_series(
            feasible
                .iter()
                .map(|f| Circle::new((f.2, f.1), 4, orange.stroke_width(2))),
        )
        .map_err(err)?;
    let marks: Vec<(f64, f64)> = feasible
        .iter()
        .flat_map(|f| [(f.0, f.1), (f.2, f.1)])
        .collect();
    draw_legend(
        &chart,
        &[
            ("band under the drivers' limit", BLUE, 2),
            ("peak coil current the design draws", orange, 2),
        ],
        &map,
        &[&marks],
    )?;
    root.present().map_err(err)?;
    Ok(vec![map])
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{loop_view, overview, recorder};
    use super::*;

    #[test]
    fn the_tradeoff_draws_its_feasible_limits_only() {
        let (root, stats) = recorder();
        let maps = draw_tradeoff(
            &root,
            &[0.4, 0.7, 1.0],
            &[Some(0.01), None, Some(7.0)],
            &[0.39, 0.7, 0.98],
        )
        .unwrap();
        let s = stats.borrow();
        // Two limits' dots and two designs' rings, the line through the two limits.
        assert_eq!(s.circles, 4);
        let m = &maps[0];
        assert!(m.x.0 <= 0.0 && m.x.1 >= 1.0, "{:?}", m.x);
        assert!(m.y.0 < -2.0 && m.y.1 > 7f64.log10(), "{:?}", m.y);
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
    fn phase_portrait_draws_the_path_and_its_ends() {
        let v = loop_view();
        let (root, stats) = recorder();
        draw_phase_portrait(&root, &v.portrait.0, &v.portrait.1, "mm").unwrap();
        assert!(stats.borrow().circles >= 2);
        assert!(stats.borrow().lines > 1000);
        let (root, _) = recorder();
        draw_phase_portrait(&root, &[], &[], "mm").unwrap();
    }

    #[test]
    fn a_fan_shades_its_band_and_draws_its_median() {
        let t: Vec<f64> = (0..201).map(|k| k as f64 * 0.05).collect();
        let mid: Vec<f64> = t.iter().map(|x| (-x).exp() * (3.0 * x).sin()).collect();
        let lo: Vec<f64> = mid.iter().map(|v| v - 0.1).collect();
        let hi: Vec<f64> = mid.iter().map(|v| v + 0.1).collect();
        let (root, stats) = recorder();
        draw_fan(
            &root,
            &t,
            (&lo, &mid, &hi),
            ("time (s)", "X (mm)"),
            "median",
        )
        .unwrap();
        let s = stats.borrow();
        // The shading's scan lines and the median's segments.
        assert!(s.lines > 300, "{}", s.lines);
        assert!(s.texts.iter().any(|x| x == "median"));
        assert!(s.texts.iter().any(|x| x == "5–95 % of the draws"));
        assert_eq!(s.out_of_bounds, 0);
        // No draws (an unstable model everywhere): an empty fan, no panic.
        let (root, _) = recorder();
        draw_fan(&root, &[], (&[], &[], &[]), ("t", "y"), "median").unwrap();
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
    fn empty_data_does_not_fail() {
        let (root, _) = recorder();
        draw_time_response(&root, &[], &[], "y", &StepMarks::default()).unwrap();
    }
}
