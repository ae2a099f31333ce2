//! The observation: a fixed-length f32 vector, every feature scaled to about [-1, 1].
//!
//! Layout ([`OBSERVATION_NAMES`] gives every index its name): first the
//! [`EGO_FEATURES`] ego features, then [`MAX_OTHERS`] slots of [`SLOT_FEATURES`]
//! features for the other vehicles, nearest first (centre to centre); absent slots
//! are all zero, with `present = 0`. Scales: distances along the road by the road's
//! `half_length` (goal distance by twice that), lateral offsets by half a lane (target
//! offset by a lane), angles by π (steering by its bound), speeds by the speed limit,
//! inputs by their bounds, gaps by `aps.ahead_horizon`, queue places by the queue's
//! capacity. Positions of others are relative to the ego's centre in world axes.

use crate::aps::Ap;
use crate::geometry::{wrap_angle, Route};
use crate::scenario::MAX_OTHERS;
use crate::world::World;

/// Number of ego features.
pub const EGO_FEATURES: usize = 22;
/// Number of features per other-vehicle slot.
pub const SLOT_FEATURES: usize = 10;
/// Length of the observation vector.
pub const OBSERVATION_LEN: usize = EGO_FEATURES + MAX_OTHERS * SLOT_FEATURES;

macro_rules! slot_names {
    ($($i:literal),*) => {
        [
            "ego_to_stop_region", "ego_to_entry", "ego_to_goal", "ego_lane_offset",
            "ego_target_offset", "ego_heading_error", "ego_speed", "ego_steering",
            "ego_acceleration", "ego_steering_rate", "ego_in_left_lane", "ego_target_is_left",
            "ego_in_stop_region", "ego_has_stopped_in_stop_region", "ego_in_intersection",
            "ego_has_entered_intersection", "ego_highest_priority", "ego_intersection_is_clear",
            "ego_veh_ahead", "ego_ahead_gap", "ego_ahead_relative_speed", "ego_queue_length",
            $(
                concat!("veh", $i, "_present"), concat!("veh", $i, "_dx"),
                concat!("veh", $i, "_dy"), concat!("veh", $i, "_speed"),
                concat!("veh", $i, "_heading_cos"), concat!("veh", $i, "_heading_sin"),
                concat!("veh", $i, "_on_vertical_road"), concat!("veh", $i, "_in_stop_region"),
                concat!("veh", $i, "_queue_place"), concat!("veh", $i, "_in_intersection"),
            )*
        ]
    };
}

/// The name of every feature, by index.
///
/// Ego: `ego_to_stop_region` (stop region start − front x), `ego_to_entry`
/// (intersection entry − front x), `ego_to_goal` (road end − centre x),
/// `ego_lane_offset` (centre y − centre line of the lane it is in),
/// `ego_target_offset` (centre y − target lane's centre line), `ego_heading_error`
/// (θ wrapped), `ego_speed`, `ego_steering` (ψ), `ego_acceleration` and
/// `ego_steering_rate` (the last applied input), then 0/1 flags: in left lane, target
/// lane is the left one, and the APs `in_stop_region`, `has_stopped_in_stop_region`,
/// `in_intersection`, `has_entered_intersection`, `highest_priority` (in the
/// `two_way_stop` world: `highest_priority and gap_is_safe`, the ego may go),
/// `intersection_is_clear`, `veh_ahead`; `ego_ahead_gap` (gap to the vehicle ahead,
/// 1 when none within the horizon), `ego_ahead_relative_speed` (its speed − ego's, 0
/// when none), `ego_queue_length` (vehicles queued at the stop).
///
/// Slot `vehK`: `present`, `dx`, `dy` (its centre − the ego's centre), `speed`,
/// `heading_cos`, `heading_sin` (of its heading − the ego's), `on_vertical_road`,
/// `in_stop_region`, `queue_place` ((place + 1)/capacity, 0 when not queued),
/// `in_intersection`. Both worlds use this layout; on the `two_way_stop` world's
/// major road `in_stop_region` and `queue_place` are always 0.
pub const OBSERVATION_NAMES: [&str; OBSERVATION_LEN] = slot_names!(0, 1, 2, 3, 4, 5);

/// One observation vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation(pub [f32; OBSERVATION_LEN]);

impl Default for Observation {
    fn default() -> Self {
        Observation([0.0; OBSERVATION_LEN])
    }
}

impl Observation {
    /// The features as a slice.
    pub fn as_slice(&self) -> &[f32] {
        &self.0
    }

    /// The feature called `name`.
    pub fn get(&self, name: &str) -> Option<f32> {
        OBSERVATION_NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| self.0[i])
    }
}

