//! `wisemove render`: turn an episode trace (JSON Lines) into an animated GIF, a
//! self-contained HTML replay page and/or PNG frames.

use std::fs::File;
use std::io::BufReader;
use std::path::PathBuf;

use anyhow::{bail, Context};
use wisemove_worlds::render::{self, RenderOptions};
use wisemove_worlds::trace::Trace;

use crate::output::Outputs;

/// Arguments of `wisemove render`.
#[derive(clap::Args)]
pub struct Args {
    /// The trace to render (JSON Lines, as written by `wisemove episode --trace`).
    #[arg(long, value_name = "FILE.jsonl")]
    trace: PathBuf,
    /// Write an animated GIF here.
    #[arg(long, value_name = "OUT.gif")]
    gif: Option<PathBuf>,
    /// Write a self-contained HTML replay page here.
    #[arg(long, value_name = "OUT.html")]
    html: Option<PathBuf>,
    /// Write one PNG per drawn step into this directory (created if missing).
    #[arg(long, value_name = "DIR")]
    png_dir: Option<PathBuf>,
    /// Scale of GIF and PNG frames, pixels per metre (a positive number; the frame
    /// may be at most 8192 pixels on a side) [default: 6].
    #[arg(long, value_name = "PX", allow_negative_numbers = true)]
    pixels_per_metre: Option<f64>,
    /// Draw every k-th step into the GIF and PNG frames (the last step always; k at
    /// least 1) [default: 1].
    #[arg(long, value_name = "K")]
    stride: Option<usize>,
}

/// The render options of the command line; errors name the flag.
fn options(args: &Args) -> anyhow::Result<RenderOptions> {
    let defaults = RenderOptions::default();
    if let Some(p) = args.pixels_per_metre {
        if !(p.is_finite() && p > 0.0) {
            bail!("--pixels-per-metre {p}: must be a positive number of pixels per metre");
        }
    }
    if args.stride == Some(0) {
        bail!("--stride 0: must be at least 1 (1 draws every step)");
    }
    let opts = RenderOptions {
        pixels_per_metre: args.pixels_per_metre.unwrap_or(defaults.pixels_per_metre),
        frame_stride: args.stride.unwrap_or(defaults.frame_stride),
        ..defaults
    };
    opts.validate()?;
    Ok(opts)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.gif.is_none() && args.html.is_none() && args.png_dir.is_none() {
        bail!("nothing to write: give at least one of --gif, --html, --png-dir");
    }
    let opts = options(&args)?;
    let file =
        File::open(&args.trace).with_context(|| format!("opening {}", args.trace.display()))?;
    let trace = Trace::read_jsonl(BufReader::new(file))
        .with_context(|| format!("reading {}", args.trace.display()))?;
    // A frame too large for these options is known from the header alone.
    render::render_frame(&trace, 0, &opts).map_err(|e| match e {
        render::RenderError::FrameTooLarge { .. } => {
            anyhow::anyhow!("--pixels-per-metre {}: {e}", opts.pixels_per_metre)
        }
        e => e.into(),
    })?;
    let mut outs = Outputs::new();
    let gif = args
        .gif
        .as_deref()
        .map(|p| outs.file(p, "--gif"))
        .transpose()?;
    let html = args
        .html
        .as_deref()
        .map(|p| outs.file(p, "--html"))
        .transpose()?;
    let png = args
        .png_dir
        .as_deref()
        .map(|p| outs.dir(p, "--png-dir"))
        .transpose()?;
    if let Some(stage) = &gif {
        render::write_gif(&trace, stage, &opts)?;
    }
    if let Some(stage) = &html {
        render::write_html(&trace, stage)?;
    }
    let frames = match &png {
        Some(stage) => render::write_png_frames(&trace, stage, &opts)?.len(),
        None => 0,
    };
    outs.commit()?;
    if let Some(path) = &args.gif {
        eprintln!("wrote {}", path.display());
    }
    if let Some(path) = &args.html {
        eprintln!("wrote {}", path.display());
    }
    if let Some(dir) = &args.png_dir {
        eprintln!("wrote {frames} PNG frames to {}", dir.display());
    }
    Ok(())
}
