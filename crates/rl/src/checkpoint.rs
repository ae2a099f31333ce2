//! Checkpoints: one directory with `weights.safetensors` (all networks, targets and
//! Adam moments), `state.json` (step counter, RNG state, hyperparameters, the
//! checksum of the weights file and one of the state itself, so a hand-edited field
//! is refused) and `replay.bin` (see [`crate::replay`]).
//!
//! The metric history is not in the checkpoint, whose cost would then grow with the
//! run: it is appended, a JSON line per episode, to `DIR.history.jsonl` beside it
//! ([`append_history`]) before each checkpoint, and on resume the first `episodes`
//! lines the checkpoint counts are read back ([`read_history`]), dropping any line
//! written after it.
//!
//! Atomicity: the three files are written into the sibling directory `DIR.tmp` (each
//! file fsynced, then the directory), then `DIR` is renamed to `DIR.old`, `DIR.tmp` to
//! `DIR`, the parent is fsynced and `DIR.old` removed. A process killed at any moment
//! leaves either `DIR` or `DIR.old` complete, and [`load`] falls back to `DIR.old`
//! when `DIR` is missing. Single files (the history, when a resume drops its lines
//! past the checkpoint) go through the workspace's one writer
//! ([`wisemove_host::atomic`]: temp file in the same directory, fsync, rename, fsync
//! of the directory).

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::metrics::TrainingEpisode;
use crate::offpolicy::LoopState;
use wisemove_host::checksum::fnv1a;

use crate::replay::{ReplayBuffer, ReplayError};

/// Name of the weights file.
pub const WEIGHTS_FILE: &str = "weights.safetensors";
/// Name of the state file.
pub const STATE_FILE: &str = "state.json";
/// Name of the replay buffer file.
pub const REPLAY_FILE: &str = "replay.bin";

/// A checkpoint that cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// A file system operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// No checkpoint in the directory.
    #[error("no checkpoint in {0} (expected {STATE_FILE}, {WEIGHTS_FILE} and {REPLAY_FILE})")]
    Missing(PathBuf),
    /// The state file was changed after it was written (its checksum differs).
    #[error("{path}: the state does not match its checksum (edited or damaged)")]
    StateChecksum {
        /// The state file.
        path: PathBuf,
    },
    /// The metric history beside the checkpoint is shorter than the checkpoint says
    /// or has a line that does not parse.
    #[error("{path}: metric history: {reason}")]
    History {
        /// The history file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The state file is not valid JSON of the expected shape.
    #[error("{path}: invalid checkpoint state: {source}")]
    State {
        /// The state file.
        path: PathBuf,
        /// The parse error.
        source: serde_json::Error,
    },
    /// The weights file is corrupt, truncated or lacks a tensor.
    #[error("{path}: corrupt or truncated weights: {reason}")]
    Weights {
        /// The weights file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The replay file is corrupt or truncated.
    #[error("{path}: {source}")]
    Replay {
        /// The replay file.
        path: PathBuf,
        /// What is wrong.
        source: ReplayError,
    },
    /// The checkpoint was written by another algorithm or for other dimensions.
    #[error("checkpoint in {path} does not fit: {reason}")]
    Mismatch {
        /// The checkpoint directory.
        path: PathBuf,
        /// What does not fit.
        reason: String,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    }
}

pub use wisemove_host::tensors::NamedTensor;

/// The contents of a checkpoint directory.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// Weights and optimiser moments.
    pub tensors: Vec<NamedTensor>,
    /// Everything else, as JSON (algorithm-specific).
    pub state: serde_json::Value,
    /// The replay buffer.
    pub replay: ReplayBuffer,
}

impl Checkpoint {
    /// The tensor called `name`, or a clear error.
    pub fn tensor(&self, name: &str, path: &Path) -> Result<&NamedTensor, CheckpointError> {
        self.tensors
            .iter()
            .find(|t| t.name == name)
            .ok_or_else(|| CheckpointError::Weights {
                path: path.join(WEIGHTS_FILE),
                reason: format!("tensor {name} is missing"),
            })
    }
}

fn write_synced(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    let mut f = File::create(path).map_err(io(path))?;
    f.write_all(bytes).map_err(io(path))?;
    f.sync_all().map_err(io(path))
}

fn sync_dir(dir: &Path) -> Result<(), CheckpointError> {
    File::open(dir).and_then(|d| d.sync_all()).map_err(io(dir))
}

fn sibling(dir: &Path, suffix: &str) -> PathBuf {
    let mut name = dir
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_else(|| "checkpoint".into());
    name.push(suffix);
    dir.with_file_name(name)
}

fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn weights_bytes(tensors: &[NamedTensor]) -> Result<Vec<u8>, CheckpointError> {
    wisemove_host::tensors::to_bytes(tensors, None).map_err(|reason| CheckpointError::Weights {
        path: PathBuf::from(WEIGHTS_FILE),
        reason,
    })
}

/// The layout of `state.json`: the checksums and the algorithm's state, whose exact
/// text the state checksum covers.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Envelope {
    weights_checksum: u64,
    state_checksum: u64,
    state: Box<serde_json::value::RawValue>,
}

/// Write the checkpoint into `dir`, atomically replacing any previous one.
pub fn save(dir: &Path, ckpt: &Checkpoint) -> Result<(), CheckpointError> {
    let staging = sibling(dir, ".tmp");
    let old = sibling(dir, ".old");
    if staging.exists() {
        fs::remove_dir_all(&staging).map_err(io(&staging))?;
    }
    fs::create_dir_all(&staging).map_err(io(&staging))?;
    let weights = weights_bytes(&ckpt.tensors)?;
    // the checksum covers the state's exact text, embedded verbatim
    let state_text = serde_json::to_string(&ckpt.state).expect("JSON values serialise");
    let state = Envelope {
        weights_checksum: fnv1a(&weights),
        state_checksum: fnv1a(state_text.as_bytes()),
        state: serde_json::value::RawValue::from_string(state_text)
            .expect("serde_json wrote valid JSON"),
    };
    write_synced(&staging.join(WEIGHTS_FILE), &weights)?;
    write_synced(&staging.join(REPLAY_FILE), &ckpt.replay.to_bytes())?;
    let state_bytes = serde_json::to_vec_pretty(&state).expect("JSON values serialise");
    write_synced(&staging.join(STATE_FILE), &state_bytes)?;
    sync_dir(&staging)?;
    if dir.exists() {
        if old.exists() {
            fs::remove_dir_all(&old).map_err(io(&old))?;
        }
        fs::rename(dir, &old).map_err(io(dir))?;
    }
    fs::rename(&staging, dir).map_err(io(dir))?;
    sync_dir(&parent_of(dir))?;
    if old.exists() {
        fs::remove_dir_all(&old).map_err(io(&old))?;
    }
    Ok(())
}

/// The metric history file of the checkpoint `dir`: `DIR.history.jsonl`.
pub fn history_path(dir: &Path) -> PathBuf {
    sibling(dir, ".history.jsonl")
}

/// Appends `records` to the history of the checkpoint `dir`, one JSON line each,
/// and syncs the file; `fresh` starts the file anew (a run's first checkpoint).
pub fn append_history(
    dir: &Path,
    records: &[TrainingEpisode],
    fresh: bool,
) -> Result<(), CheckpointError> {
    let path = history_path(dir);
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).map_err(io(parent))?;
    }
    let mut file = fs::OpenOptions::new()
        .create(true)
        .append(!fresh)
        .write(true)
        .truncate(fresh)
        .open(&path)
        .map_err(io(&path))?;
    let mut text = String::new();
    for r in records {
        text.push_str(&serde_json::to_string(r).expect("a record serialises"));
        text.push('\n');
    }
    file.write_all(text.as_bytes()).map_err(io(&path))?;
    file.sync_all().map_err(io(&path))
}

/// The first `count` episode records of the history of the checkpoint `dir`; the
/// file is cut back to them (lines written after the checkpoint belong to a run
/// that was killed before its next one).
pub fn read_history(dir: &Path, count: usize) -> Result<Vec<TrainingEpisode>, CheckpointError> {
    let path = history_path(dir);
    if count == 0 && !path.exists() {
        return Ok(Vec::new());
    }
    let text = fs::read_to_string(&path).map_err(io(&path))?;
    let bad = |reason: String| CheckpointError::History {
        path: path.clone(),
        reason,
    };
    let mut records = Vec::with_capacity(count);
    let mut kept = 0;
    for (i, line) in text.split_inclusive('\n').take(count).enumerate() {
        let r: TrainingEpisode = serde_json::from_str(line.trim_end())
            .map_err(|e| bad(format!("line {}: {e}", i + 1)))?;
        records.push(r);
        kept += line.len();
    }
    if records.len() < count {
        return Err(bad(format!(
            "{} episode records, the checkpoint counts {count}",
            records.len()
        )));
    }
    if kept < text.len() {
        wisemove_host::atomic::write_bytes(&path, &text.as_bytes()[..kept]).map_err(io(&path))?;
    }
    Ok(records)
}

/// Whether `dir` (or its fallback `DIR.old`) holds a checkpoint.
pub fn exists(dir: &Path) -> bool {
    dir.join(STATE_FILE).exists() || sibling(dir, ".old").join(STATE_FILE).exists()
}

