//! The option observation: a fixed-size view of the world's observation, the same
//! length for every option ([`OPTION_OBS_LEN`], the world's `OBSERVATION_LEN`), so
//! that every low-level learner sees one layout (`wisemove_worlds::OBSERVATION_NAMES`
//! names each index).
//!
//! Each option sees the features its manoeuvre depends on; the others are zeroed:
//! KeepLane, Follow and ChangeLane do not see the all-way stop's priority and queue
//! (`ego_highest_priority`, `ego_intersection_is_clear`, `ego_queue_length`,
//! `vehK_queue_place`); Stop and Wait see everything.

use std::sync::OnceLock;

use wisemove_worlds::{World, OBSERVATION_LEN, OBSERVATION_NAMES};

use crate::kind::{OptionKind, OPTION_COUNT};

/// Length of every option's observation.
pub const OPTION_OBS_LEN: usize = OBSERVATION_LEN;

/// One option observation.
pub type OptionObs = [f32; OPTION_OBS_LEN];

/// Whether the world feature `name` is hidden from `kind`.
fn hidden(kind: OptionKind, name: &str) -> bool {
    let priority = matches!(
        name,
        "ego_highest_priority" | "ego_intersection_is_clear" | "ego_queue_length"
    ) || name.ends_with("_queue_place");
    match kind {
        OptionKind::KeepLane | OptionKind::Follow | OptionKind::ChangeLane => priority,
        OptionKind::Stop | OptionKind::Wait => false,
    }
}

/// 1 for a visible feature, 0 for a hidden one, per option.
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
