//! `wisemove render`: turn an episode trace (JSON Lines) into an animated GIF, a
//! self-contained HTML replay page and/or PNG frames.

use std::fs::File;
use std::io::BufReader;
use std::path::PathBuf;

use anyhow::{bail, Context};
use wisemove_worlds::render::{self, RenderOptions};
use wisemove_worlds::trace::Trace;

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
    /// Scale of GIF and PNG frames, pixels per metre [default: 6].
    #[arg(long)]
    pixels_per_metre: Option<f64>,
    /// Draw every k-th step into the GIF and PNG frames (the last step always) [default: 1].
    #[arg(long)]
    stride: Option<usize>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.gif.is_none() && args.html.is_none() && args.png_dir.is_none() {
        bail!("nothing to write: give at least one of --gif, --html, --png-dir");
    }
    let file =
        File::open(&args.trace).with_context(|| format!("opening {}", args.trace.display()))?;
    let trace = Trace::read_jsonl(BufReader::new(file))
        .with_context(|| format!("reading {}", args.trace.display()))?;
    let defaults = RenderOptions::default();
    let opts = RenderOptions {
        pixels_per_metre: args.pixels_per_metre.unwrap_or(defaults.pixels_per_metre),
        frame_stride: args.stride.unwrap_or(defaults.frame_stride),
        ..defaults
    };
    if let Some(path) = &args.gif {
        render::write_gif(&trace, path, &opts)?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(path) = &args.html {
        render::write_html(&trace, path)?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(dir) = &args.png_dir {
        let written = render::write_png_frames(&trace, dir, &opts)?;
        eprintln!("wrote {} PNG frames to {}", written.len(), dir.display());
    }
    Ok(())
}
