//! Progress of long commands on stderr, fed by the libraries' one observer
//! (`wisemove_rl::Progress`, of training, evaluation and comparison): what runs,
//! the steps done of the total, the rate and the time left.
//!
//! On a terminal it is an indicatif bar. When stderr is not a terminal (a log file,
//! CI) it is a plain line when the work starts, every [`PLAIN_EVERY_SECS`] seconds
//! (or every `WISEMOVE_PROGRESS_EVERY` seconds, `0` for every update), and when it
//! ends, so a watched log shows a long run is alive.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use wisemove_rl::{Event, Progress};

/// Seconds between two plain progress lines (stderr not a terminal).
pub const PLAIN_EVERY_SECS: f64 = 5.0;
/// Updates between two redraws of a terminal bar.
const BAR_EVERY: u64 = 200;

/// One piece of work's progress (see the module docs). All methods take `&self`,
/// so worker threads can share it.
pub struct Ticker {
    bar: Option<ProgressBar>,
    label: String,
    unit: &'static str,
    total: AtomicU64,
    done: AtomicU64,
    /// Done when this ticker started (a resumed run), for the rate.
    base: AtomicU64,
    start: Instant,
    /// Milliseconds after `start` of the last plain line.
    last_line_ms: AtomicU64,
    every: Duration,
    message: Mutex<String>,
}

fn plain_every() -> Duration {
    let secs = std::env::var("WISEMOVE_PROGRESS_EVERY")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(PLAIN_EVERY_SECS);
    Duration::from_secs_f64(secs)
}

/// `secs` as `1h02m`, `3m05s` or `42s`.
fn duration(secs: f64) -> String {
    let s = secs.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, s % 3600 / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}

impl Ticker {
    /// Progress of `label` (e.g. `train pendulum seed 0`) over `total` `unit`s
    /// (e.g. `steps`); a bar inside `multi` when given (several at once).
    pub fn new(
        label: String,
        unit: &'static str,
        total: u64,
        multi: Option<&MultiProgress>,
    ) -> Ticker {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(total);
            let template = format!(
                "{{prefix}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{per_sec}} ETA {{eta}} {{msg}}"
            );
            if let Ok(style) = ProgressStyle::with_template(&template) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_prefix(label.clone());
            match multi {
                Some(m) => m.add(bar),
                None => bar,
            }
        });
        let t = Ticker {
            bar,
            label,
            unit,
            total: AtomicU64::new(total),
            done: AtomicU64::new(0),
            base: AtomicU64::new(u64::MAX),
            start: Instant::now(),
            last_line_ms: AtomicU64::new(0),
            every: plain_every(),
            message: Mutex::new(String::new()),
        };
        if t.bar.is_none() {
            eprintln!("{}: {total} {} to do", t.label, t.unit);
        }
        t
    }

    /// `done` of `total` units are done.
    pub fn set(&self, done: u64, total: u64) {
        let _ = self.base.compare_exchange(
            u64::MAX,
            done.saturating_sub(1),
            Ordering::Relaxed,
            Ordering::Relaxed,
        );
        self.done.store(done, Ordering::Relaxed);
        self.total.store(total, Ordering::Relaxed);
        match &self.bar {
            Some(bar) => {
                if done % BAR_EVERY == 0 || done >= total {
                    bar.set_length(total);
                    bar.set_position(done);
                }
            }
            None => self.maybe_line(),
        }
    }

    /// One more unit is done.
    pub fn inc(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
        let _ = self
            .base
            .compare_exchange(u64::MAX, 0, Ordering::Relaxed, Ordering::Relaxed);
        match &self.bar {
            Some(bar) => bar.inc(1),
            None => self.maybe_line(),
        }
    }

    /// What the work reports besides its count (the last episode's return, say).
    pub fn message(&self, msg: String) {
        if let Some(bar) = &self.bar {
            bar.set_message(msg.clone());
        }
        *self.message.lock().unwrap_or_else(|e| e.into_inner()) = msg;
    }

    fn maybe_line(&self) {
        let now = self.start.elapsed();
        let ms = now.as_millis() as u64;
        let last = self.last_line_ms.load(Ordering::Relaxed);
        if ms.saturating_sub(last) < self.every.as_millis() as u64 {
            return;
        }
        if self
            .last_line_ms
            .compare_exchange(last, ms.max(1), Ordering::Relaxed, Ordering::Relaxed)
            .is_ok()
        {
            eprintln!("{}", self.line());
        }
    }

    /// The plain progress line.
    fn line(&self) -> String {
        let done = self.done.load(Ordering::Relaxed);
        let total = self.total.load(Ordering::Relaxed).max(1);
        let base = match self.base.load(Ordering::Relaxed) {
            u64::MAX => 0,
            b => b,
        };
        let secs = self.start.elapsed().as_secs_f64().max(1e-3);
        let rate = done.saturating_sub(base) as f64 / secs;
        let eta = if rate > 0.0 {
            duration(total.saturating_sub(done) as f64 / rate)
        } else {
            "?".into()
        };
        let msg = self
            .message
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone();
        format!(
            "{}: {done}/{total} {} ({:.0}%), {rate:.0} {}/s, ETA {eta}{}{msg}",
            self.label,
            self.unit,
            100.0 * done as f64 / total as f64,
            self.unit,
            if msg.is_empty() { "" } else { ", " }
        )
    }

    /// The work is over; `msg` says how it ended.
    pub fn finish(&self, msg: String) {
        match &self.bar {
            Some(bar) => bar.finish_with_message(msg),
            None => eprintln!(
                "{}: done, {} {} in {}{}{msg}",
                self.label,
                self.done.load(Ordering::Relaxed),
                self.unit,
                duration(self.start.elapsed().as_secs_f64()),
                if msg.is_empty() { "" } else { ", " }
            ),
        }
    }

    /// The work is over and a summary follows: a terminal bar is removed, a plain
    /// log gets its closing line.
    pub fn clear(&self) {
        match &self.bar {
            Some(bar) => bar.finish_and_clear(),
            None => self.finish(String::new()),
        }
    }
}

