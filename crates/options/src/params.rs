//! [`OptionParams`]: every constant of the options, their rewards, their programmed
//! policies and their training environments, in one serde struct.
//!
//! Each field's doc gives its meaning, unit and default; [`OptionParams::default`] is
//! the one place where the defaults live. In a hierarchy file they sit under
//! `"params"`; any subset may be given, an unknown field is an error naming it.

use serde::{Deserialize, Serialize};

use crate::kind::OptionKind;

/// Every constant of the options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptionParams {
    /// Each option's timeout.
    pub timeouts: Timeouts,
    /// The low-level rewards.
    pub rewards: LowLevelRewards,
    /// The programmed low-level policies.
    pub programmed: ProgrammedParams,
    /// The programmed high-level policy.
    pub high_level: HighLevelParams,
    /// The high-level reward of one option execution (learning and planning).
    pub high_level_rewards: HighLevelRewards,
    /// The option-level environments' starting states.
    pub starts: StartParams,
}

/// Each option's timeout, in world steps (one step is the scenario's `dt`, 0.1 s by
/// default). About one second of driving: that is the default of the
/// options that have no natural end (KeepLane, Follow); Stop, Wait and ChangeLane
/// get the time their manoeuvre needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Timeouts {
    /// KeepLane, steps. Default 10 (1 s).
    pub keep_lane: u32,
    /// Stop, steps. Default 200 (20 s: a full stop from the speed limit at 1.5 m/s²
    /// takes 7.5 s, and a queue ahead may have to clear first).
    pub stop: u32,
    /// Wait, steps. Default 150 (15 s: room for a few crossing vehicles).
    pub wait: u32,
    /// Follow, steps. Default 10 (1 s).
    pub follow: u32,
    /// ChangeLane, steps. Default 50 (5 s).
    pub change_lane: u32,
}

impl Timeouts {
    /// The timeout of `kind`, steps.
    pub fn of(&self, kind: OptionKind) -> u32 {
        match kind {
            OptionKind::KeepLane => self.keep_lane,
            OptionKind::Stop => self.stop,
            OptionKind::Wait => self.wait,
            OptionKind::Follow => self.follow,
            OptionKind::ChangeLane => self.change_lane,
        }
    }
}

/// The low-level reward of an option step (see `reward`): a shaping term on every
/// step, the additional-LTL properties' rewards when they fire, and a terminal
/// reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LowLevelRewards {
    /// Terminal reward when the option succeeds, 1. Default 1.0.
    pub success: f64,
    /// Terminal reward on a collision, a traffic-rule violation or a violated
    /// precondition, 1. Default -1.0.
    pub failure: f64,
    /// Reward of each additional-LTL property when it is violated, 1. Default -1.0.
    pub additional_ltl: f64,
    /// Per-step weight of |speed − reference speed| / speed limit, 1. Default 0.02
    /// (KeepLane has its own, `keep_lane_speed`).
    pub speed: f64,
    /// Per-step weight of |offset from the target lane's centre| / lane width, 1.
    /// Default 0.2 (KeepLane, Follow and ChangeLane succeed only centred within the
    /// scenario's `aps.centre_tolerance`: the shaping has to point there).
    pub lane: f64,
    /// Per-step weight of |heading error| / π, 1. Default 1.0 (success also needs the
    /// heading within `aps.parallel_tolerance`, 0.05 rad: at 0.02 a heading error
    /// there cost 3e-4 a step, nothing a learner could see).
    pub heading: f64,
    /// ChangeLane's weight in place of `lane`, 1. Default 0.02: with `lane` at 0.2 a
    /// step spent a lane away from the target outweighs everything else, and learned
    /// ChangeLane policies swerved off the road (about 1 % success against 76 % at
    /// 0.02, measured in docs/learners.md).
    pub change_lane_lane: f64,
    /// ChangeLane's weight in place of `heading`, 1. Default 0.02: a lane change must
    /// turn, and `heading` at 1.0 punishes the turn it needs.
    pub change_lane_heading: f64,
    /// Per-step weight of the mean squared input, each input scaled by its bound, 1.
    /// Default 0.005.
    pub comfort: f64,
    /// Per-step weight of |steering angle| / its bound, 1. Default 0.1. Nothing else
    /// prices the wheels' angle while the ego stands: a learned Wait turned them to
    /// the stop while it waited and drove off turned, handing the next option a
    /// heading error of 0.2–0.5 rad (docs/learners.md, "Third round"). At the few
    /// hundredths of a radian lane keeping needs it costs a few thousandths a step.
    pub steering: f64,
    /// The reference speeds stay this far below the speed limit, m/s. Default 1.0.
    pub speed_margin: f64,
    /// KeepLane's `speed` weight, 1. Default 0.2 (ten times the others': KeepLane's
    /// job is its speed, and with 0.02 a learned KeepLane crept along at a few
    /// cm/s, which cost less than the risk of driving on).
    pub keep_lane_speed: f64,
    /// Per-step weight of (speed − reference speed, when positive) / speed limit,
    /// on top of `speed`, 1. Default 2.0 (above the reference costs more than
    /// below it).
    pub over_speed: f64,
    /// The `generic` profile's per-step penalty (see [`GenericPenalty`]).
    pub generic: GenericPenalty,
}

