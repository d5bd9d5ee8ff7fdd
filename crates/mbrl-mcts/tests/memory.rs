//! Memory: a tree node takes 32 bytes; a whole search (arena, buffers, result) holds at
//! most 64 bytes per node; and no simulation allocates once the arena has grown.
//!
//! Counted with a global allocator that tallies live bytes and allocation calls. This
//! file holds one test so that no other test allocates at the same time.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, AtomicUsize, Ordering};

use mbrl_core::seed::rng_from_seed;
use mbrl_envs::{ConnectFour, TicTacToe};
use mbrl_mcts::tree::Node;
use mbrl_mcts::{Mcts, MctsConfig};

struct Counting;

static LIVE: AtomicIsize = AtomicIsize::new(0);
static CALLS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, Ordering::SeqCst);
        CALLS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::SeqCst);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LIVE.fetch_add(new_size as isize - layout.size() as isize, Ordering::SeqCst);
        CALLS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn live() -> isize {
    LIVE.load(Ordering::SeqCst)
}

fn calls() -> usize {
    CALLS.load(Ordering::SeqCst)
}

#[test]
fn nodes_are_32_bytes_a_search_holds_at_most_64_a_node_and_simulations_do_not_allocate() {
    // The node of a byte-sized move: W (f64), N, P (f32), first child, next sibling
    // (u32), children and legal-move counts (u16), flags and the move.
    assert_eq!(std::mem::size_of::<Node<Option<u8>>>(), 32);

    for (name, sims) in [("tic-tac-toe", 100_000u32), ("connect four", 100_000)] {
        let config = MctsConfig::uct().with_simulations(sims);
        let mut rng = rng_from_seed(1);
        let before = live();
        let (nodes, bytes) = if name == "tic-tac-toe" {
            let mut mcts = Mcts::new(config).unwrap();
            let nodes = mcts.search(&TicTacToe::new(), &mut rng).unwrap().nodes();
            (nodes, live() - before)
        } else {
            let mut mcts = Mcts::new(config).unwrap();
            let nodes = mcts.search(&ConnectFour::new(), &mut rng).unwrap().nodes();
            (nodes, live() - before)
        };
        let freed = live() == before; // before printing: the captured output allocates
        let per_node = bytes as f64 / nodes as f64;
        println!(
            "{name}, {sims} simulations: {nodes} nodes, {bytes} bytes live, {per_node:.1} bytes a node"
        );
        assert!(per_node <= 64.0, "{name}: {per_node} bytes a node");
        assert!(freed, "everything is freed with the search");
    }

    // Once the arena has grown, a search allocates nothing at all: not per simulation,
    // not per search (the result's buffers are reused too).
    for sims in [1_000u32, 10_000, 50_000] {
        let mut mcts = Mcts::new(MctsConfig::uct().with_simulations(sims)).unwrap();
        let mut rng = rng_from_seed(2);
        mcts.search(&TicTacToe::new(), &mut rng).unwrap();
        mcts.clear();
        mcts.search(&TicTacToe::new(), &mut rng_from_seed(3))
            .unwrap();
        let mut c4 = Mcts::new(MctsConfig::uct().with_simulations(sims)).unwrap();
        c4.search(&ConnectFour::new(), &mut rng).unwrap();
        c4.clear();
        c4.search(&ConnectFour::new(), &mut rng_from_seed(3))
            .unwrap();
        // Warm: the arenas and buffers have grown to what this search needs; search
        // again and count.
        let (a, b) = (calls(), live());
        mcts.clear();
        let r = mcts
            .search(&TicTacToe::new(), &mut rng_from_seed(3))
            .unwrap();
        let nodes = r.nodes();
        let c4_nodes;
        {
            c4.clear();
            c4_nodes = c4
                .search(&ConnectFour::new(), &mut rng_from_seed(3))
                .unwrap()
                .nodes();
        }
        let (da, db) = (calls() - a, live() - b);
        println!("{sims} simulations ({nodes} and {c4_nodes} nodes): {da} allocations, {db} bytes");
        assert_eq!((da, db), (0, 0), "{sims} simulations");
    }
}
