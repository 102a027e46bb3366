//! Plots on a logarithmic frequency axis (Bode diagrams of a plant and of a loop, coupling
//! ratios) and the loop's Nyquist plot.

use super::{
    chart_map, draw_legend, err, finite_points, freq_chart, line_points, padded_range, plane_chart,
    Charts, FreqUnit, PlotError, MAX_LINE_POINTS,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use sim_core::Bode;

/// Draws a Bode plot: magnitude (dB) in the upper half, unwrapped phase (deg) in the lower,
/// on a logarithmic frequency axis, with an optional marker at `peak_omega_rad_s` and
/// measured `points` (ω rad/s, dB, deg) as dots over the line (an estimate the line was
/// fitted to); the axes cover both.
pub fn draw_bode<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    bode: &Bode,
    unit: FreqUnit,
    peak_omega_rad_s: Option<f64>,
    points: &[(f64, f64, f64)],
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let f: Vec<f64> = bode.omega_rad_s.iter().map(|&w| unit.convert(w)).collect();
    let mag = finite_points(&f, &bode.mag_db);
    let phase = finite_points(&f, &bode.phase_deg);
    let mag: Vec<_> = mag.into_iter().filter(|p| p.0 > 0.0).collect();
    let phase: Vec<_> = phase.into_iter().filter(|p| p.0 > 0.0).collect();
    let dots: Vec<(f64, f64, f64)> = points
        .iter()
        .map(|&(w, db, deg)| (unit.convert(w), db, deg))
        .filter(|p| p.0 > 0.0 && p.1.is_finite() && p.2.is_finite())
        .collect();
    let dot = |x: f64, y: f64| Circle::new((x, y), 2, RGBColor(90, 90, 90).filled());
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
    let (m0, m1) = padded_range(
        mag.iter().map(|p| p.1).chain(dots.iter().map(|d| d.1)),
        0.05,
    );
    let mut top = freq_chart(
        &upper,
        Some((title, 16)),
        None,
        "magnitude (dB)",
        (flo, fhi),
        (m0, m1),
    )?;
    top.draw_series(dots.iter().map(|d| dot(d.0, d.1)))
        .map_err(err)?;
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
    let (p0, p1) = padded_range(
        phase.iter().map(|p| p.1).chain(dots.iter().map(|d| d.2)),
        0.05,
    );
    let mut bottom = freq_chart(
        &lower,
        None,
        Some(unit.label()),
        "phase (deg)",
        (flo, fhi),
        (p0, p1),
    )?;
    bottom
        .draw_series(dots.iter().map(|d| dot(d.0, d.2)))
        .map_err(err)?;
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
    draw_db_curves(
        root,
        ("Coupling left", "coupling ratio (dB)"),
        &c.omega_rad_s,
        &[
            (&c.before_x, RGBColor(170, 170, 170), "into X, no decoupler"),
            (&c.before_y, RGBColor(210, 210, 210), "into Y, no decoupler"),
            (&c.after_x, RGBColor(0, 90, 200), "into X, decoupled"),
            (&c.after_y, RGBColor(200, 80, 0), "into Y, decoupled"),
        ],
        unit,
    )
}

/// Draws magnitudes (absolute ratios) in dB on a logarithmic frequency axis, one line and
/// legend entry each; the axis runs over the first series' frequencies and zeros are clipped
/// to −200 dB rather than dropped.
pub fn draw_db_curves<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (title, y_desc): (&str, &str),
    omega_rad_s: &[f64],
    series: &[(&[f64], RGBColor, &str)],
    unit: FreqUnit,
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let f: Vec<f64> = omega_rad_s.iter().map(|&w| unit.convert(w)).collect();
    // NaN stays NaN (skipped): f64::max would turn it into the floor.
    let db = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .map(|r| {
                if r.is_nan() {
                    *r
                } else {
                    20.0 * r.max(1e-12).log10()
                }
            })
            .collect()
    };
    let pts: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|(y, _, _)| {
            finite_points(&f, &db(y))
                .into_iter()
                .filter(|p| p.0 > 0.0)
                .collect()
        })
        .collect();
    let (flo, fhi) = match pts.first().and_then(|p| Some((p.first()?, p.last()?))) {
        Some((a, b)) if b.0 > a.0 => (a.0, b.0),
        _ => (0.01, 100.0),
    };
    let (y0, y1) = padded_range(pts.iter().flatten().map(|p| p.1.max(-200.0)), 0.05);
    let mut chart = freq_chart(
        root,
        Some((title, 16)),
        Some(unit.label()),
        y_desc,
        (flo, fhi),
        (y0.max(-200.0), y1),
    )?;
    for (p, (_, colour, _)) in pts.iter().zip(series.iter()) {
        chart
            .draw_series(LineSeries::new(
                p.iter().map(|&(x, y)| (x, y.max(-200.0))),
                colour.stroke_width(2),
            ))
            .map_err(err)?;
    }
    let legend: Vec<_> = series.iter().map(|(_, c, name)| (*name, *c, 2)).collect();
    let map = chart_map(&chart, true, (unit.label(), y_desc));
    let data: Vec<&[(f64, f64)]> = pts.iter().map(Vec::as_slice).collect();
    draw_legend(&chart, &legend, &map, &data)?;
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

/// Nyquist plot of a loop gain L(jω): the ω > 0 branch (blue), its mirror for ω < 0 (light
/// blue) and the critical point −1 (red ×). The window holds −1 and the curve out to |L| = 10;
/// farther parts (a loop with integrators) run off the plot, which says so.
pub fn draw_nyquist<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    re: &[f64],
    im: &[f64],
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let pts = line_points(re, im, MAX_LINE_POINTS);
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

#[cfg(test)]
mod tests {
    use super::super::test_support::{loop_view, overview, recorder};
    use super::*;

    #[test]
    fn bode_draws_both_halves_and_skips_non_finite() {
        let mut o = overview();
        o.bode.mag_db[3] = f64::NAN;
        o.bode.phase_deg[5] = f64::INFINITY;
        let (root, stats) = recorder();
        draw_bode(
            &root,
            "Bode diagram",
            &o.bode,
            FreqUnit::Hz,
            Some(o.peak.omega_rad_s),
            &[],
        )
        .unwrap();
        let s = stats.borrow();
        assert!(s.texts.iter().any(|t| t == "magnitude (dB)"));
        assert!(s.texts.iter().any(|t| t == "phase (deg)"));
        assert!(s.texts.iter().any(|t| t == "frequency (Hz)"));
        assert!(s.lines > 500, "{}", s.lines);
        assert_eq!(s.out_of_bounds, 0);
    }

    #[test]
    fn bode_dots_are_drawn_in_both_halves_and_the_axes_cover_them() {
        let o = overview();
        let w = o.bode.omega_rad_s[10];
        let top = o.bode.mag_db.iter().copied().fold(f64::MIN, f64::max) + 30.0;
        let low = o.bode.phase_deg.iter().copied().fold(f64::MAX, f64::min) - 200.0;
        let points = [(w, top, low), (w, f64::NAN, 0.0), (-1.0, 0.0, 0.0)];
        let (root, stats) = recorder();
        let charts = draw_bode(&root, "estimate", &o.bode, FreqUnit::Hz, None, &points).unwrap();
        // One dot a half for the finite point, none for the others.
        assert_eq!(stats.borrow().circles, 2);
        assert!(stats.borrow().texts.iter().any(|t| t == "estimate"));
        assert!(charts[0].y.1 >= top && charts[1].y.0 <= low, "{charts:?}");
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
        let v = loop_view();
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
}
