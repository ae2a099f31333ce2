//! The option observation: a fixed-size view of the world's observation, the same
//! length for every option ([`OPTION_OBS_LEN`], the world's `OBSERVATION_LEN`), so
//! that every low-level learner sees one layout ([`OPTION_OBSERVATION_NAMES`] names
//! each index: the world's `OBSERVATION_NAMES`, but for one slot, below).
//!
//! Each option sees the features its manoeuvre depends on; the others are zeroed:
//! KeepLane, Follow and ChangeLane do not see the all-way stop's priority and queue
//! (`ego_highest_priority`, `ego_intersection_is_clear`, `ego_queue_length`,
//! `vehK_queue_place`); Stop and Wait see everything else. No option sees the last
//! applied input (`ego_acceleration`, `ego_steering_rate`): it is not part of the
//! state, and it is always zero at an option's own starts (a placed ego) but
//! whatever the previous option applied when a high level hands over, so a policy
//! that read it would meet inputs in the hierarchy it never saw in training.
//!
//! The slot of `ego_acceleration`, which no option reads, carries an option-level
//! feature instead: `ego_way_is_clear`, the AP `way_is_clear` (1 when no crossing
//! driver is in the intersection or moving off its stop line), seen by Wait only.
//! `ego_intersection_is_clear` says nothing of a driver that jumps its priority
//! until that driver is in the intersection; a learned Wait that saw only it drove
//! off from the line into such a driver, and that was most of the collisions of
//! the learned hierarchy with MCTS (docs/learners.md, "Eighth round"). Reusing the
//! slot keeps the layout's length, so the policies of the other options load and
//! act as before.
//!
//! One feature is magnified: `ego_heading_error` is θ/π in the world's observation,
//! so the heading tolerance of a finished manoeuvre (`aps.parallel_tolerance`, 0.05
//! rad) is 0.016 of the input range. Every option sees it times [`HEADING_GAIN`],
//! clipped to [-1, 1] (saturating at π/8 rad, beyond any heading a lane manoeuvre
//! needs): learned policies ended their runs turned by 0.05–0.25 rad, which they
//! could hardly see.

use std::sync::OnceLock;

use wisemove_worlds::{Ap, World, OBSERVATION_LEN, OBSERVATION_NAMES};

use crate::kind::{OptionKind, OPTION_COUNT};

/// Length of every option's observation.
pub const OPTION_OBS_LEN: usize = OBSERVATION_LEN;

/// One option observation.
pub type OptionObs = [f32; OPTION_OBS_LEN];

/// The world feature whose slot carries `ego_way_is_clear` in the option view.
const WAY_IS_CLEAR_SLOT_OF: &str = "ego_acceleration";

/// The name of every feature of the option view, by index: the world's
/// `OBSERVATION_NAMES` with `ego_acceleration` replaced by `ego_way_is_clear`.
pub static OPTION_OBSERVATION_NAMES: [&str; OPTION_OBS_LEN] = {
    let mut names = OBSERVATION_NAMES;
    names[WAY_IS_CLEAR_INDEX] = "ego_way_is_clear";
    names
};

/// Index of `ego_way_is_clear` in the option view (a constant: the search runs
/// at compile time, not on every observation).
const WAY_IS_CLEAR_INDEX: usize = way_is_clear_index();

/// Finds [`WAY_IS_CLEAR_INDEX`].
const fn way_is_clear_index() -> usize {
    let mut i = 0;
    while i < OBSERVATION_LEN {
        if const_str_eq(OBSERVATION_NAMES[i], WAY_IS_CLEAR_SLOT_OF) {
            return i;
        }
        i += 1;
    }
    panic!("the world's observation has an ego_acceleration feature")
}

/// `a == b`, in a constant context.
const fn const_str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// Factor on the world's `ego_heading_error` feature (θ/π) in every option's view;
/// the product is clipped to [-1, 1].
pub const HEADING_GAIN: f32 = 8.0;

/// Whether the option-view feature `name` is hidden from `kind`.
fn hidden(kind: OptionKind, name: &str) -> bool {
    let priority = matches!(
        name,
        "ego_highest_priority" | "ego_intersection_is_clear" | "ego_queue_length"
    ) || name.ends_with("_queue_place");
    // The last applied input is not part of the state (the dynamics and the reward
    // need only the state and the new input), and it differs between an option's own
    // starts (placed: none) and a hand-over (whatever the previous option applied).
    // (`ego_acceleration`'s slot carries `ego_way_is_clear` in this view)
    if name == "ego_steering_rate" {
        return true;
    }
    if name == "ego_way_is_clear" {
        return kind != OptionKind::Wait;
    }
    match kind {
        OptionKind::KeepLane | OptionKind::Follow | OptionKind::ChangeLane => priority,
        OptionKind::Stop | OptionKind::Wait => false,
    }
}

/// Index of `ego_heading_error` in the observation.
fn heading_index() -> usize {
    OBSERVATION_NAMES
        .iter()
        .position(|n| *n == "ego_heading_error")
        .expect("the world's observation has a heading error")
}

/// Per option and feature: 0 for a hidden feature, [`HEADING_GAIN`] for the heading
/// error, 1 for the others.
fn masks() -> &'static [[f32; OPTION_OBS_LEN]; OPTION_COUNT] {
    static MASKS: OnceLock<[[f32; OPTION_OBS_LEN]; OPTION_COUNT]> = OnceLock::new();
    MASKS.get_or_init(|| {
        let mut m = [[1.0; OPTION_OBS_LEN]; OPTION_COUNT];
        for kind in OptionKind::ALL {
            for (i, name) in OPTION_OBSERVATION_NAMES.iter().enumerate() {
                if hidden(kind, name) {
                    m[kind.index()][i] = 0.0;
                }
            }
            m[kind.index()][heading_index()] = HEADING_GAIN;
        }
        m
    })
}

