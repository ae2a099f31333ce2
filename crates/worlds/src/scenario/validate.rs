//! The range checks of a scenario ([`Scenario::validate`]): every value, with
//! the error naming its field.

use std::f64::consts::PI;

use super::{FollowerParams, Scenario, ScenarioBlock, ScenarioError, MAX_OTHERS};

impl Scenario {
    /// Checks every value's range; the error names the field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        fn check(
            field: &'static str,
            value: f64,
            ok: bool,
            reason: &'static str,
        ) -> Result<(), ScenarioError> {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(ScenarioError::Invalid {
                    field,
                    value,
                    reason,
                })
            }
        }
        fn positive(field: &'static str, v: f64) -> Result<(), ScenarioError> {
            check(field, v, v > 0.0, "must be a positive finite number")
        }
        fn non_negative(field: &'static str, v: f64) -> Result<(), ScenarioError> {
            check(field, v, v >= 0.0, "must be a non-negative finite number")
        }
        fn probability(field: &'static str, v: f64) -> Result<(), ScenarioError> {
            check(
                field,
                v,
                (0.0..=1.0).contains(&v),
                "must be a probability in [0, 1]",
            )
        }
        fn follower(prefix: Prefix, f: &FollowerParams, s: &Scenario) -> Result<(), ScenarioError> {
            check(
                prefix.speed_fraction,
                f.speed_fraction,
                f.speed_fraction > 0.0 && f.speed_fraction <= 1.0,
                "must be in (0, 1]",
            )?;
            non_negative(prefix.min_gap, f.min_gap)?;
            check(
                prefix.planned_braking,
                f.planned_braking,
                f.planned_braking > 0.0 && f.planned_braking <= s.vehicle.max_braking,
                "must be positive and at most vehicle.max_braking",
            )?;
            check(
                prefix.max_acceleration,
                f.max_acceleration,
                f.max_acceleration > 0.0 && f.max_acceleration <= s.vehicle.max_acceleration,
                "must be positive and at most vehicle.max_acceleration",
            )?;
            non_negative(prefix.headway, f.headway)?;
            check(
                prefix.stop_margin,
                f.stop_margin,
                f.stop_margin >= 0.0 && f.stop_margin < s.road.stop_region_length,
                "must be in [0, road.stop_region_length)",
            )?;
            non_negative(prefix.stop_wait, f.stop_wait)?;
            non_negative(prefix.creep_speed, f.creep_speed)
        }
        struct Prefix {
            speed_fraction: &'static str,
            min_gap: &'static str,
            planned_braking: &'static str,
            max_acceleration: &'static str,
            headway: &'static str,
            stop_margin: &'static str,
            stop_wait: &'static str,
            creep_speed: &'static str,
        }
        macro_rules! prefix {
            ($p:literal) => {
                Prefix {
                    speed_fraction: concat!($p, ".speed_fraction"),
                    min_gap: concat!($p, ".min_gap"),
                    planned_braking: concat!($p, ".planned_braking"),
                    max_acceleration: concat!($p, ".max_acceleration"),
                    headway: concat!($p, ".headway"),
                    stop_margin: concat!($p, ".stop_margin"),
                    stop_wait: concat!($p, ".stop_wait"),
                    creep_speed: concat!($p, ".creep_speed"),
                }
            };
        }

        positive("dt", self.dt)?;
        self.perception.validate(self)?;
        if let Some(block) = ScenarioBlock::of_other_worlds(self.world).find(|b| b.is_in(self)) {
            return Err(block.misplaced_in(self.world, false));
        }
        if let Some(g) = &self.gap {
            positive("gap.time_margin", g.time_margin)?;
            check(
                "gap.impatient_time_margin",
                g.impatient_time_margin,
                g.impatient_time_margin > 0.0 && g.impatient_time_margin <= g.time_margin,
                "must be positive and at most gap.time_margin",
            )?;
            check(
                "gap.ego_acceleration",
                g.ego_acceleration,
                g.ego_acceleration > 0.0 && g.ego_acceleration <= self.vehicle.max_acceleration,
                "must be positive and at most vehicle.max_acceleration",
            )?;
            check(
                "gap.major_arrival_rate",
                g.major_arrival_rate,
                g.major_arrival_rate >= 0.0 && g.major_arrival_rate * self.dt <= 1.0,
                "must be in [0, 1/dt]",
            )?;
        }
        check(
            "max_steps",
            self.max_steps as f64,
            self.max_steps > 0,
            "must be at least 1",
        )?;
        let r = &self.road;
        positive("road.lane_width", r.lane_width)?;
        positive("road.stop_region_length", r.stop_region_length)?;
        check(
            "road.half_length",
            r.half_length,
            r.half_length > 2.0 * r.lane_width + r.stop_region_length,
            "must exceed the intersection half-size (one road width) plus the stop region",
        )?;
        let v = &self.vehicle;
        positive("vehicle.wheelbase", v.wheelbase)?;
        positive("vehicle.length", v.length)?;
        check(
            "vehicle.width",
            v.width,
            v.width > 0.0 && v.width < r.lane_width,
            "must be positive and narrower than a lane",
        )?;
        positive("vehicle.speed_limit", v.speed_limit)?;
        positive("vehicle.max_acceleration", v.max_acceleration)?;
        positive("vehicle.max_braking", v.max_braking)?;
        positive("vehicle.max_steering_rate", v.max_steering_rate)?;
        check(
            "vehicle.max_steering",
            v.max_steering,
            v.max_steering > 0.0 && v.max_steering < PI / 2.0,
            "must be in (0, π/2)",
        )?;
        let t = &self.traffic;
        check(
            "traffic.max_others",
            t.max_others as f64,
            t.max_others <= MAX_OTHERS,
            "must be at most 6",
        )?;
        check(
            "traffic.min_others",
            t.min_others as f64,
            t.min_others <= t.max_others,
            "must be at most traffic.max_others",
        )?;
        probability("traffic.horizontal_probability", t.horizontal_probability)?;
        let road_start = -r.half_length + v.length;
        let stop_start = -self.intersection_half() - r.stop_region_length;
        check(
            "traffic.front_min",
            t.front_min,
            t.front_min >= road_start,
            "must leave the whole body on the road",
        )?;
        check(
            "traffic.front_max",
            t.front_max,
            t.front_max >= t.front_min && t.front_max <= stop_start,
            "must be at least traffic.front_min and at most the stop region's start",
        )?;
        non_negative("traffic.min_start_gap", t.min_start_gap)?;
        non_negative("traffic.arrival_rate", t.arrival_rate)?;
        check(
            "traffic.arrival_rate",
            t.arrival_rate,
            t.arrival_rate * self.dt <= 1.0,
            "must be at most 1/dt (one arrival per road and step)",
        )?;
        probability("traffic.slow_leader_probability", t.slow_leader_probability)?;
        check(
            "traffic.slow_speed_min",
            t.slow_speed_min,
            t.slow_speed_min > 0.0 && t.slow_speed_min <= 1.0,
            "must be in (0, 1]",
        )?;
        check(
            "traffic.slow_speed_max",
            t.slow_speed_max,
            t.slow_speed_max >= t.slow_speed_min && t.slow_speed_max <= 1.0,
            "must be in [traffic.slow_speed_min, 1]",
        )?;
        non_negative("traffic.slow_leader_min_gap", t.slow_leader_min_gap)?;
        let e = &self.ego;
        check(
            "ego.front_min",
            e.front_min,
            e.front_min >= road_start,
            "must leave the whole body on the road",
        )?;
        check(
            "ego.front_max",
            e.front_max,
            e.front_max >= e.front_min && e.front_max <= stop_start,
            "must be at least ego.front_min and at most the stop region's start",
        )?;
        probability("ego.left_lane_probability", e.left_lane_probability)?;
        let d = &self.drivers;
        follower(prefix!("drivers.aggressive"), &d.aggressive, self)?;
        follower(prefix!("drivers.passive"), &d.passive, self)?;
        follower(prefix!("drivers.random.base"), &d.random.base, self)?;
        follower(prefix!("drivers.ego.follower"), &d.ego.follower, self)?;
        check(
            "drivers.random.min_speed_fraction",
            d.random.min_speed_fraction,
            d.random.min_speed_fraction > 0.0 && d.random.min_speed_fraction <= 1.0,
            "must be in (0, 1]",
        )?;
        probability(
            "drivers.random.redraw_probability",
            d.random.redraw_probability,
        )?;
        non_negative("drivers.random.max_extra_wait", d.random.max_extra_wait)?;
        non_negative("drivers.ego.lateral_gain", d.ego.lateral_gain)?;
        let u = &d.uncertainty;
        non_negative(
            "drivers.uncertainty.reaction_delay_min",
            u.reaction_delay_min,
        )?;
        check(
            "drivers.uncertainty.reaction_delay_max",
            u.reaction_delay_max,
            u.reaction_delay_max >= u.reaction_delay_min,
            "must be at least drivers.uncertainty.reaction_delay_min",
        )?;
        non_negative("drivers.uncertainty.stop_duration_min", u.stop_duration_min)?;
        check(
            "drivers.uncertainty.stop_duration_max",
            u.stop_duration_max,
            u.stop_duration_max >= u.stop_duration_min,
            "must be at least drivers.uncertainty.stop_duration_min",
        )?;
        check(
            "drivers.uncertainty.speed_spread",
            u.speed_spread,
            (0.0..1.0).contains(&u.speed_spread),
            "must be in [0, 1)",
        )?;
        non_negative(
            "drivers.uncertainty.acceleration_noise",
            u.acceleration_noise,
        )?;
        probability(
            "drivers.uncertainty.priority_jump_probability",
            u.priority_jump_probability,
        )?;
        non_negative("drivers.ego.heading_gain", d.ego.heading_gain)?;
        let a = &self.aps;
        non_negative("aps.stopped_speed", a.stopped_speed)?;
        positive("aps.close_braking", a.close_braking)?;
        non_negative("aps.close_margin", a.close_margin)?;
        non_negative("aps.ahead_horizon", a.ahead_horizon)?;
        non_negative("aps.too_close_gap", a.too_close_gap)?;
        non_negative("aps.too_close_headway", a.too_close_headway)?;
        non_negative("aps.speed_tolerance", a.speed_tolerance)?;
        non_negative("aps.parallel_tolerance", a.parallel_tolerance)?;
        non_negative("aps.centre_tolerance", a.centre_tolerance)?;
        check(
            "aps.wrong_way_angle",
            a.wrong_way_angle,
            a.wrong_way_angle > 0.0 && a.wrong_way_angle <= PI,
            "must be in (0, π]",
        )?;
        check(
            "rules.violation_reward",
            self.rules.violation_reward,
            true,
            "must be finite",
        )?;
        check(
            "rewards.success",
            self.rewards.success,
            true,
            "must be finite",
        )?;
        check(
            "rewards.collision",
            self.rewards.collision,
            true,
            "must be finite",
        )?;
        check(
            "rewards.timeout",
            self.rewards.timeout,
            true,
            "must be finite",
        )?;
        check(
            "rewards.per_step",
            self.rewards.per_step,
            true,
            "must be finite",
        )?;
        non_negative("costs.collision", self.costs.collision)?;
        crate::rules::check_rules(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_out_of_range_value_is_an_error_naming_the_field() {
        let err = Scenario::from_json(r#"{"traffic": {"max_others": 7}}"#).unwrap_err();
        assert!(err.to_string().contains("traffic.max_others"), "{err}");
        let err = Scenario::from_json(r#"{"drivers": {"passive": {"planned_braking": 3.0}}}"#)
            .unwrap_err();
        assert!(
            err.to_string().contains("drivers.passive.planned_braking"),
            "{err}"
        );
        let err = Scenario::from_json(r#"{"dt": -0.1}"#).unwrap_err();
        assert!(err.to_string().contains("`dt`"), "{err}");
        for (json, field) in [
            (
                r#"{"traffic": {"arrival_rate": -1}}"#,
                "traffic.arrival_rate",
            ),
            (
                r#"{"traffic": {"arrival_rate": 20}}"#,
                "traffic.arrival_rate",
            ),
            (
                r#"{"traffic": {"slow_speed_min": 0.5, "slow_speed_max": 0.3}}"#,
                "traffic.slow_speed_max",
            ),
            (
                r#"{"drivers": {"uncertainty": {"reaction_delay_min": 2, "reaction_delay_max": 1}}}"#,
                "drivers.uncertainty.reaction_delay_max",
            ),
            (
                r#"{"drivers": {"uncertainty": {"priority_jump_probability": 1.5}}}"#,
                "drivers.uncertainty.priority_jump_probability",
            ),
            (
                r#"{"drivers": {"uncertainty": {"speed_spread": 1.0}}}"#,
                "drivers.uncertainty.speed_spread",
            ),
        ] {
            let err = Scenario::from_json(json).unwrap_err().to_string();
            assert!(err.contains(field), "{json}: {err}");
        }
    }
}