/// The weights of the `generic` training profile's per-step penalty, the same for
/// every option: the terms driving RL environments commonly charge, with no
/// reference speed and nothing keyed to an option or an AP. A car standing still,
/// centred and straight in its target lane with its inputs at zero pays nothing,
/// so under this profile waiting is free and only the verdicts price it.
///
/// The penalty on the state after the step and the input applied:
/// `−(effort·((a/a_max)² + (ψ̇/ψ̇_max)²)/2 + jerk·((a − a_prev)/(2·a_max))² +
/// steering·|ψ|/ψ_max + lane·|y − y_target|/lane_width + heading·|θ|/π)`, with
/// `a_max` the larger of the acceleration and braking bounds and `a_prev` the
/// previous step's acceleration (the option's first step compares with the input
/// the world applied last). Every weight must be finite and non-negative.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GenericPenalty {
    /// Weight of the mean squared input (control effort), 1. Default 0.01.
    pub effort: f64,
    /// Weight of the squared change of acceleration over one step, scaled by the
    /// acceleration range (jerk), 1. Default 0.01.
    pub jerk: f64,
    /// Weight of |steering angle| / its bound, 1. Default 0.01.
    pub steering: f64,
    /// Weight of |offset from the target lane's centre| / lane width, 1. Default
    /// 0.02.
    pub lane: f64,
    /// Weight of |heading error| / π, 1. Default 0.02.
    pub heading: f64,
}

impl Default for GenericPenalty {
    fn default() -> GenericPenalty {
        GenericPenalty {
            effort: 0.01,
            jerk: 0.01,
            steering: 0.01,
            lane: 0.02,
            heading: 0.02,
        }
    }
}

/// The programmed low-level policies. Their longitudinal model is the world's
/// rule-following one with the scenario's `drivers.ego.follower` parameters, with
/// the obstacles each manoeuvre respects (see `programmed`); this adds the steering.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProgrammedParams {
    /// Steering-angle demand per metre of lateral offset from the target lane's
    /// centre, rad/m. Default 0.15.
    pub lateral_gain: f64,
    /// Steering-angle demand per radian of heading error, 1. Default 1.0.
    pub heading_gain: f64,
    /// Largest steering-angle demand of a lane change, rad. Default 0.15.
    pub change_lane_max_steering: f64,
    /// ChangeLane moves over only when no vehicle in the target lane is within this
    /// distance (bumper to bumper, ahead or behind) and every vehicle behind there
    /// could still stop behind the ego, m. Default 4.0.
    pub change_lane_clearance: f64,
}

