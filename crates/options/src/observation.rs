//! The option observation: a fixed-size view of the world's observation, the same
//! length for every option ([`OPTION_OBS_LEN`], the world's `OBSERVATION_LEN`), so
//! that every low-level learner sees one layout (`wisemove_worlds::OBSERVATION_NAMES`
//! names each index).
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
//! One feature is magnified: `ego_heading_error` is θ/π in the world's observation,
//! so the heading tolerance of a finished manoeuvre (`aps.parallel_tolerance`, 0.05
//! rad) is 0.016 of the input range. Every option sees it times [`HEADING_GAIN`],
//! clipped to [-1, 1] (saturating at π/8 rad, beyond any heading a lane manoeuvre
//! needs): learned policies ended their runs turned by 0.05–0.25 rad, which they
//! could hardly see.

use std::sync::OnceLock;

use wisemove_worlds::{World, OBSERVATION_LEN, OBSERVATION_NAMES};

use crate::kind::{OptionKind, OPTION_COUNT};

/// Length of every option's observation.
pub const OPTION_OBS_LEN: usize = OBSERVATION_LEN;

/// One option observation.
pub type OptionObs = [f32; OPTION_OBS_LEN];

/// Factor on the world's `ego_heading_error` feature (θ/π) in every option's view;
/// the product is clipped to [-1, 1].
pub const HEADING_GAIN: f32 = 8.0;

/// Whether the world feature `name` is hidden from `kind`.
fn hidden(kind: OptionKind, name: &str) -> bool {
    let priority = matches!(
        name,
        "ego_highest_priority" | "ego_intersection_is_clear" | "ego_queue_length"
    ) || name.ends_with("_queue_place");
    // The last applied input is not part of the state (the dynamics and the reward
    // need only the state and the new input), and it differs between an option's own
    // starts (placed: none) and a hand-over (whatever the previous option applied).
    if matches!(name, "ego_acceleration" | "ego_steering_rate") {
        return true;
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
            for (i, name) in OBSERVATION_NAMES.iter().enumerate() {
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
                    if i == h {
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
    fn no_option_sees_the_last_input_so_a_hand_over_looks_like_a_start() {
        let index = |name: &str| OBSERVATION_NAMES.iter().position(|n| *n == name).unwrap();
        for kind in OptionKind::ALL {
            assert!(!is_visible(kind, index("ego_acceleration")), "{kind}");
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
