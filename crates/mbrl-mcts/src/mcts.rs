//! Monte Carlo tree search for two-player games: the four phases, the search loop,
//! tree reuse and root parallelism.
//!
//! A simulation starts at the root position and runs four phases (Browne et al., 2012):
//!
//! 1. **Selection** ([`SearchTree::select`]): from the root, while the current node has
//!    been evaluated and is not terminal, move to the child the tree policy scores best
//!    ([UCT](crate::uct) or [PUCT](crate::puct)), playing its move. Stop at a node that
//!    has not been evaluated, at a terminal node, or where the policy prefers a move that
//!    has no child yet.
//! 2. **Expansion** ([`SearchTree::expand`]): add the child of that untried move (moves
//!    are taken in the order of [`Game::legal_moves`]) and play it. With an evaluator
//!    that gives its own priors, every child is created at once, with its prior, when
//!    its parent is evaluated (AlphaZero's expansion), and this phase has nothing to add.
//! 3. **Simulation** ([`SearchTree::simulate`]): evaluate the new leaf: a terminal
//!    position has its exact value; otherwise the [`Evaluator`] gives a value (by default
//!    one uniformly random playout to the end) and, optionally, priors.
//! 4. **Backpropagation** ([`SearchTree::backpropagate`]): walk back to the root, adding
//!    one visit and the value to every node on the path, the value seen from the player
//!    who moved into the node. With values `v` in `[0, 1]` that view flips at every ply:
//!
//!    ```text
//!        N(x) <- N(x) + 1,   W(x) <- W(x) + g_x,   g_leaf = 1 - v,   g_parent = 1 - g_child.
//!    ```
//!
//! Before the first simulation, the root is evaluated ([`SearchTree::prepare_root`]: its
//! legal moves, and its priors if the evaluator gives them) without a visit, so that
//! every simulation adds a node below the root.
//!
//! A search ([`Mcts::search`]) runs simulations until the budget is spent (a number of
//! simulations, a wall-clock time; a cap on nodes bounds the memory), then plays the most
//! visited root move (or samples one with a temperature). Between moves the subtree of
//! the position reached is kept (tree reuse), and `trees > 1` runs independent trees from
//! seeds drawn from the caller's generator and sums their root statistics (root
//! parallelism; in parallel with the `parallel` feature).
//!
//! ```
//! use mbrl_core::game::Game;
//! use mbrl_envs::TicTacToe;
//! use mbrl_mcts::{Mcts, MctsConfig};
//!
//! // X has 1 and 2 on the top row and is to move: 3 wins.
//! let game = TicTacToe::from_moves(&[1, 4, 2, 5]).unwrap();
//! let mut mcts = Mcts::new(MctsConfig::uct().with_simulations(500)).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(1);
//! let result = mcts.search(&game, &mut rng).unwrap();
//! assert_eq!(result.best_move(), 3);
//! assert!(result.value() > 0.9); // X's expected score
//! println!("{}", mcts.dump(1, 9));
//! ```

use std::time::{Duration, Instant};

use mbrl_core::error::{Error, Result};
use mbrl_core::game::Game;
use mbrl_core::policy::Policy;
use mbrl_core::seed::{rng_from_seed, task_seeds};
use rand::{Rng, RngExt};

use crate::buffer::{clone_scratch, scratch};
use crate::config::{MctsConfig, Settings};
use crate::evaluator::{Evaluator, RandomRollout};
use crate::noise::RootNoise;
use crate::select::{Scale, best_child};
use crate::tree::{EAGER, EVALUATED, NodeId, ROOT, TERMINAL, Tree};

impl<G: Game, E: Clone> Clone for SearchTree<G, E> {
    fn clone(&self) -> Self {
        SearchTree {
            tree: self.tree.clone(),
            settings: self.settings,
            evaluator: self.evaluator.clone(),
            root_state: self.root_state.clone(),
            path: clone_scratch(&self.path),
            moves: clone_scratch(&self.moves),
            priors: self.priors.clone(),
            noise: self.noise.clone(),
        }
    }
}

