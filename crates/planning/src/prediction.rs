//! What the planners simulate: [`Predictor`], the world copies of a prediction
//! model ([`PredictionModel`]; `wisemove_worlds::belief` says what each knows).
//!
//! Under `oracle` a copy is the true world, cloned and re-seeded. Under `believed`
//! and `constant_velocity` it is rebuilt by [`believed_world`] from what the ego
//! observes ([`World::observed`]) and the prediction scenario: the ego's side of
//! the true scenario, the other road users' side of the believed scenario (the
//! world's default scenario unless a `believed_scenario` is given). The prediction
//! scenario is made once per true scenario and kept. Under `believed` and
//! `constant_velocity` the stretches of lane the ego cannot see are found once per
//! state and filled in every copy (`believed_world`); `believed_seen_only` leaves
//! them empty.

use std::sync::Arc;

use wisemove_worlds::perception::{unseen_stretches, UnseenStretch};
use wisemove_worlds::{believed_world, prediction_scenario, PredictionModel, Scenario, World};

/// The world copies a planner simulates; see the module docs.
#[derive(Clone, Debug)]
pub struct Predictor {
    model: PredictionModel,
    /// The believed scenario given; `None`: the world's default scenario.
    belief: Option<Arc<Scenario>>,
    /// The last true scenario seen and its prediction scenario.
    cache: Option<(Arc<Scenario>, Arc<Scenario>)>,
    /// Copies made so far.
    made: u64,
    /// The stretches out of the ego's sight for the last state copied: the
    /// state's key (episode seed, step, ego position) and the stretches.
    unseen: Option<(StateKey, Vec<UnseenStretch>)>,
}

/// Which state of which episode: its seed, its step and the ego's position (as
/// bits), enough to tell two states apart within a run.
type StateKey = (u64, u32, u64, u64);

impl Predictor {
    /// A predictor of `model`, believing `belief` (or the world's default scenario)
    /// of the other road users.
    pub fn new(model: PredictionModel, belief: Option<Scenario>) -> Predictor {
        Predictor {
            model,
            belief: belief.map(Arc::new),
            cache: None,
            made: 0,
            unseen: None,
        }
    }

    /// Its model.
    pub fn model(&self) -> PredictionModel {
        self.model
    }

    /// A world to simulate from `world`'s current state, its hidden rest drawn
    /// with `seed`; `world` is not changed.
    pub fn copy(&mut self, world: &World, seed: u64) -> World {
        self.made += 1;
        if self.model == PredictionModel::Oracle {
            let mut copy = world.clone();
            copy.reseed(seed);
            return copy;
        }
        let scenario = self.scenario_for(world);
        if !self.model.fills_unseen() || world.perceives_perfectly() {
            return believed_world(world.observed(), &scenario, seed, &[]);
        }
        let ego = world.ego();
        let key = (
            world.seed(),
            world.step_count(),
            ego.x.to_bits(),
            ego.y.to_bits(),
        );
        if self.unseen.as_ref().is_none_or(|(k, _)| *k != key) {
            let sensor = scenario.perception.sensor(world.ego_body());
            let stretches = unseen_stretches(&scenario, world.road(), sensor);
            self.unseen = Some((key, stretches));
        }
        let unseen = &self.unseen.as_ref().expect("just set").1;
        believed_world(world.observed(), &scenario, seed, unseen)
    }

    /// How many copies it has made (benchmarks weigh the cost of building them).
    pub fn copies_made(&self) -> u64 {
        self.made
    }

    /// The prediction scenario for `world`'s true scenario.
    fn scenario_for(&mut self, world: &World) -> Arc<Scenario> {
        let known = world.shared_scenario();
        if let Some((k, p)) = &self.cache {
            if Arc::ptr_eq(k, known) {
                return Arc::clone(p);
            }
        }
        let default;
        let belief = match &self.belief {
            Some(b) => &**b,
            None => {
                default = Scenario::for_world(known.world);
                &default
            }
        };
        let p = Arc::new(prediction_scenario(known, belief, self.model));
        self.cache = Some((Arc::clone(known), Arc::clone(&p)));
        p
    }
}
