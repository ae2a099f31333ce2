//! Drawing one step of a trace: the world-to-pixel transform, the static road
//! scene, the vehicles and the text bar.

use super::body::{body_centre, body_corners};
use super::font::{draw_text, text_width, GLYPH_HEIGHT};
use super::palette;
use super::raster::{Frame, Rgb};
use super::sight::{self, Sight};
use super::{RenderError, RenderOptions, MAX_FRAME_SIDE};
use crate::outcome::OutcomeKind;
use crate::trace::{Geometry, StepLine, Trace, VehicleState};

/// Lines of text in the bar above the scene: step and time; speed and option; outcome.
const BAR_LINES: u32 = 3;
/// Blank font pixels between two text lines and around the bar's text.
const LINE_GAP: u32 = 3;

/// The world-to-pixel transform of a frame: x right, y *up* in the world; x right,
/// y down in the frame. The frame is the roads' extent plus a margin, below a text
/// bar.
#[derive(Clone, Debug, PartialEq)]
pub struct Viewport {
    /// World x at the frame's left edge, m.
    left: f64,
    /// World y at the scene's top edge (just below the bar), m.
    top: f64,
    /// Pixels per metre.
    scale: f64,
    /// Height of the text bar, pixels.
    bar: u32,
    /// Frame width, pixels.
    pub width: u32,
    /// Frame height (bar included), pixels.
    pub height: u32,
}

impl Viewport {
    /// The transform for `geometry` at the options' scale; checks the geometry and the
    /// frame size.
    pub fn new(geometry: &Geometry, opts: &RenderOptions) -> Result<Viewport, RenderError> {
        check_geometry(geometry)?;
        let [x0, x1, y0, y1] = geometry.extent;
        let m = opts.margin_m;
        let scale = opts.pixels_per_metre;
        let bar = opts.font_scale * (LINE_GAP + BAR_LINES * (GLYPH_HEIGHT + LINE_GAP));
        let width = ((x1 - x0 + 2.0 * m) * scale).ceil();
        let height = ((y1 - y0 + 2.0 * m) * scale).ceil() + bar as f64;
        if !(width <= MAX_FRAME_SIDE as f64 && height <= MAX_FRAME_SIDE as f64) {
            return Err(RenderError::FrameTooLarge {
                width: width.min(u64::MAX as f64) as u64,
                height: height.min(u64::MAX as f64) as u64,
            });
        }
        Ok(Viewport {
            left: x0 - m,
            top: y1 + m,
            scale,
            bar,
            width: width.max(1.0) as u32,
            height: height as u32,
        })
    }

    /// Pixel coordinates (x right, y down, fractional) of the world point `(x, y)`.
    pub fn to_pixel(&self, x: f64, y: f64) -> (f64, f64) {
        (
            (x - self.left) * self.scale,
            self.bar as f64 + (self.top - y) * self.scale,
        )
    }

    /// Height of the text bar at the top of the frame, pixels.
    pub fn bar_height(&self) -> u32 {
        self.bar
    }

    /// Fills the world box `[xmin, xmax, ymin, ymax]`.
    pub(super) fn fill_box(&self, frame: &mut Frame, b: [f64; 4], colour: Rgb) {
        let (px0, py0) = self.to_pixel(b[0], b[3]);
        let (px1, py1) = self.to_pixel(b[1], b[2]);
        frame.fill_rect(px0, py0.max(self.bar as f64), px1, py1, colour);
    }

    /// Fills a world polygon.
    pub(super) fn fill_polygon(&self, frame: &mut Frame, points: &[(f64, f64)], colour: Rgb) {
        let pixels: Vec<(f64, f64)> = points.iter().map(|p| self.to_pixel(p.0, p.1)).collect();
        frame.fill_polygon(&pixels, colour);
    }

