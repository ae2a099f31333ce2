//! The training curve (`curve.png`): episode returns over environment steps, with
//! labelled axes, drawn with the world's rasteriser and 5×7 font
//! (`wisemove_worlds::render`), so the picture needs no system fonts.
//!
//! Grey dots are single episodes, the blue line is the mean return of the last
//! [`ROLLING_WINDOW`] episodes (left axis); when episodes report success (driving
//! tasks), the green line is the rolling success rate (right axis, 0–100 %). A
//! dashed line marks return 0 when it is in range.
//!
//! The ablation's chart (`ablation.png`, [`ablation_chart`]): per variant, the
//! success and each additional property's violation rate over the trials. Table 2's
//! chart (`table2.png`, [`table2_chart`]): per option, the success with and without
//! the additional LTL beside the paper's. The comparison chart ([`compare_chart`]).
//!
//! Every chart is encoded by the renderer's one PNG encoder
//! ([`wisemove_worlds::render::encode_png`]) and written through the workspace's one
//! atomic writer ([`wisemove_worlds::render::write_png`], [`wisemove_host::atomic`]).

use wisemove_host::atomic::WriteError;
use wisemove_options::OptionKind;
use wisemove_worlds::render::{draw_text, text_width, write_png, Frame, RenderError, Rgb};

use std::path::Path;

use wisemove_rl::metrics::{Metrics, TrainingEpisode, ROLLING_WINDOW};

use crate::evaluate::FailureClass;
use crate::reproduce::ablation::Ablation;
use crate::reproduce::{Table2, PAPER_TABLE2_WITH, PAPER_TABLE2_WITHOUT};

/// Colour of the rolling mean return.
pub const MEAN_COLOUR: Rgb = [20, 60, 200];
/// Colour of the rolling success rate.
pub const SUCCESS_COLOUR: Rgb = [20, 150, 60];
const DOT: Rgb = [175, 175, 175];
const AXIS: Rgb = [40, 40, 40];
const GRID: Rgb = [225, 225, 225];
const WHITE: Rgb = [255, 255, 255];
/// Font scale of labels (a glyph is 5×7 font pixels).
const SCALE: u32 = 2;
const TICKS: usize = 5;

/// "Nice" tick values covering `[lo, hi]`: about `n` multiples of 1, 2 or 5 × 10^k.
fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + step * 1e-9 {
        out.push(if t.abs() < step * 1e-9 { 0.0 } else { t });
        t += step;
    }
    out
}

/// A tick label: integers plainly, large values with k / M, small ones with decimals.
fn label(v: f64) -> String {
    let a = v.abs();
    if a >= 1e6 {
        format!("{}M", trim(v / 1e6))
    } else if a >= 1e4 {
        format!("{}K", trim(v / 1e3))
    } else {
        trim(v)
    }
}

