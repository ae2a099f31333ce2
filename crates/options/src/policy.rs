//! The policy interfaces: low-level (an option's controller) and high-level (which
//! option to run next). Programmed policies use the world; learned ones
//! ([`crate::learned`]) use the observation.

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

/// A generator seeded from `seed`, the world's episode seed and its step: the same
/// draws on the same state of the same episode, whatever ran before.
fn state_rng(seed: u64, world: &World) -> rand_chacha::ChaCha8Rng {
    use rand_chacha::rand_core::SeedableRng;
    let key = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(world.seed().rotate_left(17))
        .wrapping_add(u64::from(world.step_count()).wrapping_mul(0xBF58_476D_1CE4_E5B9));
    rand_chacha::ChaCha8Rng::seed_from_u64(key)
}

impl LowLevelPolicy for RandomLowLevel {
    fn act(&self, world: &World, _obs: &[f32]) -> Action {
        use rand::Rng;
        let v = &world.scenario().vehicle;
        let mut rng = state_rng(self.seed, world);
        Action {
            acc: rng.random_range(-v.max_braking..=v.max_acceleration),
            psi_dot: rng.random_range(-v.max_steering_rate..=v.max_steering_rate),
        }
    }
}

/// A uniformly random high-level policy (a baseline): one of the available options,
/// each equally likely, drawn by a generator seeded from the world's episode seed
/// and step (and `seed`), so an episode's choices depend only on its seed.
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomHighLevel {
    /// Mixed into the per-step seed.
    pub seed: u64,
}

impl HighLevelPolicy for RandomHighLevel {
    fn choose(&self, world: &World, available: OptionMask, _obs: &[f32]) -> OptionKind {
        use rand::Rng;
        let n = available.iter().count();
        let pick = state_rng(self.seed ^ 0x0A11_0F0F_F1CE, world).random_range(0..n.max(1));
        available
            .iter()
            .nth(pick)
            .expect("the available options are never empty")
    }

    fn prior(&self, _world: &World, available: OptionMask, _obs: &[f32]) -> [f32; OPTION_COUNT] {
        let n = available.iter().count().max(1) as f32;
        let mut p = [0.0; OPTION_COUNT];
        for k in available.iter() {
            p[k.index()] = 1.0 / n;
        }
        p
    }
}