    /// Draws a world segment `width_m` metres wide.
    pub(super) fn line(
        &self,
        frame: &mut Frame,
        a: (f64, f64),
        b: (f64, f64),
        width_m: f64,
        colour: Rgb,
    ) {
        frame.draw_line(
            self.to_pixel(a.0, a.1),
            self.to_pixel(b.0, b.1),
            width_m * self.scale,
            colour,
        );
    }
}

/// Rejects geometry that cannot be drawn, naming the field.
fn check_geometry(g: &Geometry) -> Result<(), RenderError> {
    let bad = |what: String| Err(RenderError::InvalidGeometry(what));
    let proper = |b: &[f64; 4]| b.iter().all(|v| v.is_finite()) && b[0] < b[1] && b[2] < b[3];
    if !proper(&g.extent) {
        return bad(format!(
            "extent {:?} is not a box [xmin, xmax, ymin, ymax]",
            g.extent
        ));
    }
    if !proper(&g.intersection) {
        return bad(format!(
            "intersection {:?} is not a box [xmin, xmax, ymin, ymax]",
            g.intersection
        ));
    }
    if let Some((i, b)) = g.stop_regions.iter().enumerate().find(|(_, b)| !proper(b)) {
        return bad(format!(
            "stop region {i} {b:?} is not a box [xmin, xmax, ymin, ymax]"
        ));
    }
    for (name, v) in [
        ("lane_width", g.lane_width),
        ("vehicle_length", g.vehicle_length),
        ("vehicle_width", g.vehicle_width),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return bad(format!("{name} {v} is not a positive length"));
        }
    }
    Ok(())
}

/// Rejects a trace that cannot be drawn: no steps, a bad time step, wheelbase or
/// geometry.
pub(crate) fn check_trace(trace: &Trace) -> Result<(), RenderError> {
    if trace.steps.is_empty() {
        return Err(RenderError::EmptyTrace);
    }
    let h = &trace.header;
    if !(h.dt.is_finite() && h.dt > 0.0) {
        return Err(RenderError::InvalidGeometry(format!(
            "header dt {} is not a positive time step",
            h.dt
        )));
    }
    if !(h.wheelbase.is_finite() && h.wheelbase >= 0.0) {
        return Err(RenderError::InvalidGeometry(format!(
            "header wheelbase {} is not a length",
            h.wheelbase
        )));
    }
    check_geometry(&h.geometry)
}

/// Draws the steps of one trace, reusing the static road scene between frames.
pub(crate) struct Renderer<'a> {
    trace: &'a Trace,
    opts: &'a RenderOptions,
    viewport: Viewport,
    /// Grass, roads, markings, buildings and the empty bar: the part no step
    /// changes.
    background: Frame,
    /// What the ego perceives, when it does not perceive perfectly.
    sight: Option<Sight>,
}

impl<'a> Renderer<'a> {
    /// Checks the trace, the options and the geometry, and draws the background.
    pub(crate) fn new(trace: &'a Trace, opts: &'a RenderOptions) -> Result<Self, RenderError> {
        opts.validate()?;
        check_trace(trace)?;
        let h = &trace.header;
        let viewport = Viewport::new(&h.geometry, opts)?;
        let mut background = Frame::new(viewport.width, viewport.height, palette::GRASS);
        background.fill_rect(
            0.0,
            0.0,
            viewport.width as f64,
            viewport.bar as f64,
            palette::BAR,
        );
        draw_roads(&mut background, &viewport, &h.geometry, opts);
        let sight = Sight::of(trace);
        if let Some(sight) = &sight {
            sight.draw_buildings(&mut background, &viewport);
        }
        Ok(Renderer {
            trace,
            opts,
            viewport,
            background,
            sight,
        })
    }

