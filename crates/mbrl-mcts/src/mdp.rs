//! Monte Carlo tree search for MDPs: float rewards, discounting, a depth limit, and
//! stochastic transitions through chance nodes.
//!
//! The tree alternates two kinds of nodes. A **decision node** holds a state `s` (the
//! root, or an outcome sampled below an action); its children are **action nodes**, one
//! per tried action `a`, which hold the statistics of `Q(s, a)`. An action node's
//! children are the **outcomes** `s'` sampled from the simulator, each a decision node
//! holding `s'` and the reward `r(s, a, s')` of reaching it.
//!
//! Every simulation samples the transition afresh at every action node it passes,
//! `s' ~ P(. | s, a)` from [`Mdp::step`], and follows (or adds) the outcome child of the
//! state it drew. Outcome children are therefore visited with the frequencies of `P`,
//! and the mean of an action node converges to the expectation
//!
//! ```text
//!     Q(s, a) = sum_{s'} P(s' | s, a) [ r(s, a, s') + gamma V(s') ],
//! ```
//!
//! rather than to the value of the luckiest outcome (as it would if outcomes were chosen
//! by the tree policy) or of one fixed sample (as in a tree without chance nodes). The
//! phases:
//!
//! 1. **Selection** ([`MdpSearchTree::select`]): at a decision node, the tree policy picks
//!    an action node (or an untried action); at an action node, the simulator samples the
//!    outcome. Stops at a decision node not yet evaluated, at a terminal state, at the
//!    depth limit, where the policy prefers an untried action, or at an outcome the tree
//!    has not seen.
//! 2. **Expansion** ([`MdpSearchTree::expand`]): adds the untried action and its sampled
//!    outcome, or the new outcome.
//! 3. **Simulation** ([`MdpSearchTree::simulate`]): the return from the leaf's state: 0
//!    at a terminal state or at the depth limit, else the [`MdpEvaluator`]'s estimate (by
//!    default the discounted return of one random rollout to the depth limit).
//! 4. **Backpropagation** ([`MdpSearchTree::backpropagate`]): from the leaf up, a decision
//!    node receives the return `G` from its state, and an action node above an outcome
//!    `s'` receives `r(s, a, s') + gamma G`, which becomes the `G` of its parent.
//!
//! `W` and `Q` are returns, on the scale of the rewards. UCT's `c = sqrt(2)` assumes
//! values in `[0, 1]`, so by default ([`MctsConfig::normalize_values`]) the tree policy
//! reads every `Q` rescaled by the smallest and largest `Q` of the tree,
//! `(Q - Q_min) / (Q_max - Q_min)`; without it, scale `c` by the width of the return
//! range.
//!
//! Sources: L. Kocsis and C. Szepesvári, *Bandit based Monte-Carlo planning*, ECML 2006
//! (UCT for MDPs, transitions sampled from a generative model); T. Keller and M.
//! Helmert, *Trial-based heuristic tree search for finite horizon MDPs*, ICAPS 2013
//! (decision and chance nodes, the backup of expectations); J. Schrittwieser et al.,
//! *Mastering Atari, Go, chess and shogi by planning with a learned model*, Nature 588,
//! 2020 (the min-max normalisation of `Q`).
//!
//! ```
//! use mbrl_core::mdp::Mdp;
//! use mbrl_envs::Chain;
//! use mbrl_mcts::{MctsConfig, MdpMcts};
//!
//! let chain = Chain::new().with_slip(0.2).unwrap();
//! let mut mcts = MdpMcts::new(MctsConfig::uct().with_simulations(2000), chain).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let result = mcts.search(&Chain::S1, &mut rng).unwrap();
//! assert_eq!(result.best_move(), Chain::RIGHT);
//! ```

use std::time::Instant;

use mbrl_core::error::{Error, Result};
use mbrl_core::mdp::{DiscreteActions, Mdp, Step};
use mbrl_core::policy::Policy;
use mbrl_core::seed::{rng_from_seed, task_seeds};
use rand::Rng;

use crate::buffer::{clone_scratch, scratch};
use crate::config::{MctsConfig, Settings};
use crate::evaluator::{MdpEvaluator, RandomRollout};
use crate::mcts::{MoveStats, SearchResult, choose, normalise_priors};
use crate::noise::RootNoise;
use crate::select::{MinMax, Scale, best_child};
use crate::tree::{CHANCE, EAGER, EVALUATED, NONE, NodeId, ROOT, TERMINAL, Tree};