/// The directory holding the checkpoint `dir`: `dir` itself, or `DIR.old` if a
/// save was interrupted.
fn located(dir: &Path) -> Result<PathBuf, CheckpointError> {
    if dir.join(STATE_FILE).exists() {
        return Ok(dir.to_path_buf());
    }
    let old = sibling(dir, ".old");
    if old.join(STATE_FILE).exists() {
        Ok(old)
    } else {
        Err(CheckpointError::Missing(dir.to_path_buf()))
    }
}

/// The state file of the checkpoint directory `dir` (as [`located`] gives it),
/// its state checked against its checksum; and the file's path.
fn read_envelope(dir: &Path) -> Result<(Envelope, PathBuf), CheckpointError> {
    let state_path = dir.join(STATE_FILE);
    let state_bytes = fs::read(&state_path).map_err(io(&state_path))?;
    let env: Envelope =
        serde_json::from_slice(&state_bytes).map_err(|source| CheckpointError::State {
            path: state_path.clone(),
            source,
        })?;
    if fnv1a(env.state.get().as_bytes()) != env.state_checksum {
        return Err(CheckpointError::StateChecksum { path: state_path });
    }
    Ok((env, state_path))
}

/// The part of an algorithm's state every algorithm of this crate writes: the
/// training loop's (DDPG's and DQN's states both hold it as `run`).
#[derive(serde::Deserialize)]
struct WithLoop {
    run: LoopState,
}

/// The environment steps the checkpoint in `dir` (or `DIR.old` if a save was
/// interrupted) has done: the step counter of its training loop's state
/// ([`LoopState::step`]). Only the state file is read (its checksum verified), not
/// the weights or the replay buffer, so this is cheap enough for checking a resume
/// request before any work.
pub fn steps_done(dir: &Path) -> Result<usize, CheckpointError> {
    let (env, path) = read_envelope(&located(dir)?)?;
    let state: WithLoop = serde_json::from_str(env.state.get())
        .map_err(|source| CheckpointError::State { path, source })?;
    Ok(state.run.step)
}

/// Read and verify the checkpoint in `dir` (or `DIR.old` if a save was interrupted).
pub fn load(dir: &Path) -> Result<Checkpoint, CheckpointError> {
    let dir = located(dir)?;
    let (env, state_path) = read_envelope(&dir)?;
    let state: serde_json::Value =
        serde_json::from_str(env.state.get()).map_err(|source| CheckpointError::State {
            path: state_path.clone(),
            source,
        })?;

    let wpath = dir.join(WEIGHTS_FILE);
    let wbytes = fs::read(&wpath).map_err(io(&wpath))?;
    let bad = |reason: String| CheckpointError::Weights {
        path: wpath.clone(),
        reason,
    };
    if fnv1a(&wbytes) != env.weights_checksum {
        return Err(bad(
            "checksum does not match the one recorded in state.json".into(),
        ));
    }
    let (tensors, _) = wisemove_host::tensors::from_bytes(&wbytes).map_err(bad)?;

    let rpath = dir.join(REPLAY_FILE);
    let rbytes = fs::read(&rpath).map_err(io(&rpath))?;
    let replay = ReplayBuffer::from_bytes(&rbytes).map_err(|source| CheckpointError::Replay {
        path: rpath,
        source,
    })?;
    Ok(Checkpoint {
        tensors,
        state,
        replay,
    })
}

/// A loaded checkpoint whose algorithm state has been parsed: what an algorithm
/// restores its agent from ([`restore`]).
pub struct Restore<S> {
    /// The weights, state and replay buffer as read.
    pub checkpoint: Checkpoint,
    /// The algorithm's own state, parsed from `state.json`.
    pub state: S,
    dir: PathBuf,
}

/// Loads the checkpoint in `dir` for `algorithm`: checks that its state names that
/// algorithm (the `"algorithm"` key) before parsing the rest as `S`, so a DQN
/// checkpoint given to DDPG says so instead of failing on a missing field.
pub fn restore<S: serde::de::DeserializeOwned>(
    dir: &Path,
    algorithm: &str,
) -> Result<Restore<S>, CheckpointError> {
    let checkpoint = load(dir)?;
    let written_by = checkpoint
        .state
        .get("algorithm")
        .and_then(serde_json::Value::as_str)
        .unwrap_or("an unknown algorithm");
    if written_by != algorithm {
        return Err(CheckpointError::Mismatch {
            path: dir.to_path_buf(),
            reason: format!("written by {written_by}, not {algorithm}"),
        });
    }
    let state = serde_json::from_value(checkpoint.state.clone()).map_err(|source| {
        CheckpointError::State {
            path: dir.join(STATE_FILE),
            source,
        }
    })?;
    Ok(Restore {
        checkpoint,
        state,
        dir: dir.to_path_buf(),
    })
}

