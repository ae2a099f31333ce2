//! `wisemove bench world [--world NAME] [--scenario FILE]`: full world steps per
//! second on one core (of `simple_intersection`, or of another world printed beside
//! `simple_intersection`'s from the same run, or of a scenario file printed beside
//! its world's default scenario): six other
//! vehicles, APs, traffic-rule monitors, observation. Every episode starts with six
//! other vehicles and is cut after `EPISODE_STEPS` steps (before many have left the
//! road); the programmed ego driver chooses the actions, its time and the resets'
//! are included. The report gives the mean number of other vehicles per step.
//!
//! "On one core": the rate divides by the CPU time of the measuring thread (Linux
//! `/proc/thread-self/schedstat`), so a machine shared with other jobs does not
//! depress the figure; where that file is missing, by wall-clock time. The human
//! report prints both.

use std::hint::black_box;
use std::time::{Duration, Instant};

use wisemove_rl::speed::thread_cpu_time;

use wisemove_worlds::drivers::programmed_ego_action;
use wisemove_worlds::scenario::{Scenario, MAX_OTHERS};
use wisemove_worlds::{World, WorldKind};

/// The project's speed target: world steps per second on one core.
const TARGET: f64 = 1_000_000.0;
/// How long to measure.
const BUDGET: Duration = Duration::from_secs(3);
/// Steps of one episode at most.
const EPISODE_STEPS: u32 = 100;
/// Steps between clock reads.
const CHUNK: u32 = 10_000;

/// What one world's measurement gave.
struct Measured {
    /// Steps per CPU second (wall clock where CPU time is unavailable).
    rate: f64,
    /// Steps per wall-clock second.
    wall_rate: f64,
    /// The share of a core the thread had, 1.
    core_share: f64,
    steps: u64,
    episodes: u64,
    /// Mean other vehicles per step.
    others: f64,
    /// Nanoseconds per `World::clone`.
    clone_ns: f64,
}

/// Steps `scenario`, with six other vehicles at every start, for [`BUDGET`].
fn measure(mut scenario: Scenario) -> anyhow::Result<Measured> {
    scenario.traffic.min_others = MAX_OTHERS;
    scenario.traffic.max_others = MAX_OTHERS;
    let mut world = World::new(scenario)?;
    let mut seed = 0;
    world.reset(seed);
    let (mut steps, mut others, mut episodes) = (0u64, 0u64, 0u64);
    let cpu_start = thread_cpu_time();
    let start = Instant::now();
    while start.elapsed() < BUDGET {
        for _ in 0..CHUNK {
            if world.is_over() || world.step_count() >= EPISODE_STEPS {
                seed += 1;
                episodes += 1;
                world.reset(seed);
            }
            let action = programmed_ego_action(&world);
            black_box(world.step(action)?);
            steps += 1;
            others += world.true_others().len() as u64;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let cpu = match (cpu_start, thread_cpu_time()) {
        (Some(a), Some(b)) if b > a => Some((b - a).as_secs_f64()),
        _ => None,
    };
    let wall_rate = steps as f64 / wall;
    // the cost of one planning copy
    let clones = 100_000u32;
    let t = Instant::now();
    for _ in 0..clones {
        black_box(world.clone());
    }
    Ok(Measured {
        rate: cpu.map_or(wall_rate, |c| steps as f64 / c),
        wall_rate,
        core_share: cpu.map_or(1.0, |c| c / wall),
        steps,
        episodes,
        others: others as f64 / steps as f64,
        clone_ns: t.elapsed().as_secs_f64() * 1e9 / f64::from(clones),
    })
}

/// Measures `kind`'s default scenario beside `simple_intersection`'s, or, with
/// `scenario`, that scenario beside its world's default.
pub fn run(kind: WorldKind, scenario: Option<Scenario>, json: bool) -> anyhow::Result<()> {
    if let Some(s) = scenario {
        let world = s.world;
        let reference = measure(Scenario::for_world(world))?;
        let m = measure(s)?;
        let what = format!("{world}, the given scenario");
        return report(
            world,
            &what,
            m,
            Some(("its default scenario", reference)),
            json,
        );
    }
    let paper = WorldKind::default();
    let reference = (kind != paper)
        .then(|| measure(Scenario::for_world(paper)))
        .transpose()?;
    let m = measure(Scenario::for_world(kind))?;
    let reference = reference.map(|r| (paper.as_str(), r));
    report(kind, kind.as_str(), m, reference, json)
}

/// Prints the measurement `m` of `kind` (called `what`), beside `reference`.
fn report(
    kind: WorldKind,
    what: &str,
    m: Measured,
    reference: Option<(&str, Measured)>,
    json: bool,
) -> anyhow::Result<()> {
    if json {
        let mut out = serde_json::json!({ "steps_per_sec": m.rate, "world": kind.as_str() });
        if let Some((name, r)) = &reference {
            let key = if *name == "simple_intersection" {
                "simple_intersection_steps_per_sec"
            } else {
                "default_scenario_steps_per_sec"
            };
            out[key] = r.rate.into();
        }
        println!("{out}");
    } else {
        println!(
            "world step ({what}): {:.0} steps/s per CPU second (target {TARGET:.0}, ratio {:.2}); wall clock {:.0} steps/s, {:.0}% of a core; {} steps, {} episodes, {:.2} other vehicles per step on average; World::clone {:.0} ns",
            m.rate,
            m.rate / TARGET,
            m.wall_rate,
            100.0 * m.core_share,
            m.steps,
            m.episodes,
            m.others,
            m.clone_ns,
        );
        if let Some((name, r)) = reference {
            println!(
                "beside it, {name} in the same run: {:.0} steps/s per CPU second ({what} at {:.2}× its rate)",
                r.rate,
                m.rate / r.rate
            );
        }
    }
    Ok(())
}
