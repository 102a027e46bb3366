//! The pole-zero map in the complex plane.

use super::{err, padded_range, plane_chart, Charts, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;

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

#[cfg(test)]
mod tests {
    use super::super::test_support::{loop_view, recorder};
    use super::*;

    #[test]
    fn pole_zero_map_skips_non_finite_poles() {
        let v = loop_view();
        let (root, stats) = recorder();
        let mut poles = v.poles.clone();
        poles.push(sim_core::Complex64::new(f64::NAN, 1.0));
        draw_pole_zero(&root, &poles, &v.zeros).unwrap();
        assert!(stats.borrow().texts.iter().any(|t| t == "Re s (1/s)"));
        assert_eq!(stats.borrow().out_of_bounds, 0);
    }
}
