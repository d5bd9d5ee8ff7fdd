//! The blocks of a plan's loops, shared with helper threads that stay awake between loops.
//!
//! A plan is a few hundred microseconds of work in a few short loops: with CEM, one
//! loop per generation that draws the noise of each block of the population
//! ([`BLOCK`](crate::rollout::BLOCK) candidates) and rolls the block out, 5 loops of
//! about 50 microseconds for the benchmark problem, separated by the optimizer's few
//! microseconds of serial `tell`. A loop handed to rayon's pool has to wake a worker that
//! fell asleep between loops, and on a virtual machine that costs tens of microseconds,
//! as long as the loop itself: with one rayon loop per region a plan did not run faster
//! on 2 threads than on 1 (`docs/BENCHMARKS.md`).
//!
//! With the `parallel` feature the thread that plans coordinates a *team*: on its first
//! loop it recruits `threads - 1` helpers (rayon jobs spawned into the pool it runs in,
//! `threads` being `rayon::current_num_threads()`). Every loop is then published to the
//! team; the coordinator claims its blocks one at a time from the front and the helpers
//! from the back (so each thread finds the same blocks' buffers in its cache from loop to
//! loop), and the coordinator returns once every block has run. Between loops a helper
//! spins, so the next loop starts within a fraction of a microsecond, and it returns its
//! thread to rayon after [`LINGER`] without a loop, or at once if that thread is busy
//! with something else. A block computes the same whichever thread claims it (every
//! block's randomness comes from its own seed), so results do not depend on the number
//! of threads; with one thread, without the feature, or inside a block, a loop simply
//! runs its blocks in order.
//!
//! Recruiting a helper allocates the rayon job that carries it, which happens on the
//! first plan and again after the planner was idle for longer than [`LINGER`]. A control
//! loop that must not allocate at all, or that wants the helpers awake across gaps
//! longer than that, runs inside [`with_helpers`], which keeps them until it returns (at
//! the price of the spinning: a helper holds a core while it waits).
//!
//! ```
//! use mbrl_core::control::{Dynamics, QuadraticCost};
//! use mbrl_mpc::{Mpc, MpcConfig, ShootingCem, ShootingCemConfig, Spread, team::with_helpers};
//!
//! /// x' = x + 0.1 u.
//! #[derive(Clone)]
//! struct Integrator;
//! impl Dynamics for Integrator {
//!     fn state_dim(&self) -> usize { 1 }
//!     fn action_dim(&self) -> usize { 1 }
//!     fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) { next[0] = x[0] + 0.1 * u[0]; }
//! }
//!
//! let cost = QuadraticCost::diagonal(&[1.0], &[0.01]).unwrap();
//! let cem = ShootingCem::new(10, ShootingCemConfig::default()).unwrap();
//! let config = MpcConfig {
//!     horizon: 10,
//!     spread: Spread::Absolute(0.3),
//!     initial_spread: Spread::Absolute(1.0),
//!     ..MpcConfig::default()
//! };
//! let mut mpc = Mpc::new(Integrator, cost, cem, config).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! // The whole closed loop with the helpers held awake.
//! let x = with_helpers(|| {
//!     let (mut x, mut next, mut u) = ([1.0], [0.0], [0.0]);
//!     for _ in 0..30 {
//!         mpc.act_into(&x, &mut u, &mut rng).unwrap();
//!         Integrator.step(&x, &u, &mut next);
//!         x = next;
//!     }
//!     x[0]
//! });
//! assert!(x.abs() < 0.1, "{x}");
//! ```

// The one module of the crate with unsafe code: a loop's task lives on the
// coordinator's stack and is reached by the helpers through a raw pointer, and the
// blocks of a slice are handed out as disjoint `&mut` chunks by index. The invariants
// are stated where they are used.
#![allow(unsafe_code)]

use std::marker::PhantomData;
use std::time::Duration;

