//! treant 0.4.0 on connect four, the way `mcts_tictactoe` of the Rust peers times
//! tic-tac-toe: UCT (UCTPolicy, C = sqrt(2), i.e. UCB1 c = sqrt(2) on [0, 1] rewards),
//! one node expanded per playout, integer rewards +1/0/-1, uniformly random rollouts
//! with SplitMix64 (the peers' generator), no transposition table, virtual loss 0.
//! Fresh tree per repetition from the empty board; the time covers `playout_n` (or
//! `playout_n_parallel`) only; median of 5 repetitions. Prints one JSON line per size.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

const C: f64 = std::f64::consts::SQRT_2;
const REPS: usize = 5;

#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed ^ 0x5851_F42D_4C95_7F2D,
        }
    }
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    #[inline]
    pub fn below(&mut self, n: u32) -> u32 {
        (((self.next_u64() >> 32) * n as u64) >> 32) as u32
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Player {
    X,
    O,
}

/// Connect four on the 7 x (6 + 1) bitboard (same layout as mbrl-envs).
#[derive(Clone, Copy, Debug, Default)]
pub struct Board {
    masks: [u64; 2],
    heights: [u8; 7],
    n: u8,
    winner: Option<u8>, // 0 X, 1 O, 2 draw
}

fn has_four(b: u64) -> bool {
    for d in [1, 7, 8, 6] {
        let m = b & (b >> d);
        if m & (m >> (2 * d)) != 0 {
            return true;
        }
    }
    false
}

impl Board {
    fn to_move(&self) -> Player {
        if self.n % 2 == 0 {
            Player::X
        } else {
            Player::O
        }
    }
    fn playable(&self) -> u8 {
        let mut m = 0;
        for c in 0..7 {
            if self.heights[c] < 6 {
                m |= 1 << c;
            }
        }
        m
    }
    fn legal_moves(&self) -> Vec<u8> {
        if self.winner.is_some() {
            return Vec::new();
        }
        (0..7u8).filter(|&c| self.heights[c as usize] < 6).collect()
    }
    fn play(&mut self, c: u8) {
        let c = c as usize;
        let p = (self.n % 2) as usize;
        self.masks[p] |= 1 << (c * 7 + self.heights[c] as usize);
        self.heights[c] += 1;
        self.n += 1;
        if has_four(self.masks[p]) {
            self.winner = Some(p as u8);
        } else if self.n == 42 {
            self.winner = Some(2);
        }
    }
    fn result(&self) -> Option<Option<Player>> {
        self.winner.map(|w| match w {
            0 => Some(Player::X),
            1 => Some(Player::O),
            _ => None,
        })
    }
    fn random_rollout(mut self, rng: &mut SplitMix64) -> Option<Player> {
        loop {
            if let Some(r) = self.result() {
                return r;
            }
            let e = self.playable();
            let k = rng.below(e.count_ones());
            let mut m = e;
            for _ in 0..k {
                m &= m - 1;
            }
            self.play(m.trailing_zeros() as u8);
        }
    }
}

fn reward_for(winner: Option<Player>, player: Player) -> i64 {
    match winner {
        None => 0,
        Some(w) if w == player => 1,
        Some(_) => -1,
    }
}

static NEXT_THREAD_SEED: AtomicU64 = AtomicU64::new(0);

pub struct RolloutRng(SplitMix64);

impl Default for RolloutRng {
    fn default() -> Self {
        RolloutRng(SplitMix64::new(
            NEXT_THREAD_SEED.fetch_add(1, Ordering::Relaxed),
        ))
    }
}

#[derive(Clone, Debug)]
pub struct G(Board);

pub struct RolloutEval;

impl treant::GameState for G {
    type Move = u8;
    type Player = Player;
    type MoveList = Vec<u8>;
    fn current_player(&self) -> Player {
        self.0.to_move()
    }
    fn available_moves(&self) -> Vec<u8> {
        self.0.legal_moves()
    }
    fn make_move(&mut self, mov: &u8) {
        self.0.play(*mov)
    }
}

impl treant::Evaluator<Spec> for RolloutEval {
    type StateEvaluation = Option<Player>;
    fn evaluate_new_state(
        &self,
        state: &G,
        moves: &Vec<u8>,
        handle: Option<treant::SearchHandle<Spec>>,
    ) -> (Vec<()>, Option<Player>) {
        let winner = match handle {
            Some(mut h) => state.0.random_rollout(&mut h.thread_data().extra_data.0),
            None => state.0.random_rollout(&mut SplitMix64::new(0xA5A5)),
        };
        (vec![(); moves.len()], winner)
    }
    fn evaluate_existing_state(
        &self,
        state: &G,
        existing: &Option<Player>,
        mut handle: treant::SearchHandle<Spec>,
    ) -> Option<Player> {
        if state.0.result().is_some() {
            *existing
        } else {
            state
                .0
                .random_rollout(&mut handle.thread_data().extra_data.0)
        }
    }
    fn interpret_evaluation_for_player(&self, e: &Option<Player>, p: &Player) -> i64 {
        reward_for(*e, *p)
    }
}

pub struct Spec;

impl treant::MCTS for Spec {
    type State = G;
    type Eval = RolloutEval;
    type TreePolicy = treant::tree_policy::UCTPolicy;
    type NodeData = ();
    type TranspositionTable = ();
    type ExtraThreadData = RolloutRng;
    fn virtual_loss(&self) -> i64 {
        0
    }
    fn rng_seed(&self) -> Option<u64> {
        Some(0)
    }
}

fn main() {
    for threads in [1usize, 2] {
        for n in [10_000u64, 100_000] {
            let mut secs = Vec::new();
            let mut nodes = 0;
            let mut best = None;
            for _ in 0..REPS {
                NEXT_THREAD_SEED.store(1, Ordering::Relaxed);
                let mut m = treant::MCTSManager::new(
                    G(Board::default()),
                    Spec,
                    RolloutEval,
                    treant::tree_policy::UCTPolicy::new(C),
                    (),
                );
                let t = Instant::now();
                if threads == 1 {
                    m.playout_n(n);
                } else {
                    m.playout_n_parallel(n as u32, threads);
                }
                secs.push(t.elapsed().as_secs_f64());
                nodes = m.tree().num_nodes();
                best = m.best_move();
            }
            secs.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let med = secs[REPS / 2];
            println!(
                "{{\"bench\":\"mcts_connect4\",\"crate\":\"treant@0.4.0\",\"playouts\":{n},\"threads\":{threads},\"seconds_median\":{med:.6},\"sims_per_sec_median\":{:.0},\"seconds_min\":{:.6},\"tree_nodes\":{nodes},\"best_move_col0\":{}}}",
                n as f64 / med,
                secs[0],
                best.map_or("null".to_string(), |b| b.to_string())
            );
        }
    }
}