fn trim(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The return axis: the episodes' returns and 0 (so the axis always has its 0
/// label and the sign of the returns shows), at least 2 wide.
fn return_range(episodes: &[TrainingEpisode]) -> (f64, f64) {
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

/// How the title is laid out: the font scale and each line with its left edge.
/// One line left-aligned with the plot at `x0` in the largest scale (2, else 1)
/// that fits the frame's width, moved left as far as needed; on a frame too narrow
/// for that, two lines at scale 1, split after its `;` or `,`.
fn title_layout(title: &str, width: u32, x0: f64) -> (u32, Vec<(u32, String)>) {
    let margin = 6;
    let place = |text: &str, scale: u32| -> Option<u32> {
        let tw = text_width(text, scale);
        if (x0 as u32) + tw + margin <= width {
            Some(x0 as u32)
        } else if tw + 2 * margin <= width {
            Some(width - tw - margin)
        } else {
            None
        }
    };
    for scale in [SCALE, 1] {
        if let Some(x) = place(title, scale) {
            return (scale, vec![(x, title.to_string())]);
        }
    }
    let split = title
        .find(';')
        .or_else(|| title.find(','))
        .map_or(title.len() / 2, |i| i + 1);
    let (a, b) = title.split_at(split);
    let lines = [a.trim(), b.trim()]
        .into_iter()
        .map(|l| (place(l, 1).unwrap_or(margin.min(width)), l.to_string()))
        .collect();
    (1, lines)
}

/// The grid of a curve against training steps, in the plot area `(x0, x1, y0,
/// y1)`: a line and a label left of the axis at each of `y_ticks` (placed by
/// `py`), a line and a label below the axis at each step tick up to `max_step`
/// (placed by `px`).
fn curve_grid(
    f: &mut Frame,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    y_ticks: Vec<f64>,
    py: &dyn Fn(f64) -> f64,
    max_step: f64,
    px: &dyn Fn(f64) -> f64,
) {
    let glyph_h = f64::from(7 * SCALE);
    for t in y_ticks {
        let y = py(t);
        f.draw_line((x0, y), (x1, y), 1.0, GRID);
        right_aligned_text(f, x0 - 6.0, y - glyph_h / 2.0, &label(t), SCALE, AXIS);
    }
    for t in ticks(0.0, max_step, TICKS) {
        let x = px(t);
        f.draw_line((x, y0), (x, y1), 1.0, GRID);
        centred_text(f, x, y1 + 6.0, &label(t), SCALE, AXIS);
    }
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
    let (tscale, lines) = title_layout(title, w, x0);
    for (k, (tx, line)) in lines.iter().enumerate() {
        draw_text(&mut f, *tx, 8 + k as u32 * (9 * tscale), line, tscale, AXIS);
    }
    let xlabel = "ENVIRONMENT STEPS";
    let tw = text_width(xlabel, SCALE) as f64;
    draw_text(
        &mut f,
        ((x0 + x1 - tw) / 2.0) as u32,
        h - glyph_h - 6,
        xlabel,
        SCALE,
        AXIS,
    );
    f
}

/// The file name of the training curve in a run directory.
pub const CURVE_FILE: &str = "curve.png";

/// The file name of the cost curve of a run under a cost limit.
pub const COST_CURVE_FILE: &str = "cost.png";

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
    let (tscale, lines) = title_layout(title, w, x0);
    for (k, (tx, line)) in lines.iter().enumerate() {
        draw_text(&mut f, *tx, 8 + k as u32 * (9 * tscale), line, tscale, AXIS);
    }
    let xlabel = "ENVIRONMENT STEPS";
    let tw = text_width(xlabel, SCALE) as f64;
    draw_text(
        &mut f,
        ((x0 + x1 - tw) / 2.0) as u32,
        h - glyph_h - 6,
        xlabel,
        SCALE,
        AXIS,
    );
    f
}

/// Why a run's metrics could not be written.
#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    /// `metrics.csv` or `metrics.json` (or the folder) cannot be written.
    #[error(transparent)]
    Records(#[from] WriteError),
    /// The training curve cannot be encoded or written.
    #[error(transparent)]
    Curve(#[from] RenderError),
}

/// Writes a run's metrics into `dir`: `metrics.csv`, `metrics.json`
/// ([`Metrics::write_records`]), the training curve [`CURVE_FILE`] (800×480) and,
/// for a run under a cost limit, the cost curve [`COST_CURVE_FILE`] (800×480),
/// atomically each.
pub fn write_metrics(metrics: &Metrics, dir: &Path) -> Result<(), MetricsError> {
    metrics.write_records(dir)?;
    write_png(
        &training_curve(&metrics.episodes, 800, 480),
        &dir.join(CURVE_FILE),
    )?;
    if metrics.episodes.iter().any(|e| e.lambda.is_some()) {
        write_png(
            &cost_curve(&metrics.episodes, 800, 480),
            &dir.join(COST_CURVE_FILE),
        )?;
    }
    Ok(())
}

/// PNG bytes of a frame ([`wisemove_worlds::render::encode_png`]).
pub fn png_bytes(frame: &Frame) -> Result<Vec<u8>, image::ImageError> {
    let mut out = Vec::new();
    wisemove_worlds::render::encode_png(frame, &mut out)?;
    Ok(out)
}

/// Colours of the comparison chart's planners, in row order (then repeated).
pub const COMPARE_COLOURS: [Rgb; 8] = [
    [20, 60, 200],
    [0, 150, 170],
    [120, 60, 190],
    [200, 40, 140],
    [20, 150, 60],
    [220, 120, 0],
    [120, 120, 120],
    [160, 100, 40],
];

/// Ticks of the comparison chart's safety axis (% of episodes).
const SAFETY_TICKS: [f64; 9] = [0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0];
/// The safety axis is logarithmic in `1 + failures / SAFETY_KNEE` (% of episodes):
/// linear near 0 (which it shows), logarithmic above, so 0.5 %, 1 % and 3 % stay
/// apart beside a random planner's 60 %.
const SAFETY_KNEE: f64 = 0.25;

/// Width and height of one panel of the comparison chart.
const PANEL: (f64, f64) = (520.0, 380.0);

/// A filled disc (`filled`) or a ring of radius `r` at `(x, y)`.
fn marker(f: &mut Frame, (x, y): (f64, f64), r: f64, colour: Rgb, filled: bool) {
    let points: Vec<(f64, f64)> = (0..16)
        .map(|i| {
            let a = i as f64 / 16.0 * std::f64::consts::TAU;
            (x + r * a.cos(), y + r * a.sin())
        })
        .collect();
    if filled {
        f.fill_polygon(&points, colour);
    } else {
        for i in 0..points.len() {
            f.draw_line(points[i], points[(i + 1) % points.len()], 2.0, colour);
        }
    }
}

/// `text` with its right edge at `x` (clamped to the frame's left edge) and its top
/// at `y`: an axis's tick labels.
fn right_aligned_text(f: &mut Frame, x: f64, y: f64, text: &str, scale: u32, colour: Rgb) {
    let tw = text_width(text, scale) as f64;
    draw_text(
        f,
        (x - tw).max(0.0) as u32,
        y.max(0.0) as u32,
        text,
        scale,
        colour,
    );
}

/// Text centred on `x`, its top at `y`.
fn centred_text(f: &mut Frame, x: f64, y: f64, text: &str, scale: u32, colour: Rgb) {
    let tw = text_width(text, scale) as f64;
    draw_text(
        f,
        (x - tw / 2.0).max(0.0) as u32,
        y.max(0.0) as u32,
        text,
        scale,
        colour,
    );
}

/// One panel of the comparison chart: safety failures (y, [`SAFETY_KNEE`] scale)
/// against `x` of each row (`None`: not drawn), each planner's row without the
/// shield (ring) joined to its row with the shield (disc). `log_x`: a
/// logarithmic x axis.
#[allow(clippy::too_many_arguments)]
fn compare_panel(
    f: &mut Frame,
    origin: (f64, f64),
    group: &crate::compare::GroupReport,
    colours: &[Rgb],
    x_of: &dyn Fn(&crate::compare::RowReport) -> Option<f64>,
    log_x: bool,
    x_label: &str,
    title: &str,
) {
    let (ox, oy) = origin;
    let (x0, x1, y0, y1) = (
        ox + 70.0,
        ox + PANEL.0 - 15.0,
        oy + 36.0,
        oy + PANEL.1 - 50.0,
    );
    let glyph_h = 7.0 * SCALE as f64;
    let points: Vec<(usize, f64, f64, bool)> = group
        .rows
        .iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let x = x_of(r).filter(|v| v.is_finite() && (!log_x || *v > 0.0))?;
            Some((
                i,
                if log_x { x.log10() } else { x },
                r.safety_failures,
                r.shield,
            ))
        })
        .collect();
    // the x range: whole decades on a log axis, else the data padded by 5 %
    let (mut lo, mut hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.1), h.max(p.1))
        });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if log_x {
        lo = lo.floor();
        hi = hi.ceil().max(lo + 1.0);
    } else {
        let pad = ((hi - lo) * 0.08).max(0.5);
        lo = (lo - pad).max(0.0);
        hi += pad;
    }
    let top = points.iter().fold(1.0f64, |m, p| m.max(p.2));
    let y_max = SAFETY_TICKS
        .iter()
        .copied()
        .find(|t| *t >= top)
        .unwrap_or(100.0);
    let px = |v: f64| x0 + (v - lo) / (hi - lo) * (x1 - x0);
    let scale = |v: f64| (1.0 + v.max(0.0) / SAFETY_KNEE).ln();
    let py = |v: f64| y1 - scale(v) / scale(y_max) * (y1 - y0);
    let mut last_y = f64::INFINITY;
    for t in SAFETY_TICKS.iter().copied().filter(|t| *t <= y_max) {
        let y = py(t);
        // labels at least a glyph and a half apart (the low ticks crowd)
        if last_y - y < 1.5 * glyph_h {
            continue;
        }
        last_y = y;
        f.draw_line((x0, y), (x1, y), 1.0, GRID);
        right_aligned_text(
            f,
            x0 - 6.0,
            y - glyph_h / 2.0,
            &format!("{}%", trim(t)),
            SCALE,
            AXIS,
        );
    }
    let x_ticks: Vec<(f64, String)> = if log_x {
        (lo as i32..=hi as i32)
            .map(|e| {
                let text = if e < -2 {
                    format!("1E{e}")
                } else {
                    trim(10f64.powi(e))
                };
                (f64::from(e), text)
            })
            .collect()
    } else {
        ticks(lo, hi, TICKS)
            .into_iter()
            .map(|t| (t, label(t)))
            .collect()
    };
    for (t, text) in x_ticks {
        let x = px(t);
        f.draw_line((x, y0), (x, y1), 1.0, GRID);
        centred_text(f, x, y1 + 6.0, &text, SCALE, AXIS);
    }
    f.draw_line((x0, y1), (x1, y1), 1.5, AXIS);
    f.draw_line((x0, y0), (x0, y1), 1.5, AXIS);
    // each planner: its unshielded point joined to its shielded one
    for (k, a) in points.iter().enumerate() {
        if a.3 {
            continue;
        }
        let planner = planner_of(&group.rows[a.0].label);
        let colour = colours[a.0];
        // its shielded rows: the same planner, or, for a row without a model of
        // its own, the same planner under each model
        for b in points[k + 1..].iter().filter(|b| b.3) {
            let other = planner_of(&group.rows[b.0].label);
            if other == planner || without_model(&other) == planner {
                f.draw_line((px(a.1), py(a.2)), (px(b.1), py(b.2)), 1.5, colour);
            }
        }
    }
    // discs first, then the (larger) rings, so a row the shield did not change
    // shows as a disc inside its ring
    for (i, x, y, _) in points.iter().filter(|p| p.3) {
        marker(f, (px(*x), py(*y)), 6.0, colours[*i], true);
    }
    for (i, x, y, _) in points.iter().filter(|p| !p.3) {
        marker(f, (px(*x), py(*y)), 8.0, colours[*i], false);
    }
    centred_text(f, (x0 + x1) / 2.0, y1 + 26.0, x_label, SCALE, AXIS);
    draw_text(f, x0 as u32, (oy + 8.0) as u32, title, SCALE, AXIS);
}