/// How long a helper that has no loop to work on keeps spinning before it returns its
/// thread to rayon: 200 microseconds, a few times what waking a sleeping thread costs
/// on the virtual machines this was measured on, so that the gaps between a closed
/// loop's plans are bridged while an idle planner gives the core back quickly.
pub const LINGER: Duration = Duration::from_micros(200);

/// Runs `f` with this thread's helpers held: recruited on the first loop inside `f` (if
/// there are none yet), they do not return to rayon before `f` does, however long the
/// gaps between loops are. The team is the calling thread's, so call it on the thread
/// that plans (inside `ThreadPool::install` when the planning runs in a pool, not around
/// it). Without the `parallel` feature, or on one thread, it just runs `f`. Nested calls
/// are fine; the outermost one releases the helpers.
pub fn with_helpers<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(feature = "parallel")]
    {
        let _hold = pool::Hold::new();
        f()
    }
    #[cfg(not(feature = "parallel"))]
    {
        f()
    }
}

/// A slice handed out to a loop's blocks by index: block `i` is a piece of it, or one
/// of its items, that no other block touches.
///
/// # Safety
/// `get(i)` for distinct `i < count()` must return values that may be used at the same
/// time from different threads (disjoint `&mut` pieces, or shared `&` pieces of `Sync`
/// data).
pub(crate) unsafe trait Parts: Sync {
    /// What a block receives.
    type Item;
    /// How many blocks the parts cover.
    fn count(&self) -> usize;
    /// Block `i`.
    ///
    /// # Safety
    /// `i < count()`, and no other call with the same `i` is alive.
    unsafe fn get(&self, i: usize) -> Self::Item;
}

/// A mutable slice cut into chunks of `width` (the last may be shorter).
pub(crate) struct ChunksMut<'a, T> {
    ptr: *mut T,
    len: usize,
    width: usize,
    _borrow: PhantomData<&'a mut [T]>,
}

impl<'a, T> ChunksMut<'a, T> {
    /// `slice` in chunks of `width` (at least 1).
    pub(crate) fn new(slice: &'a mut [T], width: usize) -> Self {
        ChunksMut {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            width: width.max(1),
            _borrow: PhantomData,
        }
    }
}

// SAFETY: the chunks handed out are disjoint `&mut [T]`, which may be sent to another
// thread when `T: Send`.
unsafe impl<T: Send> Sync for ChunksMut<'_, T> {}

// SAFETY: chunk `i` is `[i * width, min((i + 1) * width, len))`; distinct `i` give
// disjoint ranges inside the borrowed slice.
unsafe impl<'a, T: Send> Parts for ChunksMut<'a, T> {
    type Item = &'a mut [T];
    fn count(&self) -> usize {
        self.len.div_ceil(self.width)
    }
    unsafe fn get(&self, i: usize) -> &'a mut [T] {
        let start = i * self.width;
        let end = (start + self.width).min(self.len);
        // SAFETY: `i < count()` puts the range inside the slice, and the caller holds
        // no other reference to chunk `i`.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), end - start) }
    }
}

/// A shared slice, one item per block.
pub(crate) struct Items<'a, T>(pub(crate) &'a [T]);

// SAFETY: shared references to `Sync` items may be used from any thread at once.
unsafe impl<'a, T: Sync> Parts for Items<'a, T> {
    type Item = &'a T;
    fn count(&self) -> usize {
        self.0.len()
    }
    unsafe fn get(&self, i: usize) -> &'a T {
        &self.0[i]
    }
}

macro_rules! tuple_parts {
    ($($p:ident $i:tt),+) => {
        // SAFETY: each member hands out its own block `i`; members are distinct borrows.
        unsafe impl<$($p: Parts),+> Parts for ($($p,)+) {
            type Item = ($($p::Item,)+);
            fn count(&self) -> usize {
                let mut n = usize::MAX;
                $(n = n.min(self.$i.count());)+
                n
            }
            unsafe fn get(&self, i: usize) -> Self::Item {
                // SAFETY: `i < count()` bounds every member's count; the caller's
                // exclusivity for `i` carries over to every member.
                unsafe { ($(self.$i.get(i),)+) }
            }
        }
    };
}
tuple_parts!(A 0, B 1);
tuple_parts!(A 0, B 1, C 2);
tuple_parts!(A 0, B 1, C 2, D 3);

