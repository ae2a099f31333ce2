//! The metrics writer ([`write_metrics`]): a run's records and its curves, in
//! the files a run directory names.

use std::path::Path;

use wisemove_host::atomic::WriteError;
use wisemove_rl::metrics::Metrics;
use wisemove_worlds::render::{write_png, RenderError};

use super::cost::cost_curve;
use super::curve::training_curve;

/// The file name of the training curve in a run directory.
pub const CURVE_FILE: &str = "curve.png";

/// The file name of the cost curve of a run under a cost limit.
pub const COST_CURVE_FILE: &str = "cost.png";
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
