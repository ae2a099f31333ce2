//! The stop's priority rule: first come, first served (at the all-way stop of
//! `simple_intersection`; in `two_way_stop` only the minor road stops, so only its
//! vehicles queue).
//!
//! A vehicle joins the queue on the first step on which it is stopped inside its
//! stop region as the first of its lane (no vehicle of its lane ahead of it has yet
//! to enter the intersection: one stopped behind another is not at the line);
//! vehicles that join on the same step are ordered by id. It leaves the
//! queue when it is no longer in its stop region (normally: when it enters the
//! intersection). The vehicle at the head holds priority (`highest_priority` for the
//! ego). The queue has a fixed capacity (the ego plus [`MAX_OTHERS`]), so updating it
//! never allocates.

use crate::scenario::MAX_OTHERS;

/// The ego's id in the queue and in traces' numbering (others are 1, 2, ...).
pub const EGO_ID: u32 = 0;

const CAPACITY: usize = MAX_OTHERS + 1;

/// The FIFO queue of vehicles stopped at their stop line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StopQueue {
    /// `(step joined, id)`, sorted.
    entries: [(u32, u32); CAPACITY],
    len: usize,
}

/// What the queue needs to know about one vehicle on one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QueueCandidate {
    /// The vehicle's id.
    pub id: u32,
    /// Whether it is in its stop region.
    pub in_stop_region: bool,
    /// Whether it is stopped as the first vehicle of its lane (it may join).
    pub stopped: bool,
}

impl StopQueue {
    /// An empty queue.
    pub fn new() -> StopQueue {
        StopQueue::default()
    }

    /// Empties the queue.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// The ids in priority order.
    pub fn ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.entries[..self.len].iter().map(|e| e.1)
    }

    /// Number of queued vehicles.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nobody is queued.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The vehicle holding priority.
    pub fn head(&self) -> Option<u32> {
        (self.len > 0).then(|| self.entries[0].1)
    }

    /// The 0-based place of `id` in the queue.
    pub fn position(&self, id: u32) -> Option<usize> {
        self.entries[..self.len].iter().position(|e| e.1 == id)
    }

    /// Whether `id` is queued.
    pub fn contains(&self, id: u32) -> bool {
        self.position(id).is_some()
    }

    /// Adds `id` as having stopped on `step` (no effect if queued or full).
    pub fn join(&mut self, id: u32, step: u32) {
        if self.contains(id) || self.len == CAPACITY {
            return;
        }
        let key = (step, id);
        let at = self.entries[..self.len]
            .iter()
            .position(|e| *e > key)
            .unwrap_or(self.len);
        self.entries.copy_within(at..self.len, at + 1);
        self.entries[at] = key;
        self.len += 1;
    }

    /// Sets the queue to exactly `ids` in this order, all as having stopped on step 0
    /// (for hand-placed starts; later joins come after them). Ids beyond the capacity
    /// are ignored.
    pub fn set_order(&mut self, ids: &[u32]) {
        self.len = 0;
        for &id in ids.iter().take(CAPACITY) {
            self.entries[self.len] = (0, id);
            self.len += 1;
        }
    }

    /// Removes `id` (no effect if absent).
    pub fn leave(&mut self, id: u32) {
        if let Some(at) = self.position(id) {
            self.entries.copy_within(at + 1..self.len, at);
            self.len -= 1;
        }
    }

    /// One step of the rule: vehicles no longer in their stop region leave; stopped
    /// vehicles in their stop region join (ties on `step` are ordered by id).
    /// Vehicles absent from `candidates` (removed from the world) leave too.
    pub fn update(&mut self, step: u32, candidates: &[QueueCandidate]) {
        let mut i = 0;
        while i < self.len {
            let id = self.entries[i].1;
            let stays = candidates.iter().any(|c| c.id == id && c.in_stop_region);
            if stays {
                i += 1;
            } else {
                self.leave(id);
            }
        }
        for c in candidates {
            if c.in_stop_region && c.stopped {
                self.join(c.id, step);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(id: u32, in_stop_region: bool, stopped: bool) -> QueueCandidate {
        QueueCandidate {
            id,
            in_stop_region,
            stopped,
        }
    }

    #[test]
    fn first_come_first_served_with_ties_by_id() {
        let mut q = StopQueue::new();
        q.update(
            3,
            &[c(4, true, true), c(2, true, false), c(1, false, false)],
        );
        assert_eq!(q.ids().collect::<Vec<_>>(), vec![4]);
        // 2 and 3 stop on the same step: 2 before 3, both after 4
        q.update(5, &[c(4, true, true), c(3, true, true), c(2, true, true)]);
        assert_eq!(q.ids().collect::<Vec<_>>(), vec![4, 2, 3]);
        assert_eq!(q.head(), Some(4));
        // 4 enters the intersection: it leaves, 2 holds priority
        q.update(
            6,
            &[c(4, false, false), c(3, true, true), c(2, true, false)],
        );
        assert_eq!(q.ids().collect::<Vec<_>>(), vec![2, 3]);
        assert_eq!(q.position(3), Some(1));
        // a vehicle removed from the world leaves
        q.update(7, &[c(3, true, true)]);
        assert_eq!(q.ids().collect::<Vec<_>>(), vec![3]);
    }

    #[test]
    fn joining_twice_keeps_the_first_time() {
        let mut q = StopQueue::new();
        q.join(1, 1);
        q.join(2, 2);
        q.join(1, 9);
        assert_eq!(q.ids().collect::<Vec<_>>(), vec![1, 2]);
        q.leave(1);
        q.leave(5);
        assert_eq!(q.ids().collect::<Vec<_>>(), vec![2]);
    }
}
