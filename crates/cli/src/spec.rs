//! `wisemove spec check FILE`: parse and compile an options specification and print
//! each option's formulas.

use std::path::PathBuf;

use anyhow::{anyhow, Result};
use wisemove_options::{OptionKind, OptionsSpec};
use wisemove_worlds::WorldKind;

/// Arguments of `wisemove spec`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: SpecCommand,
}

#[derive(clap::Subcommand)]
enum SpecCommand {
    /// Parse and compile an options specification (configs/options.json is the
    /// shipped one); print each option's formulas. A bad formula or unknown AP
    /// names the option and the field, with a caret under the error.
    Check {
        /// The specification file.
        #[arg(value_name = "FILE.json")]
        file: PathBuf,
    },
}

/// Runs `wisemove spec`.
pub fn run(args: Args) -> Result<()> {
    match args.command {
        SpecCommand::Check { file } => check(&file),
    }
}

/// Reads and checks an options specification file; the error shows a caret under
/// a formula that does not parse.
pub fn load(file: &std::path::Path) -> Result<OptionsSpec> {
    OptionsSpec::load(file).map_err(|e| anyhow!(e.render()))
}

/// The options specification a command on `world` uses: `file` read, checked and
/// checked against the world's APs (a spec written for another world may name an
/// AP this one lacks), or without a file the one shipped for `world`.
pub fn load_for(file: Option<&std::path::Path>, world: WorldKind) -> Result<OptionsSpec> {
    let Some(file) = file else {
        return Ok(OptionsSpec::standard_for(world).clone());
    };
    OptionsSpec::load_for(file, world).map_err(|e| anyhow!(e.render()))
}

fn check(file: &std::path::Path) -> Result<()> {
    let spec = load(file)?;
    let mut out = String::new();
    for kind in OptionKind::ALL {
        let o = spec.options.get(kind);
        out.push_str(&format!("{kind}\n"));
        for (field, formula) in [
            ("precondition", &o.precondition),
            ("success", &o.success),
            ("success_at_timeout", &o.success_at_timeout),
            ("success_at_goal", &o.success_at_goal),
        ] {
            out.push_str(&format!("  {field:<19} {formula}\n"));
        }
        for p in &o.additional {
            let reward = p
                .reward
                .map_or_else(|| "default reward".to_string(), |r| format!("reward {r}"));
            let ends = if p.terminates {
                "ends the option"
            } else {
                "does not end it"
            };
            out.push_str(&format!(
                "  additional {:<8} {}: {}  ({reward}, {ends})\n",
                "", p.name, p.formula
            ));
        }
    }
    out.push_str(&format!("{}: every formula compiles\n", file.display()));
    print!("{out}");
    Ok(())
}
