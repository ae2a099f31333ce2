//! A small software rasteriser into an RGB8 frame buffer: filled axis-aligned
//! rectangles, filled polygons (even-odd scanline fill, used for rotated vehicle
//! boxes) and thick line segments.
//!
//! Coordinates here are *pixel* coordinates with x to the right and y down; pixel
//! `(i, j)` covers `[i, i+1) × [j, j+1)` and is painted when its centre
//! `(i + 0.5, j + 0.5)` lies inside the shape. Shapes are clipped to the frame, and a
//! shape with a non-finite coordinate is skipped, so nothing here can panic or write
//! out of bounds.

/// An RGB colour, 8 bits per channel.
pub type Rgb = [u8; 3];

/// An RGB8 image: `width × height` pixels, row-major from the top-left, 3 bytes each.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 3` bytes: R, G, B of each pixel, rows top to bottom.
    pub data: Vec<u8>,
}

impl Frame {
    /// A frame of the given size filled with one colour.
    pub fn new(width: u32, height: u32, fill: Rgb) -> Frame {
        let count = width as usize * height as usize;
        let mut data = Vec::with_capacity(count * 3);
        for _ in 0..count {
            data.extend_from_slice(&fill);
        }
        Frame {
            width,
            height,
            data,
        }
    }

    /// The colour of pixel `(x, y)` (y down from the top), or `None` outside the frame.
    pub fn pixel(&self, x: u32, y: u32) -> Option<Rgb> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 3;
        Some([self.data[i], self.data[i + 1], self.data[i + 2]])
    }

    /// Paints pixels `x0..x1` of row `y`, already clipped by the caller.
    fn span(&mut self, y: usize, x0: usize, x1: usize, colour: Rgb) {
        let row = y * self.width as usize;
        for px in &mut self.data[(row + x0) * 3..(row + x1) * 3].chunks_exact_mut(3) {
            px.copy_from_slice(&colour);
        }
    }

    /// Fills the axis-aligned rectangle `[x0, x1) × [y0, y1)` (pixel units, any order).
    pub fn fill_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, colour: Rgb) {
        if ![x0, y0, x1, y1].iter().all(|v| v.is_finite()) {
            return;
        }
        let (cols, rows) = (
            self.centre_range(x0.min(x1), x0.max(x1), self.width),
            self.centre_range(y0.min(y1), y0.max(y1), self.height),
        );
        if cols.0 >= cols.1 {
            return;
        }
        for y in rows.0..rows.1 {
            self.span(y, cols.0, cols.1, colour);
        }
    }

    /// Fills a simple polygon (convex or not; even-odd rule) given by its vertices.
    pub fn fill_polygon(&mut self, points: &[(f64, f64)], colour: Rgb) {
        if points.len() < 3 || !points.iter().all(|p| p.0.is_finite() && p.1.is_finite()) {
            return;
        }
        let ymin = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let ymax = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let rows = self.centre_range(ymin, ymax, self.height);
        let mut crossings: Vec<f64> = Vec::with_capacity(points.len());
        for y in rows.0..rows.1 {
            let yc = y as f64 + 0.5;
            crossings.clear();
            for (i, a) in points.iter().enumerate() {
                let b = points[(i + 1) % points.len()];
                // Half-open in y so a vertex shared by two edges is counted once.
                if (a.1 <= yc) != (b.1 <= yc) {
                    let t = (yc - a.1) / (b.1 - a.1);
                    crossings.push(a.0 + t * (b.0 - a.0));
                }
            }
            crossings.sort_by(f64::total_cmp);
            for pair in crossings.chunks_exact(2) {
                let cols = self.centre_range(pair[0], pair[1], self.width);
                if cols.0 < cols.1 {
                    self.span(y, cols.0, cols.1, colour);
                }
            }
        }
    }

    /// Draws the segment from `a` to `b` as a filled quad `width` pixels wide
    /// (butt ends). A width below one pixel is widened to one so thin lines stay
    /// visible at small scales.
    pub fn draw_line(&mut self, a: (f64, f64), b: (f64, f64), width: f64, colour: Rgb) {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = (dx * dx + dy * dy).sqrt();
        if !len.is_finite() || len <= 0.0 {
            return;
        }
        let half = width.max(1.0) / 2.0;
        let (nx, ny) = (-dy / len * half, dx / len * half);
        self.fill_polygon(
            &[
                (a.0 + nx, a.1 + ny),
                (b.0 + nx, b.1 + ny),
                (b.0 - nx, b.1 - ny),
                (a.0 - nx, a.1 - ny),
            ],
            colour,
        );
    }

    /// The pixel indices whose centres lie in `[lo, hi)`, clipped to `0..limit`.
    fn centre_range(&self, lo: f64, hi: f64, limit: u32) -> (usize, usize) {
        let clip = |v: f64| (v - 0.5).ceil().clamp(0.0, limit as f64) as usize;
        (clip(lo), clip(hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BG: Rgb = [0, 0, 0];
    const FG: Rgb = [255, 255, 255];

    fn lit(frame: &Frame) -> usize {
        frame.data.chunks_exact(3).filter(|p| *p == FG).count()
    }

    #[test]
    fn rectangle_covers_exactly_the_pixels_whose_centres_are_inside() {
        let mut f = Frame::new(10, 10, BG);
        f.fill_rect(2.0, 3.0, 5.0, 7.0, FG);
        assert_eq!(lit(&f), 3 * 4);
        assert_eq!(f.pixel(2, 3), Some(FG));
        assert_eq!(f.pixel(4, 6), Some(FG));
        assert_eq!(f.pixel(5, 6), Some(BG));
        assert_eq!(f.pixel(4, 7), Some(BG));
    }

    #[test]
    fn shapes_are_clipped_to_the_frame() {
        let mut f = Frame::new(4, 4, BG);
        f.fill_rect(-100.0, -100.0, 100.0, 2.0, FG);
        // A huge triangle whose top edge is y = 3 covers all of row 3.
        f.fill_polygon(&[(-50.0, 3.0), (50.0, 3.0), (50.0, 90.0)], FG);
        assert_eq!(lit(&f), 8 + 4);
        assert_eq!(f.pixel(0, 2), Some(BG));
        f.fill_rect(f64::NAN, 0.0, 3.0, 3.0, BG);
        assert_eq!(lit(&f), 12);
    }

    #[test]
    fn rotated_square_fill_has_the_right_area_and_shape() {
        // A diamond with half-diagonal 10 centred at (20, 20): area 200.
        let mut f = Frame::new(40, 40, BG);
        f.fill_polygon(
            &[(20.0, 10.0), (30.0, 20.0), (20.0, 30.0), (10.0, 20.0)],
            FG,
        );
        let n = lit(&f) as i64;
        assert!((n - 200).abs() <= 20, "diamond area {n}");
        assert_eq!(f.pixel(20, 20), Some(FG));
        assert_eq!(
            f.pixel(12, 12),
            Some(BG),
            "corner of the bounding box is outside"
        );
        // Same polygon listed clockwise fills the same pixels.
        let mut g = Frame::new(40, 40, BG);
        g.fill_polygon(
            &[(10.0, 20.0), (20.0, 30.0), (30.0, 20.0), (20.0, 10.0)],
            FG,
        );
        assert_eq!(f, g);
    }

    #[test]
    fn line_is_at_least_one_pixel_wide_and_spans_its_length() {
        let mut f = Frame::new(20, 5, BG);
        f.draw_line((2.0, 2.5), (12.0, 2.5), 0.2, FG);
        assert_eq!(lit(&f), 10);
        assert!((2..12).all(|x| f.pixel(x, 2) == Some(FG)));
    }
}