impl<S> Restore<S> {
    /// A [`CheckpointError::Mismatch`] for this checkpoint.
    pub fn mismatch(&self, reason: impl Into<String>) -> CheckpointError {
        CheckpointError::Mismatch {
            path: self.dir.clone(),
            reason: reason.into(),
        }
    }

    /// The checkpoint directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Takes the replay buffer, which must have `capacity` and `dims` (observation
    /// and action widths) as the configuration says.
    pub fn take_replay(
        &mut self,
        capacity: usize,
        dims: (usize, usize),
    ) -> Result<ReplayBuffer, CheckpointError> {
        let replay = &self.checkpoint.replay;
        if replay.capacity() != capacity || replay.dims() != dims {
            return Err(self.mismatch(format!(
                "replay buffer of capacity {} for dimensions {:?}, the configuration needs {capacity} for {dims:?}",
                replay.capacity(),
                replay.dims()
            )));
        }
        let (obs, act) = dims;
        Ok(std::mem::replace(
            &mut self.checkpoint.replay,
            ReplayBuffer::new(0, obs, act),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        Checkpoint {
            tensors: vec![NamedTensor {
                name: "a.0.weight".into(),
                shape: vec![2, 2],
                data: vec![1.0, 2.0, 3.0, 4.0],
            }],
            state: serde_json::json!({"step": 5}),
            replay: ReplayBuffer::new(4, 1, 1),
        }
    }

    #[test]
    fn save_load_round_trip_and_replace() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("ckpt");
        save(&dir, &sample()).unwrap();
        let mut second = sample();
        second.state = serde_json::json!({"step": 9});
        save(&dir, &second).unwrap();
        let back = load(&dir).unwrap();
        assert_eq!(back.state["step"], 9);
        assert_eq!(back.tensors, second.tensors);
        assert!(!sibling(&dir, ".old").exists() && !sibling(&dir, ".tmp").exists());
        // an interrupted save that left only DIR.old still loads
        fs::rename(&dir, sibling(&dir, ".old")).unwrap();
        assert_eq!(load(&dir).unwrap().state["step"], 9);
    }

    #[test]
    fn steps_done_reads_the_loop_step_from_the_state_file_alone() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("ckpt");
        let mut run = LoopState::new(3);
        run.step = 1234;
        let mut ckpt = sample();
        ckpt.state = serde_json::json!({"algorithm": "ddpg", "run": run, "other": [1, 2]});
        save(&dir, &ckpt).unwrap();
        // the weights and replay are not read
        fs::remove_file(dir.join(WEIGHTS_FILE)).unwrap();
        fs::remove_file(dir.join(REPLAY_FILE)).unwrap();
        assert_eq!(steps_done(&dir).unwrap(), 1234);
        // an interrupted save that left only DIR.old
        fs::rename(&dir, sibling(&dir, ".old")).unwrap();
        assert_eq!(steps_done(&dir).unwrap(), 1234);
        fs::remove_dir_all(sibling(&dir, ".old")).unwrap();
        assert!(matches!(
            steps_done(&dir).unwrap_err(),
            CheckpointError::Missing(_)
        ));
        // a state without the loop's, and an edited one, are refused
        save(&dir, &sample()).unwrap();
        assert!(matches!(
            steps_done(&dir).unwrap_err(),
            CheckpointError::State { .. }
        ));
        let state = dir.join(STATE_FILE);
        let text = fs::read_to_string(&state).unwrap();
        assert!(text.contains(r#"{"step":5}"#), "{text}");
        fs::write(&state, text.replace(r#"{"step":5}"#, r#"{"step":6}"#)).unwrap();
        assert!(matches!(
            steps_done(&dir).unwrap_err(),
            CheckpointError::StateChecksum { .. }
        ));
    }

    #[test]
    fn corrupt_or_truncated_files_are_clear_errors() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("ckpt");
        save(&dir, &sample()).unwrap();
        let w = dir.join(WEIGHTS_FILE);
        let bytes = fs::read(&w).unwrap();
        fs::write(&w, &bytes[..bytes.len() - 4]).unwrap();
        let err = load(&dir).unwrap_err().to_string();
        assert!(
            err.contains("weights.safetensors") && err.contains("corrupt or truncated"),
            "{err}"
        );

        save(&dir, &sample()).unwrap();
        let r = dir.join(REPLAY_FILE);
        let bytes = fs::read(&r).unwrap();
        fs::write(&r, &bytes[..bytes.len() - 1]).unwrap();
        let err = load(&dir).unwrap_err().to_string();
        assert!(
            err.contains("replay.bin") && err.contains("truncated"),
            "{err}"
        );

        let err = load(&tmp.path().join("nothing")).unwrap_err();
        assert!(matches!(err, CheckpointError::Missing(_)));
    }
}
