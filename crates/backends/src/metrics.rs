//! Metrics of a training run: one record per finished episode, written as CSV and
//! JSON, and a PNG training curve drawn by a tiny line plotter (no fonts needed: the
//! axes are lines, the legend is in the file docs below).
//!
//! The curve (`curve.png`): x = environment step from 0 to the last step, y = episode
//! return from the minimum to the maximum seen; grey dots are single episodes, the
//! blue line is the mean of the last [`ROLLING_WINDOW`] episodes. A dashed horizontal
//! line marks return 0 when it is in range.

use std::path::Path;

use image::{Rgb, RgbImage};
use serde::{Deserialize, Serialize};

use crate::checkpoint::{atomic_write, CheckpointError};

/// Episodes in the rolling success rate and the curve's rolling mean.
pub const ROLLING_WINDOW: usize = 100;

/// One finished episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Environment steps done when the episode ended.
    pub step: usize,
    /// Episode number, from 0.
    pub episode: usize,
    /// Sum of rewards.
    #[serde(rename = "return")]
    pub ret: f32,
    /// Steps in the episode.
    pub length: usize,
    /// Whether it succeeded, where the task defines success.
    pub success: Option<bool>,
    /// Success rate over the last [`ROLLING_WINDOW`] episodes that define success.
    pub success_rate: Option<f32>,
    /// Mean value loss (DDPG critic / DQN TD loss) of the updates in the episode.
    pub value_loss: Option<f32>,
    /// Mean policy loss (DDPG actor) of the updates in the episode.
    pub policy_loss: Option<f32>,
}

/// The metric history of a run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Finished episodes in order.
    pub episodes: Vec<EpisodeRecord>,
}

fn opt<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

impl Metrics {
    /// Rolling success rate if a record with `success` were appended.
    pub fn success_rate_with(&self, success: Option<bool>) -> Option<f32> {
        let recent: Vec<bool> = self
            .episodes
            .iter()
            .rev()
            .filter_map(|e| e.success)
            .take(ROLLING_WINDOW - usize::from(success.is_some()))
            .chain(success)
            .collect();
        (!recent.is_empty())
            .then(|| recent.iter().filter(|s| **s).count() as f32 / recent.len() as f32)
    }

    /// CSV with a header: step,episode,return,length,success,success_rate,value_loss,policy_loss.
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "step,episode,return,length,success,success_rate,value_loss,policy_loss\n",
        );
        for e in &self.episodes {
            s += &format!(
                "{},{},{},{},{},{},{},{}\n",
                e.step,
                e.episode,
                e.ret,
                e.length,
                opt(e.success),
                opt(e.success_rate),
                opt(e.value_loss),
                opt(e.policy_loss)
            );
        }
        s
    }

    /// The training curve as PNG bytes, `width × height` pixels.
    pub fn curve_png(&self, width: u32, height: u32) -> Result<Vec<u8>, image::ImageError> {
        let (w, h) = (width.max(64), height.max(64));
        let mut img = RgbImage::from_pixel(w, h, Rgb([255, 255, 255]));
        let margin = 20i64;
        let (x0, y0, x1, y1) = (margin, margin, w as i64 - margin, h as i64 - margin);
        let black = Rgb([0, 0, 0]);
        line(&mut img, x0, y1, x1, y1, black);
        line(&mut img, x0, y0, x0, y1, black);
        if !self.episodes.is_empty() {
            let max_step = self.episodes.last().map(|e| e.step).unwrap_or(1).max(1) as f32;
            let (mut lo, mut hi) = self
                .episodes
                .iter()
                .fold((f32::MAX, f32::MIN), |(l, u), e| {
                    (l.min(e.ret), u.max(e.ret))
                });
            if hi - lo < 1e-6 {
                lo -= 1.0;
                hi += 1.0;
            }
            let px = |step: usize| x0 + ((step as f32 / max_step) * (x1 - x0) as f32) as i64;
            let py = |r: f32| y1 - (((r - lo) / (hi - lo)) * (y1 - y0) as f32) as i64;
            if lo < 0.0 && hi > 0.0 {
                let y = py(0.0);
                let mut x = x0;
                while x < x1 {
                    line(&mut img, x, y, (x + 4).min(x1), y, Rgb([160, 160, 160]));
                    x += 8;
                }
            }
            let mut prev: Option<(i64, i64)> = None;
            let mut sum = 0.0f32;
            for (i, e) in self.episodes.iter().enumerate() {
                put(&mut img, px(e.step), py(e.ret), Rgb([170, 170, 170]));
                sum += e.ret;
                if i >= ROLLING_WINDOW {
                    sum -= self.episodes[i - ROLLING_WINDOW].ret;
                }
                let mean = sum / (i + 1).min(ROLLING_WINDOW) as f32;
                let p = (px(e.step), py(mean));
                if let Some(q) = prev {
                    line(&mut img, q.0, q.1, p.0, p.1, Rgb([20, 60, 200]));
                }
                prev = Some(p);
            }
        }
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png)?;
        Ok(out.into_inner())
    }

    /// Write `metrics.csv`, `metrics.json` and `curve.png` into `dir` (atomically each).
    pub fn write_all(&self, dir: &Path) -> Result<(), CheckpointError> {
        std::fs::create_dir_all(dir).map_err(|source| CheckpointError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        atomic_write(&dir.join("metrics.csv"), self.to_csv().as_bytes())?;
        let json = serde_json::to_vec_pretty(self).expect("metrics serialise");
        atomic_write(&dir.join("metrics.json"), &json)?;
        let png = self.curve_png(800, 480).map_err(|e| CheckpointError::Io {
            path: dir.join("curve.png"),
            source: std::io::Error::other(e.to_string()),
        })?;
        atomic_write(&dir.join("curve.png"), &png)
    }
}

fn put(img: &mut RgbImage, x: i64, y: i64, c: Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, c);
    }
}

/// Bresenham's line.
fn line(img: &mut RgbImage, mut x0: i64, mut y0: i64, x1: i64, y1: i64, c: Rgb<u8>) {
    let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
    let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
    let mut err = dx + dy;
    loop {
        put(img, x0, y0, c);
        if x0 == x1 && y0 == y1 {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x0 += sx;
        }
        if e2 <= dx {
            err += dx;
            y0 += sy;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(i: usize, success: Option<bool>) -> EpisodeRecord {
        EpisodeRecord {
            step: 10 * (i + 1),
            episode: i,
            ret: i as f32 - 3.0,
            length: 10,
            success,
            success_rate: None,
            value_loss: Some(0.5),
            policy_loss: None,
        }
    }

    #[test]
    fn csv_json_png_and_success_rate() {
        let mut m = Metrics::default();
        assert_eq!(m.success_rate_with(None), None);
        for i in 0..6 {
            let s = Some(i % 3 == 0);
            let mut r = record(i, s);
            r.success_rate = m.success_rate_with(s);
            m.episodes.push(r);
        }
        assert_eq!(m.episodes[5].success_rate, Some(2.0 / 6.0));
        let csv = m.to_csv();
        assert_eq!(csv.lines().count(), 7);
        assert!(csv
            .lines()
            .nth(1)
            .unwrap()
            .starts_with("10,0,-3,10,true,1,0.5,"));
        let tmp = tempfile::tempdir().unwrap();
        m.write_all(tmp.path()).unwrap();
        let back: Metrics =
            serde_json::from_slice(&std::fs::read(tmp.path().join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(back, m);
        let png = std::fs::read(tmp.path().join("curve.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        assert!(
            img.pixels().any(|p| *p == Rgb([20, 60, 200])),
            "the rolling mean is drawn"
        );
    }
}
