//! The jig itself: a mode shape of the string and the top view of the tip among the coils.

use super::{err, finite_points, PlotError, LIGHT_LINES};
use plotters::coord::Shift;
use plotters::prelude::*;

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
    use super::super::test_support::recorder;
    use super::*;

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
}
