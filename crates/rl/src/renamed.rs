//! The learners' settings under their former names.
//!
//! [`DdpgConfig`] and [`DqnConfig`] use Stable-Baselines3's names where the meaning
//! is the same: `learning_starts` (DDPG's former `warmup_steps`), `buffer_size`
//! (`buffer_capacity`), `train_freq` (`train_every`), `target_update_interval`
//! (`target_update_every`), `exploration_initial_eps` and `exploration_final_eps`
//! (`epsilon_start`, `epsilon_end`). Settings whose meaning differs keep their own
//! names: `epsilon_decay_steps` is a number of steps, SB3's `exploration_fraction`
//! a fraction of the run; `lr_end` and `lr_end_fraction` have no SB3 setting (SB3
//! takes a schedule function). The former names still read (serde aliases), and
//! [`rename_former`] says which were used, so that a caller can tell its user: this
//! crate never prints.

use std::fmt;

use crate::ddpg::DdpgConfig;
use crate::dqn::DqnConfig;

/// A setting's former name and its current one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Renamed {
    /// The former name, still read.
    pub old: &'static str,
    /// The name written and documented now.
    pub new: &'static str,
}

impl fmt::Display for Renamed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}` is deprecated, read as `{}` (Stable-Baselines3's name); write `{}`",
            self.old, self.new, self.new
        )
    }
}

/// A learner's settings that were renamed.
pub trait Settings {
    /// Every renamed field: its former and its current name (each former name a
    /// serde alias of its field).
    const RENAMED: &'static [Renamed];
}

impl Settings for DdpgConfig {
    const RENAMED: &'static [Renamed] = &[
        Renamed {
            old: "warmup_steps",
            new: "learning_starts",
        },
        Renamed {
            old: "buffer_capacity",
            new: "buffer_size",
        },
    ];
}

impl Settings for DqnConfig {
    const RENAMED: &'static [Renamed] = &[
        Renamed {
            old: "buffer_capacity",
            new: "buffer_size",
        },
        Renamed {
            old: "train_every",
            new: "train_freq",
        },
        Renamed {
            old: "target_update_every",
            new: "target_update_interval",
        },
        Renamed {
            old: "epsilon_start",
            new: "exploration_initial_eps",
        },
        Renamed {
            old: "epsilon_end",
            new: "exploration_final_eps",
        },
    ];
}

/// Rewrites the former names among the keys of `settings` (a JSON object of `T`'s
/// fields) to the current ones, and returns those it rewrote, in `T::RENAMED`'s
/// order. A setting given under both names is left as it is, for deserialising to
/// refuse (a duplicate field); anything but an object is left as it is too.
pub fn rename_former<T: Settings>(settings: &mut serde_json::Value) -> Vec<Renamed> {
    let Some(map) = settings.as_object_mut() else {
        return Vec::new();
    };
    let mut done = Vec::new();
    for r in T::RENAMED {
        if map.contains_key(r.new) {
            continue;
        }
        if let Some(v) = map.remove(r.old) {
            map.insert(r.new.into(), v);
            done.push(*r);
        }
    }
    done
}

/// `T` from JSON text of its fields, and the former names the text used (see
/// [`rename_former`]).
pub fn from_json<T: Settings + serde::de::DeserializeOwned>(
    text: &str,
) -> Result<(T, Vec<Renamed>), serde_json::Error> {
    let mut value: serde_json::Value = serde_json::from_str(text)?;
    let renamed = rename_former::<T>(&mut value);
    Ok((serde_json::from_value(value)?, renamed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::de::DeserializeOwned;
    use serde::Serialize;
    use serde_json::json;

    /// Each former name is an alias of its field: `{old: 7}` and `{new: 7}` read as
    /// the same settings, not the defaults; the current name is what is written.
    fn former_names_read_as_the_current_ones<T>()
    where
        T: Settings + DeserializeOwned + Serialize + Default + PartialEq + fmt::Debug,
    {
        let written = serde_json::to_value(T::default()).unwrap();
        for r in T::RENAMED {
            assert!(written.get(r.new).is_some(), "{} is written", r.new);
            assert!(written.get(r.old).is_none(), "{} is not written", r.old);
            let by_new: T = serde_json::from_value(json!({ r.new: 7 })).unwrap();
            let by_old: T = serde_json::from_value(json!({ r.old: 7 })).unwrap();
            assert_eq!(by_old, by_new, "{}", r.old);
            assert_ne!(by_new, T::default(), "{} sets a field", r.new);
            let (noted, renamed) = from_json::<T>(&json!({ r.old: 7 }).to_string()).unwrap();
            assert_eq!((noted, renamed), (by_new, vec![*r]));
        }
    }

    #[test]
    fn ddpg_former_names_read_as_the_current_ones() {
        former_names_read_as_the_current_ones::<DdpgConfig>();
    }

    #[test]
    fn dqn_former_names_read_as_the_current_ones() {
        former_names_read_as_the_current_ones::<DqnConfig>();
    }

    #[test]
    fn renaming_reports_what_it_rewrote_and_leaves_duplicates_to_serde() {
        let mut v = json!({"warmup_steps": 5, "gamma": 0.9, "buffer_size": 10});
        let renamed = rename_former::<DdpgConfig>(&mut v);
        assert_eq!(renamed, vec![DdpgConfig::RENAMED[0]]);
        assert_eq!(
            v,
            json!({"learning_starts": 5, "gamma": 0.9, "buffer_size": 10})
        );
        assert!(renamed[0]
            .to_string()
            .contains("`warmup_steps` is deprecated"));
        // both names: nothing rewritten, and reading refuses the duplicate
        let text = r#"{"warmup_steps": 5, "learning_starts": 6}"#;
        let err = from_json::<DdpgConfig>(text).unwrap_err().to_string();
        assert!(err.contains("duplicate field"), "{err}");
        // current names only: nothing to report
        let (c, renamed) = from_json::<DqnConfig>(r#"{"train_freq": 4}"#).unwrap();
        assert_eq!((c.train_freq, renamed), (4, vec![]));
        assert!(rename_former::<DqnConfig>(&mut json!([1])).is_empty());
    }
}