fn flag(on: bool) -> f32 {
    if on {
        1.0
    } else {
        0.0
    }
}

/// Builds the observation of the vehicles in the world's slots (the truth, or the
/// perceived list while the decision side is evaluated; APs already evaluated).
pub(crate) fn observe(w: &World) -> Observation {
    let sc = w.scenario();
    let road = w.road();
    let ego = w.ego();
    let body = w.ego_body();
    let half = road.half_length;
    let limit = sc.vehicle.speed_limit;
    let front = body.front().0;
    let lane_centre = road.lane_centre(road.lane_of(body.cy).unwrap_or(if body.cy > 0.0 {
        crate::geometry::Lane::Left
    } else {
        crate::geometry::Lane::Right
    }));
    let ap = |a: Ap| flag(w.aps.get(a.bit()));
    let ahead = w.leader.filter(|(_, l)| l.gap <= sc.aps.ahead_horizon);
    let capacity = (MAX_OTHERS + 1) as f64;
    let clip = |x: f64| x.clamp(-1.0, 1.0) as f32;

    let mut o = [0.0f32; OBSERVATION_LEN];
    let ego_features: [f32; EGO_FEATURES] = [
        clip((road.stop_region_start() - front) / half),
        clip((road.entry() - front) / half),
        clip((road.end() - body.cx) / (2.0 * half)),
        clip((body.cy - lane_centre) / (road.lane_width / 2.0)),
        clip((body.cy - road.lane_centre(w.target_lane())) / road.lane_width),
        (wrap_angle(ego.theta) / std::f64::consts::PI) as f32,
        clip(ego.v / limit),
        clip(ego.psi / sc.vehicle.max_steering),
        clip(w.last_action().acc / sc.vehicle.max_acceleration.max(sc.vehicle.max_braking)),
        clip(w.last_action().psi_dot / sc.vehicle.max_steering_rate),
        ap(Ap::InLeftLane),
        flag(w.target_lane() == crate::geometry::Lane::Left),
        ap(Ap::InStopRegion),
        ap(Ap::HasStoppedInStopRegion),
        ap(Ap::InIntersection),
        ap(Ap::HasEnteredIntersection),
        flag(w.aps.get(Ap::HighestPriority.bit()) && w.aps.get(Ap::GapIsSafe.bit())),
        ap(Ap::IntersectionIsClear),
        ap(Ap::VehAhead),
        ahead.map_or(1.0, |(_, l)| clip(l.gap / sc.aps.ahead_horizon)),
        ahead.map_or(0.0, |(_, l)| clip((l.speed - ego.v) / limit)),
        (w.queue.len() as f64 / capacity) as f32,
    ];
    o[..EGO_FEATURES].copy_from_slice(&ego_features);

    // others, nearest first (insertion sort over at most six)
    let others = w.slot_others();
    let mut order = [(0.0f64, 0usize); MAX_OTHERS];
    for (i, f) in w.slot_facts().iter().enumerate() {
        let d2 = (f.body.cx - body.cx).powi(2) + (f.body.cy - body.cy).powi(2);
        let mut j = i;
        while j > 0 && order[j - 1].0 > d2 {
            order[j] = order[j - 1];
            j -= 1;
        }
        order[j] = (d2, i);
    }
    for (slot, &(_, i)) in order[..others.len()].iter().enumerate() {
        let v = &others[i];
        let f = &w.slot_facts()[i];
        // heading relative to the ego's: cos(θo − θe), sin(θo − θe) from the unit axes
        let (co, so) = f.body.axis;
        let (ce, se) = body.axis;
        let (cos, sin) = (co * ce + so * se, so * ce - co * se);
        let place = w
            .queue
            .position(v.id)
            .map_or(0.0, |p| (p + 1) as f64 / capacity);
        let features: [f32; SLOT_FEATURES] = [
            1.0,
            clip((f.body.cx - body.cx) / half),
            clip((f.body.cy - body.cy) / half),
            clip(v.state.v / limit),
            cos as f32,
            sin as f32,
            flag(v.route == Route::Vertical),
            flag(f.in_stop_region),
            place as f32,
            flag(f.in_intersection),
        ];
        let at = EGO_FEATURES + slot * SLOT_FEATURES;
        o[at..at + SLOT_FEATURES].copy_from_slice(&features);
    }
    Observation(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_cover_the_vector() {
        let mut names: Vec<&str> = OBSERVATION_NAMES.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), OBSERVATION_LEN);
        assert_eq!(OBSERVATION_NAMES[EGO_FEATURES], "veh0_present");
        assert_eq!(
            OBSERVATION_NAMES[OBSERVATION_LEN - 1],
            "veh5_in_intersection"
        );
    }
}