/// The label of a node of an MDP tree.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MdpLabel<S, A> {
    /// An action node: the action taken.
    Action(A),
    /// A decision node: the state reached and the reward of reaching it (0 at the
    /// root).
    Outcome {
        /// The state.
        state: S,
        /// `r(s, a, s')`.
        reward: f64,
    },
}

/// Where selection stopped in an MDP tree.
#[derive(Debug, Clone, PartialEq)]
pub enum MdpSelection<S> {
    /// At a decision node to evaluate (not evaluated yet, terminal, at the depth limit,
    /// or where the tree would grow but is full).
    Leaf(NodeId),
    /// The tree policy chose an untried action of this decision node.
    Expand(NodeId),
    /// The transition sampled below this action node reached a state without a node.
    Outcome {
        /// The action node.
        action: NodeId,
        /// The sampled transition.
        step: Step<S>,
    },
}

/// The state of decision node `id` of `tree`; panics on an action node.
fn state_in<S, A>(tree: &Tree<MdpLabel<S, A>>, id: NodeId) -> &S {
    match tree.node(id).label() {
        MdpLabel::Outcome { state, .. } => state,
        MdpLabel::Action(_) => panic!("node {id} is an action node"),
    }
}

/// One search tree over an MDP with its evaluator, and the four phases; see the
/// [module docs](self). Aligned to 128 bytes (see [`SearchTree`](crate::SearchTree)).
#[repr(align(128))]
pub struct MdpSearchTree<M: Mdp, E> {
    tree: Tree<MdpLabel<M::State, M::Action>>,
    settings: Settings,
    evaluator: E,
    has_root: bool,
    path: Vec<NodeId>,
    depth: u32,
    actions: Vec<M::Action>,
    priors: Vec<f64>,
    noise: RootNoise,
    bounds: MinMax,
}

