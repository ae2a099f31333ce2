//! `wisemove verify`: check LTL formulas on a JSON Lines trace of atomic propositions.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context};
use serde::Serialize;
use serde_json::{Map, Value};
use wisemove_verifier::{parse, parse_open, ApRegistry, Monitor, Valuation, Verdict};

/// Arguments of `wisemove verify`.
#[derive(clap::Args)]
#[command(after_help = "\
TRACE FORMAT (JSON Lines):
  AP trace:    every line an object of AP booleans, e.g. {\"a\": true, \"b\": false};
               the first line fixes the APs, every line must have the same keys.
  World trace: a {\"header\": ...} line, step lines whose \"aps\" object holds the AP
               booleans, and an optional final {\"outcome\": ...} line.

OUTPUT (stdout, one JSON object per line):
  with --per-step, per state (trace line): {\"step\": k, \"verdicts\": [\"undecided\", ...]}
  (one verdict per --formula, in order); then per formula:
  {\"formula\": F, \"verdict\": \"true|false|undecided\", \"decided_at\": k|null, \"finite\": \"true|false\"}
  decided_at is the first step (from 0) with a TRUE/FALSE verdict; finite is the
  LTLf verdict of the whole trace (X is false at its last state).

--check F parses F only and prints it fully parenthesised. Without --aps every
identifier that is not a keyword counts as an AP; with --aps a,b,c only those do.

Bad input of any kind: a message on stderr, exit code 2, nothing on stdout.")]
pub struct Args {
    /// JSON Lines trace to check (see TRACE FORMAT).
    #[arg(
        long,
        value_name = "FILE",
        required_unless_present = "check",
        conflicts_with = "check"
    )]
    trace: Option<PathBuf>,
    /// An LTL formula to check on the trace; repeat for several.
    #[arg(
        long = "formula",
        value_name = "F",
        required_unless_present = "check",
        conflicts_with = "check"
    )]
    formulas: Vec<String>,
    /// Also print the verdicts after every trace state.
    #[arg(long, conflicts_with = "check")]
    per_step: bool,
    /// Only parse this formula and print it fully parenthesised.
    #[arg(long, value_name = "F")]
    check: Option<String>,
    /// With --check: the registered APs, comma-separated (default: any identifier).
    #[arg(
        long,
        value_name = "A,B,...",
        requires = "check",
        value_delimiter = ','
    )]
    aps: Option<Vec<String>>,
}

#[derive(Serialize)]
struct StepLine {
    step: usize,
    verdicts: Vec<Verdict>,
}

#[derive(Serialize)]
struct FinalLine<'a> {
    formula: &'a str,
    verdict: Verdict,
    decided_at: Option<usize>,
    finite: &'static str,
}

/// Runs the command; output is assembled first and printed only on success.
pub fn run(args: Args) -> anyhow::Result<()> {
    let out = match &args.check {
        Some(src) => check(src, args.aps.as_deref())?,
        None => {
            let path = args
                .trace
                .as_deref()
                .ok_or_else(|| anyhow!("--trace FILE is required"))?;
            verify(path, &args.formulas, args.per_step)?
        }
    };
    print!("{out}");
    Ok(())
}

fn check(src: &str, aps: Option<&[String]>) -> anyhow::Result<String> {
    let formula = match aps {
        Some(names) => {
            let reg = ApRegistry::new(names.iter().map(|n| n.trim())).context("--aps")?;
            parse(src, &reg)
        }
        None => parse_open(src).map(|(f, _)| f),
    }
    .map_err(|e| anyhow!("formula does not parse:\n{}", e.render(src)))?;
    Ok(format!("{formula}\n"))
}

fn verify(path: &Path, formulas: &[String], per_step: bool) -> anyhow::Result<String> {
    let (reg, trace) = read_trace(path)?;
    let mut monitors = Vec::with_capacity(formulas.len());
    for (i, src) in formulas.iter().enumerate() {
        let f = parse(src, &reg).map_err(|e| {
            anyhow!(
                "--formula number {} does not parse:\n{}",
                i + 1,
                e.render(src)
            )
        })?;
        let m = Monitor::from_formula(&f, &reg).with_context(|| format!("--formula `{src}`"))?;
        monitors.push(m);
    }
    let mut out = String::new();
    let mut decided_at = vec![None; monitors.len()];
    for (k, &v) in trace.iter().enumerate() {
        let verdicts: Vec<Verdict> = monitors.iter_mut().map(|m| m.step(v)).collect();
        for (d, verdict) in decided_at.iter_mut().zip(&verdicts) {
            if d.is_none() && verdict.is_decided() {
                *d = Some(k);
            }
        }
        if per_step {
            out.push_str(&serde_json::to_string(&StepLine { step: k, verdicts })?);
            out.push('\n');
        }
    }
    for ((src, m), d) in formulas.iter().zip(&monitors).zip(decided_at) {
        let line = FinalLine {
            formula: src,
            verdict: m.verdict(),
            decided_at: d,
            finite: if m.finite_verdict() { "true" } else { "false" },
        };
        out.push_str(&serde_json::to_string(&line)?);
        out.push('\n');
    }
    Ok(out)
}