    /// The colours this trace's frames are drawn with (see [`palette::colours`]).
    pub(crate) fn colours(&self) -> &'static [Rgb] {
        palette::colours(self.sight.is_some())
    }

    /// Frame width, pixels.
    pub(crate) fn width(&self) -> u32 {
        self.viewport.width
    }

    /// Frame height, pixels.
    pub(crate) fn height(&self) -> u32 {
        self.viewport.height
    }

    /// The frame of step `index` (0-based position in `trace.steps`).
    pub(crate) fn frame(&self, index: usize) -> Result<Frame, RenderError> {
        let step = self
            .trace
            .steps
            .get(index)
            .ok_or(RenderError::StepOutOfRange {
                index,
                len: self.trace.steps.len(),
            })?;
        let mut frame = self.background.clone();
        self.draw_vehicles(&mut frame, step);
        self.draw_bar(&mut frame, index, step);
        Ok(frame)
    }

    fn draw_vehicles(&self, frame: &mut Frame, step: &StepLine) {
        if let Some(sight) = &self.sight {
            let wheelbase = self.trace.header.wheelbase;
            let width = self.opts.marking_width_m;
            sight.draw_range(frame, &self.viewport, &step.ego, wheelbase, width);
        }
        for other in &step.vehicles {
            let (body, front) = if sight::unperceived(step, other) {
                (palette::UNSEEN, palette::UNSEEN_FRONT)
            } else if other.state.v <= self.opts.stopped_speed {
                (palette::OTHER_STOPPED, palette::OTHER_STOPPED_FRONT)
            } else {
                (palette::OTHER, palette::OTHER_FRONT)
            };
            self.draw_vehicle(frame, &other.state, body, front);
            if self.opts.label_vehicles {
                self.draw_label(frame, &other.state, &other.id.to_string());
            }
        }
        for perceived in sight::outlined(step) {
            sight::draw_outline(frame, &self.viewport, self.trace, perceived);
        }
        // The ego last, so it stays visible when it overlaps another vehicle.
        self.draw_vehicle(frame, &step.ego, palette::EGO, palette::EGO_FRONT);
    }

    /// The body box, then its front `front_fraction` in the lighter colour.
    fn draw_vehicle(&self, frame: &mut Frame, state: &VehicleState, body: Rgb, front: Rgb) {
        let h = &self.trace.header;
        let c = body_corners(state, &h.geometry, h.wheelbase);
        self.viewport.fill_polygon(frame, &c, body);
        let t = 1.0 - self.opts.front_fraction;
        let lerp = |a: (f64, f64), b: (f64, f64)| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        let nose = [lerp(c[0], c[1]), c[1], c[2], lerp(c[3], c[2])];
        self.viewport.fill_polygon(frame, &nose, front);
    }

    /// The vehicle's id at its body centre, when it fits inside the body.
    fn draw_label(&self, frame: &mut Frame, state: &VehicleState, text: &str) {
        let g = &self.trace.header.geometry;
        let short_side = g.vehicle_width.min(g.vehicle_length) * self.viewport.scale;
        let (w, h) = (text_width(text, 1), GLYPH_HEIGHT);
        if (w + 2) as f64 > short_side || (h + 2) as f64 > short_side {
            return;
        }
        let (cx, cy) = body_centre(state, self.trace.header.wheelbase);
        let (px, py) = self.viewport.to_pixel(cx, cy);
        let (x, y) = (px - w as f64 / 2.0, py - h as f64 / 2.0);
        if x >= 0.0 && y >= self.viewport.bar as f64 {
            draw_text(
                frame,
                x.round() as u32,
                y.round() as u32,
                text,
                1,
                palette::BAR,
            );
        }
    }

    fn draw_bar(&self, frame: &mut Frame, index: usize, step: &StepLine) {
        let bar = self.viewport.bar as f64;
        // Repaint the bar: a vehicle beyond the extent may have been drawn under it.
        frame.fill_rect(0.0, 0.0, self.viewport.width as f64, bar, palette::BAR);
        let scale = self.opts.font_scale;
        let line_y = |i: u32| scale * (LINE_GAP + i * (GLYPH_HEIGHT + LINE_GAP));
        let x = scale * LINE_GAP;
        let last = self.trace.steps.len() - 1;
        let last_step = self.trace.steps[last].step;
        let time = step.step as f64 * self.trace.header.dt;
        let first = format!("STEP {}/{}  T {:.1} S", step.step, last_step, time);
        draw_text(frame, x, line_y(0), &first, scale, palette::TEXT);
        let mut second = format!("EGO {:.1} M/S", step.ego.v);
        if let Some(option) = &step.option {
            second.push_str(&format!("  OPTION {option}"));
        }
        draw_text(frame, x, line_y(1), &second, scale, palette::TEXT);
        if let (true, Some(outcome)) = (index == last, &self.trace.outcome) {
            let colour = if outcome.outcome == OutcomeKind::Success {
                palette::SUCCESS
            } else {
                palette::FAILURE
            };
            let mut text = outcome.outcome.as_str().to_uppercase();
            if !outcome.reason.is_empty() {
                text.push_str(&format!(": {}", outcome.reason));
            }
            draw_text(frame, x, line_y(2), &text, scale, colour);
        }
    }
}

