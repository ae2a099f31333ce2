//! Writing frames to files: PNG images and the animated GIF, each written
//! atomically ([`wisemove_host::atomic`]).

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};

use super::palette;
use super::raster::{Frame, Rgb};
use super::scene::{frame_indices, Renderer};
use super::{RenderError, RenderOptions};
use crate::trace::Trace;

pub use wisemove_host::atomic::temporary_path;

/// Creates `path` atomically through [`wisemove_host::atomic::write_with`]: `write` fills a
/// temporary sibling, which is then fsynced and renamed to `path`. On any error the
/// temporary file is removed and `path` is left as it was.
pub(crate) fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), RenderError>,
) -> Result<(), RenderError> {
    let io_err = |error| RenderError::Io {
        path: path.to_path_buf(),
        error,
    };
    wisemove_host::atomic::write_with(path, io_err, write)
}

/// Encodes one frame as an RGB PNG into `out`: the workspace's one PNG encoder
/// (the renderer's frames and the experiments' charts).
pub fn encode_png(frame: &Frame, out: impl Write) -> Result<(), image::ImageError> {
    PngEncoder::new(out).write_image(
        &frame.data,
        frame.width,
        frame.height,
        ExtendedColorType::Rgb8,
    )
}

/// Writes one frame as an RGB PNG file.
pub fn write_png(frame: &Frame, path: &Path) -> Result<(), RenderError> {
    write_atomically(path, |out| {
        encode_png(frame, out).map_err(|error| RenderError::Png {
            path: path.to_path_buf(),
            error,
        })
    })
}

/// Writes every `frame_stride`-th step (and the last) as `dir/step_NNNNN.png`, where
/// NNNNN is the step's 0-based position in the trace; creates `dir` if needed.
/// Returns the files written, in step order.
pub fn write_png_frames(
    trace: &Trace,
    dir: &Path,
    opts: &RenderOptions,
) -> Result<Vec<PathBuf>, RenderError> {
    let renderer = Renderer::new(trace, opts)?;
    fs::create_dir_all(dir).map_err(|error| RenderError::Io {
        path: dir.to_path_buf(),
        error,
    })?;
    let mut written = Vec::new();
    for index in frame_indices(trace.steps.len(), opts.frame_stride) {
        let path = dir.join(format!("step_{index:05}.png"));
        write_png(&renderer.frame(index)?, &path)?;
        written.push(path);
    }
    Ok(written)
}

/// Writes the trace as an endlessly looping animated GIF: every `frame_stride`-th
/// step and the last, each shown for the simulated time until the next drawn step
/// (`dt × stride`, in GIF's 1/100 s units), the last held for `final_hold_s`.
/// Pixels are indexed directly into the fixed [`palette`] (its perception colours
/// included only when the trace shows perception); after the first frame,
/// each frame stores only the rectangle that changed.
pub fn write_gif(trace: &Trace, path: &Path, opts: &RenderOptions) -> Result<(), RenderError> {
    let renderer = Renderer::new(trace, opts)?;
    let gif_err = |error| RenderError::Gif {
        path: path.to_path_buf(),
        error,
    };
    let indices = frame_indices(trace.steps.len(), opts.frame_stride);
    let colours = renderer.colours();
    let centis = |seconds: f64| (seconds * 100.0).round().clamp(1.0, u16::MAX as f64) as u16;
    write_atomically(path, |out| {
        let (w, h) = (renderer.width() as u16, renderer.height() as u16);
        let mut encoder =
            gif::Encoder::new(&mut *out, w, h, &palette::bytes_of(colours)).map_err(gif_err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        let mut previous: Option<Vec<u8>> = None;
        for (k, &index) in indices.iter().enumerate() {
            let pixels = indexed(&renderer.frame(index)?, colours);
            let mut gif_frame = match &previous {
                None => gif::Frame::from_indexed_pixels(w, h, pixels.clone(), None),
                Some(before) => changed_part(before, &pixels, w, h),
            };
            // Each frame paints over the previous one, which stays (see `changed_part`).
            gif_frame.dispose = gif::DisposalMethod::Keep;
            gif_frame.delay = match indices.get(k + 1) {
                Some(&next) => centis((next - index) as f64 * trace.header.dt),
                None => centis(opts.final_hold_s.max(trace.header.dt)),
            };
            encoder.write_frame(&gif_frame).map_err(gif_err)?;
            previous = Some(pixels);
        }
        encoder.into_inner().map_err(gif_err)?;
        Ok(())
    })
}

/// A GIF frame holding only the smallest rectangle in which `after` differs from
/// `before` (both `w × h` palette indices); a single unchanged pixel when nothing
/// changed. Most of a scene is static road, so this keeps GIFs small.
fn changed_part(before: &[u8], after: &[u8], w: u16, h: u16) -> gif::Frame<'static> {
    let width = w as usize;
    let (mut x0, mut x1, mut y0, mut y1) = (width, 0, h as usize, 0);
    for (y, (row_b, row_a)) in before
        .chunks_exact(width)
        .zip(after.chunks_exact(width))
        .enumerate()
    {
        if let Some(first) = row_b.iter().zip(row_a).position(|(b, a)| b != a) {
            let last = width
                - 1
                - row_b
                    .iter()
                    .rev()
                    .zip(row_a.iter().rev())
                    .position(|(b, a)| b != a)
                    .unwrap_or(0);
            x0 = x0.min(first);
            x1 = x1.max(last + 1);
            y0 = y0.min(y);
            y1 = y1.max(y + 1);
        }
    }
    if x0 >= x1 {
        (x0, x1, y0, y1) = (0, 1, 0, 1);
    }
    let mut part = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        part.extend_from_slice(&after[y * width + x0..y * width + x1]);
    }
    let mut frame = gif::Frame::from_indexed_pixels((x1 - x0) as u16, (y1 - y0) as u16, part, None);
    frame.left = x0 as u16;
    frame.top = y0 as u16;
    frame
}

/// The index in `colours` of every pixel; consecutive equal colours skip the lookup.
fn indexed(frame: &Frame, colours: &[Rgb]) -> Vec<u8> {
    let mut out = Vec::with_capacity(frame.data.len() / 3);
    let mut last: Option<([u8; 3], u8)> = None;
    for px in frame.data.chunks_exact(3) {
        let rgb = [px[0], px[1], px[2]];
        let index = match last {
            Some((colour, index)) if colour == rgb => index,
            _ => palette::index_in(colours, rgb),
        };
        last = Some((rgb, index));
        out.push(index);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn a_failed_write_leaves_neither_the_file_nor_a_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.gif");
        let result = write_atomically(&path, |out| {
            out.write_all(b"half a file").unwrap();
            Err(RenderError::EmptyTrace)
        });
        assert!(matches!(result, Err(RenderError::EmptyTrace)));
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_failed_write_keeps_the_previous_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.png");
        fs::write(&path, b"old").unwrap();
        let _ = write_atomically(&path, |_| Err(RenderError::EmptyTrace));
        assert_eq!(fs::read(&path).unwrap(), b"old");
        write_atomically(&path, |out| {
            out.write_all(b"new").map_err(|error| RenderError::Io {
                path: path.clone(),
                error,
            })
        })
        .unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
