//! The search tree: an arena of nodes indexed by `u32`.
//!
//! Every node of a search lives in one `Vec<Node<L>>`; a node refers to its first child
//! and to its next sibling by index, so the tree is a forest of singly linked sibling
//! lists hanging off their parents. A node stands for the *edge* that leads into it: it
//! holds the statistics of that edge,
//!
//! ```text
//!     N(s, a)   visits            (u32)
//!     W(s, a)   sum of the values backed up through the edge   (f64)
//!     Q(s, a) = W(s, a) / N(s, a) the mean value
//!     P(s, a)   the prior of the edge (f32; 1/k for the uniform prior of k moves)
//! ```
//!
//! and the label of the edge `L` (the move for games; for MDPs an action or a sampled
//! outcome). For a two-player game, `W` and `Q` are seen from the player who made the
//! move into the node, so a parent picks the child of largest `Q`.
//!
//! A node takes 32 bytes when the label is a byte-sized move (tic-tac-toe, connect four);
//! see the `size_of` test of the crate. Children are created lazily, one per visit, when
//! the evaluator gives uniform priors (no memory for moves that are never tried), and all
//! at once, with their priors, when it gives its own priors (PUCT with a heuristic or a
//! network). Nodes are never freed during a search; [`Tree::reroot`] keeps the subtree
//! under a played move and compacts it in place for the next search (tree reuse).
//!
//! When the arena is full, the searches grow it with
//! [`Tree::grow_in_breadth_first_order`]: the nodes are copied into the larger buffer in
//! breadth-first order, so that siblings, created at different times, end up next to each
//! other and selection's walk over them reads neighbouring memory (about 15% faster
//! searches of 100,000 simulations). Node ids therefore stay valid only until the next
//! simulation starts.
//!
//! ```
//! use mbrl_mcts::tree::{NONE, Tree};
//!
//! // A root with two children, built by hand.
//! let mut tree: Tree<char> = Tree::with_root('r');
//! let a = tree.push_child(0, 'a', 0.5);
//! let b = tree.push_child(0, 'b', 0.5);
//! tree.update(0, 1.0);
//! tree.update(b, 1.0);
//! let labels: Vec<char> = tree.children(0).map(|c| *tree.node(c).label()).collect();
//! assert_eq!(labels, ['b', 'a']); // newest first
//! assert_eq!(tree.node(b).visits(), 1);
//! assert_eq!(tree.node(a).mean(), None);
//! assert_eq!(tree.node(a).first_child(), NONE);
//! ```

use std::fmt::Write as _;

/// The index of a node in the arena.
pub type NodeId = u32;

/// "No node": the link of a node without children or without a next sibling.
pub const NONE: NodeId = u32::MAX;

/// The root of every tree.
pub const ROOT: NodeId = 0;

/// The node has been evaluated: its legal moves are counted (`n_legal`) and its
/// children, if any, exist or can be created.
pub(crate) const EVALUATED: u8 = 1;
/// The node is a terminal position or state (no children ever).
pub(crate) const TERMINAL: u8 = 2;
/// The node's children were all created at once with the evaluator's priors.
pub(crate) const EAGER: u8 = 4;
/// MDP trees: the node is an action (chance) node; its children are sampled outcomes.
pub(crate) const CHANCE: u8 = 8;

/// One node of the arena: the statistics of the edge into it, its label and its links.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Node<L> {
    pub(crate) w: f64,
    pub(crate) n: u32,
    pub(crate) prior: f32,
    pub(crate) first_child: NodeId,
    pub(crate) next_sibling: NodeId,
    pub(crate) n_children: u16,
    pub(crate) n_legal: u16,
    pub(crate) flags: u8,
    pub(crate) label: L,
}

impl<L> Node<L> {
    fn new(label: L, prior: f32) -> Self {
        Node {
            w: 0.0,
            n: 0,
            prior,
            first_child: NONE,
            next_sibling: NONE,
            n_children: 0,
            n_legal: 0,
            flags: 0,
            label,
        }
    }

