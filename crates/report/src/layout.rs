//! What the figures share about where text goes: tick values a reader can read, labels placed
//! in rows where they fit, and the boxes of every text a figure draws.
//!
//! * [`ticks`]: round tick values (steps of 1, 2, 2.5 or 5 times a power of ten) and their
//!   text with as many decimals as the step needs and no more (`2000`, not `2000.0`).
//! * [`Rows`]: labels placed left to right in a few rows, each in the first row where its box
//!   meets no other; a label that fits nowhere is left out (the legend still names it).
//! * [`TextBoxes`]: a drawing backend that draws nothing and keeps the box of every text
//!   drawn on it, so that a test can check that no two texts of a figure overlap.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind};
use std::cell::RefCell;
use std::rc::Rc;

/// Tick values between `lo` and `hi`, at most about `max` of them, and their texts.
pub fn ticks(lo: f64, hi: f64, max: usize) -> Vec<(f64, String)> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![(lo, tick_text(lo, 0))];
    }
    let raw = (hi - lo) / max.max(1) as f64;
    let p = 10f64.powf(raw.log10().floor());
    // Each multiple of p with the decimals it needs beyond p's own.
    let (step, extra) = [(1.0, 0i64), (2.0, 0), (2.5, 1), (5.0, 0), (10.0, -1)]
        .into_iter()
        .map(|(m, e)| (m * p, e))
        .find(|(s, _)| *s >= raw * (1.0 - 1e-9))
        .unwrap_or((10.0 * p, -1));
    // 1, 2, 5 × 10^k need -k decimals, 2.5 × 10^k one more (none below zero).
    let decimals = (extra - p.log10().round() as i64).max(0) as usize;
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            (v, tick_text(v, decimals))
        })
        .collect()
}

/// An axis over `[lo, hi]` with its ticks where [`ticks`] puts them (plotters' own axes choose
/// their ticks, and print them with decimals they do not need).
#[derive(Clone)]
pub struct TickAxis {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl std::fmt::Debug for TickAxis {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.debug_struct("TickAxis")
            .field("range", &self.inner.range())
            .field("ticks", &self.ticks)
            .finish()
    }
}

impl TickAxis {
    /// The axis over `lo..hi` with ticks at `ticks`.
    pub fn new(lo: f64, hi: f64, ticks: &[(f64, String)]) -> Self {
        Self {
            inner: (lo..hi).into(),
            ticks: ticks.iter().map(|t| t.0).collect(),
        }
    }
}

