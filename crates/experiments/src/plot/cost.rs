//! The cost curve of a run under a cost limit (`cost.png`, [`cost_curve`]):
//! episode costs, their rolling mean and the Lagrange multiplier λ.

use wisemove_rl::metrics::{TrainingEpisode, ROLLING_WINDOW};
use wisemove_worlds::render::{draw_text, Frame, Rgb};

use super::draw::{curve_grid, label, ticks, title_and_steps_axis, AXIS, DOT, SCALE, TICKS, WHITE};

/// Colour of the rolling mean episode cost.
pub const COST_COLOUR: Rgb = [200, 40, 40];
/// Colour of the Lagrange multiplier λ.
pub const LAMBDA_COLOUR: Rgb = [130, 50, 170];

/// Draws the cost curve of a run under a cost limit into a `width × height`
/// frame: each episode's cost (grey dots), their mean over the last 100 (red,
/// left axis) and λ after each episode (purple, right axis, 0 to its largest).
/// Episodes without a cost (a run without a limit) are left out.
pub fn cost_curve(episodes: &[TrainingEpisode], width: u32, height: u32) -> Frame {
    let (w, h) = (width.max(240), height.max(160));
    let mut f = Frame::new(w, h, WHITE);
    let glyph_h = 7 * SCALE;
    let points: Vec<(usize, f64, f64)> = episodes
        .iter()
        .filter_map(|e| Some((e.step, f64::from(e.cost?), f64::from(e.lambda?))))
        .collect();
    let (left, right) = (78.0, 78.0);
    let (top, bottom) = (40.0, 50.0);
    let (x0, x1, y0, y1) = (left, w as f64 - right, top, h as f64 - bottom);
    let max_step = points.last().map_or(1, |p| p.0).max(1) as f64;
    let hi = points.iter().map(|p| p.1).fold(0.0, f64::max).max(1e-6);
    let lambda_hi = points.iter().map(|p| p.2).fold(0.0, f64::max).max(1e-6);
    let px = |step: f64| x0 + step / max_step * (x1 - x0);
    let py = |c: f64| y1 - c / hi * (y1 - y0);
    let pl = |l: f64| y1 - l / lambda_hi * (y1 - y0);
    curve_grid(
        &mut f,
        (x0, x1, y0, y1),
        ticks(0.0, hi, TICKS),
        &py,
        max_step,
        &px,
    );
    for t in ticks(0.0, lambda_hi, TICKS) {
        let y = pl(t);
        draw_text(
            &mut f,
            (x1 + 6.0) as u32,
            (y - glyph_h as f64 / 2.0).max(0.0) as u32,
            &label(t),
            SCALE,
            LAMBDA_COLOUR,
        );
    }
    f.draw_line((x0, y1), (x1, y1), 1.5, AXIS);
    f.draw_line((x0, y0), (x0, y1), 1.5, AXIS);
    f.draw_line((x1, y0), (x1, y1), 1.5, LAMBDA_COLOUR);
    let mut sum = 0.0f64;
    let mut prev_mean: Option<(f64, f64)> = None;
    let mut prev_lambda: Option<(f64, f64)> = None;
    for (i, &(step, cost, lambda)) in points.iter().enumerate() {
        let x = px(step as f64);
        let y = py(cost);
        f.fill_rect(x - 1.0, y - 1.0, x + 1.0, y + 1.0, DOT);
        sum += cost;
        if i >= ROLLING_WINDOW {
            sum -= points[i - ROLLING_WINDOW].1;
        }
        let mean = (x, py(sum / (i + 1).min(ROLLING_WINDOW) as f64));
        if let Some(p) = prev_mean {
            f.draw_line(p, mean, 2.0, COST_COLOUR);
        }
        prev_mean = Some(mean);
        let l = (x, pl(lambda));
        if let Some(p) = prev_lambda {
            f.draw_line(p, l, 2.0, LAMBDA_COLOUR);
        }
        prev_lambda = Some(l);
    }
    let title = "EPISODE COST: MEAN OF LAST 100 (RED); LAMBDA (PURPLE, RIGHT)";
    title_and_steps_axis(&mut f, title, (x0, x1));
    f
}
