//! The training curve (`curve.png`, [`training_curve`]): episode returns over
//! environment steps, their rolling mean and, for driving tasks, the rolling
//! success rate.

use wisemove_rl::metrics::{TrainingEpisode, ROLLING_WINDOW};
use wisemove_worlds::render::{draw_text, Frame, Rgb};

use super::draw::{curve_grid, ticks, title_and_steps_axis, AXIS, DOT, SCALE, TICKS, WHITE};

/// Colour of the rolling mean return.
pub const MEAN_COLOUR: Rgb = [20, 60, 200];
/// Colour of the rolling success rate.
pub const SUCCESS_COLOUR: Rgb = [20, 150, 60];

/// The return axis: the episodes' returns and 0 (so the axis always has its 0
/// label and the sign of the returns shows), at least 2 wide.
pub(super) fn return_range(episodes: &[TrainingEpisode]) -> (f64, f64) {
    let (mut lo, mut hi) = episodes.iter().fold((0.0f64, 0.0f64), |(l, u), e| {
        (l.min(f64::from(e.ret)), u.max(f64::from(e.ret)))
    });
    if episodes.is_empty() {
        hi = 1.0;
    }
    if hi - lo < 1e-6 {
        lo -= 1.0;
        hi += 1.0;
    }
    (lo, hi)
}

/// Draws the curve of `episodes` into a `width × height` frame.
pub fn training_curve(episodes: &[TrainingEpisode], width: u32, height: u32) -> Frame {
    let (w, h) = (width.max(240), height.max(160));
    let mut f = Frame::new(w, h, WHITE);
    let glyph_h = 7 * SCALE;
    let has_success = episodes.iter().any(|e| e.success_rate.is_some());
    let (left, right) = (78.0, if has_success { 62.0 } else { 20.0 });
    let (top, bottom) = (40.0, 50.0);
    let (x0, x1, y0, y1) = (left, w as f64 - right, top, h as f64 - bottom);

    let max_step = episodes.last().map_or(1, |e| e.step).max(1) as f64;
    let (lo, hi) = return_range(episodes);
    let px = |step: f64| x0 + step / max_step * (x1 - x0);
    let py = |r: f64| y1 - (r - lo) / (hi - lo) * (y1 - y0);

    // Grid, ticks and labels.
    curve_grid(
        &mut f,
        (x0, x1, y0, y1),
        ticks(lo, hi, TICKS),
        &py,
        max_step,
        &px,
    );
    if lo < 0.0 && hi > 0.0 {
        let y = py(0.0);
        let mut x = x0;
        while x < x1 {
            f.draw_line((x, y), ((x + 5.0).min(x1), y), 1.0, [150, 150, 150]);
            x += 10.0;
        }
    }

    // Axes (before the data, so a 0 % success line stays visible on the x axis).
    f.draw_line((x0, y1), (x1, y1), 1.5, AXIS);
    f.draw_line((x0, y0), (x0, y1), 1.5, AXIS);
    if has_success {
        f.draw_line((x1, y0), (x1, y1), 1.5, SUCCESS_COLOUR);
        for k in 0..=4 {
            let frac = k as f64 / 4.0;
            let y = y1 - frac * (y1 - y0);
            let text = format!("{}%", k * 25);
            draw_text(
                &mut f,
                (x1 + 6.0) as u32,
                (y - glyph_h as f64 / 2.0) as u32,
                &text,
                SCALE,
                SUCCESS_COLOUR,
            );
        }
    }
    // Episodes and the rolling mean.
    let mut sum = 0.0f64;
    let mut prev_mean: Option<(f64, f64)> = None;
    let mut prev_success: Option<(f64, f64)> = None;
    for (i, e) in episodes.iter().enumerate() {
        let x = px(e.step as f64);
        let y = py(f64::from(e.ret));
        f.fill_rect(x - 1.0, y - 1.0, x + 1.0, y + 1.0, DOT);
        sum += f64::from(e.ret);
        if i >= ROLLING_WINDOW {
            sum -= f64::from(episodes[i - ROLLING_WINDOW].ret);
        }
        let mean = (x, py(sum / (i + 1).min(ROLLING_WINDOW) as f64));
        if let Some(p) = prev_mean {
            f.draw_line(p, mean, 2.0, MEAN_COLOUR);
        }
        prev_mean = Some(mean);
        if let Some(rate) = e.success_rate {
            let s = (x, y1 - f64::from(rate) * (y1 - y0));
            if let Some(p) = prev_success {
                f.draw_line(p, s, 2.0, SUCCESS_COLOUR);
            }
            prev_success = Some(s);
        }
    }

    let title = if has_success {
        "RETURN: MEAN OF LAST 100 (BLUE); SUCCESS RATE (GREEN)"
    } else {
        "RETURN: EPISODES (GREY), MEAN OF LAST 100 (BLUE)"
    };
    title_and_steps_axis(&mut f, title, (x0, x1));
    f
}