    /// `N`: the number of simulations that went through this node.
    #[inline]
    pub fn visits(&self) -> u32 {
        self.n
    }

    /// `W`: the sum of the values backed up through this node.
    #[inline]
    pub fn value_sum(&self) -> f64 {
        self.w
    }

    /// `Q = W / N`, or `None` before the first visit.
    #[inline]
    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.w / f64::from(self.n))
    }

    /// `P`: the prior probability of the edge into this node.
    #[inline]
    pub fn prior(&self) -> f64 {
        f64::from(self.prior)
    }

    /// The label of the edge into this node (a move, an action, an outcome).
    #[inline]
    pub fn label(&self) -> &L {
        &self.label
    }

    /// The first child, or [`NONE`].
    #[inline]
    pub fn first_child(&self) -> NodeId {
        self.first_child
    }

    /// The next sibling, or [`NONE`].
    #[inline]
    pub fn next_sibling(&self) -> NodeId {
        self.next_sibling
    }

    /// The number of children created so far.
    #[inline]
    pub fn n_children(&self) -> usize {
        usize::from(self.n_children)
    }

    /// The number of legal moves of the node's position (0 before it is evaluated and
    /// for terminal nodes).
    #[inline]
    pub fn n_legal(&self) -> usize {
        usize::from(self.n_legal)
    }

    /// `true` once the node's position has been evaluated (by the evaluator or, for a
    /// terminal position, by its outcome).
    #[inline]
    pub fn is_evaluated(&self) -> bool {
        self.flags & (EVALUATED | TERMINAL) != 0
    }

    /// `true` if the node is a terminal position (a finished game, a terminal state).
    #[inline]
    pub fn is_terminal(&self) -> bool {
        self.flags & TERMINAL != 0
    }

    /// `true` if every legal move has a child.
    #[inline]
    pub fn is_fully_expanded(&self) -> bool {
        self.flags & EVALUATED != 0 && self.n_children == self.n_legal
    }

    /// MDP trees: `true` for an action (chance) node, whose children are the sampled
    /// outcomes of the action.
    #[inline]
    pub fn is_chance(&self) -> bool {
        self.flags & CHANCE != 0
    }
}

/// The arena of a search tree; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Tree<L> {
    nodes: Vec<Node<L>>,
}

/// The children of a node, newest first (an iterator over [`NodeId`]s).
#[derive(Debug, Clone)]
pub struct Children<'a, L> {
    nodes: &'a [Node<L>],
    next: NodeId,
}

impl<L> Iterator for Children<'_, L> {
    type Item = NodeId;

    #[inline]
    fn next(&mut self) -> Option<NodeId> {
        if self.next == NONE {
            return None;
        }
        let id = self.next;
        self.next = self.nodes[id as usize].next_sibling;
        Some(id)
    }
}

impl<L> Tree<L> {
    /// A tree holding only a root with label `root` (prior 1).
    pub fn with_root(root: L) -> Self {
        Tree {
            nodes: vec![Node::new(root, 1.0)],
        }
    }

    /// Forgets every node and starts again from a root labelled `root`; keeps the
    /// arena's memory.
    pub fn reset(&mut self, root: L) {
        self.nodes.clear();
        self.nodes.push(Node::new(root, 1.0));
    }

    /// The number of nodes.
    #[inline]
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// `true` if the tree holds only its root (a tree is never empty).
    pub fn is_empty(&self) -> bool {
        self.nodes.len() <= 1
    }

    /// The number of nodes the arena can hold without growing.
    pub fn capacity(&self) -> usize {
        self.nodes.capacity()
    }

    /// Reserves room for `additional` more nodes.
    pub fn reserve(&mut self, additional: usize) {
        self.nodes.reserve(additional);
    }