/// Where selection stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    /// At a node to evaluate: one not evaluated yet, a terminal node, or (when the node
    /// cap is reached) a node the policy would have grown.
    Leaf(NodeId),
    /// The tree policy chose an untried move of this node: [`SearchTree::expand`] adds it.
    Expand(NodeId),
}

/// One search tree over a game with its evaluator, and the four phases of a simulation.
///
/// [`Mcts`] drives one or several of these; the phases are public so that a simulation
/// can be followed step by step (the worked example does). Aligned to 128 bytes, so that
/// root-parallel trees side by side in a `Vec` share no cache line.
#[derive(Debug)]
#[repr(align(128))]
pub struct SearchTree<G: Game, E> {
    tree: Tree<Option<G::Move>>,
    settings: Settings,
    evaluator: E,
    root_state: Option<G>,
    path: Vec<NodeId>,
    moves: Vec<G::Move>,
    priors: Vec<f64>,
    noise: RootNoise,
}

impl<G: Game, E: Evaluator<G>> SearchTree<G, E> {
    /// A tree searched with `config` (validated here) and `evaluator`; call
    /// [`SearchTree::set_root`] before the first simulation.
    ///
    /// # Errors
    /// A bad field of `config` (see [`MctsConfig::validate`]).
    pub fn new(config: &MctsConfig, evaluator: E) -> Result<Self> {
        Ok(SearchTree {
            tree: Tree::with_root(None),
            settings: Settings::new(config)?,
            evaluator,
            root_state: None,
            path: scratch(),
            moves: scratch(),
            priors: Vec::new(),
            noise: RootNoise::default(),
        })
    }

    /// The arena.
    pub fn tree(&self) -> &Tree<Option<G::Move>> {
        &self.tree
    }

    /// The evaluator.
    pub fn evaluator(&self) -> &E {
        &self.evaluator
    }

    /// The position at the root, once set.
    pub fn root_state(&self) -> Option<&G> {
        self.root_state.as_ref()
    }

    /// The node ids of the last simulation's path, root first.
    pub fn path(&self) -> &[NodeId] {
        &self.path
    }

    /// Starts a fresh tree at `state` (the arena keeps its memory).
    ///
    /// # Errors
    /// [`Error::TerminalState`] if the game is over.
    pub fn set_root(&mut self, state: &G) -> Result<()> {
        if let Some(outcome) = state.outcome() {
            return Err(Error::TerminalState(format!(
                "cannot search from a finished game ({outcome:?})"
            )));
        }
        self.tree.reset(None);
        self.root_state = Some(state.clone());
        self.noise.forget();
        Ok(())
    }

