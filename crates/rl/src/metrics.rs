//! Metrics of a training run: one record per finished episode, written as CSV and
//! JSON. (The training curve picture is drawn by `wisemove_experiments::plot`.)

use std::path::Path;

use serde::{Deserialize, Serialize};

use wisemove_host::atomic::{write_bytes, WriteError};

/// Episodes in the rolling success rate and the curve's rolling mean.
pub const ROLLING_WINDOW: usize = 100;

/// One finished training episode: its return, length, success and the mean losses
/// of the updates during it (a line of a run's `metrics.csv`; the evaluation of
/// a trained policy records its episodes as `wisemove_experiments::evaluate::EpisodeRecord`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingEpisode {
    /// Environment steps done when the episode ended.
    pub step: usize,
    /// Episode number, from 0.
    pub episode: usize,
    /// Sum of rewards.
    #[serde(rename = "return")]
    pub ret: f32,
    /// Steps in the episode.
    pub length: usize,
    /// Whether it succeeded, where the task defines success.
    pub success: Option<bool>,
    /// Success rate over the last [`ROLLING_WINDOW`] episodes that define success.
    pub success_rate: Option<f32>,
    /// Mean value loss (DDPG critic / DQN TD loss) of the updates in the episode.
    pub value_loss: Option<f32>,
    /// Mean policy loss (DDPG actor) of the updates in the episode.
    pub policy_loss: Option<f32>,
    /// The episode's cost (the sum of its steps' costs), under a cost limit
    /// ([`crate::lagrangian`]); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<f32>,
    /// The Lagrange multiplier λ after this episode's update, under a cost limit;
    /// absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda: Option<f32>,
}

/// The metric history of a run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Finished episodes in order.
    pub episodes: Vec<TrainingEpisode>,
}

fn opt<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

impl Metrics {
    /// Rolling success rate if a record with `success` were appended.
    pub fn success_rate_with(&self, success: Option<bool>) -> Option<f32> {
        let recent: Vec<bool> = self
            .episodes
            .iter()
            .rev()
            .filter_map(|e| e.success)
            .take(ROLLING_WINDOW - usize::from(success.is_some()))
            .chain(success)
            .collect();
        (!recent.is_empty())
            .then(|| recent.iter().filter(|s| **s).count() as f32 / recent.len() as f32)
    }

    /// CSV with a header: step,episode,return,length,success,success_rate,value_loss,policy_loss,
    /// and cost,lambda when a record has them (a run under a cost limit).
    pub fn to_csv(&self) -> String {
        let constrained = self.episodes.iter().any(|e| e.lambda.is_some());
        let mut s =
            String::from("step,episode,return,length,success,success_rate,value_loss,policy_loss");
        s += if constrained { ",cost,lambda\n" } else { "\n" };
        for e in &self.episodes {
            s += &format!(
                "{},{},{},{},{},{},{},{}",
                e.step,
                e.episode,
                e.ret,
                e.length,
                opt(e.success),
                opt(e.success_rate),
                opt(e.value_loss),
                opt(e.policy_loss)
            );
            if constrained {
                s += &format!(",{},{}", opt(e.cost), opt(e.lambda));
            }
            s.push('\n');
        }
        s
    }

    /// Writes `metrics.csv` and `metrics.json` into `dir` (atomically each,
    /// through [`wisemove_host::atomic`]), creating `dir` if needed.
    pub fn write_records(&self, dir: &Path) -> Result<(), WriteError> {
        std::fs::create_dir_all(dir).map_err(WriteError::at(dir))?;
        let csv = dir.join("metrics.csv");
        write_bytes(&csv, self.to_csv().as_bytes()).map_err(WriteError::at(&csv))?;
        let json = dir.join("metrics.json");
        let text = serde_json::to_vec_pretty(self).expect("metrics serialise");
        write_bytes(&json, &text).map_err(WriteError::at(&json))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(i: usize, success: Option<bool>) -> TrainingEpisode {
        TrainingEpisode {
            step: 10 * (i + 1),
            episode: i,
            ret: i as f32 - 3.0,
            length: 10,
            success,
            success_rate: None,
            value_loss: Some(0.5),
            policy_loss: None,
            cost: None,
            lambda: None,
        }
    }

    #[test]
    fn csv_json_and_success_rate() {
        let mut m = Metrics::default();
        assert_eq!(m.success_rate_with(None), None);
        for i in 0..6 {
            let s = Some(i % 3 == 0);
            let mut r = record(i, s);
            r.success_rate = m.success_rate_with(s);
            m.episodes.push(r);
        }
        assert_eq!(m.episodes[5].success_rate, Some(2.0 / 6.0));
        let csv = m.to_csv();
        assert_eq!(csv.lines().count(), 7);
        assert!(csv
            .lines()
            .nth(1)
            .unwrap()
            .starts_with("10,0,-3,10,true,1,0.5,"));
        let tmp = tempfile::tempdir().unwrap();
        m.write_records(tmp.path()).unwrap();
        let back: Metrics =
            serde_json::from_slice(&std::fs::read(tmp.path().join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(back, m);
    }
}
