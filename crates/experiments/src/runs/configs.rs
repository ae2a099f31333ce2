//! The hyperparameters a run takes when it is given none, per option and for
//! the high level, and settings given over them ([`config_over`]).

use serde::Serialize;
use wisemove_options::OptionKind;
use wisemove_rl::noise::NoiseConfig;
use wisemove_rl::renamed::{former_names, Renamed, Settings};
use wisemove_rl::{DdpgConfig, DqnConfig, OffPolicyConfig};

/// The DDPG hyperparameters a low-level run of `kind` takes when it is given none
/// (`train low`, both reproduce commands, the Python sweeps): [`DdpgConfig`]'s
/// defaults, but
/// - Stop's actor step is 1e-3, the critic's. The default 1e-4 is what KeepLane
///   needs at 10^6 steps; at 10^5, Table 2's budget, it learns Stop more slowly
///   (own success on seeds 0–3: 91.5 % mean against 95.7 % with 1e-3), and at 10^6
///   in the hierarchy 1e-3 does as well (99.5 against 99.4 %): docs/learners.md,
///   "Fourth round".
/// - ChangeLane discounts 0.95 per step, explores with σ = 0.2, steps its actor
///   at 1e-3 like Stop, and moves its target networks 0.1 of the way each step
///   (τ, 0.005 by default). Its runs last at most 50 steps and end in one success
///   reward, which 0.99 spread over a horizon twice a run's; with σ = 0.1 some
///   seeds never found the change. At 10^5 steps (own success on seeds 0–3, 1000
///   own episodes): 67.1 % mean (38.8 to 81.8) with the defaults, 85.4 % (74.7 to
///   95.5) with the discount and the noise, 91.7 % (89.0 to 96.1) with the actor
///   step too (90.0 % over seeds 0–7), 94.5 % over seeds 0–7 (89.3 to 96.1) with
///   τ = 0.1 as well; 0.95 alone 65.7 %, σ 0.2 alone 70.8 %, 0.9 with σ 0.2 worse,
///   τ 0.01 / 0.02 / 0.05 / 0.2 between: docs/learners.md, "Sixth round" to
///   "Ninth round".
pub fn option_ddpg_config(kind: OptionKind) -> DdpgConfig {
    let mut config = DdpgConfig::default();
    match kind {
        OptionKind::Stop => config.actor_adam.lr = config.critic_adam.lr,
        OptionKind::ChangeLane => {
            config.off_policy.gamma = 0.95;
            config.noise = NoiseConfig::Gaussian { sigma: 0.2 };
            config.actor_adam.lr = config.critic_adam.lr;
            config.off_policy.tau = 0.1;
        }
        OptionKind::KeepLane | OptionKind::Wait | OptionKind::Follow => {}
    }
    config
}

/// `overrides`, a JSON object of [`DdpgConfig`] fields, over
/// [`option_ddpg_config`]`(kind)`, and the former names it used (see
/// [`config_over`]).
pub fn option_ddpg_config_with(
    kind: OptionKind,
    overrides: &str,
) -> Result<(DdpgConfig, Vec<Renamed>), serde_json::Error> {
    config_over(&option_ddpg_config(kind), overrides)
}

/// The DQN hyperparameters of a high level over options when it is given none
/// (`train high`, `reproduce table3`, the Python `train_high`): [`DqnConfig`]'s
/// defaults, but the discount per decision is 0.999, not 0.99. A decision is one
/// whole option, from one to hundreds of world steps, so a discount per decision
/// makes a long option cheaper than the same time in short ones: at 0.99 the DQN
/// took ChangeLane (50 steps) after the intersection, where KeepLane (10 steps)
/// would do, and ran it off the road. Over the same five learned options, three
/// training seeds scored 84.0, 85.1 and 85.2 % at 0.99 and 91.7, 89.8 and 91.5 %
/// at 0.999 (1000 episodes, no MCTS; docs/learners.md, "Fifth round"). The time
/// price is the reward's (`high_level_rewards.time`).
pub fn high_dqn_config() -> DqnConfig {
    DqnConfig {
        off_policy: OffPolicyConfig {
            gamma: 0.999,
            ..DqnConfig::default().off_policy
        },
        ..DqnConfig::default()
    }
}

/// `overrides`, a JSON object of [`DqnConfig`] fields, over [`high_dqn_config`],
/// and the former names it used (see [`config_over`]).
pub fn high_dqn_config_with(
    overrides: &str,
) -> Result<(DqnConfig, Vec<Renamed>), serde_json::Error> {
    config_over(&high_dqn_config(), overrides)
}

