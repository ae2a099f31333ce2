//! A fixed-capacity ring buffer of transitions, sampled uniformly with a seeded RNG,
//! and its binary file format (`replay.bin`).
//!
//! Format (little endian): magic `WMREPLAY`, version `u32`, then `u64` capacity,
//! obs_dim, act_dim, len, next (write position), then `len` rows of each column
//! (obs, actions, rewards, next_obs as f32; terminated as u8; next_masks as u64), and
//! finally an FNV-1a 64 checksum of all preceding bytes. A truncated or corrupt file
//! is reported as a [`ReplayError`] before anything is allocated from its lengths.

use rand::Rng;

use wisemove_host::checksum::fnv1a;

use crate::env::Mask;

const MAGIC: &[u8; 8] = b"WMREPLAY";
const VERSION: u32 = 1;
const HEADER_LEN: usize = 8 + 4 + 5 * 8;

/// A replay file that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file does not start with the replay magic bytes.
    #[error("not a replay buffer file (bad magic bytes)")]
    BadMagic,
    /// The file was written by another format version.
    #[error("replay buffer format version {found}, expected {expected}")]
    Version {
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        expected: u32,
    },
    /// The file is shorter or longer than its header says.
    #[error("replay buffer file is truncated or has trailing bytes: header implies {expected} bytes, file has {found}")]
    Length {
        /// Bytes the header implies.
        expected: u64,
        /// Bytes in the file.
        found: u64,
    },
    /// The header's numbers are inconsistent (e.g. more rows than capacity).
    #[error("replay buffer header is inconsistent: {0}")]
    Header(String),
    /// The checksum does not match the contents.
    #[error("replay buffer checksum mismatch (file is corrupt)")]
    Checksum,
}

/// One transition to store.
#[derive(Debug, Clone, Copy)]
pub struct Transition<'a> {
    /// Observation before the action.
    pub obs: &'a [f32],
    /// Action taken (DDPG: normalised to [-1, 1]; DQN: one entry, the action index).
    pub action: &'a [f32],
    /// Reward received.
    pub reward: f32,
    /// Observation after the action.
    pub next_obs: &'a [f32],
    /// The next state is terminal (no bootstrapping).
    pub terminated: bool,
    /// The episode was cut off (time limit) at the next state: it is the last of
    /// its episode but not terminal (n-step returns stop there and bootstrap).
    pub truncated: bool,
    /// Valid actions in the next state (DQN masks its bootstrap target with it).
    pub next_mask: Mask,
}

/// A sampled minibatch, row-major, reused between samples to avoid allocation.
#[derive(Debug, Clone, Default)]
pub struct Batch {
    /// Number of rows.
    pub size: usize,
    /// `size × obs_dim` observations.
    pub obs: Vec<f32>,
    /// `size × act_dim` actions.
    pub actions: Vec<f32>,
    /// `size` rewards.
    pub rewards: Vec<f32>,
    /// `size × obs_dim` next observations.
    pub next_obs: Vec<f32>,
    /// `size` entries, 1.0 where the next state is terminal.
    pub terminated: Vec<f32>,
    /// `size` bootstrap discounts `γᵏ`, `k` the steps from `obs` to `next_obs`
    /// (filled by [`ReplayBuffer::sample_n_step`] only).
    pub discounts: Vec<f32>,
    /// `size` next-state action masks.
    pub next_masks: Vec<Mask>,
    /// The rows drawn.
    pub sampled: Vec<usize>,
}

/// The replay buffer: columns of `capacity` rows; the oldest row is overwritten when full.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayBuffer {
    capacity: usize,
    obs_dim: usize,
    act_dim: usize,
    len: usize,
    next: usize,
    obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    next_obs: Vec<f32>,
    /// [`END_NONE`], [`END_TERMINATED`] or [`END_TRUNCATED`] per row.
    terminated: Vec<u8>,
    next_masks: Vec<Mask>,
}

/// Row flag: the episode goes on after this transition.
const END_NONE: u8 = 0;
/// Row flag: the next state is terminal.
const END_TERMINATED: u8 = 1;
/// Row flag: the episode was truncated at the next state (not terminal).
const END_TRUNCATED: u8 = 2;

fn end_flag(t: &Transition<'_>) -> u8 {
    if t.terminated {
        END_TERMINATED
    } else if t.truncated {
        END_TRUNCATED
    } else {
        END_NONE
    }
}

impl ReplayBuffer {
    /// An empty buffer. Memory grows with use up to `capacity` rows.
    pub fn new(capacity: usize, obs_dim: usize, act_dim: usize) -> Self {
        Self {
            capacity: capacity.max(1),
            obs_dim,
            act_dim,
            len: 0,
            next: 0,
            obs: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            next_obs: Vec::new(),
            terminated: Vec::new(),
            next_masks: Vec::new(),
        }
    }

