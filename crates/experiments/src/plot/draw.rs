//! The drawing helpers the charts share: colours, the label font's scale, tick
//! values and labels, the title's layout, a curve's grid, aligned text, and a
//! frame's PNG bytes.

use wisemove_worlds::render::{draw_text, text_width, Frame, Rgb};

pub(super) const DOT: Rgb = [175, 175, 175];
pub(super) const AXIS: Rgb = [40, 40, 40];
pub(super) const GRID: Rgb = [225, 225, 225];
pub(super) const WHITE: Rgb = [255, 255, 255];
/// Font scale of labels (a glyph is 5×7 font pixels).
pub(super) const SCALE: u32 = 2;
pub(super) const TICKS: usize = 5;

/// "Nice" tick values covering `[lo, hi]`: about `n` multiples of 1, 2 or 5 × 10^k.
pub(super) fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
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
pub(super) fn label(v: f64) -> String {
    let a = v.abs();
    if a >= 1e6 {
        format!("{}M", trim(v / 1e6))
    } else if a >= 1e4 {
        format!("{}K", trim(v / 1e3))
    } else {
        trim(v)
    }
}

pub(super) fn trim(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// How the title is laid out: the font scale and each line with its left edge.
/// One line left-aligned with the plot at `x0` in the largest scale (2, else 1)
/// that fits the frame's width, moved left as far as needed; on a frame too narrow
/// for that, two lines at scale 1, split after its `;` or `,`.
pub(super) fn title_layout(title: &str, width: u32, x0: f64) -> (u32, Vec<(u32, String)>) {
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
pub(super) fn curve_grid(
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

/// `text` with its right edge at `x` (clamped to the frame's left edge) and its top
/// at `y`: an axis's tick labels.
pub(super) fn right_aligned_text(
    f: &mut Frame,
    x: f64,
    y: f64,
    text: &str,
    scale: u32,
    colour: Rgb,
) {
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
pub(super) fn centred_text(f: &mut Frame, x: f64, y: f64, text: &str, scale: u32, colour: Rgb) {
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

/// PNG bytes of a frame ([`wisemove_worlds::render::encode_png`]).
pub fn png_bytes(frame: &Frame) -> Result<Vec<u8>, image::ImageError> {
    let mut out = Vec::new();
    wisemove_worlds::render::encode_png(frame, &mut out)?;
    Ok(out)
}

/// A training chart's title over the plot (wrapped to the width, from `x0`) and
/// its x-axis label, `ENVIRONMENT STEPS`, centred under the plot between `x0` and
/// `x1`.
pub(super) fn title_and_steps_axis(f: &mut Frame, title: &str, (x0, x1): (f64, f64)) {
    let (w, h) = (f.width, f.height);
    let (tscale, lines) = title_layout(title, w, x0);
    for (k, (tx, line)) in lines.iter().enumerate() {
        draw_text(f, *tx, 8 + k as u32 * (9 * tscale), line, tscale, AXIS);
    }
    let xlabel = "ENVIRONMENT STEPS";
    let tw = text_width(xlabel, SCALE) as f64;
    draw_text(
        f,
        ((x0 + x1 - tw) / 2.0) as u32,
        h - 7 * SCALE - 6,
        xlabel,
        SCALE,
        AXIS,
    );
}
