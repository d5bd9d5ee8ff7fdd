//! An indexed max-priority queue of state-action pairs, for prioritized sweeping.
//!
//! A binary max-heap of pair indices with a position table, so that a pair is in the
//! queue at most once and raising its priority is `O(log n)`: inserting a pair that is
//! already queued keeps only the higher of the two priorities (Sutton & Barto 2018,
//! section 8.4). All storage is sized once, for every pair; pushes and pops allocate
//! nothing. Equal priorities pop the lower pair index first, so the order is a function
//! of the pushes alone.
//!
//! ```
//! use mbrl_dyna::PriorityQueue;
//!
//! let mut q = PriorityQueue::new(10);
//! q.push(3, 0.5);
//! q.push(7, 2.0);
//! q.push(3, 0.1); // lower than the queued 0.5: ignored
//! q.push(4, 1.0);
//! assert_eq!(q.len(), 3);
//! assert_eq!(q.pop(), Some((7, 2.0)));
//! assert_eq!(q.pop(), Some((4, 1.0)));
//! assert_eq!(q.pop(), Some((3, 0.5)));
//! assert_eq!(q.pop(), None);
//! ```

use crate::model::NONE;

/// An indexed max-priority queue over the items `0..capacity`; see the
/// [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PriorityQueue {
    /// The heap of items.
    heap: Vec<u32>,
    /// The priority of each queued item.
    priority: Vec<f64>,
    /// The position of each item in `heap`, `NONE` when not queued.
    position: Vec<u32>,
}

impl PriorityQueue {
    /// An empty queue for the items `0..capacity`.
    ///
    /// # Panics
    /// `capacity > u32::MAX` (the agents check their sizes first).
    pub fn new(capacity: usize) -> Self {
        assert!(
            capacity <= u32::MAX as usize,
            "capacity {capacity} too large"
        );
        PriorityQueue {
            heap: Vec::with_capacity(capacity),
            priority: vec![0.0; capacity],
            position: vec![NONE; capacity],
        }
    }

    /// The number of queued items.
    #[inline]
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// `true` if nothing is queued.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// `true` if `item` is queued.
    #[inline]
    pub fn contains(&self, item: usize) -> bool {
        self.position[item] != NONE
    }

    /// The priority of a queued item.
    #[inline]
    pub fn priority(&self, item: usize) -> Option<f64> {
        self.contains(item).then(|| self.priority[item])
    }

    /// Queues `item` with `priority`, or raises its priority if it is queued with a
    /// lower one (a lower or equal priority leaves it unchanged).
    ///
    /// # Panics
    /// `item >= capacity`.
    #[inline]
    pub fn push(&mut self, item: usize, priority: f64) {
        let pos = self.position[item];
        if pos == NONE {
            let at = self.heap.len();
            self.heap.push(item as u32);
            self.position[item] = at as u32;
            self.priority[item] = priority;
            self.sift_up(at);
        } else if priority > self.priority[item] {
            self.priority[item] = priority;
            self.sift_up(pos as usize);
        }
    }

    /// Removes and returns the item of highest priority with its priority.
    #[inline]
    pub fn pop(&mut self) -> Option<(usize, f64)> {
        let top = *self.heap.first()? as usize;
        let last = self.heap.pop().expect("non-empty");
        self.position[top] = NONE;
        if !self.heap.is_empty() {
            self.heap[0] = last;
            self.position[last as usize] = 0;
            self.sift_down(0);
        }
        Some((top, self.priority[top]))
    }

    /// Empties the queue.
    pub fn clear(&mut self) {
        for &i in &self.heap {
            self.position[i as usize] = NONE;
        }
        self.heap.clear();
    }

    /// `true` if item `a` should pop before item `b`.
    #[inline]
    fn before(&self, a: u32, b: u32) -> bool {
        let (pa, pb) = (self.priority[a as usize], self.priority[b as usize]);
        pa > pb || (pa == pb && a < b)
    }

    #[inline]
    fn place(&mut self, at: usize, item: u32) {
        self.heap[at] = item;
        self.position[item as usize] = at as u32;
    }

    fn sift_up(&mut self, mut at: usize) {
        let item = self.heap[at];
        while at > 0 {
            let parent = (at - 1) / 2;
            let p = self.heap[parent];
            if !self.before(item, p) {
                break;
            }
            self.place(at, p);
            at = parent;
        }
        self.place(at, item);
    }

    fn sift_down(&mut self, mut at: usize) {
        let item = self.heap[at];
        let n = self.heap.len();
        loop {
            let left = 2 * at + 1;
            if left >= n {
                break;
            }
            let right = left + 1;
            let child = if right < n && self.before(self.heap[right], self.heap[left]) {
                right
            } else {
                left
            };
            let c = self.heap[child];
            if !self.before(c, item) {
                break;
            }
            self.place(at, c);
            at = child;
        }
        self.place(at, item);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn pops_in_priority_order_with_raises_against_a_sorted_reference() {
        let mut rng = mbrl_core::seed::rng_from_seed(4);
        let n = 200;
        let mut q = PriorityQueue::new(n);
        let mut best = vec![f64::NEG_INFINITY; n];
        for _ in 0..2000 {
            let item = rng.random_range(0..n);
            let p: f64 = rng.random_range(0.0..1.0);
            q.push(item, p);
            best[item] = best[item].max(p);
            if rng.random_bool(0.2) {
                // Pop one and check it is the maximum of the reference.
                let (i, pi) = q.pop().unwrap();
                let m = best.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                assert_eq!(pi, m);
                assert_eq!(best[i], pi);
                best[i] = f64::NEG_INFINITY;
            }
        }
        let mut last = f64::INFINITY;
        let mut count = 0;
        while let Some((i, p)) = q.pop() {
            assert!(p <= last);
            assert_eq!(best[i], p);
            best[i] = f64::NEG_INFINITY;
            last = p;
            count += 1;
        }
        assert!(best.iter().all(|b| *b == f64::NEG_INFINITY));
        assert!(count > 0 && q.is_empty());
    }

    #[test]
    fn clear_and_ties() {
        let mut q = PriorityQueue::new(5);
        for i in [4, 2, 0, 3] {
            q.push(i, 1.0);
        }
        assert_eq!(q.pop(), Some((0, 1.0)));
        assert_eq!(q.pop(), Some((2, 1.0)));
        q.clear();
        assert!(q.is_empty() && !q.contains(3));
        q.push(3, 0.2);
        assert_eq!(q.priority(3), Some(0.2));
    }
}
