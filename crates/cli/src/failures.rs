//! The failures of an evaluation, shown to a person: the per-episode records
//! written as JSON Lines (`--episodes-out`), the failing episodes re-run and
//! rendered as GIF and HTML replay with an index page (`--render-failures DIR`),
//! and the reasons' breakdown and first failing seeds that end the summary.
//!
//! Every output is checked and staged before the evaluation starts
//! ([`FailureOutputs::plan`]) and put in place only when everything succeeded.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::ValueEnum;
use wisemove_experiments::evaluate::{write_jsonl, EpisodeRecord, HierarchyReport};
use wisemove_options::{run_hierarchy_episode_with, Hierarchy, Planning};
use wisemove_planning::Planner;
use wisemove_worlds::render::{self, RenderOptions};
use wisemove_worlds::{CollisionPlace, OutcomeKind, Scenario, World};

use crate::output::Outputs;
use crate::progress::Ticker;

/// The failing outcomes `--outcome` selects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FailureKind {
    /// The ego collided.
    Collision,
    /// A traffic rule was violated (or the ego left the road).
    Violation,
    /// The step limit was reached.
    Timeout,
}

impl FailureKind {
    /// The world's outcome this selects.
    fn outcome(self) -> OutcomeKind {
        match self {
            FailureKind::Collision => OutcomeKind::Collision,
            FailureKind::Violation => OutcomeKind::Violation,
            FailureKind::Timeout => OutcomeKind::Timeout,
        }
    }
}

/// Episodes `--render-failures` renders without `--max`.
pub const DEFAULT_MAX: usize = 10;

/// Failing seeds the summary lists per outcome.
const SEEDS_SHOWN: usize = 5;

/// What `--render-failures` renders: into which folder, how many, which outcome.
pub struct RenderPlan {
    dir: PathBuf,
    stage: PathBuf,
    max: usize,
    outcome: Option<FailureKind>,
}

/// The staged outputs of an evaluation's records: `--episodes-out` and
/// `--render-failures`.
pub struct FailureOutputs {
    outs: Outputs,
    episodes: Option<(PathBuf, PathBuf)>,
    render: Option<RenderPlan>,
}

impl FailureOutputs {
    /// Checks and stages the outputs before any work: `episodes_out` a file path
    /// (not a folder, not under a file); `render_dir` a folder that does not exist
    /// or is empty (not a file, not under one); `max` at least 1.
    pub fn plan(
        episodes_out: Option<&Path>,
        render_dir: Option<&Path>,
        max: Option<usize>,
        outcome: Option<FailureKind>,
    ) -> anyhow::Result<FailureOutputs> {
        if render_dir.is_none() && (max.is_some() || outcome.is_some()) {
            bail!("--max and --outcome choose the episodes of --render-failures DIR: give it");
        }
        if max == Some(0) {
            bail!("--max 0: render at least 1 failing episode (default {DEFAULT_MAX})");
        }
        let mut outs = Outputs::new();
        let episodes = episodes_out
            .map(|p| -> anyhow::Result<_> {
                Ok((p.to_path_buf(), outs.file(p, "--episodes-out")?))
            })
            .transpose()?;
        let render = match render_dir {
            None => None,
            Some(dir) => {
                if dir.is_dir() {
                    let mut entries = fs::read_dir(dir).with_context(|| {
                        format!("--render-failures {}: cannot read it", dir.display())
                    })?;
                    if entries.next().is_some() {
                        bail!(
                            "--render-failures {}: the folder exists and is not empty; \
                             give a new or empty folder",
                            dir.display()
                        );
                    }
                }
                let stage = outs.dir(dir, "--render-failures")?;
                Some(RenderPlan {
                    dir: dir.to_path_buf(),
                    stage,
                    max: max.unwrap_or(DEFAULT_MAX),
                    outcome,
                })
            }
        };
        Ok(FailureOutputs {
            outs,
            episodes,
            render,
        })
    }

    /// Writes the records (`--episodes-out`) to their staged file.
    pub fn write_records<T: serde::Serialize>(&self, records: &[T]) -> anyhow::Result<()> {
        if let Some((path, stage)) = &self.episodes {
            let context = || format!("writing {}", path.display());
            let mut out = std::io::BufWriter::new(fs::File::create(stage).with_context(context)?);
            write_jsonl(&mut out, records)
                .and_then(|()| out.into_inner().map_err(|e| e.into_error()))
                .and_then(|f| f.sync_all())
                .with_context(context)?;
        }
        Ok(())
    }