/// The comparison chart (`wisemove compare --plot`): for each scenario of the
/// report, two panels side by side, safety failures (LTL violations plus
/// collisions, % of episodes, on a logarithmic scale of `1 + failures / 0.25 %`,
/// so small rates stay apart and 0 shows)
/// against the mean time to the goal of the successful episodes (left) and
/// against the mean milliseconds per decision (right, logarithmic); each
/// planner in its colour (the legend), a ring without the shield and a disc
/// with it, joined by a line, so the shield's effect reads as the line's
/// direction.
pub fn compare_chart(report: &crate::compare::CompareReport) -> Frame {
    // one colour per planner (its label without the shield), in first-row order
    let mut planners: Vec<String> = Vec::new();
    for g in &report.groups {
        for r in &g.rows {
            let base = planner_of(&r.label);
            if !planners.contains(&base) {
                planners.push(base);
            }
        }
    }
    let colour_of = |label: &str| {
        let base = planner_of(label);
        let i = planners.iter().position(|p| *p == base).unwrap_or(0);
        COMPARE_COLOURS[i % COMPARE_COLOURS.len()]
    };
    let legend_w = 20.0
        + planners
            .iter()
            .map(|p| text_width(p, SCALE) as f64)
            .fold(text_width("DISC: SHIELD ON", SCALE) as f64, f64::max)
        + 30.0;
    let head = 40.0;
    let groups = report.groups.len().max(1) as f64;
    let w = (2.0 * PANEL.0 + legend_w) as u32;
    // tall enough for the panels and for the legend's lines (24 px each)
    let legend_h = head + 40.0 + 24.0 * (planners.len() as f64 + 2.0) + 20.0;
    let h = (head + groups * (PANEL.1 + 30.0)).max(legend_h) as u32;
    let mut f = Frame::new(w, h, WHITE);
    let title = format!(
        "SAFETY FAILURES (VIOLATION + COLLISION) VS TIME TO GOAL AND COMPUTE, {} EPISODES PER POINT",
        report.episodes
    );
    let (tscale, lines) = title_layout(&title, w, 70.0);
    for (k, (tx, line)) in lines.iter().enumerate() {
        draw_text(&mut f, *tx, 8 + k as u32 * (9 * tscale), line, tscale, AXIS);
    }
    for (gi, g) in report.groups.iter().enumerate() {
        let oy = head + gi as f64 * (PANEL.1 + 30.0);
        let colours: Vec<Rgb> = g.rows.iter().map(|r| colour_of(&r.label)).collect();
        if gi > 0 {
            f.draw_line((10.0, oy - 4.0), (w as f64 - 10.0, oy - 4.0), 1.0, AXIS);
        }
        draw_text(
            &mut f,
            10,
            oy as u32 + 4,
            &format!("SCENARIO: {}", g.scenario),
            SCALE,
            AXIS,
        );
        compare_panel(
            &mut f,
            (0.0, oy + 24.0),
            g,
            &colours,
            &|r| r.time_to_goal,
            false,
            "MEAN TIME TO GOAL OF SUCCESSES (S)",
            "SAFETY VS PROGRESS",
        );
        compare_panel(
            &mut f,
            (PANEL.0, oy + 24.0),
            g,
            &colours,
            &|r| Some(r.timing.mean_ms),
            true,
            "MEAN MS PER DECISION (LOG)",
            "SAFETY VS COMPUTE",
        );
    }
    // the legend
    let lx = 2.0 * PANEL.0 + 10.0;
    let mut y = head + 40.0;
    for p in &planners {
        marker(&mut f, (lx + 6.0, y + 7.0), 6.0, colour_of(p), true);
        draw_text(&mut f, (lx + 20.0) as u32, y as u32, p, SCALE, AXIS);
        y += 24.0;
    }
    y += 10.0;
    marker(&mut f, (lx + 6.0, y + 7.0), 8.0, AXIS, false);
    draw_text(
        &mut f,
        (lx + 20.0) as u32,
        y as u32,
        "RING: NO SHIELD",
        SCALE,
        AXIS,
    );
    y += 24.0;
    marker(&mut f, (lx + 6.0, y + 7.0), 6.0, AXIS, true);
    draw_text(
        &mut f,
        (lx + 20.0) as u32,
        y as u32,
        "DISC: SHIELD ON",
        SCALE,
        AXIS,
    );
    f
}

