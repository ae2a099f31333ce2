//! Timing of the learner benchmarks: wall clock and the benchmark thread's CPU time
//! from the first timed environment step to the end of the run. On a machine shared
//! with other jobs the wall clock counts the time the thread waited for a core; the
//! CPU time does not, so the CPU-time rate is the one compared with the target ("on
//! one core") and both are printed.

use std::time::{Duration, Instant};

use wisemove_rl::Progress;

/// CPU time consumed by the calling thread, where Linux tells it
/// (`/proc/thread-self/schedstat`, nanoseconds).
pub(super) fn thread_cpu_time() -> Option<Duration> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let nanos: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(nanos))
}

/// A [`Progress`] that starts both clocks at environment step `start_at`.
pub(super) struct StepClock {
    start_at: usize,
    start: Option<(Instant, Option<Duration>)>,
}

/// Rates of a timed run.
pub(super) struct Rates {
    /// Steps per CPU second of the thread (wall clock where CPU time is unknown).
    pub(super) cpu: f64,
    /// Steps per wall-clock second.
    pub(super) wall: f64,
    /// Share of a core the thread had while timed.
    pub(super) core_share: f64,
}

impl StepClock {
    /// Clocks that start at step `start_at`.
    pub(super) fn new(start_at: usize) -> Self {
        Self {
            start_at,
            start: None,
        }
    }

    /// The rates of the `steps` environment steps since the start.
    pub(super) fn rates(&self, steps: usize) -> anyhow::Result<Rates> {
        let (t0, c0) = self
            .start
            .ok_or_else(|| anyhow::anyhow!("the timed phase never started"))?;
        let wall = t0.elapsed().as_secs_f64();
        let cpu = match (c0, thread_cpu_time()) {
            (Some(a), Some(b)) if b > a => Some((b - a).as_secs_f64()),
            _ => None,
        };
        let n = steps as f64;
        Ok(Rates {
            cpu: n / cpu.unwrap_or(wall),
            wall: n / wall,
            core_share: cpu.map_or(1.0, |c| c / wall),
        })
    }
}

impl Progress for StepClock {
    fn on_step(&mut self, step: usize, _total: usize) {
        if step == self.start_at {
            self.start = Some((Instant::now(), thread_cpu_time()));
        }
    }
}
