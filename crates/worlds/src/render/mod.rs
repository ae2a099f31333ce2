//! Rendering of episode traces: PNG frames, an
//! animated GIF and one self-contained HTML replay page.
//!
//! Everything is drawn by a small rasteriser of our own ([`Frame`]) with a built-in
//! 5×7 bitmap font and a fixed 16-colour [`palette`]; nothing is fetched and no font
//! file is read. Rendering reads a [`Trace`] only, never a live world, so it is never
//! on the training path.
//!
//! What a frame shows: grass, the two roads with edge lines and dashed lane dividers,
//! the stop regions (dark red, with a red stop line on the intersection side), the
//! intersection box, the other vehicles (orange; darker when stopped, with their id),
//! the ego (blue), each with a lighter front part showing the heading, and a text bar
//! on top with the step, time, ego speed, active option and, on the last frame, the
//! outcome. Vehicle bodies are placed by [`body_corners`].
//!
//! When the trace's ego does not perceive perfectly (its scenario's `perception`
//! block, its steps' perception records), a frame also shows the buildings that
//! block its sight (grey), its sensor's range (a pale yellow circle around the
//! sensor), the true vehicles it does not perceive (faint grey-brown) and, beside
//! the true bodies, the perceived positions that differ from them as outlines
//! (cyan when detected on the step, magenta when coasting from memory). Under
//! perfect perception none of this is drawn and the frames are as before.
//!
//! Files are written atomically: to a temporary file in the target directory, then
//! renamed, so a failure leaves no partial output file.

mod body;
mod font;
mod html;
mod output;
pub mod palette;
mod raster;
mod scene;
mod sight;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub use body::{body_centre, body_corners};
pub use font::{draw_text, text_width};
pub use html::write_html;
pub use output::{encode_png, temporary_path, write_gif, write_png, write_png_frames};
pub use raster::{Frame, Rgb};
pub use scene::{frame_indices, render_frame, Viewport};

#[cfg(doc)]
use crate::trace::Trace;

/// How traces are drawn. Every field has a default; JSON may give any subset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderOptions {
    /// Scale of the frames, pixels per metre. Default 6 (the default 100 m roads
    /// plus margins give a 624-pixel-wide frame).
    pub pixels_per_metre: f64,
    /// Render every k-th step into the GIF and the PNG frames (the last step is
    /// always included). Default 1 (every step).
    pub frame_stride: usize,
    /// Grass shown around the roads' extent on each side, m. Default 2.
    pub margin_m: f64,
    /// Size of one font pixel in frame pixels (text is 7 × this tall). Default 2.
    pub font_scale: u32,
    /// Width of lane and edge markings, m (at least one pixel is drawn). Default 0.2.
    pub marking_width_m: f64,
    /// Length of one dash of a lane divider, m. Default 2.
    pub dash_length_m: f64,
    /// Gap between two dashes of a lane divider, m. Default 2.
    pub dash_gap_m: f64,
    /// Width of the stop line at the intersection side of a stop region, m. Default 0.5.
    pub stop_line_width_m: f64,
    /// A vehicle at or below this speed is drawn as stopped, m/s. Default 0.01.
    pub stopped_speed: f64,
    /// Fraction of the body length at the front drawn lighter to show the heading
    /// (0 to 1). Default 0.3.
    pub front_fraction: f64,
    /// Draw each other vehicle's id on its body. Default true.
    pub label_vehicles: bool,
    /// How long the GIF holds the last frame (the outcome) before looping, s.
    /// Default 2.
    pub final_hold_s: f64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            pixels_per_metre: 6.0,
            frame_stride: 1,
            margin_m: 2.0,
            font_scale: 2,
            marking_width_m: 0.2,
            dash_length_m: 2.0,
            dash_gap_m: 2.0,
            stop_line_width_m: 0.5,
            stopped_speed: 0.01,
            front_fraction: 0.3,
            label_vehicles: true,
            final_hold_s: 2.0,
        }
    }
}

/// Largest frame side in pixels (GIF stores sizes as 16 bits; this also bounds memory).
pub const MAX_FRAME_SIDE: u32 = 8192;

impl RenderOptions {
    /// Checks every field's range; the error names the field.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |name: &'static str, reason: &str| {
            Err(RenderError::InvalidOption {
                name,
                reason: reason.to_string(),
            })
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.pixels_per_metre) {
            return bad("pixels_per_metre", "must be a positive number");
        }
        if self.frame_stride == 0 {
            return bad("frame_stride", "must be at least 1");
        }
        if !(self.margin_m.is_finite() && self.margin_m >= 0.0) {
            return bad("margin_m", "must be a non-negative number");
        }
        if !(1..=16).contains(&self.font_scale) {
            return bad("font_scale", "must be between 1 and 16");
        }
        for (name, v) in [
            ("marking_width_m", self.marking_width_m),
            ("dash_length_m", self.dash_length_m),
            ("dash_gap_m", self.dash_gap_m),
            ("stop_line_width_m", self.stop_line_width_m),
        ] {
            if !positive(v) {
                return bad(name, "must be a positive number");
            }
        }
        if !(self.stopped_speed.is_finite() && self.stopped_speed >= 0.0) {
            return bad("stopped_speed", "must be a non-negative number");
        }
        if !(0.0..=1.0).contains(&self.front_fraction) {
            return bad("front_fraction", "must be between 0 and 1");
        }
        if !(self.final_hold_s.is_finite() && self.final_hold_s >= 0.0) {
            return bad("final_hold_s", "must be a non-negative number");
        }
        Ok(())
    }
}

/// Why a trace could not be rendered or written.
///
/// Each message is complete (it includes the underlying error's text), so the
/// underlying errors are kept as plain fields rather than as `source()`, and a
/// chain-printing caller does not print them twice.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The trace has no step lines, so there is nothing to draw.
    #[error("the trace has no steps: nothing to render")]
    EmptyTrace,
    /// A step index past the end of the trace.
    #[error("step index {index} is out of range: the trace has {len} steps")]
    StepOutOfRange {
        /// The index asked for.
        index: usize,
        /// Number of steps in the trace.
        len: usize,
    },
    /// A rendering option is out of range.
    #[error("render option `{name}` {reason}")]
    InvalidOption {
        /// The field of [`RenderOptions`].
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The trace header's geometry cannot be drawn.
    #[error("trace geometry: {0}")]
    InvalidGeometry(String),
    /// The frame would be larger than [`MAX_FRAME_SIDE`] on a side.
    #[error(
        "a frame would be {width}×{height} pixels, more than {MAX_FRAME_SIDE} on a side: \
         lower pixels_per_metre"
    )]
    FrameTooLarge {
        /// Width the options and geometry ask for.
        width: u64,
        /// Height the options and geometry ask for.
        height: u64,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {error}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
    /// PNG encoding failed.
    #[error("{path}: encoding PNG: {error}")]
    Png {
        /// The output file.
        path: PathBuf,
        /// The encoder's error.
        error: image::ImageError,
    },
    /// GIF encoding failed.
    #[error("{path}: encoding GIF: {error}")]
    Gif {
        /// The output file.
        path: PathBuf,
        /// The encoder's error.
        error: gif::EncodingError,
    },
    /// Serialising the trace into the HTML page failed.
    #[error("{path}: embedding the trace as JSON: {error}")]
    Json {
        /// The output file.
        path: PathBuf,
        /// The serialiser's error.
        error: serde_json::Error,
    },
}
