//! The plotters backend of every plot on the page: an HTML canvas's 2D context.
//!
//! It draws what plotters asks in the calls the context needs and no more, because on a page
//! of a dozen plots redrawn per slider move the calls are the cost:
//!
//! - **Text is measured by the context** (`measureText`), never by the page's layout. (In the
//!   browser, plotters measures a caption or a legend line by adding a `<span>` to the page and
//!   reading its size, unless the backend measures: a synchronous layout of the whole page,
//!   about a quarter of a millisecond each on the tall page, which was most of a slider move's
//!   drawing time. Legends, which plotters always measures that way, are drawn by
//!   `plots::draw_legend` with this backend's measures.)
//! - **Styles are set only when they change**: the context keeps its stroke and fill colour,
//!   line width, font and text alignment between calls, so a grid of same-coloured lines or a
//!   column of tick labels sets them once.
//! - **Opaque lines of one stroke style are stroked together**: consecutive paths (grid lines,
//!   ticks, series) are subpaths of one canvas path, stroked once when the style changes or
//!   anything else is drawn. Opaque strokes of one colour look the same stroked together or
//!   apart (translucent ones would not: their overlaps would blend), so translucent lines are
//!   stroked one by one.

use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
    FontTransform,
};
use std::cell::RefCell;
use wasm_bindgen::JsCast;
use web_sys::{CanvasRenderingContext2d, HtmlCanvasElement};

/// A context call that failed (the context's exception, as text).
#[derive(Debug)]
pub struct CanvasError(String);

impl std::fmt::Display for CanvasError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "canvas: {}", self.0)
    }
}

impl std::error::Error for CanvasError {}

fn js_err(e: wasm_bindgen::JsValue) -> DrawingErrorKind<CanvasError> {
    DrawingErrorKind::DrawingError(CanvasError(
        e.as_string()
            .unwrap_or_else(|| "the 2D context refused a call".into()),
    ))
}

/// A colour as the context's style value, `rgba(r,g,b,a)`.
fn css(c: BackendColor) -> String {
    let (r, g, b) = c.rgb;
    format!("rgba({r},{g},{b},{})", c.alpha)
}

/// A colour as a comparable key.
type ColourKey = ((u8, u8, u8), u64);

fn key(c: BackendColor) -> ColourKey {
    (c.rgb, c.alpha.to_bits())
}

/// A font as a comparable key: style, size (its bits), family.
type FontKey = (String, u64, String);

fn font_key<S: BackendTextStyle>(style: &S) -> FontKey {
    (
        style.style().as_str().to_string(),
        style.size().to_bits(),
        style.family().as_str().to_string(),
    )
}

/// How many measured texts are kept.
const MEASURED_MAX: usize = 64;

/// A measured text: its font, the text and its size in pixels.
type Measured = (FontKey, String, (u32, u32));

thread_local! {
    /// Texts measured already (captions and legend lines, the same on every redraw), with their
    /// font and size in pixels: measured once per page.
    static MEASURED: RefCell<Vec<Measured>> = const { RefCell::new(Vec::new()) };
}

/// What the context was last told (so an unchanged style is not sent again) and the path not
/// yet stroked.
#[derive(Default)]
struct State {
    stroke: Option<(ColourKey, u32)>,
    fill: Option<ColourKey>,
    font: Option<FontKey>,
    anchor: Option<(u8, u8)>,
    /// The stroke style of the open path, whose subpaths wait for one `stroke()`.
    open_path: Option<(ColourKey, u32)>,
}

/// A plotters backend drawing on a canvas element's 2D context.
pub struct Canvas {
    canvas: HtmlCanvasElement,
    ctx: CanvasRenderingContext2d,
    state: RefCell<State>,
}

impl Canvas {
    /// The backend of `canvas`, or `None` when the browser gives it no 2D context.
    pub fn new(canvas: HtmlCanvasElement) -> Option<Self> {
        let ctx = canvas.get_context("2d").ok()??.dyn_into().ok()?;
        Some(Self {
            canvas,
            ctx,
            state: RefCell::new(State::default()),
        })
    }

    /// Strokes the open path, if any.
    fn flush(&self) {
        if self.state.borrow_mut().open_path.take().is_some() {
            self.ctx.stroke();
        }
    }

    fn set_stroke(&self, c: BackendColor, width: u32) {
        let mut s = self.state.borrow_mut();
        let k = (key(c), width);
        if s.stroke != Some(k) {
            if s.stroke.map(|p| p.0) != Some(k.0) {
                self.ctx.set_stroke_style_str(&css(c));
            }
            if s.stroke.map(|p| p.1) != Some(width) {
                self.ctx.set_line_width(f64::from(width));
            }
            s.stroke = Some(k);
        }
    }

