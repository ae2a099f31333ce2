//! What the planning tests share: a reckless low-level policy, the scene it
//! crashes in, and twin worlds that differ only in what a planner must not see.
#![allow(dead_code)]

use wisemove_options::{execute_option, Hierarchy, LowLevelPolicy};
use wisemove_worlds::{state_in_lane, Action, DriverKind, Lane, Placement, Route, Scenario, World};

/// A reckless low-level policy: full throttle, straight ahead.
pub struct FullThrottle;

impl LowLevelPolicy for FullThrottle {
    fn act(&self, _world: &World, _obs: &[f32]) -> Action {
        Action {
            acc: 10.0,
            psi_dot: 0.0,
        }
    }
}

/// The ego at 6 m/s in the right lane, about 4.5 m (bumper to bumper) behind a
/// slow vehicle.
pub fn slow_vehicle_ahead() -> World {
    let sc = Scenario::default();
    let ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, -35.0, 6.0);
    let ahead = Placement {
        state: state_in_lane(&sc, Route::Horizontal, Lane::Right, -28.0, 1.0),
        route: Route::Horizontal,
        driver: DriverKind::Passive,
    };
    World::with_state(sc, ego, &[ahead], 3).unwrap()
}

/// The episode of `seed` driven by `h`'s high level until the ego has stopped in
/// the stop region (where the other drivers' hidden intentions matter most), and
/// a twin of that world re-seeded so its drivers have other hidden intentions and
/// other future draws; whether the twins' hidden state differs. `None` when the
/// episode ended first.
pub fn twins_at_the_stop(h: &Hierarchy, seed: u64) -> Option<(World, World, bool)> {
    let mut real = World::new(Scenario::default()).unwrap();
    real.reset(seed);
    while !real.is_over() && !real.ap(wisemove_worlds::Ap::HasStoppedInStopRegion) {
        let available = h.available(&real);
        let kind = h
            .high
            .choose(&real, available, real.observation().as_slice());
        execute_option(h, &mut real, kind, |_, _| {}).unwrap();
    }
    if real.is_over() {
        return None;
    }
    let mut twin = real.clone();
    twin.reseed(0xD1FF_E4E7);
    assert_eq!(real.observation(), twin.observation());
    let differs = real
        .others()
        .iter()
        .zip(twin.others())
        .any(|(x, y)| x.memory != y.memory);
    Some((real, twin, differs))
}