    /// Tree reuse: if `state` is the root position or a position one or two moves below
    /// it that has a node, makes that node the root (keeping its subtree) and returns
    /// `true`; otherwise leaves the tree alone and returns `false`.
    pub fn advance_to(&mut self, state: &G) -> bool
    where
        G: PartialEq,
    {
        let Some(root) = self.root_state.as_ref() else {
            return false;
        };
        if root == state {
            return true;
        }
        let mut found: Option<NodeId> = None;
        'search: for c in self.tree.children(ROOT) {
            let Some(mv) = *self.tree.node(c).label() else {
                continue;
            };
            let mut s1 = root.clone();
            s1.play(mv);
            if s1 == *state {
                found = Some(c);
                break;
            }
            if s1.is_over() {
                continue;
            }
            for g in self.tree.children(c) {
                let Some(mv2) = *self.tree.node(g).label() else {
                    continue;
                };
                let mut s2 = s1.clone();
                s2.play(mv2);
                if s2 == *state {
                    found = Some(g);
                    break 'search;
                }
            }
        }
        match found {
            Some(id) => {
                self.tree.reroot(id);
                self.root_state = Some(state.clone());
                self.noise.forget();
                true
            }
            None => false,
        }
    }

    /// **Phase 1, selection.** Walks from the root, playing into `state` (which must be
    /// the root position) the move of every child the tree policy picks, and records the
    /// path. See the [module docs](self).
    #[inline]
    pub fn select(&mut self, state: &mut G) -> Selection {
        self.path.clear();
        self.path.push(ROOT);
        let mut x = ROOT;
        loop {
            let node = self.tree.node(x);
            if node.flags & (EVALUATED | TERMINAL) != EVALUATED {
                return Selection::Leaf(x);
            }
            match best_child::<_, false>(&self.tree, x, &self.settings, true, Scale::IDENTITY) {
                Some(c) => {
                    if let Some(mv) = *self.tree.node(c).label() {
                        state.play(mv);
                    }
                    self.path.push(c);
                    x = c;
                }
                None => {
                    if self.tree.len() >= self.settings.max_nodes as usize {
                        return Selection::Leaf(x);
                    }
                    return Selection::Expand(x);
                }
            }
        }
    }

    /// **Phase 2, expansion.** Adds the child of the next untried move of `parent` (the
    /// last node of the path; `state` is its position), plays the move into `state`, and
    /// returns the new node (the leaf to evaluate).
    #[inline]
    pub fn expand(&mut self, parent: NodeId, state: &mut G) -> NodeId {
        state.legal_moves(&mut self.moves);
        let node = self.tree.node(parent);
        let k = node.n_children();
        let mv = self.moves[k];
        let prior = 1.0 / node.n_legal() as f32;
        let child = self.tree.push_child(parent, Some(mv), prior);
        state.play(mv);
        self.path.push(child);
        child
    }

    /// **Phase 3, simulation.** Evaluates `leaf`, whose position is `state`, and returns
    /// its value for the player to move there, in `[0, 1]`: the exact outcome of a
    /// finished game, or the evaluator's value. The first evaluation of a node records
    /// its number of legal moves and, when the evaluator gives priors, creates all its
    /// children with them.
    ///
    /// # Errors
    /// The evaluator returned a value outside `[0, 1]` (or NaN), or priors of the wrong
    /// length, negative, non-finite or summing to 0.
    #[inline]
    pub fn simulate<R: Rng + ?Sized>(
        &mut self,
        leaf: NodeId,
        state: &G,
        rng: &mut R,
    ) -> Result<f64> {
        if let Some(outcome) = state.outcome() {
            self.tree.node_mut(leaf).flags |= TERMINAL;
            return Ok(outcome.unit_score(state.to_move()));
        }
        state.legal_moves(&mut self.moves);
        self.priors.clear();
        let value = self
            .evaluator
            .evaluate(state, &self.moves, &mut self.priors, rng);
        if !(0.0..=1.0).contains(&value) {
            return Err(Error::invalid(
                "value",
                value,
                "an evaluator's value of a game position must lie in [0, 1]",
            ));
        }
        if !self.tree.node(leaf).is_evaluated() {
            let k = self.moves.len();
            if k > usize::from(u16::MAX) {
                return Err(Error::invalid(
                    "legal_moves",
                    k,
                    "a position may have at most 65535 legal moves",
                ));
            }
            let node = self.tree.node_mut(leaf);
            node.n_legal = k as u16;
            node.flags |= EVALUATED;
            if !self.priors.is_empty() {
                normalise_priors(&mut self.priors, k)?;
                if self.tree.len() + k <= self.settings.max_nodes as usize {
                    // Pushed last to first, so that the children read in move order.
                    for i in (0..k).rev() {
                        self.tree
                            .push_child(leaf, Some(self.moves[i]), self.priors[i] as f32);
                    }
                    self.tree.node_mut(leaf).flags |= EAGER;
                }
            }
        }
        Ok(value)
    }

    /// **Phase 4, backpropagation.** Adds one visit and the value to every node of the
    /// path, from the leaf up: `value` is the leaf's value for the player to move there,
    /// and every node receives the value for the player who moved into it (`1 - v` at
    /// the leaf, flipping at every ply).
    #[inline]
    pub fn backpropagate(&mut self, value: f64) {
        let mut g = value;
        for &id in self.path.iter().rev() {
            g = 1.0 - g;
            self.tree.update(id, g);
        }
    }

    /// One simulation from the root position: the four phases. Returns the node where
    /// it ended (the evaluated leaf). Before the phases, a full arena is grown (and
    /// rebuilt in breadth-first order, see [`Tree::grow_in_breadth_first_order`]), so
    /// node ids from before this call may have changed; those of [`SearchTree::path`]
    /// are valid until the next one.
    ///
    /// # Errors
    /// No root was set; an evaluator error (see [`SearchTree::simulate`]).
    #[inline]
    pub fn simulation<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<NodeId> {
        let Some(root) = self.root_state.as_ref() else {
            return Err(Error::invalid("root", "none", "call `set_root` first"));
        };
        let mut state = root.clone();
        self.tree.grow_in_breadth_first_order(1);
        let leaf = match self.select(&mut state) {
            Selection::Leaf(id) => id,
            Selection::Expand(parent) => self.expand(parent, &mut state),
        };
        let value = self.simulate(leaf, &state, rng)?;
        self.backpropagate(value);
        Ok(leaf)
    }

    /// Evaluates the root position if it has not been evaluated yet: counts its legal
    /// moves and, with an evaluator that gives priors, creates its children. The value
    /// is not backed up and no visit is counted, so that every simulation that follows
    /// adds a node below the root (as in the textbook algorithm). [`SearchTree::run`]
    /// calls it first; without it, the first simulation ends at the root.
    ///
    /// # Errors
    /// No root was set; an evaluator error.
    pub fn prepare_root<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<()> {
        if self.tree.node(ROOT).is_evaluated() {
            return Ok(());
        }
        let Some(root) = self.root_state.clone() else {
            return Err(Error::invalid("root", "none", "call `set_root` first"));
        };
        self.simulate(ROOT, &root, rng)?;
        Ok(())
    }

    /// Runs up to `simulations` simulations (fewer if `deadline` passes first), after
    /// [`SearchTree::prepare_root`] and, when configured, mixing root noise into the
    /// root priors. Returns the number run.
    ///
    /// # Errors
    /// As [`SearchTree::simulation`].
    pub fn run<R: Rng + ?Sized>(
        &mut self,
        simulations: u32,
        deadline: Option<Instant>,
        rng: &mut R,
    ) -> Result<u32> {
        let mut done = 0u32;
        if simulations == 0 {
            return Ok(0);
        }
        self.prepare_root(rng)?;
        if let Some(noise) = self.settings.noise {
            self.complete_root();
            self.noise.mix(&mut self.tree, ROOT, &noise, rng);
        }
        while done < simulations {
            if self.tree.node(ROOT).visits() >= u32::MAX - 1 {
                break;
            }
            if let Some(d) = deadline
                && done.is_multiple_of(16)
                && Instant::now() >= d
            {
                break;
            }
            self.simulation(rng)?;
            done += 1;
        }
        Ok(done)
    }

    /// Creates the root's missing children (uniform prior), so that root noise has a
    /// prior to perturb for every move.
    fn complete_root(&mut self) {
        let node = self.tree.node(ROOT);
        if node.flags & EAGER != 0 || node.is_terminal() {
            return;
        }
        let Some(root) = self.root_state.as_ref() else {
            return;
        };
        root.legal_moves(&mut self.moves);
        let k = self.moves.len();
        let prior = 1.0 / k as f32;
        for i in (node.n_children()..k).rev() {
            self.tree.push_child(ROOT, Some(self.moves[i]), prior);
        }
        self.tree.node_mut(ROOT).flags |= EAGER;
    }

    /// The top `depth` levels of the tree, at most `width` children a node (see
    /// [`Tree::dump`]); `W` and `Q` are seen from the player who made the move.
    pub fn dump(&self, depth: usize, width: usize) -> String {
        self.tree.dump(ROOT, depth, width, |label| match label {
            Some(mv) => format!("{mv:?}"),
            None => "root".to_string(),
        })
    }
}

