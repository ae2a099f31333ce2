//! The policy interfaces: low-level (an option's controller) and high-level (which
//! option to run next). Programmed policies use the world; learned ones (in
//! `wisemove-backends`) use the observation.

use wisemove_worlds::{Action, World};

use crate::kind::{OptionKind, OptionMask, OPTION_COUNT};

/// An option's low-level policy: the action for the current state.
pub trait LowLevelPolicy: Send + Sync {
    /// The action on the world's current state; `obs` is the running option's
    /// observation of it ([`crate::observation::observe`]).
    fn act(&self, world: &World, obs: &[f32]) -> Action;
}

/// The high-level policy: which option to run next.
pub trait HighLevelPolicy: Send + Sync {
    /// One of the `available` options (never an empty set) for the world's current
    /// state; `obs` is the world's observation.
    fn choose(&self, world: &World, available: OptionMask, obs: &[f32]) -> OptionKind;

    /// A prior over the options (index order, sums to 1 over `available`, 0
    /// elsewhere), for planners. The default puts all mass on [`Self::choose`].
    fn prior(&self, world: &World, available: OptionMask, obs: &[f32]) -> [f32; OPTION_COUNT] {
        let mut p = [0.0; OPTION_COUNT];
        p[self.choose(world, available, obs).index()] = 1.0;
        p
    }

    /// An estimate of the high-level return from the world's current state (a
    /// learned policy's largest Q-value over `available`), for planners' leaves.
    /// `None`, the default, means no estimate: a planner then rolls out instead.
    fn value(&self, world: &World, available: OptionMask, obs: &[f32]) -> Option<f64> {
        let _ = (world, available, obs);
        None
    }
}

/// A uniformly random low-level policy (a baseline for the option environments):
/// each input drawn from its bounds by a generator seeded from the world's episode
/// seed and step, so it is deterministic per state and needs no `&mut self`.
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomLowLevel {
    /// Mixed into the per-step seed.
    pub seed: u64,
}

impl LowLevelPolicy for RandomLowLevel {
    fn act(&self, world: &World, _obs: &[f32]) -> Action {
        use rand::Rng;
        use rand_chacha::rand_core::SeedableRng;
        let v = &world.scenario().vehicle;
        let key = self
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(world.seed().rotate_left(17))
            .wrapping_add(u64::from(world.step_count()).wrapping_mul(0xBF58_476D_1CE4_E5B9));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(key);
        Action {
            acc: rng.random_range(-v.max_braking..=v.max_acceleration),
            psi_dot: rng.random_range(-v.max_steering_rate..=v.max_steering_rate),
        }
    }
}