impl<M, E> MdpSearchTree<M, E>
where
    M: DiscreteActions,
    M::State: PartialEq,
    E: MdpEvaluator<M>,
{
    /// A tree searched with `config` (validated here) and `evaluator`; call
    /// [`MdpSearchTree::set_root`] before the first simulation.
    ///
    /// # Errors
    /// A bad field of `config`.
    pub fn new(config: &MctsConfig, evaluator: E, root: M::State) -> Result<Self> {
        Ok(MdpSearchTree {
            tree: Tree::with_root(MdpLabel::Outcome {
                state: root,
                reward: 0.0,
            }),
            settings: Settings::new(config)?,
            evaluator,
            has_root: false,
            path: scratch(),
            depth: 0,
            actions: scratch(),
            priors: Vec::new(),
            noise: RootNoise::default(),
            bounds: MinMax::default(),
        })
    }

    /// The arena.
    pub fn tree(&self) -> &Tree<MdpLabel<M::State, M::Action>> {
        &self.tree
    }

    /// The node ids of the last simulation's path, root first.
    pub fn path(&self) -> &[NodeId] {
        &self.path
    }

    /// The state of decision node `id`; panics on an action node.
    pub fn state_of(&self, id: NodeId) -> &M::State {
        state_in(&self.tree, id)
    }

    fn reward_of(&self, id: NodeId) -> f64 {
        match self.tree.node(id).label() {
            MdpLabel::Outcome { reward, .. } => *reward,
            MdpLabel::Action(_) => 0.0,
        }
    }

    fn action_of(&self, id: NodeId) -> &M::Action {
        match self.tree.node(id).label() {
            MdpLabel::Action(a) => a,
            MdpLabel::Outcome { .. } => panic!("node {id} is a decision node"),
        }
    }

    /// Starts a fresh tree at `state`.
    ///
    /// # Errors
    /// [`Error::TerminalState`] if `mdp` says `state` is terminal.
    pub fn set_root(&mut self, mdp: &M, state: &M::State) -> Result<()> {
        if mdp.is_terminal(state) {
            return Err(Error::TerminalState(
                "cannot search from a terminal state".to_string(),
            ));
        }
        self.tree.reset(MdpLabel::Outcome {
            state: state.clone(),
            reward: 0.0,
        });
        self.has_root = true;
        self.noise.forget();
        self.bounds = MinMax::default();
        Ok(())
    }

    /// Tree reuse: if `state` is the root state, or an outcome recorded one step below
    /// the root, makes it the root and returns `true`.
    pub fn advance_to(&mut self, state: &M::State) -> bool {
        if !self.has_root {
            return false;
        }
        if self.state_of(ROOT) == state {
            return true;
        }
        let mut found = None;
        'search: for a in self.tree.children(ROOT) {
            for o in self.tree.children(a) {
                if self.state_of(o) == state {
                    found = Some(o);
                    break 'search;
                }
            }
        }
        match found {
            Some(o) => {
                self.tree.reroot(o);
                if let MdpLabel::Outcome { reward, .. } = &mut self.tree.node_mut(ROOT).label {
                    *reward = 0.0;
                }
                self.noise.forget();
                self.bounds = MinMax::default();
                for node in self.tree.nodes() {
                    if node.is_chance()
                        && let Some(q) = node.mean()
                    {
                        self.bounds.add(q);
                    }
                }
                true
            }
            None => false,
        }
    }

    /// **Phase 1, selection**; see the [module docs](self). Samples the transitions of
    /// the actions it passes from `mdp` with `rng` and records the path.
    pub fn select<R: Rng + ?Sized>(&mut self, mdp: &M, rng: &mut R) -> MdpSelection<M::State> {
        self.path.clear();
        self.path.push(ROOT);
        self.depth = 0;
        let mut x = ROOT;
        loop {
            let node = self.tree.node(x);
            if node.flags & (EVALUATED | TERMINAL) != EVALUATED
                || self.depth >= self.settings.max_depth
            {
                return MdpSelection::Leaf(x);
            }
            let picked = if self.settings.normalize {
                best_child::<_, true>(&self.tree, x, &self.settings, false, self.bounds.scale())
            } else {
                best_child::<_, false>(&self.tree, x, &self.settings, false, Scale::IDENTITY)
            };
            let Some(a) = picked else {
                if self.tree.len() + 2 > self.settings.max_nodes as usize {
                    return MdpSelection::Leaf(x);
                }
                return MdpSelection::Expand(x);
            };
            self.path.push(a);
            let step = mdp.step(self.state_of(x), self.action_of(a), rng);
            self.depth += 1;
            let mut o = self.tree.node(a).first_child;
            while o != NONE {
                if *self.state_of(o) == step.next {
                    break;
                }
                o = self.tree.node(o).next_sibling;
            }
            if o == NONE {
                return MdpSelection::Outcome { action: a, step };
            }
            self.path.push(o);
            x = o;
        }
    }

    /// **Phase 2, expansion.** For [`MdpSelection::Expand`], adds the next untried action
    /// of the decision node and samples its outcome; for [`MdpSelection::Outcome`], takes
    /// the sampled transition. Adds the outcome's decision node and returns it, or,
    /// when the node cap leaves no room, returns the transition that the simulation
    /// phase then evaluates without a node.
    pub fn expand<R: Rng + ?Sized>(
        &mut self,
        selection: MdpSelection<M::State>,
        mdp: &M,
        rng: &mut R,
    ) -> std::result::Result<NodeId, Step<M::State>> {
        let (action, step) = match selection {
            MdpSelection::Leaf(id) => return Ok(id),
            MdpSelection::Expand(x) => {
                mdp.legal_actions(state_in(&self.tree, x), &mut self.actions);
                let node = self.tree.node(x);
                let a = self.actions[node.n_children()].clone();
                let prior = 1.0 / node.n_legal() as f32;
                let step = mdp.step(self.state_of(x), &a, rng);
                let id = self.tree.push_child(x, MdpLabel::Action(a), prior);
                self.tree.node_mut(id).flags |= CHANCE;
                self.path.push(id);
                self.depth += 1;
                (id, step)
            }
            MdpSelection::Outcome { action, step } => (action, step),
        };
        if self.tree.len() >= self.settings.max_nodes as usize {
            return Err(step);
        }
        let terminal = step.terminal;
        let id = self.tree.push_child(
            action,
            MdpLabel::Outcome {
                state: step.next,
                reward: step.reward,
            },
            1.0,
        );
        if terminal {
            self.tree.node_mut(id).flags |= TERMINAL;
        }
        self.path.push(id);
        Ok(id)
    }

    /// **Phase 3, simulation.** The return from the state of decision node `leaf`: 0 if
    /// it is terminal or at the depth limit, else the evaluator's estimate. The first
    /// evaluation records the number of legal actions and, with priors, creates every
    /// action node.
    ///
    /// # Errors
    /// A non-finite value, or bad priors, from the evaluator.
    pub fn simulate<R: Rng + ?Sized>(&mut self, leaf: NodeId, mdp: &M, rng: &mut R) -> Result<f64> {
        if self.tree.node(leaf).is_terminal() || self.depth >= self.settings.max_depth {
            return Ok(0.0);
        }
        if mdp.is_terminal(self.state_of(leaf)) {
            self.tree.node_mut(leaf).flags |= TERMINAL;
            return Ok(0.0);
        }
        mdp.legal_actions(state_in(&self.tree, leaf), &mut self.actions);
        if self.actions.is_empty() {
            self.tree.node_mut(leaf).flags |= TERMINAL;
            return Ok(0.0);
        }
        let value = self.evaluate_state(leaf, mdp, rng)?;
        if !self.tree.node(leaf).is_evaluated() {
            let k = self.actions.len();
            if k > usize::from(u16::MAX) {
                return Err(Error::invalid(
                    "legal_actions",
                    k,
                    "a state may have at most 65535 legal actions",
                ));
            }
            let node = self.tree.node_mut(leaf);
            node.n_legal = k as u16;
            node.flags |= EVALUATED;
            if !self.priors.is_empty() {
                normalise_priors(&mut self.priors, k)?;
                if self.tree.len() + k <= self.settings.max_nodes as usize {
                    for i in (0..k).rev() {
                        let id = self.tree.push_child(
                            leaf,
                            MdpLabel::Action(self.actions[i].clone()),
                            self.priors[i] as f32,
                        );
                        self.tree.node_mut(id).flags |= CHANCE;
                    }
                    self.tree.node_mut(leaf).flags |= EAGER;
                }
            }
        }
        Ok(value)
    }

    fn evaluate_state<R: Rng + ?Sized>(
        &mut self,
        leaf: NodeId,
        mdp: &M,
        rng: &mut R,
    ) -> Result<f64> {
        self.priors.clear();
        let steps_left = self.settings.max_depth - self.depth;
        let state = match self.tree.node(leaf).label() {
            MdpLabel::Outcome { state, .. } => state,
            MdpLabel::Action(_) => unreachable!("leaves are decision nodes"),
        };
        let value =
            self.evaluator
                .evaluate(mdp, state, &self.actions, steps_left, &mut self.priors, rng);
        if !value.is_finite() {
            return Err(Error::invalid(
                "value",
                value,
                "an evaluator's value must be finite",
            ));
        }
        Ok(value)
    }

    /// The value of a transition that could not get a node (the tree is full):
    /// `r + gamma V(s')` with `V(s')` from one evaluation (0 if `s'` is terminal).
    fn evaluate_step<R: Rng + ?Sized>(
        &mut self,
        step: &Step<M::State>,
        mdp: &M,
        rng: &mut R,
    ) -> Result<f64> {
        if step.terminal || self.depth >= self.settings.max_depth || mdp.is_terminal(&step.next) {
            return Ok(step.reward);
        }
        mdp.legal_actions(&step.next, &mut self.actions);
        if self.actions.is_empty() {
            return Ok(step.reward);
        }
        self.priors.clear();
        let steps_left = self.settings.max_depth - self.depth;
        let v = self.evaluator.evaluate(
            mdp,
            &step.next,
            &self.actions,
            steps_left,
            &mut self.priors,
            rng,
        );
        if !v.is_finite() {
            return Err(Error::invalid(
                "value",
                v,
                "an evaluator's value must be finite",
            ));
        }
        Ok(step.reward + mdp.discount() * v)
    }

    /// **Phase 4, backpropagation.** `value` is the return from the state after the last
    /// node of the path (for a decision node, from its state; for an action node whose
    /// outcome got no node, `r + gamma V(s')` already). Every decision node receives the
    /// return `G` from its state and every action node `r + gamma G` of the outcome below
    /// it.
    pub fn backpropagate(&mut self, value: f64, gamma: f64) {
        let mut g = value;
        for i in (0..self.path.len()).rev() {
            let id = self.path[i];
            let chance = self.tree.node(id).is_chance();
            if chance && i + 1 < self.path.len() {
                g = self.reward_of(self.path[i + 1]) + gamma * g;
            }
            self.tree.update(id, g);
            if chance {
                let node = self.tree.node(id);
                self.bounds.add(node.w / f64::from(node.n));
            }
        }
    }

    /// One simulation: the four phases. Returns the node where it ended.
    ///
    /// # Errors
    /// No root was set; an evaluator error.
    pub fn simulation<R: Rng + ?Sized>(&mut self, mdp: &M, rng: &mut R) -> Result<NodeId> {
        if !self.has_root {
            return Err(Error::invalid("root", "none", "call `set_root` first"));
        }
        self.tree.grow_in_breadth_first_order(2);
        let selection = self.select(mdp, rng);
        let (end, value) = match self.expand(selection, mdp, rng) {
            Ok(leaf) => (leaf, self.simulate(leaf, mdp, rng)?),
            Err(step) => {
                let end = *self.path.last().expect("the path holds the root");
                (end, self.evaluate_step(&step, mdp, rng)?)
            }
        };
        self.backpropagate(value, mdp.discount());
        Ok(end)
    }

    /// Evaluates the root state if it has not been evaluated yet (its legal actions,
    /// and its action nodes when the evaluator gives priors), without backing up a
    /// value; see [`SearchTree::prepare_root`](crate::SearchTree::prepare_root).
    ///
    /// # Errors
    /// No root was set; an evaluator error.
    pub fn prepare_root<R: Rng + ?Sized>(&mut self, mdp: &M, rng: &mut R) -> Result<()> {
        if !self.has_root {
            return Err(Error::invalid("root", "none", "call `set_root` first"));
        }
        if self.tree.node(ROOT).is_evaluated() {
            return Ok(());
        }
        self.depth = 0;
        self.simulate(ROOT, mdp, rng)?;
        Ok(())
    }

    /// Runs up to `simulations` simulations (fewer if `deadline` passes first), after
    /// [`MdpSearchTree::prepare_root`] and with the configured root noise. Returns the
    /// number run.
    ///
    /// # Errors
    /// As [`MdpSearchTree::simulation`].
    pub fn run<R: Rng + ?Sized>(
        &mut self,
        mdp: &M,
        simulations: u32,
        deadline: Option<Instant>,
        rng: &mut R,
    ) -> Result<u32> {
        let mut done = 0u32;
        if simulations == 0 {
            return Ok(0);
        }
        self.prepare_root(mdp, rng)?;
        if let Some(noise) = self.settings.noise {
            self.complete_root(mdp);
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
            self.simulation(mdp, rng)?;
            done += 1;
        }
        Ok(done)
    }

    fn complete_root(&mut self, mdp: &M) {
        let node = self.tree.node(ROOT);
        if node.flags & EAGER != 0 || node.is_terminal() || !node.is_evaluated() {
            return;
        }
        mdp.legal_actions(state_in(&self.tree, ROOT), &mut self.actions);
        let k = self.actions.len();
        let prior = 1.0 / k as f32;
        for i in (node.n_children()..k).rev() {
            let id = self
                .tree
                .push_child(ROOT, MdpLabel::Action(self.actions[i].clone()), prior);
            self.tree.node_mut(id).flags |= CHANCE;
        }
        self.tree.node_mut(ROOT).flags |= EAGER;
    }

    /// The top `depth` levels of the tree (action and outcome levels count separately),
    /// at most `width` children a node. Action nodes show `W` and `Q` of `Q(s, a)`;
    /// outcome nodes show the state, the reward, and the return from the state.
    pub fn dump(&self, depth: usize, width: usize) -> String
    where
        M::State: std::fmt::Debug,
        M::Action: std::fmt::Debug,
    {
        self.tree.dump(ROOT, depth, width, |label| match label {
            MdpLabel::Action(a) => format!("action {a:?}"),
            MdpLabel::Outcome { state, reward } => format!("state {state:?} (r = {reward})"),
        })
    }
}