/// Checks the priors an evaluator pushed and scales them to sum to 1.
pub(crate) fn normalise_priors(priors: &mut [f64], k: usize) -> Result<()> {
    if priors.len() != k {
        return Err(Error::dimension("priors", k, priors.len()));
    }
    let mut sum = 0.0;
    for (i, &p) in priors.iter().enumerate() {
        if !(p >= 0.0 && p.is_finite()) {
            return Err(Error::invalid(
                "priors",
                format!("{p} at index {i}"),
                "priors must be non-negative and finite",
            ));
        }
        sum += p;
    }
    if sum <= 0.0 {
        return Err(Error::invalid(
            "priors",
            "all zero",
            "priors must not all be zero",
        ));
    }
    for p in priors.iter_mut() {
        *p /= sum;
    }
    Ok(())
}

/// The statistics of one root move after a search, merged over the trees.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MoveStats<M> {
    /// The move.
    pub mv: M,
    /// `N`: visits.
    pub visits: u64,
    /// `W`: the sum of the values, for the player to move at the root.
    pub value_sum: f64,
    /// `P`: the prior (of the first tree, after any root noise).
    pub prior: f64,
}

impl<M> MoveStats<M> {
    /// `Q = W / N`, or `None` for a move never visited.
    pub fn q(&self) -> Option<f64> {
        (self.visits > 0).then(|| self.value_sum / self.visits as f64)
    }
}

