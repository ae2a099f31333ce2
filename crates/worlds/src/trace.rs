//! Episode traces as JSON Lines.
//!
//! A trace file is one [`HeaderLine`], then one [`StepLine`] per step, then one
//! [`OutcomeLine`]. Tools check this exact shape, so field names here are part of the
//! public interface. Maps are `BTreeMap`s so that a trace is byte-for-byte
//! reproducible.

use std::collections::BTreeMap;
use std::io::{self, BufRead, Write};

use serde::{Deserialize, Serialize};
use wisemove_verifier::Verdict;

use crate::outcome::OutcomeKind;

/// First line of a trace: `{"header": {...}}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeaderLine {
    /// The episode's fixed facts.
    pub header: Header,
}

/// The facts that do not change during an episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Seed the episode was reset with.
    pub seed: u64,
    /// Simulation step, s.
    pub dt: f64,
    /// Vehicle wheelbase, m.
    pub wheelbase: f64,
    /// Names of the world's atomic propositions (`ap_names`), in bit order.
    pub aps: Vec<String>,
    /// Road geometry, for rendering.
    pub geometry: Geometry,
    /// The full scenario the episode ran with (every constant, as JSON).
    pub scenario: serde_json::Value,
}

/// Road geometry as axis-aligned boxes `[xmin, xmax, ymin, ymax]` in metres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// The square where the two roads overlap.
    pub intersection: [f64; 4],
    /// The stop region of each approach that stops (horizontal road first; in
    /// `two_way_stop` only the horizontal road's).
    pub stop_regions: Vec<[f64; 4]>,
    /// Width of one lane, m.
    pub lane_width: f64,
    /// The drawable extent of the roads (both roads' full length).
    pub extent: [f64; 4],
    /// Vehicle body length, m.
    pub vehicle_length: f64,
    /// Vehicle body width, m.
    pub vehicle_width: f64,
}

/// Kinematic state of one vehicle (the default: all zero).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VehicleState {
    /// Rear-axle position x, m.
    pub x: f64,
    /// Rear-axle position y, m.
    pub y: f64,
    /// Heading, rad (0 = +x, counter-clockwise).
    pub theta: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Steering angle, rad.
    pub psi: f64,
}

/// An other (non-ego) vehicle in a step line.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OtherVehicle {
    /// Stable id of the vehicle within the episode (the ego is never listed).
    pub id: u32,
    /// Its state.
    #[serde(flatten)]
    pub state: VehicleState,
}

/// The ego's clipped input, applied from this step's state to the next.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Action {
    /// Acceleration, m/s².
    pub acc: f64,
    /// Steering-angle rate, rad/s.
    pub psi_dot: f64,
}

/// One planner decision (MCTS, or a shield's veto), recorded on the step where it
/// was taken.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// The option chosen.
    pub chosen: String,
    /// Root visit count per option (empty when no search ran).
    pub visits: BTreeMap<String, u32>,
    /// The prediction model the search simulated (absent when no search ran).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<crate::belief::PredictionModel>,
    /// What the shield did, when one ran and vetoed an option.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shield: Option<ShieldRecord>,
}

/// A shield's check before a decision: which options it vetoed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShieldRecord {
    /// The fraction of simulated copies in which each checked option broke a rule
    /// or collided.
    pub unsafe_fraction: BTreeMap<String, f64>,
    /// The options vetoed.
    pub vetoed: Vec<String>,
    /// Whether every option was vetoed and the fallback ran.
    pub fallback: bool,
    /// The prediction model the shield simulated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<crate::belief::PredictionModel>,
}