/// A comparison row's planner: its label without the shield (`learned + MCTS 100,
/// shield [believed]` is `learned + MCTS 100 [believed]`).
fn planner_of(label: &str) -> String {
    label.replacen(", shield", "", 1)
}

/// A planner without the prediction model its row was run under
/// (`learned, high level [oracle]` is `learned, high level`).
fn without_model(planner: &str) -> &str {
    match planner.rfind(" [") {
        Some(i) if planner.ends_with(']') => &planner[..i],
        _ => planner,
    }
}

/// PNG bytes of [`compare_chart`].
pub fn compare_png(report: &crate::compare::CompareReport) -> Result<Vec<u8>, image::ImageError> {
    png_bytes(&compare_chart(report))
}

/// Colours of the additional properties' violation bars in the ablation chart, in
/// the order of the option's spec (repeated past the fifth).
pub const PROPERTY_COLOURS: [Rgb; 5] = [
    [40, 90, 200],
    [230, 140, 60],
    [150, 60, 170],
    [200, 30, 30],
    [90, 90, 90],
];

/// The ablation as a bar chart: per variant (`all`, `without <property>` in turn,
/// `none`) the mean success over the trials (green, upper panel, 0–100 %) and each
/// additional property's violation rate (lower panel, its own scale), each ± one
/// standard deviation (clipped to the axis), the means written over the bars. A
/// property the variant did not train with is drawn hollow: it is still monitored.
pub fn ablation_chart(ablation: &Ablation) -> Frame {
    let title = format!(
        "ABLATION OF {}'S ADDITIONAL LTL: {} TRIAL{}, {} STEPS, {} PROFILE",
        ablation.option,
        ablation.trials,
        if ablation.trials == 1 { "" } else { "S" },
        ablation.steps,
        ablation.profile,
    );
    titled_ablation_chart(
        ablation,
        &title,
        "VARIANT: THE ADDITIONAL PROPERTIES TRAINED WITH",
    )
}

