//! Table 2's chart (`table2.png`, [`table2_chart`]): per option, the success
//! with and without the additional LTL beside the paper's.

use wisemove_options::OptionKind;
use wisemove_worlds::render::{draw_text, text_width, Frame, Rgb};

use super::draw::{centred_text, right_aligned_text, title_layout, AXIS, GRID, SCALE, WHITE};
use crate::reproduce::{Table2, PAPER_TABLE2_WITH, PAPER_TABLE2_WITHOUT};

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
    // a chart of few options is narrow: the title shrinks or wraps to fit
    let (tscale, lines) = title_layout(&title, w, x0);
    for (k, (tx, line)) in lines.iter().enumerate() {
        draw_text(
            &mut f,
            *tx,
            12 + k as u32 * (9 * tscale),
            line,
            tscale,
            AXIS,
        );
    }
    // the legend in one row at full size where it fits, else smaller, in rows
    let legend = [
        ("WITHOUT ADD'L LTL", WITHOUT_COLOUR),
        ("WITH ADD'L LTL", WITH_COLOUR),
        ("PAPER", PAPER_COLOUR),
    ];
    let entry_width =
        |label: &str, scale: u32| (20 * scale) as f64 + text_width(label, scale) as f64;
    let one_row: f64 = legend.iter().map(|(l, _)| entry_width(l, SCALE)).sum();
    let (scale, start) = if x0 + one_row <= w as f64 {
        (SCALE, x0)
    } else {
        (1, 6.0)
    };
    let box_side = (7 * scale) as f64;
    let (mut x, mut y) = (start, if scale == SCALE { 40.0 } else { 36.0 });
    for (label, colour) in legend {
        if x > start && x + entry_width(label, scale) > w as f64 {
            (x, y) = (start, y + box_side + 4.0);
        }
        f.fill_rect(x, y, x + box_side, y + box_side, colour);
        draw_text(
            &mut f,
            (x + box_side + 6.0) as u32,
            y as u32,
            label,
            scale,
            AXIS,
        );
        x += entry_width(label, scale);
    }
    f
}
