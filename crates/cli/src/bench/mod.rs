//! `wisemove bench TARGET`: speed of one component, printed next to its target
//! (docs/architecture.md, Targets), or (`convergence`) how many of ten seeds the learners solve their
//! sanity tasks on. Each target lives in its own module; the speed benchmarks run on
//! one thread.

mod convergence;
mod ddpg;
mod dqn;
mod driving;
mod mcts;
mod shield;
mod verifier;
mod world;

use clap::ValueEnum;

/// Arguments of `wisemove bench`.
#[derive(clap::Args)]
pub struct Args {
    /// What to measure.
    #[arg(value_enum)]
    target: Target,
    /// Print one JSON object instead of the human report.
    #[arg(long)]
    json: bool,
    /// `convergence` only: the first of the ten seeds.
    #[arg(long, default_value_t = 0)]
    first_seed: u64,
    /// `convergence` only: training runs in parallel (one thread each).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// `driving` only: the training profile of the option's reward (shaped,
    /// verdict, generic), each measured alone; compare them in one session.
    #[arg(long, default_value = "shaped", value_parser = crate::train_driving::profile_parser())]
    profile: wisemove_options::Profile,
    /// `world` only: the world to measure (simple_intersection or two_way_stop);
    /// another world than simple_intersection is printed beside simple_intersection's
    /// figure from the same run.
    #[arg(long, default_value = "simple_intersection")]
    world: wisemove_worlds::WorldKind,
    /// `world` only: measure this scenario file (its world; six other vehicles at
    /// every start), printed beside its world's default scenario from the same
    /// run (e.g. configs/stress/occluded.json: the cost of perception).
    #[arg(long, value_name = "FILE.json")]
    scenario: Option<std::path::PathBuf>,
    /// `mcts` and `shield` only: the prediction model the planner simulates
    /// (oracle, believed, believed_seen_only, constant_velocity); the report gives the share of the
    /// decision's CPU time spent building its world copies.
    #[arg(long, default_value = "believed", value_parser = crate::hierarchy_episode::parse_model)]
    model: wisemove_worlds::PredictionModel,
}

/// The components with a speed target.
#[derive(Clone, Copy, ValueEnum)]
enum Target {
    /// Full world steps per second (six other vehicles, APs, rules, observation).
    World,
    /// Compiled LTL monitor: steps/s of the paper rule, parse+compile time.
    Verifier,
    /// DDPG environment steps per second with one update per step.
    Ddpg,
    /// DQN environment steps per second with one update per step.
    Dqn,
    /// One driving option's training step (Stop: environment, monitors, replay,
    /// one DDPG update with its defaults) per second, and the fraction of the
    /// core's FMA peak.
    Driving,
    /// Seeds solved of ten: DQN on CartPole, DDPG on Pendulum.
    Convergence,
    /// MCTS milliseconds per decision (100 iterations, six other vehicles).
    Mcts,
    /// Shield milliseconds per decision (default shield, six other vehicles).
    Shield,
}

/// The all-programmed hierarchy of `configs/programmed.json` and a world of its
/// scenario whose episodes start with six other vehicles: the scene of the
/// planning benchmarks (`bench mcts`, `bench shield`).
fn programmed_in_full_traffic(
) -> anyhow::Result<(wisemove_options::Hierarchy, wisemove_worlds::World)> {
    let config = wisemove_options::HierarchyConfig::programmed();
    let hierarchy = wisemove_options::Hierarchy::build(&config)?;
    let mut scenario = config.scenario.clone();
    scenario.traffic.min_others = wisemove_worlds::scenario::MAX_OTHERS;
    scenario.traffic.max_others = wisemove_worlds::scenario::MAX_OTHERS;
    Ok((hierarchy, wisemove_worlds::World::new(scenario)?))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.target {
        Target::World => {
            let scenario = args
                .scenario
                .as_deref()
                .map(|p| crate::episode::load_scenario(Some(p)))
                .transpose()?;
            world::run(args.world, scenario, args.json)
        }
        Target::Verifier => verifier::run(args.json),
        Target::Ddpg => ddpg::run(args.json),
        Target::Dqn => dqn::run(args.json),
        Target::Driving => driving::run(args.json, args.profile),
        Target::Convergence => convergence::run(args.json, args.first_seed, args.jobs),
        Target::Mcts => mcts::run(args.json, args.model),
        Target::Shield => shield::run(args.json, args.model),
    }
}

/// States kept to time the building of world copies on ([`copy_cost`]).
const COPY_STATES: usize = 64;

/// Keeps every `k`-th decision state, at most [`COPY_STATES`], for [`copy_cost`].
fn keep_state(states: &mut Vec<wisemove_worlds::World>, world: &wisemove_worlds::World, n: u32) {
    if states.len() < COPY_STATES && n % 4 == 0 {
        states.push(world.clone());
    }
}

/// CPU time of one world copy of `model` (a [`wisemove_planning::Predictor`]'s
/// copy: the re-seeded clone, or the world rebuilt from what the ego observes),
/// the mean over `states`, 200 copies each.
fn copy_cost(
    states: &[wisemove_worlds::World],
    model: wisemove_worlds::PredictionModel,
) -> std::time::Duration {
    let mut predictor = wisemove_planning::Predictor::new(model, None);
    let reps = 200u32;
    let (_, spent, _) = wisemove_rl::speed::timed(|| {
        for (i, w) in states.iter().enumerate() {
            for r in 0..reps {
                std::hint::black_box(predictor.copy(w, (i as u64) << 32 | u64::from(r)));
            }
        }
    });
    spent / (reps * states.len().max(1) as u32)
}

/// The `--json` object of a learner's benchmark (`bench ddpg`, `bench dqn`): its
/// steps per CPU and wall-clock second and its rate against this core's FMA peak.
fn learner_json(
    r: &wisemove_rl::speed::Rates,
    t: &wisemove_rl::speed::Throughput,
) -> serde_json::Value {
    serde_json::json!({
        "steps_per_sec": r.cpu,
        "wall_steps_per_sec": r.wall,
        "gflops": t.gflops,
        "peak_gflops": t.peak_gflops,
        "fraction_of_peak": t.fraction_of_peak(),
    })
}

/// `X GFLOP/s, Y % of this core's FMA peak (Z GFLOP/s)`, or that the peak is not
/// measured on this CPU.
fn peak_text(t: &wisemove_rl::speed::Throughput) -> String {
    match (t.peak_gflops, t.fraction_of_peak()) {
        (Some(p), Some(f)) => format!(
            "{:.1} GFLOP/s, {:.1} % of this core's FMA peak ({p:.1} GFLOP/s, measured now)",
            t.gflops,
            100.0 * f
        ),
        _ => format!(
            "{:.1} GFLOP/s; the FMA peak is not measured on this CPU (no AVX2+FMA)",
            t.gflops
        ),
    }
}