    /// Re-runs and renders the failing episodes `--render-failures` selects (the
    /// first `--max` of `--outcome`, in episode order) into the staged folder, with
    /// its `index.html`; a replay that does not end as recorded is an error.
    /// Returns the episodes rendered.
    pub fn render(
        &self,
        target: &ReplayTarget<'_>,
        records: &[EpisodeRecord],
    ) -> anyhow::Result<usize> {
        let Some(plan) = &self.render else {
            return Ok(0);
        };
        let chosen: Vec<&EpisodeRecord> = records
            .iter()
            .filter(|r| r.failed())
            .filter(|r| plan.outcome.is_none_or(|k| r.outcome == k.outcome()))
            .take(plan.max)
            .collect();
        let ticker = Ticker::new(
            "render failures".to_string(),
            "episodes",
            chosen.len() as u64,
            None,
        );
        let mut world = World::new(target.scenario.clone())?;
        let mut rows = Vec::new();
        for r in &chosen {
            let mut decider = Planner::new(target.planning, target.hierarchy.options())?;
            let result = run_hierarchy_episode_with(
                target.hierarchy,
                &mut world,
                r.seed,
                true,
                &mut decider,
            )?;
            if result.outcome.kind() != r.outcome || result.outcome.reason != r.reason {
                bail!(
                    "seed {}: the replay ended {} ({}), the evaluation recorded {} ({})",
                    r.seed,
                    result.outcome.kind(),
                    result.outcome.reason,
                    r.outcome,
                    r.reason
                );
            }
            let trace = result.trace.context("the episode was not recorded")?;
            let name = format!("seed-{}-{}", r.seed, r.outcome);
            render::write_gif(
                &trace,
                &plan.stage.join(format!("{name}.gif")),
                &RenderOptions::default(),
            )?;
            render::write_html(&trace, &plan.stage.join(format!("{name}.html")))?;
            rows.push((*r, name));
            ticker.inc();
        }
        ticker.clear();
        let page = index_page(target, &rows, plan);
        crate::output::write_atomically(&plan.stage.join("index.html"), |out| {
            std::io::Write::write_all(out, page.as_bytes())
        })
        .with_context(|| format!("writing {}", plan.dir.join("index.html").display()))?;
        Ok(rows.len())
    }

    /// Puts every output in place; reports each on stderr.
    pub fn commit(self, rendered: usize) -> anyhow::Result<()> {
        self.outs.commit()?;
        if let Some((path, _)) = &self.episodes {
            eprintln!("wrote {}", path.display());
        }
        if let Some(plan) = &self.render {
            eprintln!(
                "wrote {rendered} failing episodes to {} (open {})",
                plan.dir.display(),
                plan.dir.join("index.html").display()
            );
        }
        Ok(())
    }
}

/// What a failing episode is re-run with: the evaluated hierarchy, its scenario,
/// the planner, and how to replay it by hand.
pub struct ReplayTarget<'a> {
    /// The hierarchy.
    pub hierarchy: &'a Hierarchy,
    /// Its scenario.
    pub scenario: &'a Scenario,
    /// The planner and shield the evaluation used.
    pub planning: &'a Planning,
    /// The `wisemove episode` command that replays seed `{seed}` (without `--seed`).
    pub command: String,
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn index_page(
    target: &ReplayTarget<'_>,
    rows: &[(&EpisodeRecord, String)],
    plan: &RenderPlan,
) -> String {
    let mut page = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>WiseMove: failing episodes</title>\n\
         <style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}\
         td,th{border:1px solid #ccc;padding:4px 8px;text-align:left}code{font-size:90%}</style>\
         </head><body>\n<h1>Failing episodes</h1>\n",
    );
    let _ = writeln!(
        page,
        "<p>{} episode(s){}{}; replay one with <code>{} --seed S --html S.html</code>.</p>",
        rows.len(),
        plan.outcome
            .map(|k| format!(" ending in {}", k.outcome()))
            .unwrap_or_default(),
        if rows.len() == plan.max {
            format!(" (the first {})", plan.max)
        } else {
            String::new()
        },
        escape(&target.command)
    );
    page.push_str(
        "<table>\n<tr><th>seed</th><th>outcome</th><th>reason</th><th>steps</th>\
         <th>options run</th><th>replay</th></tr>\n",
    );
    for (r, name) in rows {
        let _ = writeln!(
            page,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td><a href=\"{name}.html\">HTML</a> · <a href=\"{name}.gif\">GIF</a></td></tr>",
            r.seed,
            r.outcome,
            escape(&reason_text(r)),
            r.steps,
            escape(&runs_text(&r.options)),
        );
    }
    page.push_str("</table>\n</body></html>\n");
    page
}

