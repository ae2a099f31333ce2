//! The comparison chart ([`compare_chart`], `wisemove compare --plot`): safety
//! failures against time to the goal and against compute, per planner, with and
//! without the shield.

use wisemove_worlds::render::{draw_text, text_width, Frame, Rgb};

use super::draw::{
    centred_text, label, png_bytes, right_aligned_text, ticks, title_layout, trim, AXIS, GRID,
    SCALE, TICKS, WHITE,
};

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
    for (radius, filled, text) in [
        (8.0, false, "RING: NO SHIELD"),
        (6.0, true, "DISC: SHIELD ON"),
    ] {
        marker(&mut f, (lx + 6.0, y + 7.0), radius, AXIS, filled);
        draw_text(&mut f, (lx + 20.0) as u32, y as u32, text, SCALE, AXIS);
        y += 24.0;
    }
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