/// The programmed high-level policy (see `programmed::ProgrammedHighLevel`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HighLevelParams {
    /// Stop is chosen once the stop point is within the braking distance at the
    /// scenario's `drivers.ego.follower.planned_braking` plus this many seconds of
    /// driving at the current speed, s. Default 1.5 (more than one KeepLane run).
    pub stop_lookahead: f64,
    /// ... plus this margin, m. Default 2.0.
    pub stop_margin: f64,
    /// The vehicle ahead matters (Follow, or a lane change past it) when the ego
    /// would come within its braking distance of it (plus its standstill gap and
    /// headway) within this many seconds at its speed, s. Default 2.0 (two KeepLane
    /// runs).
    pub leader_lookahead: f64,
    /// A leader slower than this fraction of the speed limit is worth passing by a
    /// lane change, 1. Default 0.5.
    pub slow_leader_fraction: f64,
    /// Whether to move to the right lane (y < 0) before the stop when there is room
    /// (the same test as for passing): crossing from there keeps the ego away from
    /// the crossing road's stop line, whose drivers start off while it crosses.
    /// Default true.
    pub prefer_right_lane: bool,
    /// A lane change to pass is planned to take this long, s: it is started only if
    /// the ego, accelerating towards the limit during the change, could still stop
    /// before the stop region afterwards. Default 5.0 (ChangeLane's timeout).
    pub change_lane_time: f64,
    /// ... with this much road to spare, m. Default 5.0.
    pub change_lane_margin: f64,
}

/// The high-level reward of one option execution (see `execute`): what DQN over
/// options learns from and what MCTS edges are worth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HighLevelRewards {
    /// When the ego reaches the goal, 1. Default 10.0.
    pub goal: f64,
    /// When the ego collides, 1. Default -10.0.
    pub collision: f64,
    /// When a traffic rule becomes FALSE or the ego leaves the road, 1.
    /// Default -10.0.
    pub violation: f64,
    /// When the episode times out, 1. Default -5.0.
    pub timeout: f64,
    /// When the option ends because an additional-LTL property became FALSE, 1.
    /// Default -1.0.
    pub additional_ltl: f64,
    /// Per road half-length of forward progress (Δx / half_length), 1. Default 1.0.
    pub progress: f64,
    /// Per world step, 1. Default -0.01 (an episode's 600 steps cost 6).
    pub time: f64,
}