/// What a search found: the move to play, the root statistics, the principal variation.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SearchResult<M> {
    moves: Vec<MoveStats<M>>,
    best: usize,
    pv: Vec<M>,
    simulations: u64,
    nodes: usize,
    elapsed: Duration,
}

impl<M: Clone> SearchResult<M> {
    pub(crate) fn empty() -> Self {
        SearchResult {
            moves: Vec::new(),
            best: 0,
            pv: Vec::new(),
            simulations: 0,
            nodes: 0,
            elapsed: Duration::ZERO,
        }
    }

    pub(crate) fn fill(
        &mut self,
        moves: Vec<MoveStats<M>>,
        best: usize,
        pv: Vec<M>,
        simulations: u64,
        nodes: usize,
    ) {
        self.moves = moves;
        self.best = best;
        self.pv = pv;
        self.simulations = simulations;
        self.nodes = nodes;
    }

    pub(crate) fn set_elapsed(&mut self, elapsed: Duration) {
        self.elapsed = elapsed;
    }

    /// The chosen move: the most visited (ties: the larger `Q`, then the first in move
    /// order), or sampled with the configured temperature.
    pub fn best_move(&self) -> M {
        self.moves[self.best].mv.clone()
    }

    /// The statistics of every legal root move, in move order.
    pub fn moves(&self) -> &[MoveStats<M>] {
        &self.moves
    }

    /// The statistics of the chosen move.
    pub fn best(&self) -> &MoveStats<M> {
        &self.moves[self.best]
    }

    /// The statistics of `mv`, if it is a root move.
    pub fn stats(&self, mv: &M) -> Option<&MoveStats<M>>
    where
        M: PartialEq,
    {
        self.moves.iter().find(|s| s.mv == *mv)
    }

    /// The principal variation: the chosen move, then the most visited child at every
    /// level below it (of the tree that visited the chosen move most).
    pub fn principal_variation(&self) -> &[M] {
        &self.pv
    }

    /// The simulations run by this search (over all trees).
    pub fn simulations(&self) -> u64 {
        self.simulations
    }

    /// The value of the root for the player to move: `sum W / sum N` over the root
    /// moves (games: in `[0, 1]`; MDPs: the estimated return).
    pub fn value(&self) -> f64 {
        let (w, n) = self
            .moves
            .iter()
            .fold((0.0, 0u64), |(w, n), s| (w + s.value_sum, n + s.visits));
        if n == 0 { f64::NAN } else { w / n as f64 }
    }

    /// The nodes of the tree (the sum over the trees) after the search.
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// The wall-clock time of the search.
    pub fn elapsed(&self) -> Duration {
        self.elapsed
    }
}

