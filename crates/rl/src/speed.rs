//! Measuring the learners' speed against the machine's limit: the CPU time of the
//! benchmark thread, a clock that starts at a given environment step, this core's
//! fused multiply-add peak measured by a register-resident probe, and the achieved
//! rate of the dense kernel on the shapes of a DDPG update, next to the peak.
//!
//! The peak probe runs twelve independent 8-lane FMA chains (`_mm256_fmadd_ps`),
//! all in registers, so it is bounded by the FMA units alone: 2 × 8 × 2 = 32
//! FLOP per cycle on a core with two 256-bit FMA units. It is the 256-bit peak,
//! which is also the kernel's vector width (see `nn::kernel`); where 512-bit FMAs
//! are not split into halves the AVX-512 peak would be twice, and is not measured.
//! On other CPUs the peak is reported as not measured (`None`).

use std::sync::OnceLock;
use std::time::{Duration, Instant};

use crate::nn::kernel::{self, Init, Layout};
use crate::progress::{Event, Progress, Unit};

/// CPU time consumed by the calling thread, where Linux tells it
/// (`/proc/thread-self/schedstat`, nanoseconds).
pub fn thread_cpu_time() -> Option<Duration> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let nanos: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(nanos))
}

/// Runs `f`; returns its result, the CPU time the calling thread spent in it
/// ([`thread_cpu_time`]; the wall time where that is unknown) and the wall time.
pub fn timed<T>(f: impl FnOnce() -> T) -> (T, Duration, Duration) {
    let (c0, t0) = (thread_cpu_time(), std::time::Instant::now());
    let out = f();
    let (c1, wall) = (thread_cpu_time(), t0.elapsed());
    let cpu = match (c0, c1) {
        (Some(a), Some(b)) if b >= a => b - a,
        _ => wall,
    };
    (out, cpu, wall)
}

/// A [`Progress`] that starts a wall clock and the CPU clock of the thread that
/// reports environment step `start_at` (a training run's) at that step.
#[derive(Debug, Clone)]
pub struct StepClock {
    start_at: usize,
    start: OnceLock<(Instant, Option<Duration>)>,
}

/// Rates of a timed run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rates {
    /// Steps per CPU second of the thread (wall clock where CPU time is unknown).
    pub cpu: f64,
    /// Steps per wall-clock second.
    pub wall: f64,
    /// Share of a core the thread had while timed.
    pub core_share: f64,
}

/// The clocks have not started: the run ended before the first timed step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the timed phase never started")]
pub struct NotStarted;

impl StepClock {
    /// Clocks that start at step `start_at`.
    pub fn new(start_at: usize) -> Self {
        Self {
            start_at,
            start: OnceLock::new(),
        }
    }

    /// The rates of the `steps` environment steps since the start.
    pub fn rates(&self, steps: usize) -> Result<Rates, NotStarted> {
        let (t0, c0) = *self.start.get().ok_or(NotStarted)?;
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
    fn event(&self, event: Event<'_>) {
        if let Event::Advanced {
            unit: Unit::Steps,
            done,
            ..
        } = event
        {
            if done == self.start_at as u64 {
                // a run reports every step once
                let _ = self.start.set((Instant::now(), thread_cpu_time()));
            }
        }
    }
}

/// The thread's CPU time since a start (the wall clock where Linux does not tell
/// it), so that the time other jobs hold the core is not counted.
struct CpuTimer(Instant, Option<Duration>);

impl CpuTimer {
    fn start() -> Self {
        Self(Instant::now(), thread_cpu_time())
    }

