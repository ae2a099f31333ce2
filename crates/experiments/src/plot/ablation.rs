//! The ablation's chart (`ablation.png`, [`ablation_chart`]): per variant, the
//! success and each additional property's violation rate over the trials, and
//! the failures by class.

use wisemove_worlds::render::{draw_text, text_width, Frame, Rgb};

use super::curve::SUCCESS_COLOUR;
use super::draw::{
    centred_text, label, right_aligned_text, ticks, title_layout, AXIS, GRID, SCALE, WHITE,
};
use crate::evaluate::FailureClass;
use crate::reproduce::ablation::Ablation;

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
