#!/usr/bin/env bash
# One round of the mbrl-mcts speed comparison (docs/BENCHMARKS.md, section mbrl-mcts):
# treant / ours / pure Python on tic-tac-toe, then the same on connect four.
#
#   PEERS_RUST   a built copy of ../shared/peers/rust        (default /work/peers-rust)
#   PEERS_PY     ../shared/peers/python                       (default /work/shared/peers/python)
#   PYTHON       the peers' interpreter                       (default ~/.peers-venv/bin/python)
#
# Build first: cargo bench --no-default-features --features envs,mcts --bench mcts --no-run
# and (cd benches/peers/treant_c4 && cargo build --release).
set -u
cd "$(dirname "$0")/../.."
PEERS_RUST=${PEERS_RUST:-/work/peers-rust}
PEERS_PY=${PEERS_PY:-/work/shared/peers/python}
PYTHON=${PYTHON:-$HOME/.peers-venv/bin/python}
TARGET=${CARGO_TARGET_DIR:-target}
BENCH=$(ls -t "$TARGET"/release/deps/mcts-* | grep -v '\.d$' | head -1)
C4=${TREANT_C4:-benches/peers/treant_c4/target/release/treant_c4}
RATES="python3 benches/peers/mcts_criterion_rates.py"
echo "== $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg)"
"$PEERS_RUST"/target/release/mcts_tictactoe 2>/dev/null | python3 -c "
import sys, json
for l in sys.stdin:
    d = json.loads(l)
    if d['bench'] == 'mcts_tictactoe' and d['params']['threads'] == 1:
        p = d['params']['playouts']
        print('treant-ttt', d['crate'], p, 'median/s', d['sims_per_sec_median'], 'best/s', round(p / d['seconds_min']), 'nodes', d['tree_nodes'])
    if d['bench'] == 'mcts_tictactoe_memory':
        print('peer-memory', d['crate'], d['params']['playouts'], 'bytes/node', d['rss_growth_bytes_per_node'])
"
"$BENCH" --bench --warm-up-time 1 --measurement-time 2 mcts_tictactoe 2>&1 | $RATES ours-ttt
(cd "$PEERS_PY" && "$PYTHON" -c "
import random, time, mcts_bench as m
rng = random.Random(0); ts = []
for _ in range(3):
    t0 = time.perf_counter(); m.uct(m.TicTacToe(), 10_000, rng); ts.append(time.perf_counter() - t0)
print('python-ttt 10000 best/s', round(10_000 / min(ts)))
")
"$C4" | python3 -c "
import sys, json
for l in sys.stdin:
    d = json.loads(l)
    if d['threads'] == 1:
        p = d['playouts']
        print('treant-c4', p, 'median/s', d['sims_per_sec_median'], 'best/s', round(p / d['seconds_min']), 'nodes', d['tree_nodes'])
"
"$BENCH" --bench --warm-up-time 1 --measurement-time 2 mcts_connect4 2>&1 | $RATES ours-c4
"$PYTHON" benches/peers/mcts_c4_bench.py
echo "== end $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg)"