    fn seconds(&self) -> f64 {
        match (self.1, thread_cpu_time()) {
            (Some(a), Some(b)) if b > a => (b - a).as_secs_f64(),
            _ => self.0.elapsed().as_secs_f64(),
        }
    }
}

/// Independent chains of the peak probe (more than latency × units = 4 × 2).
const PROBE_CHAINS: usize = 12;
/// Iterations of one probe run (12 × 8 × 2 FLOP each: ~4 ms at 100 GFLOP/s).
const PROBE_ITERS: u64 = 2_000_000;
/// Probe runs of [`fma_peak_gflops`]; their median counts.
const PROBE_RUNS: usize = 15;

/// This core's single-precision FMA peak \[GFLOP/s\], the median of a few runs
/// of the register-resident probe (per CPU second of the thread, as the
/// benchmarks' rates; the median, not the fastest, because on a shared machine
/// the CPU clock of a short run is off both ways); `None` where it is not measured (a CPU without
/// AVX2 and FMA).
pub fn fma_peak_gflops() -> Option<f64> {
    let mut runs = (0..PROBE_RUNS)
        .map(|_| probe_run_gflops())
        .collect::<Option<Vec<f64>>>()?;
    Some(median(&mut runs))
}

/// The rate of one run of the probe \[GFLOP/s\], `None` where it does not run.
fn probe_run_gflops() -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            let flops = (PROBE_ITERS * PROBE_CHAINS as u64 * 8 * 2) as f64;
            let t = CpuTimer::start();
            // SAFETY: the CPU has AVX2 and FMA.
            let sink = unsafe { probe::fma_chains(std::hint::black_box(PROBE_ITERS)) };
            std::hint::black_box(sink);
            return Some(flops / t.seconds() / 1e9);
        }
    }
    None
}

#[cfg(target_arch = "x86_64")]
mod probe {
    use std::arch::x86_64::*;

    use super::PROBE_CHAINS;

    /// `iters` rounds of [`PROBE_CHAINS`] independent `x ← x·m + a` FMAs on 8 lanes
    /// (`x` converges to `a / (1 - m)`: no overflow, no subnormals); returns a sum
    /// so that nothing is optimised away.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn fma_chains(iters: u64) -> f32 {
        let m = _mm256_set1_ps(std::hint::black_box(0.999_9));
        let a = _mm256_set1_ps(std::hint::black_box(1e-4));
        let mut x: [__m256; PROBE_CHAINS] =
            std::array::from_fn(|i| _mm256_set1_ps(i as f32 * 0.01));
        for _ in 0..iters {
            for v in x.iter_mut() {
                *v = _mm256_fmadd_ps(*v, m, a);
            }
        }
        let mut lanes = [0f32; 8];
        let s = x
            .iter()
            .fold(_mm256_setzero_ps(), |s, v| _mm256_add_ps(s, *v));
        _mm256_storeu_ps(lanes.as_mut_ptr(), s);
        lanes.iter().sum()
    }
}

/// The products of one DDPG update's 64×64 networks on batches of 64 over an
/// 82-entry observation and a 2-entry action (the driving options' update), as
/// `(m, k, n, layout, bias)`: the forward products of the first and second layers
/// and the backward products of the weight and input gradients.
const UPDATE_SHAPES: [(usize, usize, usize, Layout, bool); 6] = [
    (64, 82, 64, Layout::RowMajor, true),
    (64, 84, 64, Layout::RowMajor, true),
    (64, 64, 64, Layout::RowMajor, true),
    (84, 64, 64, Layout::Transposed, false),
    (64, 64, 64, Layout::Transposed, false),
    (64, 64, 64, Layout::RowMajor, false),
];

/// Rounds of [`UPDATE_SHAPES`] per timed run of [`kernel_vs_peak`] (~3 MFLOP each).
const KERNEL_ROUNDS: usize = 100;
/// Pairs of a probe run and a kernel run in [`kernel_vs_peak`].
const KERNEL_PAIRS: usize = 21;

/// The dense kernel on the update's products next to the peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KernelFigures {
    /// The kernel's rate \[GFLOP/s\], the median of the kernel runs.
    pub gflops: f64,
    /// The median over pairs of runs of the kernel's rate divided by the peak
    /// probe's, measured right before it; `None` where the probe does not run.
    pub fraction_of_peak: Option<f64>,
}