impl<M: Mdp, E: Clone> Clone for MdpSearchTree<M, E> {
    fn clone(&self) -> Self {
        MdpSearchTree {
            tree: self.tree.clone(),
            settings: self.settings,
            evaluator: self.evaluator.clone(),
            has_root: self.has_root,
            path: clone_scratch(&self.path),
            depth: self.depth,
            actions: clone_scratch(&self.actions),
            priors: self.priors.clone(),
            noise: self.noise.clone(),
            bounds: self.bounds,
        }
    }
}

impl<M: Mdp, E> std::fmt::Debug for MdpSearchTree<M, E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MdpSearchTree")
            .field("nodes", &self.tree.len())
            .field("has_root", &self.has_root)
            .finish_non_exhaustive()
    }
}

/// Monte Carlo tree search for an MDP with discrete actions; see the
/// [module docs](self). Owns the simulator; implements [`Policy`].
pub struct MdpMcts<M: Mdp, E = RandomRollout<<M as Mdp>::Action>> {
    config: MctsConfig,
    mdp: M,
    trees: Vec<MdpSearchTree<M, E>>,
    result: SearchResult<M::Action>,
    actions: Vec<M::Action>,
}

impl<M: Mdp + Clone, E: Clone> Clone for MdpMcts<M, E> {
    fn clone(&self) -> Self {
        MdpMcts {
            config: self.config.clone(),
            mdp: self.mdp.clone(),
            trees: self.trees.clone(),
            result: self.result.clone(),
            actions: self.actions.clone(),
        }
    }
}

