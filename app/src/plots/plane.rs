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
    let (mut chart, map) = s_plane(root, &caption, (x0, x1), (y0, y1))?;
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

/// An s-plane chart (Re s, Im s) with its imaginary axis drawn.
fn s_plane<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    caption: &str,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<(super::PlaneChart<'a, DB>, super::ChartMap), PlotError> {
    let (mut chart, map) = plane_chart(
        root,
        caption,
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
    Ok((chart, map))
}

/// Draws a root locus: the closed-loop poles of 1 + k·L = 0 for each gain as small dots,
/// those of the loop as it is (k = 1) as crosses, those at a gain the user dragged to
/// (`dragged`, may be empty) as green rings, and the imaginary axis; the window holds every
/// point within 100× the median magnitude, as the pole-zero map's.
pub fn draw_root_locus<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    loci: &[Vec<sim_core::Complex64>],
    current: &[sim_core::Complex64],
    dragged: &[sim_core::Complex64],
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let finite = |z: &&sim_core::Complex64| z.re.is_finite() && z.im.is_finite();
    let mut mags: Vec<f64> = current.iter().filter(finite).map(|z| z.norm()).collect();
    mags.sort_by(f64::total_cmp);
    let median = mags.get(mags.len() / 2).copied().unwrap_or(1.0).max(1e-6);
    let inside = |z: &&sim_core::Complex64| finite(z) && z.norm() <= 100.0 * median;
    let all = || loci.iter().flatten().chain(current).filter(inside);
    let (x0, x1) = padded_range(all().map(|z| z.re).chain([0.0]), 0.1);
    let (y0, y1) = padded_range(all().map(|z| z.im).chain([0.0]), 0.1);
    let (mut chart, map) = s_plane(
        root,
        "Root locus of 1 + k·L (k from 0.01 to 100; × at k = 1)",
        (x0, x1),
        (y0, y1),
    )?;
    chart
        .draw_series(
            loci.iter()
                .flatten()
                .filter(inside)
                .map(|z| Circle::new((z.re, z.im), 1, RGBColor(0, 90, 200).filled())),
        )
        .map_err(err)?;
    chart
        .draw_series(
            current
                .iter()
                .filter(inside)
                .map(|z| Cross::new((z.re, z.im), 5, RED.stroke_width(2))),
        )
        .map_err(err)?;
    chart
        .draw_series(
            dragged
                .iter()
                .filter(inside)
                .map(|z| Circle::new((z.re, z.im), 6, RGBColor(0, 150, 60).stroke_width(2))),
        )
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(vec![map])
}

/// Draws a Nichols chart: the loop gain's phase (deg) against its magnitude (dB), the
/// constant-|T| contours given (M in dB, branches of (deg, dB) points) in grey, and the
/// critical point (−180°, 0 dB).
pub fn draw_nichols<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    phase_deg: &[f64],
    mag_db: &[f64],
    contours: &[sim_core::analysis::loop_shape::MContour],
) -> Result<Charts, PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let pts = super::finite_points(phase_deg, mag_db);
    let (x0, x1) = padded_range(pts.iter().map(|p| p.0).chain([-180.0]), 0.05);
    let (y0, y1) = padded_range(pts.iter().map(|p| p.1).chain([0.0]), 0.05);
    let (y0, y1) = (y0.max(-80.0), y1.min(80.0).max(y0.max(-80.0) + 1.0));
    let (mut chart, map) = plane_chart(
        root,
        "Nichols chart with |T| contours",
        ("phase of L (deg)", "|L| (dB)"),
        (x0, x1),
        (y0, y1),
    )?;
    let grey = RGBColor(190, 190, 190);
    for contour in contours {
        for b in &contour.lines {
            let kept = b
                .iter()
                .copied()
                .filter(|p| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1);
            chart
                .draw_series(LineSeries::new(kept, grey.stroke_width(1)))
                .map_err(err)?;
        }
    }
    chart
        .draw_series(LineSeries::new(
            pts.into_iter().filter(|p| p.1 >= y0 && p.1 <= y1),
            RGBColor(0, 90, 200).stroke_width(2),
        ))
        .map_err(err)?;
    chart
        .draw_series([Cross::new((-180.0, 0.0), 6, RED.stroke_width(2))])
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

    #[test]
    fn root_locus_and_nichols_draw_and_skip_non_finite_points() {
        let c = |re: f64, im: f64| sim_core::Complex64::new(re, im);
        let loci = vec![
            vec![c(-1.0, 2.0), c(-1.0, -2.0)],
            vec![c(-0.5, 3.0), c(f64::NAN, 0.0)],
        ];
        let (root, stats) = recorder();
        let maps = draw_root_locus(&root, &loci, &loci[0], &loci[1]).unwrap();
        // Three finite locus points as dots, two crosses (drawn as lines), one finite dragged
        // pole as a ring.
        assert_eq!(stats.borrow().circles, 4);
        assert_eq!(stats.borrow().out_of_bounds, 0);
        assert!(maps[0].x.0 <= -1.0 && maps[0].x.1 >= 0.0);
        let phase = [-90.0, -135.0, f64::NAN, -200.0];
        let mag = [20.0, 6.0, 3.0, -10.0];
        let contours = vec![sim_core::analysis::loop_shape::MContour {
            m_db: 0.0,
            lines: sim_core::analysis::loop_shape::nichols_m_contour(
                1.0,
                &[-200.0, -180.0, -160.0],
            )
            .unwrap(),
        }];
        let (root, stats) = recorder();
        let maps = draw_nichols(&root, &phase, &mag, &contours).unwrap();
        assert!(maps[0].x.0 <= -200.0 && maps[0].x.1 >= -90.0, "{maps:?}");
        assert!(maps[0].y.0 <= -10.0 && maps[0].y.1 >= 20.0);
        assert!(stats.borrow().texts.iter().any(|t| t == "phase of L (deg)"));
        assert_eq!(stats.borrow().out_of_bounds, 0);
    }
}