/// Roads, the intersection, stop regions and markings.
fn draw_roads(frame: &mut Frame, vp: &Viewport, g: &Geometry, opts: &RenderOptions) {
    let [ex0, ex1, ey0, ey1] = g.extent;
    let [ix0, ix1, iy0, iy1] = g.intersection;
    vp.fill_box(frame, [ex0, ex1, iy0, iy1], palette::ROAD);
    vp.fill_box(frame, [ix0, ix1, ey0, ey1], palette::ROAD);
    for region in &g.stop_regions {
        vp.fill_box(frame, *region, palette::STOP_REGION);
    }
    vp.fill_box(frame, g.intersection, palette::INTERSECTION);

    let w = opts.marking_width_m;
    let (dash, gap) = (opts.dash_length_m, opts.dash_gap_m);
    // Horizontal road: edges solid, lane dividers dashed, outward from the intersection.
    for (from, to) in [(ix0, ex0), (ix1, ex1)] {
        for y in [iy0, iy1] {
            vp.line(frame, (from, y), (to, y), w, palette::MARKING);
        }
        for y in dividers(iy0, iy1, g.lane_width) {
            for (a, b) in dashes(from, to, dash, gap) {
                vp.line(frame, (a, y), (b, y), w, palette::MARKING);
            }
        }
    }
    // Vertical road, the same.
    for (from, to) in [(iy0, ey0), (iy1, ey1)] {
        for x in [ix0, ix1] {
            vp.line(frame, (x, from), (x, to), w, palette::MARKING);
        }
        for x in dividers(ix0, ix1, g.lane_width) {
            for (a, b) in dashes(from, to, dash, gap) {
                vp.line(frame, (x, a), (x, b), w, palette::MARKING);
            }
        }
    }
    for region in &g.stop_regions {
        if let Some((a, b)) = stop_line(*region, g.intersection, opts.stop_line_width_m) {
            vp.line(frame, a, b, opts.stop_line_width_m, palette::STOP_LINE);
        }
    }
}

/// Positions of the lines between lanes of a road spanning `lo..hi` across.
fn dividers(lo: f64, hi: f64, lane_width: f64) -> Vec<f64> {
    let lanes = ((hi - lo) / lane_width).round().max(1.0) as usize;
    (1..lanes).map(|k| lo + k as f64 * lane_width).collect()
}

/// Dash intervals along one axis from `from` towards `to` (either direction), the
/// first dash starting at `from`, the last cut at `to`.
fn dashes(from: f64, to: f64, dash: f64, gap: f64) -> Vec<(f64, f64)> {
    let dir = if to >= from { 1.0 } else { -1.0 };
    let length = (to - from).abs();
    let mut out = Vec::new();
    let mut s = 0.0;
    while s < length {
        let e = (s + dash).min(length);
        out.push((from + dir * s, from + dir * e));
        s += dash + gap;
    }
    out
}