    /// Makes room for at least `additional` more nodes. When the arena must grow, it is
    /// rebuilt in breadth-first order into the larger buffer instead of being copied
    /// as it is: the children of every node then sit next to each other, so the sibling
    /// walk of selection reads neighbouring memory. Ids change, statistics and child
    /// order do not. Costs what the copy of a growing `Vec` costs, and only happens when
    /// the capacity doubles.
    pub fn grow_in_breadth_first_order(&mut self, additional: usize)
    where
        L: Clone,
    {
        let needed = self.nodes.len() + additional;
        if needed <= self.nodes.capacity() {
            return;
        }
        let capacity = needed.max(2 * self.nodes.capacity()).max(64);
        let mut new: Vec<Node<L>> = Vec::with_capacity(capacity);
        new.push(self.nodes[0].clone());
        let mut head = 0;
        while head < new.len() {
            // `first_child` of a copied node still holds the old id of its first child.
            let mut c = new[head].first_child;
            if c != NONE {
                let start = new.len();
                while c != NONE {
                    let node = self.nodes[c as usize].clone();
                    c = node.next_sibling;
                    new.push(node);
                }
                let end = new.len();
                for (i, node) in new[start..end].iter_mut().enumerate() {
                    node.next_sibling = if start + i + 1 < end {
                        (start + i + 1) as NodeId
                    } else {
                        NONE
                    };
                }
                new[head].first_child = start as NodeId;
            }
            head += 1;
        }
        debug_assert_eq!(new.len(), self.nodes.len(), "every node is reachable");
        self.nodes = new;
    }

    /// The node `id`. Panics if `id` is not a node of this tree.
    #[inline]
    pub fn node(&self, id: NodeId) -> &Node<L> {
        &self.nodes[id as usize]
    }

    #[inline]
    pub(crate) fn node_mut(&mut self, id: NodeId) -> &mut Node<L> {
        &mut self.nodes[id as usize]
    }

    /// Every node, in arena order (the root first).
    pub fn nodes(&self) -> &[Node<L>] {
        &self.nodes
    }

