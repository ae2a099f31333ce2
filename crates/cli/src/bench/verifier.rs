//! `wisemove bench verifier`: monitor steps per second of the compiled paper rule
//! on a long random trace, and the time to parse and compile it (targets in
//! docs/architecture.md, Targets).

use std::hint::black_box;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use wisemove_verifier::{ApRegistry, Monitor, Valuation, Verdict};

/// The paper's example traffic rule.
const RULE: &str = "G(in_stop_region => (in_stop_region U has_stopped_in_stop_region))";
/// The benchmark's AP registry: 19 of the world's 24 AP names, in the world's
/// order of when the benchmark was written (the world has since added
/// `in_right_lane` and four later APs, and swapped `target_lane` and
/// `lane_change_done`). The rule's three APs sit at the world's bits 0 to 2; the
/// others only widen the random valuations the monitor reads.
const APS: [&str; 19] = [
    "in_stop_region",
    "has_entered_stop_region",
    "has_stopped_in_stop_region",
    "close_to_stop_region",
    "stopped_now",
    "in_intersection",
    "has_entered_intersection",
    "highest_priority",
    "intersection_is_clear",
    "veh_ahead",
    "veh_ahead_stopped_now",
    "veh_ahead_too_close",
    "on_route",
    "over_speed_limit",
    "parallel_to_lane",
    "in_left_lane",
    "lane_change_done",
    "target_lane",
    "goal_reached",
];
/// Seed of the random trace.
const SEED: u64 = 7;
/// Distinct random states, replayed cyclically (fits in the L2 cache).
const TRACE_LEN: usize = 1 << 16;
/// Monitor steps measured.
const STEPS: usize = 1 << 29;
/// Parse + compile repetitions averaged.
const COMPILES: usize = 2000;
/// Targets.
const TARGET_STEPS_PER_SEC: f64 = 400e6;
const TARGET_COMPILE_MS: f64 = 1.0;
/// Below this share of wall time on a CPU, the report notes that the machine was busy.
const CPU_SHARE_WARN: f64 = 0.9;

#[derive(Serialize)]
struct Report {
    steps_per_sec: f64,
    compile_ms: f64,
}

pub fn run(json: bool) -> anyhow::Result<()> {
    let reg = ApRegistry::new(APS)?;
    let start = Instant::now();
    for _ in 0..COMPILES {
        black_box(Monitor::compile(black_box(RULE), &reg)?);
    }
    let compile_ms = start.elapsed().as_secs_f64() * 1e3 / COMPILES as f64;

    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mask = (1u64 << APS.len()) - 1;
    let trace: Vec<Valuation> = (0..TRACE_LEN)
        .map(|_| Valuation(rng.random::<u64>() & mask))
        .collect();
    let mut monitor = Monitor::compile(RULE, &reg)?;
    let mut undecided = 0u64;
    let cpu_before = thread_cpu_ns();
    let start = Instant::now();
    for chunk in 0..STEPS / TRACE_LEN {
        // Restart the trace now and then so the monitor keeps visiting every state.
        if chunk % 2 == 0 {
            monitor.reset();
        }
        // Opaque once per pass, so the steps cannot be precomputed.
        undecided += steps(&mut monitor, black_box(&trace[..]));
    }
    let secs = start.elapsed().as_secs_f64();
    let cpu_share = match (cpu_before, thread_cpu_ns()) {
        (Some(a), Some(b)) => Some((b - a) as f64 * 1e-9 / secs),
        _ => None,
    };
    black_box(undecided);
    let steps_per_sec = STEPS as f64 / secs;

    if json {
        println!(
            "{}",
            serde_json::to_string(&Report {
                steps_per_sec,
                compile_ms
            })?
        );
    } else {
        println!(
            "verifier: compiled monitor of {RULE} ({} states), {} APs registered",
            monitor.state_count(),
            APS.len()
        );
        println!(
            "  monitor steps/s: {:>10.1} M   target >= {:.0} M   ({:.2}x target)",
            steps_per_sec / 1e6,
            TARGET_STEPS_PER_SEC / 1e6,
            steps_per_sec / TARGET_STEPS_PER_SEC
        );
        if let Some(share) = cpu_share.filter(|s| *s < CPU_SHARE_WARN) {
            println!(
                "  note: this thread ran on a CPU {:.0}% of the time (a busy machine); \
                 per CPU-second that is {:.1} M steps/s",
                share * 100.0,
                steps_per_sec / share / 1e6
            );
        }
        println!(
            "  parse+compile:   {compile_ms:>10.4} ms  target <  {TARGET_COMPILE_MS} ms  ({:.1}x under target)",
            TARGET_COMPILE_MS / compile_ms
        );
    }
    Ok(())
}

/// Steps `monitor` through `trace`, counting undecided verdicts; the loop a user
/// writes over a `&mut Monitor`.
#[inline(never)]
fn steps(monitor: &mut Monitor, trace: &[Valuation]) -> u64 {
    let mut undecided = 0;
    for &v in trace {
        undecided += u64::from(monitor.step(v) == Verdict::Undecided);
    }
    undecided
}

/// CPU time of this thread in ns, where Linux tells it (/proc/thread-self/schedstat).
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}
