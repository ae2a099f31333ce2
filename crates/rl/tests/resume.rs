//! A run killed after a checkpoint and resumed from disk with fresh objects ends with
//! the same weights, optimiser state, replay buffer and metrics as an uninterrupted
//! run; damaged checkpoints are clear errors.

use std::path::Path;

use wisemove_rl::checkpoint::{self, REPLAY_FILE, WEIGHTS_FILE};
use wisemove_rl::sanity::{CartPole, Pendulum};
use wisemove_rl::{
    train_ddpg, train_dqn, DdpgConfig, DqnConfig, NoProgress, OffPolicyConfig, RunEnd, TrainError,
    TrainSettings,
};

fn small_ddpg() -> DdpgConfig {
    DdpgConfig {
        hidden: vec![16, 16],
        off_policy: OffPolicyConfig {
            batch_size: 16,
            learning_starts: 150,
            buffer_size: 700,
            ..DdpgConfig::default().off_policy
        },
        ..Default::default()
    }
}

fn small_dqn() -> DqnConfig {
    DqnConfig {
        hidden: vec![16],
        exploration_decay_steps: 500,
        off_policy: OffPolicyConfig {
            batch_size: 16,
            learning_starts: 100,
            buffer_size: 500,
            ..DqnConfig::default().off_policy
        },
        ..Default::default()
    }
}

fn opts(dir: &Path, halt: Option<usize>) -> TrainSettings {
    TrainSettings {
        total_steps: 1_200,
        seed: 11,
        checkpoint_dir: Some(dir.to_path_buf()),
        checkpoint_every: 300,
        halt_after_checkpoint_at: halt,
        schedule_steps: None,
    }
}

fn assert_same_checkpoints(a: &Path, b: &Path) {
    let (ca, cb) = (checkpoint::load(a).unwrap(), checkpoint::load(b).unwrap());
    assert!(!ca.tensors.is_empty());
    for (x, y) in ca.tensors.iter().zip(&cb.tensors) {
        assert_eq!(x.name, y.name);
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&x.data), bits(&y.data), "tensor {} differs", x.name);
    }
    assert_eq!(ca.tensors.len(), cb.tensors.len());
    assert_eq!(ca.replay, cb.replay);
    assert_eq!(ca.state, cb.state, "step counter, RNG and metrics agree");
}

#[test]
fn ddpg_resumed_run_matches_uninterrupted_run_bit_for_bit() {
    ddpg_resume_matches(small_ddpg());
}

/// The TD3 switches add a second critic (and its optimiser) to the checkpoint and a
/// smoothing draw to every update: a resumed run still matches, bit for bit.
#[test]
fn ddpg_with_the_td3_switches_resumes_bit_for_bit() {
    ddpg_resume_matches(DdpgConfig {
        twin_critics: true,
        policy_delay: 2,
        target_noise: Some(wisemove_rl::ddpg::TargetNoise {
            sigma: 0.2,
            clip: 0.5,
        }),
        ..small_ddpg()
    });
}

fn ddpg_resume_matches(config: DdpgConfig) {
    let tmp = tempfile::tempdir().unwrap();
    let (straight, killed) = (tmp.path().join("straight"), tmp.path().join("killed"));
    let a = train_ddpg(
        &mut Pendulum::new(),
        &config,
        &opts(&straight, None),
        false,
        &NoProgress,
    )
    .unwrap();
    assert_eq!((a.end, a.steps), (RunEnd::Completed, 1_200));

    let half = train_ddpg(
        &mut Pendulum::new(),
        &config,
        &opts(&killed, Some(600)),
        false,
        &NoProgress,
    )
    .unwrap();
    assert_eq!(half.end, RunEnd::Halted);
    assert!(half.steps >= 600 && half.steps < 1_200);
    // what a resume request is checked against: DDPG's checkpoint's own count
    assert_eq!(checkpoint::steps_done(&killed).unwrap(), half.steps);
    drop(half);
    // Fresh environment and agent, everything from disk; the config passed is ignored.
    let other = DdpgConfig {
        off_policy: OffPolicyConfig {
            gamma: 0.5,
            ..config.off_policy
        },
        ..config.clone()
    };
    let b = train_ddpg(
        &mut Pendulum::new(),
        &other,
        &opts(&killed, None),
        true,
        &NoProgress,
    )
    .unwrap();
    assert_eq!((b.end, b.steps), (RunEnd::Completed, 1_200));
    assert_eq!(a.metrics, b.metrics);
    assert_same_checkpoints(&straight, &killed);
}