    /// The children of `id`, newest first.
    #[inline]
    pub fn children(&self, id: NodeId) -> Children<'_, L> {
        Children {
            nodes: &self.nodes,
            next: self.nodes[id as usize].first_child,
        }
    }

    /// The child of `id` whose label is `label`, if it exists.
    pub fn find_child(&self, id: NodeId, label: &L) -> Option<NodeId>
    where
        L: PartialEq,
    {
        self.children(id).find(|&c| self.node(c).label == *label)
    }

    /// Adds a child labelled `label` with prior `prior` in front of `parent`'s children
    /// and returns its id. Panics if the arena would exceed `u32::MAX - 1` nodes.
    #[inline]
    pub fn push_child(&mut self, parent: NodeId, label: L, prior: f32) -> NodeId {
        let id = self.nodes.len();
        assert!(id < NONE as usize, "the arena is full ({id} nodes)");
        let id = id as NodeId;
        let p = &mut self.nodes[parent as usize];
        let mut node = Node::new(label, prior);
        node.next_sibling = p.first_child;
        p.first_child = id;
        p.n_children += 1;
        self.nodes.push(node);
        id
    }

    /// Adds one visit with value `value` to node `id`: `N += 1`, `W += value`.
    #[inline]
    pub fn update(&mut self, id: NodeId, value: f64) {
        let node = &mut self.nodes[id as usize];
        node.n += 1;
        node.w += value;
    }

    /// The most visited child of `id` (ties: the larger `Q`, then the newer child).
    pub fn most_visited_child(&self, id: NodeId) -> Option<NodeId> {
        let mut best: Option<NodeId> = None;
        for c in self.children(id) {
            let node = self.node(c);
            let better = match best {
                None => true,
                Some(b) => {
                    let bn = self.node(b);
                    node.n > bn.n
                        || (node.n == bn.n
                            && node.mean().unwrap_or(f64::NEG_INFINITY)
                                > bn.mean().unwrap_or(f64::NEG_INFINITY))
                }
            };
            if better {
                best = Some(c);
            }
        }
        best
    }

    /// The principal variation from `from`: the path that follows the most visited
    /// child while it has been visited, as node ids (without `from`).
    pub fn principal_variation(&self, from: NodeId) -> Vec<NodeId> {
        let mut out = Vec::new();
        self.principal_variation_into(from, &mut out);
        out
    }

    /// [`Tree::principal_variation`] into a caller's buffer (cleared first), so that
    /// nothing is allocated once the buffer has grown.
    pub fn principal_variation_into(&self, from: NodeId, out: &mut Vec<NodeId>) {
        out.clear();
        let mut id = from;
        while let Some(c) = self.most_visited_child(id) {
            if self.node(c).n == 0 {
                break;
            }
            out.push(c);
            id = c;
        }
    }

    /// Makes `new_root` the root: keeps its subtree, drops every other node, and
    /// compacts the arena in place (the statistics of the kept nodes are unchanged).
    ///
    /// A node is always created after its parent, so it has a larger index. One pass in
    /// increasing index order from `new_root` therefore marks the kept nodes (a node is
    /// kept if its parent was) and numbers them in their old order, the new root
    /// becoming 0; a second pass moves each kept node down to its new index, which is
    /// never above the old one, and rewrites its links. The numbering table is a
    /// temporary `Vec<u32>` (4 bytes a node, freed on return).
    pub fn reroot(&mut self, new_root: NodeId) {
        if new_root == ROOT {
            return;
        }
        let len = self.nodes.len();
        let start = new_root as usize;
        assert!(start < len, "node {new_root} is not in the tree");
        let mut remap = vec![NONE; len - start];
        remap[0] = 0;
        let mut count: u32 = 0;
        for i in start..len {
            if remap[i - start] == NONE {
                continue;
            }
            remap[i - start] = count;
            count += 1;
            let mut c = self.nodes[i].first_child;
            while c != NONE {
                remap[c as usize - start] = 0; // reachable; numbered when reached
                c = self.nodes[c as usize].next_sibling;
            }
        }
        let map = |id: NodeId| {
            if id == NONE {
                NONE
            } else {
                remap[id as usize - start]
            }
        };
        for i in start..len {
            let to = remap[i - start];
            if to == NONE {
                continue;
            }
            let first = map(self.nodes[i].first_child);
            let next = if i == start {
                NONE
            } else {
                map(self.nodes[i].next_sibling)
            };
            self.nodes.swap(to as usize, i);
            let node = &mut self.nodes[to as usize];
            node.first_child = first;
            node.next_sibling = next;
        }
        self.nodes.truncate(count as usize);
    }

    /// Checks the structure of the tree and returns the first violation found:
    ///
    /// - every link points into the arena, and the children lists have the counted
    ///   length;
    /// - `N(x) >= sum of N(c)` over the children `c` of every node `x`;
    /// - every visited node's `Q` lies in `[lo, hi]` (up to `1e-9`);
    /// - at every node whose children were all created with their priors (and at every
    ///   node with all its moves created), the priors sum to 1 (up to `1e-4`, as they
    ///   are stored in `f32`), and never exceed 1 at any node.
    ///
    /// The exact visit identity `N(x) = sum N(c) + (simulations ended at x)` needs to
    /// know where simulations ended; the crate's tests record that with
    /// [`SearchTree::simulation`](crate::SearchTree::simulation) and compare.
    ///
    /// # Errors
    /// A message naming the node and the violated property.
    pub fn check_invariants(&self, lo: f64, hi: f64) -> Result<(), String> {
        let len = self.nodes.len();
        for (i, node) in self.nodes.iter().enumerate() {
            let mut sum_n: u64 = 0;
            let mut sum_p = 0.0f64;
            let mut count = 0usize;
            let mut c = node.first_child;
            while c != NONE {
                if c as usize >= len || c as usize <= i {
                    return Err(format!("node {i}: child link {c} is out of order"));
                }
                let child = &self.nodes[c as usize];
                sum_n += u64::from(child.n);
                sum_p += f64::from(child.prior);
                count += 1;
                if count > len {
                    return Err(format!("node {i}: the children list has a cycle"));
                }
                c = child.next_sibling;
            }
            if count != usize::from(node.n_children) {
                return Err(format!(
                    "node {i}: {count} children linked but {} counted",
                    node.n_children
                ));
            }
            if u64::from(node.n) < sum_n {
                return Err(format!(
                    "node {i}: N = {} is less than the children's sum {sum_n}",
                    node.n
                ));
            }
            if let Some(q) = node.mean()
                && !(q >= lo - 1e-9 && q <= hi + 1e-9)
            {
                return Err(format!("node {i}: Q = {q} outside [{lo}, {hi}]"));
            }
            if node.flags & CHANCE != 0 {
                continue; // outcome children carry no priors
            }
            if count > 0 && sum_p > 1.0 + 1e-4 {
                return Err(format!("node {i}: the priors sum to {sum_p} > 1"));
            }
            let complete = node.flags & EAGER != 0 || (count > 0 && count == node.n_legal());
            if complete && (sum_p - 1.0).abs() > 1e-4 {
                return Err(format!(
                    "node {i}: the priors of its {count} children sum to {sum_p}, not 1"
                ));
            }
        }
        Ok(())
    }

    /// A readable dump of the top `depth` levels under `from`: one line per node with its
    /// label (written by `label`), `N`, `W`, `Q` and `P`, children sorted by visits (most
    /// first); at most `width` children are shown per node (the rest are summarised in
    /// one line). Unvisited children are left out.
    ///
    /// ```text
    /// root  N=2  W=1.000  Q=0.500
    /// ├── 5  N=1  W=1.000  Q=1.000  P=0.111
    /// └── 1  N=1  W=0.000  Q=0.000  P=0.111
    /// ```
    pub fn dump(
        &self,
        from: NodeId,
        depth: usize,
        width: usize,
        label: impl Fn(&L) -> String,
    ) -> String {
        let mut out = String::new();
        let node = self.node(from);
        let _ = writeln!(
            out,
            "root  N={}  W={:.3}  Q={}",
            node.n,
            node.w,
            fmt_q(node.mean())
        );
        self.dump_children(from, depth, width, "", &label, &mut out);
        out
    }

    fn dump_children(
        &self,
        id: NodeId,
        depth: usize,
        width: usize,
        indent: &str,
        label: &dyn Fn(&L) -> String,
        out: &mut String,
    ) {
        if depth == 0 {
            return;
        }
        let mut kids: Vec<NodeId> = self.children(id).filter(|&c| self.node(c).n > 0).collect();
        // Most visits first; ties in creation order.
        kids.sort_by(|&a, &b| self.node(b).n.cmp(&self.node(a).n).then(a.cmp(&b)));
        let hidden = kids.len().saturating_sub(width);
        kids.truncate(width);
        for (k, &c) in kids.iter().enumerate() {
            let last = k + 1 == kids.len() && hidden == 0;
            let node = self.node(c);
            let _ = write!(
                out,
                "{indent}{}{}  N={}  W={:.3}  Q={}",
                if last { "└── " } else { "├── " },
                label(&node.label),
                node.n,
                node.w,
                fmt_q(node.mean()),
            );
            if node.flags & CHANCE == 0 {
                let _ = write!(out, "  P={:.3}", node.prior);
            }
            if node.is_terminal() {
                out.push_str("  (terminal)");
            }
            out.push('\n');
            let deeper = format!("{indent}{}", if last { "    " } else { "│   " });
            self.dump_children(c, depth - 1, width, &deeper, label, out);
        }
        if hidden > 0 {
            let _ = writeln!(out, "{indent}└── ... {hidden} more");
        }
    }
}

