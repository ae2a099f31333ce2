//! The learners' settings under their former names, and the one reader of
//! [`DdpgConfig`] and [`DqnConfig`].
//!
//! Both learners use one vocabulary: the settings they share are one struct,
//! [`OffPolicyConfig`](crate::offpolicy::OffPolicyConfig), flattened into each
//! config, with Stable-Baselines3's names where the meaning is the same
//! (`learning_starts`, `buffer_size`, `batch_size`, `tau`, `gamma`,
//! `gradient_steps`, DQN's `train_freq`, `target_update_interval`,
//! `exploration_initial_eps`, `exploration_final_eps`). Settings whose meaning
//! differs from SB3's have names of their own: `lr_end_fraction` (SB3 takes a
//! schedule function) and DQN's `exploration_decay_steps` (a number of steps,
//! where SB3's `exploration_fraction` is a fraction of the run).
//!
//! Every former name still reads, wherever a config is read (a config file,
//! `run.json`, a checkpoint): [`read`] is the `Deserialize` of both configs.
//! [`former_names`] says which a JSON object used, so that a caller can tell its
//! user: this crate never prints. Giving a setting under both names is an error.

use std::fmt;

use serde::de::{DeserializeOwned, Deserializer, Error as _, MapAccess, Visitor};
use serde::Serialize;
use serde_json::{Map, Value};

use crate::ddpg::DdpgConfig;
use crate::dqn::DqnConfig;
use crate::nn::AdamConfig;

/// A setting's former name and its current one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Renamed {
    /// The former name, still read.
    pub old: &'static str,
    /// The name written and documented now.
    pub new: &'static str,
    /// Why the new name (Stable-Baselines3's, or the one both learners use), and
    /// how the old value is read when its meaning changed.
    pub why: &'static str,
}