#[test]
fn dqn_resumed_run_matches_uninterrupted_run_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let (straight, killed) = (tmp.path().join("straight"), tmp.path().join("killed"));
    let a = train_dqn(
        &mut CartPole::new(),
        &small_dqn(),
        &opts(&straight, None),
        false,
        &NoProgress,
    )
    .unwrap();
    let half = train_dqn(
        &mut CartPole::new(),
        &small_dqn(),
        &opts(&killed, Some(500)),
        false,
        &NoProgress,
    )
    .unwrap();
    assert_eq!(half.end, RunEnd::Halted);
    assert_eq!(checkpoint::steps_done(&killed).unwrap(), half.steps);
    let b = train_dqn(
        &mut CartPole::new(),
        &small_dqn(),
        &opts(&killed, None),
        true,
        &NoProgress,
    )
    .unwrap();
    assert_eq!(a.steps, b.steps);
    assert_eq!(a.metrics, b.metrics);
    assert_same_checkpoints(&straight, &killed);
}

#[test]
fn damaged_checkpoints_are_clear_errors_not_panics() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ckpt");
    let short = TrainSettings {
        total_steps: 400,
        ..opts(&dir, None)
    };
    train_ddpg(
        &mut Pendulum::new(),
        &small_ddpg(),
        &short,
        false,
        &NoProgress,
    )
    .unwrap();
    let resume = || {
        train_ddpg(
            &mut Pendulum::new(),
            &small_ddpg(),
            &short,
            true,
            &NoProgress,
        )
    };

    let w = dir.join(WEIGHTS_FILE);
    let good = std::fs::read(&w).unwrap();
    let mut flipped = good.clone();
    let last = flipped.len() - 1;
    flipped[last] ^= 1;
    std::fs::write(&w, &flipped).unwrap();
    let err = resume().unwrap_err().to_string();
    assert!(
        err.contains(WEIGHTS_FILE) && err.contains("corrupt"),
        "{err}"
    );
    std::fs::write(&w, &good).unwrap();

    let r = dir.join(REPLAY_FILE);
    let bytes = std::fs::read(&r).unwrap();
    std::fs::write(&r, &bytes[..bytes.len() / 2]).unwrap();
    let err = resume().unwrap_err().to_string();
    assert!(
        err.contains(REPLAY_FILE) && err.contains("truncated"),
        "{err}"
    );

    // a DDPG checkpoint cannot resume DQN
    std::fs::write(&r, &bytes).unwrap();
    let err = train_dqn(
        &mut CartPole::new(),
        &small_dqn(),
        &short,
        true,
        &NoProgress,
    )
    .unwrap_err();
    assert!(matches!(err, TrainError::Checkpoint(_)), "{err}");
    assert!(
        err.to_string().contains("written by ddpg, not dqn"),
        "{err}"
    );
}

#[test]
fn the_checkpoint_state_does_not_grow_with_the_run_and_refuses_hand_edits() {
    let tmp = tempfile::tempdir().unwrap();
    let size_at = |steps: usize| {
        let dir = tmp.path().join(format!("run-{steps}"));
        let o = TrainSettings {
            total_steps: steps,
            checkpoint_every: 10_000_000,
            ..opts(&dir, None)
        };
        let t = train_dqn(&mut CartPole::new(), &small_dqn(), &o, false, &NoProgress).unwrap();
        let state = std::fs::metadata(dir.join(checkpoint::STATE_FILE))
            .unwrap()
            .len();
        let history = std::fs::read_to_string(checkpoint::history_path(&dir)).unwrap();
        assert_eq!(history.lines().count(), t.metrics.episodes.len());
        (state, t.metrics.episodes.len(), dir)
    };
    let (short, short_episodes, _) = size_at(600);
    let (long, long_episodes, dir) = size_at(6_000);
    assert!(long_episodes > 5 * short_episodes.max(1));
    // the history lives beside the checkpoint: state.json keeps its size
    assert!(
        long < short + 200,
        "state.json grew from {short} to {long} bytes"
    );

    // lines written after the checkpoint (a run killed before its next one) are dropped
    let history = checkpoint::history_path(&dir);
    let mut text = std::fs::read_to_string(&history).unwrap();
    let last = text.lines().last().unwrap().to_string();
    text.push_str(&last);
    text.push('\n');
    std::fs::write(&history, &text).unwrap();
    let more = TrainSettings {
        total_steps: 6_500,
        checkpoint_every: 10_000_000,
        ..opts(&dir, None)
    };
    let t = train_dqn(&mut CartPole::new(), &small_dqn(), &more, true, &NoProgress).unwrap();
    let lines = std::fs::read_to_string(&history).unwrap().lines().count();
    assert_eq!(lines, t.metrics.episodes.len());
    assert_eq!(t.metrics.episodes[..long_episodes].len(), long_episodes);

    // a hand-edited field is refused, naming the file
    let state_path = dir.join(checkpoint::STATE_FILE);
    let text = std::fs::read_to_string(&state_path).unwrap();
    let edited = text.replacen("\"episode\":", "\"episode\":1", 1);
    assert_ne!(edited, text);
    std::fs::write(&state_path, edited).unwrap();
    let err = train_dqn(&mut CartPole::new(), &small_dqn(), &more, true, &NoProgress)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("state.json") && err.contains("checksum"),
        "{err}"
    );
}
