"""Pure-Python UCT (UCB1, c = sqrt(2), uniformly random rollouts) on connect four.

The same UCT as ../shared/peers/python/mcts_bench.py (Browne et al. 2012: one node per
simulation, rewards 1 / 0.5 / 0 for the player who moved into a node, a fresh tree),
on a 7 x 6 board kept as a list with column heights; a move's win test looks at the
four lines through the new disc. Measures simulations per second from the empty board
(10,000 simulations, best of 3).
"""
import math
import random
import sys
import time

SEED = 0
C = math.sqrt(2.0)
W, H = 7, 6


class ConnectFour:
    __slots__ = ("board", "heights", "player", "winner", "n")

    def __init__(self):
        self.board = [0] * (W * H)
        self.heights = [0] * W
        self.player = 1
        self.winner = 0
        self.n = 0

    def copy(self):
        s = ConnectFour.__new__(ConnectFour)
        s.board = self.board[:]
        s.heights = self.heights[:]
        s.player, s.winner, s.n = self.player, self.winner, self.n
        return s

    def play(self, c):
        r = self.heights[c]
        p = self.player
        self.board[c * H + r] = p
        self.heights[c] = r + 1
        self.n += 1
        b = self.board
        for dc, dr in ((1, 0), (0, 1), (1, 1), (1, -1)):
            k = 1
            for s in (1, -1):
                cc, rr = c + s * dc, r + s * dr
                while 0 <= cc < W and 0 <= rr < H and b[cc * H + rr] == p:
                    k += 1
                    cc += s * dc
                    rr += s * dr
            if k >= 4:
                self.winner = p
                break
        self.player = -p

    def moves(self):
        if self.winner != 0 or self.n == W * H:
            return []
        return [c for c in range(W) if self.heights[c] < H]


class Node:
    __slots__ = ("move", "parent", "children", "untried", "wins", "visits", "just_moved")

    def __init__(self, move, parent, state):
        self.move, self.parent = move, parent
        self.children, self.untried = [], state.moves()
        self.wins, self.visits = 0.0, 0
        self.just_moved = -state.player


def uct(root_state, n_sims, rng, c=C):
    root = Node(None, None, root_state)
    for _ in range(n_sims):
        node, state = root, root_state.copy()
        while not node.untried and node.children:
            log_n = math.log(node.visits)
            node = max(node.children,
                       key=lambda ch: ch.wins / ch.visits + c * math.sqrt(log_n / ch.visits))
            state.play(node.move)
        if node.untried:
            m = node.untried.pop(rng.randrange(len(node.untried)))
            state.play(m)
            child = Node(m, node, state)
            node.children.append(child)
            node = child
        moves = state.moves()
        while moves:
            state.play(rng.choice(moves))
            moves = state.moves()
        w = state.winner
        while node is not None:
            node.visits += 1
            node.wins += 0.5 if w == 0 else float(w == node.just_moved)
            node = node.parent
    return max(root.children, key=lambda ch: ch.visits), root


def main():
    rng = random.Random(SEED)
    ts = []
    for _ in range(3):
        t0 = time.perf_counter()
        best, root = uct(ConnectFour(), 10_000, rng)
        ts.append(time.perf_counter() - t0)
    t = min(ts)
    print('{"bench": "mcts_connect4_uct_sims_per_sec", "impl": "own pure-Python UCT", '
          f'"simulations": 10000, "repeats": 3, "seconds": {t:.4f}, "sims_per_second": {10_000 / t:.0f}, '
          f'"best_move": {best.move}, "python": "{sys.version.split()[0]}"}}')


if __name__ == "__main__":
    main()
