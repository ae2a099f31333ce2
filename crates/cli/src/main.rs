//! `wisemove`: the command line. It parses arguments, shows progress and writes files;
//! all logic lives in the library crates.
//!
//! Every command returns `anyhow::Result`; `main` is the one place that renders an
//! error (to stderr) and turns it into exit code 2, so bad input never panics and
//! never leaves anything on stdout.
//!
//! Conventions shared by every command:
//! - Output paths are checked before the work starts, and a failed or interrupted
//!   (SIGINT, SIGTERM) command leaves no output file, partial or temporary
//!   ([`output`]).
//! - `--json FILE` writes the command's JSON document to FILE; `--json -` (or a bare
//!   `--json`) prints it on stdout, and the human-readable summary then goes to
//!   stderr ([`output::JsonTarget`]).
//! - Long commands show a progress bar on a terminal, and a plain line every few
//!   seconds when stderr is not one ([`progress`]).
//! - `--help` shows every default.

mod bench;
mod compare;
mod demo;
mod episode;
mod evaluate;
mod failures;
mod hierarchy_episode;
mod output;
mod progress;
mod render;
mod reproduce;
mod spec;
mod train;
mod train_driving;
mod verify;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// WiseMove: safe deep reinforcement learning for autonomous driving.
#[derive(Parser)]
#[command(name = "wisemove", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Measure the speed of a component against its target (single-threaded, release).
    Bench(bench::Args),
    /// Compare planners (high level, MCTS budgets, programmed, random), each without and with the shield, on the same episodes.
    ///
    /// Rows, for every --hierarchy H: "H, high level" (no search) and "H + MCTS K"
    /// for every K of --mcts (the file's MCTS constants, else the defaults); then
    /// "programmed" (configs/programmed.json) and "random high level" (programmed
    /// options). Each row runs without and with the shield (", shield"): the file's
    /// shield block, else the default option shield. Every row runs the same seeds
    /// on each scenario (--scenario FILE replaces the hierarchies' own). Time to
    /// goal: mean steps x dt over the successful episodes. ms per decision: wall
    /// time of each decision (shield check and search or choice), mean and 99th
    /// percentile; not reproducible (machine, load, --jobs), unlike every other
    /// column, which depends only on --seed.
    Compare(compare::Args),
    /// One episode of the shipped learned hierarchy with MCTS: outcome, options, GIF and HTML replay.
    Demo(demo::Args),
    /// Run the world with a programmed or random ego: a trace, or outcome counts.
    Episode(episode::Args),
    /// Evaluate a hierarchy (or one option) over many episodes: outcome percentages.
    Evaluate(evaluate::Args),
    /// Reproduce the paper's Table 2 or Table 3: train, evaluate, print beside the paper.
    Reproduce(reproduce::Args),
    /// Render an episode trace to an animated GIF, an HTML replay page or PNG frames.
    Render(render::Args),
    /// Check an options specification (the options' conditions and constraints in LTL).
    Spec(spec::Args),
    /// Check LTL formulas on a JSON Lines trace (or only parse one with --check).
    Verify(verify::Args),
    /// Train a learner (sanity tasks; an option with DDPG; the high level with DQN).
    Train(train::Args),
}

/// Exit code for any error: bad input, a missing file, a failed run.
const EXIT_ERROR: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    output::install_signal_cleanup();
    let result = match cli.command {
        Command::Bench(args) => bench::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Episode(args) => episode::run(args),
        Command::Evaluate(args) => evaluate::run(args),
        Command::Render(args) => render::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Spec(args) => spec::run(args),
        Command::Verify(args) => verify::run(args),
        Command::Train(args) => train::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", render_error(&err));
            ExitCode::from(EXIT_ERROR)
        }
    }
}

/// The error and its causes, `: `-separated, each cause once: a library error
/// whose message already quotes its source is not followed by that source again.
fn render_error(err: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in err.chain() {
        let part = cause.to_string();
        if text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

#[cfg(test)]
mod tests {
    use super::render_error;

    #[test]
    fn causes_already_quoted_are_not_repeated() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        #[derive(Debug, thiserror::Error)]
        #[error("reading x.json: {0}")]
        struct Quoting(#[source] std::io::Error);
        let err = anyhow::Error::new(Quoting(io)).context("loading the hierarchy");
        assert_eq!(
            render_error(&err),
            "loading the hierarchy: reading x.json: no such file"
        );
        let plain = anyhow::anyhow!("inner").context("outer");
        assert_eq!(render_error(&plain), "outer: inner");
    }
}