/// The span, in bytes, that two threads' writes must not share: two cache lines, since
/// the adjacent-line prefetcher moves lines in pairs.
const SPAN: usize = 128;

/// A buffer whose data starts on a [`SPAN`] boundary with a span of padding after it,
/// so that blocks cut from it at multiples of `SPAN` bytes, and other buffers, never
/// share a cache line: threads writing neighbouring blocks would otherwise pass the
/// line between them on every write (false sharing; it made the double integrator's
/// rollouts 4 times slower on two threads).
#[derive(Debug, Default)]
pub(crate) struct LineBuf<T> {
    buf: Vec<T>,
    start: usize,
    len: usize,
}

impl<T: Copy> LineBuf<T> {
    /// `len` copies of `value`.
    pub(crate) fn new(len: usize, value: T) -> Self {
        let pad = SPAN.div_ceil(size_of::<T>().max(1));
        let buf = vec![value; len + 2 * pad];
        let start = buf.as_ptr().align_offset(SPAN).min(pad);
        LineBuf { buf, start, len }
    }

    /// Resizes to `len` (new entries are `value`); reallocates when `len` changes.
    pub(crate) fn resize(&mut self, len: usize, value: T) {
        if len != self.len || self.buf.is_empty() {
            let mut new = LineBuf::new(len, value);
            let keep = len.min(self.len);
            new[..keep].copy_from_slice(&self[..keep]);
            *self = new;
        }
    }
}

impl<T: Copy> Clone for LineBuf<T> {
    fn clone(&self) -> Self {
        match self.buf.first() {
            None => LineBuf {
                buf: Vec::new(),
                start: 0,
                len: 0,
            },
            Some(&v) => {
                let mut new = LineBuf::new(self.len, v);
                new.copy_from_slice(self);
                new
            }
        }
    }
}

impl<T> std::ops::Deref for LineBuf<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.buf[self.start..self.start + self.len]
    }
}

impl<T> std::ops::DerefMut for LineBuf<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.buf[self.start..self.start + self.len]
    }
}

/// Runs `f(i, block i)` for the blocks `0..n` of `parts`, each exactly once: on this
/// thread's team with the `parallel` feature (see the [module docs](self)), else in order.
///
/// # Panics
/// If `parts` has fewer than `n` blocks (a bug of the caller), or, after every block
/// has run, with the payload of the first block that panicked.
pub(crate) fn for_each<P: Parts>(n: usize, parts: P, f: impl Fn(usize, P::Item) + Sync) {
    assert!(
        n <= parts.count(),
        "{n} blocks of {} parts (an mbrl-mpc bug)",
        parts.count()
    );
    // SAFETY: both paths below call the task once for each `i < n`, so each block is
    // handed out once.
    let task = |i: usize| f(i, unsafe { parts.get(i) });
    #[cfg(feature = "parallel")]
    if pool::run(n, &task) {
        return;
    }
    let mut first = None;
    for i in 0..n {
        if let Err(p) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| task(i))) {
            first.get_or_insert(p);
        }
    }
    if let Some(p) = first {
        std::panic::resume_unwind(p);
    }
}

