//! The training curve (`curve.png`): episode returns over environment steps, with
//! labelled axes, drawn with the world's rasteriser and 5×7 font
//! (`wisemove_worlds::render`), so the picture needs no system fonts.
//!
//! Grey dots are single episodes, the blue line is the mean return of the last
//! [`ROLLING_WINDOW`](wisemove_rl::metrics::ROLLING_WINDOW) episodes (left axis); when episodes report success (driving
//! tasks), the green line is the rolling success rate (right axis, 0–100 %). A
//! dashed line marks return 0 when it is in range.
//!
//! The ablation's chart (`ablation.png`, [`ablation_chart`]): per variant, the
//! success and each additional property's violation rate over the trials. Table 2's
//! chart (`table2.png`, [`table2_chart`]): per option, the success with and without
//! the additional LTL beside the paper's. The comparison chart ([`compare_chart`]).
//! The cost curve of a run under a cost limit (`cost.png`, [`cost_curve`]), and
//! the writer of a run's records and curves ([`write_metrics`]).
//!
//! Each chart has a module of its own; the drawing helpers they share (colours,
//! ticks, the title's layout, aligned text) are in one, `draw`.
//!
//! Every chart is encoded by the renderer's one PNG encoder
//! ([`wisemove_worlds::render::encode_png`]) and written through the workspace's one
//! atomic writer ([`wisemove_worlds::render::write_png`], [`wisemove_host::atomic`]).

mod ablation;
mod compare;
mod cost;
mod curve;
mod draw;
mod metrics;
mod table2;
#[cfg(test)]
mod tests;

pub use ablation::{ablation_chart, titled_ablation_chart, FAILURE_COLOURS, PROPERTY_COLOURS};
pub use compare::{compare_chart, compare_png, COMPARE_COLOURS};
pub use cost::{cost_curve, COST_COLOUR, LAMBDA_COLOUR};
pub use curve::{training_curve, MEAN_COLOUR, SUCCESS_COLOUR};
pub use draw::png_bytes;
pub use metrics::{write_metrics, MetricsError, COST_CURVE_FILE, CURVE_FILE};
pub use table2::{table2_chart, PAPER_COLOUR, WITHOUT_COLOUR, WITH_COLOUR};