/// Picks the chosen move among merged root statistics: the most visits (ties: larger
/// `Q`, then first) at temperature 0, else sampled with `P ~ N^(1/T)`.
pub(crate) fn choose<M, R: Rng + ?Sized>(
    moves: &[MoveStats<M>],
    temperature: f64,
    rng: &mut R,
) -> usize {
    let mut best = 0;
    for (i, s) in moves.iter().enumerate() {
        let b = &moves[best];
        let qi = s.q().unwrap_or(f64::NEG_INFINITY);
        let qb = b.q().unwrap_or(f64::NEG_INFINITY);
        if s.visits > b.visits || (s.visits == b.visits && qi > qb) {
            best = i;
        }
    }
    if temperature == 0.0 || moves[best].visits == 0 {
        return best;
    }
    // Weights N^(1/T) relative to the largest, computed in log space.
    let log_max = (moves[best].visits as f64).ln();
    let weight = |s: &MoveStats<M>| {
        if s.visits == 0 {
            0.0
        } else {
            (((s.visits as f64).ln() - log_max) / temperature).exp()
        }
    };
    let total: f64 = moves.iter().map(weight).sum();
    let mut u = rng.random::<f64>() * total;
    for (i, s) in moves.iter().enumerate() {
        let w = weight(s);
        if u < w {
            return i;
        }
        u -= w;
    }
    best
}

/// Monte Carlo tree search for a [`Game`]: one or several [`SearchTree`]s, the budget,
/// the merged result, and tree reuse between moves; see the [module docs](self).
///
/// `G: PartialEq` lets a search recognise the position it is asked about in the tree
/// of the last search (tree reuse). `Send` bounds let the trees run on rayon's threads
/// with the `parallel` feature (they are required with or without it, so that turning
/// the feature on never breaks a build).
#[derive(Debug, Clone)]
pub struct Mcts<G: Game, E = RandomRollout<<G as Game>::Move>> {
    config: MctsConfig,
    trees: Vec<SearchTree<G, E>>,
    result: SearchResult<G::Move>,
    moves: Vec<G::Move>,
    pv: Vec<NodeId>,
}

impl<G> Mcts<G>
where
    G: Game + PartialEq + Send,
    G::Move: Send,
{
    /// A search with the random-rollout evaluator.
    ///
    /// # Errors
    /// A bad field of `config` (see [`MctsConfig::validate`]).
    pub fn new(config: MctsConfig) -> Result<Self> {
        Mcts::with_evaluator(config, RandomRollout::new())
    }
}