/// One step: `{"step": k, "ego": ..., "action": ..., "vehicles": [...], "aps": {...}, "verdicts": {...}}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepLine {
    /// Step index, 0 for the state after reset.
    pub step: u64,
    /// The ego's state.
    pub ego: VehicleState,
    /// The clipped action applied from this state.
    pub action: Action,
    /// Every other vehicle's state.
    pub vehicles: Vec<OtherVehicle>,
    /// Atomic propositions of this state, by name.
    pub aps: BTreeMap<String, bool>,
    /// Traffic-rule verdicts after this state, by rule name.
    pub verdicts: BTreeMap<String, Verdict>,
    /// The option running at this step, when a hierarchy drives the ego.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub option: Option<String>,
    /// The planner's decision, on steps where the planner chose an option.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decision: Option<Decision>,
    /// Whether an action shield replaced the option policy's action on this step
    /// by braking in the lane (written only when true).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub shield_brake: bool,
    /// What the ego perceived on this step, written only when perception is not
    /// perfect (`vehicles` and `aps` are always the truth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception: Option<PerceptionRecord>,
}

/// What the ego perceived on one step, beside the truth of its [`StepLine`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PerceptionRecord {
    /// The perceived object list (the ego's tracks), in id order.
    pub perceived: Vec<PerceivedVehicle>,
    /// Ids of the true vehicles that are not in the perceived list.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unperceived: Vec<u32>,
    /// The decision APs (what the ego's options and planners read) that differ
    /// from the true ones, by name, with their perceived value.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub aps: BTreeMap<String, bool>,
}

/// One vehicle of the perceived object list.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerceivedVehicle {
    /// Its track id (the true vehicle's id).
    pub id: u32,
    /// Perceived rear-axle position x, m.
    pub x: f64,
    /// Perceived rear-axle position y, m.
    pub y: f64,
    /// Perceived heading, rad.
    pub theta: f64,
    /// Perceived speed, m/s.
    pub v: f64,
    /// Whether the sensor detected it on this step (false: its track is coasting
    /// from memory).
    pub detected: bool,
}

impl PerceivedVehicle {
    /// Its perceived state (no steering angle is perceived: zero).
    pub fn state(&self) -> VehicleState {
        VehicleState {
            x: self.x,
            y: self.y,
            theta: self.theta,
            v: self.v,
            psi: 0.0,
        }
    }
}

/// Last line of a trace: `{"outcome": "...", "steps": N, "reason": "..."}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutcomeLine {
    /// How the episode ended (written `success`, `collision`, `violation` or
    /// `timeout`).
    pub outcome: OutcomeKind,
    /// Number of steps taken.
    pub steps: u64,
    /// Human-readable reason (which rule, which vehicle).
    pub reason: String,
}

/// A run of consecutive steps driven by one option ([`Trace::option_segments`]).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct OptionSegment {
    /// The option's name.
    pub option: String,
    /// Its first step.
    pub first_step: u64,
    /// Its last step.
    pub last_step: u64,
    /// Planner decisions recorded on its steps (0 without a planner).
    pub decisions: u32,
}

/// A whole trace held in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// The header line's content.
    pub header: Header,
    /// The step lines in order.
    pub steps: Vec<StepLine>,
    /// The outcome line, if the episode ended.
    pub outcome: Option<OutcomeLine>,
}