/// The starting states of the option-level environments (see `start`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StartParams {
    /// How many random worlds are tried for one start before giving up.
    /// Default 500.
    pub attempts: u32,
    /// "Moving": the smallest start speed of Stop, ChangeLane and Follow, m/s.
    /// Default 2.0.
    pub min_speed: f64,
    /// KeepLane starts at least this far before the stop region, m (closer, it
    /// would have to stop: that is Stop's job). Default 10.0.
    pub keep_lane_stop_distance: f64,
    /// KeepLane starts after the intersection leave at least this much road
    /// before its end (the world's goal), m. Default 0.0 (anywhere after the
    /// intersection); the paper-shaped variant (`configs/paper/`) sets it so
    /// that reaching the goal takes seconds of driving.
    pub keep_lane_goal_room: f64,
    /// The share of KeepLane starts at the crossing: the ego has stopped, waited
    /// for priority and just entered the intersection (where a high level hands
    /// over from Wait), slow or from a standstill. Default 0.4.
    pub keep_lane_crossing: f64,
    /// A crossing start is taken up to this many steps after the ego entered the
    /// intersection (drawn uniformly), steps. Default 20 (2 s).
    pub keep_lane_crossing_steps: u32,
    /// The share of KeepLane starts at a standstill (a crossing start brakes to a
    /// stop in the intersection first): a high level may hand KeepLane a stopped
    /// ego, which must then drive off. Default 0.2.
    pub keep_lane_standstill: f64,
    /// The share of KeepLane's crossing starts that swerve for a few steps before
    /// the hand-over (a steering rate drawn and held for 3–6 steps): a
    /// learned Wait hands KeepLane over turned by up to 0.1 rad and 0.3–0.6 m off
    /// the lane's centre, and a KeepLane that only crossed centred swung off the
    /// road from there. Default 0.5.
    pub keep_lane_crossing_swerve: f64,
    /// ... that steering rate within ± this, rad/s. Default 0.2.
    pub keep_lane_crossing_swerve_rate: f64,
    /// The share of KeepLane and Follow starts (not those at the crossing) placed
    /// off the lane's centre and turned: a high level hands these options over
    /// where the previous run ended, which is off-centre by up to the success
    /// tolerances (`aps.centre_tolerance`, `aps.parallel_tolerance`) after a
    /// success; a policy that only ever started centred does not learn to come
    /// back, and drifts off the road over chained runs.
    /// Default 0.5.
    pub off_centre: f64,
    /// An off-centre start's lateral offset is drawn uniformly within ± this, m.
    /// Default 0.25 (`aps.centre_tolerance`: where a successful run may end; from
    /// farther off, even the programmed policy cannot centre within KeepLane's one
    /// second).
    pub off_centre_offset: f64,
    /// ... its heading and its steering angle within ± this, rad. Default 0.05
    /// (`aps.parallel_tolerance`).
    pub off_centre_heading: f64,
    /// Follow starts this far behind its leader at least (bumper to bumper), m.
    /// Default 4.0.
    pub follow_gap_min: f64,
    /// ... and at most, m. Default 20.0.
    pub follow_gap_max: f64,
    /// ChangeLane's smallest start speed, m/s (slower, the steering turns the car
    /// too slowly for a change within the timeout). Default 4.0.
    pub change_lane_min_speed: f64,
    /// ChangeLane starts with room for this many seconds of driving at its start
    /// speed before the stop region or the road's end, s. Default 4.0.
    pub change_lane_room: f64,
    /// Wait starts only if, when the ego has stopped, another vehicle is queued
    /// ahead of it or in the intersection (others queued or crossing), or
    /// (`two_way_stop`) the major road's gap is unsafe. Default true.
    pub wait_needs_traffic: bool,
    /// Longest drive to the stop before a Wait (or KeepLane crossing) start is
    /// given up, steps. Default 400.
    pub wait_approach_steps: u32,
    /// The share of Wait starts whose approach brakes at the full rate to halt
    /// anywhere in the stop region between its start and the stop point (drawn
    /// uniformly), not at the stop point: a
    /// learned Stop halts near the region's start, and a Wait that only ever
    /// started at the line drove off from there without first moving up to it.
    /// Default 0.5.
    pub wait_short_of_line: f64,
}

impl Default for OptionParams {
    fn default() -> Self {
        OptionParams {
            timeouts: Timeouts {
                keep_lane: 10,
                stop: 200,
                wait: 150,
                follow: 10,
                change_lane: 50,
            },
            rewards: LowLevelRewards {
                success: 1.0,
                failure: -1.0,
                additional_ltl: -1.0,
                speed: 0.02,
                lane: 0.2,
                heading: 1.0,
                change_lane_lane: 0.02,
                change_lane_heading: 0.02,
                comfort: 0.005,
                steering: 0.1,
                speed_margin: 1.0,
                keep_lane_speed: 0.2,
                over_speed: 2.0,
                generic: GenericPenalty::default(),
            },
            programmed: ProgrammedParams {
                lateral_gain: 0.15,
                heading_gain: 1.0,
                change_lane_max_steering: 0.15,
                change_lane_clearance: 4.0,
            },
            high_level: HighLevelParams {
                stop_lookahead: 1.5,
                stop_margin: 2.0,
                leader_lookahead: 2.0,
                slow_leader_fraction: 0.5,
                prefer_right_lane: true,
                change_lane_time: 5.0,
                change_lane_margin: 5.0,
            },
            high_level_rewards: HighLevelRewards {
                goal: 10.0,
                collision: -10.0,
                violation: -10.0,
                timeout: -5.0,
                additional_ltl: -1.0,
                progress: 1.0,
                time: -0.01,
            },
            starts: StartParams {
                attempts: 500,
                min_speed: 2.0,
                keep_lane_stop_distance: 10.0,
                keep_lane_goal_room: 0.0,
                keep_lane_crossing: 0.4,
                keep_lane_crossing_steps: 20,
                keep_lane_standstill: 0.2,
                keep_lane_crossing_swerve: 0.5,
                keep_lane_crossing_swerve_rate: 0.2,
                off_centre: 0.5,
                off_centre_offset: 0.25,
                off_centre_heading: 0.05,
                follow_gap_min: 4.0,
                follow_gap_max: 20.0,
                change_lane_min_speed: 4.0,
                change_lane_room: 4.0,
                wait_needs_traffic: true,
                wait_approach_steps: 400,
                wait_short_of_line: 0.5,
            },
        }
    }
}