fn fmt_q(q: Option<f64>) -> String {
    match q {
        Some(q) => format!("{q:.3}"),
        None => "-".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Tree<u8> {
        // 0 -> {1, 2}; 2 -> {3, 4}; 1 -> {5}
        let mut t = Tree::with_root(0u8);
        let a = t.push_child(ROOT, 1, 0.5);
        let b = t.push_child(ROOT, 2, 0.5);
        t.push_child(b, 3, 0.5);
        t.push_child(b, 4, 0.5);
        t.push_child(a, 5, 1.0);
        for (id, v) in [(0, 0.5), (1, 1.0), (2, 0.0), (3, 1.0), (4, 1.0), (5, 0.0)] {
            t.update(id, v);
        }
        t.update(0, 0.5);
        t.update(0, 0.5);
        t.update(2, 0.5);
        t
    }

    #[test]
    fn reroot_keeps_the_subtree_with_its_statistics() {
        let mut t = sample();
        let before: Vec<(u8, u32, f64)> = [2u32, 3, 4]
            .iter()
            .map(|&i| (t.node(i).label, t.node(i).n, t.node(i).w))
            .collect();
        t.reroot(2);
        assert_eq!(t.len(), 3);
        assert_eq!(t.node(ROOT).label, 2);
        assert_eq!(t.node(ROOT).next_sibling, NONE);
        let mut got = vec![(t.node(0).label, t.node(0).n, t.node(0).w)];
        for c in t.children(ROOT) {
            got.push((t.node(c).label, t.node(c).n, t.node(c).w));
        }
        got[1..].sort_by_key(|x| x.0);
        assert_eq!(got, before);
        assert!(t.check_invariants(0.0, 1.0).is_ok());
    }

    #[test]
    fn growing_in_breadth_first_order_keeps_the_tree_and_makes_siblings_adjacent() {
        let t0 = sample();
        let mut t = t0.clone();
        t.grow_in_breadth_first_order(t.nodes.capacity() + 1);
        assert!(t.capacity() > t0.capacity());
        assert_eq!(t.len(), t0.len());
        // The same tree: labels, statistics and child order, walked from the root.
        fn walk(t: &Tree<u8>, id: NodeId, out: &mut Vec<(u8, u32, f64, usize)>) {
            let n = t.node(id);
            out.push((n.label, n.n, n.w, n.n_children()));
            for c in t.children(id) {
                walk(t, c, out);
            }
        }
        let (mut a, mut b) = (Vec::new(), Vec::new());
        walk(&t0, ROOT, &mut a);
        walk(&t, ROOT, &mut b);
        assert_eq!(a, b);
        // Siblings are consecutive ids.
        for id in 0..t.len() as NodeId {
            let kids: Vec<NodeId> = t.children(id).collect();
            assert!(kids.windows(2).all(|w| w[1] == w[0] + 1), "{kids:?}");
        }
        assert!(t.check_invariants(0.0, 1.0).is_ok());
        // No growth needed: nothing changes.
        let before = t.clone();
        t.grow_in_breadth_first_order(1);
        assert_eq!(t, before);
    }

    #[test]
    fn invariant_violations_are_reported() {
        let mut t = sample();
        assert!(t.check_invariants(0.0, 1.0).is_ok());
        // Q = 1 is outside [0, 0.9].
        let e = t.check_invariants(0.0, 0.9).unwrap_err();
        assert!(e.contains("outside"), "{e}");
        t.nodes[2].n = 1; // fewer visits than its children
        let e = t.check_invariants(0.0, 1.0).unwrap_err();
        assert!(e.contains("less than the children's sum"), "{e}");
        let mut t = sample();
        t.nodes[3].prior = 0.9; // the priors of node 2's children sum to 1.4
        let e = t.check_invariants(0.0, 1.0).unwrap_err();
        assert!(e.contains("> 1"), "{e}");
    }

    #[test]
    fn principal_variation_and_dump() {
        let t = sample();
        // Root children: 1 (N=1), 2 (N=2) -> 2; then 3 and 4 tie at N = 1, Q = 1:
        // the newer, 4, is listed first and wins the tie.
        let pv: Vec<u8> = t
            .principal_variation(ROOT)
            .iter()
            .map(|&i| t.node(i).label)
            .collect();
        assert_eq!(pv, [2, 4]);
        let d = t.dump(ROOT, 2, 8, |l| l.to_string());
        assert!(
            d.starts_with("root  N=3  W=1.500  Q=0.500\n├── 2  N=2"),
            "{d}"
        );
        assert!(
            d.contains("│   ├── 3  N=1  W=1.000  Q=1.000  P=0.500"),
            "{d}"
        );
        let d = t.dump(ROOT, 1, 1, |l| l.to_string());
        assert!(d.contains("└── ... 1 more"), "{d}");
    }
}