impl fmt::Display for Renamed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}` is deprecated, read as `{}` ({}); write `{}`",
            self.old, self.new, self.why, self.new
        )
    }
}

const SB3: &str = "Stable-Baselines3's name";

/// A learner's settings: their defaults, what was renamed, and the former
/// settings whose values are read differently now.
pub trait Settings: Default + Serialize {
    /// Every renamed field: its former and its current name.
    const RENAMED: &'static [Renamed];

    /// The former names of [`Settings::RENAMED`] whose value changed meaning:
    /// [`Settings::convert_former`] reads them (the others read unchanged).
    const CONVERTED: &'static [&'static str] = &[];

    /// Reads, in `fields` (an object of this type's fields, every one present,
    /// and at most one name of each setting), the former settings of
    /// [`Settings::CONVERTED`] as the current ones. An error names the field.
    fn convert_former(_fields: &mut Map<String, Value>) -> Result<(), String> {
        Ok(())
    }
}

impl Settings for DdpgConfig {
    const RENAMED: &'static [Renamed] = &[
        Renamed {
            old: "warmup_steps",
            new: "learning_starts",
            why: SB3,
        },
        Renamed {
            old: "buffer_capacity",
            new: "buffer_size",
            why: SB3,
        },
    ];
}

impl Settings for DqnConfig {
    const RENAMED: &'static [Renamed] = &[
        Renamed {
            old: "buffer_capacity",
            new: "buffer_size",
            why: SB3,
        },
        Renamed {
            old: "train_every",
            new: "train_freq",
            why: SB3,
        },
        Renamed {
            old: "target_update_every",
            new: "target_update_interval",
            why: SB3,
        },
        Renamed {
            old: "epsilon_start",
            new: "exploration_initial_eps",
            why: SB3,
        },
        Renamed {
            old: "epsilon_end",
            new: "exploration_final_eps",
            why: SB3,
        },
        Renamed {
            old: "epsilon_decay_steps",
            new: "exploration_decay_steps",
            why: "steps, as before: Stable-Baselines3's `exploration_fraction` is a fraction of the run",
        },
        Renamed {
            old: "lr_end",
            new: "lr_end_fraction",
            why: "DDPG's and DQN's one schedule, a fraction of the start rate: read as lr_end / adam.lr",
        },
    ];

    const CONVERTED: &'static [&'static str] = &["lr_end"];

    /// `lr_end`, DQN's end rate, becomes the fraction of `adam.lr` it is.
    fn convert_former(fields: &mut Map<String, Value>) -> Result<(), String> {
        let Some(end) = fields.remove("lr_end") else {
            return Ok(());
        };
        let fraction = match end {
            Value::Null => Value::Null,
            end => {
                let end: f32 = serde_json::from_value(end).map_err(|e| format!("lr_end: {e}"))?;
                let adam = fields.get("adam").cloned().unwrap_or(Value::Null);
                let adam: AdamConfig =
                    serde_json::from_value(adam).map_err(|e| format!("adam: {e}"))?;
                serde_json::json!(end / adam.lr)
            }
        };
        fields.insert("lr_end_fraction".into(), fraction);
        Ok(())
    }
}

/// The former names among the keys of `settings` (a JSON object of `T`'s
/// fields), in `T::RENAMED`'s order; none for anything but an object.
pub fn former_names<T: Settings>(settings: &Value) -> Vec<Renamed> {
    let Some(map) = settings.as_object() else {
        return Vec::new();
    };
    T::RENAMED
        .iter()
        .filter(|r| map.contains_key(r.old))
        .copied()
        .collect()
}

/// Reads `T` from an object of its fields (the `Deserialize` of [`DdpgConfig`]
/// and [`DqnConfig`]): a field under its former name reads as the current one
/// (both names of one setting are an error), a missing field takes `T`'s
/// default (a nested object given takes its own type's defaults for what it
/// leaves out), and then `strict` (the derived reader: unknown fields and wrong
/// types are errors naming them) reads the whole object.
pub fn read<'de, D, T>(
    deserializer: D,
    strict: fn(Value) -> Result<T, serde_json::Error>,
) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: Settings,
{
    let Fields(mut fields) = deserializer.deserialize_map(FieldsVisitor)?;
    for r in T::RENAMED {
        if !fields.contains_key(r.old) {
            continue;
        }
        if fields.contains_key(r.new) {
            return Err(D::Error::custom(format!(
                "duplicate field `{}` (given under its former name `{}` too): give one",
                r.new, r.old
            )));
        }
        if !T::CONVERTED.contains(&r.old) {
            let value = fields.remove(r.old).expect("present");
            fields.insert(r.new.into(), value);
        }
    }
    let Value::Object(defaults) = serde_json::to_value(T::default()).map_err(D::Error::custom)?
    else {
        return Err(D::Error::custom("settings serialise to an object"));
    };
    for (key, value) in defaults {
        fields.entry(key).or_insert(value);
    }
    // a converted setting replaces the default its current name just got
    T::convert_former(&mut fields).map_err(D::Error::custom)?;
    strict(Value::Object(fields)).map_err(D::Error::custom)
}

/// A JSON object's fields, a repeated one refused.
struct Fields(Map<String, Value>);

struct FieldsVisitor;

impl<'de> Visitor<'de> for FieldsVisitor {
    type Value = Fields;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an object of learner settings")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut access: A) -> Result<Fields, A::Error> {
        let mut map = Map::new();
        while let Some(key) = access.next_key::<String>()? {
            if map.contains_key(&key) {
                return Err(A::Error::custom(format!("duplicate field `{key}`")));
            }
            let value: Value = access.next_value()?;
            map.insert(key, value);
        }
        Ok(Fields(map))
    }
}

/// `T` from JSON text of its fields, and the former names the text used.
pub fn from_json<T: Settings + DeserializeOwned>(
    text: &str,
) -> Result<(T, Vec<Renamed>), serde_json::Error> {
    let value: Value = serde_json::from_str(text)?;
    let renamed = former_names::<T>(&value);
    Ok((serde_json::from_str(text)?, renamed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// Each former name reads as its field: `{old: 7}` and `{new: 7}` read as
    /// the same settings, not the defaults; the current name is what is written.
    fn former_names_read_as_the_current_ones<T>(skip: &[&str])
    where
        T: Settings + DeserializeOwned + Default + PartialEq + fmt::Debug,
    {
        let written = serde_json::to_value(T::default()).unwrap();
        for r in T::RENAMED.iter().filter(|r| !skip.contains(&r.old)) {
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
        former_names_read_as_the_current_ones::<DdpgConfig>(&[]);
    }

    #[test]
    fn dqn_former_names_read_as_the_current_ones() {
        former_names_read_as_the_current_ones::<DqnConfig>(&["lr_end"]);
    }

    #[test]
    fn dqn_lr_end_reads_as_the_fraction_of_adam_lr() {
        let (c, renamed) = from_json::<DqnConfig>(r#"{"lr_end": 0.0}"#).unwrap();
        assert_eq!(c, DqnConfig::default());
        assert_eq!(renamed, vec![DqnConfig::RENAMED[6]]);
        let c: DqnConfig = serde_json::from_str(r#"{"lr_end": null}"#).unwrap();
        assert_eq!(c.off_policy.lr_end_fraction, None);
        let c: DqnConfig =
            serde_json::from_str(r#"{"lr_end": 2.5e-4, "adam": {"lr": 1e-3}}"#).unwrap();
        assert_eq!(c.off_policy.lr_end_fraction, Some(2.5e-4f32 / 1e-3));
        // without `adam`, DQN's default rate
        let c: DqnConfig = serde_json::from_str(r#"{"lr_end": 7.5e-4}"#).unwrap();
        assert_eq!(c.off_policy.lr_end_fraction, Some(7.5e-4f32 / 1.5e-3));
        assert!(renamed[0].to_string().contains("read as lr_end / adam.lr"));
    }

    #[test]
    fn missing_fields_take_the_learners_own_defaults() {
        // the shared settings are one struct, its defaults each learner's
        let ddpg: DdpgConfig = serde_json::from_str(r#"{"gamma": 0.5}"#).unwrap();
        let dqn: DqnConfig = serde_json::from_str(r#"{"gamma": 0.5}"#).unwrap();
        assert_eq!(
            (ddpg.off_policy.buffer_size, dqn.off_policy.buffer_size),
            (100_000, 50_000)
        );
        assert_eq!(
            (
                ddpg.off_policy.lr_end_fraction,
                dqn.off_policy.lr_end_fraction
            ),
            (None, Some(0.0))
        );
        assert_eq!(ddpg.off_policy.gamma, 0.5);
        for text in [
            r#"{}"#,
            &serde_json::to_string(&DqnConfig::default()).unwrap(),
        ] {
            let c: DqnConfig = serde_json::from_str(text).unwrap();
            assert_eq!(c, DqnConfig::default());
        }
    }

    #[test]
    fn unknown_repeated_and_doubly_named_fields_are_errors() {
        let err = |text: &str| {
            serde_json::from_str::<DdpgConfig>(text)
                .unwrap_err()
                .to_string()
        };
        assert!(err(r#"{"gama": 0.5}"#).contains("unknown field `gama`"));
        assert!(err(r#"{"gamma": 0.5, "gamma": 0.6}"#).contains("duplicate field `gamma`"));
        assert!(err(r#"{"gamma": "x"}"#).contains("expected f32"));
        let both = err(r#"{"warmup_steps": 5, "learning_starts": 6}"#);
        assert!(
            both.contains("duplicate field `learning_starts` (given under its former name `warmup_steps` too)"),
            "{both}"
        );
        // nested in a document: the error says where
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct Doc {
            config: DqnConfig,
        }
        let e = serde_json::from_str::<Doc>("{\"config\": {\"zzz\": 1}}").unwrap_err();
        assert!(
            e.to_string().contains("unknown field `zzz`") && e.line() == 1,
            "{e}"
        );
    }

    #[test]
    fn former_names_are_reported_in_order() {
        let v = json!({"warmup_steps": 5, "gamma": 0.9, "buffer_capacity": 10});
        assert_eq!(former_names::<DdpgConfig>(&v), DdpgConfig::RENAMED.to_vec());
        assert!(DdpgConfig::RENAMED[0]
            .to_string()
            .contains("`warmup_steps` is deprecated, read as `learning_starts`"));
        // current names only: nothing to report
        let (c, renamed) = from_json::<DqnConfig>(r#"{"train_freq": 4}"#).unwrap();
        assert_eq!((c.train_freq, renamed), (4, vec![]));
        assert!(former_names::<DqnConfig>(&json!([1])).is_empty());
    }
}