impl<G, E> Mcts<G, E>
where
    G: Game + PartialEq + Send,
    G::Move: Send,
    E: Evaluator<G> + Clone + Send,
{
    /// A search with `evaluator` (cloned once per tree).
    ///
    /// # Errors
    /// A bad field of `config` (see [`MctsConfig::validate`]).
    pub fn with_evaluator(config: MctsConfig, evaluator: E) -> Result<Self> {
        let first = SearchTree::new(&config, evaluator)?;
        let mut trees = Vec::with_capacity(config.trees as usize);
        for _ in 1..config.trees {
            trees.push(first.clone());
        }
        trees.push(first);
        Ok(Mcts {
            config,
            trees,
            result: SearchResult::empty(),
            moves: Vec::new(),
            pv: Vec::new(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MctsConfig {
        &self.config
    }

    /// The trees (one unless `trees > 1`).
    pub fn trees(&self) -> &[SearchTree<G, E>] {
        &self.trees
    }

    /// The result of the last search (empty before the first).
    pub fn last_result(&self) -> &SearchResult<G::Move> {
        &self.result
    }

    /// A dump of the top of the first tree (see [`Tree::dump`]).
    pub fn dump(&self, depth: usize, width: usize) -> String {
        self.trees[0].dump(depth, width)
    }

    /// Forgets the trees (the arenas keep their memory).
    pub fn clear(&mut self) {
        for t in &mut self.trees {
            t.tree.reset(None);
            t.root_state = None;
            t.noise.forget();
        }
    }

    /// Searches `state` with the configured budget and returns the result.
    ///
    /// With `reuse_tree`, a tree whose root position is `state` or one or two moves
    /// above it continues from the subtree of `state`; otherwise the tree starts afresh.
    /// With one tree, the simulations draw from `rng`; with `trees > 1`, one seed per tree
    /// is drawn from `rng` first and each tree draws from its own generator, so the
    /// result is the same whatever the number of threads. A positive temperature draws
    /// the final move from `rng` after the trees are done.
    ///
    /// # Errors
    /// [`Error::TerminalState`] if the game is over; an evaluator error.
    pub fn search<R: Rng + ?Sized>(
        &mut self,
        state: &G,
        rng: &mut R,
    ) -> Result<&SearchResult<G::Move>> {
        let start = Instant::now();
        if let Some(outcome) = state.outcome() {
            return Err(Error::TerminalState(format!(
                "cannot search from a finished game ({outcome:?})"
            )));
        }
        for t in &mut self.trees {
            if !(self.config.reuse_tree && t.advance_to(state)) {
                t.set_root(state)?;
            }
        }
        let deadline = self.config.time_limit.map(|d| start + d);
        let n_trees = self.trees.len() as u32;
        let sims = self.config.simulations;
        let mut done: u64 = 0;
        if n_trees == 1 {
            done += u64::from(self.trees[0].run(sims, deadline, rng)?);
        } else {
            let seeds = task_seeds(rng, n_trees as usize);
            let share = |i: usize| sims / n_trees + u32::from((i as u32) < sims % n_trees);
            let counts: Vec<Result<u32>> = {
                #[cfg(feature = "parallel")]
                {
                    use rayon::prelude::*;
                    self.trees
                        .par_iter_mut()
                        .zip(seeds.par_iter())
                        .enumerate()
                        .map(|(i, (t, &seed))| t.run(share(i), deadline, &mut rng_from_seed(seed)))
                        .collect()
                }
                #[cfg(not(feature = "parallel"))]
                {
                    self.trees
                        .iter_mut()
                        .zip(seeds.iter())
                        .enumerate()
                        .map(|(i, (t, &seed))| t.run(share(i), deadline, &mut rng_from_seed(seed)))
                        .collect()
                }
            };
            for c in counts {
                done += u64::from(c?);
            }
        }
        self.merge(state, done, rng);
        self.result.elapsed = start.elapsed();
        Ok(&self.result)
    }

    /// Sums the root statistics of the trees, in tree order, and picks the move.
    fn merge<R: Rng + ?Sized>(&mut self, state: &G, done: u64, rng: &mut R) {
        state.legal_moves(&mut self.moves);
        let result = &mut self.result;
        result.moves.clear();
        for &mv in &self.moves {
            let mut stats = MoveStats {
                mv,
                visits: 0,
                value_sum: 0.0,
                prior: f64::NAN,
            };
            for t in &self.trees {
                if let Some(c) = t.tree.find_child(ROOT, &Some(mv)) {
                    let node = t.tree.node(c);
                    stats.visits += u64::from(node.visits());
                    stats.value_sum += node.value_sum();
                    if stats.prior.is_nan() {
                        stats.prior = node.prior();
                    }
                }
            }
            if stats.prior.is_nan() {
                stats.prior = 1.0 / self.moves.len() as f64;
            }
            result.moves.push(stats);
        }
        result.best = choose(&result.moves, self.config.temperature, rng);
        result.simulations = done;
        result.nodes = self.trees.iter().map(|t| t.tree.len()).sum();
        // The principal variation, in the tree that visited the chosen move most.
        result.pv.clear();
        let best_mv = self.moves[result.best];
        result.pv.push(best_mv);
        let mut best_tree: Option<(usize, NodeId, u32)> = None;
        for (i, t) in self.trees.iter().enumerate() {
            if let Some(c) = t.tree.find_child(ROOT, &Some(best_mv)) {
                let n = t.tree.node(c).visits();
                if best_tree.is_none_or(|(_, _, bn)| n > bn) {
                    best_tree = Some((i, c, n));
                }
            }
        }
        if let Some((i, c, _)) = best_tree {
            let tree = &self.trees[i].tree;
            tree.principal_variation_into(c, &mut self.pv);
            for &id in &self.pv {
                if let Some(mv) = *tree.node(id).label() {
                    result.pv.push(mv);
                }
            }
        }
    }
}

impl<G, E> Policy<G> for Mcts<G, E>
where
    G: Game + PartialEq + Send,
    G::Move: Send,
    E: Evaluator<G> + Clone + Send,
{
    type Action = G::Move;

    /// Searches `state` and returns the chosen move.
    fn act<R: Rng + ?Sized>(&mut self, state: &G, rng: &mut R) -> Result<G::Move> {
        Ok(self.search(state, rng)?.best_move())
    }

    /// Forgets the trees.
    fn reset(&mut self) {
        self.clear();
    }
}
