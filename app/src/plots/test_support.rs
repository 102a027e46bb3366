//! What the plot tests share: a backend that records what is drawn instead of rasterising
//! it, and the systems they draw.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters_backend::DrawingErrorKind;
use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle};
use std::cell::RefCell;
use std::rc::Rc;

/// What a recording backend saw.
#[derive(Default)]
pub(super) struct Stats {
    pub(super) lines: usize,
    pub(super) circles: usize,
    pub(super) texts: Vec<String>,
    pub(super) out_of_bounds: usize,
}

/// A backend that records what is drawn instead of rasterising it.
pub(super) struct Recorder(Rc<RefCell<Stats>>);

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

/// A recording drawing area and what it saw.
pub(super) fn recorder() -> (DrawingArea<Recorder, Shift>, Rc<RefCell<Stats>>) {
    let stats = Rc::new(RefCell::new(Stats::default()));
    (Recorder(stats.clone()).into_drawing_area(), stats)
}

/// The plant panel's overview of the printed G_XX.
pub(super) fn overview() -> sim_core::SisoOverview {
    sim_core::siso_overview(&sim_core::thesis_gxx(0.4902).unwrap(), 1000, 300).unwrap()
}

/// The analysis panel's view of the printed loop with the IAE controller (its loop Bode,
/// poles and zeros, phase portrait and Nyquist curve).
pub(super) fn loop_view() -> crate::panels::analysis::AnalysisView {
    crate::panels::analysis::analyse(&crate::LoopKey::thesis(
        sim_core::control::CostKind::Iae,
        sim_core::jig::DecouplerChoice::Printed,
        &crate::lab::START,
    ))
    .unwrap()
}