/// Why a trace could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// Reading failed.
    #[error("reading the trace: {0}")]
    Io(#[from] io::Error),
    /// A line is not the expected JSON.
    #[error("trace line {line}: {message}")]
    Line {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file has no header line.
    #[error("the trace is empty: expected a header line")]
    Empty,
}

impl Trace {
    /// Writes the trace as JSON Lines.
    pub fn write_jsonl<W: Write>(&self, mut out: W) -> io::Result<()> {
        let header = HeaderLine {
            header: self.header.clone(),
        };
        serde_json::to_writer(&mut out, &header)?;
        out.write_all(b"\n")?;
        for step in &self.steps {
            serde_json::to_writer(&mut out, step)?;
            out.write_all(b"\n")?;
        }
        if let Some(outcome) = &self.outcome {
            serde_json::to_writer(&mut out, outcome)?;
            out.write_all(b"\n")?;
        }
        out.flush()
    }

    /// Reads a trace written by [`Trace::write_jsonl`]; errors name the line.
    pub fn read_jsonl<R: BufRead>(input: R) -> Result<Trace, TraceError> {
        let mut header = None;
        let mut steps = Vec::new();
        let mut outcome = None;
        for (i, line) in input.lines().enumerate() {
            let line = line?;
            let number = i + 1;
            if line.trim().is_empty() {
                continue;
            }
            let bad = |e: serde_json::Error| TraceError::Line {
                line: number,
                message: e.to_string(),
            };
            if header.is_none() {
                let h: HeaderLine = serde_json::from_str(&line).map_err(bad)?;
                header = Some(h.header);
            } else if outcome.is_some() {
                return Err(TraceError::Line {
                    line: number,
                    message: "unexpected line after the outcome line".into(),
                });
            } else if line.contains("\"outcome\"") && !line.contains("\"step\"") {
                outcome = Some(serde_json::from_str(&line).map_err(bad)?);
            } else {
                steps.push(serde_json::from_str(&line).map_err(bad)?);
            }
        }
        Ok(Trace {
            header: header.ok_or(TraceError::Empty)?,
            steps,
            outcome,
        })
    }

    /// The options that drove the ego, in order: one segment per run of consecutive
    /// steps with the same option (an option chosen twice in a row is one segment,
    /// its `decisions` counting both choices where the planner recorded them). Steps
    /// with no option (a trace not driven by a hierarchy) are left out.
    pub fn option_segments(&self) -> Vec<OptionSegment> {
        let mut segments: Vec<OptionSegment> = Vec::new();
        for line in &self.steps {
            let Some(option) = &line.option else { continue };
            let decided = u32::from(line.decision.is_some());
            match segments.last_mut() {
                Some(last) if last.option == *option && last.last_step + 1 == line.step => {
                    last.last_step = line.step;
                    last.decisions += decided;
                }
                _ => segments.push(OptionSegment {
                    option: option.clone(),
                    first_step: line.step,
                    last_step: line.step,
                    decisions: decided,
                }),
            }
        }
        segments
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(step: u64, option: Option<&str>, decided: bool) -> StepLine {
        StepLine {
            step,
            ego: VehicleState {
                x: 0.0,
                y: 0.0,
                theta: 0.0,
                v: 0.0,
                psi: 0.0,
            },
            action: Action {
                acc: 0.0,
                psi_dot: 0.0,
            },
            vehicles: Vec::new(),
            aps: BTreeMap::new(),
            verdicts: BTreeMap::new(),
            option: option.map(str::to_owned),
            decision: decided.then(|| Decision {
                chosen: option.unwrap_or_default().to_owned(),
                visits: BTreeMap::new(),
                model: None,
                shield: None,
            }),
            shield_brake: false,
            perception: None,
        }
    }

    #[test]
    fn option_segments_merge_consecutive_steps_of_one_option() {
        let steps = vec![
            line(0, Some("KeepLane"), true),
            line(1, Some("KeepLane"), false),
            line(2, Some("KeepLane"), true),
            line(3, Some("Stop"), true),
            line(4, Some("Stop"), false),
            line(5, Some("KeepLane"), true),
            line(6, None, false),
        ];
        let segments = segments_of(steps);
        let seen: Vec<(&str, u64, u64, u32)> = segments
            .iter()
            .map(|s| (s.option.as_str(), s.first_step, s.last_step, s.decisions))
            .collect();
        assert_eq!(
            seen,
            [
                ("KeepLane", 0, 2, 2),
                ("Stop", 3, 4, 1),
                ("KeepLane", 5, 5, 1)
            ]
        );
    }

    #[test]
    fn a_trace_without_options_has_no_segments() {
        assert!(segments_of(vec![line(0, None, false), line(1, None, false)]).is_empty());
    }

    fn segments_of(steps: Vec<StepLine>) -> Vec<OptionSegment> {
        let header = Header {
            seed: 0,
            dt: 0.1,
            wheelbase: 1.7,
            aps: Vec::new(),
            geometry: Geometry {
                intersection: [0.0; 4],
                stop_regions: Vec::new(),
                lane_width: 4.0,
                extent: [0.0; 4],
                vehicle_length: 2.5,
                vehicle_width: 1.7,
            },
            scenario: serde_json::Value::Null,
        };
        Trace {
            header,
            steps,
            outcome: None,
        }
        .option_segments()
    }
}