/// Reads an AP trace or a world trace: the registry (from the first state's keys,
/// in sorted order) and one valuation per state.
fn read_trace(path: &Path) -> anyhow::Result<(ApRegistry, Vec<Valuation>)> {
    let text =
        fs::read_to_string(path).with_context(|| format!("reading trace {}", path.display()))?;
    let mut reg: Option<ApRegistry> = None;
    let mut states = Vec::new();
    let mut outcome_line = None;
    // Blank lines at the end (an editor's final newline, say) are no states.
    let lines: Vec<&str> = text.lines().collect();
    let used = lines
        .iter()
        .rposition(|l| !l.trim().is_empty())
        .map_or(0, |last| last + 1);
    for (i, line) in lines[..used].iter().enumerate() {
        let n = i + 1;
        let at = || format!("trace {} line {n}", path.display());
        if let Some(o) = outcome_line {
            bail!("{}: nothing may follow the outcome line (line {o})", at());
        }
        if line.trim().is_empty() {
            bail!("{}: a blank line inside the trace", at());
        }
        let value: Value = serde_json::from_str::<Unique>(line)
            .map(|u| u.0)
            .with_context(|| format!("{}: not valid JSON", at()))?;
        let Value::Object(obj) = value else {
            bail!("{}: expected a JSON object", at());
        };
        // World-trace lines are told apart by the JSON type of their marker key, so
        // an AP trace may still use `header`, `outcome` or `aps` as AP names.
        if obj.get("header").is_some_and(Value::is_object) {
            if n != 1 {
                bail!("{}: a \"header\" line must be the first line", at());
            }
            continue;
        }
        if obj.get("outcome").is_some_and(Value::is_string) {
            outcome_line = Some(n);
            continue;
        }
        let aps: &Map<String, Value> = match obj.get("aps") {
            Some(Value::Object(aps)) => aps,
            _ => &obj,
        };
        let reg = match &reg {
            Some(r) => r,
            None => {
                let r = ApRegistry::new(aps.keys().cloned()).with_context(at)?;
                reg.insert(r)
            }
        };
        states.push(valuation(aps, reg).with_context(at)?);
    }
    match reg {
        Some(reg) if !states.is_empty() => Ok((reg, states)),
        _ => bail!("trace {}: no states", path.display()),
    }
}

/// A JSON value whose objects have no key twice (serde_json's own `Value` keeps
/// the last of duplicate keys silently; in a trace line that would hide a mistake).
struct Unique(Value);

impl<'de> serde::Deserialize<'de> for Unique {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Unique, D::Error> {
        d.deserialize_any(UniqueVisitor).map(Unique)
    }
}

struct UniqueVisitor;

impl<'de> serde::de::Visitor<'de> for UniqueVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_owned()))
    }
    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(Unique(v)) = seq.next_element()? {
            items.push(v);
        }
        Ok(Value::Array(items))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            let Unique(v) = map.next_value()?;
            if out.contains_key(&key) {
                return Err(serde::de::Error::custom(format!(
                    "key \"{key}\" appears twice in one object"
                )));
            }
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

fn valuation(aps: &Map<String, Value>, reg: &ApRegistry) -> anyhow::Result<Valuation> {
    let mut v = Valuation::default();
    for (key, value) in aps {
        let Some(i) = reg.index(key) else {
            bail!("key \"{key}\" is not an AP of the first state");
        };
        let Value::Bool(b) = value else {
            bail!("key \"{key}\": expected a boolean, found {value}");
        };
        v.set(i, *b);
    }
    if let Some(missing) = reg.names().iter().find(|n| !aps.contains_key(n.as_str())) {
        bail!("key \"{missing}\" is missing (the first state has it)");
    }
    Ok(v)
}
