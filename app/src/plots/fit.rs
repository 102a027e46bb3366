//! An identification fit: measured against fitted displacement, and the residuals.

use super::{
    chart_map, err, line_budget, line_points, padded_range, Charts, LengthUnit, PlotError,
    LIGHT_LINES,
};
use plotters::coord::Shift;
use plotters::prelude::*;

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
    let budget = line_budget(root.dim_in_pixel().0);
    let pm = line_points(t_s, &meas, budget);
    let pf = line_points(t_s, &fit, budget);
    let pr = line_points(t_s, &res, budget);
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

#[cfg(test)]
mod tests {
    use super::super::test_support::recorder;
    use super::*;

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
}
