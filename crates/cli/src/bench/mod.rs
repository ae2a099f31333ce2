//! `wisemove bench TARGET`: speed of one component, printed next to its target
//! (DESIGN §7). Each target lives in its own module; all run on one thread.

mod verifier;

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
    /// Compiled LTL monitor: steps/s of the paper rule, parse+compile time.
    Verifier,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let _ = args.json;
    match args.target {
        Target::Verifier => verifier::run(args.json),
    }
}