/// Writes `kind`'s view of the world's current observation into `out`.
pub fn observe_into(kind: OptionKind, world: &World, out: &mut OptionObs) {
    let mask = &masks()[kind.index()];
    for ((o, x), m) in out.iter_mut().zip(world.observation().as_slice()).zip(mask) {
        *o = x * m;
    }
    let h = heading_index();
    out[h] = out[h].clamp(-1.0, 1.0);
    let c = WAY_IS_CLEAR_INDEX;
    out[c] = if world.ap(Ap::WayIsClear) {
        mask[c]
    } else {
        0.0
    };
}

/// `kind`'s view of the world's current observation.
pub fn observe(kind: OptionKind, world: &World) -> OptionObs {
    let mut out = [0.0; OPTION_OBS_LEN];
    observe_into(kind, world, &mut out);
    out
}

/// Whether feature `index` is visible to `kind`.
pub fn is_visible(kind: OptionKind, index: usize) -> bool {
    masks()[kind.index()].get(index).is_some_and(|m| *m != 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wisemove_worlds::{state_in_lane, Lane, Route, Scenario};

    fn world_turned_by(dtheta: f64) -> World {
        let sc = Scenario::default();
        let mut world = World::new(sc.clone()).unwrap();
        let start = -world.road().half_length;
        let mut ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, start + 20.0, 5.0);
        ego.theta += dtheta;
        world.place(ego, &[], 0).unwrap();
        world
    }

    #[test]
    fn the_heading_error_is_magnified_and_clipped_the_rest_copied_or_hidden() {
        let h = heading_index();
        for (dtheta, expected) in [
            (0.05f64, 0.05 / std::f64::consts::PI * 8.0),
            (1.0, 1.0),
            (-1.0, -1.0),
        ] {
            let world = world_turned_by(dtheta);
            let raw = world.observation().as_slice();
            for kind in OptionKind::ALL {
                let obs = observe(kind, &world);
                assert!(
                    (f64::from(obs[h]) - expected).abs() < 1e-5,
                    "{kind} {dtheta}: {}",
                    obs[h]
                );
                for (i, (o, x)) in obs.iter().zip(raw).enumerate() {
                    if i == h || i == WAY_IS_CLEAR_INDEX {
                        continue;
                    }
                    let want = if is_visible(kind, i) { *x } else { 0.0 };
                    assert_eq!(*o, want, "{kind} feature {}", OBSERVATION_NAMES[i]);
                }
            }
        }
        assert!(
            !is_visible(OptionKind::Follow, 16) || OBSERVATION_NAMES[16] != "ego_highest_priority"
        );
    }

    #[test]
    fn the_way_is_clear_flag_takes_the_acceleration_slot_and_only_wait_sees_it() {
        let c = WAY_IS_CLEAR_INDEX;
        assert_eq!(OBSERVATION_NAMES[c], "ego_acceleration");
        assert_eq!(OPTION_OBSERVATION_NAMES[c], "ego_way_is_clear");
        for (i, (a, b)) in OBSERVATION_NAMES
            .iter()
            .zip(OPTION_OBSERVATION_NAMES.iter())
            .enumerate()
        {
            assert!(i == c || a == b, "{i}: {a} against {b}");
        }
        // an empty road is clear; a crossing driver in the intersection is not
        let clear = world_turned_by(0.0);
        assert!(clear.ap(Ap::WayIsClear));
        for kind in OptionKind::ALL {
            let want = if kind == OptionKind::Wait { 1.0 } else { 0.0 };
            assert_eq!(observe(kind, &clear)[c], want, "{kind}");
        }
        let mut sc = Scenario::default();
        sc.traffic.arrival_rate = 0.0;
        let mut blocked = World::new(sc.clone()).unwrap();
        let road = *blocked.road();
        let ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, road.entry() - 6.0, 0.0);
        let crossing = wisemove_worlds::Placement {
            state: state_in_lane(&sc, Route::Vertical, Lane::Right, road.entry() + 3.0, 3.0),
            route: Route::Vertical,
            driver: wisemove_worlds::DriverKind::Aggressive,
        };
        blocked.place(ego, &[crossing], 0).unwrap();
        assert!(!blocked.ap(Ap::WayIsClear));
        for kind in OptionKind::ALL {
            assert_eq!(observe(kind, &blocked)[c], 0.0, "{kind}");
        }
    }

    #[test]
    fn no_option_sees_the_last_input_so_a_hand_over_looks_like_a_start() {
        let index = |name: &str| OBSERVATION_NAMES.iter().position(|n| *n == name).unwrap();
        for kind in OptionKind::ALL {
            assert!(!is_visible(kind, index("ego_steering_rate")), "{kind}");
            assert!(is_visible(kind, index("ego_speed")), "{kind}");
        }
        // a world stepped with some input, and the same state placed afresh (input
        // zero), look the same to every option
        let mut sc = Scenario::default();
        sc.traffic.arrival_rate = 0.0;
        let mut stepped = World::new(sc.clone()).unwrap();
        let start = -stepped.road().half_length;
        let ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, start + 20.0, 5.0);
        stepped.place(ego, &[], 0).unwrap();
        stepped
            .step(wisemove_worlds::Action {
                acc: 1.5,
                psi_dot: 0.2,
            })
            .unwrap();
        let mut placed = World::new(sc).unwrap();
        placed.place(*stepped.ego(), &[], 0).unwrap();
        assert_ne!(
            stepped.observation().as_slice(),
            placed.observation().as_slice()
        );
        for kind in OptionKind::ALL {
            assert_eq!(observe(kind, &stepped), observe(kind, &placed), "{kind}");
        }
    }
}