macro_rules! nested_defaults {
    ($($ty:ident => $field:ident;)*) => {
        $(impl Default for $ty {
            fn default() -> Self {
                OptionParams::default().$field
            }
        })*
    };
}

// The nested structs take their defaults from `OptionParams::default`.
nested_defaults! {
    Timeouts => timeouts;
    LowLevelRewards => rewards;
    ProgrammedParams => programmed;
    HighLevelParams => high_level;
    HighLevelRewards => high_level_rewards;
    StartParams => starts;
}

/// A parameter out of range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("option parameter `{field}` = {value}: {expected}")]
pub struct ParamError {
    /// The field's path, e.g. `timeouts.stop`.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must be.
    pub expected: &'static str,
}

impl OptionParams {
    /// The constants a JSON object of named fields gives over the defaults (a
    /// hierarchy file's `params`), range-checked; the error names the field (an
    /// unknown one, or one out of range).
    pub fn from_json(text: &str) -> Result<OptionParams, String> {
        use wisemove_host::json::{from_object_str, ObjectError};
        let params: OptionParams = from_object_str(text).map_err(|e| match e {
            ObjectError::NotAnObject => "expected a JSON object of named fields".to_string(),
            ObjectError::Parse(e) => e.to_string(),
        })?;
        params.validate().map_err(|e| e.to_string())?;
        Ok(params)
    }