/// The stop line of a stop region: the centre line of a `width`-wide strip along
/// the region's edge that faces the intersection, inside the region; `None` when the
/// region does not lie beside the intersection on one side.
fn stop_line(
    region: [f64; 4],
    intersection: [f64; 4],
    width: f64,
) -> Option<((f64, f64), (f64, f64))> {
    let [sx0, sx1, sy0, sy1] = region;
    let [ix0, ix1, iy0, iy1] = intersection;
    let h = width / 2.0;
    if sx1 <= ix0 {
        Some(((sx1 - h, sy0), (sx1 - h, sy1)))
    } else if sx0 >= ix1 {
        Some(((sx0 + h, sy0), (sx0 + h, sy1)))
    } else if sy0 >= iy1 {
        Some(((sx0, sy0 + h), (sx1, sy0 + h)))
    } else if sy1 <= iy0 {
        Some(((sx0, sy1 - h), (sx1, sy1 - h)))
    } else {
        None
    }
}

/// The frame of step `index` (position in `trace.steps`, 0-based) as an RGB image.
pub fn render_frame(
    trace: &Trace,
    index: usize,
    opts: &RenderOptions,
) -> Result<Frame, RenderError> {
    Renderer::new(trace, opts)?.frame(index)
}

/// The step positions drawn with a stride: `0, k, 2k, …`, always ending with the
/// last step so the outcome is shown.
pub fn frame_indices(len: usize, stride: usize) -> Vec<usize> {
    let mut out: Vec<usize> = (0..len).step_by(stride.max(1)).collect();
    if let (Some(&last), true) = (out.last(), len > 0) {
        if last != len - 1 {
            out.push(len - 1);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_start_at_the_intersection_and_stop_at_the_end() {
        assert_eq!(
            dashes(4.0, 13.0, 2.0, 2.0),
            [(4.0, 6.0), (8.0, 10.0), (12.0, 13.0)]
        );
        assert_eq!(dashes(-4.0, -9.0, 2.0, 2.0), [(-4.0, -6.0), (-8.0, -9.0)]);
    }

    #[test]
    fn dividers_split_a_road_into_lanes() {
        assert_eq!(dividers(-4.0, 4.0, 4.0), [0.0]);
        assert_eq!(dividers(0.0, 12.0, 4.0), [4.0, 8.0]);
        assert!(dividers(0.0, 4.0, 4.0).is_empty());
    }

    #[test]
    fn stop_line_faces_the_intersection_inside_the_region() {
        let i = [-4.0, 4.0, -4.0, 4.0];
        let line = |r| stop_line(r, i, 0.5);
        assert_eq!(
            line([-9.0, -4.0, -4.0, 4.0]),
            Some(((-4.25, -4.0), (-4.25, 4.0)))
        );
        assert_eq!(
            line([4.0, 9.0, -4.0, 4.0]),
            Some(((4.25, -4.0), (4.25, 4.0)))
        );
        assert_eq!(
            line([-4.0, 4.0, 4.0, 9.0]),
            Some(((-4.0, 4.25), (4.0, 4.25)))
        );
        assert_eq!(
            line([-4.0, 4.0, -9.0, -4.0]),
            Some(((-4.0, -4.25), (4.0, -4.25)))
        );
        assert_eq!(line([-1.0, 1.0, -1.0, 1.0]), None);
    }

    #[test]
    fn frame_indices_keep_the_last_step() {
        assert_eq!(frame_indices(7, 3), [0, 3, 6]);
        assert_eq!(frame_indices(8, 3), [0, 3, 6, 7]);
        assert_eq!(frame_indices(1, 5), [0]);
        assert!(frame_indices(0, 2).is_empty());
    }
}