impl Ranged for TickAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // The ticks are the bold lines; there are no light ones.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// `v` with `decimals` decimals, and never `-0`.
pub fn tick_text(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// A text's box on the figure, in pixels: `[x0, x1) × [y0, y1)`.
#[derive(Debug, Clone, PartialEq)]
pub struct TextBox {
    /// The text.
    pub text: String,
    /// Left.
    pub x0: i32,
    /// Top.
    pub y0: i32,
    /// Right.
    pub x1: i32,
    /// Bottom.
    pub y1: i32,
}

impl TextBox {
    /// Whether the two boxes share any pixel.
    pub fn intersects(&self, o: &TextBox) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
}

/// Every pair of boxes in `boxes` that overlap.
pub fn overlaps(boxes: &[TextBox]) -> Vec<(TextBox, TextBox)> {
    let mut out = Vec::new();
    for (i, a) in boxes.iter().enumerate() {
        for b in &boxes[i + 1..] {
            if a.intersects(b) {
                out.push((a.clone(), b.clone()));
            }
        }
    }
    out
}

/// Labels in rows: each row is a band of pixels `[top + k h, top + (k + 1) h)` across
/// `[x0, x1)`; a label is put in the first row where it meets no label placed before.
#[derive(Debug, Clone)]
pub struct Rows {
    x0: i32,
    x1: i32,
    top: i32,
    height: i32,
    placed: Vec<Vec<(i32, i32)>>,
}

impl Rows {
    /// `count` rows of `height` pixels from `top`, across `[x0, x1)`.
    pub fn new(x0: i32, x1: i32, top: i32, height: i32, count: usize) -> Self {
        Self {
            x0,
            x1,
            top,
            height,
            placed: vec![Vec::new(); count],
        }
    }

    /// Places a label `width` pixels wide starting at `x` (moved left, no further than
    /// `x_min`, if it would leave the rows on the right), with `gap` pixels kept free on each
    /// side. Returns its top-left corner, or `None` when it fits in no row.
    pub fn place(&mut self, x: i32, x_min: i32, width: i32, gap: i32) -> Option<(i32, i32)> {
        let x = x.min(self.x1 - width).max(x_min.max(self.x0));
        if x + width > self.x1 {
            return None;
        }
        let (a, b) = (x - gap, x + width + gap);
        for (k, row) in self.placed.iter_mut().enumerate() {
            if row.iter().all(|&(p, q)| b <= p || q <= a) {
                row.push((a, b));
                return Some((x, self.top + k as i32 * self.height));
            }
        }
        None
    }
}

/// Boxes placed anywhere in a rectangle, each only where it meets none placed before.
#[derive(Debug, Clone)]
pub struct Placer {
    bounds: (i32, i32, i32, i32),
    placed: Vec<(i32, i32, i32, i32)>,
}

impl Placer {
    /// Boxes inside `[x0, x1) × [y0, y1)`.
    pub fn new(x0: i32, y0: i32, x1: i32, y1: i32) -> Self {
        Self {
            bounds: (x0, y0, x1, y1),
            placed: Vec::new(),
        }
    }

    /// Places the box `w × h` at `(x, y)` (top left) if it lies inside and keeps `gap` pixels
    /// from every box placed before; returns whether it did.
    pub fn place(&mut self, x: i32, y: i32, w: i32, h: i32, gap: i32) -> bool {
        let (x0, y0, x1, y1) = self.bounds;
        if x < x0 || y < y0 || x + w > x1 || y + h > y1 {
            return false;
        }
        let b = (x - gap, y - gap, x + w + gap, y + h + gap);
        if self
            .placed
            .iter()
            .any(|p| b.0 < p.2 && p.0 < b.2 && b.1 < p.3 && p.1 < b.3)
        {
            return false;
        }
        self.placed.push((x, y, x + w, y + h));
        true
    }
}

/// The width and height of `text` in `font` \[px\], as the backends lay it out.
pub fn text_size(text: &str, font: &TextStyle) -> (i32, i32) {
    match BackendTextStyle::layout_box(font, text) {
        Ok(((x0, y0), (x1, y1))) => (x1 - x0, y1 - y0),
        Err(_) => (0, 0),
    }
}

/// A drawing backend that draws nothing and keeps the box of every text drawn on it.
#[derive(Debug, Clone)]
pub struct TextBoxes {
    size: (u32, u32),
    boxes: Rc<RefCell<Vec<TextBox>>>,
}

/// The boxes a [`TextBoxes`] backend keeps, shared with it.
pub type Boxes = Rc<RefCell<Vec<TextBox>>>;

impl TextBoxes {
    /// A backend of `size` pixels, and the boxes it will keep, in drawing order.
    pub fn new(size: (u32, u32)) -> (Self, Boxes) {
        let boxes = Boxes::default();
        (
            Self {
                size,
                boxes: boxes.clone(),
            },
            boxes,
        )
    }
}

/// The boxes of every text `draw` draws on a figure of `size` pixels.
pub fn boxes_of<F>(size: (u32, u32), draw: F) -> Result<Vec<TextBox>, Box<dyn std::error::Error>>
where
    F: FnOnce(
        &DrawingArea<TextBoxes, plotters::coord::Shift>,
    ) -> Result<(), Box<dyn std::error::Error>>,
{
    let (backend, boxes) = TextBoxes::new(size);
    {
        let root = backend.into_drawing_area();
        draw(&root)?;
    }
    Ok(boxes.take())
}

/// The error of [`TextBoxes`] (it never fails).
#[derive(Debug)]
pub struct NoError;

impl std::fmt::Display for NoError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("no error")
    }
}

impl std::error::Error for NoError {}