/// `overrides`, a JSON object of `T`'s fields, over `base`: the fields it names
/// replace those, nested objects field by field (`{"actor_adam": {"lr": 3e-4}}`
/// keeps the actor's other Adam settings). An unknown field or a wrong type is an
/// error naming it. A field under its former name ([`wisemove_rl::renamed`]) is
/// read as the current one, and returned, for the caller to tell its user.
pub fn config_over<T: Settings + Serialize + serde::de::DeserializeOwned>(
    base: &T,
    overrides: &str,
) -> Result<(T, Vec<Renamed>), serde_json::Error> {
    let overrides: serde_json::Value = serde_json::from_str(overrides)?;
    let renamed = former_names::<T>(&overrides);
    let mut config = serde_json::to_value(base)?;
    if let Some(fields) = config.as_object_mut() {
        // a setting given under its former name replaces the base's current one
        // (the reader refuses the two names given together)
        for r in &renamed {
            fields.remove(r.new);
        }
    }
    wisemove_host::json::merge(&mut config, overrides);
    Ok((serde_json::from_value(config)?, renamed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_option_takes_ddpgs_defaults_but_stop_and_change_lane() {
        let d = DdpgConfig::default();
        assert_ne!(d.actor_adam.lr, d.critic_adam.lr);
        for kind in OptionKind::ALL {
            let c = option_ddpg_config(kind);
            let expected = match kind {
                OptionKind::Stop => DdpgConfig {
                    actor_adam: d.critic_adam,
                    ..d.clone()
                },
                OptionKind::ChangeLane => DdpgConfig {
                    noise: NoiseConfig::Gaussian { sigma: 0.2 },
                    actor_adam: d.critic_adam,
                    off_policy: OffPolicyConfig {
                        gamma: 0.95,
                        tau: 0.1,
                        ..DdpgConfig::default().off_policy
                    },
                    ..d.clone()
                },
                _ => d.clone(),
            };
            assert_eq!(c, expected, "{kind}");
        }
        assert!(d.off_policy.gamma > 0.95);
        assert_eq!(d.noise, NoiseConfig::Gaussian { sigma: 0.1 });
    }

    #[test]
    fn overrides_replace_the_fields_they_name_and_merge_nested_objects() {
        let c = option_ddpg_config_with(
            OptionKind::Stop,
            r#"{"actor_adam": {"beta1": 0.8}, "batch_size": 32, "target_noise": {"sigma": 0.2, "clip": 0.5}}"#,
        )
        .unwrap()
        .0;
        // Stop's own actor step survives an override of another Adam field
        assert_eq!(
            c.actor_adam.lr,
            option_ddpg_config(OptionKind::Stop).actor_adam.lr
        );
        assert_eq!(c.actor_adam.beta1, 0.8);
        assert_eq!(c.off_policy.batch_size, 32);
        let noise = c.target_noise.unwrap();
        assert_eq!((noise.sigma, noise.clip), (0.2, 0.5));
        let c = option_ddpg_config_with(OptionKind::Stop, r#"{"actor_adam": {"lr": 3e-4}}"#)
            .unwrap()
            .0;
        assert_eq!(c.actor_adam.lr, 3e-4);
        // null sets an optional field to none
        let c = option_ddpg_config_with(OptionKind::KeepLane, r#"{"final_layer_init": null}"#)
            .unwrap()
            .0;
        assert_eq!(c.final_layer_init, None);
        let e = option_ddpg_config_with(OptionKind::KeepLane, r#"{"gama": 0.9}"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `gama`"), "{e}");
        let e = option_ddpg_config_with(OptionKind::KeepLane, r#"{"actor_adam": {"lr": "x"}}"#)
            .unwrap_err();
        assert!(e.to_string().contains("invalid type"), "{e}");
        // a former name reads as the current one, over the option's default, and
        // is reported
        let (c, renamed) =
            option_ddpg_config_with(OptionKind::Stop, r#"{"warmup_steps": 77}"#).unwrap();
        assert_eq!(c.off_policy.learning_starts, 77);
        assert_eq!(
            renamed.iter().map(|r| (r.old, r.new)).collect::<Vec<_>>(),
            [("warmup_steps", "learning_starts")]
        );
        let (_, renamed) =
            option_ddpg_config_with(OptionKind::Stop, r#"{"learning_starts": 77}"#).unwrap();
        assert!(renamed.is_empty());
    }

    #[test]
    fn the_high_level_discounts_less_per_decision_and_takes_overrides_over_that() {
        let c = high_dqn_config();
        assert_eq!(c.off_policy.gamma, 0.999);
        assert!(DqnConfig::default().off_policy.gamma < c.off_policy.gamma);
        assert_eq!(
            DqnConfig {
                off_policy: OffPolicyConfig {
                    gamma: DqnConfig::default().off_policy.gamma,
                    ..c.off_policy
                },
                ..c
            },
            DqnConfig::default(),
            "only the discount differs"
        );
        let (c, renamed) =
            high_dqn_config_with(r#"{"batch_size": 32, "adam": {"lr": 1e-3}}"#).unwrap();
        assert!(renamed.is_empty());
        assert_eq!(
            (c.off_policy.gamma, c.off_policy.batch_size, c.adam.lr),
            (0.999, 32, 1e-3)
        );
        assert_eq!(c.adam.beta2, DqnConfig::default().adam.beta2);
        let e = high_dqn_config_with(r#"{"gama": 0.9}"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `gama`"), "{e}");
        let (c, renamed) = high_dqn_config_with(r#"{"train_every": 4}"#).unwrap();
        assert_eq!((c.train_freq, renamed.len()), (4, 1));
        // DQN's former end rate: the fraction of the rate the merged config has
        let fraction = |text: &str| {
            let (c, renamed) = high_dqn_config_with(text).unwrap();
            assert_eq!(
                renamed.iter().map(|r| r.old).collect::<Vec<_>>(),
                ["lr_end"]
            );
            c.off_policy.lr_end_fraction
        };
        assert_eq!(fraction(r#"{"lr_end": 0}"#), Some(0.0));
        assert_eq!(fraction(r#"{"lr_end": null}"#), None);
        assert_eq!(fraction(r#"{"lr_end": 7.5e-4}"#), Some(7.5e-4f32 / 1.5e-3));
        let partial = r#"{"lr_end": 1e-4, "adam": {"max_grad_norm": 5}}"#;
        assert_eq!(fraction(partial), Some(1e-4f32 / 1.5e-3), "the base's rate");
        let e = high_dqn_config_with(r#"{"lr_end": 0, "lr_end_fraction": 0}"#).unwrap_err();
        assert!(
            e.to_string().contains("duplicate field `lr_end_fraction`"),
            "{e}"
        );
    }
}