    fn set_fill(&self, c: BackendColor) {
        let mut s = self.state.borrow_mut();
        if s.fill != Some(key(c)) {
            self.ctx.set_fill_style_str(&css(c));
            s.fill = Some(key(c));
        }
    }

    fn set_font<S: BackendTextStyle>(&self, style: &S) {
        let k = font_key(style);
        let mut s = self.state.borrow_mut();
        if s.font.as_ref() != Some(&k) {
            self.ctx
                .set_font(&format!("{} {}px {}", k.0, style.size(), k.2));
            s.font = Some(k);
        }
    }

    fn set_anchor(&self, h: HPos, v: VPos) {
        let k = (h as u8, v as u8);
        let mut s = self.state.borrow_mut();
        if s.anchor != Some(k) {
            self.ctx.set_text_align(match h {
                HPos::Left => "start",
                HPos::Right => "end",
                HPos::Center => "center",
            });
            self.ctx.set_text_baseline(match v {
                VPos::Top => "top",
                VPos::Center => "middle",
                VPos::Bottom => "bottom",
            });
            s.anchor = Some(k);
        }
    }

    /// Adds a polyline to the open path of its stroke style (opaque), or strokes it alone
    /// (translucent), through its [`corners`] only: a settled response's flat tail or a pixel
    /// column's vertical span is one segment.
    fn polyline(&self, c: BackendColor, width: u32, points: &mut dyn Iterator<Item = (f64, f64)>) {
        let Some(first) = points.next() else { return };
        let k = (key(c), width);
        let translucent = c.alpha < 1.0;
        if translucent || self.state.borrow().open_path != Some(k) {
            self.flush();
            self.set_stroke(c, width);
            self.ctx.begin_path();
        }
        self.ctx.move_to(first.0, first.1);
        corners(first, points, &mut |q| self.ctx.line_to(q.0, q.1));
        if translucent {
            self.ctx.stroke();
        } else {
            self.state.borrow_mut().open_path = Some(k);
        }
    }
}

/// The corners of the polyline from `first` through `points`, each passed to `line_to`: the
/// points where it turns and its last point, without repeated points and the inner points of
/// straight runs (exactly collinear, one direction), so the line drawn is the same.
fn corners(
    first: (f64, f64),
    points: &mut dyn Iterator<Item = (f64, f64)>,
    line_to: &mut dyn FnMut((f64, f64)),
) {
    // `a` is the last corner, `b` the end of the straight run from it so far.
    let (mut a, mut b) = (first, None::<(f64, f64)>);
    for p in points {
        match b {
            None if p != a => b = Some(p),
            Some(q) if p != q => {
                let (u, v) = ((q.0 - a.0, q.1 - a.1), (p.0 - q.0, p.1 - q.1));
                let straight = u.0 * v.1 == u.1 * v.0 && u.0 * v.0 + u.1 * v.1 > 0.0;
                if !straight {
                    line_to(q);
                    a = q;
                }
                b = Some(p);
            }
            _ => {}
        }
    }
    if let Some(q) = b {
        line_to(q);
    }
}

impl Drop for Canvas {
    fn drop(&mut self) {
        self.flush();
    }
}

/// A horizontal or vertical line moved half a pixel onto the pixel grid, so that a 1-pixel line
/// covers one row or column instead of blurring over two.
fn on_pixel_grid(from: BackendCoord, to: BackendCoord) -> [(f64, f64); 2] {
    let (mut a, mut b) = (
        (f64::from(from.0), f64::from(from.1)),
        (f64::from(to.0), f64::from(to.1)),
    );
    if from.0 == to.0 {
        a.0 -= 0.5;
        b.0 -= 0.5;
    }
    if from.1 == to.1 {
        a.1 -= 0.5;
        b.1 -= 0.5;
    }
    [a, b]
}

impl DrawingBackend for Canvas {
    type ErrorType = CanvasError;

