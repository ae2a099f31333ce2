//! `wisemove bench TARGET`: speed of one component, printed next to its target
//! (DESIGN §7). Each target lives in its own module; all run on one thread.

mod clock;
mod ddpg;
mod dqn;
mod mcts;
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
    /// MCTS milliseconds per decision (100 iterations, six other vehicles).
    Mcts,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.target {
        Target::World => world::run(args.json),
        Target::Verifier => verifier::run(args.json),
        Target::Ddpg => ddpg::run(args.json),
        Target::Dqn => dqn::run(args.json),
        Target::Mcts => mcts::run(args.json),
    }
}