    /// Checks every value's range; the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        let check = |field, value: f64, ok: bool, expected| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(ParamError {
                    field,
                    value,
                    expected,
                })
            }
        };
        let t = &self.timeouts;
        for (field, v) in [
            ("timeouts.keep_lane", t.keep_lane),
            ("timeouts.stop", t.stop),
            ("timeouts.wait", t.wait),
            ("timeouts.follow", t.follow),
            ("timeouts.change_lane", t.change_lane),
        ] {
            check(field, f64::from(v), v >= 1, "must be at least 1 step")?;
        }
        let r = &self.rewards;
        for (field, v) in [
            ("rewards.success", r.success),
            ("rewards.failure", r.failure),
            ("rewards.additional_ltl", r.additional_ltl),
            ("high_level_rewards.goal", self.high_level_rewards.goal),
            (
                "high_level_rewards.collision",
                self.high_level_rewards.collision,
            ),
            (
                "high_level_rewards.violation",
                self.high_level_rewards.violation,
            ),
            (
                "high_level_rewards.timeout",
                self.high_level_rewards.timeout,
            ),
            (
                "high_level_rewards.additional_ltl",
                self.high_level_rewards.additional_ltl,
            ),
            (
                "high_level_rewards.progress",
                self.high_level_rewards.progress,
            ),
            ("high_level_rewards.time", self.high_level_rewards.time),
        ] {
            check(field, v, true, "must be finite")?;
        }
        for (field, v) in [
            ("rewards.speed", r.speed),
            ("rewards.lane", r.lane),
            ("rewards.heading", r.heading),
            ("rewards.change_lane_lane", r.change_lane_lane),
            ("rewards.change_lane_heading", r.change_lane_heading),
            ("rewards.comfort", r.comfort),
            ("rewards.steering", r.steering),
            ("rewards.generic.effort", r.generic.effort),
            ("rewards.generic.jerk", r.generic.jerk),
            ("rewards.generic.steering", r.generic.steering),
            ("rewards.generic.lane", r.generic.lane),
            ("rewards.generic.heading", r.generic.heading),
        ] {
            check(field, v, v >= 0.0, "must be non-negative")?;
        }
        let p = &self.programmed;
        for (field, v) in [
            ("programmed.lateral_gain", p.lateral_gain),
            ("programmed.heading_gain", p.heading_gain),
            ("programmed.change_lane_clearance", p.change_lane_clearance),
            ("high_level.stop_lookahead", self.high_level.stop_lookahead),
            ("high_level.stop_margin", self.high_level.stop_margin),
            (
                "high_level.leader_lookahead",
                self.high_level.leader_lookahead,
            ),
            (
                "high_level.slow_leader_fraction",
                self.high_level.slow_leader_fraction,
            ),
            (
                "high_level.change_lane_time",
                self.high_level.change_lane_time,
            ),
            (
                "high_level.change_lane_margin",
                self.high_level.change_lane_margin,
            ),
            ("rewards.speed_margin", r.speed_margin),
            ("rewards.keep_lane_speed", r.keep_lane_speed),
            ("rewards.over_speed", r.over_speed),
            ("starts.min_speed", self.starts.min_speed),
            (
                "starts.keep_lane_stop_distance",
                self.starts.keep_lane_stop_distance,
            ),
            (
                "starts.keep_lane_goal_room",
                self.starts.keep_lane_goal_room,
            ),
            ("starts.change_lane_room", self.starts.change_lane_room),
            (
                "starts.change_lane_min_speed",
                self.starts.change_lane_min_speed,
            ),
        ] {
            check(field, v, v >= 0.0, "must be non-negative")?;
        }
        check(
            "programmed.change_lane_max_steering",
            p.change_lane_max_steering,
            p.change_lane_max_steering > 0.0,
            "must be positive",
        )?;
        let s = &self.starts;
        check(
            "starts.attempts",
            f64::from(s.attempts),
            s.attempts >= 1,
            "must be at least 1",
        )?;
        for (field, v) in [
            ("starts.keep_lane_crossing", s.keep_lane_crossing),
            ("starts.keep_lane_standstill", s.keep_lane_standstill),
            (
                "starts.keep_lane_crossing_swerve",
                s.keep_lane_crossing_swerve,
            ),
            ("starts.off_centre", s.off_centre),
            ("starts.wait_short_of_line", s.wait_short_of_line),
        ] {
            check(
                field,
                v,
                (0.0..=1.0).contains(&v),
                "must be a probability in [0, 1]",
            )?;
        }
        for (field, v) in [
            ("starts.off_centre_offset", s.off_centre_offset),
            ("starts.off_centre_heading", s.off_centre_heading),
            (
                "starts.keep_lane_crossing_swerve_rate",
                s.keep_lane_crossing_swerve_rate,
            ),
        ] {
            check(field, v, v.is_finite() && v >= 0.0, "must be non-negative")?;
        }
        check(
            "starts.follow_gap_min",
            s.follow_gap_min,
            s.follow_gap_min > 0.0,
            "must be positive",
        )?;
        check(
            "starts.follow_gap_max",
            s.follow_gap_max,
            s.follow_gap_max >= s.follow_gap_min,
            "must be at least starts.follow_gap_min",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_partial_json_keeps_them() {
        OptionParams::default().validate().unwrap();
        let p: OptionParams = serde_json::from_str(r#"{"timeouts": {"stop": 7}}"#).unwrap();
        assert_eq!(p.timeouts.stop, 7);
        assert_eq!(p.timeouts.keep_lane, 10);
        let err = serde_json::from_str::<OptionParams>(r#"{"timeouts": {"stpo": 7}}"#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("stpo"), "{err}");
        let bad = OptionParams {
            timeouts: Timeouts {
                wait: 0,
                ..Timeouts::default()
            },
            ..OptionParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "timeouts.wait");
        // from_json: the same reading, range-checked, and only of an object
        assert_eq!(
            OptionParams::from_json(r#"{"timeouts": {"stop": 7}}"#).unwrap(),
            p
        );
        let err = OptionParams::from_json(r#"{"timeouts": {"wait": 0}}"#).unwrap_err();
        assert!(err.contains("timeouts.wait"), "{err}");
        let err = OptionParams::from_json(r#"{"timeouts": {"stpo": 7}}"#).unwrap_err();
        assert!(err.contains("stpo"), "{err}");
        let err = OptionParams::from_json("[]").unwrap_err();
        assert!(err.contains("object"), "{err}");
    }
}