#[cfg(feature = "parallel")]
mod pool {
    use std::any::Any;
    use std::cell::{Cell, RefCell};
    use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
    use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize, Ordering};
    use std::sync::{Arc, Mutex};
    use std::thread::{self, ThreadId};
    use std::time::Instant;

    use super::LINGER;

    /// A loop as the team sees it: the task of one block, by index.
    struct Job<'a> {
        task: &'a (dyn Fn(usize) + Sync),
    }

    /// The shared state of a coordinator's team.
    ///
    /// `word` packs the loop being worked on: `epoch << 48 | n << 32 | front << 16 |
    /// back`: `n` blocks, of which `0..front` have been claimed by the coordinator
    /// (which takes them in order) and the last `back` by the helpers (from the end
    /// down), so that over a plan's loops each thread keeps working on the same blocks
    /// and finds them in its own cache (with a single counter, the blocks whose noise
    /// one thread drew were rolled out by the other, and moving them between the cores
    /// cost more than the second core gave). A block is claimed by compare-and-swap of
    /// the whole word, so a claim always takes a block of the loop current at that
    /// moment; the epoch only tells helpers that a new loop began. `done` counts the
    /// blocks that have finished. The coordinator publishes a loop only after every
    /// block of the previous one is done, and returns only after every block of its own
    /// is, so `job` points at a live task whenever a block is claimed and not yet done.
    struct Team {
        word: AtomicU64,
        job: AtomicPtr<Job<'static>>,
        done: AtomicUsize,
        /// Helpers recruited and not yet returned to rayon (counting those still queued).
        alive: AtomicUsize,
        /// Set while [`super::with_helpers`] holds the helpers.
        held: AtomicBool,
        /// The payload of the first block that panicked in the current loop.
        panic: Mutex<Option<Box<dyn Any + Send>>>,
        owner: ThreadId,
    }

    /// The most blocks one loop of the team has (longer loops are run as several).
    const MAX_BLOCKS: usize = (1 << 16) - 1;

    thread_local! {
        /// The team this thread coordinates.
        static TEAM: RefCell<Option<Arc<Team>>> = const { RefCell::new(None) };
        /// Set while this thread coordinates a loop, runs a block, or helps a team:
        /// loops started then run in order, and helpers that land here leave at once.
        static BUSY: Cell<bool> = const { Cell::new(false) };
        /// The depth of `with_helpers` on this thread.
        static HOLDS: Cell<usize> = const { Cell::new(0) };
    }

    /// Marks this thread busy until dropped.
    struct Busy(bool);
    impl Busy {
        fn enter() -> Busy {
            Busy(BUSY.replace(true))
        }
    }
    impl Drop for Busy {
        fn drop(&mut self) {
            BUSY.set(self.0);
        }
    }

    /// A level of `with_helpers`.
    pub(super) struct Hold;
    impl Hold {
        pub(super) fn new() -> Hold {
            if HOLDS.replace(HOLDS.get() + 1) == 0 {
                with_team(|t| t.held.store(true, Ordering::Release));
            }
            Hold
        }
    }
    impl Drop for Hold {
        fn drop(&mut self) {
            HOLDS.set(HOLDS.get() - 1);
            if HOLDS.get() == 0 {
                with_team(|t| t.held.store(false, Ordering::Release));
            }
        }
    }

    /// Runs `f` on this thread's team, created on first use.
    fn with_team<R>(f: impl FnOnce(&Arc<Team>) -> R) -> R {
        TEAM.with(|slot| {
            let mut slot = slot.borrow_mut();
            let team = slot.get_or_insert_with(|| {
                Arc::new(Team {
                    word: AtomicU64::new(0),
                    job: AtomicPtr::new(std::ptr::null_mut()),
                    done: AtomicUsize::new(0),
                    alive: AtomicUsize::new(0),
                    held: AtomicBool::new(HOLDS.get() > 0),
                    panic: Mutex::new(None),
                    owner: thread::current().id(),
                })
            });
            f(team)
        })
    }

    /// Runs the loop of `n` blocks on this thread's team; `false` (nothing run) when it
    /// should run in order instead: one block, one thread, or a nested loop.
    pub(super) fn run(n: usize, task: &(dyn Fn(usize) + Sync)) -> bool {
        if n < 2 || BUSY.get() {
            return false;
        }
        let threads = rayon::current_num_threads();
        if threads < 2 {
            return false;
        }
        let team = with_team(Arc::clone);
        let _busy = Busy::enter();
        team.recruit(threads - 1);
        for first in (0..n).step_by(MAX_BLOCKS) {
            let len = MAX_BLOCKS.min(n - first);
            team.coordinate(len, &|i| task(first + i));
        }
        true
    }

    impl Team {
        /// Spawns helpers until `wanted` are alive.
        fn recruit(self: &Arc<Self>, wanted: usize) {
            // Only the owner recruits, so the count cannot be raced past `wanted`.
            while self.alive.load(Ordering::Acquire) < wanted {
                self.alive.fetch_add(1, Ordering::AcqRel);
                let team = Arc::clone(self);
                rayon::spawn(move || team.help());
            }
        }

        /// Publishes the loop, works on it, and waits until every block is done.
        fn coordinate(&self, n: usize, task: &(dyn Fn(usize) + Sync)) {
            let job = Job { task };
            // The lifetime is erased for the helpers; `job` outlives every use of the
            // pointer, since this function returns only when all `n` blocks are done.
            let ptr = (&job as *const Job<'_>).cast_mut().cast::<Job<'static>>();
            let epoch = ((self.word.load(Ordering::Relaxed) >> 48) + 1) & 0xffff;
            self.job.store(ptr, Ordering::Relaxed);
            self.done.store(0, Ordering::Relaxed);
            // Release: a helper whose claim reads this word (or a later claim of the
            // same loop) sees `job` and `done` as stored above.
            self.word
                .store(epoch << 48 | (n as u64) << 32, Ordering::Release);
            self.work(false);
            let mut spins = 0u32;
            while self.done.load(Ordering::Acquire) < n {
                backoff(&mut spins);
            }
            let payload = self.panic.lock().map(|mut p| p.take()).unwrap_or(None);
            if let Some(p) = payload {
                resume_unwind(p);
            }
        }

        /// Claims and runs blocks of the current loop until none is left, from the front
        /// (the coordinator) or from the back (helpers); whether it ran any.
        fn work(&self, from_back: bool) -> bool {
            let mut ran = false;
            loop {
                let word = self.word.load(Ordering::Acquire);
                let n = (word >> 32) & 0xffff;
                let (front, back) = ((word >> 16) & 0xffff, word & 0xffff);
                if front + back >= n {
                    return ran;
                }
                let (claim, i) = if from_back {
                    (word + 1, n - 1 - back)
                } else {
                    (word + (1 << 16), front)
                };
                if self
                    .word
                    .compare_exchange_weak(word, claim, Ordering::AcqRel, Ordering::Relaxed)
                    .is_err()
                {
                    continue;
                }
                // SAFETY: block `i` of the current loop is ours and not yet done, so the
                // coordinator is still inside `coordinate` with `job` alive; the
                // successful claim read the word its Release store wrote (or a later
                // claim of the same loop), so `job` is the one it stored.
                let job = unsafe { &*self.job.load(Ordering::Acquire) };
                let i = i as usize;
                if let Err(p) = catch_unwind(AssertUnwindSafe(|| (job.task)(i)))
                    && let Ok(mut slot) = self.panic.lock()
                {
                    slot.get_or_insert(p);
                }
                self.done.fetch_add(1, Ordering::Release);
                ran = true;
            }
        }

        /// A helper: works on every loop published, spinning in between, until it has
        /// seen none for `LINGER` (and is not held), or at once on a busy thread.
        fn help(self: Arc<Self>) {
            if !BUSY.get() && thread::current().id() != self.owner {
                let _busy = Busy::enter();
                let mut idle = Instant::now();
                let mut epoch = self.word.load(Ordering::Relaxed) >> 48;
                let mut spins = 0u32;
                loop {
                    let ran = self.work(true);
                    let now = self.word.load(Ordering::Relaxed) >> 48;
                    if ran || now != epoch {
                        // A loop was published since the last look: not idle.
                        (epoch, spins) = (now, 0);
                        idle = Instant::now();
                        continue;
                    }
                    spins = spins.wrapping_add(1);
                    if spins.is_multiple_of(256)
                        && !self.held.load(Ordering::Acquire)
                        && idle.elapsed() >= LINGER
                    {
                        break;
                    }
                    std::hint::spin_loop();
                }
            }
            self.alive.fetch_sub(1, Ordering::AcqRel);
        }
    }

    /// Waits a little: spins first, then yields to the scheduler.
    fn backoff(spins: &mut u32) {
        *spins = spins.saturating_add(1);
        if *spins < 1 << 12 {
            std::hint::spin_loop();
        } else {
            thread::yield_now();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `f` serially and, with `parallel`, inside a 2-thread pool.
    fn serially_and_on_two_threads(f: impl Fn() + Send + Sync) {
        f();
        #[cfg(feature = "parallel")]
        rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(f);
    }

    /// Runs `loops` loops of varying lengths and checks that every block of every loop
    /// ran exactly once.
    fn every_block_once(loops: usize) {
        let mut counts = vec![0u32; 300];
        for k in 0..loops {
            let n = 1 + (k * 37) % 300;
            for_each(n, ChunksMut::new(&mut counts[..n], 1), |_, c| {
                assert_eq!(c.len(), 1);
                c[0] += 1;
            });
        }
        // Block i ran once in every loop with n > i.
        for (i, &c) in counts.iter().enumerate() {
            let expected = (0..loops).filter(|k| 1 + (k * 37) % 300 > i).count() as u32;
            assert_eq!(c, expected, "block {i}");
        }
    }

    #[test]
    fn every_block_runs_exactly_once() {
        every_block_once(500);
        #[cfg(feature = "parallel")]
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| every_block_once(500));
            pool.install(|| with_helpers(|| every_block_once(500)));
        }
    }

    #[test]
    fn chunks_cover_the_slice_and_the_last_is_short() {
        let mut v: Vec<usize> = (0..10).collect();
        let mut out = vec![0usize; 3];
        for_each(
            3,
            (ChunksMut::new(&mut v, 4), ChunksMut::new(&mut out, 1)),
            |i, (chunk, o)| {
                o[0] = chunk.iter().sum::<usize>() + 100 * i;
            },
        );
        // Chunks [0..4), [4..8), [8..10).
        assert_eq!(out, [6, 100 + 22, 200 + 17]);
    }

    #[test]
    fn a_panicking_block_panics_the_caller_after_the_others_ran() {
        let run = || {
            let mut done = vec![false; 16];
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                for_each(16, ChunksMut::new(&mut done, 1), |i, d| {
                    if i == 5 {
                        panic!("block 5");
                    }
                    d[0] = true;
                })
            }));
            let message = result.unwrap_err();
            assert_eq!(message.downcast_ref::<&str>(), Some(&"block 5"));
            assert_eq!(done.iter().filter(|d| **d).count(), 15);
            // The team is still usable.
            every_block_once(20);
        };
        serially_and_on_two_threads(run);
    }

    #[test]
    fn a_loop_inside_a_block_runs_in_order() {
        let run = || {
            let mut sums = vec![0usize; 8];
            for_each(8, ChunksMut::new(&mut sums, 1), |i, s| {
                let mut inner = vec![0usize; 10];
                for_each(10, ChunksMut::new(&mut inner, 1), |j, v| v[0] = i * j);
                s[0] = inner.iter().sum();
            });
            let expected: Vec<usize> = (0..8).map(|i| i * 45).collect();
            assert_eq!(sums, expected);
        };
        serially_and_on_two_threads(run);
    }

    #[test]
    fn line_buffers_start_on_a_span_and_keep_their_data() {
        let mut b = LineBuf::new(100, 1.5f64);
        assert_eq!(b.as_ptr() as usize % SPAN, 0);
        assert_eq!(b.len(), 100);
        b[99] = 2.0;
        let c = b.clone();
        assert_eq!(c.as_ptr() as usize % SPAN, 0);
        assert_eq!(&*c, &*b);
        b.resize(200, 0.0);
        assert_eq!(b.as_ptr() as usize % SPAN, 0);
        assert_eq!((b[0], b[99], b[100], b.len()), (1.5, 2.0, 0.0, 200));
        b.resize(50, 0.0);
        assert_eq!((b[49], b.len()), (1.5, 50));
        let empty = LineBuf::<usize>::default();
        assert!(empty.clone().is_empty());
    }
}