impl DrawingBackend for TextBoxes {
    type ErrorType = NoError;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<NoError>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<NoError>> {
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        _: BackendCoord,
        _: BackendColor,
    ) -> Result<(), DrawingErrorKind<NoError>> {
        Ok(())
    }

    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        _: BackendCoord,
        _: BackendCoord,
        _: &S,
    ) -> Result<(), DrawingErrorKind<NoError>> {
        Ok(())
    }

    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        _: BackendCoord,
        _: BackendCoord,
        _: &S,
        _: bool,
    ) -> Result<(), DrawingErrorKind<NoError>> {
        Ok(())
    }

    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        _: I,
        _: &S,
    ) -> Result<(), DrawingErrorKind<NoError>> {
        Ok(())
    }

    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        _: BackendCoord,
        _: u32,
        _: &S,
        _: bool,
    ) -> Result<(), DrawingErrorKind<NoError>> {
        Ok(())
    }

    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        _: I,
        _: &S,
    ) -> Result<(), DrawingErrorKind<NoError>> {
        Ok(())
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<NoError>> {
        if text.trim().is_empty() || style.color().alpha == 0.0 {
            return Ok(());
        }
        // The box the default text drawing fills: the layout box moved to its anchor, then
        // turned about the anchor point.
        let Ok(((min_x, min_y), (max_x, max_y))) = style.layout_box(text) else {
            return Ok(());
        };
        let (w, h) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -w,
            HPos::Center => -w / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let t = style.transform();
        let corners = [(dx, dy), (dx + w, dy + h)].map(|(x, y)| t.transform(x, y));
        let (xs, ys) = ([corners[0].0, corners[1].0], [corners[0].1, corners[1].1]);
        // The glyphs' own box: a layout box starts at the pen's origin, the ink a little
        // inside it; shrink by one pixel so that boxes that only touch do not count.
        let shrink = 1;
        self.boxes.borrow_mut().push(TextBox {
            text: text.to_string(),
            x0: pos.0 + xs[0].min(xs[1]) + shrink,
            y0: pos.1 + ys[0].min(ys[1]) + shrink,
            x1: pos.0 + xs[0].max(xs[1]) - shrink,
            y1: pos.1 + ys[0].max(ys[1]) - shrink,
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_carry_only_the_decimals_their_step_needs() {
        let t = ticks(-7.0, 2130.0, 6);
        let texts: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(texts, ["0", "500", "1000", "1500", "2000"]);
        let t = ticks(9.3, 10.45, 5);
        let texts: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(texts, ["9.50", "9.75", "10.00", "10.25"]);
        let t = ticks(-10.0, 1600.0, 7);
        let texts: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(texts, ["0", "250", "500", "750", "1000", "1250", "1500"]);
        let t = ticks(0.0, 3.0, 12);
        let texts: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(texts[..3], ["0.00", "0.25", "0.50"]);
        let t = ticks(6.7, 10.2, 5);
        let texts: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(texts, ["7", "8", "9", "10"]);
        let t = ticks(-0.3, 0.3, 4);
        let texts: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(texts, ["-0.2", "0.0", "0.2"]);
        assert_eq!(tick_text(-1e-17, 1), "0.0");
    }

    #[test]
    fn the_text_boxes_backend_finds_two_texts_drawn_over_each_other() {
        crate::font::register();
        let boxes = boxes_of((200, 100), |root| {
            let font = ("sans-serif", 14).into_font();
            root.draw(&Text::new("lock-up clutch 2", (10, 10), font.clone()))?;
            root.draw(&Text::new("lockup-clamp", (60, 14), font.clone()))?;
            root.draw(&Text::new("far away", (10, 60), font))?;
            Ok(())
        })
        .unwrap();
        assert_eq!(boxes.len(), 3);
        let o = overlaps(&boxes);
        assert_eq!(o.len(), 1, "{boxes:?}");
        assert_eq!(o[0].0.text, "lock-up clutch 2");
        // A box is the size the text is drawn at.
        let b = &boxes[2];
        assert!(
            (40..70).contains(&(b.x1 - b.x0)) && (7..16).contains(&(b.y1 - b.y0)),
            "{b:?}"
        );
    }

    #[test]
    fn a_label_goes_to_the_first_row_where_it_meets_no_other() {
        let mut r = Rows::new(0, 100, 10, 15, 2);
        assert_eq!(r.place(0, 0, 40, 2), Some((0, 10)));
        assert_eq!(r.place(20, 20, 40, 2), Some((20, 25)));
        assert_eq!(r.place(30, 30, 40, 2), None);
        // Moved left to stay inside, no further than its own start.
        assert_eq!(r.place(90, 50, 30, 2), Some((70, 10)));
        assert_eq!(r.place(90, 95, 30, 2), None);
    }
}
