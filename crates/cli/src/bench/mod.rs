//! `wisemove bench TARGET`: speed of one component, printed next to its target
//! (docs/architecture.md, Targets), or (`convergence`) how many of ten seeds the learners solve their
//! sanity tasks on. Each target lives in its own module; the speed benchmarks run on
//! one thread.

mod clock;
mod convergence;
mod ddpg;
mod dqn;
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
    /// Seeds solved of ten: DQN on CartPole, DDPG on Pendulum.
    Convergence,
    /// MCTS milliseconds per decision (100 iterations, six other vehicles).
    Mcts,
    /// Shield milliseconds per decision (default shield, six other vehicles).
    Shield,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.target {
        Target::World => world::run(args.json),
        Target::Verifier => verifier::run(args.json),
        Target::Ddpg => ddpg::run(args.json),
        Target::Dqn => dqn::run(args.json),
        Target::Convergence => convergence::run(args.json, args.first_seed, args.jobs),
        Target::Mcts => mcts::run(args.json),
        Target::Shield => shield::run(args.json),
    }
}