    fn get_size(&self) -> (u32, u32) {
        (self.canvas.width(), self.canvas.height())
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<CanvasError>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<CanvasError>> {
        self.flush();
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<CanvasError>> {
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.flush();
        self.set_fill(color);
        self.ctx
            .fill_rect(f64::from(point.0), f64::from(point.1), 1.0, 1.0);
        Ok(())
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<CanvasError>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        let line = on_pixel_grid(from, to);
        self.polyline(style.color(), style.stroke_width(), &mut line.into_iter());
        Ok(())
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<CanvasError>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        self.flush();
        let (x, y) = (f64::from(upper_left.0), f64::from(upper_left.1));
        let (w, h) = (
            f64::from(bottom_right.0 - upper_left.0),
            f64::from(bottom_right.1 - upper_left.1),
        );
        if fill {
            self.set_fill(style.color());
            self.ctx.fill_rect(x, y, w, h);
        } else {
            self.set_stroke(style.color(), style.stroke_width());
            self.ctx.stroke_rect(x, y, w, h);
        }
        Ok(())
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<CanvasError>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        let mut points = path.into_iter().map(|p| (f64::from(p.0), f64::from(p.1)));
        self.polyline(style.color(), style.stroke_width(), &mut points);
        Ok(())
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<CanvasError>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        self.flush();
        let mut vert = vert.into_iter();
        let Some(first) = vert.next() else {
            return Ok(());
        };
        self.set_fill(style.color());
        self.ctx.begin_path();
        self.ctx.move_to(f64::from(first.0), f64::from(first.1));
        for p in vert {
            self.ctx.line_to(f64::from(p.0), f64::from(p.1));
        }
        self.ctx.close_path();
        self.ctx.fill();
        Ok(())
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<CanvasError>> {
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        self.flush();
        if fill {
            self.set_fill(style.color());
        } else {
            self.set_stroke(style.color(), style.stroke_width());
        }
        self.ctx.begin_path();
        self.ctx
            .arc(
                f64::from(center.0),
                f64::from(center.1),
                f64::from(radius),
                0.0,
                std::f64::consts::TAU,
            )
            .map_err(js_err)?;
        if fill {
            self.ctx.fill();
        } else {
            self.ctx.stroke();
        }
        Ok(())
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<CanvasError>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.flush();
        // The style is set before a rotation's save(), so that restore() leaves the context
        // as the cached state says.
        let anchor = style.anchor();
        self.set_anchor(anchor.h_pos, anchor.v_pos);
        self.set_fill(color);
        self.set_font(style);
        let turns = match style.transform() {
            FontTransform::None => 0.0,
            FontTransform::Rotate90 => 0.25,
            FontTransform::Rotate180 => 0.5,
            FontTransform::Rotate270 => 0.75,
        };
        let (x, y) = (f64::from(pos.0), f64::from(pos.1));
        if turns == 0.0 {
            return self.ctx.fill_text(text, x, y).map_err(js_err);
        }
        self.ctx.save();
        let drawn = self
            .ctx
            .translate(x, y)
            .and_then(|_| self.ctx.rotate(turns * std::f64::consts::TAU))
            .and_then(|_| self.ctx.fill_text(text, 0.0, 0.0));
        self.ctx.restore();
        drawn.map_err(js_err)
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<CanvasError>> {
        let font = font_key(style);
        let known = MEASURED.with_borrow(|m| {
            m.iter()
                .find(|(f, t, _)| *f == font && t == text)
                .map(|e| e.2)
        });
        if let Some(size) = known {
            return Ok(size);
        }
        self.set_font(style);
        let m = self.ctx.measure_text(text).map_err(js_err)?;
        // The advance width, and the height the font's ascent and descent span.
        let h = m.font_bounding_box_ascent() + m.font_bounding_box_descent();
        let size = (m.width().round() as u32, h.round() as u32);
        MEASURED.with_borrow_mut(|m| {
            if m.len() >= MEASURED_MAX {
                m.remove(0);
            }
            m.push((font, text.to_string(), size));
        });
        Ok(size)
    }
}

#[cfg(test)]
mod tests {
    use super::corners;

    fn of(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
        let mut out = vec![points[0]];
        corners(points[0], &mut points[1..].iter().copied(), &mut |q| {
            out.push(q)
        });
        out
    }

    #[test]
    fn straight_runs_and_repeats_become_one_segment() {
        // A flat tail at two points per pixel column, a vertical span, a turn back.
        let pts = [
            (0.0, 5.0),
            (1.0, 5.0),
            (1.0, 5.0),
            (2.0, 5.0),
            (3.0, 5.0),
            (3.0, 1.0),
            (3.0, 0.0),
            (3.0, 4.0),
            (5.0, 2.0),
            (7.0, 0.0),
        ];
        assert_eq!(
            of(&pts),
            [(0.0, 5.0), (3.0, 5.0), (3.0, 0.0), (3.0, 4.0), (7.0, 0.0)]
        );
        // Nothing to drop: every point a corner; one point or one repeated point stays put.
        let zigzag = [(0.0, 0.0), (1.0, 3.0), (2.0, 0.0), (3.0, 3.0)];
        assert_eq!(of(&zigzag), zigzag);
        assert_eq!(of(&[(1.0, 1.0)]), [(1.0, 1.0)]);
        assert_eq!(of(&[(1.0, 1.0), (1.0, 1.0)]), [(1.0, 1.0)]);
    }
}