/// The dense kernel's achieved rate on the big products of a driving option's
/// DDPG update (64×64 hidden, batch 64, 84 inputs; operands in L1 as in the
/// update), measured in pairs with the peak probe: each kernel run right after a
/// probe run, so that both see the same clock frequency and the same competition
/// for the core, and the medians of 21 pairs reported.
pub fn kernel_vs_peak() -> KernelFigures {
    let data = |len: usize, seed: usize| -> Vec<f32> {
        (0..len)
            .map(|i| ((i * 7 + seed * 13) % 17) as f32 / 17.0 - 0.5)
            .collect()
    };
    let mut ops: Vec<_> = UPDATE_SHAPES
        .iter()
        .enumerate()
        .map(|(s, &(m, k, n, layout, bias))| {
            (
                (m, k, n),
                layout,
                data(m * k, s),
                data(k * n, s + 1),
                bias.then(|| data(n, s + 2)),
                vec![0f32; m * n],
            )
        })
        .collect();
    let flops: usize = UPDATE_SHAPES
        .iter()
        .map(|&(m, k, n, ..)| 2 * m * k * n)
        .sum();
    let mut rates = Vec::with_capacity(KERNEL_PAIRS);
    let mut fractions = Vec::with_capacity(KERNEL_PAIRS);
    for _ in 0..KERNEL_PAIRS {
        let peak = probe_run_gflops();
        let t = CpuTimer::start();
        for _ in 0..KERNEL_ROUNDS {
            for (shape, layout, a, b, bias, c) in ops.iter_mut() {
                let init = bias.as_deref().map_or(Init::Zero, Init::Row);
                kernel::matmul(c, a, *layout, b, *shape, init);
                std::hint::black_box(&c);
            }
        }
        let rate = (flops * KERNEL_ROUNDS) as f64 / t.seconds() / 1e9;
        rates.push(rate);
        if let Some(p) = peak {
            fractions.push(rate / p);
        }
    }
    KernelFigures {
        gflops: median(&mut rates),
        fraction_of_peak: (!fractions.is_empty()).then(|| median(&mut fractions)),
    }
}

/// The median (the upper one of an even count) of a non-empty slice.
fn median(xs: &mut [f64]) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

/// A learner's speed next to the machine's limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Throughput {
    /// Environment steps per CPU second.
    pub steps_per_sec: f64,
    /// Floating-point operations of the update's products per second
    /// (`steps_per_sec` × the products' FLOP per step).
    pub gflops: f64,
    /// This core's FMA peak of [`fma_peak_gflops`], `None` where not measured.
    pub peak_gflops: Option<f64>,
}

impl Throughput {
    /// The rate `steps_per_sec` of a learner whose steps each do `flops_per_step`
    /// floating-point operations, with the peak measured now.
    pub fn measure_peak(steps_per_sec: f64, flops_per_step: f64) -> Self {
        Self {
            steps_per_sec,
            gflops: steps_per_sec * flops_per_step / 1e9,
            peak_gflops: fma_peak_gflops(),
        }
    }

    /// `gflops / peak_gflops`, where the peak is measured.
    pub fn fraction_of_peak(&self) -> Option<f64> {
        self.peak_gflops.map(|p| self.gflops / p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flops_count_every_product_of_an_update() {
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0);
        let ddpg = crate::Ddpg::new(
            crate::DdpgConfig::default(),
            82,
            2,
            (vec![-1.0; 2], vec![1.0; 2]),
            &mut rng,
        )
        .unwrap();
        // by hand: layers 82·64 + 64·64 + 64·2 (actor), 84·64 + 64·64 + 64 (critic)
        let b = 64.0;
        let actor = 82.0 * 64.0 + 64.0 * 64.0 + 64.0 * 2.0;
        let critic = 84.0 * 64.0 + 64.0 * 64.0 + 64.0;
        let fwd = |w: f64| 2.0 * b * w;
        // critic backward with weight gradients: dW of all layers, dX of layers 1, 2
        let critic_bwd = fwd(critic) + fwd(64.0 * 64.0 + 64.0);
        // critic backward for the actor: dX of layers 1, 2 and the 2 action columns
        let critic_dpi = fwd(64.0 * 64.0 + 64.0 + 2.0 * 64.0);
        let actor_bwd = fwd(actor) + fwd(64.0 * 64.0 + 64.0 * 2.0);
        let want = fwd(actor) + fwd(critic) // targets
            + fwd(critic) + critic_bwd // critic step
            + fwd(actor) + fwd(critic) + critic_dpi + actor_bwd; // actor step
        assert_eq!(ddpg.update_flops(), want);
        let t = Throughput {
            steps_per_sec: 1000.0,
            gflops: 50.0,
            peak_gflops: Some(100.0),
        };
        assert_eq!(t.fraction_of_peak(), Some(0.5));
    }

    #[test]
    fn the_probe_measures_a_positive_peak_where_it_runs() {
        if let Some(p) = fma_peak_gflops() {
            assert!(p.is_finite() && p > 0.0, "{p}");
        }
    }
}