/// A record's reason with its collision's place.
fn reason_text(r: &EpisodeRecord) -> String {
    match r.collision {
        Some(p) => format!("{} ({})", r.reason, p.describe()),
        None => r.reason.clone(),
    }
}

/// The options run, repeats folded: `Stop → Wait → KeepLane ×3`.
fn runs_text(options: &[String]) -> String {
    let mut runs: Vec<(&str, usize)> = Vec::new();
    for o in options {
        match runs.last_mut() {
            Some((name, n)) if *name == o.as_str() => *n += 1,
            _ => runs.push((o, 1)),
        }
    }
    runs.iter()
        .map(|(name, n)| {
            if *n == 1 {
                name.to_string()
            } else {
                format!("{name} ×{n}")
            }
        })
        .collect::<Vec<_>>()
        .join(" → ")
}

/// The summary's last lines: the reasons' breakdown of each failing outcome and
/// its first failing seeds.
pub fn describe(report: &HierarchyReport, records: &[EpisodeRecord]) -> String {
    let reasons = &report.reasons;
    let failed = records.iter().filter(|r| r.failed()).count();
    if failed == 0 {
        return "no failing episode\n".to_string();
    }
    let mut text = String::from("failures by reason:\n");
    let parts = |map: &std::collections::BTreeMap<String, u64>, name: &dyn Fn(&str) -> String| {
        map.iter()
            .filter(|(_, n)| **n > 0)
            .map(|(k, n)| format!("{} {n}", name(k)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let collisions = CollisionPlace::ALL
        .iter()
        .filter_map(|p| {
            let n = reasons.collisions.get(p.as_str()).copied().unwrap_or(0);
            (n > 0).then(|| format!("{} {n}", p.describe()))
        })
        .collect::<Vec<_>>()
        .join(", ");
    let plain = |k: &str| k.to_string();
    let last_option = |k: &str| format!("in {k}");
    for (outcome, map, listed) in [
        (OutcomeKind::Collision, &reasons.collisions, collisions),
        (
            OutcomeKind::Violation,
            &reasons.violations,
            parts(&reasons.violations, &plain),
        ),
        (
            OutcomeKind::Timeout,
            &reasons.timeouts,
            parts(&reasons.timeouts, &last_option),
        ),
    ] {
        let n: u64 = map.values().sum();
        if n == 0 {
            continue;
        }
        let seeds: Vec<String> = records
            .iter()
            .filter(|r| r.outcome == outcome)
            .take(SEEDS_SHOWN)
            .map(|r| r.seed.to_string())
            .collect();
        let _ = writeln!(
            text,
            "  {outcome} {n}: {listed}\n    first seeds: {}",
            seeds.join(", ")
        );
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_options_are_folded() {
        let names: Vec<String> = ["Stop", "Wait", "KeepLane", "KeepLane", "KeepLane", "Stop"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(runs_text(&names), "Stop → Wait → KeepLane ×3 → Stop");
        assert_eq!(runs_text(&[]), "");
    }

    #[test]
    fn html_special_characters_are_escaped() {
        assert_eq!(
            escape("a => b < c & \"d\""),
            "a =&gt; b &lt; c &amp; &quot;d&quot;"
        );
    }

    #[test]
    fn a_non_empty_folder_and_max_zero_are_refused_and_nothing_is_left() {
        let tmp = tempfile::tempdir().unwrap();
        let full = tmp.path().join("full");
        fs::create_dir(&full).unwrap();
        fs::write(full.join("x"), "x").unwrap();
        let err = FailureOutputs::plan(None, Some(&full), None, None)
            .err()
            .unwrap();
        assert!(err.to_string().contains("not empty"), "{err}");
        let err = FailureOutputs::plan(None, Some(&tmp.path().join("new")), Some(0), None)
            .err()
            .unwrap();
        assert!(err.to_string().contains("--max 0"), "{err}");
        let err = FailureOutputs::plan(None, None, Some(3), None)
            .err()
            .unwrap();
        assert!(err.to_string().contains("--render-failures"), "{err}");
        let names: Vec<_> = fs::read_dir(tmp.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "only full/: {names:?}");
    }
}