/// The [`ablation_chart`] of `ablation` under `title`, its groups named by
/// `xlabel`.
pub fn titled_ablation_chart(ablation: &Ablation, title: &str, xlabel: &str) -> Frame {
    let variants = &ablation.variants;
    let n = variants.len().max(1);
    // the properties in the spec's order (that of the variant with all of them),
    // else by name
    let props: Vec<String> = match variants.iter().max_by_key(|v| v.trained_with.len()) {
        Some(v) if v.trained_with.len() == v.violations.len() => v.trained_with.clone(),
        Some(v) => v.violations.keys().cloned().collect(),
        None => Vec::new(),
    };
    let group_w = 200.0;
    let (left, right) = (80.0, 30.0);
    let w = ((left + right + group_w * n as f64) as u32).max(960);
    let glyph_h = 7.0 * SCALE as f64;
    let (x0, x1) = (left, w as f64 - right);
    let colour = |i: usize| PROPERTY_COLOURS[i % PROPERTY_COLOURS.len()];
    // the legend, in rows of the plot's width: (label, colour, hollow, x, y)
    let mut entries: Vec<(String, Rgb, bool)> = vec![("SUCCESS".into(), SUCCESS_COLOUR, false)];
    for (j, p) in props.iter().enumerate() {
        entries.push((p.to_uppercase(), colour(j), false));
    }
    entries.push((
        "HOLLOW: NOT TRAINED WITH (STILL MONITORED)".into(),
        AXIS,
        true,
    ));
    if variants.iter().any(|v| !v.failures.is_empty()) {
        for (k, class) in FailureClass::ALL.iter().enumerate() {
            let name = format!("FAILED: {}", class.name().replace('_', " ")).to_uppercase();
            entries.push((name, FAILURE_COLOURS[k], false));
        }
    }
    let mut legend = Vec::new();
    let (mut x, mut ly) = (x0, 56.0);
    for (label, colour, hollow) in entries {
        let width = 20.0 + text_width(&label, SCALE) as f64;
        if x > x0 && x + width > x1 {
            x = x0;
            ly += glyph_h + 10.0;
        }
        legend.push((label, colour, hollow, x, ly));
        x += width + 16.0;
    }
    // the panels below it: success above, violations below
    let s_top = ly + glyph_h + 70.0;
    let s_bottom = s_top + 230.0;
    let (v_top, v_bottom) = (s_bottom + 60.0, s_bottom + 240.0);
    let h = (v_bottom + 110.0) as u32;
    let mut f = Frame::new(w, h, WHITE);
    let group = (x1 - x0) / n as f64;

    // violations' axis: up to the largest mean + std, at least 1 %
    let v_hi = variants
        .iter()
        .flat_map(|v| v.violations.values().map(|m| m.mean + m.std))
        .fold(1.0f64, f64::max)
        .min(100.0);
    let step = match ticks(0.0, v_hi, 5)[..] {
        [a, b, ..] => b - a,
        _ => v_hi,
    };
    let v_hi = (v_hi / step).ceil() * step;
    let v_ticks = ticks(0.0, v_hi, 5);
    let s_py = |v: f64| s_bottom - v.clamp(0.0, 100.0) / 100.0 * (s_bottom - s_top);
    let v_py = |v: f64| v_bottom - v.clamp(0.0, v_hi) / v_hi * (v_bottom - v_top);

    let y_axis = |f: &mut Frame, values: &[f64], py: &dyn Fn(f64) -> f64| {
        for &t in values {
            let y = py(t);
            f.draw_line((x0, y), (x1, y), 1.0, GRID);
            right_aligned_text(
                f,
                x0 - 6.0,
                y - glyph_h / 2.0,
                &format!("{}%", label(t)),
                SCALE,
                AXIS,
            );
        }
    };
    y_axis(&mut f, &[0.0, 25.0, 50.0, 75.0, 100.0], &s_py);
    y_axis(&mut f, &v_ticks, &v_py);
    for (top, bottom) in [(s_top, s_bottom), (v_top, v_bottom)] {
        f.draw_line((x0, bottom), (x1, bottom), 1.5, AXIS);
        f.draw_line((x0, top), (x0, bottom), 1.5, AXIS);
    }
    for k in 1..n {
        let x = x0 + group * k as f64;
        for (top, bottom) in [(s_top, s_bottom), (v_top, v_bottom)] {
            f.draw_line((x, top), (x, bottom), 1.0, GRID);
        }
    }
    let error_bar = |f: &mut Frame, mid: f64, lo: f64, hi: f64| {
        f.draw_line((mid, lo), (mid, hi), 2.0, AXIS);
        f.draw_line((mid - 5.0, lo), (mid + 5.0, lo), 2.0, AXIS);
        f.draw_line((mid - 5.0, hi), (mid + 5.0, hi), 2.0, AXIS);
    };
    let value_text = |f: &mut Frame, mid: f64, y: f64, v: f64, scale: u32| {
        centred_text(
            f,
            mid,
            y - 7.0 * scale as f64 - 4.0,
            &format!("{v:.1}"),
            scale,
            AXIS,
        );
    };
    for (i, v) in variants.iter().enumerate() {
        let centre = x0 + group * (i as f64 + 0.5);
        // success
        let bar = group * 0.34;
        let (l, r) = (centre - bar / 2.0, centre + bar / 2.0);
        let c = &v.success;
        f.fill_rect(l, s_py(c.mean), r, s_bottom, SUCCESS_COLOUR);
        let (lo, hi) = (s_py(c.mean - c.std), s_py(c.mean + c.std));
        error_bar(&mut f, centre, lo, hi);
        value_text(&mut f, centre, hi.min(s_py(c.mean)), c.mean, SCALE);
        // beside it, the failed episodes stacked by class, from the axis up
        let (fl, fr) = (r + 6.0, r + 6.0 + bar * 0.6);
        let mut base = 0.0;
        for (k, class) in FailureClass::ALL.iter().enumerate() {
            let share = v.failures.get(class).map_or(0.0, |m| m.mean);
            if share > 0.0 {
                f.fill_rect(fl, s_py(base + share), fr, s_py(base), FAILURE_COLOURS[k]);
                base += share;
            }
        }
        // violations, one bar per property
        let k = props.len().max(1) as f64;
        let bw = (group * 0.8 / k).min(44.0);
        let start = centre - bw * k / 2.0;
        for (j, p) in props.iter().enumerate() {
            let Some(m) = v.violations.get(p) else {
                continue;
            };
            let (l, r) = (
                start + bw * j as f64 + 3.0,
                start + bw * (j + 1) as f64 - 3.0,
            );
            let top = v_py(m.mean);
            if v.trained_with.contains(p) {
                f.fill_rect(l, top, r, v_bottom, colour(j));
            } else {
                // monitored, not trained with: an outline
                f.fill_rect(l, top, r, v_bottom, WHITE);
                for (a, b) in [
                    ((l, top), (r, top)),
                    ((l, top), (l, v_bottom)),
                    ((r, top), (r, v_bottom)),
                ] {
                    f.draw_line(a, b, 2.0, colour(j));
                }
            }
            let mid = (l + r) / 2.0;
            if m.std > 0.0 {
                error_bar(&mut f, mid, v_py(m.mean - m.std), v_py(m.mean + m.std));
            }
            value_text(&mut f, mid, v_py(m.mean + m.std), m.mean, 1);
        }
        // the variant's name: `all`, `none`, or `without` over the property
        let lines: Vec<String> = match v.name.strip_prefix("without ") {
            Some(p) => vec!["WITHOUT".into(), p.to_uppercase()],
            None => vec![v.name.to_uppercase()],
        };
        let mut y = v_bottom + 10.0;
        for line in &lines {
            let scale = if text_width(line, SCALE) as f64 <= group - 8.0 {
                SCALE
            } else {
                1
            };
            centred_text(
                &mut f,
                centre,
                y + (glyph_h - 7.0 * scale as f64) / 2.0,
                line,
                scale,
                AXIS,
            );
            y += glyph_h + 6.0;
        }
    }

    // title, legend, panel headings, x label
    let title = title.to_uppercase();
    let (tscale, lines) = title_layout(&title, w, x0);
    for (k, (tx, line)) in lines.iter().enumerate() {
        draw_text(
            &mut f,
            *tx,
            10 + k as u32 * (9 * tscale),
            line,
            tscale,
            AXIS,
        );
    }
    let sub = format!(
        "BARS: MEAN OVER THE TRIALS, WHISKERS: +-1 STD; {} OPTION EPISODES PER TRIAL",
        ablation.episodes
    );
    let (sscale, lines) = title_layout(&sub, w, x0);
    for (k, (sx, line)) in lines.iter().enumerate() {
        draw_text(&mut f, *sx, 34 + k as u32 * 9, line, sscale, AXIS);
    }
    for (label, colour, hollow, x, ly) in &legend {
        let (x, ly) = (*x, *ly);
        f.fill_rect(x, ly, x + 14.0, ly + glyph_h, *colour);
        if *hollow {
            f.fill_rect(x + 2.0, ly + 2.0, x + 12.0, ly + glyph_h - 2.0, WHITE);
        }
        draw_text(&mut f, (x + 20.0) as u32, ly as u32, label, SCALE, AXIS);
    }
    draw_text(
        &mut f,
        x0 as u32,
        (s_top - glyph_h - 12.0) as u32,
        "SUCCESS, % OF EPISODES",
        SCALE,
        AXIS,
    );
    draw_text(
        &mut f,
        x0 as u32,
        (v_top - glyph_h - 12.0) as u32,
        "PROPERTY VIOLATED, % OF EPISODES",
        SCALE,
        AXIS,
    );
    let xlabel = xlabel.to_uppercase();
    let tw = text_width(&xlabel, SCALE) as f64;
    draw_text(
        &mut f,
        ((x0 + x1 - tw) / 2.0).max(0.0) as u32,
        h - glyph_h as u32 - 10,
        &xlabel,
        SCALE,
        AXIS,
    );
    f
}

