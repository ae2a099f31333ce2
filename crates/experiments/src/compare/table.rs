//! The comparison report as a text table ([`render_table`]).

use super::CompareReport;

/// The report as text: per scenario, one line per row with success, LTL
/// violation, collision and timeout (% of episodes), the mean time to the goal of
/// the successful episodes (s), the decisions the shield vetoed at (% of
/// decisions) and the mean and 99th-percentile milliseconds per decision.
pub fn render_table(report: &CompareReport) -> String {
    let mut out = String::new();
    let width = report
        .groups
        .iter()
        .flat_map(|g| g.rows.iter().map(|r| r.label.len()))
        .max()
        .unwrap_or(0)
        .max("planner".len());
    for (i, g) in report.groups.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&format!(
            "{} episodes per row, seeds {} to {}, on {}\n",
            report.episodes,
            report.seed,
            report.seed.wrapping_add(report.episodes.saturating_sub(1)),
            g.scenario
        ));
        out.push_str(&format!(
            "{:<width$} {:>8} {:>10} {:>10} {:>8} {:>8} {:>7} {:>9} {:>9}\n",
            "planner",
            "success%",
            "violation%",
            "collision%",
            "timeout%",
            "to goal",
            "vetoed%",
            "ms/dec",
            "p99 ms",
        ));
        for r in &g.rows {
            let goal = r
                .time_to_goal
                .map_or_else(|| "-".to_string(), |t| format!("{t:.1}s"));
            let vetoed = if r.shield {
                format!(
                    "{:.1}",
                    100.0 * r.shield_vetoes as f64 / r.decisions.max(1) as f64
                )
            } else {
                "-".to_string()
            };
            out.push_str(&format!(
                "{:<width$} {:>8.1} {:>10.1} {:>10.1} {:>8.1} {:>8} {:>7} {:>9} {:>9}\n",
                r.label,
                r.success,
                r.violation,
                r.collision,
                r.timeout,
                goal,
                vetoed,
                format_ms(r.timing.mean_ms),
                format_ms(r.timing.p99_ms),
            ));
        }
    }
    out
}

/// Milliseconds with two or three significant digits (`0.00042`, `0.012`,
/// `1.23`, `45.6`, `1234`).
fn format_ms(ms: f64) -> String {
    if ms < 0.001 {
        format!("{ms:.5}")
    } else if ms < 0.01 {
        format!("{ms:.4}")
    } else if ms < 0.1 {
        format!("{ms:.3}")
    } else if ms < 10.0 {
        format!("{ms:.2}")
    } else if ms < 100.0 {
        format!("{ms:.1}")
    } else {
        format!("{ms:.0}")
    }
}