impl<M: Mdp, E> std::fmt::Debug for MdpMcts<M, E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MdpMcts")
            .field("config", &self.config)
            .field("trees", &self.trees)
            .finish_non_exhaustive()
    }
}

impl<M> MdpMcts<M>
where
    M: DiscreteActions + Sync,
    M::State: PartialEq + Send,
    M::Action: PartialEq + Send,
{
    /// A search of `mdp` with the random-rollout evaluator.
    ///
    /// # Errors
    /// A bad field of `config`.
    pub fn new(config: MctsConfig, mdp: M) -> Result<Self> {
        MdpMcts::with_evaluator(config, mdp, RandomRollout::new())
    }
}

impl<M, E> MdpMcts<M, E>
where
    M: DiscreteActions + Sync,
    M::State: PartialEq + Send,
    M::Action: PartialEq + Send,
    E: MdpEvaluator<M> + Clone + Send,
{
    /// A search of `mdp` with `evaluator` (cloned once per tree).
    ///
    /// # Errors
    /// A bad field of `config`.
    pub fn with_evaluator(config: MctsConfig, mdp: M, evaluator: E) -> Result<Self> {
        let mut rng = rng_from_seed(0); // only to name a placeholder root state
        let root = mdp.initial_state(&mut rng);
        let first = MdpSearchTree::new(&config, evaluator, root)?;
        let mut trees = Vec::with_capacity(config.trees as usize);
        for _ in 1..config.trees {
            trees.push(first.clone());
        }
        trees.push(first);
        Ok(MdpMcts {
            config,
            mdp,
            trees,
            result: SearchResult::empty(),
            actions: Vec::new(),
        })
    }

    /// The simulator.
    pub fn mdp(&self) -> &M {
        &self.mdp
    }

    /// The configuration.
    pub fn config(&self) -> &MctsConfig {
        &self.config
    }

    /// The trees.
    pub fn trees(&self) -> &[MdpSearchTree<M, E>] {
        &self.trees
    }

    /// Forgets the trees.
    pub fn clear(&mut self) {
        for t in &mut self.trees {
            t.has_root = false;
            t.noise.forget();
        }
    }

    /// Searches from `state`; see [`Mcts::search`](crate::Mcts::search) for the budget,
    /// the seeds, tree reuse and the final move.
    ///
    /// # Errors
    /// [`Error::TerminalState`] if `state` is terminal; an evaluator error.
    pub fn search<R: Rng + ?Sized>(
        &mut self,
        state: &M::State,
        rng: &mut R,
    ) -> Result<&SearchResult<M::Action>> {
        let start = Instant::now();
        if self.mdp.is_terminal(state) {
            return Err(Error::TerminalState(
                "cannot search from a terminal state".to_string(),
            ));
        }
        for t in &mut self.trees {
            if !(self.config.reuse_tree && t.advance_to(state)) {
                t.set_root(&self.mdp, state)?;
            }
        }
        let deadline = self.config.time_limit.map(|d| start + d);
        let n_trees = self.trees.len() as u32;
        let sims = self.config.simulations;
        let mut done: u64 = 0;
        if n_trees == 1 {
            done += u64::from(self.trees[0].run(&self.mdp, sims, deadline, rng)?);
        } else {
            let seeds = task_seeds(rng, n_trees as usize);
            let share = |i: usize| sims / n_trees + u32::from((i as u32) < sims % n_trees);
            let mdp = &self.mdp;
            let counts: Vec<Result<u32>> = {
                #[cfg(feature = "parallel")]
                {
                    use rayon::prelude::*;
                    self.trees
                        .par_iter_mut()
                        .zip(seeds.par_iter())
                        .enumerate()
                        .map(|(i, (t, &seed))| {
                            t.run(mdp, share(i), deadline, &mut rng_from_seed(seed))
                        })
                        .collect()
                }
                #[cfg(not(feature = "parallel"))]
                {
                    self.trees
                        .iter_mut()
                        .zip(seeds.iter())
                        .enumerate()
                        .map(|(i, (t, &seed))| {
                            t.run(mdp, share(i), deadline, &mut rng_from_seed(seed))
                        })
                        .collect()
                }
            };
            for c in counts {
                done += u64::from(c?);
            }
        }
        self.merge(state, done, rng);
        self.result.set_elapsed(start.elapsed());
        Ok(&self.result)
    }

    fn merge<R: Rng + ?Sized>(&mut self, state: &M::State, done: u64, rng: &mut R) {
        self.mdp.legal_actions(state, &mut self.actions);
        let mut moves = Vec::with_capacity(self.actions.len());
        for a in &self.actions {
            let mut stats = MoveStats {
                mv: a.clone(),
                visits: 0,
                value_sum: 0.0,
                prior: f64::NAN,
            };
            let label = MdpLabel::Action(a.clone());
            for t in &self.trees {
                if let Some(c) = t.tree.find_child(ROOT, &label) {
                    let node = t.tree.node(c);
                    stats.visits += u64::from(node.visits());
                    stats.value_sum += node.value_sum();
                    if stats.prior.is_nan() {
                        stats.prior = node.prior();
                    }
                }
            }
            if stats.prior.is_nan() {
                stats.prior = 1.0 / self.actions.len() as f64;
            }
            moves.push(stats);
        }
        let best = choose(&moves, self.config.temperature, rng);
        // The principal variation: actions only (the most visited action, then the most
        // visited outcome's most visited action, ...), in the tree that visited the
        // chosen action most.
        let mut pv = vec![moves[best].mv.clone()];
        let label = MdpLabel::Action(moves[best].mv.clone());
        let mut best_tree: Option<(usize, NodeId, u32)> = None;
        for (i, t) in self.trees.iter().enumerate() {
            if let Some(c) = t.tree.find_child(ROOT, &label) {
                let n = t.tree.node(c).visits();
                if best_tree.is_none_or(|(_, _, bn)| n > bn) {
                    best_tree = Some((i, c, n));
                }
            }
        }
        if let Some((i, c, _)) = best_tree {
            let tree = &self.trees[i].tree;
            for id in tree.principal_variation(c) {
                if let MdpLabel::Action(a) = tree.node(id).label() {
                    pv.push(a.clone());
                }
            }
        }
        let nodes = self.trees.iter().map(|t| t.tree.len()).sum();
        self.result.fill(moves, best, pv, done, nodes);
    }
}

impl<M, E> Policy<M::State> for MdpMcts<M, E>
where
    M: DiscreteActions + Sync,
    M::State: PartialEq + Send,
    M::Action: PartialEq + Send,
    E: MdpEvaluator<M> + Clone + Send,
{
    type Action = M::Action;

    /// Searches from `state` and returns the chosen action.
    fn act<R: Rng + ?Sized>(&mut self, state: &M::State, rng: &mut R) -> Result<M::Action> {
        Ok(self.search(state, rng)?.best_move())
    }

    /// Forgets the trees.
    fn reset(&mut self) {
        self.clear();
    }
}