/// Colours of the failure classes, in [`FailureClass::ALL`]'s order, none a
/// property's ([`PROPERTY_COLOURS`]): waiting in yellow, a collision in dark red,
/// the road left in brown, a rule in pink, a precondition in teal, a timeout while
/// moving in light blue, the rest pale grey.
pub const FAILURE_COLOURS: [Rgb; 7] = [
    [240, 200, 0],
    [120, 0, 0],
    [120, 80, 40],
    [245, 120, 170],
    [0, 150, 150],
    [110, 180, 240],
    [200, 200, 200],
];

/// Bar colour of the policies trained without the additional LTL.
pub const WITHOUT_COLOUR: Rgb = [230, 140, 60];
/// Bar colour of the policies trained with the additional LTL.
pub const WITH_COLOUR: Rgb = [40, 90, 200];
/// Colour of the paper's values (a short line over each bar).
pub const PAPER_COLOUR: Rgb = [200, 30, 30];

/// Table 2 as a grouped bar chart: per option, the mean success without (orange)
/// and with (blue) the additional LTL, ± one standard deviation as error bars
/// (clipped to 0–100 %), the paper's means as red lines across the bars.
pub fn table2_chart(table: &Table2) -> Frame {
    let names: Vec<&str> = OptionKind::ALL
        .iter()
        .map(|k| k.name())
        .filter(|n| table.with.get(n).is_some() || table.without.get(n).is_some())
        .collect();
    let (w, h) = (140 + 150 * names.len().max(1) as u32, 420u32);
    let mut f = Frame::new(w, h, WHITE);
    let glyph_h = 7.0 * SCALE as f64;
    let (x0, x1, y0, y1) = (70.0, w as f64 - 20.0, 70.0, h as f64 - 50.0);
    let py = |v: f64| y1 - v.clamp(0.0, 100.0) / 100.0 * (y1 - y0);
    for k in 0..=4 {
        let v = 25.0 * k as f64;
        f.draw_line((x0, py(v)), (x1, py(v)), 1.0, GRID);
        right_aligned_text(
            &mut f,
            x0 - 6.0,
            py(v) - glyph_h / 2.0,
            &format!("{}%", k * 25),
            SCALE,
            AXIS,
        );
    }
    f.draw_line((x0, y1), (x1, y1), 1.5, AXIS);
    f.draw_line((x0, y0), (x0, y1), 1.5, AXIS);
    let group = (x1 - x0) / names.len().max(1) as f64;
    let bar = group * 0.32;
    for (i, name) in names.iter().enumerate() {
        let centre = x0 + group * (i as f64 + 0.5);
        let kind_index = OptionKind::from_name(name).map_or(0, |k| k.index());
        for (j, (cells, colour, paper)) in [
            (&table.without, WITHOUT_COLOUR, PAPER_TABLE2_WITHOUT),
            (&table.with, WITH_COLOUR, PAPER_TABLE2_WITH),
        ]
        .into_iter()
        .enumerate()
        {
            let left = centre - bar - 2.0 + j as f64 * (bar + 4.0);
            let mid = left + bar / 2.0;
            if let Some(c) = cells.get(name) {
                f.fill_rect(left, py(c.mean), left + bar, y1, colour);
                let (lo, hi) = (py(c.mean - c.std), py(c.mean + c.std));
                f.draw_line((mid, lo), (mid, hi), 2.0, AXIS);
                f.draw_line((mid - 6.0, lo), (mid + 6.0, lo), 2.0, AXIS);
                f.draw_line((mid - 6.0, hi), (mid + 6.0, hi), 2.0, AXIS);
            }
            let p = py(paper[kind_index].0);
            f.draw_line((left - 3.0, p), (left + bar + 3.0, p), 3.0, PAPER_COLOUR);
        }
        centred_text(&mut f, centre, y1 + 10.0, &name.to_uppercase(), SCALE, AXIS);
    }
    let title = format!(
        "TABLE 2: % SUCCESS, MEAN (STD) OVER {} TRIALS, {} STEPS",
        table.trials, table.steps
    );
    draw_text(&mut f, x0 as u32, 12, &title, SCALE, AXIS);
    let mut x = x0;
    for (label, colour) in [
        ("WITHOUT ADD'L LTL", WITHOUT_COLOUR),
        ("WITH ADD'L LTL", WITH_COLOUR),
        ("PAPER", PAPER_COLOUR),
    ] {
        f.fill_rect(x, 40.0, x + 14.0, 40.0 + glyph_h, colour);
        draw_text(&mut f, (x + 20.0) as u32, 40, label, SCALE, AXIS);
        x += 40.0 + text_width(label, SCALE) as f64;
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(
            ticks(0.0, 100_000.0, 5),
            vec![0.0, 20_000.0, 40_000.0, 60_000.0, 80_000.0, 100_000.0]
        );
        assert_eq!(ticks(-1.3, 0.9, 5), vec![-1.0, -0.5, 0.0, 0.5]);
        assert_eq!(label(20_000.0), "20K");
        assert_eq!(label(-0.5), "-0.5");
        assert_eq!(label(2_500_000.0), "2.5M");
    }

    fn rec(i: usize, ret: f32) -> TrainingEpisode {
        TrainingEpisode {
            step: i * 10,
            episode: i,
            ret,
            length: 10,
            success: None,
            success_rate: None,
            value_loss: None,
            policy_loss: None,
            cost: None,
            lambda: None,
        }
    }

    #[test]
    fn write_metrics_writes_the_records_and_a_curve_with_its_mean() {
        let metrics = Metrics {
            episodes: (0..30).map(|i| rec(i, i as f32 - 10.0)).collect(),
        };
        let tmp = tempfile::tempdir().unwrap();
        write_metrics(&metrics, tmp.path()).unwrap();
        assert!(tmp.path().join("metrics.csv").is_file());
        assert!(tmp.path().join("metrics.json").is_file());
        let png = std::fs::read(tmp.path().join(CURVE_FILE)).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (800, 480));
        assert!(
            img.pixels().any(|p| p.0 == MEAN_COLOUR),
            "the rolling mean is drawn"
        );
    }

    #[test]
    fn the_return_axis_always_has_a_zero_tick() {
        for returns in [
            vec![9.0, 500.0],
            vec![-1600.0, -120.0],
            vec![-3.0, 4.0],
            vec![],
        ] {
            let eps: Vec<_> = returns
                .iter()
                .enumerate()
                .map(|(i, &r)| rec(i, r))
                .collect();
            let (lo, hi) = return_range(&eps);
            assert!(
                ticks(lo, hi, TICKS).contains(&0.0),
                "{returns:?}: {lo}..{hi}"
            );
        }
    }

    #[test]
    fn the_title_fits_every_frame_width() {
        for title in [
            "RETURN: MEAN OF LAST 100 (BLUE); SUCCESS RATE (GREEN)",
            "RETURN: EPISODES (GREY), MEAN OF LAST 100 (BLUE)",
        ] {
            for width in [240, 400, 640, 800, 1200] {
                let (scale, lines) = title_layout(title, width, 78.0);
                for (x, line) in &lines {
                    assert!(x + text_width(line, scale) <= width, "{title} at {width}");
                }
                assert_eq!(
                    lines.iter().map(|(_, l)| l.len()).sum::<usize>() + lines.len() - 1,
                    title.len()
                );
            }
        }
        // The default curve.png (800 px) keeps the large font, on one line.
        let (scale, lines) = title_layout(
            "RETURN: EPISODES (GREY), MEAN OF LAST 100 (BLUE)",
            800,
            78.0,
        );
        assert_eq!((scale, lines.len()), (SCALE, 1));
    }

    #[test]
    fn a_constrained_run_gets_a_cost_curve_and_an_unconstrained_one_none() {
        let constrained: Vec<TrainingEpisode> = (0..150)
            .map(|i| TrainingEpisode {
                cost: Some((i % 4) as f32),
                lambda: Some(i as f32 * 0.01),
                ..rec(i, -(i as f32))
            })
            .collect();
        let f = cost_curve(&constrained, 400, 300);
        let has = |f: &Frame, c: Rgb| f.data.chunks_exact(3).any(|p| p == c);
        assert!(has(&f, COST_COLOUR) && has(&f, LAMBDA_COLOUR));
        let tmp = tempfile::tempdir().unwrap();
        let m = Metrics {
            episodes: constrained,
        };
        write_metrics(&m, tmp.path()).unwrap();
        assert!(tmp.path().join(COST_CURVE_FILE).is_file());
        let plain = Metrics {
            episodes: (0..20).map(|i| rec(i, 1.0)).collect(),
        };
        let other = tempfile::tempdir().unwrap();
        write_metrics(&plain, other.path()).unwrap();
        assert!(!other.path().join(COST_CURVE_FILE).exists());
    }

    #[test]
    fn success_line_only_when_episodes_report_success() {
        let rec = |i: usize, rate: Option<f32>| TrainingEpisode {
            step: i * 10,
            episode: i,
            ret: i as f32,
            length: 10,
            success: rate.map(|r| r > 0.5),
            success_rate: rate,
            value_loss: None,
            policy_loss: None,
            cost: None,
            lambda: None,
        };
        let has = |f: &Frame, c: Rgb| f.data.chunks_exact(3).any(|p| p == c);
        let plain: Vec<_> = (0..50).map(|i| rec(i, None)).collect();
        let f = training_curve(&plain, 400, 300);
        assert!(has(&f, MEAN_COLOUR) && !has(&f, SUCCESS_COLOUR));
        let driving: Vec<_> = (0..50).map(|i| rec(i, Some(i as f32 / 50.0))).collect();
        let f = training_curve(&driving, 400, 300);
        assert!(has(&f, MEAN_COLOUR) && has(&f, SUCCESS_COLOUR));
        let empty = training_curve(&[], 400, 300);
        assert!(!has(&empty, MEAN_COLOUR));
    }

    fn ablation_fixture() -> Ablation {
        use crate::reproduce::ablation::{AblationVariant, MeanStdPct};
        use crate::reproduce::table2_cell;
        let props = ["keep_moving", "keep_distance", "stay_in_lane"];
        let mut variants = vec![("all".to_string(), props.to_vec())];
        for p in props {
            variants.push((
                format!("without {p}"),
                props.iter().copied().filter(|q| *q != p).collect(),
            ));
        }
        variants.push(("none".into(), Vec::new()));
        let variants = variants
            .into_iter()
            .enumerate()
            .map(|(i, (name, kept))| AblationVariant {
                name,
                trained_with: kept.iter().map(|p| p.to_string()).collect(),
                success: table2_cell(vec![60.0 + 5.0 * i as f64, 80.0, 90.0]),
                violations: props
                    .iter()
                    .enumerate()
                    .map(|(j, p)| {
                        let mean = 2.0 + j as f64 + i as f64;
                        (p.to_string(), MeanStdPct { mean, std: 1.0 })
                    })
                    .collect(),
                failures: FailureClass::ALL
                    .iter()
                    .map(|&c| {
                        let mean = match c {
                            FailureClass::Waited => 5.0 + i as f64,
                            FailureClass::Collided => 3.0,
                            _ => 0.0,
                        };
                        (c, MeanStdPct { mean, std: 0.0 })
                    })
                    .collect(),
            })
            .collect();
        Ablation {
            option: "KeepLane".into(),
            variants,
            trials: 3,
            steps: 1000,
            episodes: 10,
            seed: 0,
            profile: wisemove_options::Profile::Verdict,
            wall_seconds: 0.0,
        }
    }

    #[test]
    fn the_ablation_chart_is_a_png_with_every_variant_and_property() {
        let ablation = ablation_fixture();
        let frame = ablation_chart(&ablation);
        let png = png_bytes(&frame).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        // five variants of 200 px and the margins; the legend's rows (four with
        // the failure classes) push the panels down from their 720 px with one
        assert_eq!(img.width(), 1110);
        assert_eq!(img.height(), 720 + 3 * 24);
        let count = |c: Rgb| img.pixels().filter(|p| p.0 == c).count();
        assert!(count(SUCCESS_COLOUR) > 5 * 1000, "five success bars");
        for (j, c) in PROPERTY_COLOURS.iter().take(3).enumerate() {
            assert!(count(*c) > 500, "property {j}'s bars");
        }
        assert_eq!(count(PROPERTY_COLOURS[3]), 0, "only three properties");
        // the failures stacked beside each success bar; a class with no episode
        // only in the legend
        let legend = count(FAILURE_COLOURS[2]);
        assert!(legend > 0 && legend < 400, "{legend}");
        assert!(count(FAILURE_COLOURS[0]) > 5 * 300 + legend, "waited");
        assert!(count(FAILURE_COLOURS[1]) > 5 * 150 + legend, "collided");
        // a removed property is drawn hollow: `without keep_moving`'s first bar has
        // a white inside
        // (the second variant's first bar, against the same bar filled)
        let hollow = ablation_chart(&Ablation {
            variants: ablation.variants[..2].to_vec(),
            ..ablation.clone()
        });
        let filled = ablation_chart(&Ablation {
            variants: vec![ablation.variants[0].clone(), ablation.variants[0].clone()],
            ..ablation
        });
        let blue = |f: &Frame| {
            f.data
                .chunks_exact(3)
                .filter(|p| *p == PROPERTY_COLOURS[0])
                .count()
        };
        assert!(
            blue(&hollow) * 4 < blue(&filled) * 3,
            "the removed property is hollow"
        );
    }

    #[test]
    fn the_table2_chart_draws_both_rows_and_the_papers_values() {
        use crate::reproduce::{table2_cell, Cells};
        let cells = Cells(vec![
            ("Stop".into(), table2_cell(vec![50.0, 100.0])),
            ("KeepLane".into(), table2_cell(vec![10.0])),
        ]);
        let table = Table2 {
            table: 2,
            with: cells.clone(),
            without: cells,
            steps: 10,
            episodes: 5,
            trials: 2,
            seed: 0,
            evaluation_seed: 0,
            profile: wisemove_options::Profile::Verdict,
            wall_seconds: 0.0,
        };
        let f = table2_chart(&table);
        let has = |c: Rgb| f.data.chunks_exact(3).any(|p| p == c);
        assert!(has(WITH_COLOUR) && has(WITHOUT_COLOUR) && has(PAPER_COLOUR));
    }
}