/// A training run's observer: steps on the ticker, the last episode as its message.
pub struct TrainProgress<'a> {
    /// Where the progress goes.
    pub ticker: &'a Ticker,
}

impl Progress for TrainProgress<'_> {
    fn event(&self, event: Event<'_>) {
        match event {
            Event::Advanced { done, total, .. } => self.ticker.set(done, total),
            Event::Episode(record) => {
                let success = record
                    .success_rate
                    .map(|r| format!(" success {:.0}%", 100.0 * r))
                    .unwrap_or_default();
                // under a cost limit: the episode's cost and the multiplier after it
                let constraint = match (record.cost, record.lambda) {
                    (Some(c), Some(l)) => format!(" cost {c:.2} λ {l:.3}"),
                    _ => String::new(),
                };
                self.ticker.message(format!(
                    "ep {} return {:.1}{success}{constraint}",
                    record.episode, record.ret
                ));
            }
            Event::Planned { .. } | Event::Checkpoint { .. } | Event::Cached { .. } => {}
        }
    }
}

/// An evaluation's or a comparison's observer: one unit more on the ticker per
/// [`Event::Advanced`] (whose counts may come out of order from the worker
/// threads), the piece of work's name as the message when it starts (a
/// comparison's row at its first episode).
pub struct CountProgress<'a> {
    /// Where the progress goes.
    pub ticker: &'a Ticker,
}

impl Progress for CountProgress<'_> {
    fn event(&self, event: Event<'_>) {
        if let Event::Advanced { work, done, .. } = event {
            if done == 1 && !work.is_empty() {
                self.ticker.message(work.to_string());
            }
            self.ticker.inc();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_and_lines_read_well() {
        assert_eq!(duration(42.4), "42s");
        assert_eq!(duration(185.0), "3m05s");
        assert_eq!(duration(3720.0), "1h02m");
        let t = Ticker::new("train x".into(), "steps", 100, None);
        t.set(50, 100);
        t.message("ep 3 return 1.0".into());
        let line = t.line();
        assert!(line.starts_with("train x: 50/100 steps (50%), "), "{line}");
        assert!(
            line.contains("steps/s, ETA ") && line.ends_with(", ep 3 return 1.0"),
            "{line}"
        );
    }
}