    /// Rows stored.
    pub fn len(&self) -> usize {
        self.len
    }
    /// No rows stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// `(obs_dim, act_dim)` of the rows.
    pub fn dims(&self) -> (usize, usize) {
        (self.obs_dim, self.act_dim)
    }
    /// Largest number of rows.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Store a transition, overwriting the oldest when full. Slices must have the
    /// buffer's dimensions (the trainers guarantee it).
    pub fn push(&mut self, t: Transition<'_>) {
        debug_assert_eq!(t.obs.len(), self.obs_dim);
        debug_assert_eq!(t.action.len(), self.act_dim);
        if self.len < self.capacity {
            self.obs.extend_from_slice(t.obs);
            self.actions.extend_from_slice(t.action);
            self.rewards.push(t.reward);
            self.next_obs.extend_from_slice(t.next_obs);
            self.terminated.push(end_flag(&t));
            self.next_masks.push(t.next_mask);
            self.len += 1;
        } else {
            let i = self.next;
            let (o, a) = (self.obs_dim, self.act_dim);
            self.obs[i * o..(i + 1) * o].copy_from_slice(t.obs);
            self.actions[i * a..(i + 1) * a].copy_from_slice(t.action);
            self.rewards[i] = t.reward;
            self.next_obs[i * o..(i + 1) * o].copy_from_slice(t.next_obs);
            self.terminated[i] = end_flag(&t);
            self.next_masks[i] = t.next_mask;
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// Mark the newest row as the last of its episode (truncated) unless it already
    /// ends one: for a run stopped mid-episode, so that n-step windows
    /// ([`ReplayBuffer::sample_n_step`]) do not continue into the next episode.
    pub fn cut_episode(&mut self) {
        if self.len > 0 {
            let newest = (self.next + self.capacity - 1) % self.capacity;
            if self.terminated[newest] == END_NONE {
                self.terminated[newest] = END_TRUNCATED;
            }
        }
    }

    /// Fill `out` with `size` rows drawn uniformly with replacement. The buffer must
    /// not be empty.
    pub fn sample(&self, size: usize, rng: &mut impl Rng, out: &mut Batch) {
        let (o, a) = (self.obs_dim, self.act_dim);
        out.size = size;
        out.obs.clear();
        out.actions.clear();
        out.rewards.clear();
        out.next_obs.clear();
        out.terminated.clear();
        out.next_masks.clear();
        out.sampled.clear();
        // The rows are drawn first (the same draws in the same order), then copied
        // with the observations of the row PREFETCH_AHEAD places on asked for
        // ahead: the copies of rows scattered over a large buffer wait for a few
        // cache misses at a time, not for one after the other.
        out.sampled
            .extend((0..size).map(|_| rng.random_range(0..self.len)));
        let ahead = |q: usize| {
            if let Some(&i) = out.sampled.get(q) {
                prefetch(&self.obs[i * o..(i + 1) * o]);
                prefetch(&self.next_obs[i * o..(i + 1) * o]);
            }
        };
        (0..PREFETCH_AHEAD).for_each(ahead);
        for (q, &i) in out.sampled.iter().enumerate() {
            ahead(q + PREFETCH_AHEAD);
            out.obs.extend_from_slice(&self.obs[i * o..(i + 1) * o]);
            out.actions
                .extend_from_slice(&self.actions[i * a..(i + 1) * a]);
            out.rewards.push(self.rewards[i]);
            out.next_obs
                .extend_from_slice(&self.next_obs[i * o..(i + 1) * o]);
            out.terminated
                .push(f32::from(self.terminated[i] == END_TERMINATED));
            out.next_masks.push(self.next_masks[i]);
        }
    }

    /// Like [`ReplayBuffer::sample`], but each row is an `n`-step transition: from
    /// a uniformly drawn row `i`, the rewards of rows `i, i+1, …` are summed with
    /// discount `gamma` for up to `n` rows, stopping after the row that ends its
    /// episode (terminated or truncated) or at the newest row; `next_obs`,
    /// `terminated` and `next_masks` are those of the last row summed and
    /// `discounts` holds `gammaᵏ` for the `k` rows summed. `n = 1` is the one-step
    /// transition with discount `gamma`.
    pub fn sample_n_step(
        &self,
        size: usize,
        n: usize,
        gamma: f32,
        rng: &mut impl Rng,
        out: &mut Batch,
    ) {
        let o = self.obs_dim;
        self.sample(size, rng, out);
        out.discounts.clear();
        out.discounts.resize(size, gamma);
        if n <= 1 {
            return;
        }
        // the newest row: the window never passes it
        let newest = (self.next + self.capacity - 1) % self.capacity;
        for (row, start) in out.sampled.iter().enumerate() {
            let mut i = *start;
            let (mut ret, mut disc) = (self.rewards[i], gamma);
            for _ in 1..n {
                if self.terminated[i] != END_NONE || i == newest {
                    break;
                }
                i = (i + 1) % self.capacity;
                ret += disc * self.rewards[i];
                disc *= gamma;
            }
            out.rewards[row] = ret;
            out.discounts[row] = disc;
            out.next_obs[row * o..(row + 1) * o]
                .copy_from_slice(&self.next_obs[i * o..(i + 1) * o]);
            out.terminated[row] = f32::from(self.terminated[i] == END_TERMINATED);
            out.next_masks[row] = self.next_masks[i];
        }
    }

    /// The file representation (see the module docs).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(
            HEADER_LEN + self.len * (8 + 4 * (2 * self.obs_dim + self.act_dim + 1) + 1) + 8,
        );
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&VERSION.to_le_bytes());
        for v in [
            self.capacity,
            self.obs_dim,
            self.act_dim,
            self.len,
            self.next,
        ] {
            b.extend_from_slice(&(v as u64).to_le_bytes());
        }
        for col in [&self.obs, &self.actions, &self.rewards, &self.next_obs] {
            for x in col.iter() {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        b.extend_from_slice(&self.terminated);
        for m in &self.next_masks {
            b.extend_from_slice(&m.bits().to_le_bytes());
        }
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    /// Parse the file representation, checking magic, version, lengths and checksum.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ReplayError> {
        if bytes.len() < 8 || &bytes[..8] != MAGIC {
            return Err(ReplayError::BadMagic);
        }
        if bytes.len() < HEADER_LEN {
            return Err(ReplayError::Length {
                expected: HEADER_LEN as u64 + 8,
                found: bytes.len() as u64,
            });
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != VERSION {
            return Err(ReplayError::Version {
                found: version,
                expected: VERSION,
            });
        }
        let word = |k: usize| {
            u64::from_le_bytes(bytes[12 + 8 * k..20 + 8 * k].try_into().expect("8 bytes"))
        };
        let (capacity, obs_dim, act_dim, len, next) = (word(0), word(1), word(2), word(3), word(4));
        if len > capacity || next >= capacity.max(1) || capacity == 0 {
            return Err(ReplayError::Header(format!(
                "len {len}, next {next}, capacity {capacity}"
            )));
        }
        let row = 4u128 * (2 * obs_dim as u128 + act_dim as u128 + 1) + 1 + 8;
        let expected = HEADER_LEN as u128 + len as u128 * row + 8;
        if expected != bytes.len() as u128 {
            return Err(ReplayError::Length {
                expected: expected.min(u64::MAX as u128) as u64,
                found: bytes.len() as u64,
            });
        }
        let body_end = bytes.len() - 8;
        let sum = u64::from_le_bytes(bytes[body_end..].try_into().expect("8 bytes"));
        if sum != fnv1a(&bytes[..body_end]) {
            return Err(ReplayError::Checksum);
        }
        let (len, obs_dim, act_dim) = (len as usize, obs_dim as usize, act_dim as usize);
        let mut pos = HEADER_LEN;
        let mut f32s = |n: usize| {
            let v: Vec<f32> = bytes[pos..pos + 4 * n]
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
                .collect();
            pos += 4 * n;
            v
        };
        let obs = f32s(len * obs_dim);
        let actions = f32s(len * act_dim);
        let rewards = f32s(len);
        let next_obs = f32s(len * obs_dim);
        let start = HEADER_LEN + 4 * len * (2 * obs_dim + act_dim + 1);
        let terminated = bytes[start..start + len].to_vec();
        let next_masks = bytes[start + len..start + len + 8 * len]
            .chunks_exact(8)
            .map(|c| Mask::from_bits(u64::from_le_bytes(c.try_into().expect("8 bytes"))))
            .collect();
        Ok(Self {
            capacity: capacity as usize,
            obs_dim,
            act_dim,
            len,
            next: next as usize,
            obs,
            actions,
            rewards,
            next_obs,
            terminated,
            next_masks,
        })
    }
}

/// Rows of [`ReplayBuffer::sample`] whose observations are prefetched ahead of the
/// one being copied.
const PREFETCH_AHEAD: usize = 4;

/// Ask for the cache lines of `row` ahead of their use (a hint: no effect on
/// the numbers; nothing where the target has no prefetch instruction).
#[inline(always)]
fn prefetch(row: &[f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // 16 f32 per 64-byte line
        // every 16th entry and the last: one address in each line the row touches
        for x in row.iter().step_by(16).chain(row.last()) {
            // SAFETY: SSE is part of x86-64; a prefetch never faults, and the
            // address is inside `row`.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(std::ptr::from_ref(x).cast()) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = row;
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn filled(n: usize) -> ReplayBuffer {
        let mut r = ReplayBuffer::new(5, 2, 1);
        for i in 0..n {
            let x = i as f32;
            r.push(Transition {
                obs: &[x, x + 0.5],
                action: &[-x],
                reward: 10.0 * x,
                next_obs: &[x + 1.0, x + 1.5],
                terminated: i % 2 == 0,
                truncated: false,
                next_mask: Mask::from_bits(i as u64),
            });
        }
        r
    }

    #[test]
    fn ring_overwrites_oldest_and_samples_consistent_rows() {
        let r = filled(7);
        assert_eq!(r.len(), 5);
        // rows 0 and 1 were overwritten by transitions 5 and 6
        assert_eq!(r.rewards, vec![50.0, 60.0, 20.0, 30.0, 40.0]);
        let mut b = Batch::default();
        r.sample(64, &mut rand_chacha::ChaCha8Rng::seed_from_u64(1), &mut b);
        for k in 0..64 {
            let x = b.obs[2 * k];
            assert_eq!(b.rewards[k], 10.0 * x);
            assert_eq!(b.actions[k], -x);
            assert_eq!(b.next_obs[2 * k + 1], x + 1.5);
            assert_eq!(b.next_masks[k].bits(), x as u64);
            assert_eq!(
                b.terminated[k],
                if (x as usize) % 2 == 0 { 1.0 } else { 0.0 }
            );
            assert!(x >= 2.0);
        }
    }

    #[test]
    fn n_step_windows_stop_at_episode_ends_and_the_newest_row() {
        // episode A: rows 0-2 (truncated after row 2), episode B: rows 3-4
        // (terminated after row 4), row 5 the newest (episode C goes on)
        let mut r = ReplayBuffer::new(10, 1, 1);
        for i in 0..6 {
            let x = i as f32;
            r.push(Transition {
                obs: &[x],
                action: &[0.0],
                reward: 1.0 + x,
                next_obs: &[x + 0.5],
                terminated: i == 4,
                truncated: i == 2,
                next_mask: Mask::from_bits(i as u64),
            });
        }
        let mut b = Batch::default();
        r.sample_n_step(
            200,
            3,
            0.5,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(2),
            &mut b,
        );
        for k in 0..200 {
            let start = b.sampled[k];
            let (end, ret, disc) = match start {
                0 => (2, 1.0 + 0.5 * 2.0 + 0.25 * 3.0, 0.125),
                1 => (2, 2.0 + 0.5 * 3.0, 0.25),
                2 => (2, 3.0, 0.5),
                3 => (4, 4.0 + 0.5 * 5.0, 0.25),
                4 => (4, 5.0, 0.5),
                _ => (5, 6.0, 0.5),
            };
            assert_eq!(b.obs[k], start as f32);
            assert_eq!(b.next_obs[k], end as f32 + 0.5, "row {start}");
            assert_eq!(b.rewards[k], ret, "row {start}");
            assert_eq!(b.discounts[k], disc, "row {start}");
            assert_eq!(b.terminated[k], f32::from(end == 4));
            assert_eq!(b.next_masks[k].bits(), end as u64);
        }
        // a cut ends the window like a truncation
        r.cut_episode();
        r.sample_n_step(
            200,
            3,
            0.5,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(2),
            &mut b,
        );
        assert_eq!(r.terminated[5], END_TRUNCATED);
        // one step is the plain sample with discount γ
        let mut one = Batch::default();
        r.sample_n_step(
            50,
            1,
            0.5,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(2),
            &mut one,
        );
        let mut plain = Batch::default();
        r.sample(
            50,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(2),
            &mut plain,
        );
        assert_eq!((one.rewards, one.next_obs), (plain.rewards, plain.next_obs));
        assert!(one.discounts.iter().all(|&d| d == 0.5));
    }

    #[test]
    fn file_round_trips_and_detects_truncation_and_corruption() {
        let r = filled(7);
        let bytes = r.to_bytes();
        assert_eq!(ReplayBuffer::from_bytes(&bytes).unwrap(), r);
        let cut = &bytes[..bytes.len() - 3];
        assert!(matches!(
            ReplayBuffer::from_bytes(cut),
            Err(ReplayError::Length { .. })
        ));
        let mut bad = bytes.clone();
        bad[HEADER_LEN + 5] ^= 0x10;
        assert!(matches!(
            ReplayBuffer::from_bytes(&bad),
            Err(ReplayError::Checksum)
        ));
        assert!(matches!(
            ReplayBuffer::from_bytes(b"hello"),
            Err(ReplayError::BadMagic)
        ));
        let mut huge = bytes;
        huge[12 + 24..12 + 32].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(ReplayBuffer::from_bytes(&huge).is_err());
    }
}
